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


# --- LUT edges (issue 15): where a LUT read departs most from the analytic path --------------
#
# Each edge is a measure of the LUT as the shader reads it (the host twins in lut.sampling,
# bilinear, clamp-to-edge) against the float64 analytic path, at the default LUT size and
# N axis (φ), with a stated bound that tests/package/test_hard_cases.py asserts, so that none
# can silently get worse. ``measured`` is the value at LUT format 2 when the bound was set,
# ``format1`` the same measure on format 1 (centres (i + ½)/n, M by sin θ); docs/lut-format.md
# has the table.

#: Texels per axis of the LUT-edge measures: the default ``render.lut_size``.
LUT_EDGE_SIZE = 256
#: Values below this fraction of the lobe's maximum are not compared relatively (relative
#: errors of a vanishing tail say nothing; the TT cut-off, where N_TT rises from 0, is
#: measured absolutely by :func:`measure_tt_cutoff`).
REL_FLOOR = 1e-2
#: Half-width, in N texels, of the window around a feature narrower than a texel (the
#: total-reflection kink of N_R, the plain TRT caustic) that the pointwise bounds leave out:
#: two texels of bilinear reach plus one for the feature's move between neighbouring rows
#: (φ_t = 2 asin η'' moves ≈ 1.3 φ texels per cos θ_d row at θ_d = 81°).
FEATURE_TEXELS = 3


def _rel_err(lut_v: np.ndarray, exact: np.ndarray, sel: np.ndarray) -> float:
    sel = sel & (exact > 0)
    if not sel.any():
        return 0.0
    return float(np.max(np.abs(lut_v[sel] / exact[sel] - 1.0)))


def _n_step(size: int = LUT_EDGE_SIZE) -> float:
    """φ between neighbouring N columns (φ axis, format 2)."""
    return math.pi / (size - 1)


def _grazing_r(arrays, params: MarschnerParams, near_kink: bool) -> float:
    """Back-lit R at grazing: θ_d ∈ [80°, 89.5°] (θ_i = θ_h − θ_d ≈ −90°, θ_r ≈ +90°: a strand
    pointing at the camera, lit from behind), θ_h ∈ α_R ± 2β_R, φ ∈ [0, π]; the relative error
    of S_R = M_R N_R/max(cos²θ_d, 0.01) where S_R ≥ 1 % of its maximum at that θ_d. N_R has a
    kink at φ_t = 2 asin η'' where total reflection sets in (η'' < 1 above θ_d = 57.2°, §12.6):
    ``near_kink`` measures within FEATURE_TEXELS of it, else outside."""
    from marschner_wgpu import reference as ref
    from marschner_wgpu.lut import sampling

    a_r, b_r = params.alphas_rad[0], params.betas_rad[0]
    th_h = a_r + b_r * np.linspace(-2.0, 2.0, 41)
    phi = np.linspace(0.0, math.pi, 1801)
    worst = 0.0
    for td in np.radians(np.arange(80.0, 89.51, 0.25)):
        th_i, th_r = th_h - td, th_h + td
        ok = (np.abs(th_i) <= math.pi / 2) & (np.abs(th_r) <= math.pi / 2)
        th_i, th_r = th_i[ok], th_r[ok]
        cd = math.cos(td)
        m_lut = sampling.sample_m(arrays, np.sin(th_i), np.sin(th_r))[:, 0]
        m_ref = ref.longitudinal(th_i, th_r, params)[:, 0]
        n_lut = sampling.sample_n_phi(arrays, phi, np.full_like(phi, cd))[0]
        n_ref = ref.azimuthal(phi, np.full_like(phi, td), params)[:, 0, 0]
        s_lut = m_lut[:, None] * n_lut[None, :]
        s_ref = m_ref[:, None] * n_ref[None, :]  # the same 1/max(cos²θ_d, 0.01) on both
        phi_t = 2.0 * math.asin(min(float(ref.bravais_indices(params.eta, cd)[1]), 1.0))
        near = np.abs(phi - phi_t) <= FEATURE_TEXELS * _n_step()
        sel = (s_ref >= 0.01 * s_ref.max()) & (near if near_kink else ~near)[None, :]
        worst = max(worst, _rel_err(s_lut, s_ref, sel))
    return worst


