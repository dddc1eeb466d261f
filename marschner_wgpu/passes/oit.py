"""``hair_oit`` + ``oit_composite``: the hair, each fragment weighted by the coverage of its
pixel (``wgsl/mw_coverage.wgsl``), accumulated by weighted blended order-independent
transparency [MB13] into single-sampled targets, then composited over the opaque image.

The plan's ``primitive`` picks the drawing: ``"line"`` draws the chunks' line strips
(``entry_hair_oit.wgsl``, vertex buffers 0 and 1), ``"ribbon"`` camera-facing quads pulled
from the same buffers bound as storage (``entry_hair_ribbon.wgsl``, 6 vertices per segment,
no vertex buffer). Both are single-sampled whatever ``render.msaa`` and depth-tested against
``Frame.hair_depth_attachment``. Why WBOIT rather than sorting, and its artefacts:
``docs/shadows.md``; coverage: ``docs/coverage.md``.
"""

from __future__ import annotations

import threading
from collections.abc import Mapping
from typing import Any

import numpy as np

from marschner_wgpu import gpu, wgsl
from marschner_wgpu.gpu import layouts
from marschner_wgpu.gpu.geometry import ALPHA_BUFFER, HAIR_BUFFER
from marschner_wgpu.passes.frame import ADDITIVE_BLEND, DEPTH_FORMAT, HDR_FORMAT, Frame
from marschner_wgpu.plan.primitive import focal_px
from marschner_wgpu.wgsl.layout import struct_dtype

__all__ = ["ACCUM_FORMAT", "RASTER_DTYPE", "REVEAL_FORMAT", "OitPass", "raster_record"]

ACCUM_FORMAT = "rgba16float"
REVEAL_FORMAT = "r16float"
LINE_SHADER = "entry_hair_oit.wgsl"
RIBBON_SHADER = "entry_hair_ribbon.wgsl"
COMPOSITE_SHADER = "entry_oit_composite.wgsl"
#: ``struct MwStrandRaster`` (``mw_coverage.wgsl``): binding (3, 0) of both hair shaders.
RASTER_DTYPE = struct_dtype("MwStrandRaster", "mw_coverage.wgsl")
#: Vertices per strand segment of a ribbon draw (two triangles).
RIBBON_SEGMENT_VERTICES = 6
_REVEAL = {"color": {"src_factor": "zero", "dst_factor": "one-minus-src", "operation": "add"},
           "alpha": {"src_factor": "zero", "dst_factor": "one-minus-src", "operation": "add"}}
_OVER = {"color": {"src_factor": "one", "dst_factor": "src-alpha", "operation": "add"},
         "alpha": {"src_factor": "zero", "dst_factor": "one", "operation": "add"}}
_TARGETS = [{"format": ACCUM_FORMAT, "blend": ADDITIVE_BLEND},
            {"format": REVEAL_FORMAT, "blend": _REVEAL}]

_layouts: dict[tuple, Any] = {}
_layout_lock = threading.Lock()


def raster_record(scene: Any) -> np.ndarray:
    """``MwStrandRaster`` of ``scene``: the target size and the focal length in pixels."""
    r = scene.render
    a = np.zeros(1, dtype=RASTER_DTYPE)
    a["viewport"] = (r.width, r.height)
    a["focal_px"] = focal_px(scene.camera, r.height)
    return a


def _group3_layout(ribbon: bool) -> Any:
    """Group 3: MwStrandRaster, and for ribbons the points, indices and alpha (storage)."""
    device = gpu.get_device()
    key = (id(device), ribbon)
    with _layout_lock:
        layout = _layouts.get(key)
        if layout is None:
            wgpu = gpu.import_wgpu()
            vis = wgpu.ShaderStage.VERTEX | wgpu.ShaderStage.FRAGMENT
            entries = [{"binding": 0, "visibility": vis, "buffer": {"type": "uniform"}}]
            if ribbon:
                entries += [{"binding": b, "visibility": wgpu.ShaderStage.VERTEX,
                             "buffer": {"type": "read-only-storage"}} for b in (1, 2, 3)]
            layout = _layouts[key] = device.create_bind_group_layout(
                label=f"OitPass.group3 ({'ribbon' if ribbon else 'line'})", entries=entries)
    return layout


