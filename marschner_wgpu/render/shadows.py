"""Hair self-shadowing (opacity shadow maps, deep opacity maps) and strand transparency.

The plan (:func:`plan_shadows`, :func:`plan_transparency`, called by ``plan.build_plan``)
decides whether these run; the renderer calls :func:`encode_shadows` and
:func:`encode_oit` only for the passes the plan lists.

Shadows, per directional light
------------------------------
Each light gets an orthographic light-space frame fitted to the scene's bounds (hair and
head, :func:`light_frame`) and K cumulative opacity planes O_k (``wgsl/mw_shadow.wgsl`` has
the definitions), four per rgba16float array layer, accumulated with additive blending:

``"opacity"`` [KN01, GG2]: one pass (``shadow_opacity``); K = 16 planes evenly spaced over the
    whole light-space depth range of the bounds (Δ = 1/K of it).
``"deep"`` [YK08]: depth pre-passes (``shadow_depth``) keep the head's depth and z₀, the first
    hair depth, per texel; then the opacity pass puts K = 4 planes at z₀ + k·Δ,
    Δ = ``shadow_deep_depth``/K; hair past the last plane is not accumulated. The planes
    follow the lit surface of the hair, so a few layers resolve the first millimetres where
    self-shadowing changes fastest.

The hair shader attenuates each light's direct terms (specular and diffuse; not the ambient)
by T = exp(−κ·O(z − Δ)), the opacity in front of the receiver read one plane spacing toward
the light (so a strand never shadows itself). Every opaque strand fragment adds α = 1 to O,
so light through n strand fragments of opacity α has T = exp(−κ·n·α): κ =
``effects.shadow_kappa`` (default 0.5) is the optical thickness of one strand fragment, i.e.
one drawn 1-texel line. A drawn strand stands for many real hairs, so κ is a look parameter;
since a line covers one texel whatever the resolution, the number of fragments per texel,
and with it the darkening, grows as ``shadow_resolution`` shrinks. The head is drawn into
the opacity planes as MW_SHADOW_HEAD_OPACITY = 8192 strands per fragment: opaque
(T < 1e-35 for every allowed κ ≥ 0.01); in deep mode it is a depth map instead (a receiver
behind it is unlit), since planes relative to z₀ end at z₀ + ``shadow_deep_depth`` and the head's
opacity must reach every receiver behind it. The head mesh itself is not shadowed (it is a
Lambert backdrop).

Point lights are refused with a ``SceneError`` (a perspective or cube frame is not
implemented); the plan says so before any GPU work.

Artefacts, documented: the one-plane bias drops shadowing by hair less than Δ in front of a
receiver (Δ ≈ 1/16 of the light-space depth range for "opacity", ``shadow_deep_depth``/4 for
"deep"), and shadows fade in over the next Δ; in deep mode hair more than
``shadow_deep_depth`` behind z₀ casts no shadow (every receiver there sees the opacity of the
first ``shadow_deep_depth`` of hair: [YK08] instead adds it to the last layer, which makes
such receivers shadow themselves);
opacity planes are filtered by the sampler, deep planes by hand per texel (each with its own
z₀, as a sampler would mix planes starting at different depths); 1-texel lines alias at low
``shadow_resolution`` (speckle in deep mode, where few texels hold a strand).

Transparency
------------
A strand point's alpha is ``material.opacity·(1 − transparency)`` (HAIR per-point
transparency, clamped to [0, 1]: :func:`strand_alpha`). When some alpha is below 1 the plan
replaces the ``hair`` pass by ``hair_oit`` + ``oit_composite``: weighted blended
order-independent transparency [MB13] (``wgsl/hair_oit.wgsl``, ``wgsl/oit_composite.wgsl``;
the weight and its range are stated there). Chosen over sorting strands on the CPU because
hair strands are long and interleave in depth: a per-strand sort is wrong wherever two
strands cross, a per-segment sort needs a per-frame re-upload of all indices, while WBOIT is
one extra target and a fullscreen pass, independent of order and deterministic. Its
artefacts: for several overlapping strands of high alpha the result is a depth-weighted
average rather than the exact "over" order (a nearer strand does not fully hide one behind
it; the weight w(d) ∝ (1 − d)³ only favours it); colours of overlapping layers mix even where
one is nearly opaque. One layer (any alpha) composites exactly: C·α + background·(1 − α).
With MSAA, the accumulation targets are resolved (averaged) before the composite, which
gives correct coverage blending for a single layer and an approximation for several.
Transparent strands also cast proportionally lighter shadows (their α enters O).

References
----------
[KN01] Kim & Neumann, "Opacity Shadow Maps", EGWR 2001.
[GG2]  Nguyen & Donnelly, GPU Gems 2 ch. 23, "Hair Animation and Rendering in the Nalu Demo".
[YK08] Yuksel & Keyser, "Deep Opacity Maps", Computer Graphics Forum 27(2), 2008.
[MB13] McGuire & Bavoil, "Weighted Blended Order-Independent Transparency", JCGT 2(2), 2013.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

from marschner_wgpu.errors import SceneError

__all__ = [
    "DEFAULT_LAYERS",
    "HEAD_OPACITY",
    "SHADOW_CODES",
    "SHADOW_LIGHT_DTYPE",
    "LightFrame",
    "ShadowPlan",
    "encode_oit",
    "encode_shadows",
    "light_frame",
    "plan_shadows",
    "plan_transparency",
    "strand_alpha",
]

#: MW_SHADOWS values of the hair pass.
SHADOW_CODES = {"none": 0, "opacity": 1, "deep": 2}
#: Planes per light when ``effects.shadow_layers`` is absent: 16 as in Nalu [GG2]; 4 deep
#: layers, one RGBA target [YK08].
DEFAULT_LAYERS = {"opacity": 16, "deep": 4}
#: MW_SHADOW_HEAD_OPACITY of ``wgsl/mw_shadow.wgsl``: one head fragment counts as this many
#: opaque strands.
HEAD_OPACITY = 8192.0
#: Relative margin added around the bounds in light space.
FRAME_MARGIN = 0.01
_MAX_LIGHTS = 8  # MW_SHADOW_MAX_LIGHTS
OPACITY_FORMAT = "rgba16float"
DEPTH_FORMAT = "depth32float"
ACCUM_FORMAT = "rgba16float"
REVEAL_FORMAT = "r16float"

#: Host layout of ``struct MwShadowLight`` (``wgsl/mw_shadow.wgsl``).
SHADOW_LIGHT_DTYPE = np.dtype({
    "names": ["view_proj", "layer_depth", "kappa", "layer_base", "depth_layer"],
    "formats": [("<f4", (16,)), "<f4", "<f4", "<u4", "<u4"],
    "offsets": [0, 64, 68, 72, 76],
    "itemsize": 80,
})


# --------------------------------------------------------------------------------------------
# Plan


class ShadowPlan(NamedTuple):
    """What :func:`plan_shadows` decided."""

    mode: str
    reason: str
    layers: int
    passes: tuple[str, ...]
    hair_constants: dict[str, bool | int | float]
    pass_constants: dict[str, dict[str, bool | int | float]]


def plan_shadows(scene: Any, shading: str) -> ShadowPlan:
    """Decide ``effects.shadows`` for ``scene`` rendered with ``shading``.

    Raises
    ------
    SceneError
        Shadows are requested and a light is a point light (not supported).
    """
    fx = scene.effects
    mode = fx.shadows
    if mode == "none":
        return ShadowPlan("none", "effects.shadows = 'none'", 0, (), {}, {})
    for i, light in enumerate(scene.lights):
        if light.type != "directional":
            raise SceneError(
                f"effects.shadows = {mode!r} supports directional lights only: lights[{i}] is "
                "a point light (no perspective shadow frame is implemented); use a "
                "directional light or effects.shadows = 'none'")
    if not scene.lights:
        return ShadowPlan("none", f"effects.shadows = {mode!r} but the scene has no lights",
                          0, (), {}, {})
    if shading == "flat":
        return ShadowPlan("none", f"effects.shadows = {mode!r} but flat shading has no "
                          "lights", 0, (), {}, {})
    layers = fx.shadow_layers or DEFAULT_LAYERS[mode]
    n = len(scene.lights)
    what = ("opacity shadow maps [KN01, GG2]" if mode == "opacity" else
            f"deep opacity maps [YK08] over {fx.shadow_deep_depth:g} scene units")
    reason = (f"{what}: {layers} planes per light, {n} directional light(s), "
              f"{fx.shadow_resolution}² texels, κ = {fx.shadow_kappa:g}")
    passes = ("shadow_depth", "shadow_opacity") if mode == "deep" else ("shadow_opacity",)
    pass_constants: dict[str, dict[str, bool | int | float]] = {
        "shadow_opacity": {"MW_SHADOW_LAYERS": layers, "MW_SHADOW_DEEP": mode == "deep"}}
    if mode == "deep":
        pass_constants = {"shadow_depth": {}, **pass_constants}
    return ShadowPlan(mode, reason, layers, passes,
                      {"MW_SHADOWS": SHADOW_CODES[mode], "MW_SHADOW_LAYERS": layers},
                      pass_constants)


def plan_transparency(scene: Any, strand_alpha_min: float | None) -> tuple[bool, str]:
    """(enabled, reason): transparent hair when some strand point's alpha is below 1.

    ``strand_alpha_min`` is the smallest ``1 − transparency`` of the model's points (clamped
    to [0, 1]); None when the model was not read (then only ``material.opacity`` counts).
    """
    opacity = float(scene.material.opacity)
    file_min = 1.0 if strand_alpha_min is None else min(1.0, max(0.0,
                                                                 float(strand_alpha_min)))
    alpha_min = opacity * file_min
    if alpha_min < 1.0:
        src = []
        if opacity < 1.0:
            src.append(f"material.opacity = {opacity:g}")
        if file_min < 1.0:
            src.append(f"the hair's per-point transparency (smallest alpha {file_min:g})")
        return True, ("weighted blended OIT [MB13]: " + " and ".join(src))
    if strand_alpha_min is None:
        return False, ("material.opacity = 1 (per-point transparency not known: the hair "
                       "model was not given to the plan)")
    return False, "every strand is opaque (material.opacity = 1, no transparency)"


def strand_alpha(model: Any, opacity: float = 1.0) -> np.ndarray:
    """(N,) float32 alpha of each point: ``opacity·(1 − transparency)`` clamped to [0, 1]."""
    t = np.clip(np.asarray(model.point_transparency(), dtype=np.float32), 0.0, 1.0)
    return np.clip(np.float32(opacity) * (np.float32(1.0) - t), 0.0, 1.0).astype(np.float32)


def strand_alpha_min(model: Any) -> float | None:
    """Smallest ``1 − transparency`` of ``model``'s points (clamped), None without points."""
    if not model.n_points:
        return None
    return float(strand_alpha(model).min())


