"""The plan's multiple-scattering decision (``effects.multiple_scattering``): dual scattering
[Z08] (``model.dual``, ``wgsl/mw_dual.wgsl``) runs only when its largest possible addition to
any pixel reaches ``CULL_THRESHOLD_8BIT`` of an 8-bit step.

The bound (:func:`dual_added_bound`, per channel, per unit irradiance) is the largest of
F − e^(−n)·S over the table's θ_i, a dense θ_r grid and n ≥ 0 (``dual.dual_response`` with
S = 0): the n = 0 backscatter d_b f_back, plus the scattered part at its largest weight,
max_n d_f(e^(−n(1 − ā_f)) − e^(−n)) (at n* = −ln(1 − ā_f)/ā_f), with the narrowest spread
(σ̄_f² = β̄_f², a widened lobe's peak is lower), times ``DUAL_BOUND_MARGIN`` for the grid.
cos θ_i ≤ 1 and Σ E bound the rest, as for the lobes. Computed once per material and kept
in the persistent cache (:func:`dual_added_bound`); a material whose estimate on a coarse
grid (:func:`dual_added_estimate`, 16× cheaper) is ≥ :data:`ESTIMATE_FACTOR` × the threshold
is decided by it alone (the cold start of issue 22: 1.6 s of a first render).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import Any

import numpy as np

from marschner_wgpu import cache
from marschner_wgpu.model import dual
from marschner_wgpu.model import reference as ref
from marschner_wgpu.model.params import MarschnerParams
from marschner_wgpu.plan.bounds import CULL_THRESHOLD_8BIT, output_bound_8bit

__all__ = ["CACHE_KIND", "DUAL_BOUND_MARGIN", "DUAL_BOUND_THETA_R", "ESTIMATE_FACTOR",
           "ESTIMATE_GRID", "MultiplePlan", "dual_added_bound", "dual_added_estimate",
           "plan_multiple_scattering"]

#: θ_r samples of the bound's grid over [−π/2, π/2] (0.25°: every lobe of the table, whose
#: widths are ≥ β̄ ≥ 1.25°, peaks within 0.3 % of a sample).
DUAL_BOUND_THETA_R = 721
#: Margin on the grid maximum (the θ_i grid is the LUT's own: the shader interpolates between
#: its columns, a convex combination).
DUAL_BOUND_MARGIN = 1.05


#: The coarse grid of :func:`dual_added_estimate`: dual-table rows θ_i, its θ_r and φ
#: samples, and the bound's θ_r samples (≈ 1/16 of the bound's work: 0.1 s against 1.6 s).
ESTIMATE_GRID = {"n": 16, "n_theta_r": 24, "n_phi": 12, "theta_r": 181}
#: The estimate decides alone when it is at least this many times the cull threshold: it was
#: 0.94–1.15× the bound over the materials of ``tests/plan/test_multiple.py`` (per channel),
#: so the bound is then above the threshold too, and dual scattering runs either way.
ESTIMATE_FACTOR = 4.0


@dataclasses.dataclass(frozen=True)
class MultiplePlan:
    """Whether dual scattering runs, why, and the bound (8-bit steps; None when not bounded)."""

    enabled: bool
    reason: str
    bound: float | None = None


#: Cache kind of the stored bounds (``marschner-wgpu cache info``).
CACHE_KIND = "plan-dual-bound"


@functools.lru_cache(maxsize=16)
def dual_added_bound(params: MarschnerParams) -> np.ndarray:
    """Upper bound of the radiance dual scattering adds, per unit irradiance, (r, g, b).

    The float64 dual table behind it takes seconds, so the three numbers are kept in the
    persistent cache (:data:`CACHE_KIND`), keyed by the parameters and the grid (and, as every
    entry, the code's fingerprint: a changed formula misses); JSON floats round-trip exactly,
    so a stored bound is the computed one."""
    key = cache.entry_key(CACHE_KIND, {"params": params.to_json(),
                                       "theta_r": DUAL_BOUND_THETA_R,
                                       "margin": DUAL_BOUND_MARGIN})
    return _stored(key, lambda: _dual_added_bound(params))


@functools.lru_cache(maxsize=16)
def dual_added_estimate(params: MarschnerParams) -> np.ndarray:
    """:func:`dual_added_bound`'s computation on the coarse :data:`ESTIMATE_GRID` (r, g, b):
    not a bound (a coarser integral, a sparser maximum), but within a few per cent of it, so
    that a material far above the cull threshold is decided without the full table. Kept in
    the persistent cache as the bound is (its own key: the grid)."""
    g = ESTIMATE_GRID
    return _stored(cache.entry_key(CACHE_KIND, {"params": params.to_json(), "estimate": g}),
                   lambda: _dual_added_bound(params, dual.dual_table(
                       params, n=g["n"], n_theta_r=g["n_theta_r"], n_phi=g["n_phi"]),
                       g["theta_r"]))


def _stored(key: str, compute: Any) -> np.ndarray:
    """Three numbers ≥ 0 from the persistent cache under ``key``, else ``compute()`` stored
    there (an entry of another shape is discarded with the cache's one warning line)."""
    stored = cache.load_json(CACHE_KIND, key)
    if stored is not None:
        value = np.asarray(stored, dtype=np.float64) if isinstance(stored, list) else None
        if value is not None and value.shape == (3,) and bool(np.all(value >= 0.0)):
            return value
        cache.discard(CACHE_KIND, key, f"expected 3 numbers ≥ 0, found {stored!r:.80}")
    value = compute()
    cache.store_json(CACHE_KIND, key, [float(v) for v in value])
    return value


def _dual_added_bound(params: MarschnerParams, table: dict[str, np.ndarray] | None = None,
                      n_theta_r: int = DUAL_BOUND_THETA_R) -> np.ndarray:
    t = dual.dual_table(params) if table is None else table
    theta_r = np.linspace(-0.5 * math.pi, 0.5 * math.pi, n_theta_r)
    best = np.zeros(3)
    for i, ti in enumerate(t["theta"]):
        tr = theta_r
        si = np.full(tr.shape, math.sin(ti))
        sr = np.sin(tr)
        cd = ref.cos_theta_d_from_sines(si, sr)
        td = 0.5 * (tr - ti)
        at_i = {k: np.broadcast_to(t[k][i], tr.shape + (3,)) for k in
                ("a_f", "A_b", "delta_b", "sigma_b", "beta_f")}
        at_d = {k: np.stack([np.interp(td, t["theta"], t[k][:, c]) for c in range(3)], -1)
                for k in ("NG_R", "NG_TT", "NG_TRT")}
        zero = np.zeros(tr.shape + (3,))
        back = dual.dual_response(si, sr, cd, np.zeros(tr.shape), zero, at_i, at_d, params)
        # The scattered part alone at weight 1 and the narrowest spread: n → 0⁺ gives k = 1,
        # scattered weight d_f·(…) → 0, so evaluate its bracket with a unit weight instead.
        a_f = np.clip(t["a_f"][i], 1e-12, 1.0 - 1e-12)
        n_star = -np.log1p(-a_f) / a_f
        weight = dual.DENSITY_FORWARD * (np.exp(-n_star * (1.0 - a_f)) - np.exp(-n_star))
        spread = _scattered_bracket(si, sr, cd, at_i, at_d, params)
        best = np.maximum(best, (back + weight * spread).max(axis=0))
    return best * DUAL_BOUND_MARGIN


def _scattered_bracket(si, sr, cd, at_i, at_d, params):
    """S^G + d_b f_back(σ̄_f²) at σ̄_f² = β̄_f² (``dual.dual_response`` with direct = 0 and a
    unit scattered weight): the response minus its direct part at n → 0⁺."""
    n_small = dual.DUAL_STRANDS_MIN
    zero = np.zeros(si.shape + (3,))
    full = dual.dual_response(si, sr, cd, np.full(si.shape, n_small), zero, at_i, at_d, params)
    direct = dual.dual_response(si, sr, cd, np.zeros(si.shape), zero, at_i, at_d, params)
    direct_w, scat_w, _ = dual.dual_forward_spread(n_small, at_i["a_f"], at_i["beta_f"])
    return np.maximum(full - direct_w * direct, 0.0) / np.maximum(scat_w, 1e-300)


def plan_multiple_scattering(mode: str, shading: str, has_lobes: bool, params: MarschnerParams,
                             irradiance: np.ndarray, exposure_scale: float,
                             auto_cull: bool) -> MultiplePlan:
    """The decision for ``effects.multiple_scattering = mode`` ("none" | "dual")."""
    if mode == "none":
        return MultiplePlan(False, "effects.multiple_scattering = 'none'")
    if shading not in ("lut", "analytic"):
        return MultiplePlan(False, f"shading {shading!r} has no Marschner lobes")
    if not has_lobes:
        return MultiplePlan(False, "no Marschner lobe is drawn")
    if not auto_cull:
        return MultiplePlan(True, "requested (auto_cull off)")
    threshold = CULL_THRESHOLD_8BIT
    estimate = output_bound_8bit(dual_added_estimate(params) * irradiance, exposure_scale)
    if estimate >= ESTIMATE_FACTOR * threshold:  # far above: the full bound is not needed
        return MultiplePlan(True, f"requested; estimated bound {estimate:.3g} 8-bit steps "
                                  f"(coarse dual table) is ≥ {ESTIMATE_FACTOR:g}× the cull "
                                  "threshold")
    bound = output_bound_8bit(dual_added_bound(params) * irradiance, exposure_scale)
    if bound < threshold:
        return MultiplePlan(False, f"auto-culled: largest possible addition {bound:.3g} of an "
                                   f"8-bit step (dual-table bound) is below {threshold}", bound)
    return MultiplePlan(True, f"requested; bound {bound:.3g} 8-bit steps is above the cull "
                              "threshold", bound)