def measure_m_grazing(arrays, params: MarschnerParams) -> float:
    """M_R, M_TT, M_TRT at grazing: θ_d ∈ [80°, 89.9°], θ_h ∈ α_p ± 2β_p (the lobe's bulk);
    the largest relative error of the three."""
    from marschner_wgpu import reference as ref
    from marschner_wgpu.lut import sampling

    td = np.radians(np.linspace(80.0, 89.9, 100))[None, :]
    worst = 0.0
    for p in range(3):
        th_h = params.alphas_rad[p] + params.betas_rad[p] * np.linspace(-2, 2, 81)[:, None]
        th_i, th_r = th_h - td, th_h + td
        ok = (np.abs(th_i) <= math.pi / 2) & (np.abs(th_r) <= math.pi / 2)
        got = sampling.sample_m(arrays, np.sin(th_i), np.sin(th_r))[..., p]
        want = ref.longitudinal(th_i, th_r, params)[..., p]
        worst = max(worst, _rel_err(got, want, ok))
    return worst


def measure_r_grazing(arrays, params: MarschnerParams) -> float:
    """:func:`_grazing_r` away from the total-reflection kink of N_R."""
    return _grazing_r(arrays, params, near_kink=False)


def measure_r_grazing_kink(arrays, params: MarschnerParams) -> float:
    """:func:`_grazing_r` within FEATURE_TEXELS N texels of the total-reflection kink."""
    return _grazing_r(arrays, params, near_kink=True)


def _tt_rows(arrays, params: MarschnerParams, theta_d_deg: np.ndarray):
    """(distance past the cut-off 2c in N texels, N_TT LUT, N_TT exact, lobe max) per row."""
    from marschner_wgpu import reference as ref
    from marschner_wgpu.lut import sampling

    for td in np.radians(theta_d_deg):
        cd = math.cos(td)
        c = math.asin(1.0 / float(ref.bravais_indices(params.eta, cd)[0]))
        phi = np.linspace(2.0 * c - 2.0 * _n_step(), math.pi, 6001)
        got = sampling.sample_n_phi(arrays, phi, np.full_like(phi, cd))[1]
        want = ref.azimuthal(phi, np.full_like(phi, td), params)[:, 1, :params.channels]
        yield (phi - 2.0 * c) / _n_step(), got, want, want.max(axis=0)


def measure_tt_small_theta_d(arrays, params: MarschnerParams) -> float:
    """N_TT for θ_d ∈ [0°, 5°] (below format 1's top cos θ_d centre, 3.58° at 256) and
    φ from two texels before the cut-off to π: the largest relative error where
    N_TT ≥ REL_FLOOR of its maximum."""
    worst = 0.0
    for _, got, want, top in _tt_rows(arrays, params, np.linspace(0.0, 5.0, 21)):
        worst = max(worst, _rel_err(got, want, want >= REL_FLOOR * top))
    return worst


def measure_tt_cutoff(arrays, params: MarschnerParams) -> float:
    """N_TT within 5 texels past its cut-off |φ| = 2c (where it rises from 0) for θ_d ∈
    [0°, 40°]: the largest |LUT − exact| as a fraction of the lobe's maximum."""
    worst = 0.0
    for d, got, want, top in _tt_rows(arrays, params, np.linspace(0.0, 40.0, 41)):
        near = d <= 5.0
        worst = max(worst, float(np.max(np.abs(got - want)[near] / top)))
    return worst


#: θ_d rows of the TRT measures: 0°–40° (η' < 2, the caustic exists), and 0°–6° in finer
#: steps for the support edge (the plain lobe is 0 past φ_c only for θ_d ≲ 5°).
TRT_THETA_D_DEG = np.linspace(0.0, 40.0, 41)
TRT_EDGE_THETA_D_DEG = np.linspace(0.0, 6.0, 25)


def _trt_at(arrays, params: MarschnerParams, theta_d: float, phi: np.ndarray):
    """(N_TRT LUT, N_TRT exact) of colour channel 0 at (φ, θ_d)."""
    from marschner_wgpu import reference as ref
    from marschner_wgpu.lut import sampling

    got = sampling.sample_n_phi(arrays, phi, np.full_like(phi, math.cos(theta_d)))[2][:, 0]
    want = ref.azimuthal(phi, np.full_like(phi, theta_d), params)[:, 2, 0]
    return got, want


def _phi_c(params: MarschnerParams, theta_d: float) -> float:
    from marschner_wgpu import reference as ref

    ep = ref.bravais_indices(params.eta, math.cos(theta_d))[0]
    return float(ref.trt_caustic(np.asarray(ep), params)[1])


