"""Where an image's light is wrong: ours / reference per tile of the subject's bounding box.

The one per-tile metric of the project (issue 23/24), used by ``bench accuracy``
(:func:`worst_tile_ratio`) and ``bench pathtrace`` (:func:`tile_grid`, :func:`tiles_inside`).
A per-image mean ratio can be 1 while the crown is twice too bright and the ends half too
dark. :func:`tile_grid` splits the subject's bounding box (:func:`subject_box`: the pixels
that differ from the background in either image) into ``tiles × tiles`` tiles and gives, per
tile, its share of the reference's light and, where that share is at least ``min_share``,
the ratio Σ luminance(ours − background) / Σ luminance(reference − background);
:func:`tile_ratios` is that ratio grid alone, :func:`worst_tile_ratio` the ratio farthest
from 1 (in log, so 0.5 and 2 are equally far), :func:`tiles_inside` whether every measured
ratio lies in :data:`BAND` (issue 23's band).

Light is **luminance** (Rec. 709 of linear RGB), not Σ rgb: a tile is wrong by what the eye
sees, so a green error weighs more than a blue one. (On a grey subject the two agree.)

The background (default: the reference's most common colour) is subtracted from both images,
so a pixel that is part hair, part background counts its hair only, in either renderer.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from marschner_wgpu.errors import ArgumentError

__all__ = ["BAND", "LUMINANCE", "MIN_SHARE", "TILES", "TileGrid", "subject_box", "tile_grid",
           "tile_ratios", "tiles_inside", "worst_tile_ratio"]

#: Rec. 709 luminance weights of linear RGB.
LUMINANCE = (0.2126, 0.7152, 0.0722)
#: Tiles per side of the subject's bounding box.
TILES = 4
#: Smallest share of the reference's light a tile must hold to be measured.
MIN_SHARE = 0.02
#: Issue 23's band on every measured tile's ratio ours / reference.
BAND = (0.75, 1.33)


@dataclasses.dataclass(frozen=True)
class TileGrid:
    """:func:`tile_grid`'s answer. ``ratio``: (tiles, tiles) ours / reference, NaN where not
    measured; ``share``: (tiles, tiles) each tile's share of the reference's light (0 where
    the reference has none); rows top to bottom. ``box``: :func:`subject_box`, or None."""

    ratio: np.ndarray
    share: np.ndarray
    box: tuple[int, int, int, int] | None

    @property
    def min(self) -> float:
        """The smallest measured ratio; NaN when no tile was measured."""
        r = self.ratio[np.isfinite(self.ratio)]
        return float(r.min()) if r.size else math.nan

    @property
    def max(self) -> float:
        """The largest measured ratio; NaN when no tile was measured."""
        r = self.ratio[np.isfinite(self.ratio)]
        return float(r.max()) if r.size else math.nan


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


def subject_box(ref: np.ndarray, *others: np.ndarray,
                background: Sequence[float] | None = None
                ) -> tuple[int, int, int, int] | None:
    """(y0, y1, x0, x1), half-open, of the pixels of ``ref`` or any of ``others`` (same size)
    that differ from ``background`` (default ``ref``'s most common colour) by more than a
    relative 1e-6; None when none do."""
    rgb = _linear_rgb(ref, "ref")
    bg = _background(rgb) if background is None else np.asarray(background, np.float64)
    tol = 1e-6 * max(1.0, float(np.abs(bg).max()))
    mask = np.zeros(rgb.shape[:2], bool)
    for img in (rgb, *(_linear_rgb(o, "ours") for o in others)):
        mask |= np.any(np.abs(img - bg) > tol, axis=-1)
    if not mask.any():
        return None
    ys, xs = np.nonzero(mask.any(axis=1))[0], np.nonzero(mask.any(axis=0))[0]
    return int(ys[0]), int(ys[-1]) + 1, int(xs[0]), int(xs[-1]) + 1


def tile_grid(ours: np.ndarray, ref: np.ndarray, tiles: int = TILES,
              min_share: float = MIN_SHARE,
              background: Sequence[float] | None = None) -> TileGrid:
    """Per tile of the subject's bounding box (:func:`subject_box` of both images), the share
    of the reference's light and ours' light over the reference's, NaN where the share is
    below ``min_share`` (or the reference has no light).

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
    ratio, share = np.full((tiles, tiles), np.nan), np.zeros((tiles, tiles))
    box = subject_box(b, a, background=bg)
    if box is None:
        return TileGrid(ratio, share, None)
    y0, y1, x0, x1 = box
    w = np.asarray(LUMINANCE)
    la = (a[y0:y1, x0:x1] - bg) @ w
    lb = (b[y0:y1, x0:x1] - bg) @ w
    total = float(lb.sum())
    if not total > 0:
        return TileGrid(ratio, share, box)
    rows = np.array_split(np.arange(y1 - y0), tiles)
    cols = np.array_split(np.arange(x1 - x0), tiles)
    for i, r in enumerate(rows):
        for j, c in enumerate(cols):
            if not len(r) or not len(c):
                continue
            ref_light = float(lb[r[0]:r[-1] + 1, c[0]:c[-1] + 1].sum())
            share[i, j] = ref_light / total
            if ref_light >= min_share * total and ref_light > 0:
                ratio[i, j] = float(la[r[0]:r[-1] + 1, c[0]:c[-1] + 1].sum()) / ref_light
    return TileGrid(ratio, share, box)


def tile_ratios(ours: np.ndarray, ref: np.ndarray, tiles: int = TILES,
                min_share: float = MIN_SHARE,
                background: Sequence[float] | None = None) -> np.ndarray:
    """(tiles, tiles) float64: :func:`tile_grid`'s ``ratio`` (NaN where not measured)."""
    return tile_grid(ours, ref, tiles, min_share, background).ratio


def tiles_inside(ratios: np.ndarray, band: tuple[float, float] = BAND) -> bool:
    """Every measured (finite) ratio within ``band``, ends included; False when no tile was
    measured."""
    r = np.asarray(ratios, dtype=np.float64).ravel()
    r = r[np.isfinite(r)]
    return bool(r.size) and bool(np.all((r >= band[0]) & (r <= band[1])))


def worst_tile_ratio(ratios: np.ndarray) -> float:
    """The measured tile ratio farthest from 1 in log (a ratio ≤ 0 counts as farthest); NaN
    when no tile was measured."""
    r = np.asarray(ratios, dtype=np.float64).ravel()
    r = r[np.isfinite(r)]
    if not r.size:
        return math.nan
    dist = np.where(r > 0, np.abs(np.log(np.where(r > 0, r, 1.0))), np.inf)
    return float(r[int(np.argmax(dist))])
