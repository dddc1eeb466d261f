"""The float64 reference against MODEL-SPEC §10 check values and physical invariants."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from marschner_wgpu import MarschnerParams
from marschner_wgpu import reference as ref

D = np.radians
CHECK_ATOL = 1e-4  # the tolerance for §10; the table itself is rounded to 5 decimals


def n_plain(theta_d_deg, phi_deg, **kw):
    p = MarschnerParams(**{"eta": 1.55, "trt": "plain", **kw})
    return ref.azimuthal(D(phi_deg), D(theta_d_deg), p)


# θ_d, φ, N_R, N_TT σ=0, N_TT σ=0.2 paper, N_TRT plain σ=0     (MODEL-SPEC §10)
CHECK_TABLE = [
    (0, 0, 0.01163, 0, 0, 0.05298),
    (0, 90, 0.01013, 0.00344, 0.00215, 0),
    (0, 150, 0.01694, 0.37104, 0.19136, 0),
    (0, 180, 0, 0.68796, 0.30912, 0),
    (30, 0, 0.01203, 0, 0, 0.10791),
    (60, 150, 0.05327, 0.27984, 0.10924, 0),
]


@pytest.mark.parametrize(("td", "phi", "nr", "ntt0", "ntt_paper", "ntrt"), CHECK_TABLE)
def test_check_values(td, phi, nr, ntt0, ntt_paper, ntrt):
    a = n_plain(td, phi, sigma_a=0.0)
    b = n_plain(td, phi, sigma_a=0.2, absorption="paper")
    assert a[0, 0] == pytest.approx(nr, abs=CHECK_ATOL)
    assert a[1, 0] == pytest.approx(ntt0, abs=CHECK_ATOL)
    assert b[1, 0] == pytest.approx(ntt_paper, abs=CHECK_ATOL)
    assert a[2, 0] == pytest.approx(ntrt, abs=CHECK_ATOL)


def test_check_value_chord_absorption():
    assert n_plain(0, 180, sigma_a=0.2)[1, 0] == pytest.approx(0.4612, abs=CHECK_ATOL)


def test_plain_trt_grows_toward_the_caustic_then_vanishes():
    assert n_plain(0, 0, sigma_a=0.0)[2, 0] == pytest.approx(0.0530, abs=CHECK_ATOL)
    assert n_plain(0, 20, sigma_a=0.0)[2, 0] == pytest.approx(0.2133, abs=CHECK_ATOL)
    assert n_plain(0, 20.6, sigma_a=0.0)[2, 0] == 0.0


@pytest.mark.parametrize(("eta_p", "h_c", "phi_c_deg"),
                         [(1.55, 0.7108, 20.5), (1.70, 0.5994, 9.9), (1.95, 0.2581, 0.6)])
def test_caustic_positions(eta_p, h_c, phi_c_deg):
    h, phi_c, _, t = ref.trt_caustic(np.array(eta_p), MarschnerParams())
    assert float(h) == pytest.approx(h_c, abs=CHECK_ATOL)
    # φ_c is tabulated to 0.1°: compare to half of that.
    assert math.degrees(float(phi_c)) == pytest.approx(phi_c_deg, abs=0.05)
    assert float(t) == 1.0


def test_caustic_is_where_plain_trt_peaks():
    """The notch uses the caustic of the cubic the roots are solved on: plain N_P(2) is
    largest just below φ_c and zero just above it."""
    p = MarschnerParams(sigma_a=0.0, trt="plain")
    _, phi_c, _, _ = ref.trt_caustic(np.array(1.55), p)
    phi = np.linspace(0, 0.6, 20001)
    n = ref.azimuthal(phi, 0.0, p)[:, 2, 0]
    assert abs(phi[np.argmax(n)] - float(phi_c)) < 1e-3
    assert np.all(n[phi > float(phi_c) + 1e-4] == 0)


def test_m_peaks_per_radian():
    for beta_deg, peak in ((5.0, 4.572), (2.5, 9.143), (10.0, 2.286)):
        assert float(ref.gaussian(D(beta_deg), 0.0)) == pytest.approx(peak, abs=1e-3)


def test_m_unit_area_over_theta_h():
    p = MarschnerParams(alpha_r_deg=-10.0, beta_r_deg=10.0, longitudinal="paper")
    th = np.linspace(-math.pi, math.pi, 200001)
    m = ref.longitudinal(th, th, p)  # θ_h = th
    area = np.trapezoid(m, th, axis=0)
    np.testing.assert_allclose(area, 1.0, atol=1e-6)


def test_m_shift_direction_table_1():
    """R peaks at θ_h = α_R (< 0), TT and TRT on the other side."""
    p = MarschnerParams()
    th = np.linspace(-0.5, 0.5, 100001)
    m = ref.longitudinal(th, th, p)
    peaks = th[np.argmax(m, axis=0)]
    np.testing.assert_allclose(peaks, p.alphas_rad, atol=2e-5)
    assert peaks[0] < 0 < peaks[1] < peaks[2]


@pytest.mark.parametrize("td", [0.0, 20.0, 50.0, 70.0, 85.0])
def test_n_is_even_in_phi(td):
    p = MarschnerParams(sigma_a=(0.2, 0.5, 1.0))
    phi = np.linspace(0, math.pi, 501)
    np.testing.assert_array_equal(ref.azimuthal(phi, D(td), p), ref.azimuthal(-phi, D(td), p))


@pytest.mark.parametrize("td", [0.0, 30.0, 60.0, 80.0])
def test_tt_is_zero_inside_twice_c(td):
    p = MarschnerParams(sigma_a=0.0)
    ep = ref.bravais_indices(p.eta, math.cos(D(td)))[0]
    two_c = 2 * math.asin(1 / ep)
    phi = np.linspace(0, two_c * (1 - 1e-9), 400)
    assert np.all(ref.azimuthal(phi, D(td), p)[:, 1, :] == 0)
    assert np.all(ref.azimuthal(np.linspace(two_c * 1.001, math.pi, 50), D(td), p)[:, 1, 0] > 0)


def _half_integral_of_a(p, eta_p, eta_pp, sap, absorption):
    h = np.linspace(-1, 1, 400001)
    a = ref.attenuation(p, h, eta_p, eta_pp, sap, absorption)
    return 0.5 * np.trapezoid(a, h)


def _graded_integral(lobe, ep, epp, sap, params, n=20_000):
    """∫N_p dφ over [−π, π] in pieces split at TRT's caustic ±φ_c, each integrated by the
    midpoint rule in s with φ = a + (b − a)(3s² − 2s³): the grid is graded towards both ends
    of a piece, where a 1/√|φ − φ_c| singularity becomes bounded. Any split is a valid
    quadrature (a wrong φ_c only makes it converge slower)."""
    _, phi_c, _, _ = ref.trt_caustic(ep, params)
    knots = sorted({-math.pi, -float(phi_c), float(phi_c), math.pi})
    s = (np.arange(n) + 0.5) / n
    total = 0.0
    for a, b in zip(knots[:-1], knots[1:], strict=True):
        phi = a + (b - a) * s * s * (3.0 - 2.0 * s)
        vals = ref.azimuthal_lobe(lobe, phi, ep, epp, np.array([sap]), params.absorption)[..., 0]
        total += float(np.sum(vals * (b - a) * 6.0 * s * (1.0 - s))) / n
    return total


@pytest.mark.parametrize("td", [0.0, 35.0, 65.0])
@pytest.mark.parametrize("sigma", [0.0, 0.4])
@pytest.mark.parametrize("lobe", [0, 1, 2])
def test_energy_invariant_integral_n_equals_half_integral_a(td, sigma, lobe):
    """∫N_p dφ = ½∫A dh without the caustic treatment.

    Integrated by :func:`_graded_integral` (3 × 20k points). R and TT are smooth: 1e-5.
    Plain TRT has an integrable 1/√ singularity at its caustic, on which a uniform midpoint
    rule converges only as √Δφ (measured: −1.9e-3 with 2M points, −3e-4 with 8M); graded
    towards ±φ_c what remains is the DPHI_MIN cap, which removes < 1e-4 (measured −3e-5 …
    −7e-5, the same with 3 × 100k points), so TRT gets 1e-4.
    """
    p = MarschnerParams(sigma_a=sigma, trt="plain")
    cos_d = math.cos(D(td))
    ep, epp = ref.bravais_indices(p.eta, cos_d)
    sap = float(ref.sigma_a_prime(sigma, p.eta, cos_d))
    expected = _half_integral_of_a(lobe, ep, epp, sap, p.absorption)
    got = _graded_integral(lobe, ep, epp, sap, p)
    assert got == pytest.approx(expected, rel=1e-5 if lobe < 2 else 1e-4)


@functools.lru_cache(maxsize=1)  # the tests of one (p, η') follow each other
def _phi_hat_grid(p, c, n=2_000_001):
    g = np.linspace(-math.pi / 2, math.pi / 2, n)
    return g, ref.phi_hat(p, c, g)


def _brute_force_roots(p, c, phi):
    """Every γ in [−π/2, π/2] with φ̂(p, γ) ≡ φ (mod 2π), over every shift k, by sign change
    (a shift whose level lies outside the range of φ̂ on the grid has none)."""
    g, f = _phi_hat_grid(p, c)
    lo, hi = f.min(), f.max()
    roots = []
    for k in range(-3, 4):
        level = phi + 2 * math.pi * k
        if not lo <= level <= hi:
            continue
        r = f - level
        idx = np.nonzero(np.sign(r[:-1]) * np.sign(r[1:]) < 0)[0]
        roots.extend(g[idx])
    return np.sort(np.array(roots))


@pytest.mark.parametrize("phi", [-3.0, -1.0, -0.2, 0.05, 0.3, 1.5, 2.9])
@pytest.mark.parametrize("p", [0, 1, 2])
@pytest.mark.parametrize("eta_p", [1.55, 1.8, 2.0, 2.5, 20.0])
def test_roots_match_brute_force_over_all_shifts(p, eta_p, phi):
    c = math.asin(1 / eta_p)
    expected = _brute_force_roots(p, c, phi)
    g, valid = ref.gamma_roots(p, c, phi)
    got = np.sort(g[valid])
    # The brute force sees φ, the solver |φ|: roots map by γ → −γ.
    if phi < 0:
        got = np.sort(-got)
    assert got.shape == expected.shape, (got, expected)
    np.testing.assert_allclose(got, expected, atol=5e-6)


def test_depressed_cubic_branches():
    rng = np.random.default_rng(1)
    P = np.concatenate([rng.uniform(-5, 5, 2000), [0.0, 1e-9, -1e-9, 1e4, -1e-3]])
    Q = np.concatenate([rng.uniform(-5, 5, 2000), [1.0, -2.0, 0.5, 3.0, 1e-6]])
    roots, count = ref.solve_depressed_cubic(P, Q)
    for k in range(3):
        x = roots[:, k]
        resid = x**3 + P * x + Q
        scale = 1 + np.abs(x) ** 3 + np.abs(P * x) + np.abs(Q)
        used = k < count
        # Closed form before Newton: near P ≈ 0 the CUBIC_P_MIN floor leaves ~1e-6 error.
        assert np.all(np.abs(resid[used]) <= 1e-5 * scale[used])
    # three real roots exactly where the discriminant says so
    disc3 = 4 * P**3 + 27 * Q**2 < 0
    assert np.array_equal(count == 3, disc3 & (P < -ref.CUBIC_P_MIN))


def test_degenerate_cubic_coefficient_uses_linear_root():
    """c → 0 (grazing θ_d): the cubic term vanishes; the linear root is exact there."""
    for p in (1, 2):
        g, valid = ref.gamma_roots(p, 0.0, 2.0)
        assert valid[..., 0] and not valid[..., 1:].any()
        assert float(ref.phi_hat(p, 0.0, g[..., 0])) % (2 * math.pi) == pytest.approx(2.0)


def test_r_at_forward_scatter_is_zero_not_nan():
    """φ = π for R: root at h = −1 where dφ/dh is infinite."""
    p = MarschnerParams()
    for td in (0.0, 40.0, 89.99):
        v = ref.azimuthal(math.pi, D(td), p)
        assert np.isfinite(v).all() and v[0, 0] == pytest.approx(0.0, abs=1e-12)


def test_caustic_merge_is_continuous_across_eta_prime_2():
    p = MarschnerParams(sigma_a=0.3)
    eps = 1e-7
    below = [np.asarray(x, dtype=float) for x in ref.trt_caustic(np.array(2.0 - eps), p)]
    above = [np.asarray(x, dtype=float) for x in ref.trt_caustic(np.array(2.0 + eps), p)]
    for a, b in zip(below, above, strict=True):
        assert float(a) == pytest.approx(float(b), abs=1e-3)
    # and N_TRT as a function of θ_d across the η' = 2 angle
    td2 = math.acos(math.sqrt((p.eta**2 - 1) / 3))  # η' = 2 ⇔ cos²θ_d = (η²−1)/3
    phi = np.linspace(0, math.pi, 91)
    lo = ref.azimuthal(phi, td2 - 1e-6, p)[:, 2]
    hi = ref.azimuthal(phi, td2 + 1e-6, p)[:, 2]
    np.testing.assert_allclose(lo, hi, atol=2e-4)


def test_eta_double_prime_below_one_is_total_reflection():
    """η'' < 1 above θ_d ≈ 57.17° (η = 1.55): F_p reports TIR for |sin γ| > η''."""
    ep, epp = ref.bravais_indices(1.55, math.cos(D(70.0)))
    assert epp < 1
    gamma = np.linspace(-math.pi / 2, math.pi / 2, 1001)
    f = ref.fresnel(ep, epp, gamma)
    assert np.all((f >= 0) & (f <= 1))
    tir = np.abs(np.sin(gamma)) > epp
    assert np.all(f[tir] >= 0.5)  # F_p = 1 there, F_s ≥ 0


def test_bravais_angles_of_the_spec():
    for td_deg, ep_expected in ((46.86, 2.0), (52.82, 2.2)):
        assert ref.bravais_indices(1.55, math.cos(D(td_deg)))[0] == pytest.approx(
            ep_expected, abs=2e-3)
    assert ref.bravais_indices(1.55, math.cos(D(57.2)))[1] < 1 < ref.bravais_indices(
        1.55, math.cos(D(57.1)))[1]


def test_cos_theta_d_floor_bounds_eta_prime():
    ep, epp = ref.bravais_indices(1.55, 0.0)
    assert ep == pytest.approx(math.sqrt(1.55**2 - 1 + ref.COS_THETA_D_MIN**2)
                               / ref.COS_THETA_D_MIN)
    assert np.isfinite(ref.azimuthal(np.linspace(0, math.pi, 7), math.pi / 2,
                                     MarschnerParams())).all()


def test_cos2_floor_and_s_clamp():
    p = MarschnerParams(beta_r_deg=0.5, sigma_a=0.0, trt="plain")
    # θ_i = −θ_r = −90° : cos θ_d = 0; S must use the floor, and never exceed S_MAX
    s = ref.scattering(-math.pi / 2, math.pi / 2, np.linspace(0, math.pi, 31), p)
    assert np.isfinite(s).all() and np.all(s <= ref.S_MAX) and np.all(s >= 0)
    th_i, th_r, phi = -0.2, 0.3, 1.0
    m = ref.longitudinal(th_i, th_r, p)
    n = ref.azimuthal(phi, (th_r - th_i) / 2, p)
    expect = (m[:, None] * n).sum(0) / max(math.cos((th_r - th_i) / 2) ** 2,
                                           ref.COS2_THETA_D_MIN)
    np.testing.assert_allclose(ref.scattering(th_i, th_r, phi, p), expect, rtol=1e-12)


def test_absorption_sign_attenuates():
    p0 = MarschnerParams(sigma_a=0.0)
    for mode in ("chord", "paper"):
        p1 = MarschnerParams(sigma_a=(0.1, 1.0, 10.0), absorption=mode)
        phi = np.linspace(0, math.pi, 73)
        n0 = ref.azimuthal(phi, 0.3, p0)
        n1 = ref.azimuthal(phi, 0.3, p1)
        assert np.all(n1[:, 1:] <= n0[:, 1:] + 1e-15)
        assert np.all(n1[:, 1, 0] >= n1[:, 1, 1]) and np.all(n1[:, 1, 1] >= n1[:, 1, 2])


def test_huge_sigma_gives_zero_not_nan():
    p = MarschnerParams(sigma_a=1e4)
    v = ref.azimuthal(np.linspace(0, math.pi, 19), 0.4, p)
    assert np.isfinite(v).all()
    assert np.all(v[:, 1:] == 0) or np.all(v[:, 1:] < 1e-300)


def test_eccentricity_only_changes_trt_and_only_with_phi_h():
    p = MarschnerParams(eccentricity=0.85, sigma_a=0.2)
    phi = np.linspace(0, math.pi, 37)
    round_ = ref.azimuthal(phi, 0.2, p)
    ecc = ref.azimuthal(phi, 0.2, p, phi_h=0.7)
    np.testing.assert_array_equal(round_[:, :2], ecc[:, :2])
    assert not np.allclose(round_[:, 2], ecc[:, 2])
    np.testing.assert_array_equal(round_, ref.azimuthal(phi, 0.2, p.replace(eccentricity=1.0),
                                                        phi_h=0.7))
    # η* is η for a = 1, and the average of the two extreme indices is independent of a only
    # at a = 1; the floor protects a < 1/√2
    assert float(ref.eccentric_eta(1.55, 1.0, 0.3)) == pytest.approx(1.55)
    assert float(ref.eccentric_eta(1.55, 0.2, 0.0)) == ref.ETA_STAR_MIN


def test_hair_angles_degenerate_vectors():
    T = np.array([0.0, 1.0, 0.0])
    L = np.array([0.0, 1.0, 0.0])  # T ∥ L
    V = np.array([1.0, 0.0, 0.0])
    a = ref.hair_angles(L, V, T)
    assert np.isfinite(a).all() and a[2] == 0.0 and a[0] == 1.0
    a = ref.hair_angles(L, L, T)  # L = V = T
    assert np.isfinite(a).all()
    a = ref.hair_angles(L * (1 + 1e-7), V, T)  # dot slightly above 1
    assert a[0] == 1.0 and np.isfinite(a).all()
    # generic: agrees with the angles
    th_i, th_r, phi = 0.3, -0.5, 2.0
    Lg = np.array([math.cos(th_i), math.sin(th_i), 0.0])
    Vg = np.array([math.cos(th_r) * math.cos(phi), math.sin(th_r), math.cos(th_r) * math.sin(phi)])
    a = ref.hair_angles(Lg, Vg, T)
    np.testing.assert_allclose(a, [math.sin(th_i), math.sin(th_r), math.cos(phi),
                                   math.cos((th_r - th_i) / 2)], atol=1e-9)


def _edge_grid():
    th = np.concatenate([[-math.pi / 2, math.pi / 2, 0.0], np.linspace(-math.pi / 2,
                                                                         math.pi / 2, 23)])
    phi = np.concatenate([[0.0, math.pi, -math.pi], np.linspace(-math.pi, math.pi, 29)])
    return np.meshgrid(th, th, phi, indexing="ij")


@st.composite
def table1_params(draw):
    rgb = draw(st.booleans())
    sig = st.floats(0.0, 50.0)
    return MarschnerParams(
        eta=draw(st.sampled_from([1.55, 1.3, 2.0, 1.0001, 3.0])),
        sigma_a=draw(st.tuples(sig, sig, sig)) if rgb else draw(st.sampled_from(
            [0.0, 0.2, 5.0, 1e4])),
        alpha_r_deg=draw(st.floats(-10.0, -5.0)),
        beta_r_deg=draw(st.sampled_from([0.5, 5.0, 10.0])),
        glint_scale=draw(st.sampled_from([0.5, 5.0])),
        caustic_width_deg=draw(st.sampled_from([10.0, 25.0])),
        caustic_fade=draw(st.sampled_from([0.2, 0.4])),
        caustic_limit=draw(st.sampled_from([0.2, 0.5])),
        eccentricity=draw(st.sampled_from([0.85, 1.0])),
        trt=draw(st.sampled_from(["caustic", "plain"])),
        absorption=draw(st.sampled_from(["chord", "paper"])),
    )


@settings(max_examples=30, derandomize=True, deadline=None)
@given(table1_params())
def test_finite_nonnegative_on_edge_grids(p):
    ti, tr, ph = _edge_grid()
    s = ref.scattering(ti, tr, ph, p)
    assert np.isfinite(s).all() and (s >= 0).all() and (s <= ref.S_MAX).all()
    n = ref.azimuthal(ph[0], np.abs(ti[0] - tr[0]) / 2, p, phi_h=ph[0] / 2)
    assert np.isfinite(n).all() and (n >= 0).all()
    cd = np.concatenate([[0.0, 1.0], np.linspace(0, 1, 17)])
    n2 = ref.azimuthal(np.linspace(-math.pi, math.pi, 33)[:, None], np.arccos(cd)[None, :], p)
    assert np.isfinite(n2).all() and (n2 >= 0).all()