class OitPass:
    """Accumulates the coverage-weighted strands, then composites them over the camera
    target."""

    def hair_pipeline(self, constants: Mapping[str, Any], filterable: bool,
                      primitive: str = "line") -> Any:
        """The line-strip or ribbon pipeline (single-sampled, no depth write)."""
        ribbon = primitive == "ribbon"
        shader = RIBBON_SHADER if ribbon else LINE_SHADER
        src = wgsl.source(shader)
        consts = {str(k): v for k, v in constants.items()}

        def factory(device: Any) -> Any:
            module = gpu.shader_module(src, shader)
            layout = device.create_pipeline_layout(label=f"OitPass.{primitive}",
                                                   bind_group_layouts=[
                layouts.frame_layout(), layouts.lut_layout(filterable),
                layouts.shadow_receiver_layout(), _group3_layout(ribbon)])
            if ribbon:
                vertex = {"module": module, "entry_point": "vs_hair_ribbon",
                          "constants": consts, "buffers": []}
                prim = {"topology": "triangle-list", "cull_mode": "none"}
                fragment = "fs_hair_ribbon"
            else:
                vertex = {"module": module, "entry_point": "vs_hair_oit", "constants": consts,
                          "buffers": [HAIR_BUFFER, ALPHA_BUFFER(7)]}
                prim = {"topology": "line-strip", "strip_index_format": "uint32"}
                fragment = "fs_hair_oit"
            return device.create_render_pipeline(
                label=f"OitPass (hair_oit, {primitive})", layout=layout, vertex=vertex,
                primitive=prim,
                depth_stencil={"format": DEPTH_FORMAT, "depth_write_enabled": False,
                               "depth_compare": "less"},
                multisample={"count": 1},
                fragment={"module": module, "entry_point": fragment, "constants": consts,
                          "targets": _TARGETS},
            )
        key = ("hair_oit", primitive, gpu.source_hash(src), gpu.constants_key(consts),
               filterable)
        return gpu.render_pipeline(key, factory)

    def composite_pipeline(self) -> Any:
        src = wgsl.source(COMPOSITE_SHADER)

        def factory(device: Any) -> Any:
            module = gpu.shader_module(src, COMPOSITE_SHADER)
            return device.create_render_pipeline(
                label="OitPass (oit_composite)", layout="auto",
                vertex={"module": module, "entry_point": "vs_oit_fullscreen", "buffers": []},
                primitive={"topology": "triangle-list"},
                fragment={"module": module, "entry_point": "fs_oit_composite",
                          "targets": [{"format": HDR_FORMAT, "blend": _OVER}]},
            )
        return gpu.render_pipeline(("oit_composite", gpu.source_hash(src)), factory)

    def _targets(self, width: int, height: int) -> dict[str, Any]:
        wgpu = gpu.import_wgpu()
        tu = wgpu.TextureUsage
        dev = gpu.get_device()
        out: dict[str, Any] = {}
        for name, fmt in (("accum", ACCUM_FORMAT), ("reveal", REVEAL_FORMAT)):
            tex = dev.create_texture(label=f"OitPass.{name}", size=(width, height, 1),
                                     format=fmt, usage=tu.RENDER_ATTACHMENT | tu.TEXTURE_BINDING)
            out[name] = tex
            out[f"{name}_view"] = tex.create_view()
        out["composite_group"] = dev.create_bind_group(
            label="OitPass.composite", layout=self.composite_pipeline().get_bind_group_layout(0),
            entries=[{"binding": 0, "resource": out["accum_view"]},
                     {"binding": 1, "resource": out["reveal_view"]}])
        out["raster"] = dev.create_buffer(
            label="OitPass.MwStrandRaster", size=RASTER_DTYPE.itemsize,
            usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST)
        out["line_group"] = dev.create_bind_group(
            label="OitPass.group3 (line)", layout=_group3_layout(False),
            entries=[{"binding": 0, "resource": {"buffer": out["raster"]}}])
        out["ribbon_groups"] = (None, None, [])
        return out

    def _ribbon_groups(self, t: dict[str, Any], hair: Any, alpha: list[Any]) -> list[Any]:
        """Group 3 of each chunk for the ribbons (kept while the geometry and alpha are)."""
        held_hair, held_alpha, groups = t["ribbon_groups"]
        if held_hair is hair and held_alpha is alpha:
            return groups
        dev = gpu.get_device()
        groups = [dev.create_bind_group(
            label=f"OitPass.group3 (ribbon) [{c.strand_lo}:{c.strand_hi}]",
            layout=_group3_layout(True), entries=[
                {"binding": 0, "resource": {"buffer": t["raster"]}},
                {"binding": 1, "resource": {"buffer": vb}},
                {"binding": 2, "resource": {"buffer": ib}},
                {"binding": 3, "resource": {"buffer": ab}}])
            for c, (vb, ib, _), ab in zip(hair.chunks, hair.draws, alpha, strict=True)]
        t["ribbon_groups"] = (hair, alpha, groups)
        return groups

    def encode(self, encoder: Any, frame: Frame) -> None:
        frame.ensure_cleared(encoder)  # the opaque image and depth the strands blend over
        r = frame.scene.render
        t = frame.resources.slot(self, lambda: self._targets(r.width, r.height))
        gpu.get_device().queue.write_buffer(t["raster"], 0, raster_record(frame.scene).tobytes())
        hair = frame.hair
        ribbon = frame.plan.primitive == "ribbon"
        # A large model is drawn in several passes (geometry.PASS_POINTS: lavapipe's memory);
        # all but the last keep their targets for the next.
        groups = hair.pass_draws() if hair else [[]]
        alpha = hair.alpha(frame.scene.material.opacity) if hair else []
        chunk_groups = self._ribbon_groups(t, hair, alpha) if hair and ribbon else []
        for g, group in enumerate(groups):
            last = g == len(groups) - 1
            atts = []
            for name, clear in (("accum", (0.0, 0.0, 0.0, 0.0)),
                                ("reveal", (1.0, 1.0, 1.0, 1.0))):
                att = {"view": t[f"{name}_view"], "store_op": "store"}
                if g == 0:
                    att.update(load_op="clear", clear_value=clear)
                else:
                    att["load_op"] = "load"
                atts.append(att)
            hpass = encoder.begin_render_pass(
                label="OitPass.hair", color_attachments=atts,
                depth_stencil_attachment=frame.hair_depth_attachment(keep=not last))
            if group:
                hpass.set_pipeline(self.hair_pipeline(frame.plan.constants["hair_oit"],
                                                      frame.lut_filterable,
                                                      frame.plan.primitive))
                hpass.set_bind_group(0, frame.resources.frame_group)
                hpass.set_bind_group(1, frame.lut_group)
                hpass.set_bind_group(2, frame.shadow_group)
                if not ribbon:
                    hpass.set_bind_group(3, t["line_group"])
            for d in group:
                if ribbon:
                    hpass.set_bind_group(3, chunk_groups[d.chunk])
                    gpu.draw(hpass, RIBBON_SEGMENT_VERTICES * (d.index_count - 1), 1,
                             RIBBON_SEGMENT_VERTICES * d.first_index)
                else:
                    gpu.draw_indexed(hpass, [d.vertices, alpha[d.chunk]], d.indices,
                                     d.index_count, d.first_index)
            hpass.end()
        cpass = encoder.begin_render_pass(label="OitPass.composite", color_attachments=[{
            "view": frame.resources.resolved_view, "load_op": "load", "store_op": "store"}])
        cpass.set_pipeline(self.composite_pipeline())
        cpass.set_bind_group(0, t["composite_group"])
        gpu.draw(cpass, 3)
        cpass.end()
