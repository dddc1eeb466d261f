"""Mitsuba's hair is the hair our renderer draws: at the scene's level of detail
(``plan.lod``), the same strands with the same per-point radii."""

from __future__ import annotations

import numpy as np

from marschner_wgpu.pathtrace.mitsuba_scene import drawn_model, strand_radii
from marschner_wgpu.scene import load_scene

STYLED = {"head": {"enabled": False},
          "hair": {"style": "short", "strands": 800, "lod_budget": 200}}


def test_drawn_model_is_the_renderers_level_of_detail(renderer):
    scene = load_scene(STYLED)
    ours, ref = renderer.load_hair(scene), drawn_model(scene)
    assert ref.n_strands == ours.n_strands == 200  # level 4: 800 / 4, not the full count
    np.testing.assert_array_equal(np.asarray(ref.points), np.asarray(ours.points))
    np.testing.assert_array_equal(strand_radii(ref), np.asarray(ours.point_radius()))
    assert strand_radii(ref).max() > 3.9 * scene.hair.radius  # 4× as wide at the root


def test_lod_full_gives_every_strand():
    scene = load_scene(STYLED, overrides=["hair.lod='full'"])
    assert drawn_model(scene).n_strands == 800
