"""Image comparison against golden PNGs (max_abs and mean FLIP), and the lavapipe check; the
package face :mod:`marschner_wgpu.testing` re-exports them (its docstring explains the measures)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from marschner_wgpu.extras import require

__all__ = [
    "DEFAULT_MAX_ABS",
    "DEFAULT_MAX_FLIP",
    "ImageComparison",
    "assert_image_matches_golden",
    "compare_images",
    "expect_lavapipe",
    "lavapipe_expected",
    "load_png",
    "save_png",
    "to_float",
    "to_uint8",
]

#: Default largest channel difference, [0, 1] units: two uint8 steps, the rounding slack
#: between LLVM/Mesa builds of lavapipe; any real shading change moves pixels by more.
DEFAULT_MAX_ABS = 2.0 / 255.0
#: Default largest mean FLIP error. Two-step noise over every pixel stays well below it; a
#: visible global change of colour or exposure exceeds it.
DEFAULT_MAX_FLIP = 0.005


def lavapipe_expected() -> bool:
    """True when the environment says the tests must run on lavapipe (``CI=true`` or
    ``MARSCHNER_EXPECT_LAVAPIPE=1``)."""
    return (os.environ.get("CI", "").lower() == "true"
            or os.environ.get("MARSCHNER_EXPECT_LAVAPIPE") == "1")


def expect_lavapipe() -> bool:
    """Whether the process's wgpu adapter is lavapipe; raise when it was expected and is not.

    Returns
    -------
    bool
        True on lavapipe. False on another adapter (or none) when lavapipe is not expected:
        the caller should then skip image comparisons, saying why.

    Raises
    ------
    AssertionError
        Lavapipe is expected (:func:`lavapipe_expected`) and not in use.
    """
    from marschner_wgpu import gpu
    from marschner_wgpu.errors import DeviceError

    if gpu.is_lavapipe():
        return True
    if lavapipe_expected():
        try:
            found = gpu.adapter_info()["name"]
        except DeviceError as e:
            found = f"no adapter ({e})"
        raise AssertionError(
            "lavapipe was expected (CI=true or MARSCHNER_EXPECT_LAVAPIPE=1) but the wgpu "
            f"adapter is {found}; install mesa-vulkan-drivers (scripts/setup.sh) or select it "
            "with MARSCHNER_WGPU_ADAPTER=llvmpipe")
    return False


# --- conversions ----------------------------------------------------------------------------


def to_float(image: np.ndarray) -> np.ndarray:
    """An image as float64: uint8 divided by 255, floats unchanged."""
    a = np.asarray(image)
    if a.dtype == np.uint8:
        return a.astype(np.float64) / 255.0
    if np.issubdtype(a.dtype, np.floating):
        return a.astype(np.float64)
    raise TypeError(f"image dtype must be uint8 or floating, got {a.dtype}")


def to_uint8(image: np.ndarray) -> np.ndarray:
    """An image as uint8: floats in [0, 1] are clipped and rounded; must be finite."""
    a = np.asarray(image)
    if a.dtype == np.uint8:
        return a
    f = to_float(a)
    bad = int(np.count_nonzero(~np.isfinite(f)))
    if bad:
        raise ValueError(f"image has {bad} non-finite values (NaN or inf): expected finite")
    return np.rint(np.clip(f, 0.0, 1.0) * 255.0).astype(np.uint8)


def _rgb(f: np.ndarray) -> np.ndarray:
    """(H, W, 3) float32 in [0, 1] for FLIP: grey is repeated, alpha is dropped."""
    if f.ndim == 2:
        f = f[..., None]
    if f.shape[-1] == 1:
        f = np.repeat(f, 3, axis=-1)
    return np.ascontiguousarray(np.clip(f[..., :3], 0.0, 1.0), dtype=np.float32)


def load_png(path: str | os.PathLike[str]) -> np.ndarray:
    """Read a PNG as uint8 (H, W) or (H, W, C)."""
    import imageio.v3 as iio

    return np.asarray(iio.imread(Path(path)))


def save_png(path: str | os.PathLike[str], image: np.ndarray) -> Path:
    """Write an image (uint8, or float in [0, 1]) as a lossless PNG, atomically."""
    import imageio.v3 as iio

    from marschner_wgpu.files import atomic_write

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path) as tmp:
        iio.imwrite(tmp, to_uint8(image), extension=".png")
    return path


# --- comparison -----------------------------------------------------------------------------


@dataclass(frozen=True)
class ImageComparison:
    """Result of :func:`compare_images`; ``bool(result)`` is ``result.passed``."""

    max_abs_diff: float  #: largest channel difference, [0, 1] units
    mean_flip: float  #: mean FLIP error of the RGB channels
    pixels_over: int  #: pixels with some channel difference above ``max_abs``
    max_abs: float  #: tolerance used
    max_flip: float  #: tolerance used
    shape: tuple[int, ...]

    @property
    def passed(self) -> bool:
        return self.max_abs_diff <= self.max_abs and self.mean_flip <= self.max_flip

    def __bool__(self) -> bool:
        return self.passed

    def describe(self) -> str:
        """One line: each measure against its tolerance."""
        return (f"max abs diff {self.max_abs_diff:.5f} ({self.max_abs_diff * 255:.1f}/255, "
                f"tolerance {self.max_abs:.5f}) in {self.pixels_over} pixel(s); mean FLIP "
                f"{self.mean_flip:.6f} (tolerance {self.max_flip:.6f})")


def _flip(ref: np.ndarray, test: np.ndarray) -> tuple[float, np.ndarray]:
    flip_evaluator = require("flip_evaluator", "compare_images (golden images)")
    # flip_evaluator returns 0.0 for uint8 input without complaint: always pass floats.
    error_map, mean, _ = flip_evaluator.evaluate(_rgb(ref), _rgb(test), "LDR",
                                                 applyMagma=False)
    return float(mean), np.asarray(error_map)


def compare_images(ref: np.ndarray, test: np.ndarray, *, max_abs: float = DEFAULT_MAX_ABS,
                   max_flip: float = DEFAULT_MAX_FLIP) -> ImageComparison:
    """Compare two images of the same shape.

    Parameters
    ----------
    ref, test : numpy.ndarray
        (H, W), (H, W, 3) or (H, W, 4); uint8 or float in [0, 1] (may differ between the two).
    max_abs : float
        Largest accepted channel difference in [0, 1] units.
    max_flip : float
        Largest accepted mean FLIP error (RGB, LDR).

    Raises
    ------
    ValueError
        Different shapes, or non-finite values.
    """
    a, b = to_float(ref), to_float(test)
    if a.shape != b.shape:
        raise ValueError(f"image shapes differ: reference {a.shape}, test {b.shape}")
    for name, img in (("reference", a), ("test", b)):
        bad = int(np.count_nonzero(~np.isfinite(img)))
        if bad:
            raise ValueError(f"{name} image has {bad} non-finite values: expected finite")
    diff = np.abs(a - b)
    per_pixel = diff if diff.ndim == 2 else diff.max(axis=-1)
    mean_flip, _ = _flip(a, b)
    return ImageComparison(max_abs_diff=float(diff.max(initial=0.0)), mean_flip=mean_flip,
                           pixels_over=int(np.count_nonzero(per_pixel > max_abs)),
                           max_abs=float(max_abs), max_flip=float(max_flip),
                           shape=tuple(a.shape))


def _diff_image(a: np.ndarray, b: np.ndarray, max_abs: float) -> np.ndarray:
    """Grey: the difference scaled so the largest is white; red: pixels over tolerance."""
    diff = np.abs(to_float(a) - to_float(b))
    per_pixel = diff if diff.ndim == 2 else diff.max(axis=-1)
    peak = float(per_pixel.max(initial=0.0))
    grey = per_pixel / peak if peak > 0 else per_pixel
    out = np.repeat(grey[..., None], 3, axis=-1)
    over = per_pixel > max_abs
    out[over] = (1.0, 0.0, 0.0)
    return to_uint8(out)


def assert_image_matches_golden(image: np.ndarray, golden_path: str | os.PathLike[str], *,
                                max_abs: float = DEFAULT_MAX_ABS,
                                max_flip: float = DEFAULT_MAX_FLIP,
                                failure_dir: str | os.PathLike[str] | None = None,
                                regenerate: bool = False) -> ImageComparison | None:
    """Assert that ``image`` matches the PNG at ``golden_path``.

    The image is quantised to uint8 first, exactly as a golden is stored.

    Parameters
    ----------
    image : numpy.ndarray
        uint8, or float in [0, 1].
    golden_path : path
        The golden PNG, e.g. ``tests/goldens/<name>.png``.
    max_abs, max_flip : float
        Tolerances, see :func:`compare_images`. A test that loosens them says why beside it.
    failure_dir : path, optional
        Where ``<name>-expected.png``, ``<name>-actual.png`` and ``<name>-diff.png`` go on a
        failure (default ``tests/golden-failures``, relative to the working directory).
    regenerate : bool
        Write ``image`` as the new golden instead of comparing, and return None. Review the
        new file before committing it.

    Returns
    -------
    ImageComparison or None
        The comparison (passed), or None when regenerating.

    Raises
    ------
    AssertionError
        The golden is missing (run ``pytest --regenerate-goldens``), the shapes differ, or a
        tolerance is exceeded; the message names the files written.
    """
    golden_path = Path(golden_path)
    actual = to_uint8(image)
    if regenerate:
        save_png(golden_path, actual)
        return None
    name = golden_path.stem
    fail_dir = Path(failure_dir) if failure_dir is not None else Path("tests/golden-failures")
    actual_path = fail_dir / f"{name}-actual.png"
    if not golden_path.exists():
        save_png(actual_path, actual)
        raise AssertionError(
            f"golden image {golden_path} does not exist: run `pytest --regenerate-goldens` to "
            f"create it (and look at it before committing); this run's image is {actual_path}")
    expected = load_png(golden_path)
    if expected.shape != actual.shape:
        save_png(actual_path, actual)
        raise AssertionError(f"golden {golden_path} has shape {expected.shape}, the image has "
                             f"{actual.shape}; actual image written to {actual_path}")
    result = compare_images(expected, actual, max_abs=max_abs, max_flip=max_flip)
    if result.passed:
        return result
    expected_path = save_png(fail_dir / f"{name}-expected.png", expected)
    save_png(actual_path, actual)
    diff_path = save_png(fail_dir / f"{name}-diff.png", _diff_image(expected, actual, max_abs))
    raise AssertionError(f"image differs from golden {golden_path}: {result.describe()}; "
                         f"wrote {expected_path}, {actual_path}, {diff_path}")
