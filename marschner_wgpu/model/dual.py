"""Dual scattering [Z08]: the float64 reference of the multiple-scattering approximation.

Every function here has a WGSL twin ``mw_dual_<name>`` in ``wgsl/mw_dual.wgsl`` with the same
arguments, guards (``GUARDS``) and constants; the derivation of the factors in the project's
convention (L_o = S·E·cos θ_i) is in ``docs/model.md``, "Multiple scattering".

Per incident inclination θ (and per colour channel) the table holds, from the project's own
single-fibre S (``reference.scattering``, the same M as the single scattering):

- ā_f(θ), ā_b(θ): S integrated over the front (|φ| > π/2) and back (|φ| < π/2) hemispheres with
  the furnace measure cos²θ_r dθ_r dφ ([SPEC] §3.1), so that ā_f + ā_b = ρ(θ) of
  ``bench/furnace.py``;
- ᾱ_f, β̄_f, ᾱ_b, β̄_b: each lobe's shift α_p and width β_p (θ_h units, [M03] Table 1) weighted
  by that lobe's share of ā_f or ā_b;
- Ā_b, Δ̄_b, σ̄_b: the local backscatter's energy, shift and width [Z08] eqs. 14–17
  (``dual_backscatter``);
- N_p^G(θ_d): N_p averaged over the forward half φ ∈ [π/2, π] ([Z08] §4.2), read at θ = θ_d.

``dual_response`` evaluates the fibre response with multiple scattering at a shading point.

References
----------
[Z08] Zinke, Yuksel, Weber, Keyser, "Dual Scattering Approximation for Fast Multiple
      Scattering in Hair", SIGGRAPH 2008.
[S10] Sadeghi, Pritchett, Jensen, Tamstorf, "An Artist Friendly Hair Shading System" /
      "Efficient Implementation of the Dual Scattering Model in RenderMan" (Disney, 2010).
[SPEC] ``../shared/MODEL-SPEC.md`` §13.
"""

from __future__ import annotations

import math

import numpy as np

from marschner_wgpu.model import reference as ref
from marschner_wgpu.model.params import MarschnerParams

__all__ = [
    "DENSITY_BACK",
    "DENSITY_FORWARD",
    "DUAL_PHI",
    "DUAL_ROWS",
    "DUAL_SIZE",
    "DUAL_THETA_R",
    "GUARDS",
    "dual_backscatter",
    "dual_environment",
    "dual_forward_spread",
    "dual_longitudinal",
    "dual_response",
    "dual_rows_at",
    "dual_table",
    "dual_texel_centers",
]

#: Density factors of [Z08] §4.1/§4.3: d_f scales the forward-scattered (global) light, d_b
#: the local backscatter. [Z08] found ≈ 0.7 for its references; here d_f = 0.3 is calibrated
#: against Mitsuba 3's full path tracing of the default head (30k strands, melanin 0.3 / 1.3 /
#: 8: ``marschner-wgpu bench pathtrace``; 0.7 gave 1.76× the reference's radiance for blond,
#: 0.3 gives 1.12–1.15×), because this project's n is the expected strand count of the deep
#: maps with Poisson weights, not [Z08]'s count, and the factor does not carry over
#: (docs/model.md). d_b keeps [Z08]'s 0.7 (the unshadowed backscatter is ≤ 18 % of S).
DENSITY_FORWARD = 0.3
DENSITY_BACK = 0.7
#: θ texels of ``lut_dual`` (columns; centres on the end points, θ = π(i/(W − 1) − ½) as the
#: M LUT's θ axis).
DUAL_SIZE = 64
#: Midpoints in θ_r over [−π/2, π/2] and in φ over [0, π] (half back, half front) of the
#: per-θ integrals; the WGSL bake uses the same (MW_DUAL_THETA_R, MW_DUAL_PHI). At the
#: defaults the sum ā_f + ā_b is within 1e-2 of the furnace's 241 × 180 ρ (tests/model).
DUAL_THETA_R = 96
DUAL_PHI = 48
#: Rows of ``lut_dual`` (one rgb quantity per row, alpha 0), in order.
DUAL_ROWS = ("a_f", "a_b", "A_b", "delta_b", "sigma_b", "beta_f", "NG_R", "NG_TT", "NG_TRT")