# --------------------------------------------------------------------------------------------
# Light frames


@dataclasses.dataclass(frozen=True)
class LightFrame:
    """Orthographic light-space frame of one directional light.

    ``view_proj`` (4×4 float64, row-major, column vectors) maps world points to x, y ∈
    [−1, 1] (texture u = (1 + x)/2, v = (1 − y)/2) and depth z ∈ [0, 1], growing away from
    the light; ``right``, ``up``, ``forward`` (= −L) are its unit axes; ``depth_range`` is
    the world length that z = 0 … 1 spans.
    """

    view_proj: np.ndarray
    right: np.ndarray
    up: np.ndarray
    forward: np.ndarray
    depth_range: float

    def wgsl_matrix(self) -> np.ndarray:
        """The 16 float32 of a column-major WGSL ``mat4x4f``."""
        return np.ascontiguousarray(self.view_proj.T.astype(np.float32)).reshape(16)

    def project(self, points: Any) -> np.ndarray:
        """(N, 3) light clip coordinates (x, y, z) of world points (float64)."""
        p = np.atleast_2d(np.asarray(points, dtype=np.float64))
        return p @ self.view_proj[:3, :3].T + self.view_proj[:3, 3]


def light_frame(to_light: Any, bounds_lo: Any, bounds_hi: Any) -> LightFrame:
    """The light-space frame of a directional light (unit vector ``to_light`` = L) that
    encloses the box ``bounds_lo``–``bounds_hi`` with a relative margin ``FRAME_MARGIN``."""
    L = np.asarray(to_light, dtype=np.float64)
    f = -L / np.linalg.norm(L)
    hint = np.array([0.0, 1.0, 0.0]) if abs(f[1]) < 0.9 else np.array([0.0, 0.0, 1.0])
    r = np.cross(f, hint)
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    lo, hi = (np.asarray(b, dtype=np.float64) for b in (bounds_lo, bounds_hi))
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])
    rows = []
    for axis in (r, u, f):
        a = corners @ axis
        a0, a1 = float(a.min()), float(a.max())
        pad = FRAME_MARGIN * (a1 - a0) + 1e-6 * max(1.0, abs(a0), abs(a1))
        rows.append((axis, a0 - pad, a1 + pad))
    m = np.zeros((4, 4))
    for i, (axis, a0, a1) in enumerate(rows[:2]):
        m[i, :3] = 2.0 * axis / (a1 - a0)
        m[i, 3] = -2.0 * a0 / (a1 - a0) - 1.0
    axis, a0, a1 = rows[2]
    m[2, :3] = axis / (a1 - a0)
    m[2, 3] = -a0 / (a1 - a0)
    m[3, 3] = 1.0
    return LightFrame(view_proj=m, right=r, up=u, forward=f, depth_range=a1 - a0)


