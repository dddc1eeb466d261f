"""``shadow_depth`` + ``shadow_cut`` + ``shadow_opacity``: opacity shadow maps [KN01, GG2] and
deep opacity maps [YK08] per directional light (``entry_shadow_deep.wgsl``,
``entry_shadow_cut.wgsl``, ``entry_shadow_opacity.wgsl``); or, for deep maps with
``effects.shadow_raster = "compute"``, ``shadow_depth`` (the head alone) + ``shadow_splat`` +
``shadow_resolve`` (``entry_shadow_splat.wgsl``, ``entry_shadow_resolve.wgsl``): the hair
splatted into u32 slices by a compute shader, then written into the same maps.

The plan decides the mode, layers and constants (:mod:`marschner_wgpu.plan.shadows`); the
method and its artefacts are in ``docs/shadows.md``. The pass leaves the hair passes' group 2
in ``frame.shadow_group`` (a group of 1×1 dummies, never read, when the plan has no shadows).
"""

from __future__ import annotations

import threading
import weakref
from collections.abc import Mapping
from typing import Any

import numpy as np

from marschner_wgpu import gpu, wgsl
from marschner_wgpu.errors import DeviceError
from marschner_wgpu.gpu import layouts
from marschner_wgpu.gpu.geometry import (
    ALPHA_BUFFER,
    HAIR_POSITION_BUFFER,
    HEAD_POSITION_BUFFER,
    RADIUS_OFFSET,
    VERTEX_STRIDE,
)
from marschner_wgpu.gpu.structs import MAX_LIGHTS, SHADOW_LIGHT_DTYPE
from marschner_wgpu.passes.frame import ADDITIVE_BLEND, Frame
from marschner_wgpu.plan.shadows import first_spacing, light_frame, slice_bytes

__all__ = ["DEPTH_FORMAT", "HAIR_COVERAGE_BUFFER", "OPACITY_FORMAT", "ShadowMapPass",
           "shadow_light_records"]

OPACITY_FORMAT = "rgba16float"
DEPTH_FORMAT = "depth32float"
OPACITY_SHADER = "entry_shadow_opacity.wgsl"
DEPTH_SHADER = "entry_shadow_deep.wgsl"
CUT_SHADER = "entry_shadow_cut.wgsl"
SPLAT_SHADER = "entry_shadow_splat.wgsl"
RESOLVE_SHADER = "entry_shadow_resolve.wgsl"
#: Invocations per workgroup of the splat (MW_SPLAT_WORKGROUP of the entry): one per index.
SPLAT_WORKGROUP = 64
#: Workgroups per row of a dispatch (WebGPU's default maxComputeWorkgroupsPerDimension).
SPLAT_ROW = 65535
#: Workgroup side of ``cs_shadow_resolve`` (MW_SHADOW_RESOLVE_WORKGROUP of the entry).
RESOLVE_WORKGROUP = 8
#: The opacity pass's depth test against the cut (``shadow_cut``): a fragment at the cut's
#: depth is kept (``mw_shadow_cut_depth`` already adds MW_SHADOW_CUT_SLACK), never written.
CUT_TEST = {"format": DEPTH_FORMAT, "depth_write_enabled": False,
            "depth_compare": "less-equal"}
#: The hair vertex buffer read by ``vs_shadow_hair``: position (location 0, offset 0), unit
#: tangent (location 2, offset 12) and radius (location 3, ``RADIUS_OFFSET``) for each
#: fragment's coverage (alpha is location 1): the camera's per-point radius, taper included.
HAIR_COVERAGE_BUFFER = {"array_stride": VERTEX_STRIDE, "step_mode": "vertex", "attributes": [
    {"format": "float32x3", "offset": 0, "shader_location": 0},
    {"format": "float32x3", "offset": 12, "shader_location": 2},
    {"format": "float32", "offset": RADIUS_OFFSET, "shader_location": 3}]}
#: Side of the target of the line-rule probe (:meth:`ShadowMapPass.line_rule`), texels: eight
#: parallel 45° lines, each spanning half of it along each axis, at sub-texel offsets k/8.
LINE_PROBE_SIZE = 128
LINE_PROBE_LINES = 8
#: Fragments per major-axis texel of a 45° line above which the device draws rectangular lines
#: (line_rule 1: √2, one fragment per texel of length) rather than by the diamond-exit rule
#: (1): their geometric mean.
LINE_RULE_THRESHOLD = 2.0 ** 0.25


