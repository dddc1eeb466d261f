"""White furnace of the float64 reference (as pbrt-v4's ``Hair.WhiteFurnace``): a white
fibre (σ_a = 0) sends out what its three lobes carry, ρ(θ_i) = ∫∫ S cos²θ_r dθ_r dφ
(MODEL-SPEC §3.1; ``marschner_wgpu.bench.furnace``, whose ``python -m`` prints the table).

Measured here (241 × 180 midpoints, caustic TRT, α = 0), E₃ = what R + TT + TRT carry:

=====  =====  ======================================  ==================================
θ_i    E₃     energy_conserving, β_R 2.5 / 7.5 / 12°  paper, β_R 2.5 / 7.5 / 12°
=====  =====  ======================================  ==================================
0°     0.992  0.994 / 0.982 / 0.967                   1.985 / 1.941 / 1.877
20°    0.990  0.990 / 0.979 / 0.965                   1.977 / 1.933 / 1.868
40°    0.988  0.979 / 0.970 / 0.957                   1.953 / 1.903 / 1.832
60°    0.974  0.967 / 0.948 / 0.935                   1.923 / 1.814 / 1.720
80°    0.897  0.901 / 0.969 / 0.965                   1.694 / 1.599 / 1.580
=====  =====  ======================================  ==================================
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from marschner_wgpu import MarschnerParams
from marschner_wgpu.bench import furnace as fu

D = math.radians


def test_lobe_energy_is_the_attenuation_invariant():
    """At θ_d = 0 the Bravais indices are equal, Σ_p A_p = 1, and E₃ = 1 − E_{p≥3}; above,
    the split loses a little on its own (E₃ < 1 − E_{p≥3})."""
    p = fu.white()
    e3, rest = fu.lobe_energy(p, 0.0)
    assert e3 == pytest.approx(rest, abs=1e-6) and 0.98 < e3 < 1.0
    e3, rest = fu.lobe_energy(p, D(60.0))
    assert e3 < rest < 1.0 and rest - e3 < 0.02


def test_quadrature_has_converged():
    p = fu.white(alpha_r_deg=0.0, beta_r_deg=2.5)
    coarse = fu.furnace_rho(p, [0.0, D(60.0)])
    fine = fu.furnace_rho(p, [0.0, D(60.0)], n_theta=481, n_phi=360)
    np.testing.assert_allclose(coarse, fine, rtol=1e-3)


@pytest.mark.parametrize("beta_r", fu.BAND_BETA_DEG)
def test_energy_conserving_furnace_within_5_percent_of_the_lobes_energy(beta_r):
    """θ_i 0°…60°, β_R 2.5°…12°, α = 0: |ρ/E₃ − 1| ≤ 5 % (E₃ at the specular θ_d = θ_i)."""
    p = fu.white(alpha_r_deg=0.0, beta_r_deg=beta_r)
    assert p.longitudinal == "energy_conserving"
    rho = fu.furnace_rho(p, np.radians(fu.BAND_THETA_DEG))
    e3 = np.array([fu.lobe_energy(p, D(t))[0] for t in fu.BAND_THETA_DEG])
    ratio = rho / e3
    assert np.all(np.abs(ratio - 1.0) <= fu.BAND_TOLERANCE), dict(
        zip(fu.BAND_THETA_DEG, ratio.round(4), strict=True))


@pytest.mark.parametrize("beta_r", fu.RHO_MAX_BETA_DEG)
def test_energy_conserving_furnace_creates_no_energy(beta_r):
    """θ_i up to 80°, β_R up to 15°, α = 0: ρ ≤ 1.05."""
    p = fu.white(alpha_r_deg=0.0, beta_r_deg=beta_r)
    rho = fu.furnace_rho(p, np.radians(fu.RHO_MAX_THETA_DEG))
    assert np.all(rho <= fu.RHO_MAX), dict(zip(fu.RHO_MAX_THETA_DEG, rho.round(4),
                                               strict=True))
    assert np.all(rho >= 0.85)  # and does not lose much either


def test_the_default_tilt_and_both_trt_modes_stay_near_one():
    """With the default α_R = −7.5° each lobe sits at another θ_d, where N carries another
    energy (R gains fast past η'' = 1 at 57°): ρ ≤ 1.13 up to 60° (not M's to fix: a
    normalised M cannot bring Σ_p n_p(θ_d,p) down). The plain TRT conserves like the caustic."""
    th = np.radians([0.0, 30.0, 60.0])
    rho = fu.furnace_rho(fu.white(beta_r_deg=2.5), th)
    assert np.all((rho > 0.95) & (rho < 1.13)), rho
    plain = fu.furnace_rho(fu.white(alpha_r_deg=0.0, trt="plain"), th, n_phi=720)
    caustic = fu.furnace_rho(fu.white(alpha_r_deg=0.0), th)
    np.testing.assert_allclose(plain, caustic, rtol=0.01)


def test_paper_mode_is_about_twice_too_bright():
    """[M03] as printed: M has unit area over θ_h, area 2 over θ_r: ρ ≈ 1.9–2.1 with the
    default α_R (MODEL-SPEC §3.1: 1.91, 1.99, 2.06 at 0°, 20°, 40°)."""
    p = fu.white(longitudinal="paper")
    rho = fu.furnace_rho(p, np.radians([0.0, 20.0, 40.0]))
    np.testing.assert_allclose(rho, [1.903, 1.983, 2.053], atol=0.01)
    ec = fu.furnace_rho(p.replace(longitudinal="energy_conserving"), np.radians([0.0, 20.0,
                                                                                  40.0]))
    np.testing.assert_allclose(rho / ec, 2.0, rtol=0.06)


def test_white_keeps_the_other_parameters():
    p = fu.white(MarschnerParams(beta_r_deg=6.0), trt="plain")
    assert p.sigma_a == 0.0 and p.beta_r_deg == 6.0 and p.trt == "plain"


def test_bench_prints_the_table_for_both_modes(capsys):
    assert fu.run_bench_furnace(["--theta", "0,40", "--beta", "7.5", "--alpha", "0"]) == 0
    out = capsys.readouterr().out
    assert "longitudinal = 'energy_conserving', α_R = 0°" in out
    assert "longitudinal = 'paper', α_R = 0°" in out and "| 40° |" in out
    assert fu.run_bench_furnace(["--theta", "0", "--beta", "7.5", "--alpha", "0", "--modes",
                                 "paper", "--json"]) == 0
    import json

    (row,) = json.loads(capsys.readouterr().out)
    assert row["mode"] == "paper" and 1.8 < row["rho"] < 2.0 and row["rho_lut"] is None
    with pytest.raises(SystemExit):
        fu.run_bench_furnace(["--modes", "gaussian"])
