"""Compare two renders: per-channel means over hair pixels, their ratios, chromaticity, FLIP,
a diff image; and coverage-normalised radiance for sub-pixel strands.

Inputs (:func:`load_render`): a PNG (sRGB after exposure: decoded to linear), a ``.npy`` (our
``--hdr`` or the reference's: (H, W, 3 or 4) linear radiance before exposure) or an ``.exr``
(linear; needs the ``OpenEXR`` package). Means and ratios are over linear values; FLIP and the
diff image use the display images (HDR inputs tone-mapped as ``tonemap.wgsl`` does: exposure,
clip, sRGB). A PNG is already after exposure, so compare a PNG with a ``.npy`` only at
exposure 0, or compare like with like.

**Hair pixels** are the pixels that differ from the background: the image's most common colour
(exact for both renderers: our clear colour and the reference's zero-alpha pixels are exactly
``render.background``), or a colour given. ``mask_from`` picks whose pixels count ("A", "B",
their union or their intersection).

**Coverage.** Our renderer draws every strand one pixel wide; a path tracer draws a fibre of
its true radius, usually a small fraction of a pixel, so a plain pixel mean of the reference
is its radiance times its coverage. The reference's ``.npy`` keeps the film's coverage in its
alpha channel (ours is 1 everywhere), and an input with alpha below 1 somewhere is averaged
per covered area: Σ (rgb − (1 − α)·background) / Σ α over the hair pixels
(:func:`coverage_mean`), the radiance of the fibres themselves. With ``coverage=False`` (or a
PNG, which has no coverage) the plain mean is used.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from marschner_wgpu.errors import ArgumentError, MarschnerError
from marschner_wgpu.extras import require

if TYPE_CHECKING:
    pass

__all__ = [
    "MASK_FROM",
    "Comparison",
    "LoadedRender",
    "background_color",
    "compare_renders",
    "coverage_mean",
    "hair_mask",
    "load_render",
    "srgb_decode",
]

MASK_FROM = ("A", "B", "union", "both")


def srgb_decode(x: Any) -> np.ndarray:
    """Inverse of the sRGB encode (IEC 61966-2-1), float64.

    >>> srgb_decode([0.0, 0.04045, 1.0]).round(6).tolist()
    [0.0, 0.003131, 1.0]
    """
    x = np.asarray(x, dtype=np.float64)
    return np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4)


@dataclasses.dataclass(eq=False)
class LoadedRender:
    """One input of a comparison.

    ``linear``: (H, W, 3) float64 linear RGB (a PNG decoded: after its exposure; HDR inputs:
    before exposure). ``display``: (H, W, 3) float32 in [0, 1], what a viewer sees.
    ``kind``: "png", "npy" or "exr". ``alpha``: (H, W) coverage of an HDR input with an
    alpha channel that is not 1 everywhere (a reference's film), else None.
    """

    linear: np.ndarray
    display: np.ndarray
    kind: str
    path: Path | None = None
    alpha: np.ndarray | None = None

    @property
    def shape(self) -> tuple[int, int]:
        return self.linear.shape[:2]  # type: ignore[return-value]


def _read_exr(path: Path) -> np.ndarray:
    try:
        import OpenEXR  # type: ignore[import-not-found]
    except ImportError:
        raise MarschnerError(f"{path}: reading .exr needs the OpenEXR package, which is not "
                             "installed: pip install openexr (or compare .npy files)") from None
    with OpenEXR.File(str(path)) as f:
        channels = f.channels()
        for name in ("RGBA", "RGB"):
            if name in channels:
                return np.asarray(channels[name].pixels, dtype=np.float64)
        if all(c in channels for c in "RGB"):
            return np.stack([np.asarray(channels[c].pixels, dtype=np.float64) for c in "RGB"],
                            axis=-1)
    raise ArgumentError(f"{path}: expected R, G and B channels, found {sorted(channels)}")


def _rgb(a: np.ndarray, what: str) -> np.ndarray:
    if a.ndim == 2:
        a = a[..., None]
    if a.ndim != 3 or a.shape[2] not in (1, 3, 4):
        raise ArgumentError(f"{what}: expected an (H, W), (H, W, 3) or (H, W, 4) image, "
                            f"got shape {a.shape}")
    if a.shape[2] == 1:
        a = np.repeat(a, 3, axis=2)
    return a[..., :3]


def load_render(source: str | os.PathLike[str] | np.ndarray, *,
                exposure: float = 0.0) -> LoadedRender:
    """Read a PNG, ``.npy`` or ``.exr`` (or take an array: uint8 is a display image, floats
    are linear HDR). ``exposure`` (EV) tone-maps HDR inputs for the display image."""
    from marschner_wgpu.model.strand_image import srgb_encode

    if isinstance(source, np.ndarray):
        a, kind, path = source, ("png" if source.dtype == np.uint8 else "npy"), None
    else:
        path = Path(source)
        if not path.is_file():
            raise ArgumentError(f"{path}: no such file")
        suffix = path.suffix.lower()
        if suffix == ".npy":
            try:
                a = np.load(path, allow_pickle=False)
            except (ValueError, OSError) as e:
                raise ArgumentError(f"{path}: not a NumPy .npy image ({e})") from None
            kind = "npy"
        elif suffix == ".exr":
            a, kind = _read_exr(path), "exr"
        elif suffix == ".png":
            import imageio.v3 as iio

            a, kind = np.asarray(iio.imread(path)), "png"
        else:
            raise ArgumentError(f"{path}: expected a .png, .npy or .exr file")
    what = str(path) if path is not None else "image"
    a = np.asarray(a)
    rgb = _rgb(a, what)
    alpha = None
    if kind != "png" and a.ndim == 3 and a.shape[2] == 4:
        al = a[..., 3].astype(np.float64)
        if np.all(np.isfinite(al)) and np.any(al < 1.0):
            alpha = np.clip(al, 0.0, 1.0)
    if kind == "png":
        if rgb.dtype != np.uint8:
            raise ArgumentError(f"{what}: expected an 8-bit PNG, got {rgb.dtype}")
        display = rgb.astype(np.float64) / 255.0
        linear = srgb_decode(display)
    else:
        if not np.issubdtype(rgb.dtype, np.floating):
            raise ArgumentError(f"{what}: expected floating-point HDR values, got {rgb.dtype}")
        linear = rgb.astype(np.float64)
        if not np.all(np.isfinite(linear)):
            raise ArgumentError(f"{what}: has non-finite values")
        display = srgb_encode(linear * 2.0**exposure)
    return LoadedRender(linear=linear, display=display.astype(np.float32), kind=kind, path=path,
                        alpha=alpha)


def background_color(image: LoadedRender) -> np.ndarray:
    """The most common colour of ``image`` (linear RGB): its background when it has one."""
    flat = np.ascontiguousarray(image.linear.reshape(-1, 3))
    values, counts = np.unique(flat, axis=0, return_counts=True)
    return values[int(np.argmax(counts))]


def hair_mask(image: LoadedRender, background: Sequence[float] | None = None) -> np.ndarray:
    """(H, W) bool: pixels whose colour differs from ``background`` (default
    :func:`background_color`), or that have coverage (``alpha`` > 0). A PNG differs by at least
    one 8-bit step; HDR by more than a relative 1e-6."""
    bg = np.asarray(background if background is not None else background_color(image),
                    dtype=np.float64)
    if image.kind == "png":
        from marschner_wgpu.model.strand_image import srgb_encode

        step = np.abs(np.rint(image.display.astype(np.float64) * 255.0)
                      - np.rint(srgb_encode(bg) * 255.0))
        return np.any(step >= 1.0, axis=-1)
    tol = 1e-6 * max(1.0, float(np.abs(bg).max()))
    mask = np.any(np.abs(image.linear - bg) > tol, axis=-1)
    return mask if image.alpha is None else mask | (image.alpha > 0)


def coverage_mean(image: LoadedRender, mask: np.ndarray,
                  background: Sequence[float] | None = None, *,
                  coverage: bool = True) -> tuple[float, float, float]:
    """Per-channel mean linear radiance over ``mask``: per covered area,
    Σ (rgb − (1 − α)·background) / Σ α, when ``image`` has coverage (``alpha``) and
    ``coverage`` is true; else the plain mean. NaN when nothing is covered."""
    if not mask.any():
        return (math.nan,) * 3
    if image.alpha is None or not coverage:
        return tuple(float(x) for x in image.linear[mask].mean(axis=0))  # type: ignore
    bg = np.asarray(background if background is not None else background_color(image),
                    dtype=np.float64)
    al = image.alpha[mask]
    area = float(al.sum())
    if area <= 0:
        return (math.nan,) * 3
    hair = image.linear[mask] - (1.0 - al)[:, None] * bg
    return tuple(float(x) for x in hair.sum(axis=0) / area)  # type: ignore


@dataclasses.dataclass(frozen=True)
class Comparison:
    """What :func:`compare_renders` measured; :meth:`table` prints it."""

    mean_a: tuple[float, float, float]
    mean_b: tuple[float, float, float]
    pixels: int
    total_pixels: int
    mask_from: str
    flip_mean: float
    flip_hair: float
    kinds: tuple[str, str]
    #: Whether A's and B's means are per covered area (:func:`coverage_mean`).
    per_coverage: tuple[bool, bool] = (False, False)

    @property
    def ratio(self) -> tuple[float, float, float]:
        """A/B per channel (nan where B's mean is 0)."""
        return tuple(a / b if b else math.nan
                     for a, b in zip(self.mean_a, self.mean_b, strict=True))  # type: ignore

    @staticmethod
    def _chroma(m: Sequence[float]) -> tuple[float, float]:
        return (m[0] / m[1], m[2] / m[1]) if m[1] else (math.nan, math.nan)

    @property
    def chroma_a(self) -> tuple[float, float]:
        """(r/g, b/g) of A's means."""
        return self._chroma(self.mean_a)

    @property
    def chroma_b(self) -> tuple[float, float]:
        """(r/g, b/g) of B's means."""
        return self._chroma(self.mean_b)

    @property
    def luminance_ratio(self) -> float:
        """A/B of the Rec. 709 luminance of the means."""
        w = (0.2126, 0.7152, 0.0722)
        la = sum(x * y for x, y in zip(self.mean_a, w, strict=True))
        lb = sum(x * y for x, y in zip(self.mean_b, w, strict=True))
        return la / lb if lb else math.nan

    def table(self, names: tuple[str, str] = ("A", "B")) -> str:
        """A small text table (see ``marschner-wgpu compare``)."""
        a, b = names
        lines = [f"hair pixels: {self.pixels} of {self.total_pixels} (mask from "
                 f"{self.mask_from}); means are linear radiance",
                 f"{'':12s}{'r':>11s}{'g':>11s}{'b':>11s}{'r/g':>9s}{'b/g':>9s}"]

        def row(label: str, m: Sequence[float], c: Sequence[float]) -> str:
            return (f"{label:12s}" + "".join(f"{x:11.5g}" for x in m)
                    + "".join(f"{x:9.3f}" for x in c))

        lines.append(row(f"mean {a}", self.mean_a, self.chroma_a))
        lines.append(row(f"mean {b}", self.mean_b, self.chroma_b))
        ca, cb = self.chroma_a, self.chroma_b
        lines.append(row(f"{a}/{b}", self.ratio,
                         (ca[0] / cb[0] if cb[0] else math.nan,
                          ca[1] / cb[1] if cb[1] else math.nan)))
        lines.append(f"luminance {a}/{b}: {self.luminance_ratio:.4f}")
        for name, per in zip(names, self.per_coverage, strict=True):
            if per:
                lines.append(f"{name}'s means are per covered area (its alpha: sub-pixel "
                             "fibres)")
        lines.append(f"FLIP (display images): mean {self.flip_mean:.4f} over the image, "
                     f"{self.flip_hair:.4f} over hair pixels")
        return "\n".join(lines)


def _flip_map(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, float]:
    flip = require("flip_evaluator", "marschner-wgpu compare (FLIP)")
    err, mean, _ = flip.evaluate(np.ascontiguousarray(a, dtype=np.float32),
                                 np.ascontiguousarray(b, dtype=np.float32), "LDR",
                                 applyMagma=False)
    return np.asarray(err, dtype=np.float64).reshape(a.shape[:2]), float(mean)


def compare_renders(a: LoadedRender | str | os.PathLike[str] | np.ndarray,
                    b: LoadedRender | str | os.PathLike[str] | np.ndarray, *,
                    mask_from: str = "A", background: Sequence[float] | None = None,
                    exposure: float = 0.0, coverage: bool = True,
                    diff: str | os.PathLike[str] | None = None) -> Comparison:
    """Compare render ``a`` with reference ``b`` (paths, arrays or :class:`LoadedRender`).

    ``background`` (linear RGB): the colour that is not hair (default: each image's most
    common colour). ``coverage``: average an input that has coverage per covered area
    (:func:`coverage_mean`). ``diff``: write a PNG of three panels, A | B | FLIP error (magma,
    0 black to 1 pale yellow; B is FLIP's reference).
    """
    if mask_from not in MASK_FROM:
        raise ArgumentError(f"mask_from must be one of {MASK_FROM}, got {mask_from!r}")
    ra = a if isinstance(a, LoadedRender) else load_render(a, exposure=exposure)
    rb = b if isinstance(b, LoadedRender) else load_render(b, exposure=exposure)
    if ra.shape != rb.shape:
        raise ArgumentError(f"the images differ in size: A is {ra.shape[1]}×{ra.shape[0]}, "
                            f"B is {rb.shape[1]}×{rb.shape[0]}")
    ma, mb = hair_mask(ra, background), hair_mask(rb, background)
    mask = {"A": ma, "B": mb, "union": ma | mb, "both": ma & mb}[mask_from]
    n = int(mask.sum())
    mean_a = coverage_mean(ra, mask, background, coverage=coverage)
    mean_b = coverage_mean(rb, mask, background, coverage=coverage)
    err, flip_mean = _flip_map(rb.display, ra.display)
    flip_hair = float(err[mask].mean()) if n else math.nan
    if diff is not None:
        _write_diff(diff, ra.display, rb.display, err)
    return Comparison(mean_a=mean_a, mean_b=mean_b, pixels=n, total_pixels=int(mask.size),
                      mask_from=mask_from, flip_mean=flip_mean, flip_hair=flip_hair,
                      kinds=(ra.kind, rb.kind),
                      per_coverage=(coverage and ra.alpha is not None,
                                    coverage and rb.alpha is not None))


def _magma(x: np.ndarray) -> np.ndarray:
    """A compact magma-like ramp (black → purple → orange → pale yellow) for [0, 1]."""
    stops = np.array([[0.0, 0.0, 0.016], [0.231, 0.059, 0.439], [0.549, 0.161, 0.506],
                      [0.871, 0.287, 0.408], [0.996, 0.624, 0.427], [0.988, 0.992, 0.749]])
    t = np.clip(x, 0.0, 1.0) * (len(stops) - 1)
    i = np.minimum(t.astype(int), len(stops) - 2)
    f = (t - i)[..., None]
    return stops[i] * (1.0 - f) + stops[i + 1] * f


def _write_diff(path: str | os.PathLike[str], a: np.ndarray, b: np.ndarray,
                err: np.ndarray) -> None:
    from marschner_wgpu.testing import save_png

    gap = np.ones((a.shape[0], 2, 3))
    save_png(path, np.concatenate([a, gap, b, gap, _magma(err)], axis=1))