def shadow_light_records(scene: Any, plan: Any, bounds: tuple[Any, Any],
                         line_rule: int = 0) -> np.ndarray:
    """``MwShadowLight`` records of the scene's lights (``SHADOW_LIGHT_DTYPE``, MAX_LIGHTS);
    ``line_rule`` the device's (:meth:`ShadowMapPass.line_rule`). The strands' radii come
    from the vertex buffer (per point, as in the camera passes)."""
    fx = scene.effects
    layers = plane_count(plan)
    per_light = (layers + 3) // 4
    out = np.zeros(MAX_LIGHTS, dtype=SHADOW_LIGHT_DTYPE)
    for i, light in enumerate(scene.lights):
        frame = light_frame(light.to_light(), *bounds)
        growth = fx.shadow_deep_growth if plan.shadows == "deep" else 1.0
        span = fx.shadow_deep_depth / frame.depth_range if plan.shadows == "deep" else 1.0
        out[i]["view_proj"] = frame.wgsl_matrix()
        out[i]["layer_depth"] = first_spacing(span, growth, layers)
        out[i]["layer_growth"] = growth
        out[i]["kappa"] = fx.shadow_kappa
        out[i]["texel_size"] = frame.texel_size(fx.shadow_resolution)
        out[i]["line_rule"] = line_rule
        out[i]["strand_weight"] = fx.shadow_strand_step
        out[i]["layer_base"] = i * per_light
        out[i]["depth_layer"] = 2 * i  # head depth; hair z₀ in 2i + 1
    return out


def plane_constants(plan: Any) -> Mapping[str, Any]:
    """The constants of the pass that fills the plan's planes (``shadow_opacity``, or
    ``shadow_splat``), whose MW_SHADOW_LAYERS is K."""
    return plan.constants.get("shadow_opacity") or plan.constants["shadow_splat"]


def plane_count(plan: Any) -> int:
    """K, the planes per light of the plan's shadow maps (rasterised or splatted)."""
    return int(plane_constants(plan)["MW_SHADOW_LAYERS"])


def _weak(obj: Any) -> Any:
    """A weak reference to ``obj``, or a callable returning None for None."""
    return (lambda: None) if obj is None else weakref.ref(obj)


class _PerFrame:
    """A frame's shadow objects: uniform buffers (written every frame) and the planes."""

    def __init__(self) -> None:
        wgpu = gpu.import_wgpu()
        dev = gpu.get_device()
        u = wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST
        self.light_bufs = [dev.create_buffer(label=f"ShadowMapPass.MwShadowLight {i}",
                                             size=SHADOW_LIGHT_DTYPE.itemsize, usage=u)
                           for i in range(MAX_LIGHTS)]
        self.shadows_buf = dev.create_buffer(label="ShadowMapPass.MwShadows",
                                             size=SHADOW_LIGHT_DTYPE.itemsize * MAX_LIGHTS,
                                             usage=u)
        self.config: tuple | None = None
        #: What the planes were last drawn from (:meth:`ShadowMapPass.encode`): the key of
        #: the records, constants and settings, and weak references to the hair and head.
        self.drawn_from: tuple | None = None
        self.maps: Any = None
        self.depth: Any = None
        self.cut: Any = None
        # shadow_splat: one light's first-depth bits and slices (u32), reused light by light
        self.front: Any = None
        self.slices: Any = None
        self.groups: dict[str, Any] = {}


