"""The float64 dual-scattering reference (``marschner_wgpu.model.dual``, [Z08]): its per-θ
integrals against the white furnace, its longitudinal function against the single
scattering's, the backscatter's energy, and each named guard at its edge."""

from __future__ import annotations

import math

import numpy as np
import pytest

from marschner_wgpu import MarschnerParams
from marschner_wgpu.bench import furnace as fu
from marschner_wgpu.model import dual
from marschner_wgpu.model import reference as ref


@pytest.fixture(scope="module")
def white_table():
    return dual.dual_table(fu.white(), 17)


def test_front_plus_back_is_the_furnace(white_table):
    """ā_f + ā_b = ρ(θ) of bench/furnace.py (241 × 180 midpoints; the table uses 96 × 48):
    within 1e-2 away from grazing (measured ≤ 1e-3 for |θ| ≤ 67.5°)."""
    t = white_table
    inner = np.abs(t["theta"]) < math.radians(80.0)
    rho = fu.furnace_rho(fu.white(), t["theta"][inner])
    np.testing.assert_allclose((t["a_f"] + t["a_b"])[inner, 0], rho, atol=1e-2)


def test_white_fibre_forward_dominates_and_channels_agree(white_table):
    t = white_table
    mid = len(t["theta"]) // 2  # θ = 0
    assert 0.8 < t["a_f"][mid, 0] < 0.95 and 0.05 < t["a_b"][mid, 0] < 0.15
    np.testing.assert_array_equal(t["a_f"][:, 0], t["a_f"][:, 2])  # scalar σ_a: grey


@pytest.mark.parametrize("melanin", [0.3, 1.3, 8.0])
def test_absorbing_fibres_forward_scatter_less(melanin):
    t = dual.dual_table(MarschnerParams.from_melanin(melanin), 9)
    w = dual.dual_table(fu.white(), 9)
    assert np.all(t["a_f"][4] < w["a_f"][4, 0]) and np.all(t["A_b"][4] < w["A_b"][4, 0])
    assert np.all(t["a_f"][4, 0] >= t["a_f"][4, 2])  # blue is absorbed most


def test_dual_longitudinal_is_the_single_scatterings_m():
    """With (α_p, β_p) per channel, dual_longitudinal is reference.longitudinal's M_p."""
    for mode in ("energy_conserving", "paper"):
        p = MarschnerParams(longitudinal=mode)
        ti = np.linspace(-1.4, 1.4, 15)[:, None]
        tr = np.linspace(-1.5, 1.5, 17)[None, :]
        want = ref.longitudinal(ti, tr, p)
        for k in range(3):
            got = dual.dual_longitudinal(ti, tr, np.full(3, p.alphas_rad[k]),
                                         np.full(3, p.betas_rad[k]), mode == "paper")
            np.testing.assert_allclose(got[..., 0], want[..., k], rtol=1e-12, atol=1e-300)


def test_local_backscatter_carries_at_most_its_energy(white_table):
    """∫∫ f_back cos²θ_r dθ_r dφ vs d_b Ā_b (the 1/(2π c²) of docs/model.md), n = 0, S = 0.

    Exact only where cos θ_r ≈ cos θ_d (a lobe near the specular cone); [Z08]'s Δ̄_b moves the
    white fibre's lobe to θ_h ≈ 42° at θ_i = 0, toward grazing θ_r, where the 1/cos θ_d
    normalisation loses part of it. Measured, white fibre: ratio 0.72–0.98 for |θ_i| ≤ 56°,
    1.12–1.64 above 67° (the grazing columns; docs/model.md lists this). Held here: never
    more than d_b Ā_b (+2 % quadrature) and at least 70 % of it, |θ_i| ≤ 56.25°."""
    p = fu.white()
    t = white_table
    n_r = 721
    theta_r = (np.arange(n_r) + 0.5) * (math.pi / n_r) - 0.5 * math.pi
    for i, ti in enumerate(t["theta"]):
        if abs(ti) > math.radians(56.3):
            continue
        si = np.full(n_r, math.sin(ti))
        sr = np.sin(theta_r)
        cd = ref.cos_theta_d_from_sines(si, sr)
        at = {k: np.broadcast_to(t[k][i], (n_r, 3)) for k in dual.DUAL_ROWS}
        f = dual.dual_response(si, sr, cd, np.zeros(n_r), np.zeros((n_r, 3)), at, at, p)
        energy = np.sum(f[:, 0] * np.cos(theta_r) ** 2) * (math.pi / n_r) * 2 * math.pi
        ratio = energy / (dual.DENSITY_BACK * t["A_b"][i, 0])
        assert 0.7 <= ratio <= 1.02, (math.degrees(ti), ratio)


