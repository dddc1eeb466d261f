"""``hair``: opaque, unweighted 1-px hair line strips (``entry_hair_lines.wgsl``) with LUT,
analytic, Kajiya–Kay or flat shading as the plan's constants say, at ``render.msaa``, depth
written; groups 0–2 from :mod:`marschner_wgpu.gpu.layouts`.

Since issue 17 the plan draws the hair with :class:`marschner_wgpu.passes.oit.OitPass`
(coverage-weighted lines or ribbons); this pass is the hair as drawn before, run only from a
plan that names it (``bench render --primitives``: ``bench.render.unweighted_plan``)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from marschner_wgpu import gpu, wgsl
from marschner_wgpu.gpu import layouts
from marschner_wgpu.gpu.geometry import HAIR_BUFFER
from marschner_wgpu.passes.frame import DEPTH_FORMAT, HDR_FORMAT, Frame

__all__ = ["HairPass"]

SHADER = "entry_hair_lines.wgsl"


class HairPass:
    """Draws ``frame.hair`` as line strips into the camera targets."""

    def pipeline(self, constants: Mapping[str, Any], msaa: int, filterable: bool) -> Any:
        src = wgsl.source(SHADER)
        consts = {str(k): v for k, v in constants.items()}

        def factory(device: Any) -> Any:
            module = gpu.shader_module(src, SHADER)
            layout = device.create_pipeline_layout(label="HairPass", bind_group_layouts=[
                layouts.frame_layout(), layouts.lut_layout(filterable),
                layouts.shadow_receiver_layout()])
            return device.create_render_pipeline(
                label="HairPass (hair_lines)", layout=layout,
                vertex={"module": module, "entry_point": "vs_hair", "constants": consts,
                        "buffers": [HAIR_BUFFER]},
                primitive={"topology": "line-strip", "strip_index_format": "uint32"},
                depth_stencil={"format": DEPTH_FORMAT, "depth_write_enabled": True,
                               "depth_compare": "less"},
                multisample={"count": msaa},
                fragment={"module": module, "entry_point": "fs_hair", "constants": consts,
                          "targets": [{"format": HDR_FORMAT}]},
            )
        key = ("hair_lines", gpu.source_hash(src), gpu.constants_key(consts), msaa, filterable)
        return gpu.render_pipeline(key, factory)

    def encode(self, encoder: Any, frame: Frame) -> None:
        # A large model is drawn in several passes (geometry.PASS_POINTS: lavapipe's memory).
        for group in frame.hair.pass_draws() if frame.hair else [[]]:
            rpass = frame.camera_pass(encoder, "HairPass")
            if group:
                rpass.set_pipeline(self.pipeline(frame.plan.constants["hair"], frame.msaa,
                                                 frame.lut_filterable))
                rpass.set_bind_group(0, frame.resources.frame_group)
                rpass.set_bind_group(1, frame.lut_group)
                rpass.set_bind_group(2, frame.shadow_group)
            for d in group:
                gpu.draw_indexed(rpass, [d.vertices], d.indices, d.index_count, d.first_index)
            rpass.end()
