"""The renderer: hair as line strips with LUT Marschner shading, offscreen, into NumPy arrays.

- :mod:`.renderer` — :class:`Renderer` reads the effect plan and runs the plan's passes
  (:mod:`marschner_wgpu.passes`) in order; :func:`render_scene` uses a shared renderer.
- :mod:`.result` — :class:`RenderResult`: image, HDR radiance, timings, plan.

>>> from marschner_wgpu.render import render_scene            # doctest: +SKIP
>>> result = render_scene(overrides=["render.width=256"])      # doctest: +SKIP
>>> result.image.shape, result.hdr.dtype                        # doctest: +SKIP
((512, 256, 4), dtype('float32'))
"""

from marschner_wgpu.errors import RenderError
from marschner_wgpu.gpu.geometry import VERTEX_STRIDE, hair_vertex_data
from marschner_wgpu.gpu.structs import FRAME_DTYPE, LIGHT_DTYPE, TONEMAP_DTYPE
from marschner_wgpu.gpu.textures import luts_from_arrays
from marschner_wgpu.passes.frame import DEPTH_FORMAT, HDR_FORMAT, LDR_FORMAT
from marschner_wgpu.plan.drawn import drawn_hair_bounds, plan_for
from marschner_wgpu.render.renderer import (
    DEFAULT_MAX_TOTAL_BYTES,
    KNOWN_PASSES,
    Renderer,
    default_renderer,
    render_scene,
)
from marschner_wgpu.render.result import RenderResult
from marschner_wgpu.scene import scene_hair_model

__all__ = [
    "DEFAULT_MAX_TOTAL_BYTES",
    "DEPTH_FORMAT",
    "FRAME_DTYPE",
    "HDR_FORMAT",
    "KNOWN_PASSES",
    "LDR_FORMAT",
    "LIGHT_DTYPE",
    "TONEMAP_DTYPE",
    "VERTEX_STRIDE",
    "RenderError",
    "RenderResult",
    "Renderer",
    "default_renderer",
    "drawn_hair_bounds",
    "hair_vertex_data",
    "luts_from_arrays",
    "plan_for",
    "render_scene",
    "scene_hair_model",
]