# Numerical guards (WGSL: MW_<NAME> in mw_dual.wgsl), each tested at its edge
# (tests/model/test_dual.py).
#: Floor on 1 − ā_f² in the geometric series of Ā_b and Δ̄_b [Z08] eqs. 14–16: a white,
#: forward-dominant fibre has ā_f → 1 and the series 1/(1 − ā_f²)³ diverges (and "paper" M,
#: whose ā_f + ā_b ≈ 2, would make it negative). 0.05 caps the terms at ā_f ≥ 0.975 (a
#: white fibre of the defaults has ā_f(0) = 0.89, blond (melanin 0.3) 0.71: only unphysical
#: inputs reach it).
DUAL_ONE_MINUS_AF2_MIN = 0.05
#: Floor on the weight sums Σ_p a_p (lobe-weighted α, β) and ā_b + ā_b³ (σ̄_b): a black
#: fibre's ā → 0 gives 0/0; with the floor the averages fall to 0 where their weights vanish
#: (and every term they enter is multiplied by an ā of the same size).
DUAL_ATTENUATION_MIN = 1.0e-8
#: Floor on x = n·ā_f in the mean number of forward events given at least one,
#: x/(1 − e^(−x)) (→ 1 as x → 0; 0/0 at x = 0 without the floor).
DUAL_STRANDS_MIN = 1.0e-4

GUARDS: dict[str, float] = {
    "DUAL_ONE_MINUS_AF2_MIN": DUAL_ONE_MINUS_AF2_MIN,
    "DUAL_ATTENUATION_MIN": DUAL_ATTENUATION_MIN,
    "DUAL_STRANDS_MIN": DUAL_STRANDS_MIN,
}


def dual_texel_centers(n: int = DUAL_SIZE) -> np.ndarray:
    """θ of the ``lut_dual`` columns: π(i/(n − 1) − ½) (the M LUT's θ axis)."""
    return math.pi * (np.arange(n) / (n - 1) - 0.5)


def dual_longitudinal(theta_i, theta_r, alpha, beta, paper: bool):
    """The project's longitudinal function of one lobe per channel, (..., 3): shift ``alpha``
    and width ``beta`` (θ_h units, radians, (..., 3) each), in the single scattering's mode
    (``reference.longitudinal``: "paper" g(β; θ_h − α); else [D11] with v = (2β)² at the
    tilted θ_i, times √max(cos²θ_d, COS2_THETA_D_MIN)). With (α_p, β_p) it is M_p exactly."""
    ti = np.asarray(theta_i, dtype=np.float64)[..., None]
    tr = np.asarray(theta_r, dtype=np.float64)[..., None]
    alpha = np.asarray(alpha, dtype=np.float64)
    beta = np.asarray(beta, dtype=np.float64)
    with np.errstate(under="ignore"):
        if paper:
            return ref.gaussian(beta, 0.5 * (ti + tr) - alpha)
        cos_d = np.cos(0.5 * (tr - ti))
        fold = np.sqrt(np.maximum(cos_d * cos_d, ref.COS2_THETA_D_MIN))
        return ref.longitudinal_deon(ref.tilt_inclination(ti, 2.0 * alpha), tr,
                                     4.0 * beta * beta) * fold


