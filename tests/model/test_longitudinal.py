"""The energy-conserving longitudinal term [D11] of the float64 reference: the scaled I₀
against NumPy, the normalisation over the outgoing direction, the stable form against the
direct one where that does not overflow, the tilt, the guards at their edges, and how the
mode enters S (``longitudinal="energy_conserving"`` vs ``"paper"``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from marschner_wgpu import MarschnerParams
from marschner_wgpu import reference as ref

D = np.radians
#: [AS] 9.8.1/9.8.2 as printed: |ε| < 1.6e-7 (9.8.1, on I₀ ≥ 1) and < 1.9e-7 absolute on
#: √x e^(−x) I₀(x) ≥ 0.399 (9.8.2), i.e. ≤ 4.8e-7 relative; measured 4.73e-7.
I0_RTOL = 5e-7


def _v(beta_deg):
    return (2.0 * D(beta_deg)) ** 2


def test_i0_scaled_matches_numpy_where_numpy_does_not_overflow():
    x = np.concatenate([np.linspace(0.0, 20.0, 20001), np.linspace(20.0, 700.0, 20001),
                        [ref.I0_SERIES_MAX]])
    want = np.i0(x) * np.exp(-x)  # np.i0 overflows above x ≈ 713
    np.testing.assert_allclose(ref.i0_scaled(x), want, rtol=I0_RTOL, atol=0)
    # far beyond: the asymptotic series tends to 1/√(2πx)
    big = np.array([1e3, 1e4, 1e5, 1e8])
    np.testing.assert_allclose(ref.i0_scaled(big) * np.sqrt(2 * math.pi * big), 1.0, rtol=1e-3)
    assert ref.i0_scaled(-1.0) == ref.i0_scaled(0.0) == 1.0  # clamped to x ≥ 0


def test_i0_scaled_is_continuous_at_its_branch_point():
    """Both polynomials evaluated at I0_SERIES_MAX = 3.75 agree to 3e-8: no step (the widely
    copied log-I₀ series/asymptotic split at 12 has a 1.5 % one)."""
    e = ref.I0_SERIES_MAX
    series = ref._horner(ref.I0_SERIES, np.array(1.0)) * math.exp(-e)
    asymptotic = ref._horner(ref.I0_ASYMPTOTIC, np.array(1.0)) / math.sqrt(e)
    assert abs(series / asymptotic - 1.0) < 3e-8
    below, above = ref.i0_scaled(np.nextafter(e, 0.0)), ref.i0_scaled(np.nextafter(e, 9.0))
    assert abs(below / above - 1.0) < 3e-8


@pytest.mark.parametrize("beta_deg", [0.25, 0.5, 2.5, 7.5, 15.0, 45.0, 90.0])
@np.errstate(under="ignore")  # the lobe's tails times cos θ_r: 0 is right
def test_deon_is_normalised_over_the_outgoing_direction(beta_deg):
    """∫ M(θ_i, θ_r) cos θ_r dθ_r = 1 for every θ_i, grazing included [D11]."""
    n = 40000
    tr = (np.arange(n) + 0.5) * (math.pi / n) - 0.5 * math.pi
    for ti in D([0.0, 30.0, 60.0, 80.0, 89.0, -45.0]):
        m = ref.longitudinal_deon(ti, tr, _v(beta_deg))
        area = float(np.sum(m * np.cos(tr)) * math.pi / n)
        assert area == pytest.approx(1.0, abs=2e-6), (beta_deg, ti)


def test_deon_stable_form_matches_the_direct_form():
    """Where csch(1/v) and I₀(a) do not overflow float64, the stable form equals [D11]'s
    csch(1/v)/(2v)·exp(−sin θ_i sin θ_r/v)·I₀(cos θ_i cos θ_r/v)."""
    th = np.linspace(-0.5 * math.pi, 0.5 * math.pi, 91)
    ti, tr = np.meshgrid(th, th)
    for beta in (5.0, 7.5, 15.0, 45.0):
        v = _v(beta)
        direct = (1.0 / (2.0 * v * math.sinh(1.0 / v)) * np.exp(-np.sin(ti) * np.sin(tr) / v)
                  * np.i0(np.cos(ti) * np.cos(tr) / v))
        np.testing.assert_allclose(ref.longitudinal_deon(ti, tr, v), direct, rtol=1e-6,
                                   atol=1e-300)


@np.errstate(under="ignore")
def test_deon_peak_and_width_match_the_paper_lobe_over_theta_r():
    """At θ_i = 0 and small v, M is a Gaussian of standard deviation √v in θ_r, peak
    1/√(2πv): with √v = 2β the paper's lobe (width β over θ_h, 2β over θ_r) exactly."""
    beta = D(2.5)
    v = (2 * beta) ** 2
    tr = np.linspace(-0.5, 0.5, 200001)
    m = ref.longitudinal_deon(0.0, tr, v)
    assert m.max() == pytest.approx(1 / math.sqrt(2 * math.pi * v), rel=2e-3)
    w = m * np.cos(tr)
    sd = math.sqrt(np.sum(w * tr * tr) / np.sum(w))
    assert sd == pytest.approx(2 * beta, rel=2e-3)
    # and it peaks at the specular direction θ_r = −θ_i, up to the I₀ factor's pull away from
    # the normal plane, ≈ (v/2)·tan|θ_i| (1.7e-3 rad at 70° for β = 1°)
    tr = np.linspace(-0.5 * math.pi, 0.5 * math.pi, 400001)
    v1 = (2 * D(1.0)) ** 2
    for ti in D([-60.0, -20.0, 35.0, 70.0]):
        peak = tr[np.argmax(ref.longitudinal_deon(ti, tr, v1))]
        assert peak == pytest.approx(-ti, abs=0.6 * v1 * math.tan(abs(ti)) + 2e-5)


