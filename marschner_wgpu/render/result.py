"""The result of one render: the image, the HDR radiance, timings and the plan."""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import Any

import numpy as np

from marschner_wgpu.errors import RenderError

__all__ = ["RenderResult"]


@dataclasses.dataclass(eq=False)
class RenderResult:
    """One rendered frame.

    Attributes
    ----------
    image : numpy.ndarray
        (H, W, 4) uint8, sRGB encoded after exposure; alpha 255.
    hdr : numpy.ndarray or None
        (H, W, 4) float32 linear radiance **before** exposure (MSAA resolved); None when the
        render was asked not to read it back.
    timings : dict of str to float
        Milliseconds: ``load`` (scene, hair and head), ``bake`` (LUT bake recording, 0 on a
        cache hit), ``encode`` (uniforms, buffers and command recording), ``gpu`` (submit to
        the end of the blocking readback), ``total``.
    plan : EffectPlan
        The plan the frame was rendered from.
    scene : Scene
    stats : dict of str to int
        ``chunks`` (hair draws) and ``strands``.
    outputs : dict
        What passes left for inspection (``"shadow_maps"``: the opacity planes and the
        first-depth texture of the shadow pass, when it ran).
    """

    image: np.ndarray
    hdr: np.ndarray | None
    timings: dict[str, float]
    plan: Any
    scene: Any
    stats: dict[str, int] = dataclasses.field(default_factory=dict)
    outputs: dict[str, Any] = dataclasses.field(default_factory=dict, repr=False)

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write :attr:`image` (PNG, or any format imageio picks from the suffix) atomically."""
        import imageio.v3 as iio

        from marschner_wgpu.files import atomic_write

        path = Path(path)
        with atomic_write(path) as tmp:
            iio.imwrite(tmp, self.image, extension=path.suffix or ".png")
        return path

    def save_hdr(self, path: str | os.PathLike[str]) -> Path:
        """Write :attr:`hdr` as a ``.npy`` file atomically."""
        if self.hdr is None:
            raise RenderError("this result has no HDR image (rendered with hdr=False)")
        from marschner_wgpu.files import atomic_write

        path = Path(path)
        with atomic_write(path) as tmp, open(tmp, "wb") as fh:
            np.save(fh, self.hdr)
        return path

    def _repr_png_(self) -> bytes:
        import imageio.v3 as iio

        return bytes(iio.imwrite("<bytes>", self.image, extension=".png"))
