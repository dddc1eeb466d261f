"""The GPU bake of ``lut_dual`` (``entry_bake_dual.wgsl``) against the float64
``model.dual.dual_table``, row by row, and its cache; the WGSL guards against ``dual.GUARDS``."""

from __future__ import annotations

import re

import numpy as np
import pytest

from marschner_wgpu import MarschnerParams, gpu, wgsl
from marschner_wgpu.bake import bake_luts
from marschner_wgpu.model import dual

#: Per-row tolerance, relative to the row's largest |value| (rgba32float: the f32 sums of
#: 96 × 48 terms and lavapipe's transcendentals; measured ≤ 1e-5 for the defaults).
ROW_RTOL_F32 = 1e-4
#: rgba16float stores ≈ 3 decimal digits (half-ulp 2⁻¹¹ ≈ 4.9e-4 relative); below f16's
#: smallest normal (6.1e-5) the step is absolute, so a row's scale is at least that.
ROW_RTOL_F16 = 1.5e-3
F16_MIN_NORMAL = 6.1e-5


@pytest.mark.parametrize("params", [MarschnerParams(), MarschnerParams.from_melanin(8.0),
                                    MarschnerParams(sigma_a=0.0)],
                         ids=["default", "black", "white"])
@pytest.mark.parametrize("fmt", ["rgba32float", "rgba16float"])
def test_gpu_table_matches_reference_row_by_row(device, params, fmt):
    got = bake_luts(params, m_size=32, n_size=32, format=fmt, dual=True).to_numpy()["dual"]
    want = dual.dual_table(params)
    assert got.shape == (len(dual.DUAL_ROWS), dual.DUAL_SIZE, 4)
    assert np.isfinite(got).all()
    tol = ROW_RTOL_F32 if fmt == "rgba32float" else ROW_RTOL_F16
    for r, name in enumerate(dual.DUAL_ROWS):
        floor = F16_MIN_NORMAL if fmt == "rgba16float" else 1e-6
        scale = max(np.abs(want[name]).max(), floor)
        err = np.abs(got[r, :, :3] - want[name]).max() / scale
        assert err <= tol, f"row {name}: {err:.2e} of {scale:.3g} (> {tol})"


def test_paper_white_fibre_hits_the_floor_and_stays_finite(device):
    """"paper" M has area 2 over θ_r: ā_f + ā_b ≈ 2, 1 − ā_f² < 0 is floored
    (DUAL_ONE_MINUS_AF2_MIN), and every texel stays finite (f16 clamps at 65504)."""
    p = MarschnerParams(sigma_a=0.0, longitudinal="paper")
    got = bake_luts(p, m_size=32, n_size=32, dual=True).to_numpy()["dual"]
    assert np.isfinite(got).all()
    assert dual.dual_table(p, 9)["a_f"].max() > 1.0  # the edge is reached


def test_dual_bake_is_cached_and_keyed(device):
    p = MarschnerParams(beta_r_deg=6.0)
    a = bake_luts(p, m_size=32, n_size=32, dual=True)
    before = gpu.stats.dispatches
    assert bake_luts(p, m_size=32, n_size=32, dual=True) is a
    assert gpu.stats.dispatches == before  # a cache hit records nothing
    b = bake_luts(p, m_size=32, n_size=32)
    assert b is not a and b.dual_texture is None and "dual" not in b.to_numpy()
    c = bake_luts(p.replace(beta_r_deg=6.5), m_size=32, n_size=32, dual=True)
    assert c is not a  # new parameters: baked again


def test_wgsl_guards_are_the_references():
    text = wgsl.read("mw_dual.wgsl")
    found = dict(re.findall(r"const MW_(DUAL_[A-Z0-9_]+): f32 = ([0-9.e+-]+);", text))
    for name, value in dual.GUARDS.items():
        assert float(found[name]) == value, name
    assert float(found["DUAL_DENSITY_FORWARD"]) == dual.DENSITY_FORWARD
    assert float(found["DUAL_DENSITY_BACK"]) == dual.DENSITY_BACK
    assert f"const MW_DUAL_ROWS: u32 = {len(dual.DUAL_ROWS)}u;" in text
