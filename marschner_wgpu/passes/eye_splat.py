"""``eye_splat`` + ``eye_resolve``: the eye planes of ``effects.visibility = "eye"`` built by
a compute splat of the hair's line strips (``entry_eye_splat.wgsl``,
``entry_eye_resolve.wgsl``) instead of the rasterised ``eye_depth`` and ``eye_opacity``
passes: the first hair depth of each pixel with an atomic max, each sample's optical depth
into one u32 slice of its pixel with an atomic add, then the resolve writes ℓ₀ and the planes
into the same textures the rasterised passes fill. :class:`marschner_wgpu.passes.oit.OitPass`
owns those textures and calls :meth:`EyeSplat.encode`; the plan's reasons are in
:mod:`marschner_wgpu.plan.visibility` and the method in ``docs/coverage.md`` ("Visibility from
the eye").
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from marschner_wgpu import gpu, wgsl
from marschner_wgpu.passes.shadow_maps import SPLAT_ROW, SPLAT_WORKGROUP
from marschner_wgpu.plan.visibility import eye_slice_bytes

__all__ = ["EYE_DEPTH_FORMAT", "EYE_PLANES_FORMAT", "RESOLVE_WORKGROUP", "EyeSplat"]

SPLAT_SHADER = "entry_eye_splat.wgsl"
RESOLVE_SHADER = "entry_eye_resolve.wgsl"
#: Workgroup side of ``cs_eye_resolve`` (MW_EYE_RESOLVE_WORKGROUP of the entry).
RESOLVE_WORKGROUP = 8
#: The eye planes (four per array layer) and the first-hair-depth map ℓ₀ (OitPass's textures).
EYE_PLANES_FORMAT = "rgba16float"
EYE_DEPTH_FORMAT = "depth32float"


class _Buffers:
    """A frame's splat buffers: the first-depth bits and the slices, for one target size."""

    def __init__(self, width: int, height: int, layers: int) -> None:
        wgpu = gpu.import_wgpu()
        dev = gpu.get_device()
        bu = wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_DST | wgpu.BufferUsage.COPY_SRC
        self.config = (width, height, layers)
        self.front = dev.create_buffer(label="EyeSplat.front", size=width * height * 4,
                                       usage=bu)
        self.slices = dev.create_buffer(label="EyeSplat.slices",
                                        size=eye_slice_bytes(width, height, layers), usage=bu)
        self.groups: dict[Any, Any] = {}