class ShadowMapPass:
    """Light-space passes of ``effects.shadows`` for every directional light."""

    def __init__(self) -> None:
        wgpu = gpu.import_wgpu()
        dev = gpu.get_device()
        self.pass_layout = dev.create_bind_group_layout(label="ShadowMapPass.opacity", entries=[
            {"binding": 0, "visibility": wgpu.ShaderStage.VERTEX | wgpu.ShaderStage.FRAGMENT,
             "buffer": {"type": "uniform"}},
            {"binding": 1, "visibility": wgpu.ShaderStage.FRAGMENT,
             "texture": {"sample_type": "depth", "view_dimension": "2d-array"}},
        ])
        self.depth_layout = dev.create_bind_group_layout(label="ShadowMapPass.depth", entries=[
            {"binding": 0, "visibility": wgpu.ShaderStage.VERTEX, "buffer": {"type": "uniform"}},
        ])
        cs, ro, rw = wgpu.ShaderStage.COMPUTE, "read-only-storage", "storage"
        self.splat_layout = dev.create_bind_group_layout(label="ShadowMapPass.splat", entries=[
            {"binding": 0, "visibility": cs, "buffer": {"type": "uniform"}},
            *({"binding": b, "visibility": cs, "buffer": {"type": ro}} for b in (1, 2, 3)),
            *({"binding": b, "visibility": cs, "buffer": {"type": rw}} for b in (4, 5))])
        self.front_layout = dev.create_bind_group_layout(label="ShadowMapPass.front", entries=[
            {"binding": 0, "visibility": wgpu.ShaderStage.FRAGMENT, "buffer": {"type": ro}}])
        self.resolve_layout = dev.create_bind_group_layout(label="ShadowMapPass.resolve",
                                                           entries=[
            {"binding": 0, "visibility": cs, "buffer": {"type": ro}},
            {"binding": 1, "visibility": cs, "buffer": {"type": ro}},
            {"binding": 2, "visibility": cs,
             "storage_texture": {"access": "write-only", "format": OPACITY_FORMAT,
                                 "view_dimension": "2d-array"}}])
        self.splat_pipeline_layout, self.resolve_pipeline_layout = (
            dev.create_pipeline_layout(label=f"ShadowMapPass.{name}", bind_group_layouts=[lay])
            for name, lay in (("splat", self.splat_layout), ("resolve", self.resolve_layout)))
        self.sampler = dev.create_sampler(
            label="ShadowMapPass.sampler (linear)", address_mode_u="clamp-to-edge",
            address_mode_v="clamp-to-edge", address_mode_w="clamp-to-edge",
            mag_filter="linear", min_filter="linear", mipmap_filter="nearest")
        # the receivers gather the depth layers through it (mw_shadow_deep_strands)
        self.gather_sampler = dev.create_sampler(
            label="ShadowMapPass.sampler (nearest, gathers)", address_mode_u="clamp-to-edge",
            address_mode_v="clamp-to-edge", address_mode_w="clamp-to-edge",
            mag_filter="nearest", min_filter="nearest", mipmap_filter="nearest")
        self._dummy: tuple[Any, ...] | None = None
        self._dummy_lock = threading.Lock()  # one pass object serves every thread's frames
        self._line_rule: int | None = None

    # ---- GPU objects -------------------------------------------------------------------

    def receiver_group(self, shadows_buf: Any, maps: Any, depth: Any) -> Any:
        """Group 2 of the hair passes over ``maps`` and ``depth``."""
        return gpu.get_device().create_bind_group(
            label="ShadowMapPass.receiver", layout=layouts.shadow_receiver_layout(), entries=[
                {"binding": 0, "resource": {"buffer": shadows_buf}},
                {"binding": 1, "resource": maps.create_view(dimension="2d-array")},
                {"binding": 2, "resource": depth.create_view(dimension="2d-array")},
                {"binding": 3, "resource": self.sampler},
                {"binding": 4, "resource": self.gather_sampler}])

    def dummy_group(self) -> Any:
        """A receiver group of 1×1 dummies (never read: MW_SHADOWS = 0); never written, so
        shared by every frame."""
        with self._dummy_lock:
            return self._dummy_group()

    def _dummy_group(self) -> Any:
        if self._dummy is None:
            wgpu = gpu.import_wgpu()
            dev = gpu.get_device()
            tu = wgpu.TextureUsage
            maps = dev.create_texture(label="ShadowMapPass.planes (unused)", size=(1, 1, 1),
                                      format=OPACITY_FORMAT, usage=tu.TEXTURE_BINDING)
            depth = dev.create_texture(label="ShadowMapPass.depth (unused)", size=(1, 1, 1),
                                       format=DEPTH_FORMAT, usage=tu.TEXTURE_BINDING)
            buf = dev.create_buffer(label="ShadowMapPass.MwShadows (unused)",
                                    size=SHADOW_LIGHT_DTYPE.itemsize * MAX_LIGHTS,
                                    usage=wgpu.BufferUsage.UNIFORM)
            self._dummy = (maps, depth, buf, self.receiver_group(buf, maps, depth))
        return self._dummy[3]

    def line_rule(self) -> int:
        """How this device rasterises 1-px lines (``MwShadowLight.line_rule``): 1 when a line
        draws one fragment per texel of its length (rectangular lines; lavapipe), 0 when one
        per major-axis texel (the diamond-exit rule). Measured once, with the hair opacity
        pipeline itself: eight 45° strands at sub-texel offsets k/8 (a single line through
        texel corners draws the same fragments under both rules), each fragment adding 0.5,
        read back and counted."""
        with self._dummy_lock:
            if self._line_rule is None:
                self._line_rule = self._measure_line_rule()
            return self._line_rule

    def _measure_line_rule(self) -> int:
        wgpu = gpu.import_wgpu()
        dev = gpu.get_device()
        n = LINE_PROBE_SIZE
        rec = np.zeros(1, dtype=SHADOW_LIGHT_DTYPE)
        rec[0]["view_proj"] = np.eye(4, dtype=np.float32).reshape(16)  # world = light clip
        rec[0]["layer_depth"] = 1.0
        rec[0]["kappa"] = 1.0
        rec[0]["texel_size"] = 1.0
        rec[0]["line_rule"] = 1
        rec[0]["strand_weight"] = 1.0
        k = LINE_PROBE_LINES
        span = 0.5 * n  # texels along each axis
        clip = 2.0 / n  # clip units per texel
        verts = np.zeros((2 * k, VERTEX_STRIDE // 4), dtype=np.float32)
        for j in range(k):
            y0 = -0.9 + j * (span / k + 1.0 / k) * clip
            verts[2 * j:2 * j + 2, 0:3] = [[-0.9, y0, 0.5], [-0.9 + span * clip,
                                                          y0 + span * clip, 0.5]]
        verts[:, 3:6] = [1.0, 0.0, 0.0]
        verts[:, RADIUS_OFFSET // 4] = 0.25  # 2r/s = 0.5 with s = 1 and d = (1, 0): c = 0.5
        indices = np.full(3 * k, 0xFFFFFFFF, dtype=np.uint32)
        indices[0::3], indices[1::3] = np.arange(0, 2 * k, 2), np.arange(1, 2 * k, 2)
        bu = wgpu.BufferUsage
        bufs = [dev.create_buffer_with_data(label=f"ShadowMapPass.line probe {name}",
                                            data=data.tobytes(), usage=usage)
                for name, data, usage in (
                    ("light", rec, bu.UNIFORM), ("vertices", verts, bu.VERTEX),
                    ("alpha", np.ones(2 * k, np.float32), bu.VERTEX),
                    ("indices", indices, bu.INDEX))]
        tu = wgpu.TextureUsage
        target = dev.create_texture(label="ShadowMapPass.line probe", size=(n, n, 1),
                                    format=OPACITY_FORMAT,
                                    usage=tu.RENDER_ATTACHMENT | tu.COPY_SRC)
        depth = dev.create_texture(label="ShadowMapPass.line probe depth (unused)",
                                   size=(1, 1, 1), format=DEPTH_FORMAT,
                                   usage=tu.TEXTURE_BINDING)
        group = dev.create_bind_group(label="ShadowMapPass.line probe", layout=self.pass_layout,
                                      entries=[{"binding": 0, "resource": {"buffer": bufs[0]}},
                                               {"binding": 1, "resource": depth.create_view(
                                                   dimension="2d-array")}])
        encoder = dev.create_command_encoder(label="ShadowMapPass.line probe")
        rp = encoder.begin_render_pass(label="ShadowMapPass line probe", color_attachments=[{
            "view": target.create_view(), "load_op": "clear", "store_op": "store",
            "clear_value": (0.0, 0.0, 0.0, 0.0)}])
        rp.set_pipeline(self.opacity_pipeline({"MW_SHADOW_LAYERS": 4, "MW_SHADOW_DEEP": False},
                                              hair=True, targets=1))
        rp.set_bind_group(0, group)
        gpu.draw_indexed(rp, bufs[1:3], bufs[3], len(indices))
        rp.end()
        gpu.submit(encoder.finish())
        fragments = float(gpu.read_texture(target)[..., 0].sum()) / 0.5
        per_texel = fragments / (k * span)
        return int(per_texel > LINE_RULE_THRESHOLD)

    def _textures(self, pf: _PerFrame, size: int, layers: int, depth_layers: int,
                  cut_layers: int, splat_bytes: int = 0) -> None:
        """(Re)make the maps and, with ``splat_bytes`` > 0, the splat's z₀ bits and slices
        (``splat_bytes`` each light's slices) when the configuration changed."""
        config = (size, layers, depth_layers, cut_layers, splat_bytes)
        if pf.config == config:
            return
        wgpu = gpu.import_wgpu()
        tu = wgpu.TextureUsage
        dev = gpu.get_device()
        pf.maps = dev.create_texture(
            label="ShadowMapPass.opacity_planes", size=(size, size, layers),
            format=OPACITY_FORMAT, usage=tu.RENDER_ATTACHMENT | tu.TEXTURE_BINDING | tu.COPY_SRC
            | (tu.STORAGE_BINDING if splat_bytes else 0))
        bu = wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_DST | wgpu.BufferUsage.COPY_SRC
        pf.front, pf.slices = (dev.create_buffer(label=f"ShadowMapPass.{name}", size=n, usage=bu)
                               if splat_bytes else None
                               for name, n in (("front", size * size * 4),
                                               ("slices", splat_bytes)))
        dsize = size if depth_layers else 1
        pf.depth = dev.create_texture(
            label="ShadowMapPass.first_depth", size=(dsize, dsize, max(depth_layers, 1)),
            format=DEPTH_FORMAT, usage=tu.RENDER_ATTACHMENT | tu.TEXTURE_BINDING)
        pf.cut = dev.create_texture(
            label="ShadowMapPass.cut", size=(size, size, cut_layers), format=DEPTH_FORMAT,
            usage=tu.RENDER_ATTACHMENT) if cut_layers else None
        pf.config = config
        pf.drawn_from = None
        pf.groups = {"receiver": self.receiver_group(pf.shadows_buf, pf.maps, pf.depth)}

    def opacity_pipeline(self, constants: Mapping[str, Any], hair: bool, targets: int,
                         cut: bool = False) -> Any:
        """The opacity planes' pipeline; ``cut``: tested against the ``shadow_cut`` depth
        (:data:`CUT_TEST`)."""
        src = wgsl.source(OPACITY_SHADER)
        consts = {str(k): v for k, v in constants.items()}

        def factory(device: Any) -> Any:
            module = gpu.shader_module(src, OPACITY_SHADER)
            layout = device.create_pipeline_layout(label="ShadowMapPass.opacity",
                                                   bind_group_layouts=[self.pass_layout])
            buffers = [HAIR_COVERAGE_BUFFER, ALPHA_BUFFER(1)] if hair else [HEAD_POSITION_BUFFER]
            return device.create_render_pipeline(
                label=f"ShadowMapPass opacity ({'hair' if hair else 'head'})", layout=layout,
                vertex={"module": module, "entry_point": "vs_shadow_hair" if hair else
                        "vs_shadow_head", "constants": consts, "buffers": buffers},
                primitive={"topology": "line-strip", "strip_index_format": "uint32"} if hair
                else {"topology": "triangle-list", "cull_mode": "none"},
                fragment={"module": module, "entry_point": "fs_shadow_opacity",
                          "constants": consts,
                          "targets": [{"format": OPACITY_FORMAT,
                                       "blend": ADDITIVE_BLEND}] * targets},
                depth_stencil=CUT_TEST if cut else None,
            )
        key = ("shadow_opacity", gpu.source_hash(src), gpu.constants_key(consts), hair, targets,
               cut)
        return gpu.render_pipeline(key, factory)

    def splat_pipeline(self, entry: str, constants: Mapping[str, Any]) -> Any:
        """``cs_shadow_splat_front`` or ``cs_shadow_splat_slices``."""
        return gpu.compute_pipeline(wgsl.source(SPLAT_SHADER), entry, constants,
                                    label=f"{SPLAT_SHADER} {entry}",
                                    layout=self.splat_pipeline_layout)

    def resolve_pipeline(self, constants: Mapping[str, Any]) -> Any:
        """``cs_shadow_resolve``: the slices' running sums into one light's planes."""
        return gpu.compute_pipeline(wgsl.source(RESOLVE_SHADER), "cs_shadow_resolve",
                                    constants, label=RESOLVE_SHADER,
                                    layout=self.resolve_pipeline_layout)

    def front_pipeline(self, constants: Mapping[str, Any]) -> Any:
        """``fs_shadow_front``: z₀ from the splat into a depth layer (fullscreen, "always")."""
        return gpu.fullscreen_pipeline(
            wgsl.source(RESOLVE_SHADER), RESOLVE_SHADER, "ShadowMapPass front",
            ("vs_shadow_front", "fs_shadow_front"), [], constants=constants,
            bind_group_layouts=[self.front_layout],
            depth_stencil={"format": DEPTH_FORMAT, "depth_write_enabled": True,
                           "depth_compare": "always"})

    def depth_pipeline(self, hair: bool) -> Any:
        src = wgsl.source(DEPTH_SHADER)

        def factory(device: Any) -> Any:
            module = gpu.shader_module(src, DEPTH_SHADER)
            layout = device.create_pipeline_layout(label="ShadowMapPass.depth",
                                                   bind_group_layouts=[self.depth_layout])
            return device.create_render_pipeline(
                label=f"ShadowMapPass depth ({'hair' if hair else 'head'})", layout=layout,
                vertex={"module": module, "entry_point": "vs_shadow_depth",
                        "buffers": [HAIR_POSITION_BUFFER if hair else HEAD_POSITION_BUFFER]},
                primitive={"topology": "line-strip", "strip_index_format": "uint32"} if hair
                else {"topology": "triangle-list", "cull_mode": "none"},
                depth_stencil={"format": DEPTH_FORMAT, "depth_write_enabled": True,
                               "depth_compare": "less"},
            )
        return gpu.render_pipeline(("shadow_depth", gpu.source_hash(src), hair), factory)

    def cut_pipeline(self, constants: Mapping[str, Any]) -> Any:
        """The depth cut (``entry_shadow_cut.wgsl``): a fullscreen triangle writing every
        texel's depth ("always")."""
        return gpu.fullscreen_pipeline(
            wgsl.source(CUT_SHADER), CUT_SHADER, "ShadowMapPass cut",
            ("vs_shadow_cut", "fs_shadow_cut"), [], constants=constants,
            bind_group_layouts=[self.pass_layout],
            depth_stencil={"format": DEPTH_FORMAT, "depth_write_enabled": True,
                           "depth_compare": "always"})

    # ---- recording ---------------------------------------------------------------------

    def encode(self, encoder: Any, frame: Frame) -> None:
        plan, scene = frame.plan, frame.scene
        splat = "shadow_splat" in plan.passes
        if not ("shadow_opacity" in plan.passes or splat) or frame.bounds is None:
            frame.shadow_group = self.dummy_group()
            return
        fx = scene.effects
        deep = "shadow_depth" in plan.passes
        cut = "shadow_cut" in plan.passes
        consts = plane_constants(plan)
        layers = int(consts["MW_SHADOW_LAYERS"])
        per_light = (layers + 3) // 4
        n = len(scene.lights)
        size = fx.shadow_resolution
        lim = gpu.limits()
        if size > lim["max-texture-dimension-2d"] or n * per_light > lim[
                "max-texture-array-layers"]:
            raise DeviceError(f"shadow maps of {size}² × {n * per_light} layers exceed this "
                              "device's texture limits: lower effects.shadow_resolution")
        pf = frame.resources.slot(self, _PerFrame)
        self._textures(pf, size, n * per_light, 2 * n if deep else 0, n if cut else 0,
                       slice_bytes(size, layers) if splat else 0)
        hair = frame.hair
        records = shadow_light_records(scene, plan, frame.bounds, self.line_rule())
        q = gpu.get_device().queue
        q.write_buffer(pf.shadows_buf, 0, records.tobytes())
        frame.outputs["shadow_maps"] = (pf.maps, pf.depth)
        frame.outputs["shadow_lights"] = records
        frame.shadow_group = pf.groups["receiver"]
        head = frame.head
        # A large model is drawn in several passes (geometry.PASS_POINTS: lavapipe's memory);
        # the first clears, the others load.
        # effects.shadow_strand_step = k: every k-th strand (MwShadowLight.strand_weight = k).
        groups = hair.pass_draws(step=fx.shadow_strand_step) if hair else []
        # What the planes are drawn from: everything the passes below read but the vertex
        # and index buffers, which are the hair's and the head's (held by identity). The
        # camera is not in it: a turntable's frames share one set of planes.
        key = (records.tobytes(), float(scene.material.opacity), gpu.constants_key(consts),
               gpu.constants_key(plan.constants.get("shadow_cut", {})), deep, cut, splat,
               tuple(len(draws) for draws in groups),
               tuple(gpu.source_hash(wgsl.source(name))
                     for name in (OPACITY_SHADER, DEPTH_SHADER, CUT_SHADER, SPLAT_SHADER,
                                  RESOLVE_SHADER)))
        made = pf.drawn_from
        if (frame.reuse_shadow_maps and made is not None and made[0] == key
                and made[1]() is hair and made[2]() is head):
            frame.outputs["shadow_maps_reused"] = True
            return
        pf.drawn_from = None  # until this frame's passes are submitted
        alpha = hair.alpha(scene.material.opacity) if hair else []
        for i in range(n):
            q.write_buffer(pf.light_bufs[i], 0, records[i:i + 1].tobytes())
            if splat:  # layer 2i: the head's depth; z₀ and the planes from the splat
                self._encode_depth(encoder, pf, i, head, [], hair_layer=False)
                encoder = frame.mark(encoder, "shadow_depth")
                self._encode_splat(encoder, pf, i, groups, alpha,
                                   plan.constants["shadow_splat"])
                encoder = frame.mark(encoder, "shadow_splat")
                self._encode_resolve(encoder, pf, i, per_light, size,
                                     plan.constants["shadow_resolve"])
                encoder = frame.mark(encoder, "shadow_resolve")
                continue
            if deep:  # layer 2i: the head's depth; layer 2i + 1: z₀, the first hair depth
                self._encode_depth(encoder, pf, i, head, groups)
            if cut:  # layer i: what the opacity pass's depth test keeps
                self._encode_cut(encoder, pf, i, plan.constants["shadow_cut"])
            self._encode_opacity(encoder, pf, i, per_light, head if not deep else None,
                                 groups, alpha, consts, cut)
        drawn = (key, _weak(hair), _weak(head))
        frame.after_submit.append(lambda: setattr(pf, "drawn_from", drawn))

    def _encode_depth(self, encoder: Any, pf: _PerFrame, i: int, head: Any,
                      groups: list[list[Any]], hair_layer: bool = True) -> None:
        """Light ``i``'s depth layers: 2i the head, 2i + 1 the hair's first depth z₀ (not
        drawn here when ``hair_layer`` is false: the splat writes it)."""
        group = self._group(pf, f"depth {i}", self.depth_layout,
                            [{"binding": 0, "resource": {"buffer": pf.light_bufs[i]}}])
        layers = ((2 * i, False), (2 * i + 1, True)) if hair_layer else ((2 * i, False),)
        for layer, is_hair in layers:
            for g, draws in enumerate(groups if is_hair and groups else [[]]):
                att = {"view": pf.depth.create_view(dimension="2d", base_array_layer=layer,
                                                    array_layer_count=1),
                       "depth_load_op": "load" if g else "clear", "depth_store_op": "store"}
                if not g:
                    att["depth_clear_value"] = 1.0
                dpass = encoder.begin_render_pass(
                    label=f"ShadowMapPass depth light {i} ({'hair' if is_hair else 'head'})",
                    color_attachments=[], depth_stencil_attachment=att)
                dpass.set_bind_group(0, group)
                if not is_hair and head is not None:
                    dpass.set_pipeline(self.depth_pipeline(hair=False))
                    gpu.draw_indexed(dpass, [head.vertices], head.indices, head.index_count)
                if draws:
                    dpass.set_pipeline(self.depth_pipeline(hair=True))
                for d in draws:
                    gpu.draw_indexed(dpass, [d.vertices], d.indices, d.index_count,
                                     d.first_index)
                dpass.end()

    def _encode_cut(self, encoder: Any, pf: _PerFrame, i: int,
                    consts: Mapping[str, Any]) -> None:
        """Light ``i``'s depth cut into layer i of ``pf.cut`` (``entry_shadow_cut.wgsl``)."""
        cpass = encoder.begin_render_pass(
            label=f"ShadowMapPass cut light {i}", color_attachments=[],
            depth_stencil_attachment={
                "view": pf.cut.create_view(dimension="2d", base_array_layer=i,
                                           array_layer_count=1),
                "depth_load_op": "clear", "depth_clear_value": 1.0,
                "depth_store_op": "store"})
        cpass.set_pipeline(self.cut_pipeline(consts))
        cpass.set_bind_group(0, self._opacity_group(pf, i))
        gpu.draw(cpass, 3)
        cpass.end()

    def _opacity_group(self, pf: _PerFrame, i: int) -> Any:
        """Light ``i``'s record and the depth layers (z₀, the head), the opacity and cut
        passes' group 0."""
        return self._group(pf, f"opacity {i}", self.pass_layout, [
            {"binding": 0, "resource": {"buffer": pf.light_bufs[i]}},
            {"binding": 1, "resource": pf.depth.create_view(dimension="2d-array")}])

    def _encode_opacity(self, encoder: Any, pf: _PerFrame, i: int, per_light: int, head: Any,
                        groups: list[list[Any]], alpha: list[Any],
                        consts: Mapping[str, Any], cut: bool = False) -> None:
        """Light ``i``'s opacity planes: the head (None with deep maps, where the head is its
        depth layer), then the hair with its per-point alpha; ``cut``: depth-tested against
        layer i of ``pf.cut``."""
        group = self._opacity_group(pf, i)
        for g, draws in enumerate(groups or [[]]):
            load = {"load_op": "load"} if g else {"load_op": "clear",
                                                  "clear_value": (0.0, 0.0, 0.0, 0.0)}
            attachments = [{
                "view": pf.maps.create_view(dimension="2d", base_array_layer=i * per_light + j,
                                            array_layer_count=1),
                "store_op": "store", **load} for j in range(per_light)]
            depth = {"view": pf.cut.create_view(dimension="2d", base_array_layer=i,
                                                array_layer_count=1),
                     "depth_load_op": "load", "depth_store_op": "store"} if cut else None
            opass = encoder.begin_render_pass(label=f"ShadowMapPass opacity light {i}",
                                              color_attachments=attachments,
                                              depth_stencil_attachment=depth)
            opass.set_bind_group(0, group)
            if g == 0 and head is not None:
                opass.set_pipeline(self.opacity_pipeline(consts, hair=False, targets=per_light))
                gpu.draw_indexed(opass, [head.vertices], head.indices, head.index_count)
            if draws:
                opass.set_pipeline(self.opacity_pipeline(consts, hair=True, targets=per_light,
                                                         cut=cut))
            for d in draws:
                gpu.draw_indexed(opass, [d.vertices, alpha[d.chunk]], d.indices, d.index_count,
                                 d.first_index)
            opass.end()

    def _encode_splat(self, encoder: Any, pf: _PerFrame, i: int, groups: list[list[Any]],
                      alpha: list[Any], consts: Mapping[str, Any]) -> None:
        """Light ``i``'s hair by the compute splat (``entry_shadow_splat.wgsl``): the first
        depth into ``pf.front``, the samples into ``pf.slices`` (:meth:`_encode_resolve` then
        writes the maps). Each index buffer the draws use is walked whole (a chunk's, or its
        every-k-th-strand buffer), one invocation per index."""
        strips = {}
        for draws in groups:
            for d in draws:
                strips.setdefault(id(d.indices), (d.vertices, d.indices, alpha[d.chunk]))
        encoder.clear_buffer(pf.front)
        encoder.clear_buffer(pf.slices)
        dev = gpu.get_device()
        binds = [dev.create_bind_group(label=f"ShadowMapPass splat {i}",
                                       layout=self.splat_layout, entries=[
            {"binding": 0, "resource": {"buffer": pf.light_bufs[i]}},
            {"binding": 1, "resource": {"buffer": vb}},
            {"binding": 2, "resource": {"buffer": ib}},
            {"binding": 3, "resource": {"buffer": ab}},
            {"binding": 4, "resource": {"buffer": pf.front}},
            {"binding": 5, "resource": {"buffer": pf.slices}}]) for vb, ib, ab in strips.values()]
        counts = [ib.size // 4 for _, ib, _ in strips.values()]
        for entry in ("cs_shadow_splat_front", "cs_shadow_splat_slices"):
            cpass = encoder.begin_compute_pass(label=f"ShadowMapPass {entry} light {i}")
            cpass.set_pipeline(self.splat_pipeline(entry, consts))
            for bind, count in zip(binds, counts, strict=True):
                cpass.set_bind_group(0, bind)
                groups_needed = -(-count // SPLAT_WORKGROUP)
                rows = -(-groups_needed // SPLAT_ROW)
                gpu.dispatch(cpass, min(groups_needed, SPLAT_ROW), rows)
            cpass.end()

    def _encode_resolve(self, encoder: Any, pf: _PerFrame, i: int, per_light: int, size: int,
                        resolve_consts: Mapping[str, Any]) -> None:
        """Light ``i``'s splat into its maps (``entry_shadow_resolve.wgsl``): z₀ into depth
        layer 2i + 1, the planes into array layers i·per_light …"""
        fpass = encoder.begin_render_pass(
            label=f"ShadowMapPass front light {i}", color_attachments=[],
            depth_stencil_attachment={
                "view": pf.depth.create_view(dimension="2d", base_array_layer=2 * i + 1,
                                             array_layer_count=1),
                "depth_load_op": "clear", "depth_clear_value": 1.0, "depth_store_op": "store"})
        fpass.set_pipeline(self.front_pipeline(resolve_consts))
        fpass.set_bind_group(0, self._group(pf, "front", self.front_layout, [
            {"binding": 0, "resource": {"buffer": pf.front}}]))
        gpu.draw(fpass, 3)
        fpass.end()
        cpass = encoder.begin_compute_pass(label=f"ShadowMapPass resolve light {i}")
        cpass.set_pipeline(self.resolve_pipeline(resolve_consts))
        cpass.set_bind_group(0, self._group(pf, f"resolve {i}", self.resolve_layout, [
            {"binding": 0, "resource": {"buffer": pf.front}},
            {"binding": 1, "resource": {"buffer": pf.slices}},
            {"binding": 2, "resource": pf.maps.create_view(
                dimension="2d-array", base_array_layer=i * per_light,
                array_layer_count=per_light)}]))
        n = -(-size // RESOLVE_WORKGROUP)
        gpu.dispatch(cpass, n, n)
        cpass.end()

    @staticmethod
    def _group(pf: _PerFrame, name: str, layout: Any, entries: list[dict[str, Any]]) -> Any:
        group = pf.groups.get(name)
        if group is None:
            group = pf.groups[name] = gpu.get_device().create_bind_group(
                label=f"ShadowMapPass {name}", layout=layout, entries=entries)
        return group
