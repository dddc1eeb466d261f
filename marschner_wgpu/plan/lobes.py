"""The plan's lobe decisions: each Marschner lobe requested, dropped, or auto-culled by the
smallest of the honest bounds of :mod:`marschner_wgpu.plan.bounds` (``docs/culling.md``)."""

from __future__ import annotations

from typing import Any

import numpy as np

from marschner_wgpu import vocabulary
from marschner_wgpu.model.params import MarschnerParams
from marschner_wgpu.plan.bounds import (
    CULL_THRESHOLD_8BIT,
    LUT_BOUND_TRY_BELOW_8BIT,
    lobe_radiance_bound,
    lut_lobe_bound,
    output_bound_8bit,
    tt_geometric_radiance,
)
from marschner_wgpu.plan.effect_plan import Culled, Decision

__all__ = ["lobe_cull_bound", "plan_lobes"]

#: Lobe names in channel order (``vocabulary.LOBES``).
LOBES = vocabulary.LOBES


def lobe_cull_bound(scene: Any, params: MarschnerParams, lobe: str, shading: str,
                    irr: np.ndarray, hair_bounds: tuple[Any, Any] | None) -> tuple[float, str]:
    """(bound in 8-bit steps, which bound) of ``lobe``: the direction-free bound, tightened
    by the LUT texel bound (LUT path, TT and TRT, when worth its cost) and by the
    light-direction bound (TT)."""
    r = scene.render
    bound = output_bound_8bit(lobe_radiance_bound(params, lobe) * irr, r.exposure_scale)
    how = "direction-free"
    if (shading == "lut" and r.supersample == 1 and lobe != "R"
            and CULL_THRESHOLD_8BIT <= bound < LUT_BOUND_TRY_BELOW_8BIT):
        lut_bound = output_bound_8bit(
            lut_lobe_bound(params, lobe, r.lut_size, r.n_axis, r.lut_size) * irr,
            r.exposure_scale)
        if lut_bound < bound:
            bound, how = lut_bound, "LUT texel"
    if lobe == "TT" and bound >= CULL_THRESHOLD_8BIT and shading in ("lut", "analytic"):
        lut_dims = (r.lut_size, r.lut_size, r.n_axis) if shading == "lut" else None
        geo = tt_geometric_radiance(scene, params, hair_bounds, lut_dims)
        if geo is not None:
            geo_bound = output_bound_8bit(geo, r.exposure_scale)
            if geo_bound < bound:
                bound, how = geo_bound, "light-direction"
    return bound, how


def plan_lobes(scene: Any, shading: str, irr: np.ndarray,
               hair_bounds: tuple[Any, Any] | None
               ) -> tuple[list[str], list[Decision], list[Culled]]:
    """The lobes drawn, with one decision per lobe and the culled ones' bounds."""
    params: MarschnerParams = scene.material.params
    fx = scene.effects
    marschner = shading in ("lut", "analytic")
    lobes: list[str] = []
    decisions: list[Decision] = []
    culled: list[Culled] = []
    for lobe in LOBES:
        name = f"lobe {lobe}"
        if not marschner:
            decisions.append(Decision(name, False, f"shading {shading!r} has no Marschner "
                                                   "lobes"))
            continue
        if lobe not in fx.lobes:
            decisions.append(Decision(name, False, "not in effects.lobes"))
            continue
        if not scene.lights:
            decisions.append(Decision(name, False, "the scene has no lights"))
            continue
        if not fx.auto_cull:
            decisions.append(Decision(name, True, "requested (auto_cull off)"))
            lobes.append(lobe)
            continue
        bound, how = lobe_cull_bound(scene, params, lobe, shading, irr, hair_bounds)
        if bound < CULL_THRESHOLD_8BIT:
            reason = (f"largest possible contribution {bound:.3g} of an 8-bit step "
                      f"({how} bound) is below {CULL_THRESHOLD_8BIT}")
            culled.append(Culled(name, reason, bound))
            decisions.append(Decision(name, False, "auto-culled: " + reason))
            continue
        decisions.append(Decision(name, True, f"requested; bound {bound:.3g} 8-bit steps "
                                              "is above the cull threshold"))
        lobes.append(lobe)
    return lobes, decisions, culled
