"""``hair_oit`` + ``oit_composite``: transparent hair by weighted blended order-independent
transparency [MB13] (``entry_hair_oit.wgsl``, ``entry_oit_composite.wgsl``) over the opaque
image; why WBOIT rather than sorting, and its artefacts: ``docs/shadows.md``."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from marschner_wgpu import gpu, wgsl
from marschner_wgpu.gpu import layouts
from marschner_wgpu.gpu.geometry import ALPHA_BUFFER, HAIR_BUFFER
from marschner_wgpu.passes.frame import ADDITIVE_BLEND, DEPTH_FORMAT, HDR_FORMAT, Frame

__all__ = ["ACCUM_FORMAT", "REVEAL_FORMAT", "OitPass"]

ACCUM_FORMAT = "rgba16float"
REVEAL_FORMAT = "r16float"
HAIR_SHADER = "entry_hair_oit.wgsl"
COMPOSITE_SHADER = "entry_oit_composite.wgsl"
_REVEAL = {"color": {"src_factor": "zero", "dst_factor": "one-minus-src", "operation": "add"},
           "alpha": {"src_factor": "zero", "dst_factor": "one-minus-src", "operation": "add"}}
_OVER = {"color": {"src_factor": "one", "dst_factor": "src-alpha", "operation": "add"},
         "alpha": {"src_factor": "zero", "dst_factor": "one", "operation": "add"}}


class OitPass:
    """Accumulates transparent strands, then composites them over the camera target."""

    def hair_pipeline(self, constants: Mapping[str, Any], msaa: int, filterable: bool) -> Any:
        src = wgsl.source(HAIR_SHADER)
        consts = {str(k): v for k, v in constants.items()}

        def factory(device: Any) -> Any:
            module = gpu.shader_module(src, HAIR_SHADER)
            layout = device.create_pipeline_layout(label="OitPass.hair", bind_group_layouts=[
                layouts.frame_layout(), layouts.lut_layout(filterable),
                layouts.shadow_receiver_layout()])
            return device.create_render_pipeline(
                label="OitPass (hair_oit)", layout=layout,
                vertex={"module": module, "entry_point": "vs_hair_oit", "constants": consts,
                        "buffers": [HAIR_BUFFER, ALPHA_BUFFER(7)]},
                primitive={"topology": "line-strip", "strip_index_format": "uint32"},
                depth_stencil={"format": DEPTH_FORMAT, "depth_write_enabled": False,
                               "depth_compare": "less"},
                multisample={"count": msaa},
                fragment={"module": module, "entry_point": "fs_hair_oit", "constants": consts,
                          "targets": [{"format": ACCUM_FORMAT, "blend": ADDITIVE_BLEND},
                                      {"format": REVEAL_FORMAT, "blend": _REVEAL}]},
            )
        key = ("hair_oit", gpu.source_hash(src), gpu.constants_key(consts), msaa, filterable)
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

    def _targets(self, width: int, height: int, msaa: int) -> dict[str, Any]:
        tu = gpu.import_wgpu().TextureUsage
        dev = gpu.get_device()
        out: dict[str, Any] = {}
        for name, fmt in (("accum", ACCUM_FORMAT), ("reveal", REVEAL_FORMAT)):
            resolved = dev.create_texture(label=f"OitPass.{name}", size=(width, height, 1),
                                          format=fmt,
                                          usage=tu.RENDER_ATTACHMENT | tu.TEXTURE_BINDING)
            out[f"{name}_resolved"] = resolved
            if msaa > 1:
                ms = dev.create_texture(label=f"OitPass.{name}_msaa", size=(width, height, 1),
                                        format=fmt, sample_count=msaa,
                                        usage=tu.RENDER_ATTACHMENT)
                out[f"{name}_ms"] = ms
                out[f"{name}_view"] = ms.create_view()
                out[f"{name}_resolve_view"] = resolved.create_view()
            else:
                out[f"{name}_view"] = resolved.create_view()
        out["composite_group"] = dev.create_bind_group(
            label="OitPass.composite", layout=self.composite_pipeline().get_bind_group_layout(0),
            entries=[{"binding": 0, "resource": out["accum_resolved"].create_view()},
                     {"binding": 1, "resource": out["reveal_resolved"].create_view()}])
        return out

    def encode(self, encoder: Any, frame: Frame) -> None:
        frame.ensure_cleared(encoder)  # the opaque image and depth the strands blend over
        msaa = frame.msaa
        r = frame.scene.render
        t = frame.resources.slot(self, lambda: self._targets(r.width, r.height, msaa))
        hair = frame.hair
        # A large model is drawn in several passes (geometry.PASS_POINTS: lavapipe's memory);
        # all but the last keep their targets for the next.
        groups = hair.pass_draws() if hair else [[]]
        alpha = hair.alpha(frame.scene.material.opacity) if hair else []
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
                if msaa > 1:
                    att["resolve_target"] = t[f"{name}_resolve_view"]
                    att["store_op"] = "discard" if last else "store"
                atts.append(att)
            hpass = encoder.begin_render_pass(
                label="OitPass.hair", color_attachments=atts,
                depth_stencil_attachment={"view": frame.resources.depth_view,
                                          "depth_load_op": "load",
                                          "depth_store_op": "discard" if last else "store"})
            if group:
                hpass.set_pipeline(self.hair_pipeline(frame.plan.constants["hair_oit"], msaa,
                                                      frame.lut_filterable))
                hpass.set_bind_group(0, frame.resources.frame_group)
                hpass.set_bind_group(1, frame.lut_group)
                hpass.set_bind_group(2, frame.shadow_group)
            for d in group:
                gpu.draw_indexed(hpass, [d.vertices, alpha[d.chunk]], d.indices, d.index_count,
                                 d.first_index)
            hpass.end()
        cpass = encoder.begin_render_pass(label="OitPass.composite", color_attachments=[{
            "view": frame.resources.resolved_view, "load_op": "load", "store_op": "store"}])
        cpass.set_pipeline(self.composite_pipeline())
        cpass.set_bind_group(0, t["composite_group"])
        gpu.draw(cpass, 3)
        cpass.end()