class EyeSplat:
    """The eye splat's pipelines and layouts; its buffers are per frame
    (``frame.resources``)."""

    def __init__(self) -> None:
        wgpu = gpu.import_wgpu()
        dev = gpu.get_device()
        cs, fs = wgpu.ShaderStage.COMPUTE, wgpu.ShaderStage.FRAGMENT
        ro, rw = "read-only-storage", "storage"
        self.splat_layout = dev.create_bind_group_layout(label="EyeSplat.splat", entries=[
            *({"binding": b, "visibility": cs, "buffer": {"type": "uniform"}} for b in (0, 1, 2)),
            *({"binding": b, "visibility": cs, "buffer": {"type": ro}} for b in (3, 4, 5)),
            *({"binding": b, "visibility": cs, "buffer": {"type": rw}} for b in (6, 7))])
        self.front_layout = dev.create_bind_group_layout(label="EyeSplat.front", entries=[
            *({"binding": b, "visibility": fs, "buffer": {"type": "uniform"}} for b in (0, 1)),
            {"binding": 2, "visibility": fs, "buffer": {"type": ro}}])
        self.resolve_layout = dev.create_bind_group_layout(label="EyeSplat.resolve", entries=[
            {"binding": 3, "visibility": cs, "buffer": {"type": ro}},
            {"binding": 4, "visibility": cs,
             "storage_texture": {"access": "write-only", "format": EYE_PLANES_FORMAT,
                                 "view_dimension": "2d-array"}}])
        self.splat_pipeline_layout, self.resolve_pipeline_layout = (
            dev.create_pipeline_layout(label=f"EyeSplat.{name}", bind_group_layouts=[lay])
            for name, lay in (("splat", self.splat_layout), ("resolve", self.resolve_layout)))

    def splat_pipeline(self, entry: str, constants: Mapping[str, Any]) -> Any:
        """``cs_eye_splat_front`` or ``cs_eye_splat_slices``."""
        return gpu.compute_pipeline(wgsl.source(SPLAT_SHADER), entry, constants,
                                    label=f"{SPLAT_SHADER} {entry}",
                                    layout=self.splat_pipeline_layout)

    def resolve_pipeline(self, constants: Mapping[str, Any]) -> Any:
        """``cs_eye_resolve``: the slices' running sums into the eye planes."""
        return gpu.compute_pipeline(wgsl.source(RESOLVE_SHADER), "cs_eye_resolve", constants,
                                    label=RESOLVE_SHADER, layout=self.resolve_pipeline_layout)

    def front_pipeline(self, constants: Mapping[str, Any]) -> Any:
        """``fs_eye_front``: ℓ₀ from the splat into the first-depth map (fullscreen,
        "always")."""
        return gpu.fullscreen_pipeline(
            wgsl.source(RESOLVE_SHADER), RESOLVE_SHADER, "EyeSplat front",
            ("vs_eye_front", "fs_eye_front"), [], constants=constants,
            bind_group_layouts=[self.front_layout],
            depth_stencil={"format": EYE_DEPTH_FORMAT, "depth_write_enabled": True,
                           "depth_compare": "always"})

    def encode(self, encoder: Any, frame: Any, uniforms: Mapping[str, Any], planes: Any,
               first_view: Any) -> None:
        """The eye planes of ``frame``'s hair into ``planes`` (the rgba16float array texture
        of the eye planes, ``STORAGE_BINDING``) and ℓ₀ into ``first_view`` (the first-depth
        map): ``uniforms`` holds the buffers ``"raster"`` (MwStrandRaster) and ``"eye"``
        (MwEyeVisibility), written for this frame. Each index buffer the frame's draws use is
        walked whole, one invocation per index."""
        plan, hair = frame.plan, frame.hair
        r = frame.scene.render
        consts = plan.constants["eye_splat"]
        layers = int(consts["MW_EYE_LAYERS"])
        held = frame.resources.slot(self, dict)  # (width, height, K) → _Buffers
        config = (r.width, r.height, layers)
        bufs = held.get(config)
        if bufs is None:
            bufs = held[config] = _Buffers(*config)
        alpha = hair.alpha(frame.scene.material.opacity)
        strips: dict[int, tuple[Any, Any, Any]] = {}
        for draws in hair.pass_draws():
            for d in draws:
                strips.setdefault(id(d.indices), (d.vertices, d.indices, alpha[d.chunk]))
        encoder.clear_buffer(bufs.front)
        encoder.clear_buffer(bufs.slices)
        dev = gpu.get_device()
        fixed = [{"binding": 0, "resource": {"buffer": frame.resources.frame_buf}},
                 {"binding": 1, "resource": {"buffer": uniforms["raster"]}},
                 {"binding": 2, "resource": {"buffer": uniforms["eye"]}},
                 {"binding": 6, "resource": {"buffer": bufs.front}},
                 {"binding": 7, "resource": {"buffer": bufs.slices}}]
        # made each frame, as the shadow splat's: they hold the hair's buffers
        binds = [(dev.create_bind_group(label="EyeSplat.splat", layout=self.splat_layout,
                                        entries=[*fixed,
                                                 {"binding": 3, "resource": {"buffer": vb}},
                                                 {"binding": 4, "resource": {"buffer": ib}},
                                                 {"binding": 5, "resource": {"buffer": ab}}]),
                  ib.size // 4) for vb, ib, ab in strips.values()]
        for entry in ("cs_eye_splat_front", "cs_eye_splat_slices"):
            cpass = encoder.begin_compute_pass(label=f"EyeSplat {entry}")
            cpass.set_pipeline(self.splat_pipeline(entry, consts))
            for group, count in binds:
                cpass.set_bind_group(0, group)
                needed = -(-count // SPLAT_WORKGROUP)
                gpu.dispatch(cpass, min(needed, SPLAT_ROW), -(-needed // SPLAT_ROW))
            cpass.end()
        resolve = plan.constants["eye_resolve"]
        fpass = encoder.begin_render_pass(
            label="EyeSplat front", color_attachments=[], depth_stencil_attachment={
                "view": first_view, "depth_load_op": "clear", "depth_clear_value": 1.0,
                "depth_store_op": "store"})
        fpass.set_pipeline(self.front_pipeline(resolve))
        fpass.set_bind_group(0, self._group(bufs, "front", self.front_layout, [
            {"binding": 0, "resource": {"buffer": uniforms["eye"]}},
            {"binding": 1, "resource": {"buffer": uniforms["raster"]}},
            {"binding": 2, "resource": {"buffer": bufs.front}}]))
        gpu.draw(fpass, 3)
        fpass.end()
        cpass = encoder.begin_compute_pass(label="EyeSplat resolve")
        cpass.set_pipeline(self.resolve_pipeline(resolve))
        cpass.set_bind_group(0, self._group(bufs, ("resolve", id(planes)), self.resolve_layout, [
            {"binding": 3, "resource": {"buffer": bufs.slices}},
            {"binding": 4, "resource": planes.create_view(dimension="2d-array")}]))
        gpu.dispatch(cpass, -(-r.width // RESOLVE_WORKGROUP), -(-r.height // RESOLVE_WORKGROUP))
        cpass.end()

    @staticmethod
    def _group(bufs: _Buffers, key: Any, layout: Any, entries: list[dict[str, Any]]) -> Any:
        group = bufs.groups.get(key)
        if group is None:
            group = bufs.groups[key] = gpu.get_device().create_bind_group(
                label=f"EyeSplat {key}", layout=layout, entries=entries)
        return group
