"""``hair_oit`` + ``oit_composite``: the hair, each fragment weighted by the coverage of its
pixel (``wgsl/mw_coverage.wgsl``), accumulated by weighted blended order-independent
transparency [MB13] into single-sampled targets, then composited over the opaque image.

The plan's ``primitive`` picks the drawing: ``"line"`` draws the chunks' line strips
(``entry_hair_oit.wgsl``, vertex buffers 0 and 1), ``"ribbon"`` camera-facing quads pulled
from the same buffers bound as storage (``entry_hair_ribbon.wgsl``, 6 vertices per segment,
no vertex buffer). Both are single-sampled whatever ``render.msaa`` and depth-tested against
``Frame.hair_depth_attachment``. Why WBOIT rather than sorting, and its artefacts:
``docs/shadows.md``; coverage: ``docs/coverage.md``.

When the plan has ``eye_depth`` and ``eye_opacity`` (``plan.visibility``), two cheap passes
over the same strands come first: the first hair depth of each pixel, then each fragment's
optical depth −ln(1 − α) into planes behind it (``wgsl/mw_visibility.wgsl``); with
``eye_splat`` and ``eye_resolve`` instead, a compute splat builds the same maps
(:class:`marschner_wgpu.passes.eye_splat.EyeSplat`). The hair pass
then weights each fragment by its visibility from the eye instead of [MB13]'s depth weight,
and discards the fragments hidden behind more than ``MW_EYE_VISIBLE_MIN`` of transmittance
before shading them (``docs/coverage.md``, "Visibility from the eye").
"""

from __future__ import annotations

import threading
from collections.abc import Mapping
from typing import Any

import numpy as np

from marschner_wgpu import gpu, wgsl
from marschner_wgpu.gpu import layouts
from marschner_wgpu.gpu.geometry import ALPHA_BUFFER, HAIR_BUFFER
from marschner_wgpu.passes.eye_splat import EYE_DEPTH_FORMAT, EYE_PLANES_FORMAT, EyeSplat
from marschner_wgpu.passes.frame import ADDITIVE_BLEND, DEPTH_FORMAT, HDR_FORMAT, Frame
from marschner_wgpu.plan.primitive import focal_px
from marschner_wgpu.wgsl.layout import struct_dtype

__all__ = ["ACCUM_FORMAT", "EYE_DEPTH_FORMAT", "EYE_DTYPE", "EYE_PLANES_FORMAT", "RASTER_DTYPE",
           "REVEAL_FORMAT", "OitPass", "eye_record", "raster_record"]

ACCUM_FORMAT = "rgba16float"
REVEAL_FORMAT = "r16float"
LINE_SHADER = "entry_hair_oit.wgsl"
RIBBON_SHADER = "entry_hair_ribbon.wgsl"
COMPOSITE_SHADER = "entry_oit_composite.wgsl"
#: ``struct MwStrandRaster`` (``mw_coverage.wgsl``): binding (3, 0) of both hair shaders.
RASTER_DTYPE = struct_dtype("MwStrandRaster", "mw_coverage.wgsl")
#: ``struct MwEyeVisibility`` (``mw_visibility.wgsl``): binding (3, 4) of both hair shaders.
EYE_DTYPE = struct_dtype("MwEyeVisibility", "mw_visibility.wgsl")
#: Fragment entry points per primitive and pass.
#: (eye_depth has none: the vertex stage alone writes the first depth).
_FRAGMENTS = {"line": {"hair_oit": "fs_hair_oit", "eye_opacity": "fs_hair_oit_eye_opacity"},
              "ribbon": {"hair_oit": "fs_hair_ribbon",
                         "eye_opacity": "fs_hair_ribbon_eye_opacity"}}
CUT_SHADER = "entry_eye_cut.wgsl"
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


