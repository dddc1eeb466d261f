"""Where each term of the hair's radiance is evaluated: per fragment or per vertex.

:func:`plan_evaluation` is called by :func:`marschner_wgpu.plan.build_plan`. The terms split
by how fast they change across a strand's pixels:

- **sharp**: the single scattering R/TT/TRT, S·E·cos θ_i (the LUTs, or evaluated
  analytically). R's longitudinal lobe is β_R = 5–10° wide and TRT's caustic sharper in φ;
  a 1-px line covers several pixels per vertex (960 000 points of 30 000 strands at 512²),
  so these stay per fragment.
- **smooth**: each light's strand count n (the deep or opacity maps' 2×2 texels × K planes;
  it varies over the shadow map's texels, a few screen pixels, and the vertices are spaced
  about that far), the multiple scattering beyond e^(−n)·S (widened lobes, √(β_p² + σ̄_f²)
  and the local backscatter's σ̄_b ≥ 10°: mw_dual_response with S = 0), the diffuse filler
  (cos θ_i) and the environment term (albedo toward θ_r). Evaluated per vertex and
  interpolated when ``effects.smooth_rate = "vertex"`` (the default, issue 21): most of the
  per-fragment work of the default frame (16 deep planes, 8 dual-table reads and 5 widened
  lobes × 3 channels per light) then runs once per vertex.

The multiple-scattering response F(S = 0) itself is read from a table baked over
(θ_i, θ_r, n) when :func:`plan_dual_response` says so (``effects.dual_response = "table"``,
the default): one trilinear sample per light instead of the widened lobes.

F = mw_dual_response(…, S) is linear in S, so the split sum e^(−n)·S + F(S = 0) is the same
F; what changes is only where n and F(0) are sampled. The accuracy against every term per
fragment is measured in ``docs/shadows.md`` ("Where the terms are evaluated").
"""

from __future__ import annotations

import dataclasses
from typing import Any

from marschner_wgpu.model.dual import DUAL_SIZE, RESPONSE_N_SLICES

__all__ = ["SPLIT_LIGHTS_MAX", "DualResponsePlan", "EvaluationPlan", "plan_dual_response",
           "plan_evaluation"]

#: Lights whose e^(−n) the split evaluation carries from vertex to fragment (one vec4f
#: varying, MW_SPLIT_LIGHTS in bind_hair.wgsl).
SPLIT_LIGHTS_MAX = 4


@dataclasses.dataclass(frozen=True)
class EvaluationPlan:
    """What :func:`plan_evaluation` decided."""

    smooth_per_vertex: bool
    reason: str

    @property
    def hair_constants(self) -> dict[str, bool]:
        """The hair pass overrides (only when on: the WGSL default is off)."""
        return {"MW_SMOOTH_PER_VERTEX": True} if self.smooth_per_vertex else {}


def plan_evaluation(scene: Any, shading: str, *, shadows: str, multiple_scattering: bool,
                    diffuse: bool, ambient: bool) -> EvaluationPlan:
    """Decide where the smooth terms are evaluated (module docstring), with a reason."""
    want = scene.effects.smooth_rate
    n_lights = len(scene.lights)
    if scene.render.shading_rate == "vertex":
        return EvaluationPlan(False, "render.shading_rate = 'vertex': every term per vertex")
    if shading not in ("lut", "analytic"):
        return EvaluationPlan(False, f"shading {shading!r}: no single scattering to keep per "
                                     "fragment; every term per fragment")
    smooth = [name for name, on in (("n (shadow maps)", shadows != "none"),
                                    ("multiple scattering", multiple_scattering),
                                    ("diffuse", diffuse), ("environment", ambient)) if on]
    if not smooth:
        return EvaluationPlan(False, "no smooth term to move: single scattering per fragment")
    if want == "fragment":
        return EvaluationPlan(False, "effects.smooth_rate = 'fragment': "
                                     f"{', '.join(smooth)} and R/TT/TRT per fragment")
    if n_lights > SPLIT_LIGHTS_MAX:
        return EvaluationPlan(False, f"{n_lights} lights: the split evaluation carries e^(−n) "
                                     f"of at most {SPLIT_LIGHTS_MAX}; every term per fragment")
    return EvaluationPlan(True, f"{', '.join(smooth)} per vertex, interpolated (smooth across "
                                "a strand's pixels); R/TT/TRT per fragment with the "
                                "interpolated e^(−n) (effects.smooth_rate = 'vertex')")


@dataclasses.dataclass(frozen=True)
class DualResponsePlan:
    """What :func:`plan_dual_response` decided."""

    table: bool
    reason: str

    @property
    def hair_constants(self) -> dict[str, bool]:
        """The hair pass overrides (only when on: the WGSL default is off)."""
        return {"MW_DUAL_TABLE": True} if self.table else {}


def plan_dual_response(scene: Any, multiple_scattering: bool) -> DualResponsePlan:
    """Decide whether the multiple-scattering response F(S = 0) is read from
    ``lut_dual_response`` (pass ``bake_dual_response``, baked from lut_dual in WGSL compute
    over (θ_i, θ_r, n): one trilinear sample per light) or evaluated analytically
    (mw_dual_response: 8 lut_dual reads and 5 widened lobes × 3 channels). Only baked when
    multiple scattering is on."""
    if not multiple_scattering:
        return DualResponsePlan(False, "no multiple scattering: no response table baked")
    if scene.effects.dual_response == "analytic":
        return DualResponsePlan(False, "effects.dual_response = 'analytic': widened lobes "
                                       "evaluated at every shading point")
    if scene.render.lut_filter != "linear":
        return DualResponsePlan(False, f"render.lut_filter = {scene.render.lut_filter!r}: the "
                                       "table needs trilinear sampling; widened lobes "
                                       "evaluated at every shading point")
    size = f"{DUAL_SIZE} × {DUAL_SIZE} × {RESPONSE_N_SLICES}"
    return DualResponsePlan(True, "F(S = 0) baked over (θ_i, θ_r, n) (bake_dual_response, "
                                  f"{size} from lut_dual): one trilinear sample per "
                                  "light instead of 8 lut_dual reads and 5 widened lobes × 3 "
                                  "channels (effects.dual_response = 'table')")