def test_deon_v_floor_guard_at_its_edge():
    """DEON_V_MIN: any v below it evaluates as v = DEON_V_MIN (finite, ≤ 1/DEON_V_MIN); just
    above it, the function is the formula's own value. Every accepted β gives v above it."""
    th = D(np.array([0.0, 45.0, 89.9, 90.0]))
    at = ref.longitudinal_deon(th, -th, ref.DEON_V_MIN)
    for v in (0.0, 1e-30, 0.5 * ref.DEON_V_MIN):
        np.testing.assert_array_equal(ref.longitudinal_deon(th, -th, v), at)
    assert np.isfinite(at).all() and at.max() <= 1.0 / ref.DEON_V_MIN * (1 + 1e-12)
    above = ref.longitudinal_deon(th, -th, 2 * ref.DEON_V_MIN)
    assert np.all(above < at)  # a wider lobe has a lower peak: the floor acted only below
    smallest = min(MarschnerParams(beta_r_deg=0.5).variances)
    assert smallest > 5 * ref.DEON_V_MIN


def test_tilt_inclination_reflects_at_the_poles():
    t = ref.tilt_inclination(D(np.array([80.0, 80.0, -80.0, 10.0])), D(np.array([-20.0, 20.0,
                                                                               20.0, 5.0])))
    np.testing.assert_allclose(np.degrees(t), [80.0, 60.0, -80.0, 5.0])  # 100° → 80°
    t2 = ref.tilt_inclination(D(-85.0), D(15.0))  # −100° → −80°
    assert math.degrees(float(t2)) == pytest.approx(-80.0)
    th = np.linspace(-0.5 * math.pi, 0.5 * math.pi, 1001)
    for s in D([-22.5, -7.5, 0.0, 11.25, 30.0]):
        u = ref.tilt_inclination(th, s)
        assert np.all(np.abs(u) <= 0.5 * math.pi + 1e-15)
        np.testing.assert_allclose(np.sin(u), np.sin(th - s), atol=1e-15)  # pbrt's sin θ′
        np.testing.assert_allclose(np.cos(u), np.abs(np.cos(th - s)), atol=1e-15)  # |cos θ′|


def test_energy_conserving_longitudinal_is_tilted_deon_times_cos_theta_d():
    p = MarschnerParams()
    assert p.longitudinal == "energy_conserving"
    ti, tr = np.meshgrid(np.linspace(-1.5, 1.5, 31), np.linspace(-1.5, 1.5, 29))
    m = ref.longitudinal(ti, tr, p)
    cos_d = np.cos(0.5 * (tr - ti))
    for k in range(3):
        tilted = ref.tilt_inclination(ti, 2 * p.alphas_rad[k])
        want = ref.longitudinal_deon(tilted, tr, p.variances[k]) * np.sqrt(
            np.maximum(cos_d**2, ref.COS2_THETA_D_MIN))
        np.testing.assert_allclose(m[..., k], want, rtol=1e-13, atol=1e-300)