def shadow_light_records(scene: Any, plan: Any, bounds: tuple[Any, Any]) -> np.ndarray:
    """``MwShadowLight`` records of the scene's lights (``SHADOW_LIGHT_DTYPE``, length 8)."""
    fx = scene.effects
    layers = int(plan.constants["shadow_opacity"]["MW_SHADOW_LAYERS"])
    per_light = (layers + 3) // 4
    out = np.zeros(_MAX_LIGHTS, dtype=SHADOW_LIGHT_DTYPE)
    for i, light in enumerate(scene.lights):
        frame = light_frame(light.to_light(), *bounds)
        if plan.shadows == "deep":
            spacing = fx.shadow_deep_depth / frame.depth_range / layers
        else:
            spacing = 1.0 / layers
        out[i]["view_proj"] = frame.wgsl_matrix()
        out[i]["layer_depth"] = spacing
        out[i]["kappa"] = fx.shadow_kappa
        out[i]["layer_base"] = i * per_light
        out[i]["depth_layer"] = 2 * i  # head depth; hair z₀ in 2i + 1
    return out


# --------------------------------------------------------------------------------------------
# GPU side


class _Resources:
    """Per-renderer GPU objects of the shadow and OIT passes (layouts, buffers, targets)."""

    def __init__(self, renderer: Any) -> None:
        import wgpu

        self.wgpu = wgpu
        self.device = renderer.device
        dev = self.device
        u = wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST
        self.light_bufs = [dev.create_buffer(label=f"MwShadowLight {i}",
                                             size=SHADOW_LIGHT_DTYPE.itemsize, usage=u)
                           for i in range(_MAX_LIGHTS)]
        self.shadows_buf = dev.create_buffer(label="MwShadows",
                                             size=SHADOW_LIGHT_DTYPE.itemsize * _MAX_LIGHTS,
                                             usage=u)
        vis = wgpu.ShaderStage.VERTEX | wgpu.ShaderStage.FRAGMENT
        self.hair_layout = dev.create_bind_group_layout(label="shadows (hair pass)", entries=[
            {"binding": 0, "visibility": vis, "buffer": {"type": "uniform"}},
            {"binding": 1, "visibility": vis,
             "texture": {"sample_type": "float", "view_dimension": "2d-array"}},
            {"binding": 2, "visibility": vis,
             "texture": {"sample_type": "depth", "view_dimension": "2d-array"}},
            {"binding": 3, "visibility": vis, "sampler": {"type": "filtering"}},
        ])
        self.pass_layout = dev.create_bind_group_layout(label="shadow_opacity", entries=[
            {"binding": 0, "visibility": vis, "buffer": {"type": "uniform"}},
            {"binding": 1, "visibility": wgpu.ShaderStage.FRAGMENT,
             "texture": {"sample_type": "depth", "view_dimension": "2d-array"}},
        ])
        self.depth_layout = dev.create_bind_group_layout(label="shadow_depth", entries=[
            {"binding": 0, "visibility": wgpu.ShaderStage.VERTEX, "buffer": {"type": "uniform"}},
        ])
        self.sampler = dev.create_sampler(
            label="shadow sampler (linear)", address_mode_u="clamp-to-edge",
            address_mode_v="clamp-to-edge", address_mode_w="clamp-to-edge",
            mag_filter="linear", min_filter="linear", mipmap_filter="nearest")
        self.maps: dict[tuple, Any] = {}
        self.alpha: dict[tuple, tuple[Any, list[Any]]] = {}
        self.oit_targets: dict[tuple, dict[str, Any]] = {}
        self.dummy_group_ = None

    def textures(self, size: int, layers: int, depth_layers: int) -> tuple[Any, Any]:
        key = (size, layers, depth_layers)
        hit = self.maps.get(key)
        if hit is None:
            tu = self.wgpu.TextureUsage
            maps = self.device.create_texture(
                label="shadow opacity planes", size=(size, size, layers), format=OPACITY_FORMAT,
                usage=tu.RENDER_ATTACHMENT | tu.TEXTURE_BINDING | tu.COPY_SRC)
            dsize = size if depth_layers else 1
            depth = self.device.create_texture(
                label="shadow first depth", size=(dsize, dsize, max(depth_layers, 1)),
                format=DEPTH_FORMAT, usage=tu.RENDER_ATTACHMENT | tu.TEXTURE_BINDING)
            hit = (maps, depth)
            self.maps = {key: hit}  # one configuration at a time
        return hit

    def hair_group(self, maps: Any, depth: Any) -> Any:
        return self.device.create_bind_group(label="shadows (hair pass)",
                                             layout=self.hair_layout, entries=[
            {"binding": 0, "resource": {"buffer": self.shadows_buf}},
            {"binding": 1, "resource": maps.create_view(dimension="2d-array")},
            {"binding": 2, "resource": depth.create_view(dimension="2d-array")},
            {"binding": 3, "resource": self.sampler},
        ])

    def dummy_group(self) -> Any:
        if self.dummy_group_ is None:
            tu = self.wgpu.TextureUsage
            maps = self.device.create_texture(label="shadow planes (unused)", size=(1, 1, 1),
                                              format=OPACITY_FORMAT, usage=tu.TEXTURE_BINDING)
            depth = self.device.create_texture(label="shadow depth (unused)", size=(1, 1, 1),
                                               format=DEPTH_FORMAT, usage=tu.TEXTURE_BINDING)
            self._dummy_textures = (maps, depth)
            self.dummy_group_ = self.hair_group(maps, depth)
        return self.dummy_group_

    def alpha_buffers(self, renderer: Any, model: Any, opacity: float) -> list[Any]:
        """One float32 alpha vertex buffer per hair chunk (same chunking as the renderer)."""
        from marschner_wgpu.render import _plan_chunks

        key = (id(model), float(opacity), renderer.chunk_bytes)
        hit = self.alpha.get(key)
        if hit is not None and hit[0] is model:
            return hit[1]
        alpha = strand_alpha(model, opacity)
        bufs = []
        for c in _plan_chunks(model.counts, renderer.chunk_bytes, renderer.max_total_bytes):
            data = np.ascontiguousarray(alpha[c.point_lo:c.point_hi])
            bufs.append(self.device.create_buffer_with_data(
                label=f"hair alpha [{c.strand_lo}:{c.strand_hi}]", data=data.tobytes(),
                usage=self.wgpu.BufferUsage.VERTEX))
        if len(self.alpha) > 4:
            self.alpha.clear()
        self.alpha[key] = (model, bufs)
        return bufs


