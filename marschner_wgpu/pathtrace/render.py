"""``reference_render``: a scene path-traced by Mitsuba 3, in a subprocess per render.

The scene is written as Mitsuba XML plus a curve file (:mod:`.mitsuba_scene`) into a temporary
folder, ``python -m marschner_wgpu.pathtrace.worker`` renders it (variant ``scalar_rgb``: the
LLVM variants need a newer libLLVM than Debian 12's), and the film comes back as NumPy. The
result is shaped like our renderer's: ``hdr`` (H, W, 4) float32 linear radiance **before**
exposure, composited over ``render.background``, and ``image`` (H, W, 4) uint8, sRGB after
exposure 2**``render.exposure`` (the encode of ``tonemap.wgsl``). One difference: the hdr's
alpha channel is the film's coverage (ours is 1 everywhere), so that
:mod:`.compare` can average sub-pixel fibres per covered area.
"""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from marschner_wgpu.errors import ArgumentError, RenderError
from marschner_wgpu.extras import require
from marschner_wgpu.pathtrace.material import DEFAULT_AZIMUTHAL_ROUGHNESS
from marschner_wgpu.pathtrace.mitsuba_scene import (
    DEFAULT_MAX_DEPTH,
    SINGLE_SCATTERING,
    drawn_model,
    strand_radii,
    write_mitsuba_scene,
)

if TYPE_CHECKING:
    from marschner_wgpu.hair import HairModel
    from marschner_wgpu.scene import Scene

__all__ = ["PURPOSE", "ReferenceResult", "reference_render", "require_mitsuba", "tonemap"]

#: What the missing-Mitsuba message names.
PURPOSE = "marschner-wgpu reference"
#: Seconds a render may take before the worker is stopped (default of ``timeout``).
DEFAULT_TIMEOUT_S = 3600.0


def require_mitsuba() -> None:
    """Raise ``MissingDependencyError`` in one line (``pip install
    'marschner-wgpu[reference]'``) when Mitsuba 3 is not installed."""
    require("mitsuba", PURPOSE)


def tonemap(hdr: np.ndarray, exposure: float = 0.0) -> np.ndarray:
    """(H, W, 4) uint8: RGB scaled by 2**exposure, clipped, sRGB-encoded; alpha 255 (as our
    tonemap pass)."""
    from marschner_wgpu.model.strand_image import srgb_encode

    rgb = srgb_encode(np.asarray(hdr, dtype=np.float64)[..., :3] * 2.0**exposure)
    out = np.empty((*rgb.shape[:2], 4), dtype=np.uint8)
    out[..., :3] = np.rint(rgb * 255.0).astype(np.uint8)
    out[..., 3] = 255
    return out