def _lobe_grids(theta: float, params: MarschnerParams, n_theta_r: int, n_phi: int):
    """(S_p (n_r, n_phi, 3 lobes, C), S (n_r, n_phi, C), weights (n_r, n_phi), φ) at θ_i."""
    theta_r = (np.arange(n_theta_r) + 0.5) * (math.pi / n_theta_r) - 0.5 * math.pi
    phi = (np.arange(n_phi) + 0.5) * (math.pi / n_phi)
    w = (np.cos(theta_r) ** 2 * (math.pi / n_theta_r))[:, None] * np.full(
        n_phi, 2.0 * math.pi / n_phi)
    ti = np.full(theta_r.shape, theta)
    with np.errstate(under="ignore"):
        m = ref.longitudinal(ti, theta_r, params)  # (n_r, 3)
        theta_d = 0.5 * (theta_r - theta)
        n = ref.azimuthal(phi[None, :], theta_d[:, None], params)  # (n_r, n_phi, 3, C)
        cos2 = np.maximum(np.cos(theta_d) ** 2, ref.COS2_THETA_D_MIN)[:, None, None, None]
        sp = m[:, None, :, None] * n / cos2  # below 1e-308 (tiny β, huge σ_a): 0, as in f32
    s = np.minimum(np.sum(sp, axis=-2), ref.S_MAX)
    return sp, s, w, phi


def dual_backscatter(a_f, a_b, alpha_f, alpha_b, beta_f, beta_b, d_b=DENSITY_BACK):
    """(Ā_b, Δ̄_b, σ̄_b) of the local backscatter [Z08] eqs. 14–17 ([S10] 13–17), per channel.

    Ā_b = ā_b ā_f²/(1 − ā_f²) + ā_b³ ā_f²/(1 − ā_f²)³ (one and three backward events);
    Δ̄_b = ᾱ_b (1 − 2ā_b²/(1 − ā_f²)²) + ᾱ_f (2(1 − ā_f²)² + 4ā_f²ā_b²)/(1 − ā_f²)³;
    σ̄_b = (1 + d_b ā_f²)(ā_b √(2β̄_f² + β̄_b²) + ā_b³ √(2β̄_f² + 3β̄_b²)) / (ā_b + ā_b³).
    1 − ā_f² is floored at DUAL_ONE_MINUS_AF2_MIN. The denominator of σ̄_b as printed in
    [Z08] eq. 17, ā_b + ā_b³(2β̄_f + 3β̄_b), adds an angle to a ratio; here it is the sum of
    the numerator's weights (floored at DUAL_ATTENUATION_MIN), docs/model.md.
    """
    a_f, a_b, alpha_f, alpha_b, beta_f, beta_b = (np.asarray(x, dtype=np.float64) for x in (
        a_f, a_b, alpha_f, alpha_b, beta_f, beta_b))
    af2 = a_f * a_f
    ab2 = a_b * a_b
    ab3 = ab2 * a_b
    one = np.maximum(1.0 - af2, DUAL_ONE_MINUS_AF2_MIN)
    one2 = one * one
    one3 = one2 * one
    big_a = a_b * af2 / one + ab3 * af2 / one3
    delta = alpha_b * (1.0 - 2.0 * ab2 / one2) + alpha_f * (2.0 * one2 + 4.0 * af2 * ab2) / one3
    bf2 = beta_f * beta_f
    bb2 = beta_b * beta_b
    sigma = ((1.0 + d_b * af2) * (a_b * np.sqrt(2.0 * bf2 + bb2) + ab3 * np.sqrt(2.0 * bf2
                                                                                 + 3.0 * bb2))
             / np.maximum(a_b + ab3, DUAL_ATTENUATION_MIN))
    return big_a, delta, sigma