def eye_record(camera: Any, bounds: tuple[Any, Any] | None, depth: float,
               layers: int) -> np.ndarray:
    """``MwEyeVisibility`` of ``camera`` with the frame's near/far planes (``near_far`` of the
    hair's ``bounds``, as the camera passes' projection has them; None: the default planes)
    and K = ``layers`` planes over ``depth`` scene units behind each pixel's first hair."""
    from marschner_wgpu.scene.camera import DEFAULT_FAR, DEFAULT_NEAR

    near, far = camera.near_far(*bounds) if bounds is not None else (DEFAULT_NEAR, DEFAULT_FAR)
    span = far - near
    a = np.zeros(1, dtype=EYE_DTYPE)
    a["eye"] = camera.eye
    a["near"] = near
    a["forward"] = camera.forward
    a["inv_range"] = 1.0 / span
    a["layer_depth"] = float(depth) / int(layers) / span
    a["layers"] = int(layers)
    a["depth_a"] = near * far / (near - far)
    a["depth_b"] = far / (far - near)
    return a


def raster_record(scene: Any) -> np.ndarray:
    """``MwStrandRaster`` of ``scene``: the target size and the focal length in pixels."""
    r = scene.render
    a = np.zeros(1, dtype=RASTER_DTYPE)
    a["viewport"] = (r.width, r.height)
    a["focal_px"] = focal_px(scene.camera, r.height)
    return a


def _group3_layout(ribbon: bool) -> Any:
    """Group 3: MwStrandRaster, for ribbons the points, indices and alpha (storage), and the
    eye visibility (bind_oit.wgsl: MwEyeVisibility, the eye planes, ℓ₀)."""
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
            frag = wgpu.ShaderStage.FRAGMENT
            entries += [
                {"binding": 4, "visibility": frag, "buffer": {"type": "uniform"}},
                {"binding": 5, "visibility": frag, "texture": {
                    "sample_type": "unfilterable-float", "view_dimension": "2d-array"}},
                {"binding": 6, "visibility": frag, "texture": {
                    "sample_type": "depth", "view_dimension": "2d"}}]
            layout = _layouts[key] = device.create_bind_group_layout(
                label=f"OitPass.group3 ({'ribbon' if ribbon else 'line'})", entries=entries)
    return layout


