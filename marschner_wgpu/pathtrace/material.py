"""``MarschnerParams`` → Mitsuba 3's ``hair`` BSDF (Chiang et al. 2016 [C16]).

Mitsuba's ``hair`` is a near-field path-tracing model: one scattering event picks h from the
ray's offset across the fibre and returns R, TT, TRT and a p ≥ 3 residual. The mapping below is
what :func:`hair_bsdf` writes; rows marked *not mapped* are differences the reference keeps
(what a comparison against it measures besides rendering error).

=========================  ============================  ==========================================
``MarschnerParams``        Mitsuba ``hair``              how
=========================  ============================  ==========================================
``eta``                    ``int_ior`` / ``ext_ior``     ``int_ior = eta``, ``ext_ior = 1`` (vacuum,
                                                         as in [M03]; Mitsuba's default "air" is
                                                         1.000277)
``sigma_a`` (RGB or        ``sigma_a`` (rgb)             unchanged: both are per unit fibre radius
scalar)                                                  (Mitsuba's path length 2 cos γ_t / cos θ_t
                                                         is in radii), so the curve radius does not
                                                         change the colour; a scalar is repeated
``absorption = "chord"``   (the same)                    Mitsuba's path length is the chord
                                                         2 cos γ_t / cos θ_t, exactly "chord"
``absorption = "paper"``   *not mapped*                  T = exp(−2σ′(1 + cos 2γ_t)) of [M03] has
                                                         no Mitsuba switch; the chord is used
``alpha_r_deg`` (α_R)      ``scale_tilt``                ``scale_tilt = α_R`` on root → tip curves
                                                         (measured: R and TT land where ours do,
                                                         within ≈ 1°); TT and TRT shifts follow the
                                                         same −α/2, −3α/2 rule in both models
``beta_r_deg`` (β_R)       ``longitudinal_roughness``    Marschner's β is over θ_h = (θ_i + θ_r)/2,
                                                         so the lobe's width over θ_r is 2β; d'Eon's
                                                         M with √v = 2β_R matches it, and C16's
                                                         v_TT = v/4, v_TRT = 4v reproduce β_TT =
                                                         β_R/2, β_TRT = 2β_R. The roughness b solves
                                                         0.726 b + 0.812 b² + 3.7 b²⁰ = 2β_R (rad)
(none: N is exact)         ``azimuthal_roughness``       Marschner's N_p has no roughness; C16's
                                                         logistic of scale s(β_n) is its smoothed
                                                         stand-in. Default β_n =
                                                         :data:`DEFAULT_AZIMUTHAL_ROUGHNESS` (s =
                                                         3.6°): narrow enough that R and TT keep
                                                         their shape, wide enough that 16–64 spp
                                                         converge
``longitudinal``           *not mapped*                  Mitsuba's M is always d'Eon's energy-
(``"paper"`` M)                                          conserving one: the paper's M (unit area
                                                         over θ_h) is ≈ 2× brighter (MODEL-SPEC
                                                         §3.1); ``"energy_conserving"`` matches it
``trt = "caustic"``:       *not mapped*                  C16's TRT is the plain N_TRT smoothed by
``glint_scale``,                                         the logistic: no caustic notch, no glint
``caustic_width_deg``,                                   (k_G), no fade (Δη′), no intensity limit
``caustic_fade``,                                        (Δh_M). Near φ ≈ ±(caustic angle) our TRT
``caustic_limit``                                        is brighter; elsewhere they agree to the
                                                         roughness
``trt = "plain"``          ≈ (the same)                  our clamp of the plain TRT's singularity
                                                         vs C16's logistic smoothing
``eccentricity``           *not mapped*                  Mitsuba fibres are round (a < 1 is listed
                                                         by :func:`unmapped_differences`)
(p ≥ 3, none in ours)      (Mitsuba's residual term)     C16 adds the light of p ≥ 3 (a smooth
                                                         lobe of variance v_TRT, uniform in φ); ours
                                                         drops it. Its share of what leaves the
                                                         fibre (θ = 0, mean over h): 0.8 % white,
                                                         0.5 % blond, 0.1 % brown: negligible
1/cos²θ_d and cos θ_i      (C16 has neither)             ours: L_o = Σ M_p N_p / cos²θ_d ·
                                                         E cos θ_i; Mitsuba: L_o = Σ M_p A_p N_p · E
                                                         (pbrt's form): the forms differ by
                                                         cos θ_i / cos²θ_d, 1 at normal incidence
=========================  ============================  ==========================================

``material.diffuse_*``, ``material.ambient_color`` and ``material.opacity`` are look terms of
our renderer with no physical counterpart: the reference has no diffuse filler and no ambient
light, and its strands are opaque fibres. A parity comparison turns them off in ours.

References
----------
[C16] Chiang, Bitterli, Tappan, Burley, "A Practical and Controllable Hair and Fur Model for
      Production Path Tracing", EGSR 2016.
[M03] Marschner, Jensen, Cammarano, Worley, Hanrahan, "Light Scattering from Human Hair
      Fibers", SIGGRAPH 2003.
"""