@np.errstate(under="ignore")
def test_each_lobe_peaks_at_theta_h_alpha_and_is_normalised_after_the_tilt():
    """The tilt rotates θ_i by 2α_p, so every lobe still peaks at θ_h = α_p ([M03] Table 1's
    shifts, R toward the tip; narrow lobes, as above) and M^D11 keeps unit area over θ_r
    (the tilt is a rotation)."""
    p = MarschnerParams(beta_r_deg=1.0)
    n = 40000
    tr = (np.arange(n) + 0.5) * (math.pi / n) - 0.5 * math.pi
    ti = D(25.0)
    cos_d = np.cos(0.5 * (tr - ti))
    m_deon = ref.longitudinal(ti, tr, p) / np.sqrt(np.maximum(cos_d**2,
                                                              ref.COS2_THETA_D_MIN))[:, None]
    theta_h_peak = 0.5 * (ti + tr[np.argmax(m_deon, axis=0)])
    np.testing.assert_allclose(theta_h_peak, p.alphas_rad, atol=2e-3)
    area = np.sum(m_deon * np.cos(tr)[:, None], axis=0) * math.pi / n
    np.testing.assert_allclose(area, 1.0, atol=2e-6)


def test_s_is_m_deon_n_over_cos_theta_d_in_energy_conserving_mode():
    """Where the normalisation lives: S = Σ M^D11 N / max(cos θ_d, √COS2_THETA_D_MIN); the
    paper mode keeps S = Σ g(θ_h) N / max(cos²θ_d, COS2_THETA_D_MIN)."""
    ec = MarschnerParams(sigma_a=0.3)
    paper = ec.replace(longitudinal="paper")
    for th_i, th_r, phi in ((-0.2, 0.3, 1.0), (0.4, -0.5, 2.9), (1.4, -1.45, 0.1),
                            (-1.5, 1.55, 3.0)):
        td = 0.5 * (th_r - th_i)
        n = ref.azimuthal(phi, td, ec)
        m_deon = np.array([ref.longitudinal_deon(ref.tilt_inclination(th_i, 2 * a), th_r, v)
                           for a, v in zip(ec.alphas_rad, ec.variances, strict=True)])
        want = (m_deon[:, None] * n).sum(0) / max(math.cos(td),
                                                   math.sqrt(ref.COS2_THETA_D_MIN))
        np.testing.assert_allclose(ref.scattering(th_i, th_r, phi, ec),
                                   np.minimum(want, ref.S_MAX), rtol=1e-12)
        g = ref.gaussian(np.array(paper.betas_rad), 0.5 * (th_i + th_r) - np.array(
            paper.alphas_rad))
        want_p = (g[:, None] * n).sum(0) / max(math.cos(td) ** 2, ref.COS2_THETA_D_MIN)
        np.testing.assert_allclose(ref.scattering(th_i, th_r, phi, paper),
                                   np.minimum(want_p, ref.S_MAX), rtol=1e-12)


def test_energy_conserving_m_is_half_the_paper_m_at_the_specular_peak():
    """For small v the two lobes have the same shape in θ_r; the d'Eon one has unit area over
    θ_r, the paper's area 2: M_EC ≈ M_paper/2 at the peak (why images are ≈ 2× darker)."""
    ec = MarschnerParams(alpha_r_deg=0.0, beta_r_deg=1.0)
    paper = ec.replace(longitudinal="paper")
    for ti in D([0.0, 20.0, 40.0]):
        r = ref.longitudinal(ti, -ti, ec) / ref.longitudinal(ti, -ti, paper)
        np.testing.assert_allclose(r, 0.5, rtol=2e-3)  # + O(v) corrections of [D11]


@np.errstate(under="ignore")
def test_longitudinal_bound_bounds_both_modes():
    """``longitudinal_bound`` (the cull bounds' M) is ≥ M over a dense grid of every region it
    is asked about, in both modes, with the tilt and at grazing."""
    th = np.linspace(-0.5 * math.pi, 0.5 * math.pi, 721)
    ti, tr = (x.ravel() for x in np.meshgrid(th, th))
    th_h, th_d = np.abs(0.5 * (ti + tr)), np.abs(0.5 * (tr - ti))
    edges = np.linspace(0.0, 0.5 * math.pi, 9)
    for p in (MarschnerParams(), MarschnerParams(beta_r_deg=0.5, alpha_r_deg=-30.0),
              MarschnerParams(beta_r_deg=45.0, alpha_r_deg=30.0),
              MarschnerParams(longitudinal="paper", beta_r_deg=2.0)):
        m = ref.longitudinal(ti, tr, p)
        for h_lo, h_hi in zip(edges[:-1], edges[1:], strict=True):
            for d_lo, d_hi in zip(edges[:-1], edges[1:], strict=True):
                sel = (th_h >= h_lo) & (th_h <= h_hi) & (th_d >= d_lo) & (th_d <= d_hi)
                if sel.any():
                    b = ref.longitudinal_bound(p, h_lo, h_hi, d_lo, d_hi)
                    assert np.all(m[sel].max(axis=0) <= b * (1 + 1e-12)), (p, h_lo, d_lo)