@dataclasses.dataclass(eq=False)
class ReferenceResult:
    """One path-traced frame.

    Attributes
    ----------
    hdr : numpy.ndarray
        (H, W, 4) float32 linear radiance before exposure, over the background; alpha: the
        film's coverage (:attr:`alpha`).
    image : numpy.ndarray
        (H, W, 4) uint8, sRGB after exposure; alpha 255.
    alpha : numpy.ndarray
        (H, W) float32 film coverage (1 where every sample hit geometry).
    spp, max_depth : int
        Samples per pixel and Mitsuba ``max_depth`` (2 = single scattering).
    integrator : str
        ``"path"`` or ``"mw_single_unshadowed"``.
    radius : float
        Mean strand radius used (scene units).
    timings : dict of str to float
        Seconds: ``write`` (XML and curves), ``load`` and ``render`` (inside the worker),
        ``total`` (wall time including the process start).
    scene : Scene
    """

    hdr: np.ndarray
    image: np.ndarray
    alpha: np.ndarray
    spp: int
    max_depth: int
    integrator: str
    radius: float
    timings: dict[str, float]
    scene: Any

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write :attr:`image` as a PNG (or what imageio picks from the suffix), atomically."""
        import imageio.v3 as iio

        from marschner_wgpu.files import atomic_write

        path = Path(path)
        with atomic_write(path) as tmp:
            iio.imwrite(tmp, self.image, extension=path.suffix or ".png")
        return path

    def save_hdr(self, path: str | os.PathLike[str]) -> Path:
        """Write :attr:`hdr` as ``.npy``, atomically (the layout of our ``--hdr``)."""
        from marschner_wgpu.files import atomic_write

        path = Path(path)
        with atomic_write(path) as tmp, open(tmp, "wb") as fh:
            np.save(fh, self.hdr)
        return path


def _positive_int(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value <= 0:
        raise ArgumentError(f"reference_render: {name} must be a positive integer, "
                            f"got {value!r}")
    return int(value)


def reference_render(scene: Scene, *, model: HairModel | None = None, spp: int = 64,
                     bounces: int = DEFAULT_MAX_DEPTH, shadows: bool = True,
                     width: int | None = None, height: int | None = None,
                     radius: float | None = None, seed: int = 0,
                     azimuthal_roughness: float = DEFAULT_AZIMUTHAL_ROUGHNESS,
                     keep_dir: str | os.PathLike[str] | None = None,
                     timeout: float = DEFAULT_TIMEOUT_S) -> ReferenceResult:
    """Path-trace ``scene`` with Mitsuba 3 (in a subprocess) and return a
    :class:`ReferenceResult`.

    Parameters
    ----------
    scene : Scene
        Camera, lights, hair, head, material and ``render`` (size, background, exposure) are
        used; ``effects`` and our look terms (diffuse, ambient, opacity) are not.
    model : HairModel, optional
        The hair to draw (default ``mitsuba_scene.drawn_model(scene)``: what our renderer
        draws, at the scene's level of detail).
    spp : int
        Samples per pixel.
    bounces : int
        Mitsuba ``path`` ``max_depth``: 2 is single scattering (direct light at the first hit,
        with shadows), the default 32 full multiple scattering.
    shadows : bool
        False (with ``bounces=2`` only): single scattering without shadow rays, the
        worker's ``mw_single_unshadowed`` integrator (Python per sample: slower).
    width, height : int, optional
        Film size (default ``render.width`` × ``render.height``).
    radius : float, optional
        Constant strand radius; default :func:`~.mitsuba_scene.strand_radii`'s choice.
    seed : int
        Sampler seed.
    azimuthal_roughness : float
        C16's β_n (:mod:`.material`).
    keep_dir : path, optional
        Write the XML and curve file there and keep them (default: a temporary folder).
    timeout : float
        Seconds before the worker is stopped (``RenderError``).

    Raises
    ------
    MissingDependencyError
        Mitsuba 3 is not installed (checked before any work).
    RenderError
        The worker failed (its last stderr lines are in the message) or timed out.
    """
    require_mitsuba()
    spp = _positive_int("spp", spp)
    bounces = _positive_int("bounces", bounces)
    if not shadows and bounces != SINGLE_SCATTERING:
        raise ArgumentError("reference_render: shadows=False is single scattering only "
                            f"(bounces={SINGLE_SCATTERING}), got bounces={bounces}")
    integrator = "path" if shadows else "mw_single_unshadowed"
    t0 = time.perf_counter()
    model = drawn_model(scene) if model is None else model
    mean_radius = float(strand_radii(model, radius).mean()) if model.n_points else 0.0
    with tempfile.TemporaryDirectory(prefix="mw-reference-") as tmp:
        folder = Path(keep_dir) if keep_dir is not None else Path(tmp)
        if keep_dir is not None:
            folder.mkdir(parents=True, exist_ok=True)
        xml = write_mitsuba_scene(scene, folder, model=model, spp=spp, max_depth=bounces,
                                  seed=seed, radius=radius, width=width, height=height,
                                  azimuthal_roughness=azimuthal_roughness,
                                  integrator=integrator)
        out = Path(tmp) / "film.npy"
        t1 = time.perf_counter()
        cmd = [sys.executable, "-m", "marschner_wgpu.pathtrace.worker", str(xml), str(out)]
        # the worker imports this package from where the caller did, installed or not
        root = str(Path(__file__).resolve().parents[2])
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(
            [root, *filter(None, [os.environ.get("PYTHONPATH")])])}
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                                  check=False, env=env)
        except subprocess.TimeoutExpired:
            raise RenderError(f"reference_render: Mitsuba did not finish in {timeout:g} s "
                              f"({spp} spp, max_depth {bounces})") from None
        if proc.returncode != 0 or not out.is_file():
            tail = " | ".join(proc.stderr.strip().splitlines()[-3:]) or "no message"
            raise RenderError(f"reference_render: the Mitsuba worker failed (exit "
                              f"{proc.returncode}): {tail}")
        film = np.load(out)
        stats = json.loads(Path(f"{out}.json").read_text(encoding="utf-8"))
    bg = np.asarray(scene.render.background, dtype=np.float32)
    alpha = np.clip(film[..., 3], 0.0, 1.0)
    hdr = np.empty_like(film)
    hdr[..., :3] = film[..., :3] + (1.0 - alpha)[..., None] * bg
    hdr[..., 3] = alpha
    t2 = time.perf_counter()
    return ReferenceResult(
        hdr=hdr, image=tonemap(hdr, scene.render.exposure), alpha=alpha, spp=spp,
        max_depth=bounces, integrator=integrator, radius=mean_radius,
        timings={"write": t1 - t0, "load": float(stats["load_s"]),
                 "render": float(stats["render_s"]), "total": t2 - t0},
        scene=scene)
