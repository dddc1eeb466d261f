"""The package faces of plan, lut, bake and testing hold no code (STYLE.md, "A package face
holds no code"): a docstring, imports and ``__all__`` only; every name they exported before
the split still resolves through them."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[2] / "marschner_wgpu"
FACES = ("plan", "lut", "bake", "testing", "cache", "gpu")

#: Names the faces exported before the split (issue 22), importers rely on them.
BEFORE = {
    "plan": ["CULL_THRESHOLD_8BIT", "CULLED_MAX_8BIT_DIFF", "SRGB_MAX_SLOPE", "Culled",
             "Decision", "EffectPlan", "build_plan", "lobe_radiance_bound", "SHADING_CODES",
             "LOBES", "LUT_BOUND_REL_SLACK", "LUT_BOUND_ABS_SLACK", "F16_SUBNORMAL_STEP",
             "LUT_ANGLE_SLACK", "LUT_BOUND_TRY_BELOW_8BIT", "lut_lobe_bound",
             "GEOMETRIC_BOUND_INTERVALS", "tt_geometric_bound", "output_bound_8bit"],
    "lut": ["DUAL_KEYS", "FORMAT_VERSION", "READ_VERSIONS", "REBAKE_COMMAND",
            "REBAKE_DUAL_COMMAND", "LUT_SIZE_MIN", "LUT_SIZE_MAX", "M_CHANNELS",
            "texel_centers_fraction", "texel_step", "fraction_to_u", "u_to_fraction",
            "texel_centers_theta", "theta_to_u", "u_to_theta", "texel_centers_signed",
            "texel_centers_unsigned", "signed_to_u", "u_to_signed", "unsigned_to_u",
            "u_to_unsigned", "texel_centers_phi", "phi_to_u", "u_to_phi", "N_AXES",
            "N_AXIS_UNMARKED", "check_n_axis", "bake_dual_numpy", "bake_numpy", "bake_m_numpy",
            "bake_n_numpy", "save_luts", "load_luts", "validate_luts", "lut_n_axis",
            "write_previews", "check_size", "DUAL_PREVIEW_BAND"],
    "bake": ["CACHE_SIZE", "FORMATS", "LOBES", "MARSCHNER_PARAMS_DTYPE", "WORKGROUP_SIZE",
             "Luts", "bake_luts", "bake_uncached", "check_args", "clear_cache",
             "marschner_params_array", "wait_until_baked", "warm_up", "SUPERSAMPLE_MAX",
             "LutBakePass", "BakeRequest", "BYTES_PER_TEXEL", "n_layers"],
    "testing": ["DEFAULT_MAX_ABS", "DEFAULT_MAX_FLIP", "ImageComparison",
                "assert_image_matches_golden", "compare_images", "expect_lavapipe",
                "lavapipe_expected", "load_png", "save_png", "to_float", "to_uint8"],
}


@pytest.mark.parametrize("face", FACES)
def test_a_face_is_docstring_imports_and_all(face):
    tree = ast.parse((PKG / face / "__init__.py").read_text(encoding="utf-8"))
    body = tree.body
    assert isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
    code = []
    for node in body[1:]:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            continue
        if isinstance(node, ast.Assign) and [getattr(t, "id", None) for t in node.targets] == \
                ["__all__"]:
            continue
        code.append(f"line {node.lineno}: {type(node).__name__}")
    assert not code, f"marschner_wgpu/{face}/__init__.py holds code: {code}"


@pytest.mark.parametrize("face", sorted(BEFORE))
def test_every_name_exported_before_still_resolves(face):
    mod = importlib.import_module(f"marschner_wgpu.{face}")
    missing = [n for n in BEFORE[face] if getattr(mod, n, None) is None]
    assert not missing, f"marschner_wgpu.{face} lost {missing}"
    assert callable(mod.bake_numpy) if face == "lut" else True  # a function, not the module
