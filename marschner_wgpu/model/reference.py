"""The float64 reference of the Marschner model: the oracle every GPU path is tested against.

NumPy, vectorised, broadcasting over its array arguments. Every function here has a WGSL twin
in ``wgsl/mw_*.wgsl`` named ``mw_<name>`` with the same arguments, the same guards and the same
constants (``GUARDS`` below lists the constants; ``wgsl/mw_constants.wgsl`` holds them as
``MW_<NAME>``, and ``tests/test_wgsl_*`` hold the two together).

Conventions ([SPEC] = ``../shared/MODEL-SPEC.md``)
-------------------------------------------------
- ``T`` unit tangent root → tip; ``L``, ``V`` unit vectors toward light and eye.
- θ ∈ [−π/2, π/2] inclination from the normal plane: sin θ_i = L·T, sin θ_r = V·T.
- φ = φ_r − φ_i azimuth; φ = 0 back-scatter, φ = π forward. θ_h = (θ_i + θ_r)/2,
  θ_d = (θ_r − θ_i)/2.
- S = Σ_p M_p N_p(θ_d, φ) / max(cos²θ_d, COS2_THETA_D_MIN), clamped to S_MAX; radiance
  from a directional light of irradiance E is S·E·cos θ_i.
- M_p (``longitudinal``) by ``params.longitudinal``: "paper", g(β_p; θ_h − α_p) per radian of
  θ_h [M03]; "energy_conserving", [D11]'s M_p(θ_i − 2α_p, θ_r) times cos θ_d (floored as
  cos²θ_d is), so that S = Σ M^D11 N / cos θ_d (docs/model.md, "where the normalisation
  lives"). N_p per radian of φ.

Root solving
------------
The exit azimuth of path p is the cubic φ̂(p, γ) = (6pc/π − 2)γ − (8pc/π³)γ³ + pπ, c =
asin(1/η') [M03]. φ̂(p, −γ) ≡ −φ̂(p, γ) (mod 2π) and A(p, h) is even in h, so N_p(−φ) = N_p(φ):
every function here evaluates N_p at |φ| ∈ [0, π]. Over γ ∈ [−π/2, π/2] the range of φ̂ is
[−π, π] for p = 0, [2c, 2π − 2c] for p = 1 and lies inside [π, 3π] for p = 2, so of all the
2πk shifts of the target |φ| exactly one can land in range: k = 0 for p = 0, 1 and k = 1 for
p = 2 (``tests/test_reference.py`` checks this against a brute-force scan of every shift).
The depressed cubic is solved in closed form (hyperbolic form for one real root, trigonometric
for three) and polished by one guarded Newton step.

References
----------
[M03] Marschner et al., "Light Scattering from Human Hair Fibers", SIGGRAPH 2003.
[Z07] Zinke, erratum on the absorption path length (chord 2 cos γ_t).
[GG2] Nguyen & Donnelly, GPU Gems 2 ch. 23 (angles from dot products).
[D11] d'Eon, Francois, Hill, Letteri, Aubry, "An Energy-Conserving Hair Reflectance Model",
      EGSR 2011 (the energy-conserving M_p).
[AS]  Abramowitz & Stegun, Handbook of Mathematical Functions, 9.8.1 and 9.8.2 (I₀).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from marschner_wgpu.model.params import MarschnerParams

__all__ = [
    "GUARDS",
    "longitudinal",
    "longitudinal_bound",
    "longitudinal_deon",
    "i0_scaled",
    "tilt_inclination",
    "azimuthal",
    "azimuthal_cos",
    "scattering",
    "hair_angles",
    "half_azimuth",
    "gaussian",
    "bravais_indices",
    "fresnel",
    "transmittance",
    "attenuation",
    "phi_hat",
    "dphi_hat",
    "solve_depressed_cubic",
    "gamma_roots",
    "azimuthal_lobe",
    "trt_caustic",
    "azimuthal_trt",
    "eccentric_eta",
    "cos_theta_d_from_sines",
]

PI = math.pi
TAU = 2.0 * math.pi


def _underflow_is_zero(fn):
    """Gaussian and absorption tails underflow to 0, which is the right answer; everything
    else (overflow, invalid, divide) still raises under ``np.seterr(all="raise")``."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with np.errstate(under="ignore"):
            return fn(*args, **kwargs)

    return wrapper

# --------------------------------------------------------------------------------------------
# Numerical guards. Each is used identically in the reference, the bake and the render
# (WGSL ``MW_<NAME>`` in mw_constants.wgsl); each has a test at the edge it protects.