class OitPass:
    """Accumulates the coverage-weighted strands, then composites them over the camera
    target; with the plan's eye passes, first the eye planes that weight them."""

    def __init__(self) -> None:
        self._splat: EyeSplat | None = None
        self._splat_lock = threading.Lock()  # one pass object serves every thread's frames

    def eye_splat(self) -> EyeSplat:
        """The eye splat's pipelines (made on first use)."""
        with self._splat_lock:
            if self._splat is None:
                self._splat = EyeSplat()
            return self._splat

    def hair_pipeline(self, constants: Mapping[str, Any], filterable: bool,
                      primitive: str = "line", stage: str = "hair_oit",
                      planes: int = 0) -> Any:
        """The line-strip or ribbon pipeline of ``stage`` (single-sampled): ``"hair_oit"``
        (the two OIT targets, depth-tested, no depth write), ``"eye_depth"`` (ℓ₀: depth
        written, no colour target) or ``"eye_opacity"`` (``planes`` additive targets)."""
        ribbon = primitive == "ribbon"
        shader = RIBBON_SHADER if ribbon else LINE_SHADER
        src = wgsl.source(shader)
        consts = {str(k): v for k, v in constants.items()}
        fragment = _FRAGMENTS[primitive].get(stage)
        if stage == "hair_oit":
            depth = {"format": DEPTH_FORMAT, "depth_write_enabled": False,
                     "depth_compare": "less"}
            targets = _TARGETS
        elif stage == "eye_depth":
            depth = {"format": EYE_DEPTH_FORMAT, "depth_write_enabled": True,
                     "depth_compare": "less"}
            targets = []
        else:
            depth = None
            targets = [{"format": EYE_PLANES_FORMAT, "blend": ADDITIVE_BLEND}] * planes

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
            else:
                vertex = {"module": module, "entry_point": "vs_hair_oit", "constants": consts,
                          "buffers": [HAIR_BUFFER, ALPHA_BUFFER(7)]}
                prim = {"topology": "line-strip", "strip_index_format": "uint32"}
            return device.create_render_pipeline(
                label=f"OitPass ({stage}, {primitive})", layout=layout, vertex=vertex,
                primitive=prim, depth_stencil=depth, multisample={"count": 1},
                fragment=None if fragment is None else {
                    "module": module, "entry_point": fragment, "constants": consts,
                    "targets": targets},
            )
        key = ("hair_oit", stage, primitive, gpu.source_hash(src), gpu.constants_key(consts),
               filterable, planes)
        return gpu.render_pipeline(key, factory)

    def composite_pipeline(self) -> Any:
        """The OIT composite over the opaque image (``entry_oit_composite.wgsl``)."""
        return gpu.fullscreen_pipeline(wgsl.source(COMPOSITE_SHADER), COMPOSITE_SHADER,
                                       "OitPass (oit_composite)",
                                       ("vs_oit_fullscreen", "fs_oit_composite"),
                                       [{"format": HDR_FORMAT, "blend": _OVER}])

    def cut_pipeline(self) -> Any:
        """The eye cut (``entry_eye_cut.wgsl``): the hair's depth target, test "less"."""
        return gpu.fullscreen_pipeline(
            wgsl.source(CUT_SHADER), CUT_SHADER, "OitPass (eye_cut)", ("vs_eye_cut", "fs_eye_cut"),
            [], depth_stencil={"format": DEPTH_FORMAT, "depth_write_enabled": True,
                               "depth_compare": "less"})

    def _targets(self, width: int, height: int) -> dict[str, Any]:
        wgpu = gpu.import_wgpu()
        tu = wgpu.TextureUsage
        dev = gpu.get_device()
        out: dict[str, Any] = {"size": (width, height)}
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
        out["eye"] = dev.create_buffer(
            label="OitPass.MwEyeVisibility", size=EYE_DTYPE.itemsize,
            usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST)
        # 1×1 stand-ins for the eye maps a pass does not read (or writes itself)
        dummy_planes = dev.create_texture(label="OitPass.eye_planes (unused)", size=(1, 1, 1),
                                          format=EYE_PLANES_FORMAT, usage=tu.TEXTURE_BINDING)
        dummy_depth = dev.create_texture(label="OitPass.eye_depth (unused)", size=(1, 1, 1),
                                         format=EYE_DEPTH_FORMAT, usage=tu.TEXTURE_BINDING)
        out["dummy_eye"] = (dummy_planes.create_view(dimension="2d-array"),
                            dummy_depth.create_view())
        out["eye_maps"] = {}   # layers → (planes texture, layer views, array view, ℓ₀, view)
        out["groups"] = {}     # (stage, layers, chunk or None) → group 3
        out["ribbon_held"] = (None, None)
        return out

    def _eye_maps(self, t: dict[str, Any], layers: int) -> tuple[Any, ...]:
        """The eye planes (``layers``/4 array layers) and ℓ₀ of this frame size."""
        maps = t["eye_maps"].get(layers)
        if maps is None:
            tu = gpu.import_wgpu().TextureUsage
            dev = gpu.get_device()
            w, h = t["size"]
            n = (layers + 3) // 4
            planes = dev.create_texture(label="OitPass.eye_planes", size=(w, h, n),
                                        format=EYE_PLANES_FORMAT,
                                        usage=tu.RENDER_ATTACHMENT | tu.TEXTURE_BINDING
                                        | tu.STORAGE_BINDING  # written by the splat's resolve
                                        | tu.COPY_SRC)
            first = dev.create_texture(label="OitPass.eye_first_depth", size=(w, h, 1),
                                       format=EYE_DEPTH_FORMAT,
                                       usage=tu.RENDER_ATTACHMENT | tu.TEXTURE_BINDING)
            array_view, first_view = planes.create_view(dimension="2d-array"), first.create_view()
            cut_group = dev.create_bind_group(
                label="OitPass.eye_cut", layout=self.cut_pipeline().get_bind_group_layout(0),
                entries=[{"binding": 0, "resource": {"buffer": t["eye"]}},
                         {"binding": 1, "resource": array_view},
                         {"binding": 2, "resource": first_view}])
            maps = t["eye_maps"][layers] = (
                planes, [planes.create_view(dimension="2d", base_array_layer=i,
                                            array_layer_count=1) for i in range(n)],
                array_view, first, first_view, cut_group)
        return maps

    def _group3(self, t: dict[str, Any], stage: str, layers: int, hair: Any, alpha: list[Any],
                ribbon: bool) -> list[Any]:
        """Group 3 of ``stage`` (one per chunk for ribbons, else one), with the eye maps it
        reads: none for ``eye_depth``, ℓ₀ for ``eye_opacity``, both for ``hair_oit`` when
        ``layers`` (0: no eye planes) — 1×1 dummies in their place."""
        if ribbon and t["ribbon_held"] != (hair, alpha):
            t["groups"] = {k: v for k, v in t["groups"].items() if not k[2]}
            t["ribbon_held"] = (hair, alpha)
        key = (stage, layers, ribbon)
        groups = t["groups"].get(key)
        if groups is not None:
            return groups
        planes_view, first_view = t["dummy_eye"]
        if layers:
            maps = self._eye_maps(t, layers)
            if stage != "eye_depth":
                first_view = maps[4]
            if stage == "hair_oit":
                planes_view = maps[2]
        eye = [{"binding": 4, "resource": {"buffer": t["eye"]}},
               {"binding": 5, "resource": planes_view},
               {"binding": 6, "resource": first_view}]
        dev = gpu.get_device()
        raster = {"binding": 0, "resource": {"buffer": t["raster"]}}
        if not ribbon:
            groups = [dev.create_bind_group(label=f"OitPass.group3 (line, {stage})",
                                            layout=_group3_layout(False),
                                            entries=[raster, *eye])]
        else:
            groups = [dev.create_bind_group(
                label=f"OitPass.group3 (ribbon, {stage}) [{c.strand_lo}:{c.strand_hi}]",
                layout=_group3_layout(True), entries=[
                    raster,
                    {"binding": 1, "resource": {"buffer": vb}},
                    {"binding": 2, "resource": {"buffer": ib}},
                    {"binding": 3, "resource": {"buffer": ab}}, *eye])
                for c, (vb, ib, _), ab in zip(hair.chunks, hair.draws, alpha, strict=True)]
        t["groups"][key] = groups
        return groups

    def _draw_hair(self, encoder: Any, frame: Frame, t: dict[str, Any], stage: str,
                   layers: int, attachments: Any) -> None:
        """Every strand of the frame in ``stage``'s pipeline; ``attachments(g, last)`` gives
        the colour and depth attachments of the g-th of the model's draw passes."""
        hair = frame.hair
        ribbon = frame.plan.primitive == "ribbon"
        # A large model is drawn in several passes (geometry.PASS_POINTS: lavapipe's memory);
        # all but the last keep their targets for the next.
        groups = hair.pass_draws() if hair else [[]]
        alpha = hair.alpha(frame.scene.material.opacity) if hair else []
        group3 = self._group3(t, stage, layers, hair, alpha, ribbon) if hair else []
        consts = frame.plan.constants["hair_oit" if stage == "hair_oit" else stage]
        for g, group in enumerate(groups):
            colour, depth = attachments(g, g == len(groups) - 1)
            hpass = encoder.begin_render_pass(label=f"OitPass.{stage}",
                                              color_attachments=colour,
                                              depth_stencil_attachment=depth)
            if group:
                hpass.set_pipeline(self.hair_pipeline(consts, frame.lut_filterable,
                                                      frame.plan.primitive, stage,
                                                      (layers + 3) // 4))
                hpass.set_bind_group(0, frame.resources.frame_group)
                hpass.set_bind_group(1, frame.lut_group)
                hpass.set_bind_group(2, frame.shadow_group)
                if not ribbon:
                    hpass.set_bind_group(3, group3[0])
            for d in group:
                if ribbon:
                    hpass.set_bind_group(3, group3[d.chunk])
                    gpu.draw(hpass, RIBBON_SEGMENT_VERTICES * (d.index_count - 1), 1,
                             RIBBON_SEGMENT_VERTICES * d.first_index)
                else:
                    gpu.draw_indexed(hpass, [d.vertices, alpha[d.chunk]], d.indices,
                                     d.index_count, d.first_index)
            hpass.end()

    def encode(self, encoder: Any, frame: Frame) -> None:
        frame.ensure_cleared(encoder)  # the opaque image and depth the strands blend over
        r = frame.scene.render
        t = frame.resources.slot(self, lambda: self._targets(r.width, r.height))
        q = gpu.get_device().queue
        q.write_buffer(t["raster"], 0, raster_record(frame.scene).tobytes())
        plan = frame.plan
        build = "eye_splat" if "eye_splat" in plan.passes else "eye_opacity"
        layers = int(plan.constants[build]["MW_EYE_LAYERS"]) if build in plan.passes else 0
        if layers and frame.hair:
            q.write_buffer(t["eye"], 0, eye_record(
                frame.scene.camera, frame.bounds, frame.scene.effects.visibility_depth,
                layers).tobytes())
            maps = self._eye_maps(t, layers)
            frame.outputs["eye_planes"] = maps[0]

            def first_depth(g: int, last: bool) -> tuple[list[Any], dict[str, Any]]:
                att = {"view": maps[4], "depth_store_op": "store"}
                if g == 0:
                    att.update(depth_load_op="clear", depth_clear_value=1.0)
                else:
                    att["depth_load_op"] = "load"
                return [], att

            def planes(g: int, last: bool) -> tuple[list[Any], None]:
                return [{"view": v, "store_op": "store",
                         **({"load_op": "clear", "clear_value": (0.0, 0.0, 0.0, 0.0)}
                            if g == 0 else {"load_op": "load"})} for v in maps[1]], None

            if build == "eye_splat":
                self.eye_splat().encode(encoder, frame, t, maps[0], maps[4])
                encoder = frame.mark(encoder, "eye_splat+eye_resolve")
            else:
                self._draw_hair(encoder, frame, t, "eye_depth", layers, first_depth)
                self._draw_hair(encoder, frame, t, "eye_opacity", layers, planes)
                encoder = frame.mark(encoder, "eye_depth+eye_opacity")
            if "eye_cut" in plan.passes:
                cpass = encoder.begin_render_pass(
                    label="OitPass.eye_cut", color_attachments=[],
                    depth_stencil_attachment=frame.hair_depth_attachment(write=True))
                cpass.set_pipeline(self.cut_pipeline())
                cpass.set_bind_group(0, maps[5])
                gpu.draw(cpass, 3)
                cpass.end()
                encoder = frame.mark(encoder, "eye_cut")

        def oit_targets(g: int, last: bool) -> tuple[list[Any], dict[str, Any]]:
            atts = []
            for name, clear in (("accum", (0.0, 0.0, 0.0, 0.0)),
                                ("reveal", (1.0, 1.0, 1.0, 1.0))):
                att = {"view": t[f"{name}_view"], "store_op": "store"}
                if g == 0:
                    att.update(load_op="clear", clear_value=clear)
                else:
                    att["load_op"] = "load"
                atts.append(att)
            return atts, frame.hair_depth_attachment(keep=not last)

        self._draw_hair(encoder, frame, t, "hair_oit", layers, oit_targets)
        encoder = frame.mark(encoder, "hair_oit")
        cpass = encoder.begin_render_pass(label="OitPass.composite", color_attachments=[{
            "view": frame.resources.resolved_view, "load_op": "load", "store_op": "store"}])
        cpass.set_pipeline(self.composite_pipeline())
        cpass.set_bind_group(0, t["composite_group"])
        gpu.draw(cpass, 3)
        cpass.end()