def dual_table(params: MarschnerParams, n: int = DUAL_SIZE, *, n_theta_r: int = DUAL_THETA_R,
               n_phi: int = DUAL_PHI, d_b: float = DENSITY_BACK) -> dict[str, np.ndarray]:
    """The ``lut_dual`` quantities at the ``n`` θ texel centres, each (n, 3) (channels r, g, b;
    equal for a scalar σ_a), keyed by ``DUAL_ROWS``, plus the intermediates ``alpha_f``,
    ``alpha_b``, ``beta_b`` and ``theta`` (n,).

    The N^G rows are functions of θ_d tabulated at the same centres (θ_d = θ).
    """
    if n_phi % 2:
        raise ValueError(f"n_phi must be even (half back, half front), got {n_phi}")
    alphas = np.array(params.alphas_rad)
    betas = np.array(params.betas_rad)
    thetas = dual_texel_centers(n)
    out = {k: np.zeros((n, 3)) for k in (*DUAL_ROWS, "alpha_f", "alpha_b", "beta_b")}
    half = n_phi // 2
    phi_front = (np.arange(half) + 0.5) * (0.5 * math.pi / half) + 0.5 * math.pi
    for i, theta in enumerate(thetas):
        sp, s, w, _ = _lobe_grids(theta, params, n_theta_r, n_phi)
        c = s.shape[-1]
        wb, wf = w[:, :half, None], w[:, half:, None]
        with np.errstate(under="ignore"):  # as in _lobe_grids
            a_b = np.sum(s[:, :half] * wb, axis=(0, 1))
            a_f = np.sum(s[:, half:] * wf, axis=(0, 1))
            ab_p = np.sum(sp[:, :half] * wb[..., None], axis=(0, 1))  # (3 lobes, C)
            af_p = np.sum(sp[:, half:] * wf[..., None], axis=(0, 1))

        def weighted(values, weights):
            return (np.sum(values[:, None] * weights, axis=0)
                    / np.maximum(np.sum(weights, axis=0), DUAL_ATTENUATION_MIN))

        alpha_f, alpha_b = weighted(alphas, af_p), weighted(alphas, ab_p)
        beta_f, beta_b = weighted(betas, af_p), weighted(betas, ab_p)
        big_a, delta, sigma = dual_backscatter(a_f, a_b, alpha_f, alpha_b, beta_f, beta_b, d_b)
        with np.errstate(under="ignore"):
            ng = ref.azimuthal(phi_front, np.full(half, theta), params).mean(axis=0)  # (3, C)
        for key, val in (("a_f", a_f), ("a_b", a_b), ("A_b", big_a), ("delta_b", delta),
                         ("sigma_b", sigma), ("beta_f", beta_f), ("NG_R", ng[0]),
                         ("NG_TT", ng[1]), ("NG_TRT", ng[2]), ("alpha_f", alpha_f),
                         ("alpha_b", alpha_b), ("beta_b", beta_b)):
            out[key][i] = np.broadcast_to(val, (c,)) if c == 3 else val[0]
    out["theta"] = thetas
    return out


def dual_forward_spread(n_strands, a_f, beta_f, d_f=DENSITY_FORWARD):
    """(direct, scattered, σ̄_f²) of the light reaching a point behind ``n_strands`` expected
    strand crossings (per channel, broadcasting).

    The crossings are Poisson with mean n (the shadow maps' expected count): the unscattered
    fraction is e^(−n) (the shadow's transmittance), a crossing forward-scatters ā_f of what it
    intercepts, so E[ā_f^N] = e^(−n(1 − ā_f)) arrives in all, of which d_f (e^(−n(1 − ā_f)) −
    e^(−n)) after at least one scatter ([Z08]'s T_f = d_f ā_f^n for a fixed count). Its spread
    is σ̄_f² = k β̄_f², k = x/(1 − e^(−x)), x = n ā_f (≥ DUAL_STRANDS_MIN): the mean number of
    forward events among the paths that had one (→ 1 for n → 0, → n ā_f for large n).
    """
    n = np.maximum(np.asarray(n_strands, dtype=np.float64), 0.0)
    a_f = np.asarray(a_f, dtype=np.float64)
    direct = np.exp(-n) * np.ones_like(a_f)
    total = np.exp(-n * (1.0 - a_f))
    scattered = d_f * np.maximum(total - direct, 0.0)
    x = np.maximum(n * a_f, DUAL_STRANDS_MIN)
    k = x / -np.expm1(-x)
    return direct, scattered, k * np.asarray(beta_f, dtype=np.float64) ** 2