#: Floor on cos θ_d inside the Bravais indices. η' = √(η² − sin²θ_d)/cos θ_d diverges at
#: θ_d = 90°; with the floor η' ≤ ≈ 1.2e3 and c = asin(1/η') ≥ 8e-4, which keeps the cubic's
#: coefficients representable in f32. Affects only θ_d > 89.94°. Also the floor of cos θ_d
#: in σ_a′ = σ_a/√(1 − sin²θ_d/η²) (``sigma_a_prime``), which is σ_a/0 at θ_d = 90° when η
#: is 1 in f32 (η = 1 + 2e-16 is accepted): with it σ_a′ ≤ 1e3 σ_a.
COS_THETA_D_MIN = 1.0e-3
#: Floor on cos²θ_d in S = Σ M N / cos²θ_d ([SPEC] §2). CS used 0.2 after seeing artefacts;
#: 0.01 leaves every θ_d ≤ 84.3° exact, and S_MAX bounds what remains.
COS2_THETA_D_MIN = 1.0e-2
#: Clamp on S (per steradian-ish units of the model). Bounds the grazing-angle blow-up so an
#: HDR rgba16float target never overflows for irradiance up to 65 (65504 / 1000).
S_MAX = 1.0e3
#: ε inside the inverse square root of cos φ = (L⊥·V⊥)/√(|L⊥|²|V⊥|² + ε) ([SPEC] §1): makes
#: T ∥ L or T ∥ V give cos φ = 0 instead of 0/0. Biases cos φ by < 0.5 % only where
#: |L⊥|²|V⊥|² < 1e-8 (both within 0.6° of the tangent). Also the threshold of |L⊥|²|V⊥|²
#: below which the half azimuth φ_h (``half_azimuth``) is 0 (undefined azimuths).
EPS_COS_PHI = 1.0e-10
#: Floor on |dφ̂/dγ| in N_p = Σ A cos γ / (2|dφ̂/dγ|). The plain TRT has a true singularity at
#: its caustic (dφ̂/dγ = 0); the floor bounds each root's contribution by 1/(2·DPHI_MIN) = 5000
#: (below f16's 65504) and acts only within ≈ 3e-9 rad of the caustic, where it removes
#: < 1e-4 of the lobe's energy. R (|φ̂'| = 2) and TT (|φ̂'| ≥ 0.66) never reach it. Also the
#: threshold below which the Newton polish step is skipped (ill-conditioned at a double root).
DPHI_MIN = 1.0e-4
#: Smallest |P| used in the closed-form depressed-cubic solution: P → 0 (η' → 2 for TRT)
#: would give 0·∞; Newton's step removes the resulting error (≈ 1e-6 · |x|).
CUBIC_P_MIN = 1.0e-6
#: Below this |cubic coefficient| the cubic φ̂ is solved as the linear φ̂ (c → 0, grazing θ_d).
#: The COS_THETA_D_MIN floor keeps |a₃| ≥ 2.6e-4 in practice; the guard keeps the solver total.
CUBIC_A3_MIN = 1.0e-7
#: Floor on |φ̂''|/cos²γ_c in the caustic width Δh = 2√(2 w_c / |φ̂''/cos²γ_c|) [M03 §4.3]:
#: at η' → 2⁻ the curvature vanishes and Δh → ∞, so Δh = Δh_M (continuous across η' = 2).
CAUSTIC_CURVATURE_MIN = 1.0e-6
#: Fresnel denominators below this (only at γ = ±π/2 with n = 1) give reflectance 1.
FRESNEL_DEN_MIN = 1.0e-12
#: Floor on the eccentric index η* [M03 §5.2.3]: η*₁ = 2(η − 1)a² − η + 2 falls below 1 for
#: a < 1/√2, which is unphysical; the floor keeps η' > 1 there (extrapolation, documented).
ETA_STAR_MIN = 1.05
#: Largest value stored in a LUT texel, f16's largest finite value (65504): rgba16float and
#: rgba32float LUTs hold the same clamped numbers, so no texel is ever inf.
LUT_VALUE_MAX = 65504.0
#: Floor on the variance v of the energy-conserving M [D11] (``longitudinal_deon``): 1/v and
#: 2/v stay ≤ 2e5 in f32 and M ≤ 1/v ≤ 1e5. Below every v that MarschnerParams allows
#: (β_TT = 0.25° gives v = (2β)² = 7.6e-5), so it only keeps the function total.
DEON_V_MIN = 1.0e-5
#: Branch point of ``i0_scaled`` between the polynomial of [AS] 9.8.1 (|x| ≤ 3.75) and
#: the one of 9.8.2 (x ≥ 3.75): the end of 9.8.1's range. The two disagree there by 2e-8
#: relative (measured), far below f32's 6e-8 rounding, so the function is continuous to f32.
I0_SERIES_MAX = 3.75

GUARDS: dict[str, float] = {
    "COS_THETA_D_MIN": COS_THETA_D_MIN,
    "COS2_THETA_D_MIN": COS2_THETA_D_MIN,
    "S_MAX": S_MAX,
    "EPS_COS_PHI": EPS_COS_PHI,
    "DPHI_MIN": DPHI_MIN,
    "CUBIC_P_MIN": CUBIC_P_MIN,
    "CUBIC_A3_MIN": CUBIC_A3_MIN,
    "CAUSTIC_CURVATURE_MIN": CAUSTIC_CURVATURE_MIN,
    "FRESNEL_DEN_MIN": FRESNEL_DEN_MIN,
    "ETA_STAR_MIN": ETA_STAR_MIN,
    "LUT_VALUE_MAX": LUT_VALUE_MAX,
    "DEON_V_MIN": DEON_V_MIN,
    "I0_SERIES_MAX": I0_SERIES_MAX,
}


# --------------------------------------------------------------------------------------------
# Safe math (WGSL: mw_math.wgsl). Clamping the argument makes rounding just outside the domain
# harmless; asin/acos go through atan2 because lavapipe's f32 asin is off by 4e-4.


def safe_sqrt(x):
    """√max(x, 0)."""
    return np.sqrt(np.maximum(x, 0.0))


def safe_asin(x):
    """asin(clamp(x, −1, 1)) = atan2(x, √(1 − x²))."""
    x = np.clip(x, -1.0, 1.0)
    return np.arctan2(x, safe_sqrt(1.0 - x * x))


def safe_acos(x):
    """acos(clamp(x, −1, 1)) = atan2(√(1 − x²), x)."""
    x = np.clip(x, -1.0, 1.0)
    return np.arctan2(safe_sqrt(1.0 - x * x), x)