def resources(renderer: Any) -> _Resources:
    """The shadow/OIT GPU objects of ``renderer`` (created on first use)."""
    res = getattr(renderer, "_shadow_resources", None)
    if res is None:
        res = _Resources(renderer)
        renderer._shadow_resources = res
    return res


def hair_bind_group_layout(renderer: Any) -> Any:
    """Layout of the hair pass's group 2 (``wgsl/hair_lines.wgsl``)."""
    return resources(renderer).hair_layout


def _hair_position_buffer() -> dict[str, Any]:
    from marschner_wgpu.render import VERTEX_STRIDE

    return {"array_stride": VERTEX_STRIDE, "step_mode": "vertex", "attributes": [
        {"format": "float32x3", "offset": 0, "shader_location": 0}]}


_HEAD_BUFFER = {"array_stride": 24, "step_mode": "vertex", "attributes": [
    {"format": "float32x3", "offset": 0, "shader_location": 0}]}
_ALPHA_BUFFER = {"array_stride": 4, "step_mode": "vertex", "attributes": [
    {"format": "float32", "offset": 0, "shader_location": 1}]}
_ADD = {"color": {"src_factor": "one", "dst_factor": "one", "operation": "add"},
        "alpha": {"src_factor": "one", "dst_factor": "one", "operation": "add"}}


