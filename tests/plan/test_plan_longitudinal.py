"""The cull bounds of the plan stay honest in both ``longitudinal`` modes (the
energy-conserving M peaks at grazing, 1/v, where the paper's Gaussian peaks at 1/(β√(2π))),
and the plan names the mode."""

from __future__ import annotations

import math

import numpy as np
import pytest

from marschner_wgpu import MarschnerParams, bake
from marschner_wgpu import plan as planmod
from marschner_wgpu import reference as ref
from marschner_wgpu.lut import sampling
from marschner_wgpu.plan import bounds as planbounds

MODES = ("energy_conserving", "paper")


def _grid_angles(n=61):
    """(sin θ_i, sin θ_r, cos φ, cos θ_d) on a θ_i × θ_r × φ grid with the grazing edges."""
    th = np.concatenate([np.linspace(-0.5 * math.pi, 0.5 * math.pi, n), [1.55, -1.55]])
    ph = np.linspace(0.0, math.pi, 31)
    ti, tr, phi = (x.ravel() for x in np.meshgrid(th, th, ph, indexing="ij"))
    si, sr = np.sin(ti), np.sin(tr)
    return ti, tr, phi, np.stack([si, sr, np.cos(phi), ref.cos_theta_d_from_sines(si, sr)], -1)


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("params", [
    MarschnerParams(), MarschnerParams(sigma_a=0.0, trt="plain", beta_r_deg=0.5),
    MarschnerParams(sigma_a=5.0, beta_r_deg=20.0, alpha_r_deg=20.0),
])
@np.errstate(under="ignore")
def test_direction_free_bound_in_both_modes(params, mode):
    p = params.replace(longitudinal=mode)
    ti, tr, phi, _ = _grid_angles()
    td = 0.5 * (tr - ti)
    m = ref.longitudinal(ti, tr, p)
    n = ref.azimuthal(phi, td, p)
    s = np.minimum(m[:, :, None] * n / np.maximum(np.cos(td) ** 2,
                                                  ref.COS2_THETA_D_MIN)[:, None, None],
                   ref.S_MAX)
    for k, lobe in enumerate(planmod.LOBES):
        assert np.all(s[:, k].max(axis=0) <= planmod.lobe_radiance_bound(p, lobe) + 1e-12)


@pytest.mark.gpu
@pytest.mark.parametrize("mode", MODES)
@np.errstate(under="ignore")
def test_lut_texel_bound_covers_what_the_lut_path_draws(device, mode):
    """S_p as the shader reads a baked LUT (host bilinear sampling of the GPU texels) stays
    below ``lut_lobe_bound`` over a dense grid with the grazing edges."""
    p = MarschnerParams.from_melanin(8.0).replace(longitudinal=mode)  # black: TRT is culled
    size = 64
    arrays = bake.bake_luts(p, m_size=size, n_size=size, n_axis="cos_phi").to_numpy()
    *_, ang = _grid_angles()
    for k, lobe in enumerate(planmod.LOBES):
        w = [0.0, 0.0, 0.0]
        w[k] = 1.0
        drawn = sampling.lut_scattering(arrays, ang, lobes=w).max(axis=0)
        bound = planmod.lut_lobe_bound(p, lobe, size, "cos_phi", size)
        assert np.all(drawn <= bound), (lobe, drawn, bound)


def test_the_energy_conserving_bounds_are_not_vacuous():
    """The direction-free bound of the energy-conserving M is ≈ its grazing peak 1/v over
    √COS2_THETA_D_MIN (S ∝ 1/cos θ_d), no looser; for the default lobes below the paper's."""
    ec = MarschnerParams()
    for k, v in enumerate(ec.variances):
        peak = 1.0 / (v * -math.expm1(-2.0 / v)) / math.sqrt(ref.COS2_THETA_D_MIN)
        got = planbounds._m_over_cos2_max(ec, k)
        assert peak * 0.99 <= got <= peak * 1.01
        assert got <= planbounds._m_over_cos2_max(ec.replace(longitudinal="paper"), k)
