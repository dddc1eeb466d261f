"""The cull bounds of the effect plan: upper bounds of what a lobe can add to any output pixel,
from the parameters alone (``lobe_radiance_bound``), from the LUT's texels (``lut_lobe_bound``)
and from the lights' directions (``tt_geometric_bound``). Their derivation: ``docs/culling.md``.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np

from marschner_wgpu import vocabulary
from marschner_wgpu.model import reference as ref
from marschner_wgpu.model.params import MarschnerParams

__all__ = [
    "CULL_THRESHOLD_8BIT",
    "CULLED_MAX_8BIT_DIFF",
    "GEOMETRIC_BOUND_INTERVALS",
    "SRGB_MAX_SLOPE",
    "irradiance_bound",
    "lobe_radiance_bound",
    "lut_lobe_bound",
    "output_bound_8bit",
    "tt_geometric_bound",
    "tt_geometric_radiance",
]

#: Half an 8-bit step: a lobe whose bound on the output is below this is culled.
CULL_THRESHOLD_8BIT = 0.5
#: What a culled render may differ from the full one by, in 8-bit steps (rounding).
CULLED_MAX_8BIT_DIFF = 1
#: Largest slope of the sRGB encoding (the linear segment below 0.0031308).
SRGB_MAX_SLOPE = 12.92
#: Lobe names in channel order (``vocabulary.LOBES``).
LOBES = vocabulary.LOBES


def _transmittance_bound(sigma: np.ndarray, eta: float, absorption: str) -> np.ndarray:
    k = 1.0 - 1.0 / (eta * eta)
    with np.errstate(under="ignore"):
        if absorption == "chord":
            return np.exp(-2.0 * sigma * math.sqrt(k))
        return np.exp(-4.0 * sigma * k)


def lobe_radiance_bound(params: MarschnerParams, lobe: str) -> np.ndarray:
    """Upper bound of S_p over every direction, per colour channel (r, g, b): see docs/culling.md
    for the derivation. Multiply by Σ E_l·colour_l for radiance."""
    p = LOBES.index(vocabulary.check_choice("lobe", lobe, LOBES))
    sigma = np.asarray(params.sigma_a_rgb, dtype=np.float64)
    m_over_cos2 = _m_over_cos2_max(params, p)
    eta = params.eta
    if p == 0:
        n_max = np.full(3, 0.25)
    elif p == 1:
        c0 = math.asin(1.0 / eta)
        n_max = _transmittance_bound(sigma, eta, params.absorption) / (
            2.0 * (2.0 - 6.0 * c0 / math.pi))
    else:
        eta_t = eta
        if params.eccentricity < 1.0:
            eta_t = float(np.min(ref.eccentric_eta(eta, params.eccentricity,
                                                   np.array([0.0, math.pi / 2]))))
        t2 = _transmittance_bound(sigma, eta_t, params.absorption) ** 2
        n_max = 3.0 * t2 / (2.0 * ref.DPHI_MIN)
        if params.trt == "caustic":
            n_max = n_max + params.glint_scale * t2 * params.caustic_limit * 2.0 / (
                params.caustic_width_rad * math.sqrt(2.0 * math.pi))
    return np.minimum(ref.S_MAX, m_over_cos2 * n_max)


def _m_over_cos2_max(params: MarschnerParams, p: int) -> float:
    """sup over every direction of M_p / max(cos²θ_d, COS2_THETA_D_MIN): the paper's
    1/(β_p√(2π))/COS2_THETA_D_MIN; energy-conserving, the largest over
    ``GEOMETRIC_BOUND_INTERVALS`` θ_d intervals [a, b] of ``longitudinal_bound`` on [a, b]
    over max(cos²b, COS2_THETA_D_MIN) (≈ peak/√COS2_THETA_D_MIN: S ∝ 1/cos θ_d there)."""
    if params.longitudinal == "paper":
        m_max = 1.0 / (params.betas_rad[p] * math.sqrt(2.0 * math.pi))
        return m_max / ref.COS2_THETA_D_MIN
    edges = np.linspace(0.0, 0.5 * math.pi, GEOMETRIC_BOUND_INTERVALS + 1)
    a, b = edges[:-1], edges[1:]
    m = ref.longitudinal_bound(params, 0.0, 0.5 * math.pi, a, b)[:, p]
    return float(np.max(m / np.maximum(np.cos(b) ** 2, ref.COS2_THETA_D_MIN)))


#: Relative slack on the CPU texel values when they stand for the GPU LUT's: the bake matches
#: the float64 bake to 1e-3 relative (rgba32float; tests/bake/test_bake.py, 1.5e-3 at a few
#: total-reflection texels) and f16 storage adds 2^-11; 4e-3 covers both.
LUT_BOUND_REL_SLACK = 4.0e-3
#: Absolute slack: the tests' absolute tolerance below 1e-3 of a channel's maximum (times that
#: maximum) plus f16's subnormal spacing (6e-8).
LUT_BOUND_ABS_SLACK = 1.0e-3
F16_SUBNORMAL_STEP = 6.0e-8
#: Slack on the M texel reach in θ: the shader's θ = asin(sin θ) in f32 is off by ≤ √(2·6e-8)
#: ≈ 3.5e-4 rad next to ±90° (f32 sin θ spacing), far less elsewhere.
LUT_ANGLE_SLACK = 1.0e-3
#: The tighter LUT bound costs a CPU evaluation of the N LUT (≈ 0.2 s at 256², cached by
#: parameters); it is only tried for TT and TRT (R's direction-free bound N_R ≤ ¼ is already
#: close) and only when their direction-free bound is below this many 8-bit steps (lighter
#: hair is far above the cull threshold either way). A cost heuristic only: either bound is an
#: honest upper bound.
LUT_BOUND_TRY_BELOW_8BIT = 1.0e6


@functools.lru_cache(maxsize=16)
def _n_texels(params: MarschnerParams, size: int, n_axis: str) -> dict[str, np.ndarray]:
    from marschner_wgpu.lut import bake_n_numpy

    return bake_n_numpy(params, size, 1, n_axis)


def lut_lobe_bound(params: MarschnerParams, lobe: str, n_size: int, n_axis: str,
                   m_size: int | None = None) -> np.ndarray:
    """Upper bound of S_p as the LUT path renders it, per colour channel (r, g, b).

    The renderer samples M and N with clamp-to-edge bilinear (or nearest) filtering, a convex
    combination of texels, and divides by max(cos²θ_d, COS2_THETA_D_MIN) with the exact cos θ_d
    that also picks the N rows: row j is read only for cos θ_d within one row spacing,
    1/(H − 1), of its centre c_j (docs/lut-format.md). So
    S_p ≤ M_p,peak · max_j [max_i N_p[j, i] / max((c_j − 1/(H − 1))₊², COS2_THETA_D_MIN)], with
    N from the float64 texel values (``lut.bake_n_numpy``, no supersampling) widened by
    ``LUT_BOUND_REL_SLACK`` and ``LUT_BOUND_ABS_SLACK`` to stand for the GPU's texels. M's
    texels are samples of a Gaussian, so its peak 1/(β_p√(2π)) bounds them ("paper"); the
    energy-conserving M texels are bounded row by row by ``reference.longitudinal_bound`` on
    the θ_d of the row widened by one M texel (π/2 − asin(1 − 2/W_m), the widest in θ: a
    filtered M read comes from texels that close), with the same relative slack.
    """
    from marschner_wgpu.lut import texel_centers_unsigned

    p = LOBES.index(vocabulary.check_choice("lobe", lobe, LOBES))
    n = _n_texels(params, n_size, n_axis)
    key = ("N_R", "N_TT", "N_TRT")[p]
    tex = np.asarray(n[key], dtype=np.float64)
    if tex.ndim == 2:
        tex = tex[..., None]
    tex = np.broadcast_to(tex, tex.shape[:2] + (3,)) if tex.shape[-1] == 1 else tex
    chan_max = tex.max(axis=(0, 1))
    row_max = tex.max(axis=1) * (1.0 + LUT_BOUND_REL_SLACK) + (
        LUT_BOUND_ABS_SLACK * chan_max + F16_SUBNORMAL_STEP)
    c = texel_centers_unsigned(tex.shape[0])
    lo = np.maximum(c - 1.0 / (tex.shape[0] - 1), 0.0)  # one row spacing
    inv = 1.0 / np.maximum(lo * lo, ref.COS2_THETA_D_MIN)
    if params.longitudinal == "paper":
        m_peak = 1.0 / (params.betas_rad[p] * math.sqrt(2.0 * math.pi))
        return np.minimum(ref.S_MAX, m_peak * (row_max * inv[:, None]).max(axis=0))
    m_w = vocabulary.DEFAULT_LUT_SIZE if m_size is None else m_size
    d_m = 0.5 * math.pi - math.asin(1.0 - 2.0 / m_w)
    hi = np.minimum(c + 1.0 / tex.shape[0], 1.0)
    d_lo = np.maximum(np.arccos(hi) - d_m, 0.0)
    d_hi = np.minimum(np.arccos(lo) + d_m, 0.5 * math.pi)
    m_row = ref.longitudinal_bound(params, 0.0, 0.5 * math.pi, d_lo, d_hi)[:, p] * (
        1.0 + LUT_BOUND_REL_SLACK)
    return np.minimum(ref.S_MAX, (m_row[:, None] * row_max * inv[:, None]).max(axis=0))


#: θ_d intervals of the geometric TT bound's sweep over [0, π/2].
GEOMETRIC_BOUND_INTERVALS = 2048


def _bravais_perp(eta: float, theta_d: np.ndarray) -> np.ndarray:
    return ref.bravais_indices(eta, np.cos(theta_d))[..., 0]


def tt_geometric_bound(params: MarschnerParams, kappa: float, *,
                       lut: tuple[int, int, str] | None = None) -> np.ndarray:
    """Upper bound of S_TT·cos θ_i, per colour channel, over every tangent and every view
    direction V whose L·V ≥ ``kappa`` (the light's cosine to the farthest view direction).

    With θ_i = θ_h − θ_d, θ_r = θ_h + θ_d: L·V = sin²θ_h − sin²θ_d + (cos²θ_h − sin²θ_d)·cos φ.
    N_TT = 0 unless |φ| ≥ 2c, c = asin(1/η'), i.e. cos φ ≤ C = cos 2c = 1 − 2/η'², and
    cos²θ_h − sin²θ_d = cos θ_i cos θ_r ≥ 0, so TT needs
    sin²θ_h ≥ (κ − C + sin²θ_d (1 + C)) / (1 − C): with the light near the camera only
    |θ_h| near 90° remain, where M_TT(θ_h) = g(β_TT; θ_h − α_TT) vanishes (the
    energy-conserving M_TT too: ``reference.longitudinal_bound`` on the (θ_h, θ_d) cell).
    The sweep over θ_d in ``GEOMETRIC_BOUND_INTERVALS`` intervals [a, b] uses only monotone
    pieces (η', hence C, grows with θ_d; T_max and 1/(2 − 6c/π) shrink; 1/cos² grows), each
    taken at the end that makes it larger, so every interval's figure bounds its whole
    interval. N_TT ≤ T_max/(2(2 − 6c/π)) as in ``lobe_radiance_bound``; |θ_h| ≤ π/2 − θ_d.

    ``lut`` = (M size, N size, N axis) bounds what the LUT path draws instead: a filtered
    lookup reads texels up to one spacing away (docs/lut-format.md: n texels, n − 1 spacings),
    so the TT edge is widened by one N column (2/(W − 1) in cos φ, π/(W − 1) in φ) and one
    N row (1/(H − 1) in cos θ_d), θ_h by one M texel in θ (π/(W_m − 1), plus
    ``LUT_ANGLE_SLACK`` for the f32 θ the shader computes), and N by the bake's
    tolerance (``LUT_BOUND_REL_SLACK``,
    ``LUT_BOUND_ABS_SLACK``).
    """
    eta = params.eta
    sigma = np.asarray(params.sigma_a_rgb, dtype=np.float64)
    beta = params.betas_rad[1]
    alpha = params.alphas_rad[1]
    k = GEOMETRIC_BOUND_INTERVALS
    edges = np.linspace(0.0, 0.5 * math.pi, k + 1)
    a, b = edges[:-1], edges[1:]
    if lut is None:
        t_lo, t_hi, d_m, widen_col = a, b, 0.0, None
    else:
        m_size, n_size, n_axis = lut
        t_lo = np.arccos(np.minimum(np.cos(a) + 1.0 / (n_size - 1), 1.0))
        t_hi = np.arccos(np.maximum(np.cos(b) - 1.0 / (n_size - 1), 0.0))
        d_m = math.pi / (m_size - 1) + LUT_ANGLE_SLACK
        widen_col = (n_axis, n_size)

    def big_c(theta: np.ndarray) -> np.ndarray:
        ep = _bravais_perp(eta, theta)
        c = np.arcsin(np.minimum(1.0 / ep, 1.0))
        if widen_col is None:
            return np.cos(2.0 * c)
        axis, n = widen_col
        if axis == "phi":
            return np.cos(np.maximum(2.0 * c - math.pi / (n - 1), 0.0))
        return np.minimum(np.cos(2.0 * c) + 2.0 / (n - 1), 1.0)

    c_lo, c_hi = big_c(t_lo), big_c(t_hi)  # C is non-decreasing in θ_d
    # TT at some θ_d of the interval needs s·(1 − C(θ_d)) ≥ RHS(θ_d); every such s also meets
    # s·D ≥ RHS_min with D = 1 − C_lo (the largest 1 − C) and RHS_min the smallest RHS.
    rhs = kappa - c_hi + np.sin(t_lo) ** 2 * (1.0 + c_lo)
    denom = 1.0 - c_lo
    constrained = rhs > 0.0
    s_lo = np.where(constrained & (denom > 0.0), rhs / np.where(denom > 0.0, denom, 1.0), 0.0)
    h_lo = np.arcsin(np.sqrt(np.clip(s_lo, 0.0, 1.0)))
    h_hi = 0.5 * math.pi - a
    feasible = ~constrained | ((denom > 0.0) & (s_lo <= 1.0))
    feasible &= h_lo <= h_hi
    h_lo = np.maximum(h_lo - d_m, 0.0)
    h_hi = h_hi + d_m
    # max of the unimodal M_TT(θ_h) over [h_lo, h_hi] ∪ [−h_hi, −h_lo]: nearest point to α
    near_pos = np.clip(alpha, h_lo, h_hi)
    near_neg = np.clip(alpha, -h_hi, -h_lo)
    dist = np.minimum(np.abs(near_pos - alpha), np.abs(near_neg - alpha))
    with np.errstate(under="ignore"):
        m_max = np.exp(-(dist * dist) / (2.0 * beta * beta)) / (beta * math.sqrt(2.0 * math.pi))
    if params.longitudinal != "paper":  # d'Eon's M: bounded on the (θ_h, θ_d) cell
        with np.errstate(under="ignore"):
            m_max = ref.longitudinal_bound(params, np.minimum(h_lo, h_hi), h_hi,
                                           np.maximum(t_lo - d_m, 0.0),
                                           np.minimum(t_hi + d_m, 0.5 * math.pi))[:, 1]
    # N_TT ≤ T_max/(2(2 − 6c/π)), largest at the interval's smallest θ_d
    ep = _bravais_perp(eta, t_lo)
    c = np.arcsin(np.minimum(1.0 / ep, 1.0))
    sap = ref.sigma_a_prime(sigma[None, :], eta, np.cos(t_lo)[:, None])
    k2 = np.sqrt(1.0 - 1.0 / (ep * ep))[:, None]
    with np.errstate(under="ignore"):
        t_max = (np.exp(-2.0 * sap * k2) if params.absorption == "chord"
                 else np.exp(-4.0 * sap * k2 * k2))
    n_max = t_max / (2.0 * (2.0 - 6.0 * c / math.pi))[:, None]
    if lut is not None:
        n_top = n_max.max(axis=0)
        n_max = n_max * (1.0 + LUT_BOUND_REL_SLACK) + (LUT_BOUND_ABS_SLACK * n_top
                                                       + F16_SUBNORMAL_STEP)
    inv = 1.0 / np.maximum(np.cos(b) ** 2, ref.COS2_THETA_D_MIN)
    with np.errstate(under="ignore"):
        s = np.where(feasible[:, None], m_max[:, None] * n_max * inv[:, None], 0.0)
    return np.minimum(ref.S_MAX, s.max(axis=0))


def _view_cone(scene: Any, hair_bounds: tuple[Any, Any] | None
               ) -> tuple[np.ndarray, float] | None:
    """(unit axis, half-angle) of a cone holding every direction from the hair to the eye."""
    if hair_bounds is None:
        return None
    lo, hi = (np.asarray(x, dtype=np.float64) for x in hair_bounds)
    centre = 0.5 * (lo + hi)
    radius = 0.5 * float(np.linalg.norm(hi - lo))
    to_eye = np.asarray(scene.camera.eye, dtype=np.float64) - centre
    d = float(np.linalg.norm(to_eye))
    if d <= radius or d == 0.0:
        return None
    return to_eye / d, math.asin(radius / d)


def tt_geometric_radiance(scene: Any, params: MarschnerParams,
                           hair_bounds: tuple[Any, Any] | None,
                           lut: tuple[int, int, str] | None) -> np.ndarray | None:
    """Σ_l E_l·colour_l·tt_geometric_bound(κ_l), or None when it does not apply (a point
    light, no hair bounds, the eye inside them)."""
    cone = _view_cone(scene, hair_bounds)
    if cone is None or any(light.type != "directional" for light in scene.lights):
        return None
    axis, half = cone
    total = np.zeros(3)
    for light in scene.lights:
        L = np.asarray(light.direction, dtype=np.float64)
        L = L / np.linalg.norm(L)
        angle = math.acos(max(-1.0, min(1.0, float(L @ axis))))
        kappa = math.cos(min(math.pi, angle + half))
        total += (np.asarray(light.color, dtype=np.float64) * light.intensity
                  * tt_geometric_bound(params, kappa, lut=lut))
    return total


def irradiance_bound(scene: Any, hair_bounds: tuple[np.ndarray, np.ndarray] | None
                      ) -> np.ndarray:
    """Σ_l E_l·colour_l per channel, an upper bound over all hair points."""
    total = np.zeros(3)
    for light in scene.lights:
        col = np.asarray(light.color, dtype=np.float64) * light.intensity
        if light.type == "directional":
            total += col
            continue
        if hair_bounds is None:
            return np.full(3, math.inf)
        lo, hi = (np.asarray(b, dtype=np.float64) for b in hair_bounds)
        pos = np.asarray(light.position, dtype=np.float64)
        d = float(np.linalg.norm(np.maximum(0.0, np.maximum(lo - pos, pos - hi))))
        if d <= 0.0:
            return np.full(3, math.inf)
        total += col / (d * d)
    return total


def output_bound_8bit(radiance: np.ndarray, exposure_scale: float) -> float:
    """Largest change of an 8-bit sRGB output value, before rounding, caused by a linear
    radiance change ``radiance`` (per channel)."""
    r = float(np.max(radiance))
    if not math.isfinite(r):
        return math.inf
    return 255.0 * SRGB_MAX_SLOPE * exposure_scale * r
