"""Tests of the marschner_wgpu.hair package as a whole: its public names, its docstring
examples, its error family and the import order of its modules. The modules have their own
test files: test_hair_model.py, test_hair_file.py (and test_fuzz_hair.py),
test_hair_generate.py and test_hair_head.py."""

from __future__ import annotations

import doctest
import importlib

import numpy as np
import pytest

from marschner_wgpu import hair as H
from marschner_wgpu.errors import ArgumentError, MarschnerError
from marschner_wgpu.hair import HairModel, encode_hair, generate_hair, grow_strands, sample_scalp

#: Every public name importable from marschner_wgpu.hair before it was split into modules,
#: and the module that now owns it.
PUBLIC = {
    "model": ["FALLBACK_TANGENT", "PRIMITIVE_RESTART", "HairModel"],
    "hairfile": [
        "HAIR_FLAG_COLORS",
        "HAIR_FLAG_POINTS",
        "HAIR_FLAG_SEGMENTS",
        "HAIR_FLAG_THICKNESS",
        "HAIR_FLAG_TRANSPARENCY",
        "HAIR_HEADER_SIZE",
        "PathLike",
        "decode_hair",
        "encode_hair",
        "read_hair",
        "write_hair",
    ],
    "head": [
        "DEFAULT_HAIR",
        "HEAD_MESH",
        "HEAD_SCALP_CONE",
        "asset_path",
        "load_default_hair",
        "load_head_mesh",
        "vertex_normals",
    ],
    "generate": ["Seed", "Style", "generate_hair", "grow_strands", "mesh_collider", "sample_scalp"],
    "usd": ["USD_SUFFIXES", "is_usd_path", "read_usd", "read_usd_mesh", "split_prim_path",
            "usd_stage_info", "write_usd"],
    "styles": ["STYLES", "STYLE_NAMES", "GroomStyle"],
    "groom": ["groom_hair", "sample_hairline_scalp", "simulate_guides"],
}
MODULES = ["model", "hairfile", "head", "generate", "cross_section", "usd", "styles", "groom"]


@pytest.fixture(autouse=True)
def _fp_raise():
    with np.errstate(all="raise"):
        yield


@pytest.mark.parametrize("module", sorted(PUBLIC))
def test_package_reexports_every_public_name(module):
    mod = importlib.import_module(f"marschner_wgpu.hair.{module}")
    for name in PUBLIC[module]:
        assert getattr(H, name) is getattr(mod, name), name
        assert name in mod.__all__, name
        assert name in H.__all__ or name in ("PathLike", "Seed", "Style"), name
    assert set(H.__all__) <= {n for names in PUBLIC.values() for n in names}




@pytest.mark.parametrize("module", MODULES)
def test_docstring_examples(module):
    mod = importlib.import_module(f"marschner_wgpu.hair.{module}")
    result = doctest.testmod(mod, optionflags=doctest.ELLIPSIS)
    assert result.failed == 0
    if module in ("model", "hairfile", "cross_section"):
        assert result.attempted > 0


#: Calls with bad user input, one per kind of check.
BAD_CALLS = {
    "model-counts": lambda: HairModel(points=np.zeros((4, 3)), counts=[2, 3]),
    "model-bounds": lambda: HairModel(points=np.zeros((0, 3)), counts=[]).bounds(),
    "model-transformed": lambda: HairModel(points=np.zeros((2, 3)), counts=[2]).transformed(
        np.ones((4, 4))
    ),
    "model-subset-mask": lambda: HairModel(points=np.zeros((2, 3)), counts=[2]).subset(
        [True, False]
    ),
    "model-concat-empty": lambda: HairModel.concat([]),
    "encode-no-strands": lambda: encode_hair(HairModel(points=np.zeros((0, 3)), counts=[])),
    "scalp-n": lambda: sample_scalp(-1),
    "scalp-axis": lambda: sample_scalp(3, axis=(0, 0, 0)),
    "grow-style": lambda: grow_strands(np.zeros((1, 3)), np.ones((1, 3)), style="braided"),
    "grow-segments": lambda: grow_strands(np.zeros((1, 3)), np.ones((1, 3)), segments=0),
    "generate-length": lambda: generate_hair(5, "straight", seed=0, length=-1.0),
}


@pytest.mark.parametrize("case", sorted(BAD_CALLS))
def test_user_input_errors_are_argument_errors(case):
    # ArgumentError is both a MarschnerError (what the CLI catches) and a ValueError.
    with pytest.raises(ArgumentError) as info:
        BAD_CALLS[case]()
    assert isinstance(info.value, MarschnerError) and isinstance(info.value, ValueError)