def wrap_angle(x):
    """x wrapped to [−π, π]."""
    return x - TAU * np.round(x / TAU)


def smoothstep(e0, e1, x):
    """Hermite smoothstep, as WGSL's ``smoothstep``."""
    t = np.clip((x - e0) / (e1 - e0), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


# --------------------------------------------------------------------------------------------
# Angles from vectors [GG2], [SPEC] §1 (WGSL: mw_angles.wgsl)


def cos_theta_d_from_sines(sin_theta_i, sin_theta_r):
    """cos θ_d = cos((θ_r − θ_i)/2) = √((1 + cos θ_i cos θ_r + sin θ_i sin θ_r)/2)."""
    si = np.clip(sin_theta_i, -1.0, 1.0)
    sr = np.clip(sin_theta_r, -1.0, 1.0)
    ci = safe_sqrt(1.0 - si * si)
    cr = safe_sqrt(1.0 - sr * sr)
    return safe_sqrt(0.5 * (1.0 + ci * cr + si * sr))


@_underflow_is_zero
def hair_angles(light, view, tangent):
    """(sin θ_i, sin θ_r, cos φ, cos θ_d) from unit vectors L, V, T (..., 3), no inverse trig.

    cos φ = (L⊥·V⊥) / √(|L⊥|²|V⊥|² + EPS_COS_PHI), clamped to [−1, 1].
    Returns an array (..., 4).
    """
    L = np.asarray(light, dtype=np.float64)
    V = np.asarray(view, dtype=np.float64)
    T = np.asarray(tangent, dtype=np.float64)
    sin_i = np.clip(np.sum(L * T, axis=-1), -1.0, 1.0)
    sin_r = np.clip(np.sum(V * T, axis=-1), -1.0, 1.0)
    lp = L - sin_i[..., None] * T
    vp = V - sin_r[..., None] * T
    num = np.sum(lp * vp, axis=-1)
    den2 = np.sum(lp * lp, axis=-1) * np.sum(vp * vp, axis=-1)
    cos_phi = np.clip(num / np.sqrt(den2 + EPS_COS_PHI), -1.0, 1.0)
    cos_d = cos_theta_d_from_sines(sin_i, sin_r)
    return np.stack([sin_i, sin_r, cos_phi, cos_d], axis=-1)


@_underflow_is_zero
def half_azimuth(light, view, tangent, axis):
    """φ_h = (φ_i + φ_r)/2 (mod π) in the cross-section frame of major axis ``axis`` [M03
    §5.2.3], [SPEC] §8; arrays (..., 3) → (...).

    â = axis − (axis·T)T normalised, b̂ = T × â; φ_i = atan2(L·b̂, L·â), φ_r likewise for V;
    φ_h = ½ atan2(sin(φ_i + φ_r), cos(φ_i + φ_r)) from the products of the components (one
    atan2), which is (φ_i + φ_r)/2 up to a multiple of π — all that η*(φ_h) depends on
    (cos 2φ_h). 0 where |L⊥|²|V⊥|²|â|⁴ ≤ EPS_COS_PHI (an azimuth is undefined).
    """
    L = np.asarray(light, dtype=np.float64)
    V = np.asarray(view, dtype=np.float64)
    T = np.asarray(tangent, dtype=np.float64)
    A = np.asarray(axis, dtype=np.float64)
    a = A - np.sum(A * T, axis=-1, keepdims=True) * T
    ahat = a / np.sqrt(np.maximum(np.sum(a * a, axis=-1, keepdims=True), 1e-30))
    bhat = np.cross(T, ahat)
    xl, yl = np.sum(L * ahat, axis=-1), np.sum(L * bhat, axis=-1)
    xv, yv = np.sum(V * ahat, axis=-1), np.sum(V * bhat, axis=-1)
    s = yl * xv + xl * yv
    c = xl * xv - yl * yv
    return np.where(s * s + c * c > EPS_COS_PHI, 0.5 * np.arctan2(s, c), 0.0)


# --------------------------------------------------------------------------------------------
# Longitudinal term [M03 §4.1], [SPEC] §3 (WGSL: mw_marschner.wgsl)


@_underflow_is_zero
def gaussian(beta, x):
    """Unit-area Gaussian g(β; x) = exp(−x²/(2β²)) / (β√(2π)), β and x in radians."""
    beta = np.asarray(beta, dtype=np.float64)
    return np.exp(-(x * x) / (2.0 * beta * beta)) / (beta * math.sqrt(TAU))


#: [AS] 9.8.1: I₀(x) = Σ_k c_k (x/3.75)^(2k) for |x| ≤ 3.75, |ε| < 1.6e-7.
I0_SERIES = (1.0, 3.5156229, 3.0899424, 1.2067492, 0.2659732, 0.0360768, 0.0045813)
#: [AS] 9.8.2: √x e^(−x) I₀(x) = Σ_k d_k (3.75/x)^k for x ≥ 3.75, |ε| < 1.9e-7 (≤ 4.8e-7
#: relative, measured against np.i0).
I0_ASYMPTOTIC = (0.39894228, 0.01328592, 0.00225319, -0.00157565, 0.00916281, -0.02057706,
                 0.02635537, -0.01647633, 0.00392377)


def _horner(coefs, t):
    r = np.zeros_like(t)
    for c in coefs[::-1]:
        r = r * t + c
    return r


def i0_scaled(x):
    """e^(−x) I₀(x) for x ≥ 0 (negative x clamped to 0): the modified Bessel function of order
    0 scaled so that it never overflows; 1 at 0, ≈ 1/√(2πx) for large x.

    x ≤ I0_SERIES_MAX: e^(−x) Σ c_k (x/3.75)^(2k) [AS 9.8.1]; above: Σ d_k (3.75/x)^k / √x
    [AS 9.8.2]. Relative error ≤ 5e-7 for every x (measured against ``np.i0``), a 2e-8 jump at
    the branch point: one continuous function, with no exponent ever formed (it is the
    scaled I₀ that [D11]'s M needs, at a = cos θ_i cos θ_r / v up to 1/DEON_V_MIN).
    """
    x = np.maximum(np.asarray(x, dtype=np.float64), 0.0)
    t = np.minimum(x, I0_SERIES_MAX) * (1.0 / I0_SERIES_MAX)
    xl = np.maximum(x, I0_SERIES_MAX)
    series = _horner(I0_SERIES, t * t) * np.exp(-np.minimum(x, I0_SERIES_MAX))
    asymptotic = _horner(I0_ASYMPTOTIC, I0_SERIES_MAX / xl) / np.sqrt(xl)
    return np.where(x <= I0_SERIES_MAX, series, asymptotic)


def tilt_inclination(theta, shift):
    """θ − shift reflected into [−π/2, π/2]: the inclination of a direction rotated by −shift
    about the fibre's normal-plane axis, as pbrt-v4's hair BSDF rotates θ_o by the scale tilt
    and takes |cos θ_o′| (a rotation past the pole comes back down the other side).
    """
    t = np.asarray(theta, dtype=np.float64) - shift
    return np.where(t > 0.5 * PI, PI - t, np.where(t < -0.5 * PI, -PI - t, t))


@_underflow_is_zero
def longitudinal_deon(theta_i, theta_r, v):
    """[D11], the energy-conserving longitudinal term of variance v (θ in [−π/2, π/2]):

    M(θ_i, θ_r) = csch(1/v)/(2v) · exp(−sin θ_i sin θ_r / v) · I₀(cos θ_i cos θ_r / v),
    normalised over the outgoing direction: ∫ M cos θ_r dθ_r = 1 for every θ_i.

    Evaluated in the stable form of MODEL-SPEC §3 (there written as log M), a = cos θ_i cos θ_r
    / v: csch(1/v)/(2v) = e^(−1/v)/(v(1 − e^(−2/v))), and −1/v − sin θ_i sin θ_r/v + a =
    −2 sin²((θ_i + θ_r)/2)/v exactly, so

    M = [e^(−a) I₀(a)] · exp(−2 sin²((θ_i + θ_r)/2)/v) / (v (1 − e^(−2/v))),

    three factors in [0, 1], [0, 1] and (0, 1/v]: nothing overflows at any v, no difference of
    large numbers is formed, and, unlike the log form, no logarithm is needed (``i0_scaled``
    is the scaled I₀ as a value). v is floored at DEON_V_MIN; cos θ is clamped to ≥ 0.
    Peak ≈ 1/√(2πv)/cos θ_i at θ_r = −θ_i (the specular direction, [SPEC] §1), 1/v at
    |θ_i| = 90°.
    """
    ti = np.asarray(theta_i, dtype=np.float64)
    tr = np.asarray(theta_r, dtype=np.float64)
    v = np.maximum(np.asarray(v, dtype=np.float64), DEON_V_MIN)
    a = np.maximum(np.cos(ti), 0.0) * np.maximum(np.cos(tr), 0.0) / v
    s = np.sin(0.5 * (ti + tr))
    return i0_scaled(a) * np.exp(-2.0 * s * s / v) / (v * -np.expm1(-2.0 / v))


@_underflow_is_zero
def longitudinal(theta_i, theta_r, params: MarschnerParams):
    """(M_R, M_TT, M_TRT), shape (..., 3): the longitudinal factor of every lobe in
    S = Σ_p M_p N_p / max(cos²θ_d, COS2_THETA_D_MIN) (what the M LUT stores).

    - ``params.longitudinal == "paper"`` [M03]: M_p = g(β_p; θ_h − α_p) per radian of
      θ_h = (θ_i + θ_r)/2, with α, β tied to α_R, β_R by Table 1.
    - ``"energy_conserving"`` [D11]: M_p = M^D11(θ_i′, θ_r; v_p) · √max(cos²θ_d,
      COS2_THETA_D_MIN) with θ_i′ = ``tilt_inclination``(θ_i, 2α_p) (the lobe peaks at
      θ_h = α_p, as the paper's) and v_p = (2β_p)² (``params.variances``). The cos θ_d
      factor makes S = Σ M^D11 N / max(cos θ_d, √COS2_THETA_D_MIN): see docs/model.md for
      why 1/cos θ_d (the white furnace, both ways) and why it is folded into M (the LUT then
      holds all of S's (θ_i, θ_r) dependence; the shaders divide by cos²θ_d in both modes).
    """
    ti = np.asarray(theta_i, dtype=np.float64)
    tr = np.asarray(theta_r, dtype=np.float64)
    alphas = np.array(params.alphas_rad)
    if params.longitudinal == "paper":
        theta_h = 0.5 * (ti + tr)
        betas = np.array(params.betas_rad)
        return gaussian(betas, theta_h[..., None] - alphas)
    cos_d = np.cos(0.5 * (tr - ti))
    fold = np.sqrt(np.maximum(cos_d * cos_d, COS2_THETA_D_MIN))[..., None]
    tilted = tilt_inclination(ti[..., None], 2.0 * alphas)
    return longitudinal_deon(tilted, tr[..., None], np.array(params.variances)) * fold


@_underflow_is_zero
def longitudinal_bound(params: MarschnerParams, theta_h_lo, theta_h_hi, theta_d_lo,
                       theta_d_hi):
    """An upper bound of (M_R, M_TT, M_TRT) (``longitudinal``) over every direction pair with
    |θ_h| ∈ [θ_h_lo, θ_h_hi] and |θ_d| ∈ [θ_d_lo, θ_d_hi] (radians, 0 ≤ lo ≤ hi ≤ π/2;
    arrays broadcast), shape (..., 3). For the cull bounds of ``marschner_wgpu.plan``.

    - "paper": g(β_p; δ_p), δ_p the distance from α_p to ±[θ_h_lo, θ_h_hi] (exact).
    - "energy_conserving": with θ_i = θ_h − θ_d, θ_r = θ_h + θ_d, e^(−a)I₀(a) ≤ 1 and
      cos θ_d ≤ cos θ_d_lo, M_p ≤ √max(cos²θ_d_lo, ε)·exp(−2 m_p/v_p)/(v_p(1 − e^(−2/v_p))),
      m_p the least sin²((θ_i′ + θ_r)/2) in the region: sin²(θ_h − α_p) where the tilt does
      not reflect (``tilt_inclination``), cos²(θ_d + α_p) where it does (only possible when
      θ_h_hi + θ_d_hi + 2|α_p| > π/2).
    """
    h_lo, h_hi, d_lo, d_hi = (np.asarray(x, dtype=np.float64)[..., None]
                              for x in (theta_h_lo, theta_h_hi, theta_d_lo, theta_d_hi))
    alphas = np.array(params.alphas_rad)

    def nearest(lo, hi, target):  # distance from target to ±[lo, hi]
        return np.minimum(np.abs(np.clip(target, lo, hi) - target),
                          np.abs(np.clip(target, -hi, -lo) - target))

    if params.longitudinal == "paper":
        return gaussian(np.array(params.betas_rad), nearest(h_lo, h_hi, alphas))

    def least_sin2(lo, hi):  # min of sin² over [lo, hi] ⊂ (−π, π)
        inside = (lo <= 0.0) & (hi >= 0.0)
        return np.where(inside, 0.0, np.minimum(np.sin(lo) ** 2, np.sin(hi) ** 2))

    def least_cos2(lo, hi):  # min of cos² over [lo, hi] ⊂ (−3π/2, 3π/2)
        half = 0.5 * PI
        inside = ((lo <= half) & (hi >= half)) | ((lo <= -half) & (hi >= -half))
        return np.where(inside, 0.0, np.minimum(np.cos(lo) ** 2, np.cos(hi) ** 2))

    m_plain = np.minimum(least_sin2(h_lo - alphas, h_hi - alphas),
                         least_sin2(-h_hi - alphas, -h_lo - alphas))
    m_refl = np.minimum(least_cos2(d_lo + alphas, d_hi + alphas),
                        least_cos2(-d_hi + alphas, -d_lo + alphas))
    reflects = h_hi + d_hi + 2.0 * np.abs(alphas) > 0.5 * PI
    m = np.where(reflects, np.minimum(m_plain, m_refl), m_plain)
    v = np.maximum(np.array(params.variances), DEON_V_MIN)
    peak = 1.0 / (v * -np.expm1(-2.0 / v))
    fold = np.sqrt(np.maximum(np.cos(d_lo) ** 2, COS2_THETA_D_MIN))
    return fold * peak * np.exp(-2.0 * m / v)


# --------------------------------------------------------------------------------------------
# Azimuthal term [M03 §4.2–4.3], [SPEC] §4–7


@_underflow_is_zero
def bravais_indices(eta, cos_theta_d):
    """(η', η'') at θ_d: η' = √(η² − sin²θ_d)/cos θ_d, η'' = η²/η'. Returns (..., 2).

    cos θ_d is floored at COS_THETA_D_MIN (η' → ∞ as θ_d → 90°).
    """
    eta = np.asarray(eta, dtype=np.float64)
    c = np.maximum(np.asarray(cos_theta_d, dtype=np.float64), COS_THETA_D_MIN)
    c = np.minimum(c, 1.0)
    sin2 = 1.0 - c * c
    eta_perp = np.sqrt(eta * eta - sin2) / c
    eta_par = eta * eta / eta_perp
    return np.stack(np.broadcast_arrays(eta_perp, eta_par), axis=-1)


def _fresnel_component(n, cos_g, sin_g, parallel: bool):
    sin_t = sin_g / n
    tir = np.abs(sin_t) >= 1.0
    cos_t = safe_sqrt(1.0 - sin_t * sin_t)
    if parallel:
        num, den = n * cos_g - cos_t, n * cos_g + cos_t
    else:
        num, den = cos_g - n * cos_t, cos_g + n * cos_t
    bad = tir | (np.abs(den) < FRESNEL_DEN_MIN)
    r = num / np.where(bad, 1.0, den)
    return np.where(bad, 1.0, r * r)


@_underflow_is_zero
def fresnel(eta_perp, eta_par, gamma):
    """Unpolarised Fresnel reflectance with Bravais split indices [M03 §4.2]:
    F = ½[F_s(η', γ) + F_p(η'', γ)], sin γ' = sin γ / n, 1 under total internal reflection.
    """
    cos_g = np.maximum(np.cos(gamma), 0.0)
    sin_g = np.sin(gamma)
    fs = _fresnel_component(eta_perp, cos_g, sin_g, parallel=False)
    fp = _fresnel_component(eta_par, cos_g, sin_g, parallel=True)
    return 0.5 * (fs + fp)


@_underflow_is_zero
def transmittance(sigma_a_prime, cos_gamma_t, absorption: str):
    """Absorption along one internal segment [SPEC] §6.

    "chord" [Z07]: T = exp(−2σ_a′ cos γ_t); "paper" [M03]: T = exp(−2σ_a′(1 + cos 2γ_t)).
    """
    if absorption == "chord":
        path = 2.0 * cos_gamma_t
    elif absorption == "paper":
        path = 4.0 * cos_gamma_t * cos_gamma_t  # 2(1 + cos 2γ) = 4cos²γ
    else:
        raise ValueError(f"absorption must be 'chord' or 'paper', got {absorption!r}")
    return np.exp(-sigma_a_prime * path)


@_underflow_is_zero
def sigma_a_prime(sigma_a, eta, cos_theta_d):
    """σ_a′ = σ_a / cos θ_t, cos θ_t = √(1 − sin²θ_d/η²) (refracted inclination).

    cos θ_d is clamped to [COS_THETA_D_MIN, 1], as in the Bravais indices: at θ_d = 90° and
    η → 1 (η = 1 exactly once rounded to f32) cos θ_t → 0, and σ_a / 0 would be inf (0/0 for
    σ_a = 0); with the floor cos θ_t ≥ COS_THETA_D_MIN (at η = 1), so σ_a′ ≤ 1e3 σ_a.
    """
    c = np.clip(np.asarray(cos_theta_d, dtype=np.float64), COS_THETA_D_MIN, 1.0)
    sin2 = 1.0 - c * c
    cos_t = np.sqrt(1.0 - sin2 / (np.asarray(eta, np.float64) ** 2))
    return np.asarray(sigma_a, dtype=np.float64) / cos_t


@_underflow_is_zero
def attenuation(p: int, h, eta_perp, eta_par, sigma_ap, absorption: str):
    """A(p, h) [M03 eq. 8]: A(0, h) = F(η', η'', γ_i);
    A(p, h) = (1 − F(η', η'', γ_i))² F(1/η', 1/η'', γ_t)^(p−1) T(h)^p.

    ``sigma_ap`` broadcasts against ``h`` (pass a trailing colour axis on both for RGB).
    """
    h = np.clip(h, -1.0, 1.0)
    gamma_i = safe_asin(h)
    f_out = fresnel(eta_perp, eta_par, gamma_i)
    if p == 0:
        return f_out * np.ones_like(np.asarray(sigma_ap, dtype=np.float64))
    sin_gt = h / eta_perp
    gamma_t = safe_asin(sin_gt)
    cos_gt = safe_sqrt(1.0 - sin_gt * sin_gt)
    f_in = fresnel(1.0 / eta_perp, 1.0 / eta_par, gamma_t)
    t = transmittance(sigma_ap, cos_gt, absorption)
    return (1.0 - f_out) ** 2 * f_in ** (p - 1) * t**p


def phi_hat(p: int, c, gamma):
    """Cubic exit azimuth [M03 eq. 10]: φ̂ = (6pc/π − 2)γ − (8pc/π³)γ³ + pπ."""
    return (6.0 * p * c / PI - 2.0) * gamma - (8.0 * p * c / PI**3) * gamma**3 + p * PI


def dphi_hat(p: int, c, gamma):
    """dφ̂/dγ = (6pc/π − 2) − (24pc/π³)γ²."""
    return (6.0 * p * c / PI - 2.0) - (24.0 * p * c / PI**3) * gamma * gamma


@_underflow_is_zero
def solve_depressed_cubic(P, Q):
    """Real roots of x³ + Px + Q = 0, as (roots (..., 3), count (...)).

    P ≥ 0: one root, x = −2√(P/3) sinh(⅓ asinh(3Q/(2P)·√(3/P))) (stable as P → ∞, where it
    tends to the linear root −Q/P). P < 0 with |3Q/(2P)·√(−3/P)| ≤ 1: three roots,
    x_k = 2√(−P/3) cos(⅓ acos(3Q/(2P)·√(−3/P)) − 2πk/3); otherwise one,
    x = −sgn(Q) 2√(−P/3) cosh(⅓ acosh(|3Q/(2P)|·√(−3/P))). |P| is floored at CUBIC_P_MIN.
    Unused root slots hold 0.
    """
    P = np.asarray(P, dtype=np.float64)
    Q = np.asarray(Q, dtype=np.float64)
    P, Q = np.broadcast_arrays(P, Q)
    pos = P >= 0.0
    # One real root, P ≥ 0 (hyperbolic-sine form).
    Pp = np.maximum(P, CUBIC_P_MIN)
    sp = np.sqrt(Pp / 3.0)
    x_pos = -2.0 * sp * np.sinh(np.arcsinh(1.5 * Q / Pp / sp) / 3.0)
    # P < 0.
    Pn = np.minimum(P, -CUBIC_P_MIN)
    sn = np.sqrt(-Pn / 3.0)
    arg = 1.5 * Q / Pn / sn
    three = (~pos) & (np.abs(arg) <= 1.0)
    theta = safe_acos(arg) / 3.0
    x3 = np.stack([2.0 * sn * np.cos(theta - TAU * k / 3.0) for k in range(3)], axis=-1)
    x_one = -np.sign(Q) * 2.0 * sn * np.cosh(np.arccosh(np.maximum(np.abs(arg), 1.0)) / 3.0)
    roots = np.zeros(P.shape + (3,))
    roots[..., 0] = np.where(pos, x_pos, np.where(three, x3[..., 0], x_one))
    roots[..., 1] = np.where(three, x3[..., 1], 0.0)
    roots[..., 2] = np.where(three, x3[..., 2], 0.0)
    count = np.where(three, 3, 1)
    return roots, count


@_underflow_is_zero
def gamma_roots(p: int, c, phi):
    """All γ ∈ [−π/2, π/2] with φ̂(p, γ) ≡ |φ| (mod 2π): (gammas (..., 3), valid (..., 3)).

    Solves a₃γ³ + a₁γ + d = 0 with a₁ = 6pc/π − 2, a₃ = −8pc/π³ and d = pπ − |φ| − 2πk,
    k = ⌊p/2⌋ (the only shift that can land in range, see the module docstring); linear when
    |a₃| < CUBIC_A3_MIN; one Newton step where |φ̂'| ≥ DPHI_MIN.
    """
    c = np.asarray(c, dtype=np.float64)
    phi = np.abs(wrap_angle(np.asarray(phi, dtype=np.float64)))
    c, phi = np.broadcast_arrays(c, phi)
    a1 = 6.0 * p * c / PI - 2.0
    a3 = -8.0 * p * c / PI**3
    d = p * PI - phi - TAU * (p // 2)
    linear = np.abs(a3) < CUBIC_A3_MIN
    a3s = np.where(linear, -1.0, a3)
    roots, count = solve_depressed_cubic(a1 / a3s, d / a3s)
    lin_root = -d / a1  # a1 ≤ −2 + 6pc/π < 0 whenever a3 ≈ 0 (c ≈ 0)
    roots = np.where(linear[..., None], np.stack([lin_root, 0 * c, 0 * c], -1), roots)
    count = np.where(linear, 1, count)
    # One Newton step on f(γ) = a₃γ³ + a₁γ + d.
    a1e, a3e, de = a1[..., None], a3[..., None], d[..., None]
    f = a3e * roots**3 + a1e * roots + de
    df = 3.0 * a3e * roots**2 + a1e
    ok = np.abs(df) >= DPHI_MIN
    roots = roots - np.where(ok, f / np.where(ok, df, 1.0), 0.0)
    slot = np.arange(3)
    valid = (slot < count[..., None]) & (np.abs(roots) <= 0.5 * PI)
    return roots, valid


@_underflow_is_zero
def azimuthal_lobe(p: int, phi, eta_perp, eta_par, sigma_ap, absorption: str):
    """Plain N_P(p) = Σ_roots A(p, h) / |2 dφ/dh| [M03 eq. 9], as Σ A cos γ / (2|φ̂'(γ)|).

    Writing 1/|dφ/dh| as cos γ/|φ̂'| never divides by cos γ (so R at φ = π, h = −1, is 0,
    not 0/0); |φ̂'| is floored at DPHI_MIN (plain TRT caustic). ``sigma_ap`` may carry a
    trailing colour axis; the result has the broadcast shape of (phi, eta_perp) + colour.
    """
    eta_perp = np.asarray(eta_perp, dtype=np.float64)
    eta_par = np.asarray(eta_par, dtype=np.float64)
    c = safe_asin(1.0 / eta_perp)
    gammas, valid = gamma_roots(p, c, phi)  # (..., 3)
    sig = np.asarray(sigma_ap, dtype=np.float64)
    # Colour axis last: gammas (..., 3 roots, 1), sigma (..., 1, C)
    h = np.sin(gammas)[..., None]
    A = attenuation(p, h, eta_perp[..., None, None], eta_par[..., None, None],
                    sig[..., None, :], absorption)
    dph = np.maximum(np.abs(dphi_hat(p, c[..., None], gammas)), DPHI_MIN)
    w = np.where(valid, np.maximum(np.cos(gammas), 0.0) / (2.0 * dph), 0.0)
    return np.sum(A * w[..., None], axis=-2)


@_underflow_is_zero
def trt_caustic(eta_perp, params: MarschnerParams):
    """Caustic quantities of TRT [M03 §4.3], [SPEC] §7: (h_c, φ_c, Δh, t), each (...).

    η' < 2: γ_c = √((6pc/π − 2)/(24pc/π³)), p = 2; φ_c = φ̂(2, γ_c) wrapped;
    Δh = min(Δh_M, 2√(2w_c/|φ̂''(γ_c)/cos²γ_c|)); t = 1.
    η' ≥ 2: h_c = 0, φ_c = 0, Δh = Δh_M, t = 1 − smoothstep(2, 2 + Δη', η').
    """
    ep = np.asarray(eta_perp, dtype=np.float64)
    c = safe_asin(1.0 / ep)
    below = ep < 2.0
    a1 = 12.0 * c / PI - 2.0
    b3 = 48.0 * c / PI**3
    gamma_c = np.where(below, safe_sqrt(a1 / b3), 0.0)
    h_c = np.sin(gamma_c)
    phi_c = np.where(below, np.abs(wrap_angle(phi_hat(2, c, gamma_c))), 0.0)
    curv = np.abs(-(96.0 * c / PI**3) * gamma_c) / np.cos(gamma_c) ** 2
    wc = params.caustic_width_rad
    dh_c = 2.0 * np.sqrt(2.0 * wc / np.maximum(curv, CAUSTIC_CURVATURE_MIN))
    delta_h = np.where(below, np.minimum(params.caustic_limit, dh_c), params.caustic_limit)
    t = np.where(below, 1.0, 1.0 - smoothstep(2.0, 2.0 + params.caustic_fade, ep))
    return h_c, phi_c, delta_h, t


@_underflow_is_zero
def azimuthal_trt(phi, eta_perp, eta_par, sigma_ap, params: MarschnerParams):
    """N_TRT: plain N_P(2) for trt = "plain"; for "caustic", N_P(2) notched at ±φ_c plus the
    glint t·k_G·A(2, h_c)·Δh·[g(w_c; φ − φ_c) + g(w_c; φ + φ_c)] [M03 §4.3].
    Gaussians in φ are wrapped to [−π, π]. Returns (..., C).
    """
    n_p2 = azimuthal_lobe(2, phi, eta_perp, eta_par, sigma_ap, params.absorption)
    if params.trt == "plain":
        return n_p2
    phi = np.abs(wrap_angle(np.asarray(phi, dtype=np.float64)))
    h_c, phi_c, delta_h, t = trt_caustic(eta_perp, params)
    wc = params.caustic_width_rad
    ga = gaussian(wc, wrap_angle(phi - phi_c))
    gb = gaussian(wc, wrap_angle(phi + phi_c))
    g0 = gaussian(wc, 0.0)
    notch = (1.0 - t * ga / g0) * (1.0 - t * gb / g0)
    sig = np.asarray(sigma_ap, dtype=np.float64)
    a_c = attenuation(2, h_c[..., None], np.asarray(eta_perp)[..., None],
                      np.asarray(eta_par)[..., None], sig, params.absorption)
    glint = (t * params.glint_scale * delta_h * (ga + gb))[..., None] * a_c
    return n_p2 * notch[..., None] + glint


@_underflow_is_zero
def eccentric_eta(eta, eccentricity, phi_h):
    """η*(φ_h) for an elliptical fibre [M03 §5.2.3], floored at ETA_STAR_MIN:
    η*₁ = 2(η − 1)a² − η + 2, η*₂ = 2(η − 1)/a² − η + 2,
    η* = ½[(η*₁ + η*₂) + cos 2φ_h (η*₁ − η*₂)].
    """
    a2 = float(eccentricity) ** 2
    e1 = 2.0 * (eta - 1.0) * a2 - eta + 2.0
    e2 = 2.0 * (eta - 1.0) / a2 - eta + 2.0
    e = 0.5 * ((e1 + e2) + np.cos(2.0 * np.asarray(phi_h, np.float64)) * (e1 - e2))
    return np.maximum(e, ETA_STAR_MIN)


def _sigma_array(params: MarschnerParams) -> np.ndarray:
    return np.atleast_1d(np.asarray(params.sigma_a, dtype=np.float64))


@_underflow_is_zero
def azimuthal(phi, theta_d, params: MarschnerParams, phi_h=None):
    """N_p(θ_d, φ) per radian, shape (..., 3, 3): axis −2 the lobe (R, TT, TRT), axis −1 the
    colour (r, g, b). Channels are equal when σ_a is a scalar.

    ``phi_h`` (optional, radians): the half-azimuth in the fibre's cross-section frame; when
    given and eccentricity < 1, TRT uses η*(φ_h) in place of η [M03 §5.2.3]. Without it the
    fibre is treated as round (what a (cos φ, cos θ_d) LUT holds).
    """
    phi = np.asarray(phi, dtype=np.float64)
    cos_d = np.cos(np.asarray(theta_d, dtype=np.float64))
    phi, cos_d = np.broadcast_arrays(phi, cos_d)
    return azimuthal_cos(phi, cos_d, params, phi_h)


@_underflow_is_zero
def azimuthal_cos(phi, cos_d, params: MarschnerParams, phi_h=None):
    """:func:`azimuthal` at cos θ_d instead of θ_d (``phi`` and ``cos_d`` broadcast arrays):
    the twin of ``mw_azimuthal`` (which takes cos θ_d) and what the N LUT bake evaluates."""
    sigma = _sigma_array(params)
    eta = params.eta
    out = np.empty(phi.shape + (3, 3))
    bi = bravais_indices(eta, cos_d)
    ep, epp = bi[..., 0], bi[..., 1]
    sap = sigma_a_prime(sigma, eta, cos_d[..., None])  # (..., C)
    n_r = azimuthal_lobe(0, phi, ep, epp, np.zeros(1), params.absorption)[..., 0]
    n_tt = azimuthal_lobe(1, phi, ep, epp, sap, params.absorption)
    if phi_h is not None and params.eccentricity < 1.0:
        eta_s = eccentric_eta(eta, params.eccentricity, phi_h)
        bi = bravais_indices(eta_s, cos_d)
        ep, epp = bi[..., 0], bi[..., 1]
        sap = sigma_a_prime(sigma, eta_s[..., None], cos_d[..., None])
    n_trt = azimuthal_trt(phi, ep, epp, sap, params)
    out[..., 0, :] = n_r[..., None]
    out[..., 1, :] = n_tt
    out[..., 2, :] = n_trt
    return out


@_underflow_is_zero
def scattering(theta_i, theta_r, phi, params: MarschnerParams, phi_h=None):
    """S per colour, shape (..., 3): min(Σ_p M_p N_p / max(cos²θ_d, COS2_THETA_D_MIN), S_MAX)."""
    theta_i = np.asarray(theta_i, dtype=np.float64)
    theta_r = np.asarray(theta_r, dtype=np.float64)
    theta_d = 0.5 * (theta_r - theta_i)
    m = longitudinal(theta_i, theta_r, params)  # (..., 3)
    n = azimuthal(phi, theta_d, params, phi_h)  # (..., 3, 3)
    cos2 = np.cos(theta_d) ** 2
    s = np.sum(m[..., :, None] * n, axis=-2) / np.maximum(cos2, COS2_THETA_D_MIN)[..., None]
    return np.minimum(s, S_MAX)
