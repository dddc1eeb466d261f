"""Where an image's light is wrong: ours / reference per tile of the subject's bounding box.

A per-image mean ratio can be 1 while the crown is twice too bright and the ends half too
dark. :func:`tile_ratios` splits the subject's bounding box (the pixels of the reference that
differ from its background) into ``tiles × tiles`` tiles and gives, per tile that holds at
least ``min_share`` of the reference's light, Σ luminance(ours − background) /
Σ luminance(reference − background); :func:`worst_tile_ratio` is the one farthest from 1 (in
log, so 0.5 and 2 are equally far). Luminance is Rec. 709 of linear RGB.

The background (default: the reference's most common colour) is subtracted from both images,
so a pixel that is part hair, part background counts its hair only, in either renderer.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from marschner_wgpu.errors import ArgumentError

__all__ = ["LUMINANCE", "MIN_SHARE", "TILES", "subject_box", "tile_ratios", "worst_tile_ratio"]

#: Rec. 709 luminance weights of linear RGB.
LUMINANCE = (0.2126, 0.7152, 0.0722)
#: Tiles per side of the subject's bounding box.
TILES = 4
#: Smallest share of the reference's light a tile must hold to be measured.
MIN_SHARE = 0.02


def _linear_rgb(image: np.ndarray, what: str) -> np.ndarray:
    a = np.asarray(image)
    if a.ndim != 3 or a.shape[2] not in (3, 4) or not np.issubdtype(a.dtype, np.floating):
        raise ArgumentError(f"tile_ratios: {what} must be an (H, W, 3 or 4) float image of "
                            f"linear radiance, got {a.dtype} {a.shape}")
    return a[..., :3].astype(np.float64)


def _background(rgb: np.ndarray) -> np.ndarray:
    flat = np.ascontiguousarray(rgb.reshape(-1, 3))
    values, counts = np.unique(flat, axis=0, return_counts=True)
    return values[int(np.argmax(counts))]


def subject_box(ref: np.ndarray, background: Sequence[float] | None = None
                ) -> tuple[int, int, int, int] | None:
    """(y0, y1, x0, x1), half-open, of the pixels of ``ref`` that differ from ``background``
    (default its most common colour) by more than a relative 1e-6; None when none do."""
    rgb = _linear_rgb(ref, "ref")
    bg = _background(rgb) if background is None else np.asarray(background, np.float64)
    tol = 1e-6 * max(1.0, float(np.abs(bg).max()))
    mask = np.any(np.abs(rgb - bg) > tol, axis=-1)
    if not mask.any():
        return None
    ys, xs = np.nonzero(mask.any(axis=1))[0], np.nonzero(mask.any(axis=0))[0]
    return int(ys[0]), int(ys[-1]) + 1, int(xs[0]), int(xs[-1]) + 1


def tile_ratios(ours: np.ndarray, ref: np.ndarray, tiles: int = TILES,
                min_share: float = MIN_SHARE,
                background: Sequence[float] | None = None) -> np.ndarray:
    """(tiles, tiles) float64: per tile of the subject's bounding box, ours' light over the
    reference's; NaN where the tile holds less than ``min_share`` of the reference's light
    (or the reference has none).

    ``ours``, ``ref``: (H, W, 3 or 4) linear radiance of the same size (alpha ignored).
    ``background``: linear RGB subtracted from both (default ``ref``'s most common colour).
    The box is cut into ``tiles`` nearly equal spans per axis (``numpy.array_split``).
    """
    if isinstance(tiles, bool) or not isinstance(tiles, (int, np.integer)) or tiles < 1:
        raise ArgumentError(f"tile_ratios: tiles must be a positive integer, got {tiles!r}")
    if not (0.0 <= float(min_share) <= 1.0):
        raise ArgumentError(f"tile_ratios: min_share must lie in [0, 1], got {min_share!r}")
    a, b = _linear_rgb(ours, "ours"), _linear_rgb(ref, "ref")
    if a.shape != b.shape:
        raise ArgumentError(f"tile_ratios: the images differ in size: ours {a.shape[:2]}, "
                            f"ref {b.shape[:2]}")
    bg = _background(b) if background is None else np.asarray(background, np.float64)
    out = np.full((tiles, tiles), np.nan)
    box = subject_box(b, bg)
    if box is None:
        return out
    y0, y1, x0, x1 = box
    w = np.asarray(LUMINANCE)
    la = (a[y0:y1, x0:x1] - bg) @ w
    lb = (b[y0:y1, x0:x1] - bg) @ w
    total = float(lb.sum())
    if not total > 0:
        return out
    rows = np.array_split(np.arange(y1 - y0), tiles)
    cols = np.array_split(np.arange(x1 - x0), tiles)
    for i, r in enumerate(rows):
        for j, c in enumerate(cols):
            if not len(r) or not len(c):
                continue
            ref_light = float(lb[r[0]:r[-1] + 1, c[0]:c[-1] + 1].sum())
            if ref_light >= min_share * total and ref_light > 0:
                out[i, j] = float(la[r[0]:r[-1] + 1, c[0]:c[-1] + 1].sum()) / ref_light
    return out


def worst_tile_ratio(ratios: np.ndarray) -> float:
    """The measured tile ratio farthest from 1 in log (a ratio ≤ 0 counts as farthest); NaN
    when no tile was measured."""
    r = np.asarray(ratios, dtype=np.float64).ravel()
    r = r[np.isfinite(r)]
    if not r.size:
        return math.nan
    dist = np.where(r > 0, np.abs(np.log(np.where(r > 0, r, 1.0))), np.inf)
    return float(r[int(np.argmax(dist))])