def dual_response(sin_theta_i, sin_theta_r, cos_theta_d, n_strands, single, at_theta_i,
                  at_theta_d, params: MarschnerParams, d_f=DENSITY_FORWARD, d_b=DENSITY_BACK):
    """The fibre response F with multiple scattering (per channel, (..., 3)): radiance =
    F·E·cos θ_i as for S.

    ``single`` is S at the point (..., 3); ``at_theta_i`` the table rows at θ_i (dict of
    (..., 3): ``a_f``, ``A_b``, ``delta_b``, ``sigma_b``, ``beta_f``), ``at_theta_d`` the N^G
    rows at θ_d (``NG_R``, ``NG_TT``, ``NG_TRT``). With direct, scattered, σ̄_f² =
    ``dual_forward_spread`` and c² = max(cos²θ_d, COS2_THETA_D_MIN):

        f_back(σ²) = Ā_b · M(θ_i, θ_r; Δ̄_b, √(σ̄_b² + σ²)) / (2π c²)     (azimuth uniform)
        S^G       = min(Σ_p M(θ_i, θ_r; α_p, √(β_p² + σ̄_f²)) N_p^G / c², S_MAX)
        F         = direct·(S + d_b f_back(0)) + scattered·(S^G + d_b f_back(σ̄_f²))

    M = ``dual_longitudinal`` (the single scattering's M). ∫∫ f_back cos²θ_r dθ_r dφ = Ā_b
    (docs/model.md derives the 1/(2π c²) and why the scattered part has no π).
    """
    si = np.clip(np.asarray(sin_theta_i, dtype=np.float64), -1.0, 1.0)
    sr = np.clip(np.asarray(sin_theta_r, dtype=np.float64), -1.0, 1.0)
    ti, tr = np.arcsin(si), np.arcsin(sr)
    cd = np.asarray(cos_theta_d, dtype=np.float64)
    c2 = np.maximum(cd * cd, ref.COS2_THETA_D_MIN)[..., None]
    paper = params.longitudinal == "paper"
    g = {k: np.asarray(v, dtype=np.float64) for k, v in {**at_theta_i, **at_theta_d}.items()}
    direct, scattered, sf2 = dual_forward_spread(np.asarray(n_strands)[..., None], g["a_f"],
                                                 g["beta_f"], d_f)
    sb2 = g["sigma_b"] ** 2

    def f_back(extra):
        return g["A_b"] * dual_longitudinal(ti, tr, g["delta_b"], np.sqrt(sb2 + extra),
                                            paper) / (2.0 * math.pi * c2)

    sg = np.zeros(np.broadcast(direct, c2).shape)
    for p, key in enumerate(("NG_R", "NG_TT", "NG_TRT")):
        a = np.full(sg.shape, params.alphas_rad[p])
        b = np.sqrt(params.betas_rad[p] ** 2 + sf2)
        sg = sg + dual_longitudinal(ti, tr, a, b, paper) * g[key]
    sg = np.minimum(sg / c2, ref.S_MAX)
    s = np.asarray(single, dtype=np.float64)
    return direct * (s + d_b * f_back(0.0)) + scattered * (sg + d_b * f_back(sf2))


