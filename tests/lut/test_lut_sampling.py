"""Host emulation of the shader's LUT reads (marschner_wgpu.lut.sampling) on texel grids with
known values: nearest picks the texel, bilinear reads a texel at its centre and averages
halfway, both clamp to the edge; the M and N readers use the axis maps of mw_lut.wgsl."""

from __future__ import annotations

import numpy as np
import pytest

from marschner_wgpu import MarschnerParams, lut
from marschner_wgpu import reference as ref
from marschner_wgpu.lut import sampling

#: A 3 × 4 table (H = 3 rows along v, W = 4 columns along u) with texel (x, y) = 10·y + x.
T = np.array([[0.0, 1.0, 2.0, 3.0],
              [10.0, 11.0, 12.0, 13.0],
              [20.0, 21.0, 22.0, 23.0]])
H, W = T.shape
U_CENTRES = (np.arange(W) + 0.5) / W
V_CENTRES = (np.arange(H) + 0.5) / H


@pytest.mark.parametrize("filt", sampling.FILTERS)
def test_texel_centres_read_the_texel(filt):
    np.testing.assert_array_equal(sampling.sample(T, U_CENTRES[None, :], V_CENTRES[:, None],
                                                  filt), T)


def test_nearest_picks_the_texel_whose_cell_holds_u():
    u = np.array([0.0, 0.24, 0.25, 0.49, 0.5, 0.74, 0.75, 0.999])  # cells of width 1/4
    got = sampling.sample(T, u, 0.5, "nearest")
    np.testing.assert_array_equal(got, [10, 10, 11, 11, 12, 12, 13, 13])
    np.testing.assert_array_equal(sampling.u_to_texel(u, W), [0, 0, 1, 1, 2, 2, 3, 3])


def test_bilinear_halfway_between_texels_is_their_average():
    u_mid = np.arange(1, W) / W  # the cell borders between texel centres i − 1 and i
    got = sampling.sample_bilinear(T, u_mid, V_CENTRES[1])
    np.testing.assert_allclose(got, 0.5 * (T[1, :-1] + T[1, 1:]), rtol=0, atol=1e-12)
    v_mid = np.arange(1, H) / H
    got = sampling.sample_bilinear(T, U_CENTRES[2], v_mid)
    np.testing.assert_allclose(got, 0.5 * (T[:-1, 2] + T[1:, 2]), rtol=0, atol=1e-12)
    # the middle of four texels: their mean
    got = sampling.sample_bilinear(T, 1.0 / W, 1.0 / H)
    assert got == pytest.approx(np.mean(T[0:2, 0:2]), abs=1e-12)


def test_bilinear_is_linear_between_centres():
    u = U_CENTRES[1] + 0.3 / W  # 30 % of the way from texel 1 to texel 2
    assert sampling.sample_bilinear(T, u, V_CENTRES[0]) == pytest.approx(1.3, abs=1e-12)


@pytest.mark.parametrize("filt", sampling.FILTERS)
def test_clamp_to_edge_outside_and_in_the_edge_half_texels(filt):
    """Left of the first centre and right of the last one (including u < 0 and u > 1) a
    clamp-to-edge sampler returns the edge texel, on both axes."""
    u_lo = np.array([-1.0, 0.0, 0.5 / W])
    u_hi = np.array([1.0 - 0.5 / W, 1.0, 2.0])
    np.testing.assert_array_equal(sampling.sample(T, u_lo, V_CENTRES[1], filt), [10.0] * 3)
    np.testing.assert_array_equal(sampling.sample(T, u_hi, V_CENTRES[1], filt), [13.0] * 3)
    np.testing.assert_array_equal(sampling.sample(T, U_CENTRES[2], np.array([-0.5, 0.0]),
                                                  filt), [2.0, 2.0])
    np.testing.assert_array_equal(sampling.sample(T, U_CENTRES[2], np.array([1.0, 1.5]),
                                                  filt), [22.0, 22.0])


def test_channels_are_sampled_alike_and_shapes_broadcast():
    t3 = np.stack([T, -T, 2 * T], axis=-1)  # (H, W, 3)
    u = np.array([0.1, 0.37, 0.9])
    v = np.array([0.2, 0.5, 0.8])
    for filt in sampling.FILTERS:
        one = sampling.sample(T, u, v, filt)
        three = sampling.sample(t3, u, v, filt)
        assert one.shape == (3,) and three.shape == (3, 3)
        np.testing.assert_allclose(three, np.stack([one, -one, 2 * one], axis=-1), atol=1e-12)
        assert sampling.sample(t3, u[None, :], v[:, None], filt).shape == (3, 3, 3)