def _opacity_pipeline(res: _Resources, constants: Mapping[str, Any], hair: bool,
                      targets: int) -> Any:
    from marschner_wgpu import gpu, wgsl

    src = wgsl.source("entry_shadow_opacity.wgsl")
    module = gpu.shader_module(src, "entry_shadow_opacity.wgsl")
    consts = {str(k): v for k, v in constants.items()}
    key = ("shadow_opacity", gpu.source_hash(src), tuple(sorted(consts.items())), hair,
           targets)

    def factory(device: Any) -> Any:
        layout = device.create_pipeline_layout(label="shadow_opacity",
                                               bind_group_layouts=[res.pass_layout])
        buffers = [_hair_position_buffer(), _ALPHA_BUFFER] if hair else [_HEAD_BUFFER]
        return device.create_render_pipeline(
            label=f"shadow_opacity ({'hair' if hair else 'head'})", layout=layout,
            vertex={"module": module, "entry_point": "vs_shadow_hair" if hair else
                    "vs_shadow_head", "constants": consts, "buffers": buffers},
            primitive={"topology": "line-strip", "strip_index_format": "uint32"} if hair else
            {"topology": "triangle-list", "cull_mode": "none"},
            fragment={"module": module, "entry_point": "fs_shadow_opacity", "constants": consts,
                      "targets": [{"format": OPACITY_FORMAT, "blend": _ADD}] * targets},
        )
    return gpu.render_pipeline(key, factory)


