"""Float64 twins of ``wgsl/mw_coverage.wgsl``: the fraction of a pixel a strand fragment
covers, drawn as a line or as a ribbon (same names without ``mw_``, same guards).

All lengths are pixels, framebuffer coordinates (x right, y down). ``dir`` is a strand's screen
direction (any length; arrays of shape (..., 2)), ``d`` a fragment's signed distance from the
centreline, ``f = max(|u_x|, |u_y|)`` of the unit direction u (floored at
:data:`COVERAGE_DIR_MIN`). Derivations: ``docs/coverage.md``.

Examples
--------
>>> float(line_coverage(0.25, [1.0, 0.0]))
0.25
>>> round(float(line_coverage(0.5, [1.0, 1.0])), 6)      # f = 1/√2
0.707107
>>> float(ribbon_coverage(3.0, [1.0, 0.0], 0.0)), float(ribbon_coverage(0.5, [1.0, 0.0], 0.5))
(1.0, 0.25)
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = [
    "COVERAGE_DIR_MIN",
    "coverage_spacing",
    "coverage_unit",
    "line_coverage",
    "line_distance",
    "line_fragment_coverage",
    "ribbon_coverage",
]

#: ``MW_COVERAGE_DIR_MIN``: floor on f; a zero screen direction counts as a diagonal one
#: (f = 1/√2, the smallest f of a unit vector).
COVERAGE_DIR_MIN = 0.70710678


def _vec(v: Any) -> np.ndarray:
    return np.asarray(v, dtype=np.float64)


def coverage_unit(dir_px: Any) -> np.ndarray:
    """The unit vector of ``dir_px`` (0 for a zero vector)."""
    d = _vec(dir_px)
    n = np.sqrt(np.sum(d * d, axis=-1, keepdims=True))
    return np.divide(d, n, out=np.zeros_like(d), where=n > 0)


def coverage_spacing(dir_px: Any) -> np.ndarray:
    """f = max(|u_x|, |u_y|) of the unit u of ``dir_px``, floored at COVERAGE_DIR_MIN."""
    u = coverage_unit(dir_px)
    return np.maximum(np.max(np.abs(u), axis=-1), COVERAGE_DIR_MIN)


def line_coverage(width_px: Any, dir_px: Any) -> np.ndarray:
    """``mw_line_coverage``: clamp(w / max(|d_x|, |d_y|, COVERAGE_DIR_MIN), 0, 1) for the unit
    screen direction d (one fragment per major-axis pixel: Σ = w·L for w ≤ f)."""
    d = _vec(dir_px)
    f = np.maximum(np.max(np.abs(d), axis=-1), COVERAGE_DIR_MIN)
    return np.clip(_vec(width_px) / f, 0.0, 1.0)


def line_distance(frag_px: Any, line_px: Any, dir_px: Any) -> np.ndarray:
    """``mw_line_distance``: cross(u, frag − line), the signed normal distance (pixels)."""
    u = coverage_unit(dir_px)
    e = _vec(frag_px) - _vec(line_px)
    return u[..., 0] * e[..., 1] - u[..., 1] * e[..., 0]


def line_fragment_coverage(width_px: Any, dir_px: Any, d_px: Any) -> np.ndarray:
    """``mw_line_fragment_coverage``: :func:`line_coverage` for the fragment whose minor-axis
    offset from the line, d/u_x (x-major, |u_x| ≥ |u_y|) or −d/u_y (y-major), is in
    [−1/2, 1/2) (the nearest centre of its column, ties to the top-left), else 0."""
    u = coverage_unit(dir_px)
    x_major = np.abs(u[..., 0]) >= np.abs(u[..., 1])
    major = np.where(x_major, u[..., 0], -u[..., 1])
    minor = _vec(d_px) / np.where(major == 0.0, 1.0, major)
    nearest = (minor >= -0.5) & (minor < 0.5)
    return np.where(nearest, line_coverage(width_px, u), 0.0)


def ribbon_coverage(width_px: Any, dir_px: Any, d_px: Any) -> np.ndarray:
    """``mw_ribbon_coverage``: the overlap of the band [d − w/2, d + w/2] with the pixel
    footprint [−f/2, f/2] along the normal, over f, clamped to [0, 1]."""
    f = coverage_spacing(dir_px)
    h = 0.5 * np.maximum(_vec(width_px), 0.0)
    d = _vec(d_px)
    overlap = np.minimum(d + h, 0.5 * f) - np.maximum(d - h, -0.5 * f)
    return np.clip(overlap / f, 0.0, 1.0)