def dual_environment(sky, a_f, a_b, a_b_sum, n_strands, d_b=DENSITY_BACK):
    """Radiance toward the eye from a uniform sky of radiance ``sky`` around the fibre (the
    scene's ``ambient_color``), per channel, (..., 3); the table rows are taken at θ = θ_r.

        L_env = L_sky · (ā_f + ā_b + d_b Ā_b)(θ_r) · e^(−n (1 − ā_f(θ_r)))

    By reciprocity ∫ S(ω_i → ω_r) cos θ_i dω_i over every incident direction is the fibre's
    albedo toward θ_r, ā_f + ā_b (the table's rows at θ_r); d_b Ā_b adds the local
    backscatter of the hair around the point, as for a light. The sky reaching a point inside
    the hair is attenuated as the light's forward-scattered part is, e^(−n(1 − ā_f))
    (``dual_forward_spread``'s total), with n the strand count toward the first light (0
    without shadow maps): a proxy for how deep the point sits, since the sky has no shadow map
    of its own (docs/model.md, "Environment light").
    """
    n = np.maximum(np.asarray(n_strands, dtype=np.float64), 0.0)[..., None]
    a_f = np.asarray(a_f, dtype=np.float64)
    albedo = a_f + np.asarray(a_b, dtype=np.float64) + d_b * np.asarray(a_b_sum,
                                                                          dtype=np.float64)
    return np.asarray(sky, dtype=np.float64) * albedo * np.exp(-n * (1.0 - a_f))


#: Rows read at θ_i and at θ_d by the shading point (``mw_dual_sample``).
ROWS_AT_THETA_I = ("a_f", "A_b", "delta_b", "sigma_b", "beta_f")
ROWS_AT_THETA_D = ("NG_R", "NG_TT", "NG_TRT")


def dual_rows_at(table, theta, keys=DUAL_ROWS):
    """The rows ``keys`` of ``table`` (``dual_table``) at θ (radians, any shape), linear
    between column centres and clamped at the end columns, as the shader's sampler reads
    lut_dual: {key: (..., 3)}."""
    th = np.asarray(theta, dtype=np.float64)
    return {k: np.stack([np.interp(th, table["theta"], table[k][:, c]) for c in range(3)],
                        axis=-1) for k in keys}


#: Slices of the response table along n (``dual_response_table``): texel k at
#: u = k/(K − 1), n = RESPONSE_N_HALF·u/(1 − u); the last slice is n = ∞ (F = 0).
RESPONSE_N_SLICES = 32
#: The n at u = ½ of the response table's n axis (strand crossings): half the slices lie
#: below it, where e^(−n) changes fastest.
RESPONSE_N_HALF = 4.0


def response_n_centers(k: int = RESPONSE_N_SLICES) -> np.ndarray:
    """n of the response table's slices: N_HALF·u/(1 − u), u = i/(k − 1); the last is inf."""
    u = np.arange(k, dtype=np.float64) / (k - 1)
    with np.errstate(divide="ignore"):
        return np.where(u < 1.0, RESPONSE_N_HALF * u / np.maximum(1.0 - u, 1e-300), np.inf)


def dual_response_table(table, params: MarschnerParams, n_slices: int = RESPONSE_N_SLICES):
    """The multiple-scattering response F(S = 0) (``dual_response``) on the grid of
    ``lut_dual_response`` (``entry_bake_dual_response.wgsl``), (K, W, W, 3) indexed
    [n slice, θ_r texel, θ_i texel]: θ_i and θ_r at the ``lut_dual`` texel centres
    (``table["theta"]``), n at ``response_n_centers``; the rows read from ``table`` as the
    shader reads them (``dual_rows_at``). F(n = ∞) = 0 (no direct and no scattered light).
    Clamped to ``LUT_VALUE_MAX`` as every baked LUT (the paper longitudinal at grazing θ_d)."""
    theta = np.asarray(table["theta"], dtype=np.float64)
    tr, ti = np.meshgrid(theta, theta, indexing="ij")
    at_i = dual_rows_at(table, ti, ROWS_AT_THETA_I)
    at_d = dual_rows_at(table, 0.5 * (tr - ti), ROWS_AT_THETA_D)
    out = np.zeros((n_slices, theta.size, theta.size, 3))
    zero = np.zeros(ti.shape + (3,))
    for k, n in enumerate(response_n_centers(n_slices)):
        if np.isfinite(n):
            out[k] = dual_response(np.sin(ti), np.sin(tr), np.cos(0.5 * (tr - ti)),
                                   np.full(ti.shape, n), zero, at_i, at_d, params)
    return np.minimum(out, ref.LUT_VALUE_MAX)