def _depth_pipeline(res: _Resources, hair: bool) -> Any:
    from marschner_wgpu import gpu, wgsl

    src = wgsl.source("entry_shadow_deep.wgsl")
    module = gpu.shader_module(src, "entry_shadow_deep.wgsl")
    key = ("shadow_depth", gpu.source_hash(src), hair)

    def factory(device: Any) -> Any:
        layout = device.create_pipeline_layout(label="shadow_depth",
                                               bind_group_layouts=[res.depth_layout])
        return device.create_render_pipeline(
            label=f"shadow_depth ({'hair' if hair else 'head'})", layout=layout,
            vertex={"module": module, "entry_point": "vs_shadow_depth",
                    "buffers": [_hair_position_buffer() if hair else _HEAD_BUFFER]},
            primitive={"topology": "line-strip", "strip_index_format": "uint32"} if hair else
            {"topology": "triangle-list", "cull_mode": "none"},
            depth_stencil={"format": DEPTH_FORMAT, "depth_write_enabled": True,
                           "depth_compare": "less"},
        )
    return gpu.render_pipeline(key, factory)


def encode_shadows(renderer: Any, encoder: Any, plan: Any, scene: Any, model: Any,
                   chunks: list[tuple[Any, Any, int]], head: Any,
                   bounds: tuple[Any, Any] | None) -> Any:
    """Record the light-space passes the plan lists and return the hair pass's group 2.

    ``chunks`` are the renderer's hair chunks (vertex buffer, index buffer, index count),
    ``head`` its head entry (vertex buffer, index buffer, index count, ...) or None,
    ``bounds`` the (lo, hi) box of hair and head. Without shadow passes, or with nothing to
    draw, a group of 1×1 dummies (never read: MW_SHADOWS = 0) is returned.
    """
    from marschner_wgpu import gpu

    res = resources(renderer)
    if "shadow_opacity" not in plan.passes or bounds is None:
        return res.dummy_group()
    fx = scene.effects
    deep = "shadow_depth" in plan.passes
    layers = int(plan.constants["shadow_opacity"]["MW_SHADOW_LAYERS"])
    per_light = (layers + 3) // 4
    n = len(scene.lights)
    size = fx.shadow_resolution
    lim = gpu.limits()
    if size > lim["max-texture-dimension-2d"] or n * per_light > lim[
            "max-texture-array-layers"]:
        from marschner_wgpu.errors import DeviceError

        raise DeviceError(f"shadow maps of {size}² × {n * per_light} layers exceed this "
                          "device's texture limits: lower effects.shadow_resolution")
    maps, depth = res.textures(size, n * per_light, 2 * n if deep else 0)
    records = shadow_light_records(scene, plan, bounds)
    q = renderer.device.queue
    q.write_buffer(res.shadows_buf, 0, records.tobytes())
    alpha = res.alpha_buffers(renderer, model, scene.material.opacity) if chunks else []
    for i in range(n):
        q.write_buffer(res.light_bufs[i], 0, records[i:i + 1].tobytes())
        if deep:  # layer 2i: the head's depth; layer 2i + 1: z₀, the first hair depth
            group = renderer.device.create_bind_group(
                label=f"shadow_depth light {i}", layout=res.depth_layout,
                entries=[{"binding": 0, "resource": {"buffer": res.light_bufs[i]}}])
            for layer, hair in ((2 * i, False), (2 * i + 1, True)):
                dpass = encoder.begin_render_pass(
                    label=f"shadow_depth light {i} ({'hair' if hair else 'head'})",
                    color_attachments=[], depth_stencil_attachment={
                        "view": depth.create_view(dimension="2d", base_array_layer=layer,
                                                  array_layer_count=1),
                        "depth_clear_value": 1.0, "depth_load_op": "clear",
                        "depth_store_op": "store"})
                dpass.set_bind_group(0, group)
                if not hair and head is not None:
                    dpass.set_pipeline(_depth_pipeline(res, hair=False))
                    gpu.draw_indexed(dpass, [head[0]], head[1], head[2])
                if hair and chunks:
                    dpass.set_pipeline(_depth_pipeline(res, hair=True))
                    for vb, ib, count in chunks:
                        gpu.draw_indexed(dpass, [vb], ib, count)
                dpass.end()
        group = renderer.device.create_bind_group(
            label=f"shadow_opacity light {i}", layout=res.pass_layout, entries=[
                {"binding": 0, "resource": {"buffer": res.light_bufs[i]}},
                {"binding": 1, "resource": depth.create_view(dimension="2d-array")}])
        attachments = [{
            "view": maps.create_view(dimension="2d", base_array_layer=i * per_light + j,
                                     array_layer_count=1),
            "load_op": "clear", "store_op": "store", "clear_value": (0.0, 0.0, 0.0, 0.0)}
            for j in range(per_light)]
        opass = encoder.begin_render_pass(label=f"shadow_opacity light {i}",
                                          color_attachments=attachments)
        opass.set_bind_group(0, group)
        consts = plan.constants["shadow_opacity"]
        if head is not None and not deep:  # deep: the head is its depth map
            opass.set_pipeline(_opacity_pipeline(res, consts, hair=False, targets=per_light))
            gpu.draw_indexed(opass, [head[0]], head[1], head[2])
        if chunks:
            opass.set_pipeline(_opacity_pipeline(res, consts, hair=True, targets=per_light))
            for (vb, ib, count), ab in zip(chunks, alpha, strict=True):
                gpu.draw_indexed(opass, [vb, ab], ib, count)
        opass.end()
    res.last_maps = (maps, depth)  # tests read the planes back
    return res.hair_group(maps, depth)


