"""``head``: the opaque head mesh (``entry_head_mesh.wgsl``: Lambert under the scene's lights,
each times its shadow transmittance from the shadow maps, plus the environment term), depth
write; ``head_depth``: the head's depth alone into the single-sample depth target of the hair
passes (``Frame.hair_depth_attachment``), when the camera targets are multisampled.

The head reads the shadow pass's receiver group (``frame.shadow_group``, the hair passes'
group 2) as its group 1, and the hair's LUT group as its group 2 (``lut_dual``'s forward
albedo, with dual scattering); the shadow passes run before it (the plan's order)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from marschner_wgpu import gpu, wgsl
from marschner_wgpu.gpu import layouts
from marschner_wgpu.gpu.geometry import HEAD_BUFFER
from marschner_wgpu.passes.frame import DEPTH_FORMAT, HDR_FORMAT, Frame

__all__ = ["HeadPass"]

SHADER = "entry_head_mesh.wgsl"


class HeadPass:
    """Draws ``frame.head`` into the camera targets and, for ``head_depth``, its depth into
    the hair's single-sample depth (no-op without a head)."""

    def pipeline(self, msaa: int, constants: Mapping[str, Any] | None = None,
                 filterable: bool = True) -> Any:
        """The head's colour and depth (``vs_head``/``fs_head``) at ``msaa`` samples, with
        the plan's ``head`` override constants (``MW_SHADOWS``, ``MW_SHADOW_LAYERS``,
        ``MW_HEAD_FORWARD``); ``filterable``: the LUT group's layout (its group 2)."""
        return self._pipeline(msaa, colour=True, constants=constants or {},
                              filterable=filterable)

    def depth_pipeline(self) -> Any:
        """The head's depth only (vertex stage of ``vs_head``, no colour), single-sampled."""
        return self._pipeline(1, colour=False, constants={})

    def _pipeline(self, msaa: int, colour: bool, constants: Mapping[str, Any],
                  filterable: bool = True) -> Any:
        src = wgsl.source(SHADER)
        name = "head_mesh" if colour else "head_depth"
        consts = {str(k): v for k, v in constants.items()}

        def factory(device: Any) -> Any:
            module = gpu.shader_module(src, SHADER)
            groups = [layouts.frame_layout()] + (
                [layouts.shadow_receiver_layout(), layouts.lut_layout(filterable)]
                if colour else [])
            layout = device.create_pipeline_layout(
                label="HeadPass" if colour else "HeadPass.depth", bind_group_layouts=groups)
            fragment = ({"fragment": {"module": module, "entry_point": "fs_head",
                                      "constants": consts,
                                      "targets": [{"format": HDR_FORMAT}]}} if colour else {})
            return device.create_render_pipeline(
                label=f"HeadPass ({name})", layout=layout,
                vertex={"module": module, "entry_point": "vs_head", "buffers": [HEAD_BUFFER]},
                primitive={"topology": "triangle-list", "cull_mode": "none"},
                depth_stencil={"format": DEPTH_FORMAT, "depth_write_enabled": True,
                               "depth_compare": "less"},
                multisample={"count": msaa}, **fragment)
        key = (name, gpu.source_hash(src), msaa, gpu.constants_key(consts), filterable)
        return gpu.render_pipeline(key, factory)

    def encode(self, encoder: Any, frame: Frame) -> None:
        head = frame.head
        if head is None:
            return
        rpass = frame.camera_pass(encoder, "HeadPass")
        rpass.set_pipeline(self.pipeline(frame.msaa, frame.plan.constants.get("head", {}),
                                         frame.lut_filterable))
        rpass.set_bind_group(0, frame.resources.frame_group)
        rpass.set_bind_group(1, frame.shadow_group)
        rpass.set_bind_group(2, frame.lut_group)
        gpu.draw_indexed(rpass, [head.vertices], head.indices, head.index_count)
        rpass.end()
        if "head_depth" in frame.plan.passes:
            dpass = encoder.begin_render_pass(
                label="HeadPass.depth", color_attachments=[],
                depth_stencil_attachment=frame.hair_depth_attachment(write=True))
            dpass.set_pipeline(self.depth_pipeline())
            dpass.set_bind_group(0, frame.resources.frame_group)
            gpu.draw_indexed(dpass, [head.vertices], head.indices, head.index_count)
            dpass.end()
