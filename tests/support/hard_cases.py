"""The numerically hard cases of MODEL-SPEC §12, one named case each, shared by every level.

A case gives parameters and direction triples (L, V, T), unit vectors as the shader sees them
(some deliberately a rounding step longer than 1). ``tests/test_hard_cases.py`` checks each case
at the reference, the WGSL functions, the baked LUTs and the render paths.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from marschner_wgpu import MarschnerParams

ETA = 1.55
#: θ_d at which η' = 2 for η = 1.55: cos²θ_d = (η² − 1)/3.
THETA_D_ETA2 = math.acos(math.sqrt((ETA**2 - 1) / 3))
#: θ_d above which η'' < 1 (η = 1.55): η'' = η²/η' = 1.
THETA_D_ETA2_PAR = math.acos(math.sqrt((ETA**2 - 1) / (ETA**4 - 1)))


def _dir(theta: float, phi: float) -> np.ndarray:
    """Unit vector at inclination θ from the normal plane (T = +y) and azimuth φ."""
    return np.array([math.cos(theta) * math.cos(phi), math.sin(theta),
                     math.cos(theta) * math.sin(phi)])


def _lvt(theta_i: float, theta_r: float, phi: float) -> tuple[np.ndarray, ...]:
    return _dir(theta_i, 0.0), _dir(theta_r, phi), np.array([0.0, 1.0, 0.0])


@dataclasses.dataclass(frozen=True)
class HardCase:
    name: str
    spec_item: str
    params: MarschnerParams
    triples: tuple[tuple[np.ndarray, np.ndarray, np.ndarray], ...]
    #: (θ_d, φ) pairs where the physics is continuous: values on both sides must agree
    continuity: tuple[tuple[float, float, float, float], ...] = ()
    note: str = ""

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        L, V, T = (np.array([t[k] for t in self.triples]) for k in range(3))
        return L, V, T


P = MarschnerParams()
T_Y = np.array([0.0, 1.0, 0.0])
X = np.array([1.0, 0.0, 0.0])
Z = np.array([0.0, 0.0, 1.0])
ULP_LONG = 1.0 + 3e-7  # a vector a few f32 rounding steps longer than 1

CASES: tuple[HardCase, ...] = (
    HardCase("grazing_theta_d", "§12.1 θ_d → ±90°: η' → ∞, 1/cos²θ_d → ∞, c → 0", P,
             (_lvt(-math.pi / 2, math.pi / 2, 0.0), _lvt(-math.pi / 2 + 1e-4, math.pi / 2, 1.0),
              _lvt(-1.5, 1.5, 2.5), _lvt(1.5707, -1.5707, math.pi))),
    HardCase("tangent_parallel_light", "§12.2 T ∥ L: L⊥ = 0, cos φ = 0/0", P,
             ((T_Y, X, T_Y), (T_Y, -T_Y, T_Y), (-T_Y, Z, T_Y), (T_Y * ULP_LONG, X, T_Y))),
    HardCase("tangent_parallel_view", "§12.2 T ∥ V: V⊥ = 0", P,
             ((X, T_Y, T_Y), (Z, -T_Y, T_Y), (T_Y, T_Y, T_Y))),
    HardCase("light_equals_view", "§12.2/§12.3 L = ±V", P,
             tuple((d, d, T_Y) for d in (X, _dir(0.7, 1.0), _dir(-1.2, 2.0)))
             + tuple((d, -d, T_Y) for d in (X, _dir(0.7, 1.0), _dir(-1.2, 2.0)))),
    HardCase("dot_slightly_above_one", "§12.3 |dot| > 1 from rounding", P,
             ((X * ULP_LONG, X * ULP_LONG, T_Y), (T_Y * ULP_LONG, T_Y * ULP_LONG, T_Y),
              (-X * ULP_LONG, X * ULP_LONG, T_Y * ULP_LONG))),
    HardCase("r_forward_scatter_h_minus_one", "§12.4 R at φ = π (h = −1)", P,
             (_lvt(0.0, 0.0, math.pi), _lvt(0.3, -0.3, math.pi), _lvt(0.3, 0.1, -math.pi))),
    HardCase("tt_support_edge", "§12.5 TT edge |φ| = 2c", MarschnerParams(sigma_a=0.0),
             (_lvt(0.0, 0.0, 2 * math.asin(1 / ETA)), _lvt(0.0, 0.0, 2 * math.asin(1 / ETA) + 1e-6),
              _lvt(0.0, 0.0, 2 * math.asin(1 / ETA) - 1e-6)),
             continuity=((0.0, 2 * math.asin(1 / ETA) - 1e-7, 0.0,
                          2 * math.asin(1 / ETA) + 1e-7),)),
    HardCase("trt_caustic_plain", "§12.5 plain TRT caustic 1/|dφ/dh| → ∞",
             MarschnerParams(sigma_a=0.0, trt="plain"),
             (_lvt(0.0, 0.0, 0.35763), _lvt(0.0, 0.0, 0.3576), _lvt(0.0, 0.0, 0.358))),
    HardCase("trt_caustic_merge_eta2", "§12.5 caustic merge at η' = 2",
             MarschnerParams(sigma_a=0.3),
             (_lvt(-THETA_D_ETA2, THETA_D_ETA2, 0.0), _lvt(-THETA_D_ETA2 - 1e-6,
                                                           THETA_D_ETA2 + 1e-6, 0.05)),
             continuity=tuple((THETA_D_ETA2 - 1e-6, phi, THETA_D_ETA2 + 1e-6, phi)
                              for phi in (0.0, 0.1, 0.5, 2.0))),
    HardCase("eta_par_below_one", "§12.6 η'' < 1 (θ_d > 57.2°): total reflection in F_p", P,
             (_lvt(-1.1, 1.1, 0.5), _lvt(-1.0, 1.2, 2.9)),
             continuity=((THETA_D_ETA2_PAR - 1e-6, 1.0, THETA_D_ETA2_PAR + 1e-6, 1.0),)),
    HardCase("tiny_beta", "§12.7 tiny β (at the documented floor)",
             MarschnerParams(beta_r_deg=0.5, sigma_a=0.0),
             (_lvt(-0.0001, 0.0, 1.0), _lvt(0.13, 0.13, 3.0), _lvt(1.5, 1.5, 0.0))),
    HardCase("sigma_zero", "§12.8 σ_a = 0", MarschnerParams(sigma_a=0.0),
             (_lvt(0.1, -0.1, math.pi), _lvt(0.1, -0.2, 0.1))),
    HardCase("sigma_huge", "§12.8 σ_a huge: T underflows, no 0·∞", MarschnerParams(sigma_a=1e4),
             (_lvt(0.1, -0.1, math.pi), _lvt(-math.pi / 2, math.pi / 2, 0.0))),
    HardCase("f16_overflow", "§12.9 values above 65504 in f16 storage",
             MarschnerParams(beta_r_deg=0.5, sigma_a=0.0, trt="plain", glint_scale=100.0),
             (_lvt(-1.5, 1.5, 0.3576), _lvt(0.0, 0.0, 0.3576))),
)

CASE_NAMES = tuple(c.name for c in CASES)


# Bounds every level checks against.


def m_peak(p: MarschnerParams) -> np.ndarray:
    """Upper bound of each M_p (R, TT, TRT) over every direction: "paper", the peak of each
    unit-area Gaussian, 1/(β_p √(2π)); "energy_conserving", 1/(v_p(1 − e^(−2/v_p))), the
    peak of [D11]'s M at grazing (``reference.longitudinal_bound`` over everything)."""
    from marschner_wgpu.reference import longitudinal_bound

    return longitudinal_bound(p, 0.0, 0.5 * math.pi, 0.0, 0.5 * math.pi)


def n_bound(p: MarschnerParams) -> float:
    """Upper bound of any N_p: each of ≤ 3 roots contributes A/(2|dφ/dh|) ≤ 1/(2·DPHI_MIN)
    (A ≤ 1, the DPHI_MIN floor), plus the caustic glint t·k_G·A(h_c)·Δh·[g + g] ≤
    2·k_G·Δh_M·g(w_c; 0)."""
    from marschner_wgpu.reference import DPHI_MIN

    glint = 2.0 * p.glint_scale * p.caustic_limit / (p.caustic_width_rad * math.sqrt(2 * math.pi))
    return 3.0 / (2.0 * DPHI_MIN) + glint