def test_unknown_filter_is_rejected():
    with pytest.raises(ValueError, match="expected one of"):
        sampling.sample(T, 0.5, 0.5, "cubic")


def _float64(arrays):
    """The numeric npz arrays as float64 (so the comparisons below do not underflow in f32)."""
    return {k: v.astype(np.float64) if v.dtype.kind == "f" else v for k, v in arrays.items()}


#: Texels per axis of the LUTs below; the float64 texel centres of their axes.
N = 16
THETA = lut.texel_centers_theta(N)
SIGNED = lut.texel_centers_signed(N)
UNSIGNED = lut.texel_centers_unsigned(N)
PHI = lut.texel_centers_phi(N)


def test_m_and_n_readers_hit_the_bake_texels():
    """At the bake's texel centres each reader returns the stored texels: the readers use the
    same axis maps as the bake (lut.theta_to_u, signed_to_u, unsigned_to_u, phi_to_u), the
    end-point texels included. rtol 1e-9 + atol 1e-12: the maps put u within rounding of the
    centre, which mixes in ≈ 1e-16 of a neighbour (visible next to texels that hold 0); the
    sine readers go through asin(sin θ), 1e-8 near ±90°."""
    params = MarschnerParams()
    a = _float64(lut.bake_numpy(params, N, N, n_axis="cos_phi"))
    ti, tr = np.meshgrid(THETA, THETA)
    cp, cd = np.meshgrid(SIGNED, UNSIGNED)
    for filt in sampling.FILTERS:
        np.testing.assert_allclose(sampling.sample_m_theta(a, ti, tr, filt), a["M"],
                                   rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(sampling.sample_m(a, np.sin(ti), np.sin(tr), filt), a["M"],
                                   rtol=1e-6, atol=1e-12)
        n_r, n_tt, n_trt = sampling.sample_n(a, cp, cd, filt)
        np.testing.assert_allclose(n_r, a["N_R"], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(n_tt, a["N_TT"], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(n_trt, a["N_TRT"], rtol=1e-9, atol=1e-12)
    b = _float64(lut.bake_numpy(params, N, N, n_axis="phi"))
    phi, cd = np.meshgrid(PHI, UNSIGNED)
    for filt in sampling.FILTERS:
        n_r, n_tt, n_trt = sampling.sample_n_phi(b, phi, cd, filt)
        np.testing.assert_allclose(n_r, b["N_R"], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(n_tt, b["N_TT"], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(n_trt, b["N_TRT"], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("params", [MarschnerParams(), MarschnerParams(sigma_a=0.9)],
                         ids=["rgb", "single"])
@pytest.mark.parametrize("n_axis", lut.N_AXES)
def test_lut_scattering_at_texel_centres_combines_the_texels(params, n_axis):
    """mw_lut_scattering(_phi) at angles on texel centres: S = min(max(Σ_p w_p M_p N_p, 0) /
    max(cos²θ_d, COS2_THETA_D_MIN), S_MAX) of the stored texels, (n, 3) also for a
    single-channel σ_a; weights 0 drop lobes. rtol 1e-9: cos φ → φ = acos(cos φ) on the φ
    axis moves u by rounding only."""
    a = _float64(lut.bake_numpy(params, N, N, n_axis=n_axis))
    i, j = np.array([3, 5, 8, 12]), np.array([10, 7, 2, 9])
    k, row = np.array([1, 6, 11, 14]), np.array([0, 4, 9, 15])
    cos_phi = np.cos(PHI[k]) if n_axis == "phi" else SIGNED[k]
    angles = np.stack([np.sin(THETA[i]), np.sin(THETA[j]), cos_phi, UNSIGNED[row]], axis=-1)
    fn = sampling.lut_scattering_phi if n_axis == "phi" else sampling.lut_scattering
    m = a["M"][j, i]
    n_r, n_tt, n_trt = a["N_R"][row, k][:, None], a["N_TT"][row, k], a["N_TRT"][row, k]
    cos2 = np.maximum(UNSIGNED[row] ** 2, ref.COS2_THETA_D_MIN)[:, None]
    for w in [(1, 1, 1), (1, 0, 0), (0, 1, 1), (0, 0, 0)]:
        total = w[0] * m[:, 0:1] * n_r + w[1] * m[:, 1:2] * n_tt + w[2] * m[:, 2:3] * n_trt
        want = np.broadcast_to(np.minimum(total / cos2, ref.S_MAX), (len(i), 3))
        got = fn(a, angles, lobes=w)
        assert got.shape == (len(i), 3)
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=0)