from __future__ import annotations

import math
from typing import Any

from marschner_wgpu.model.params import MarschnerParams

__all__ = [
    "DEFAULT_AZIMUTHAL_ROUGHNESS",
    "UNMAPPED",
    "hair_bsdf",
    "logistic_scale",
    "longitudinal_roughness",
    "longitudinal_width",
    "unmapped_differences",
]

#: C16's azimuthal roughness β_n used for every reference: logistic scale s = 0.063 rad (3.6°).
DEFAULT_AZIMUTHAL_ROUGHNESS = 0.2

#: Fields of ``MarschnerParams`` whose non-default values the reference cannot reproduce.
UNMAPPED = ("absorption", "eccentricity", "glint_scale", "caustic_width_deg", "caustic_fade",
            "caustic_limit")


def longitudinal_width(b: float) -> float:
    """C16's √v (radians) for longitudinal roughness ``b`` ∈ [0, 1]:
    0.726 b + 0.812 b² + 3.7 b²⁰ (Mitsuba ``hair``, pbrt-v4)."""
    return 0.726 * b + 0.812 * b * b + 3.7 * b**20


def longitudinal_roughness(beta_r_deg: float) -> float:
    """The Mitsuba ``longitudinal_roughness`` whose R lobe has √v = 2β_R (the width over θ_r
    of Marschner's lobe of width β_R over θ_h).

    >>> round(longitudinal_roughness(7.5), 4)
    0.2756
    >>> round(longitudinal_width(longitudinal_roughness(7.5)) / math.radians(7.5), 6)
    2.0
    """
    target = 2.0 * math.radians(beta_r_deg)
    if not 0.0 < target <= longitudinal_width(1.0):
        raise ValueError(f"beta_r_deg = {beta_r_deg!r}: 2β_R must lie in (0, "
                         f"{math.degrees(longitudinal_width(1.0)):.0f}°]")
    lo, hi = 0.0, 1.0
    for _ in range(80):  # monotone on [0, 1]: bisection to double precision
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if longitudinal_width(mid) < target else (lo, mid)
    return 0.5 * (lo + hi)


def logistic_scale(azimuthal_roughness: float) -> float:
    """C16's logistic scale s (radians) for azimuthal roughness β_n.

    >>> round(logistic_scale(DEFAULT_AZIMUTHAL_ROUGHNESS), 4)
    0.0631
    """
    b = azimuthal_roughness
    return math.sqrt(math.pi / 8.0) * (0.265 * b + 1.194 * b * b + 5.372 * b**22)


def unmapped_differences(params: MarschnerParams) -> list[str]:
    """One phrase for each field of ``params`` that differs from its default and that the
    reference cannot reproduce (see the table in this module's docstring)."""
    default = MarschnerParams()
    out = [f"{name} = {getattr(params, name)!r}" for name in UNMAPPED
           if getattr(params, name) != getattr(default, name)]
    if params.trt == "caustic":
        out.append("trt = 'caustic' (C16's TRT has no caustic notch or glint)")
    if getattr(params, "longitudinal", "paper") == "paper":
        out.append("longitudinal = 'paper' (Mitsuba's M is energy-conserving: ours ≈ 2× "
                   "brighter)")
    return out


def hair_bsdf(params: MarschnerParams, *,
              azimuthal_roughness: float = DEFAULT_AZIMUTHAL_ROUGHNESS) -> dict[str, Any]:
    """The Mitsuba ``hair`` plugin's parameters for ``params``, as a plain dict
    ``{name: (xml tag, value)}`` (no Mitsuba import; :mod:`.mitsuba_scene` writes it).

    >>> d = hair_bsdf(MarschnerParams())
    >>> d["scale_tilt"], d["int_ior"], d["ext_ior"]
    (('float', -7.5), ('float', 1.55), ('float', 1.0))
    """
    if not 0.0 <= azimuthal_roughness <= 1.0:
        raise ValueError(f"azimuthal_roughness = {azimuthal_roughness!r}: expected [0, 1]")
    return {
        "int_ior": ("float", float(params.eta)),
        "ext_ior": ("float", 1.0),
        "longitudinal_roughness": ("float", longitudinal_roughness(params.beta_r_deg)),
        "azimuthal_roughness": ("float", float(azimuthal_roughness)),
        "scale_tilt": ("float", float(params.alpha_r_deg)),
        "sigma_a": ("rgb", tuple(float(s) for s in params.sigma_a_rgb)),
    }
