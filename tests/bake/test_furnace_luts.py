"""White furnace of the baked GPU LUTs: S reconstructed from the M and N textures as the
shader reads them (``bake_luts(...).to_numpy()`` + ``lut.sampling``, bilinear, the exact
cos θ_d), integrated as in ``tests/model/test_furnace.py`` (``bench.furnace``).

Measured (256² rgba16float, lavapipe; α = 0, ρ reference / ρ LUT): energy_conserving β_R 7.5°
0.982 / 0.982 (0°), 0.948 / 0.948 (60°), 0.969 / 0.966 (80°); paper 1.941 / 1.940 (0°),
1.599 / 1.594 (80°). The LUT's ρ is within 1 % of the reference's at every θ_i ≤ 80°
(the M axis's last texel centre is 84.9°: above it clamp-to-edge reads that texel).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from marschner_wgpu import bake
from marschner_wgpu.bench import furnace as fu

pytestmark = pytest.mark.gpu

#: ρ of the LUT path against the reference's: bilinear filtering of 256² rgba16float texels
#: (2^-11 rounding, ≈ 1e-4 interpolation error on these smooth lobes) and the clamped grazing
#: texels above 84.9° (0.8 % at θ_i = 80°, β_R = 2.5°, measured).
LUT_RHO_RTOL = 0.01
SIZE = 256


def _lut_rho(params, thetas_deg):
    arrays = bake.bake_luts(params, m_size=SIZE, n_size=SIZE).to_numpy()
    return fu.furnace_rho_lut(arrays, np.radians(thetas_deg))


@pytest.mark.parametrize("beta_r", [2.5, 7.5, 12.0])
def test_lut_furnace_within_5_percent_of_the_lobes_energy(device, beta_r):
    p = fu.white(alpha_r_deg=0.0, beta_r_deg=beta_r)
    thetas = (0.0, 20.0, 40.0, 60.0)
    rho = _lut_rho(p, thetas)
    e3 = np.array([fu.lobe_energy(p, math.radians(t))[0] for t in thetas])
    assert np.all(np.abs(rho / e3 - 1.0) <= fu.BAND_TOLERANCE), rho / e3
    np.testing.assert_allclose(rho, fu.furnace_rho(p, np.radians(thetas)), rtol=LUT_RHO_RTOL)


@pytest.mark.parametrize("beta_r", [2.5, 15.0])
def test_lut_furnace_creates_no_energy(device, beta_r):
    p = fu.white(alpha_r_deg=0.0, beta_r_deg=beta_r)
    thetas = (70.0, 80.0)
    rho = _lut_rho(p, thetas)
    assert np.all(rho <= fu.RHO_MAX), rho
    np.testing.assert_allclose(rho, fu.furnace_rho(p, np.radians(thetas)), rtol=LUT_RHO_RTOL)


def test_default_lut_follows_the_reference_and_paper_luts_are_twice_as_bright(device):
    """The default parameters (white): the LUT path gives the reference's ρ; the paper mode's
    LUTs, ≈ 2× that (both with the default α_R)."""
    thetas = (0.0, 30.0, 60.0)
    ec = fu.white()
    rho = _lut_rho(ec, thetas)
    np.testing.assert_allclose(rho, fu.furnace_rho(ec, np.radians(thetas)), rtol=LUT_RHO_RTOL)
    assert np.all((rho > 0.95) & (rho < 1.1)), rho
    paper = _lut_rho(ec.replace(longitudinal="paper"), thetas)
    np.testing.assert_allclose(paper / rho, 2.0, rtol=0.06)
