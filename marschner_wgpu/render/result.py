"""The result of one render: the image, the HDR radiance, timings and the plan."""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import Any

import numpy as np

from marschner_wgpu.errors import RenderError

__all__ = ["RenderResult"]


@dataclasses.dataclass(eq=False, repr=False)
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
        the end of the blocking readback), ``total``; with ``render_hair(...,
        pass_timings=True)`` also ``pass:<plan pass names>`` per pass object (e.g.
        ``pass:shadow_depth+shadow_splat+shadow_resolve``): the wall clock of that pass
        submitted alone and waited for (the measured fallback for GPU timestamps,
        ``Renderer.render_hair``).
    plan : EffectPlan
        The plan the frame was rendered from.
    scene : Scene
    stats : dict of str to int
        ``chunks`` (hair draws) and ``strands``.
    outputs : dict
        What passes left for inspection (``"shadow_maps"``: the opacity planes and the
        first-depth texture of the shadow pass, when it ran; ``"eye_planes"``: the eye
        visibility planes, K/4 rgba16float layers of τ, with ``effects.visibility = "eye"``).
    """

    image: np.ndarray
    hdr: np.ndarray | None
    timings: dict[str, float]
    plan: Any
    scene: Any
    stats: dict[str, int] = dataclasses.field(default_factory=dict)
    outputs: dict[str, Any] = dataclasses.field(default_factory=dict, repr=False)

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write :attr:`image` atomically, in the format of the suffix: ``.png``,
        ``.jpg``/``.jpeg``, ``.bmp``, ``.gif`` (RGB: these have no full alpha, and the
        image's alpha is 255), ``.tif``/``.tiff``, ``.webp``.

        The path is checked before anything is encoded (:func:`marschner_wgpu.files.
        check_output`): ``ArgumentError`` for an unknown suffix, ``OSError`` naming ``path``
        for a missing or unwritable folder or a folder in its place.
        """
        from marschner_wgpu.files import check_output

        return check_output(path, "image").write(self.image)

    def save_hdr(self, path: str | os.PathLike[str]) -> Path:
        """Write :attr:`hdr` (linear, before exposure, RGBA) atomically: ``.npy`` (float32)
        or ``.exr`` (OpenEXR, half floats; needs the ``[exr]`` extra). Checked first like
        :meth:`save`; ``MissingDependencyError`` when the EXR writer is not installed."""
        if self.hdr is None:
            raise RenderError("this result has no HDR image (rendered with hdr=False)")
        from marschner_wgpu.files import check_output

        return check_output(path, "hdr").write(self.hdr)

    def __repr__(self) -> str:
        """Size, timings and what the plan ran; no arrays.

        ``RenderResult(256×256, 41 ms [load 3, bake 0, encode 2, gpu 36], shading lut,
        lobes R+TT+TRT, passes hair+tonemap, hdr)``
        """
        h, w = self.image.shape[:2]
        t = self.timings
        parts = [f"{w}×{h}"]
        if "total" in t:
            detail = ", ".join(f"{k} {t[k]:.0f}" for k in ("load", "bake", "encode", "gpu")
                               if k in t)
            parts.append(f"{t['total']:.0f} ms" + (f" [{detail}]" if detail else ""))
        plan = self.plan
        if plan is not None:
            for label, attr in (("shading", "shading"), ("lobes", "lobes"),
                                ("passes", "passes")):
                value = getattr(plan, attr, None)
                if value is not None:
                    shown = "+".join(value) if isinstance(value, (tuple, list)) else value
                    parts.append(f"{label} {shown or '(none)'}")
        if self.stats.get("strands") is not None:
            parts.append(f"{self.stats['strands']} strands")
        parts.append("hdr" if self.hdr is not None else "no hdr")
        return f"RenderResult({', '.join(parts)})"

    def _repr_png_(self) -> bytes:
        """The image as PNG bytes: what a notebook shows for a result on its own."""
        import imageio.v3 as iio

        return bytes(iio.imwrite("<bytes>", self.image, extension=".png"))

    def _repr_html_(self) -> str:
        """The image (an inline PNG, pixelated when zoomed) over the :meth:`__repr__` line."""
        import base64
        import html

        h, w = self.image.shape[:2]
        data = base64.b64encode(self._repr_png_()).decode("ascii")
        return (f'<figure style="margin:0"><img width="{w}" height="{h}" '
                f'style="image-rendering:pixelated" alt="render {w}×{h}" '
                f'src="data:image/png;base64,{data}"/>'
                f"<figcaption><code>{html.escape(repr(self))}</code></figcaption></figure>")
