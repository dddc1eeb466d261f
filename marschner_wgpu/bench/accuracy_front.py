"""The arithmetic of ``bench accuracy``'s summary: Pareto fronts, their knee, and the
equal-error time of the path tracer (interpolated in log spp)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = ["equal_error_seconds", "knee", "pareto_front"]


def pareto_front(points: Sequence[tuple[float, float]]) -> list[int]:
    """Indices of the points (cost, error) that no other point dominates (≤ in both, < in
    one), sorted by cost. Points with a non-finite coordinate are left out."""
    ok = [i for i, (c, e) in enumerate(points) if math.isfinite(c) and math.isfinite(e)]
    front: list[int] = []
    best = math.inf
    for i in sorted(ok, key=lambda i: (points[i][0], points[i][1])):
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def knee(points: Sequence[tuple[float, float]], front: Sequence[int]) -> int | None:
    """The knee of a front (indices sorted by cost): the point farthest from the chord that
    joins the front's ends, with log cost and log error each scaled to [0, 1] (both span
    decades). With fewer than three points, the one of least error; None for no front."""
    if not front:
        return None
    if len(front) < 3:
        return min(front, key=lambda i: points[i][1])
    c = np.log10(np.maximum([points[i][0] for i in front], 1e-12))
    e = np.log10(np.maximum([points[i][1] for i in front], 1e-12))
    cs = (c - c.min()) / max(float(c.max() - c.min()), 1e-12)
    es = (e - e.min()) / max(float(e.max() - e.min()), 1e-12)
    d = np.array([cs[-1] - cs[0], es[-1] - es[0]])
    nrm = max(float(np.hypot(*d)), 1e-12)
    dist = np.abs(d[0] * (es - es[0]) - d[1] * (cs - cs[0])) / nrm
    return front[int(np.argmax(dist))]


def equal_error_seconds(rows: Sequence[tuple[float, float, float]], error: float
                        ) -> tuple[float, str, float]:
    """When the path tracer reaches ``error``: (seconds, relation, spp).

    ``rows``: (spp, error, seconds) of one scene's path-traced renders. Sorted by spp, the
    first consecutive pair whose errors bracket ``error`` is interpolated: spp linearly in
    log spp over error, seconds linearly in log seconds over log spp; relation "=". When
    even the fewest samples are as good as ``error``: that row's seconds, relation "<" (it
    needs less). When even the most samples are worse: that row's seconds, relation ">".
    (NaN, "", NaN) for no rows.
    """
    pts = sorted((float(s), float(e), float(t)) for s, e, t in rows
                 if s > 0 and t > 0 and math.isfinite(e))
    if not pts or not math.isfinite(error):
        return math.nan, "", math.nan
    if error >= pts[0][1]:
        return pts[0][2], "<", pts[0][0]
    for (s0, e0, t0), (s1, e1, t1) in zip(pts, pts[1:], strict=False):
        if e0 >= error >= e1 and e0 > e1:
            f = (e0 - error) / (e0 - e1)
            log_s = math.log(s0) + f * (math.log(s1) - math.log(s0))
            log_t = math.log(t0) + f * (math.log(t1) - math.log(t0))
            return math.exp(log_t), "=", math.exp(log_s)
    return pts[-1][2], ">", pts[-1][0]