# --------------------------------------------------------------------------------------------
# Weighted blended OIT


def _oit_targets(res: _Resources, renderer: Any, width: int, height: int, msaa: int
                 ) -> dict[str, Any]:
    key = (width, height, msaa)
    t = res.oit_targets.get(key)
    if t is not None:
        return t
    from marschner_wgpu import gpu, wgsl

    tu = res.wgpu.TextureUsage
    dev = res.device
    out: dict[str, Any] = {}
    for name, fmt in (("accum", ACCUM_FORMAT), ("reveal", REVEAL_FORMAT)):
        resolved = dev.create_texture(label=f"oit {name}", size=(width, height, 1), format=fmt,
                                      usage=tu.RENDER_ATTACHMENT | tu.TEXTURE_BINDING)
        out[f"{name}_resolved"] = resolved
        if msaa > 1:
            ms = dev.create_texture(label=f"oit {name} msaa", size=(width, height, 1),
                                    format=fmt, sample_count=msaa, usage=tu.RENDER_ATTACHMENT)
            out[f"{name}_view"] = ms.create_view()
            out[f"{name}_ms"] = ms
            out[f"{name}_resolve_view"] = resolved.create_view()
        else:
            out[f"{name}_view"] = resolved.create_view()
    src = wgsl.source("entry_oit_composite.wgsl")
    module = gpu.shader_module(src, "entry_oit_composite.wgsl")

    def factory(device: Any) -> Any:
        from marschner_wgpu.render import HDR_FORMAT

        return device.create_render_pipeline(
            label="oit_composite", layout="auto",
            vertex={"module": module, "entry_point": "vs_oit_fullscreen", "buffers": []},
            primitive={"topology": "triangle-list"},
            fragment={"module": module, "entry_point": "fs_oit_composite", "targets": [{
                "format": HDR_FORMAT, "blend": {
                    "color": {"src_factor": "one", "dst_factor": "src-alpha",
                              "operation": "add"},
                    "alpha": {"src_factor": "zero", "dst_factor": "one",
                              "operation": "add"}}}]},
        )
    pipe = gpu.render_pipeline(("oit_composite", gpu.source_hash(src)), factory)
    out["composite_pipeline"] = pipe
    out["composite_group"] = dev.create_bind_group(
        label="oit_composite", layout=pipe.get_bind_group_layout(0), entries=[
            {"binding": 0, "resource": out["accum_resolved"].create_view()},
            {"binding": 1, "resource": out["reveal_resolved"].create_view()}])
    res.oit_targets = {key: out}
    return out


