"""The package's top-level API: the names the issues promise, imported lazily."""

from __future__ import annotations

import subprocess
import sys

import marschner_wgpu as mw


def test_top_level_names_resolve_to_their_modules():
    from marschner_wgpu import bake, hair, lut, plan, render, scene

    assert mw.bake_luts is bake.bake_luts and mw.Luts is bake.Luts
    assert mw.load_luts is lut.load_luts and mw.save_luts is lut.save_luts
    assert mw.load_scene is scene.load_scene and mw.Scene is scene.Scene
    assert mw.build_plan is plan.build_plan and mw.Renderer is render.Renderer
    assert mw.read_hair is hair.read_hair and mw.HairModel is hair.HairModel
    assert set(mw.__all__) <= set(dir(mw))


def test_unknown_attribute_is_an_attribute_error():
    import pytest

    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        _ = mw.nope


def test_import_does_not_import_wgpu():
    code = "import sys, marschner_wgpu; print('wgpu' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"