def _lobe_level(want: np.ndarray) -> float:
    """The typical level of a lobe row: the median of its non-zero values. Not the maximum,
    which for plain TRT is its singular caustic (capped by DPHI_MIN)."""
    nz = want[want > 0]
    return float(np.median(nz)) if nz.size else 0.0


PHI_ROW = np.linspace(0.0, math.pi, 6001)  # 23 samples per N texel at 256


def measure_trt_away_from_caustic(arrays, params: MarschnerParams) -> float:
    """N_TRT farther than FEATURE_TEXELS from the caustic φ_c(θ_d), θ_d ∈ [0°, 40°]: the
    largest relative error where N_TRT ≥ REL_FLOOR of the row's level (plain TRT: the regular
    part of the lobe)."""
    worst = 0.0
    for td in np.radians(TRT_THETA_D_DEG):
        got, want = _trt_at(arrays, params, td, PHI_ROW)
        far = np.abs(PHI_ROW - _phi_c(params, td)) > FEATURE_TEXELS * _n_step()
        worst = max(worst, _rel_err(got, want, far & (want >= REL_FLOOR * _lobe_level(want))))
    return worst


def measure_trt_whole_lobe(arrays, params: MarschnerParams) -> float:
    """N_TRT everywhere (the caustic included), θ_d ∈ [0°, 40°], where N_TRT ≥ REL_FLOOR of
    the row's maximum (for the caustic TRT, the default: its glint is finite)."""
    worst = 0.0
    for td in np.radians(TRT_THETA_D_DEG):
        got, want = _trt_at(arrays, params, td, PHI_ROW)
        worst = max(worst, _rel_err(got, want, want >= REL_FLOOR * want.max()))
    return worst


def _plain_trt_window_energy(params: MarschnerParams, theta_d: float, lo: float,
                             hi: float) -> float:
    """∫ N_P(2) dφ over φ ∈ [lo, hi] exactly: N dφ = ½ A(2, h) dh per root ([M03] eq. 9), so
    it is ½ ∫ A dh over the h whose exit azimuth φ̂(2, γ(h)) (wrapped, signed) lies in the
    window, summed on a fine h grid (the 1/√ singularity of N at φ_c is integrable)."""
    from marschner_wgpu import reference as ref

    ep, epp = (float(x) for x in ref.bravais_indices(params.eta, math.cos(theta_d)))
    h = np.linspace(-1.0, 1.0, 200001)
    phi = ref.wrap_angle(ref.phi_hat(2, math.asin(1.0 / ep), np.arcsin(h)))
    A = ref.attenuation(2, h, ep, epp, 0.0, params.absorption)
    inside = (phi >= lo) & (phi <= hi)
    return 0.5 * float(np.sum(A[inside])) * (h[1] - h[0])


def measure_trt_caustic_energy_factor(arrays, params: MarschnerParams) -> float:
    """Plain TRT (σ_a = 0): the energy ∫ N_TRT dφ over φ_c ± FEATURE_TEXELS texels, LUT
    against exact, θ_d ∈ [0°, 40°] in 2.5° steps; returns the largest factor max(r, 1/r).
    The LUT holds point samples of a 1/√ singularity there (supersampling averages them over
    the texel)."""
    worst = 1.0
    w = FEATURE_TEXELS * _n_step()
    for td in np.radians(TRT_THETA_D_DEG[::2]):
        phi_c = _phi_c(params, td)
        phi = np.linspace(phi_c - w, phi_c + w, 1201)
        got, _ = _trt_at(arrays, params, td, phi)
        e_lut = float(np.sum(0.5 * (got[1:] + got[:-1]) * np.diff(phi)))
        r = e_lut / _plain_trt_window_energy(params, td, phi_c - w, phi_c + w)
        worst = max(worst, r, 1.0 / r)
    return worst


def _trt_leak(arrays, params: MarschnerParams, extent: bool) -> float:
    worst = 0.0
    for td in np.radians(TRT_EDGE_THETA_D_DEG):
        phi_c = _phi_c(params, td)
        phi = np.linspace(phi_c, phi_c + 4 * _n_step(), 401)
        got, want = _trt_at(arrays, params, td, phi)
        level = _lobe_level(_trt_at(arrays, params, td, PHI_ROW)[1])
        leak = (want == 0.0) & (got > REL_FLOOR * level)
        if leak.any():
            worst = max(worst, float((phi[leak].max() - phi_c) / _n_step()) if extent
                        else float(got[leak].max()) / level)
    return worst


