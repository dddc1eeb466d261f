"""How the strands are rasterised: ``render.primitive`` = ``"auto" | "line" | "ribbon"``.

Both primitives draw the same vertex and index buffers single-sampled and weight each
fragment by the fraction of its pixel the strand covers (``wgsl/mw_coverage.wgsl``), blended
by weighted blended OIT:

- ``line``: hardware line strips, coverage min(1, w/f) on the fragment nearest the centreline
  of each major-axis column (w the projected width in pixels, f = max(|d_x|, |d_y|) of the
  unit screen direction, 1/√2 ≤ f ≤ 1). Exact for w ≤ f; wider strands are capped at one
  pixel of width (f·L per length L).
- ``ribbon``: camera-facing quads expanded in the vertex shader, analytic coverage at the
  edges: exact for every width.
- ``auto``: ``line`` while every strand is at most :data:`LINE_MAX_WIDTH_PX` wide (exact
  there at every orientation), ``ribbon`` when some strand may be wider.

The projected width of a strand of radius r at view depth z is w = 2r·focal/z with
focal = (height/2)/tan(fov/2) pixels (:func:`focal_px`); the plan bounds it over the hair
from the radius range and the depths of the corners of the hair's bounding box
(:func:`width_range`). Derivations and the coverage table: ``docs/coverage.md``.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from marschner_wgpu.model.coverage import COVERAGE_DIR_MIN

__all__ = [
    "LINE_MAX_WIDTH_PX",
    "PRIMITIVES",
    "PrimitivePlan",
    "focal_px",
    "plan_primitive",
    "radius_range",
    "width_range",
]

#: Values of ``render.primitive``.
PRIMITIVES = ("auto", "line", "ribbon")
#: Widest strand (pixels) that ``auto`` draws as lines: the line coverage min(1, w/f) is exact
#: for w ≤ f and f ≥ 1/√2 at every orientation (``MW_COVERAGE_DIR_MIN``).
LINE_MAX_WIDTH_PX = COVERAGE_DIR_MIN
#: Nearest view depth the width bound uses, as a fraction of the farthest (the camera's near
#: plane is fitted no closer: ``scene.camera.NEAR_FAR_MIN_RATIO``).
DEPTH_MIN_RATIO = 1.0e-3


class PrimitivePlan(NamedTuple):
    """What :func:`plan_primitive` decided: the primitive drawn, the one asked for, the
    projected width range in pixels (None when unknown) and why."""

    primitive: str
    requested: str
    width_px: tuple[float, float] | None
    reason: str


def radius_range(model: Any) -> tuple[float, float] | None:
    """(smallest, largest) point radius of ``model``, None without points."""
    if not model.n_points:
        return None
    r = np.asarray(model.point_radius())  # scene units, tip taper included
    return float(r.min()), float(r.max())


def focal_px(camera: Any, height: int) -> float:
    """Pixels per scene unit at view depth 1: (height/2)/tan(fov/2) (``MwStrandRaster``)."""
    return 0.5 * float(height) / math.tan(0.5 * math.radians(float(camera.fov_deg)))


def width_range(scene: Any, radii: tuple[float, float] | None,
                hair_bounds: tuple[Any, Any] | None) -> tuple[float, float] | None:
    """(smallest, largest) projected strand width in pixels over the hair's bounding box:
    2·r_min·focal/z_max and 2·r_max·focal/max(z_min, DEPTH_MIN_RATIO·z_max), z the view depths
    of the box's corners; None without radii or bounds, or when the box is behind the eye."""
    if radii is None or hair_bounds is None:
        return None
    cam = scene.camera
    eye = np.asarray(cam.eye, dtype=np.float64)
    fwd = np.asarray(cam.target, dtype=np.float64) - eye
    fwd /= np.linalg.norm(fwd)
    lo, hi = (np.asarray(b, dtype=np.float64) for b in hair_bounds)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])
    depth = (corners - eye) @ fwd
    z_max = float(depth.max())
    if z_max <= 0.0:
        return None
    z_min = max(float(depth.min()), DEPTH_MIN_RATIO * z_max)
    f = focal_px(cam, scene.render.height)
    return 2.0 * radii[0] * f / z_max, 2.0 * radii[1] * f / z_min


def plan_primitive(scene: Any, radii: tuple[float, float] | None,
                   hair_bounds: tuple[Any, Any] | None) -> PrimitivePlan:
    """Decide ``render.primitive`` for ``scene`` with point radii in ``radii`` and the drawn
    hair inside ``hair_bounds`` (see the module docstring)."""
    requested = scene.render.primitive
    widths = width_range(scene, radii, hair_bounds)
    span = ("strand width unknown (no hair model or bounds)" if widths is None else
            f"projected strand width {widths[0]:.3g}–{widths[1]:.3g} px")
    cap = f"≤ {LINE_MAX_WIDTH_PX:.3g} px"
    if requested == "line":
        over = widths is not None and widths[1] > LINE_MAX_WIDTH_PX
        note = (f"; strands wider than f (≥ {LINE_MAX_WIDTH_PX:.3g} px) are capped at one "
                "pixel of width: use 'ribbon' or 'auto'" if over else "")
        return PrimitivePlan("line", requested, widths,
                             f"render.primitive = 'line': {span}{note}")
    if requested == "ribbon":
        return PrimitivePlan("ribbon", requested, widths,
                             f"render.primitive = 'ribbon': {span}, analytic edge coverage")
    if widths is None:
        return PrimitivePlan("line", requested, widths,
                             f"auto: {span}: coverage-weighted lines")
    if widths[1] <= LINE_MAX_WIDTH_PX:
        return PrimitivePlan("line", requested, widths,
                             f"auto: {span} {cap}: coverage-weighted lines are exact")
    return PrimitivePlan("ribbon", requested, widths,
                         f"auto: {span}, wider than {LINE_MAX_WIDTH_PX:.3g} px: ribbons "
                         "(lines would cap coverage at one pixel)")
