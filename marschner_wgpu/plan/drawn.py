"""The plan of a scene as it will be drawn: what the plan learns from the hair model (its
drawn bounds, smallest strand alpha and radius range) added to
:func:`marschner_wgpu.plan.build_plan`.

The renderer and ``render --explain --dry-run`` both plan through :func:`plan_drawn`, so the
plan printed without a device is the plan rendered.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from marschner_wgpu.errors import RenderError
from marschner_wgpu.hair import HairModel
from marschner_wgpu.plan import EffectPlan, build_plan
from marschner_wgpu.plan.lod import LodDecision, plan_lod
from marschner_wgpu.plan.primitive import radius_range
from marschner_wgpu.plan.shadows import strand_alpha_min

__all__ = ["check_finite_points", "drawn_hair_bounds", "lod_hair_model", "plan_drawn",
           "plan_for"]


def check_finite_points(model: HairModel) -> None:
    """Raise :class:`RenderError` if a point of ``model`` is not finite (cheap)."""
    pts = np.asarray(model.points)
    if pts.size and not np.isfinite(pts).all():
        bad = int(np.flatnonzero(~np.isfinite(pts).all(axis=1))[0])
        raise RenderError(f"hair points[{bad}] = {pts[bad].tolist()} is not finite: expected "
                          "finite coordinates for every point")


def drawn_hair_bounds(model: HairModel) -> tuple[np.ndarray, np.ndarray] | None:
    """float64 ``(lo, hi)`` of ``model`` (already ``drawable()``), None when it has no points."""
    if not model.n_points:
        return None
    lo, hi = model.bounds()
    return lo.astype(np.float64), hi.astype(np.float64)


def lod_hair_model(scene: Any,
                   model_at: Callable[[int], HairModel]) -> tuple[HairModel, LodDecision]:
    """The hair model ``scene`` draws and its level: :func:`~marschner_wgpu.plan.lod.plan_lod`
    at the camera target, then held by the drawn model's box (``model_at(level)``: the model
    of a level, read or generated). A lower level draws a prefix that holds the higher
    level's strands, so its box can only grow: the level only goes down, and the decision
    returned is the one of the model returned's own drawn bounds (what ``build_plan`` finds
    again in :func:`plan_drawn`)."""
    lod = plan_lod(scene)
    model = model_at(lod.level)
    while lod.level > 1:
        again = plan_lod(scene, drawn_hair_bounds(model.drawable()[0]))
        if again.level >= lod.level:
            return model, again
        lod = again
        model = model_at(lod.level)
    return model, lod


def plan_drawn(scene: Any, model: HairModel, shading: str | None = None) -> EffectPlan:
    """The plan of ``scene`` drawing ``model`` (already ``drawable()``).

    ``hair_bounds`` is the box of the drawn strands only, not the head's: the culled lobes
    shade hair fragments alone, which lie inside that box, so it is the tightest valid box for
    bounding point-light irradiance (adding the head could only loosen the bound).
    """
    return build_plan(scene, hair_bounds=drawn_hair_bounds(model), shading=shading,
                      strand_alpha_min=strand_alpha_min(model),
                      radius_range=radius_range(model))


def plan_for(scene: Any, hair_model: HairModel | None = None, *,
             shading: str | None = None) -> EffectPlan:
    """The effect plan :meth:`Renderer.render_hair` builds for ``scene`` (a ``Scene``) and
    ``hair_model`` (default: the scene's own at its level of detail, as
    :meth:`Renderer.load_hair` draws it: :func:`marschner_wgpu.scene.scene_hair_model` at
    :func:`lod_hair_model`'s level); needs no device (``render --explain --dry-run``)."""
    if hair_model is None:
        hair_model, _ = lod_hair_model(scene, scene.hair_model)
    check_finite_points(hair_model)  # before drawable(): NaN segments look "empty"
    model, _ = hair_model.drawable()
    return plan_drawn(scene, model, shading)
