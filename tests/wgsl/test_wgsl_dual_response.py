"""lut_dual_response (entry_bake_dual_response.wgsl): the multiple-scattering response
mw_dual_response(…, S = 0) baked over (θ_i, θ_r, n) against its float64 twin
dual.dual_response_table, from the same lut_dual."""

from __future__ import annotations

import numpy as np
import pytest

from marschner_wgpu import MarschnerParams, gpu
from marschner_wgpu.bake import bake_luts
from marschner_wgpu.model import dual
from marschner_wgpu.passes.lut_bake import bake_dual_response

#: GPU vs float64, per texel: |Δ| ≤ RTOL·|F| + ATOL_OF_MAX·max|F|. RTOL covers the
#: rgba16float storage (2⁻¹¹ ≈ 4.9e-4 relative) and f32 arithmetic in the widened lobes
#: (exp of large arguments); ATOL the near-zero texels' f32 cancellation.
RTOL = 4.0e-3
ATOL_OF_MAX = 1.0e-4


def _gpu_table(params):
    luts = bake_luts(params, dual=True, mn=False)
    rows = len(dual.DUAL_ROWS)
    raw = gpu.read_texture(luts.dual_texture, (luts.dual_size, rows), luts.format)
    table = {"theta": dual.dual_texel_centers(luts.dual_size)}
    table.update({k: raw[r, :, :3].astype(np.float64) for r, k in enumerate(dual.DUAL_ROWS)})
    tex = bake_dual_response(luts.dual_texture, params)
    assert bake_dual_response(luts.dual_texture, params) is tex  # cached
    return table, gpu.read_texture(tex)[..., :3]


@pytest.mark.parametrize("params", [MarschnerParams(),
                                    MarschnerParams(longitudinal="paper")],
                         ids=["energy-conserving", "paper"])
def test_baked_response_matches_float64_twin(params):
    table, baked = _gpu_table(params)
    ref = dual.dual_response_table(table, params)
    assert baked.shape == ref.shape == (dual.RESPONSE_N_SLICES, dual.DUAL_SIZE,
                                        dual.DUAL_SIZE, 3)
    err = np.abs(baked - ref)
    bound = RTOL * np.abs(ref) + ATOL_OF_MAX * np.abs(ref).max()
    worst = np.unravel_index(np.argmax(err - bound), err.shape)
    assert np.all(err <= bound), (worst, baked[worst], ref[worst])
    assert np.abs(ref).max() > 1e-2  # the response is not nothing
    assert np.all(baked[-1] == 0.0) and np.all(ref[-1] == 0.0)  # n = ∞: no light


def test_response_n_axis_ends_and_centre():
    n = dual.response_n_centers(5)
    assert n[0] == 0.0 and np.isinf(n[-1])
    assert n[2] == pytest.approx(dual.RESPONSE_N_HALF)