def _oit_hair_pipeline(renderer: Any, constants: Mapping[str, Any], msaa: int,
                       lut_filterable: bool) -> Any:
    from marschner_wgpu import gpu, wgsl
    from marschner_wgpu.render import DEPTH_FORMAT as CAMERA_DEPTH
    from marschner_wgpu.render import VERTEX_STRIDE

    res = resources(renderer)
    src = wgsl.source("entry_hair_oit.wgsl")
    module = gpu.shader_module(src, "entry_hair_oit.wgsl")
    consts = {str(k): v for k, v in constants.items()}
    key = ("hair_oit", gpu.source_hash(src), tuple(sorted(consts.items())), msaa,
           lut_filterable, VERTEX_STRIDE)

    def factory(device: Any) -> Any:
        layout = device.create_pipeline_layout(label="hair_oit", bind_group_layouts=[
            renderer._frame_layout(), renderer._lut_layout(lut_filterable), res.hair_layout])
        attrs = [{"format": "float32x3", "offset": 12 * k, "shader_location": k}
                 for k in range(VERTEX_STRIDE // 12)]
        return device.create_render_pipeline(
            label="hair_oit", layout=layout,
            vertex={"module": module, "entry_point": "vs_hair_oit", "constants": consts,
                    "buffers": [
                        {"array_stride": VERTEX_STRIDE, "step_mode": "vertex",
                         "attributes": attrs},
                        {"array_stride": 4, "step_mode": "vertex", "attributes": [
                            {"format": "float32", "offset": 0, "shader_location": 7}]}]},
            primitive={"topology": "line-strip", "strip_index_format": "uint32"},
            depth_stencil={"format": CAMERA_DEPTH, "depth_write_enabled": False,
                           "depth_compare": "less"},
            multisample={"count": msaa},
            fragment={"module": module, "entry_point": "fs_hair_oit", "constants": consts,
                      "targets": [
                          {"format": ACCUM_FORMAT, "blend": _ADD},
                          {"format": REVEAL_FORMAT, "blend": {
                              "color": {"src_factor": "zero",
                                        "dst_factor": "one-minus-src", "operation": "add"},
                              "alpha": {"src_factor": "zero",
                                        "dst_factor": "one-minus-src",
                                        "operation": "add"}}}]},
        )
    return gpu.render_pipeline(key, factory)


def encode_oit(renderer: Any, encoder: Any, plan: Any, scene: Any, model: Any,
               targets: Mapping[str, Any], chunks: list[tuple[Any, Any, int]],
               bind_groups: tuple[Any, Any, Any], lut_filterable: bool) -> None:
    """Record the ``hair_oit`` and ``oit_composite`` passes: transparent hair over the
    resolved opaque image in ``targets["resolved"]`` (the camera depth must have been
    stored by the opaque pass). ``bind_groups`` are the hair pass's groups 0, 1 and 2."""
    from marschner_wgpu import gpu

    res = resources(renderer)
    r = scene.render
    msaa = plan.msaa
    t = _oit_targets(res, renderer, r.width, r.height, msaa)
    atts = []
    for name, clear in (("accum", (0.0, 0.0, 0.0, 0.0)), ("reveal", (1.0, 1.0, 1.0, 1.0))):
        att = {"view": t[f"{name}_view"], "load_op": "clear", "store_op": "store",
               "clear_value": clear}
        if msaa > 1:
            att["resolve_target"] = t[f"{name}_resolve_view"]
            att["store_op"] = "discard"
        atts.append(att)
    hpass = encoder.begin_render_pass(
        label="hair_oit", color_attachments=atts,
        depth_stencil_attachment={"view": targets["depth_view"], "depth_load_op": "load",
                                  "depth_store_op": "discard"})
    if chunks:
        hpass.set_pipeline(_oit_hair_pipeline(renderer, plan.constants["hair_oit"], msaa,
                                              lut_filterable))
        for g, group in enumerate(bind_groups):
            hpass.set_bind_group(g, group)
        alpha = res.alpha_buffers(renderer, model, scene.material.opacity)
        for (vb, ib, count), ab in zip(chunks, alpha, strict=True):
            gpu.draw_indexed(hpass, [vb, ab], ib, count)
    hpass.end()
    cpass = encoder.begin_render_pass(label="oit_composite", color_attachments=[{
        "view": targets["resolved_view"], "load_op": "load", "store_op": "store"}])
    cpass.set_pipeline(t["composite_pipeline"])
    cpass.set_bind_group(0, t["composite_group"])
    gpu.draw(cpass, 3)
    cpass.end()
