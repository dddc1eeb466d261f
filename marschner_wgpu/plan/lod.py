"""The hair's level of detail: how many of a styled head's strands are drawn, and how wide.

A real head has 100k–150k hairs, each far thinner than a pixel at a portrait's distance. A
level ``k`` draws ``N / k`` of the ``N`` strands (a prefix of them: ``hair.groom`` is
prefix-stable), each ``k`` times as wide, as TressFX (density 0.5, width ×2) and Unreal
(thickness per LOD) do. Sub-pixel strands are drawn with a coverage proportional to their
projected width (``plan.primitive``) and shadow with an optical depth proportional to their
radius (``plan.shadows``), so both the coverage and the shadow density of the head are kept
in expectation; what changes is the noise of which pixels get a strand.

:func:`plan_lod` picks the smallest ``k`` that brings the drawn count within
``hair.lod_budget``, unless that would make a strand wider than :data:`LOD_MAX_WIDTH_PX` at the
depth of the camera target, where widened strands would start to show as strands (then
``k`` is as large as that width allows). Given the drawn hair's box, ``k`` is also held so
that the widest strand over the box stays within :data:`LINE_MAX_WIDTH_PX` whenever it does at
``k = 1`` (``render.primitive = "auto"`` or ``"line"``): otherwise widening alone would switch
every strand of the frame to ribbons (``plan.primitive``), at about 3× the frame, as from the
side of the default head, whose nearest strands are nearer than the target.
:func:`marschner_wgpu.plan.drawn.lod_hair_model` finds that level and its model. Only
``hair.style`` hair has levels; ``hair.lod = "full"`` draws every strand. ``docs/hair.md``
(Level of detail) has the measurements.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from marschner_wgpu.plan.primitive import LINE_MAX_WIDTH_PX, focal_px, width_range

__all__ = ["LOD_MAX_WIDTH_PX", "LodDecision", "plan_lod"]

#: Widest (pixels, at the camera target's depth) a strand may be widened to: the width up to
#: which a line's coverage min(1, w/f) is exact at every orientation (``LINE_MAX_WIDTH_PX``).
LOD_MAX_WIDTH_PX = LINE_MAX_WIDTH_PX


@dataclasses.dataclass(frozen=True)
class LodDecision:
    """The level ``level`` (1: every strand), the strands drawn of ``full_strands``, the
    drawn root radius, the projected width of a drawn strand at the target (pixels; None
    when not computed) and why."""

    level: int
    strands: int | None
    full_strands: int | None
    radius: float
    width_px: float | None
    reason: str


def _target_width_px(scene: Any, radius: float) -> float | None:
    """Projected width (pixels) of a strand of ``radius`` at the camera target's depth."""
    cam = scene.camera
    depth = float(np.linalg.norm(np.subtract(cam.target, cam.eye)))
    if not depth > 0:
        return None
    return 2.0 * radius * focal_px(cam, scene.render.height) / depth


def plan_lod(scene: Any, hair_bounds: tuple[Any, Any] | None = None) -> LodDecision:
    """The level of detail of ``scene``'s hair (see the module docstring); ``hair_bounds``
    the drawn hair's box, when known (``plan.drawn.lod_hair_model``)."""
    h = scene.hair
    r = float(h.radius)
    if h.file is not None or not getattr(h, "styled", False):
        source = "a hair file" if h.file is not None else "hair.generator"
        return LodDecision(1, h.strands, h.strands, r, None,
                           f"every strand: {source} has no levels (hair.style has)")
    n, budget = int(h.strands), int(h.lod_budget)
    w1 = _target_width_px(scene, r)
    if h.lod == "full":
        return LodDecision(1, n, n, r, w1, f"every strand: hair.lod = 'full' ({n:,} strands)")
    if n <= budget:
        return LodDecision(1, n, n, r, w1, f"every strand: {n:,} strands are within "
                                           f"hair.lod_budget = {budget:,}")
    k = math.ceil(n / budget)
    if w1 is not None and w1 > 0:
        k = min(k, max(1, int(LOD_MAX_WIDTH_PX / w1)))
    w_txt = "" if w1 is None else f" ({w1:.3g} px wide at the camera target)"
    # The widest strand over the box (plan.primitive's bound) at k = 1: while it is a line,
    # widening stops where it would make it a ribbon (and with it every strand).
    widths = width_range(scene, (r, r), hair_bounds)
    held = ""
    if widths is not None and scene.render.primitive != "ribbon" and widths[1] > 0:
        k_lines = int(LINE_MAX_WIDTH_PX / widths[1])
        if 1 <= k_lines < k:
            k = k_lines
            held = (f"the nearest strands stay lines ({widths[1]:.3g} → {k * widths[1]:.3g} px "
                    f"over the hair's box, ≤ {LINE_MAX_WIDTH_PX:.3g} px)")
    if k == 1:
        why = (f"widening them would pass {LINE_MAX_WIDTH_PX:.3g} px at the nearest strands "
               f"({widths[1]:.3g} px over the hair's box)" if held else
               f"widening them{w_txt} would pass {LOD_MAX_WIDTH_PX:.3g} px")
        return LodDecision(1, n, n, r, w1, f"every strand: {n:,} strands are over "
                                           f"hair.lod_budget = {budget:,}, but {why}")
    drawn = max(1, round(n / k))
    wk = None if w1 is None else w1 * k
    width = "" if wk is None else f", {w1:.3g} → {wk:.3g} px at the camera target"
    return LodDecision(k, drawn, n, r * k, wk,
                       f"level {k}: {drawn:,} of {n:,} strands, each {k}× as wide (coverage "
                       f"and shadow density kept{width}): hair.lod_budget = {budget:,}"
                       + (f"; over budget, held there so that {held}" if held else
                          "" if drawn <= budget else
                          f"; over budget, as widening further would pass "
                          f"{LOD_MAX_WIDTH_PX:.3g} px"))
