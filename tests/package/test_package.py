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


def test_vocabulary_is_the_lowest_floor():
    """vocabulary imports nothing from the package but errors (every module may use it)."""
    import ast
    from pathlib import Path

    tree = ast.parse(Path(mw.__file__).with_name("vocabulary.py").read_text())
    imported = {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)}
    imported |= {a.name for node in ast.walk(tree) if isinstance(node, ast.Import)
                 for a in node.names}
    assert {m for m in imported if m.split(".")[0] == "marschner_wgpu"} == {
        "marschner_wgpu.errors"}
    assert imported <= {"__future__", "numbers", "collections.abc", "typing",
                        "marschner_wgpu.errors"}, imported


def test_shared_names_are_defined_once():
    """The old module-level names are the vocabulary's objects, not copies."""
    import inspect

    from marschner_wgpu import bake, lut, plan, scene, vocabulary
    from marschner_wgpu.cli import build_parser
    from marschner_wgpu.model import params

    assert lut.N_AXES is vocabulary.N_AXES and lut.LUT_SIZE_MIN == vocabulary.LUT_SIZE_MIN
    assert lut.LUT_SIZE_MAX == vocabulary.LUT_SIZE_MAX
    assert bake.FORMATS is vocabulary.LUT_FORMATS and bake.LOBES is vocabulary.LOBES
    assert bake.SUPERSAMPLE_MAX == vocabulary.SUPERSAMPLE_MAX
    assert plan.LOBES is vocabulary.LOBES and plan.SHADING_CODES is vocabulary.SHADING_CODES
    assert params.TRT_MODES is vocabulary.TRT_MODES
    assert scene.LOBES == vocabulary.LOBES
    # one n_axis default for every new bake, the CLI and scenes
    default = vocabulary.DEFAULT_N_AXIS
    for fn in (bake.bake_luts, bake.warm_up, lut.bake_numpy, lut.bake_n_numpy):
        assert inspect.signature(fn).parameters["n_axis"].default == default, fn.__name__
    assert bake.Luts.__dataclass_fields__["n_axis"].default == default
    assert scene.RenderSettings().n_axis == default
    sub = build_parser()._subparsers._group_actions[0]
    assert sub.choices["bake"].get_default("n_axis") == default


def test_check_helpers():
    import pytest

    from marschner_wgpu import vocabulary as v
    from marschner_wgpu.errors import ArgumentError, MarschnerError

    assert issubclass(ArgumentError, MarschnerError) and issubclass(ArgumentError, ValueError)
    assert v.check_choice("x", "phi", v.N_AXES) == "phi"
    assert type(v.check_n_axis(__import__("numpy").str_("phi"))) is str
    assert v.check_choice("msaa", 4, (1, 4)) == 4
    with pytest.raises(ArgumentError, match=r"^msaa = True is invalid: expected one of "
                                            r"\(1, 4\)$"):
        v.check_choice("msaa", True, (1, 4))
    with pytest.raises(ArgumentError, match=r"^format = \['rgba16float'\] is invalid"):
        v.check_lut_format(["rgba16float"])
    assert v.check_lut_size("n", 16) == 16 and v.check_supersample(8) == 8
    for bad in (15, 2049, 32.0, True, "256", None):
        with pytest.raises(ArgumentError, match="expected an integer from 16 to 2048"):
            v.check_lut_size("m_size", bad)
    assert v.check_lobes(["TRT", "R"]) == ("R", "TRT") and v.check_lobes(()) == ()
    for bad in ("R", ("R", "R"), ("R", "XX"), 3, [["R"]]):
        with pytest.raises(ArgumentError, match="lobes = "):
            v.check_lobes(bad)


def test_documented_import_paths_keep_working():
    """The paths users' code imports (README, issue 12 "must stay the same")."""
    import importlib

    import marschner_wgpu as mw

    for path in ("marschner_wgpu.reference", "marschner_wgpu.lut", "marschner_wgpu.hair",
                 "marschner_wgpu.scene", "marschner_wgpu.testing", "marschner_wgpu.wgsl",
                 "marschner_wgpu.render", "marschner_wgpu.bake", "marschner_wgpu.plan",
                 "marschner_wgpu.gpu"):
        importlib.import_module(path)
    from marschner_wgpu import reference
    from marschner_wgpu.model import reference as model_reference
    from marschner_wgpu.wgsl import source

    assert reference is model_reference and callable(source)
    for name in ("MarschnerParams", "bake_luts", "load_luts", "Renderer", "RenderResult",
                 "load_scene", "HairModel", "read_hair", "write_hair", "scene_hair_model"):
        assert name in mw.__all__ and getattr(mw, name) is not None


def test_the_exact_hair_model_a_scene_draws_is_public():
    import numpy as np

    import marschner_wgpu as mw

    scene = mw.load_scene({"hair": {"strands": 30, "segments": 4, "scalp": "sphere"}})
    a, b = scene.hair_model(), mw.scene_hair_model(scene)
    assert isinstance(a, mw.HairModel)
    np.testing.assert_array_equal(a.points, b.points)
