"""The effect plan: what a scene needs, decided once, before any GPU work.

``build_plan(scene)`` turns a ``Scene`` into an ``EffectPlan`` that alone decides which lobes,
LUT channels, passes and pipeline-overridable constants exist. The bake and the renderer read
the plan and decide nothing again: a lobe the plan drops is neither baked (its LUT channels
are not written, an RGB N_TRT layer is not allocated), nor compiled (its code is removed with
WGSL ``override`` constants), nor run.

Automatic culling
-----------------
With ``effects.auto_cull`` (default true), a lobe whose largest possible contribution to any
output pixel is below half an 8-bit step is dropped, and the plan records that bound. The
bound is an upper bound, derived from the parameters alone, valid for every direction
(``lobe_radiance_bound``):

- M_p ≤ 1/(β_p√(2π)) (Gaussian peak) with ``longitudinal = "paper"``; with
  ``"energy_conserving"`` M_p (d'Eon's M times max(cos θ_d, 0.1)) is bounded per θ_d interval
  by ``reference.longitudinal_bound`` (≤ 1/(v_p(1 − e^(−2/v_p))), its grazing peak, times
  max(cos θ_d, 0.1)), and each bound below sweeps θ_d so that this cos θ_d meets its 1/cos²θ_d.
- N_R = ¼|cos(φ/2)|·F ≤ ¼.
- N_TT = A cos γ/(2|φ̂'|) with one root, A ≤ T, |φ̂'| ≥ 2 − 6c₀/π, c₀ = asin(1/η); T ≤
  exp(−2σ_a√(1 − 1/η²)) ("chord", since σ_a′ ≥ σ_a and cos γ_t ≥ √(1 − 1/η′²) ≥ √(1 − 1/η²))
  or exp(−4σ_a(1 − 1/η²)) ("paper").
- N_TRT ≤ 3 roots × T²/(2·DPHI_MIN) (+ the glint, k_G·T²·Δh_M·2/(w_c√(2π)), in caustic mode),
  with η replaced by the smallest eccentric index when eccentricity < 1.
- S_p ≤ min(S_MAX, max over θ_d of M_p,max(θ_d)·N_p,max / max(cos²θ_d, COS2_THETA_D_MIN));
  radiance ≤ S_p·Σ E_l·colour_l
  (cos θ_i ≤ 1; a point light's E = I/d² with d the distance from the light to the hair's
  bounding box, unbounded — never culled — without bounds or when the light is inside them).
- The output is 255·sRGB(2^exposure · x): sRGB's slope is at most 12.92, so a radiance change
  ΔL moves the 8-bit value by at most 255·12.92·2^exposure·ΔL before rounding. The lobe is
  culled when that is below ``CULL_THRESHOLD_8BIT`` = 0.5; after rounding, a culled render
  then differs from the full render by at most 1 step (``CULLED_MAX_8BIT_DIFF``).

This direction-free bound is loose for TRT (the DPHI_MIN cap). For the LUT path a second,
tighter bound is taken from the LUT's own texel values (``lut_lobe_bound``): the renderer only
ever reads convex combinations of texels, so the largest texel of each N row, divided by the
smallest cos²θ_d that can read that row, bounds what is drawn. It culls TRT for black hair
(melanin 8) under the default light, and TT too from melanin ≈ 12.

A third bound uses the lights' directions for TT (``tt_geometric_bound``): with directional
lights and the hair's bounding box, every view direction lies in a cone around the
box-to-eye axis, so L·V ≥ κ for each light; TT needs |φ| ≥ 2c, which for L·V near 1 leaves only
|θ_h| near 90°, where M_TT vanishes. It culls TT when every light is on the camera's side of the
hair (the default scene's key light), for the analytic path exactly and for the LUT path with
the TT edge, the rows and θ_h widened by one texel. All bounds are honest; the plan keeps the
smallest and says which (``Culled.reason``).
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
from typing import Any

import numpy as np

from marschner_wgpu import vocabulary
from marschner_wgpu.model import reference as ref
from marschner_wgpu.model.dual import DUAL_PHI, DUAL_ROWS, DUAL_THETA_R
from marschner_wgpu.model.params import MarschnerParams
from marschner_wgpu.plan.multiple import plan_multiple_scattering
from marschner_wgpu.plan.primitive import plan_primitive
from marschner_wgpu.plan.evaluation import plan_dual_response, plan_evaluation
from marschner_wgpu.plan.shadows import plan_shadows, plan_transparency

__all__ = [
    "CULL_THRESHOLD_8BIT",
    "CULLED_MAX_8BIT_DIFF",
    "SRGB_MAX_SLOPE",
    "Culled",
    "Decision",
    "EffectPlan",
    "build_plan",
    "lobe_radiance_bound",
    "SHADING_CODES",
]

#: Half an 8-bit step: a lobe whose bound on the output is below this is culled.
CULL_THRESHOLD_8BIT = 0.5
#: What a culled render may differ from the full one by, in 8-bit steps (rounding).
CULLED_MAX_8BIT_DIFF = 1
#: Largest slope of the sRGB encoding (the linear segment below 0.0031308).
SRGB_MAX_SLOPE = 12.92
#: Lobe names in channel order (``vocabulary.LOBES``).
LOBES = vocabulary.LOBES
#: MW_SHADING override values of the hair pass (``vocabulary.SHADING_CODES``).
SHADING_CODES = vocabulary.SHADING_CODES


@dataclasses.dataclass(frozen=True)
class Decision:
    """One decision of the plan: an effect, whether it runs, and why."""

    effect: str
    enabled: bool
    reason: str


@dataclasses.dataclass(frozen=True)
class Culled:
    """An effect dropped by automatic culling, with the bound that justified it (8-bit steps)."""

    effect: str
    reason: str
    bound: float


@dataclasses.dataclass(frozen=True)
class EffectPlan:
    """Everything downstream needs to know about what runs. Built by ``build_plan``."""

    lobes: tuple[str, ...]
    requested_lobes: tuple[str, ...]
    rgb: bool
    trt_mode: str
    absorption: str
    diffuse: bool
    ambient: bool
    head_pass: bool
    msaa: int
    shading: str
    shading_rate: str
    lut_size: int
    lut_format: str
    lut_filter: str
    n_axis: str
    supersample: int
    shadows: str
    light_count: int
    passes: tuple[str, ...]
    luts: tuple[str, ...]
    constants: dict[str, dict[str, bool | int | float]]
    culled: tuple[Culled, ...]
    decisions: tuple[Decision, ...]
    params: MarschnerParams
    #: "line" or "ribbon" (plan.primitive), and the projected strand widths it was chosen by.
    primitive: str = "line"
    strand_width_px: tuple[float, float] | None = None

    @property
    def bake_lobes(self) -> tuple[str, ...]:
        """Lobes whose LUT channels are baked (none unless the shading path uses LUTs)."""
        return self.lobes if self.shading == "lut" else ()

    @property
    def needs_luts(self) -> bool:
        return bool(self.luts)

    def to_json_dict(self) -> dict[str, Any]:
        """The ``--plan-json`` document: lobes, culled, passes, luts, constants, plus the rest."""
        return {
            "lobes": list(self.lobes),
            "culled": [dataclasses.asdict(c) for c in self.culled],
            "passes": list(self.passes),
            "luts": list(self.luts),
            "constants": {k: dict(v) for k, v in self.constants.items()},
            "decisions": [dataclasses.asdict(d) for d in self.decisions],
            "rgb": self.rgb,
            "trt_mode": self.trt_mode,
            "msaa": self.msaa,
            "shading": self.shading,
            "shading_rate": self.shading_rate,
            "primitive": self.primitive,
            "strand_width_px": (None if self.strand_width_px is None
                                else list(self.strand_width_px)),
            "lut": {"size": self.lut_size, "format": self.lut_format,
                    "filter": self.lut_filter, "n_axis": self.n_axis,
                    "supersample": self.supersample},
        }

    def to_json(self) -> str:
        return json.dumps(self.to_json_dict(), indent=2, sort_keys=False)

    def explain(self) -> str:
        """The plan in words, one decision per line."""
        lines = [f"Effect plan: shading {self.shading!r} at {self.shading_rate} rate, "
                 f"{self.msaa}x MSAA, {'RGB' if self.rgb else 'single-channel'} absorption."]
        for d in self.decisions:
            lines.append(f"  {'+' if d.enabled else '-'} {d.effect}: {d.reason}")
        for c in self.culled:
            lines.append(f"  culled {c.effect}: {c.reason} (bound {c.bound:.3g} of an 8-bit "
                         "step)")
        lines.append(f"  passes: {', '.join(self.passes)}")
        lines.append(f"  LUT channels baked: {', '.join(self.luts) if self.luts else 'none'}")
        for name, consts in self.constants.items():
            items = ", ".join(f"{k}={_fmt(v)}" for k, v in consts.items())
            lines.append(f"  {name} constants: {items}")
        return "\n".join(lines)


def _fmt(v: Any) -> str:
    return str(v).lower() if isinstance(v, bool) else str(v)


# --------------------------------------------------------------------------------------------
# Bounds


def _transmittance_bound(sigma: np.ndarray, eta: float, absorption: str) -> np.ndarray:
    k = 1.0 - 1.0 / (eta * eta)
    with np.errstate(under="ignore"):
        if absorption == "chord":
            return np.exp(-2.0 * sigma * math.sqrt(k))
        return np.exp(-4.0 * sigma * k)


def lobe_radiance_bound(params: MarschnerParams, lobe: str) -> np.ndarray:
    """Upper bound of S_p over every direction, per colour channel (r, g, b): see the module
    docstring for the derivation. Multiply by Σ E_l·colour_l for radiance."""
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


def _tt_geometric_radiance(scene: Any, params: MarschnerParams,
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


def _irradiance_bound(scene: Any, hair_bounds: tuple[np.ndarray, np.ndarray] | None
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


# --------------------------------------------------------------------------------------------


def build_plan(scene: Any, *, hair_bounds: tuple[Any, Any] | None = None,
               shading: str | None = None, strand_alpha_min: float | None = None,
               radius_range: tuple[float, float] | None = None) -> EffectPlan:
    """Decide every effect of ``scene`` (a ``scene.Scene``).

    ``hair_bounds`` (min, max corners) lets point lights be bounded for culling.
    ``strand_alpha_min``: the smallest strand-point alpha of the hair model
    (``shadows.strand_alpha``); without it only ``material.opacity`` decides transparency.
    ``radius_range``: the smallest and largest point radius (``primitive.radius_range``), for
    ``render.primitive = "auto"`` (without it, or without bounds, auto draws lines).
    ``shading`` overrides ``scene.render.shading``; it also accepts ``"flat"`` (a flat-colour
    baseline, used by the benchmarks).
    """
    params: MarschnerParams = scene.material.params
    r = scene.render
    fx = scene.effects
    shading = shading or r.shading
    shading = vocabulary.check_choice("shading", shading, tuple(SHADING_CODES))
    decisions: list[Decision] = []
    culled: list[Culled] = []
    n_lights = len(scene.lights)
    marschner = shading in ("lut", "analytic")

    irr = _irradiance_bound(scene, hair_bounds) if n_lights else np.zeros(3)
    lobes: list[str] = []
    for lobe in LOBES:
        name = f"lobe {lobe}"
        if not marschner:
            decisions.append(Decision(name, False, f"shading {shading!r} has no Marschner "
                                                   "lobes"))
            continue
        if lobe not in fx.lobes:
            decisions.append(Decision(name, False, "not in effects.lobes"))
            continue
        if n_lights == 0:
            decisions.append(Decision(name, False, "the scene has no lights"))
            continue
        if fx.auto_cull:
            bound = output_bound_8bit(lobe_radiance_bound(params, lobe) * irr,
                                      r.exposure_scale)
            how = "direction-free"
            if (shading == "lut" and r.supersample == 1 and lobe != "R"
                    and CULL_THRESHOLD_8BIT <= bound < LUT_BOUND_TRY_BELOW_8BIT):
                lut_bound = output_bound_8bit(
                    lut_lobe_bound(params, lobe, r.lut_size, r.n_axis, r.lut_size) * irr,
                    r.exposure_scale)
                if lut_bound < bound:
                    bound, how = lut_bound, "LUT texel"
            if lobe == "TT" and bound >= CULL_THRESHOLD_8BIT and shading in ("lut",
                                                                            "analytic"):
                lut_dims = ((r.lut_size, r.lut_size, r.n_axis) if shading == "lut" else None)
                geo = _tt_geometric_radiance(scene, params, hair_bounds, lut_dims)
                if geo is not None:
                    geo_bound = output_bound_8bit(geo, r.exposure_scale)
                    if geo_bound < bound:
                        bound, how = geo_bound, "light-direction"
            if bound < CULL_THRESHOLD_8BIT:
                reason = (f"largest possible contribution {bound:.3g} of an 8-bit step "
                          f"({how} bound) is below {CULL_THRESHOLD_8BIT}")
                culled.append(Culled(name, reason, bound))
                decisions.append(Decision(name, False, "auto-culled: " + reason))
                continue
            decisions.append(Decision(name, True, f"requested; bound {bound:.3g} 8-bit steps "
                                                  "is above the cull threshold"))
        else:
            decisions.append(Decision(name, True, "requested (auto_cull off)"))
        lobes.append(lobe)

    m = scene.material
    diffuse = (fx.diffuse and n_lights > 0 and m.diffuse_strength > 0
               and max(m.diffuse_color) > 0 and shading != "flat")
    decisions.append(Decision("diffuse", diffuse, "effects.diffuse with a light, non-zero "
                              "diffuse_strength and colour" if diffuse else
                              _why_not_diffuse(fx, n_lights, m, shading)))
    ambient = fx.ambient and max(m.ambient_color) > 0 and shading != "flat"
    decisions.append(Decision("ambient", ambient, (
        "environment: a uniform sky of radiance ambient_color × the fibre's albedo toward "
        "the eye (dual table) × the forward transmittance along the first light"
        if marschner else "effects.ambient with non-zero ambient_color (Kajiya–Kay filler "
        "ambient_color·c)") if ambient else
                              ("off in effects" if not fx.ambient else
                               "ambient_color is black" if shading != "flat" else
                               "flat shading")))
    head = bool(scene.head.enabled)
    decisions.append(Decision("head pass", head, "head.enabled" if head else
                              "head.enabled = false"))
    rgb = params.rgb
    decisions.append(Decision("RGB absorption", rgb, "sigma_a is an RGB triple" if rgb else
                              "sigma_a is a scalar: single-channel N_TT/N_TRT"))
    decisions.append(Decision("MSAA", r.msaa > 1, f"render.msaa = {r.msaa}"))

    shadow = plan_shadows(scene, shading)
    decisions.append(Decision("shadows", shadow.mode != "none", shadow.reason))
    oit, oit_reason = plan_transparency(scene, strand_alpha_min)
    decisions.append(Decision("transparency", oit, oit_reason))
    prim = plan_primitive(scene, radius_range, hair_bounds)
    decisions.append(Decision("primitive", True, f"{prim.primitive}: {prim.reason}; fragments "
                              "weighted by coverage, blended by weighted blended OIT [MB13]"))
    # The hair is single-sampled (coverage is its anti-aliasing): under MSAA its depth test
    # needs a single-sample depth of the head.
    head_depth = head and r.msaa > 1

    decisions.append(Decision("longitudinal", marschner, _longitudinal_reason(params, shading)))
    uses_lut = shading == "lut" and bool(lobes)
    eccentric = shading == "analytic" and "TRT" in lobes and params.eccentricity < 1.0
    if marschner and params.eccentricity < 1.0:
        decisions.append(Decision("eccentricity", eccentric, (
            f"a = {params.eccentricity:g}: η*(φ_h) for TRT, per fragment" if eccentric else
            "lobe TRT is off" if shading == "analytic" else
            f"a = {params.eccentricity:g} ignored: the LUTs hold a round fibre (needs "
            "render.shading = 'analytic')")))
    ms = plan_multiple_scattering(fx.multiple_scattering, shading, bool(lobes), params, irr,
                                  r.exposure_scale, fx.auto_cull, output_bound_8bit,
                                  CULL_THRESHOLD_8BIT)
    decisions.append(Decision("multiple scattering", ms.enabled, ms.reason))
    if not ms.enabled and ms.bound is not None:
        culled.append(Culled("multiple scattering", ms.reason, ms.bound))
    ev = plan_evaluation(scene, shading, shadows=shadow.mode, multiple_scattering=ms.enabled,
                         diffuse=diffuse, ambient=ambient)
    decisions.append(Decision("smooth terms per vertex", ev.smooth_per_vertex, ev.reason))
    response = plan_dual_response(scene, ms.enabled)
    decisions.append(Decision("multiple scattering from a table", response.table,
                              response.reason))
    luts: list[str] = []
    if uses_lut:
        luts = [f"M_{lobe}" for lobe in lobes] + ["cos_theta_d"] + [f"N_{lobe}" for lobe in
                                                                       lobes]
    # The dual table: read by dual scattering and by the environment (ambient) term.
    dual_table = ms.enabled or (ambient and marschner)
    if dual_table:
        luts += [f"dual_{q}" for q in DUAL_ROWS]
    passes = (["bake_m", "bake_n"] if uses_lut else []) + (
        ["bake_dual"] if dual_table else []) + (
        ["bake_dual_response"] if response.table else []) + list(shadow.passes) + (
        ["head"] if head else []) + (["head_depth"] if head_depth else []) + [
        "hair_oit", "oit_composite", "tonemap"]
    lobe_consts = {f"MW_LOBE_{lobe}": lobe in lobes for lobe in LOBES}
    constants: dict[str, dict[str, bool | int | float]] = {}
    if uses_lut:
        constants["bake_m"] = dict(lobe_consts)
        constants["bake_n"] = {
            **lobe_consts,
            "MW_RGB": rgb,
            "MW_TRT_CAUSTIC": params.trt == "caustic",
            "MW_ABSORPTION_PAPER": params.absorption == "paper",
            "MW_SUPERSAMPLE": int(r.supersample),
            "MW_N_AXIS_PHI": r.n_axis == "phi",
        }
    if dual_table:
        constants["bake_dual"] = {"MW_TRT_CAUSTIC": params.trt == "caustic",
                                  "MW_ABSORPTION_PAPER": params.absorption == "paper",
                                  "MW_DUAL_THETA_R": DUAL_THETA_R, "MW_DUAL_PHI": DUAL_PHI}
    constants["hair"] = {
        "MW_SHADING": SHADING_CODES[shading],
        **lobe_consts,
        "MW_RGB": rgb,
        "MW_DIFFUSE": diffuse,
        "MW_AMBIENT": ambient,
        "MW_LIGHT_COUNT": n_lights,
        "MW_PER_VERTEX": r.shading_rate == "vertex",
        "MW_N_AXIS_PHI": uses_lut and r.n_axis == "phi",
        "MW_TRT_CAUSTIC": params.trt == "caustic",
        "MW_ABSORPTION_PAPER": params.absorption == "paper",
        "MW_ECCENTRIC": eccentric,
        **shadow.hair_constants,
        # Only when on: the WGSL default is false, and a "none" plan stays as before.
        **({"MW_MULTIPLE_SCATTERING": True} if ms.enabled else {}),
        **ev.hair_constants,
        **response.hair_constants,
    }
    constants.update(shadow.pass_constants)
    constants["hair_oit"] = dict(constants["hair"])
    return EffectPlan(
        lobes=tuple(lobes), requested_lobes=tuple(fx.lobes), rgb=rgb, trt_mode=params.trt,
        absorption=params.absorption, diffuse=diffuse, ambient=ambient, head_pass=head,
        msaa=r.msaa, shading=shading, shading_rate=r.shading_rate, lut_size=r.lut_size,
        lut_format=r.lut_format, lut_filter=r.lut_filter, n_axis=r.n_axis,
        supersample=r.supersample, shadows=shadow.mode, light_count=n_lights,
        passes=tuple(passes), luts=tuple(luts), constants=constants, culled=tuple(culled),
        decisions=tuple(decisions), params=params, primitive=prim.primitive,
        strand_width_px=prim.width_px,
    )


def _longitudinal_reason(params: MarschnerParams, shading: str) -> str:
    """Why the Marschner lobes have the brightness they have: the M of ``longitudinal``."""
    if params.longitudinal == "paper":
        what = ("paper ([M03] as printed: unit-area Gaussian over θ_h, S = Σ M N / cos²θ_d; "
                "≈ 2× the energy a white fibre intercepts)")
    else:
        what = ("energy_conserving (d'Eon 2011 M normalised over θ_r, √v = 2β_p, "
                "S = Σ M N / cos θ_d; white-fibre furnace ρ ≈ 0.93–0.99)")
    if shading not in ("lut", "analytic"):
        return f"{what}; unused: shading {shading!r} has no Marschner lobes"
    return what


def _why_not_diffuse(fx: Any, n_lights: int, m: Any, shading: str) -> str:
    if shading == "flat":
        return "flat shading"
    if not fx.diffuse:
        return "off in effects"
    if n_lights == 0:
        return "the scene has no lights"
    return "diffuse_strength or diffuse_color is zero"
