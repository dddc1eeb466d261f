"""``tonemap``: exposure 2**EV and sRGB encode of the resolved HDR target into rgba8unorm
(``entry_tonemap.wgsl``, a fullscreen triangle)."""

from __future__ import annotations

from typing import Any

from marschner_wgpu import gpu, wgsl
from marschner_wgpu.gpu.structs import TONEMAP_DTYPE
from marschner_wgpu.gpu.uniforms import tonemap_record
from marschner_wgpu.passes.frame import LDR_FORMAT, Frame

__all__ = ["TonemapPass"]

SHADER = "entry_tonemap.wgsl"


class TonemapPass:
    """Writes ``frame.resources.ldr`` from the resolved HDR target."""

    def pipeline(self) -> Any:
        return gpu.fullscreen_pipeline(wgsl.source(SHADER), SHADER, "TonemapPass (tonemap)",
                                       ("vs_fullscreen", "fs_tonemap"), [{"format": LDR_FORMAT}])

    def _per_frame(self, res: Any) -> tuple[Any, Any]:
        wgpu = gpu.import_wgpu()
        dev = gpu.get_device()
        buf = dev.create_buffer(label="TonemapPass.MwTonemap", size=TONEMAP_DTYPE.itemsize,
                                usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST)
        group = dev.create_bind_group(
            label="TonemapPass", layout=self.pipeline().get_bind_group_layout(0), entries=[
                {"binding": 0, "resource": res.resolved_view},
                {"binding": 1, "resource": {"buffer": buf}}])
        return buf, group

    def encode(self, encoder: Any, frame: Frame) -> None:
        frame.ensure_cleared(encoder)
        res = frame.resources
        buf, group = res.slot(self, lambda: self._per_frame(res))
        gpu.get_device().queue.write_buffer(buf, 0, tonemap_record(frame.scene).tobytes())
        tpass = encoder.begin_render_pass(label="TonemapPass", color_attachments=[{
            "view": res.ldr_view, "load_op": "clear", "store_op": "store",
            "clear_value": (0.0, 0.0, 0.0, 0.0)}])
        tpass.set_pipeline(self.pipeline())
        tpass.set_bind_group(0, group)
        gpu.draw(tpass, 3)
        tpass.end()