def test_added_backscatter_stays_within_energy(white_table):
    """White fibre, n = 0: what one fibre and its neighbourhood send back, ā_b + d_b Ā_b,
    cannot exceed what it intercepts (1) wherever the single scattering conserves energy
    (ā_f + ā_b ≤ 1). Measured: 0.24–0.62 there; at θ_i = 56°–67°, where the default tilt
    already gives ρ = 1.02–1.09 (tests/model/test_furnace.py), the series lifts it to 1.03."""
    t = white_table
    conserving = (t["a_f"] + t["a_b"])[:, 0] <= 1.0
    assert conserving.sum() >= 5
    total = (t["a_b"] + dual.DENSITY_BACK * t["A_b"])[conserving]
    assert np.all(total <= 1.0), total[:, 0]


def test_one_minus_af2_floor_at_its_edge():
    """ā_f → 1 (and the 'paper' M's ā_f > 1): 1 − ā_f² floored, Ā_b finite and continuous."""
    a_b = np.array([0.1])
    lo = dual.dual_backscatter(np.array([math.sqrt(1 - dual.DUAL_ONE_MINUS_AF2_MIN)]), a_b,
                               0.05, 0.05, 0.1, 0.2)
    for a_f in (0.999, 1.0, 1.3):
        got = dual.dual_backscatter(np.array([a_f]), a_b, 0.05, 0.05, 0.1, 0.2)
        assert all(np.isfinite(g).all() for g in got)
        assert got[0] >= lo[0] * 0.99
    below = dual.dual_backscatter(np.array([0.9]), a_b, 0.05, 0.05, 0.1, 0.2)
    assert below[0] < lo[0]


def test_attenuation_floor_at_a_black_fibre():
    """ā = 0: σ̄_b's 0/0 and the weighted averages fall to 0, finite."""
    got = dual.dual_backscatter(np.zeros(3), np.zeros(3), 0.0, 0.0, 0.0, 0.0)
    for g in got:
        assert np.isfinite(g).all()
    np.testing.assert_array_equal(got[0], 0.0)


def test_strands_floor_and_the_poisson_split():
    """n = 0: direct 1, scattered 0, k → 1 (x/(1 − e^(−x)) at the floor); large n: the
    spread's count → n ā_f; direct + scattered/d_f = e^(−n(1 − ā_f))."""
    d, s, sf2 = dual.dual_forward_spread(0.0, np.array([0.8]), np.array([0.1]))
    assert d[0] == 1.0 and s[0] == 0.0 and sf2[0] == pytest.approx(0.01, rel=1e-4)
    d, s, sf2 = dual.dual_forward_spread(50.0, np.array([0.8]), np.array([0.1]))
    assert sf2[0] == pytest.approx(40.0 * 0.01, rel=1e-6)
    n = 2.0
    d, s, _ = dual.dual_forward_spread(n, np.array([0.6]), np.array([0.1]))
    assert d[0] + s[0] / dual.DENSITY_FORWARD == pytest.approx(math.exp(-n * 0.4))


def test_unshadowed_response_is_single_plus_backscatter(white_table):
    """n = 0: F = S + d_b f_back, so F ≥ S and F − S does not depend on S."""
    t = white_table
    at = {k: t[k][8] for k in dual.DUAL_ROWS}
    s = np.array([0.3, 0.2, 0.1])
    f1 = dual.dual_response(0.0, 0.1, ref.cos_theta_d_from_sines(0.0, 0.1), 0.0, s, at, at,
                            fu.white())
    f0 = dual.dual_response(0.0, 0.1, ref.cos_theta_d_from_sines(0.0, 0.1), 0.0, 0 * s, at, at,
                            fu.white())
    np.testing.assert_allclose(f1 - s, f0, rtol=1e-12)
    assert np.all(f0 > 0)
