"""The split evaluation (effects.smooth_rate = "vertex", plan.evaluation): the smooth terms per
vertex, the single scattering per fragment. The plan's decision and its reasons, the identity
the split rests on (F linear in S, float64), and the render against every term per fragment."""

from __future__ import annotations

import numpy as np
import pytest
from support.probe import bundled_scene

from marschner_wgpu import MarschnerParams
from marschner_wgpu.errors import SceneError
from marschner_wgpu.model import dual
from marschner_wgpu.plan import build_plan
from marschner_wgpu.plan.evaluation import SPLIT_LIGHTS_MAX
from marschner_wgpu.scene import default_scene_path, load_scene
from marschner_wgpu.testing import compare_images

#: A small default head: 1500 strands at 128², enough hair for shadows and dual to show.
SMALL = ("hair.strands=1500", "render.width=128", "render.height=128", "render.lut_size=64")


def _decision(plan, name="smooth terms per vertex"):
    return next(d for d in plan.decisions if d.effect == name)


def test_default_plan_evaluates_smooth_terms_per_vertex():
    plan = build_plan(load_scene(default_scene_path()))
    assert plan.constants["hair_oit"]["MW_SMOOTH_PER_VERTEX"] is True
    d = _decision(plan)
    assert d.enabled and "n (shadow maps)" in d.reason and "multiple scattering" in d.reason
    assert "smooth terms per vertex" in plan.explain()


@pytest.mark.parametrize("overrides, why", [
    (("effects.smooth_rate='fragment'",), "effects.smooth_rate = 'fragment'"),
    (("render.shading_rate='vertex'",), "every term per vertex"),
    (("render.shading='kajiya-kay'",), "shading 'kajiya-kay'"),
    (("effects.shadows='none'", "effects.multiple_scattering='none'",
      "effects.ambient=false"), "no smooth term"),
])
def test_plan_keeps_every_term_per_fragment_when_split_does_not_apply(overrides, why):
    plan = build_plan(load_scene(default_scene_path(), overrides=list(overrides)))
    assert "MW_SMOOTH_PER_VERTEX" not in plan.constants["hair_oit"]
    d = _decision(plan)
    assert not d.enabled and why in d.reason


def test_plan_falls_back_to_fragment_beyond_the_split_light_count():
    lights = ", ".join(['{type = "directional", direction = [0.0, 1.0, 1.0], intensity = 0.5}']
                       * (SPLIT_LIGHTS_MAX + 1))
    plan = build_plan(load_scene(default_scene_path(), overrides=[f"lights=[{lights}]"]))
    assert "MW_SMOOTH_PER_VERTEX" not in plan.constants["hair_oit"]
    assert f"{SPLIT_LIGHTS_MAX + 1} lights" in _decision(plan).reason
    at_max = ", ".join(['{type = "directional", direction = [0.0, 1.0, 1.0], intensity = 0.5}']
                       * SPLIT_LIGHTS_MAX)
    plan = build_plan(load_scene(default_scene_path(), overrides=[f"lights=[{at_max}]"]))
    assert plan.constants["hair_oit"]["MW_SMOOTH_PER_VERTEX"] is True


def test_bad_smooth_rate_is_a_scene_error_naming_the_choices():
    with pytest.raises(SceneError, match=r"smooth_rate.*vertex.*fragment"):
        load_scene(default_scene_path(), overrides=["effects.smooth_rate='pixel'"])


def test_dual_response_is_direct_single_plus_the_response_without_it():
    """The split's identity in float64: F(S) = e^(−n)·S + F(0) for any S, n (dual_response
    is linear in S), so the sharp part can be evaluated apart from the smooth one."""
    rng = np.random.default_rng(3)
    params = MarschnerParams()
    table = dual.dual_table(params, 16, n_theta_r=24, n_phi=12)
    k = 200
    si, sr = rng.uniform(-0.95, 0.95, k), rng.uniform(-0.95, 0.95, k)
    ti, tr = np.arcsin(si), np.arcsin(sr)
    cd = np.cos(0.5 * (tr - ti))
    n = rng.uniform(0.0, 12.0, k)
    s = rng.uniform(0.0, 3.0, (k, 3))
    at_i = dual.dual_rows_at(table, ti, dual.ROWS_AT_THETA_I)
    at_d = dual.dual_rows_at(table, 0.5 * (tr - ti), dual.ROWS_AT_THETA_D)
    full = dual.dual_response(si, sr, cd, n, s, at_i, at_d, params)
    rest = dual.dual_response(si, sr, cd, n, np.zeros_like(s), at_i, at_d, params)
    np.testing.assert_allclose(full, np.exp(-n)[:, None] * s + rest, rtol=1e-12, atol=1e-15)
    assert np.abs(rest).max() > 1e-3  # the smooth part is not nothing


@pytest.mark.parametrize("name", ["default", "backlit"])
def test_split_render_agrees_with_every_term_per_fragment(renderer, name):
    """Mean FLIP ≤ 0.01 (issue 21's band) between the split and the fragment evaluation of
    the same frame (measured at 128²/1500 strands: docs/shadows.md), and the smooth part shows:
    the split image differs from single scattering alone by far more."""
    scene = bundled_scene(name, *SMALL)
    model = renderer.load_hair(scene)
    split = renderer.render_hair(model, scene, hdr=False)
    assert split.plan.constants["hair_oit"].get("MW_SMOOTH_PER_VERTEX") is True
    frag = renderer.render_hair(model, scene.with_overrides(["effects.smooth_rate='fragment'"]),
                                hdr=False)
    single = renderer.render_hair(model, scene.with_overrides([
        "effects.smooth_rate='fragment'", "effects.multiple_scattering='none'",
        "effects.shadows='none'", "effects.ambient=false"]), hdr=False)
    agree = compare_images(frag.image, split.image, max_abs=1.0, max_flip=0.01)
    assert agree.passed, agree.describe()
    apart = compare_images(single.image, split.image, max_abs=1.0, max_flip=0.0)
    assert apart.mean_flip > 5 * agree.mean_flip, (apart.mean_flip, agree.mean_flip)