def measure_trt_leak(arrays, params: MarschnerParams) -> float:
    """Plain TRT past its support edge (φ > φ_c, where the exact lobe is 0 for θ_d ≲ 5°): the
    largest LUT value there, as a multiple of the row's level (:func:`_lobe_level`)."""
    return _trt_leak(arrays, params, extent=False)


def measure_trt_leak_extent(arrays, params: MarschnerParams) -> float:
    """How far past φ_c (in N texels) the LUT of plain TRT stays above REL_FLOOR of the row's
    level where the exact lobe is 0."""
    return _trt_leak(arrays, params, extent=True)


@dataclasses.dataclass(frozen=True)
class LutEdge:
    name: str
    what: str
    params: MarschnerParams
    measure: object  # (arrays, params) -> float
    bound: float
    #: the measure at LUT format 2 (numpy bake, 256²) when the bound was set
    measured: float
    #: the same measure on a format-1 LUT (the "before"), None where not informative
    format1: float | None
    supersample: int = 1


P_SIGMA0 = MarschnerParams(sigma_a=0.0)
P_PLAIN = MarschnerParams(sigma_a=0.0, trt="plain")

LUT_EDGES: tuple[LutEdge, ...] = (
    LutEdge("m_grazing", "M_p at θ_d 80–89.9°, θ_h ∈ α_p ± 2β_p", P, measure_m_grazing,
            0.02, 0.0062, 2.22),
    LutEdge("r_grazing_backlit", "S_R at θ_d 80–89.5° (back-lit), ≥ 3 N texels from φ_t",
            P, measure_r_grazing, 0.02, 0.0064, 0.862),
    LutEdge("r_grazing_total_reflection", "S_R at θ_d 80–89.5° within 3 N texels of "
            "φ_t = 2 asin η'' (N_R's total-reflection kink): documented limit", P,
            measure_r_grazing_kink, 1.5, 1.06, 2.15),
    LutEdge("tt_small_theta_d", "N_TT at θ_d 0–5°, default σ_a", P, measure_tt_small_theta_d,
            0.02, 0.0031, 0.028),
    LutEdge("tt_small_theta_d_sigma0", "N_TT at θ_d 0–5°, σ_a = 0", P_SIGMA0,
            measure_tt_small_theta_d, 0.02, 0.0016, 0.023),
    LutEdge("tt_cutoff", "N_TT within 5 texels past |φ| = 2c, θ_d 0–40°: |err| / lobe max",
            P_SIGMA0, measure_tt_cutoff, 1e-3, 9.4e-6, 3.3e-5),
    LutEdge("trt_caustic_default", "caustic N_TRT (the default), whole lobe, θ_d 0–40°",
            P_SIGMA0, measure_trt_whole_lobe, 0.01, 0.0048, 0.027),
    LutEdge("trt_plain_regular", "plain N_TRT ≥ 3 texels from φ_c, θ_d 0–40°", P_PLAIN,
            measure_trt_away_from_caustic, 0.08, 0.052, 0.064),
    LutEdge("trt_plain_caustic_energy", "plain N_TRT: ∫ over φ_c ± 3 texels, factor "
            "max(r, 1/r): documented limit", P_PLAIN, measure_trt_caustic_energy_factor,
            3.5, 2.75, 3.38),
    LutEdge("trt_plain_leak", "plain N_TRT past its support edge (exact 0), × lobe level: "
            "documented limit", P_PLAIN, measure_trt_leak, 25.0, 17.3, 2.6),
    LutEdge("trt_plain_leak_extent", "how far (N texels) past φ_c plain N_TRT leaks",
            P_PLAIN, measure_trt_leak_extent, 2.0, 1.37, 0.94),
    LutEdge("trt_plain_caustic_energy_ss4", "as trt_plain_caustic_energy, supersample 4",
            P_PLAIN, measure_trt_caustic_energy_factor, 1.5, 1.22, 1.21, supersample=4),
    LutEdge("trt_plain_leak_ss4", "as trt_plain_leak, supersample 4", P_PLAIN,
            measure_trt_leak, 4.5, 2.93, 3.86, supersample=4),
)
