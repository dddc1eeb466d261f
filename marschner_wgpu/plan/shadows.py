"""Decisions on self-shadowing and strand transparency, and the light-space frames.

:func:`plan_shadows` and :func:`plan_transparency` are called by
:func:`marschner_wgpu.plan.build_plan`; the GPU side is
:mod:`marschner_wgpu.passes.shadow_maps` and :mod:`marschner_wgpu.passes.oit`. The method,
its parameters and its documented artefacts: ``docs/shadows.md``.

References
----------
[KN01] Kim & Neumann, "Opacity Shadow Maps", EGWR 2001.
[GG2]  Nguyen & Donnelly, GPU Gems 2 ch. 23, "Hair Animation and Rendering in the Nalu Demo".
[YK08] Yuksel & Keyser, "Deep Opacity Maps", Computer Graphics Forum 27(2), 2008.
[MB13] McGuire & Bavoil, "Weighted Blended Order-Independent Transparency", JCGT 2(2), 2013.
[Z08]  Zinke et al., "Dual Scattering Approximation for Fast Multiple Scattering in Hair",
       SIGGRAPH 2008.
"""

from __future__ import annotations

import dataclasses
from typing import Any, NamedTuple

import numpy as np

from marschner_wgpu.errors import SceneError
from marschner_wgpu.model.coverage import COVERAGE_DIR_MIN, line_coverage

__all__ = [
    "RECEIVER_OFFSET",
    "CUT_HEAD_PLANES",
    "CUT_SLACK",
    "AUTO_MODE",
    "COVERAGE_DIR_MIN",
    "DEFAULT_LAYERS",
    "FRAME_MARGIN",
    "HEAD_OPACITY",
    "VISIBLE_MIN",
    "SHADOW_CODES",
    "LightFrame",
    "ShadowPlan",
    "light_frame",
    "line_coverage",
    "head_constants",
    "plan_shadows",
    "strand_coverage",
    "cut_depth",
    "GROWTH_MIN",
    "first_spacing",
    "plane_coord",
    "plane_depth",
    "SLICE_BINDING_LIMIT",
    "SLICE_SAMPLE_MAX",
    "FRONT_Z_MAX",
    "front_bits",
    "front_depth",
    "SLICE_SCALE",
    "plan_raster",
    "shadow_slice",
    "slice_bytes",
    "slice_units",
    "plan_transparency",
    "strand_alpha",
    "strand_alpha_min",
]

#: MW_SHADOWS values of the hair pass.
SHADOW_CODES = {"none": 0, "opacity": 1, "deep": 2}
#: Planes per light when ``effects.shadow_layers`` is absent: 16 as in Nalu [GG2]; 16 deep
#: layers too (not [YK08]'s 4), chosen by measurement: on the default head the one-plane bias
#: Δ = shadow_deep_depth/K hides the hair nearest each receiver, and the mean transmittance at
#: hair points over a ray-cast count of strands was +31 % (K = 4), +21 % (8), +14 % (16)
#: too bright at r = 3.5e-4 (docs/shadows.md), for +24 % frame time from 4 to 16 on lavapipe.
DEFAULT_LAYERS = {"opacity": 16, "deep": 16}
#: MW_SHADOW_HEAD_OPACITY of ``wgsl/mw_shadow.wgsl``: one head fragment counts as this many
#: strand crossings, and the largest n a receiver is given.
HEAD_OPACITY = 8192.0
#: MW_SHADOW_VISIBLE_MIN of ``wgsl/mw_shadow.wgsl``: deep maps, the smallest visible fraction
#: of the 2×2 footprint below which a receiver is behind the head.
VISIBLE_MIN = 1.0e-6
#: MW_SHADOW_RECEIVER_OFFSET of ``wgsl/mw_shadow.wgsl``: the receiver reads the opacity
#: O(x − ρ), ρ of its local plane spacing toward the light (``docs/shadows.md``, "Plane
#: placement").
RECEIVER_OFFSET = 0.5
#: MW_SHADOW_GROWTH_MIN of ``wgsl/mw_shadow.wgsl``: a plane-spacing growth g with g − 1
#: below it is even spacing (:func:`plane_coord`, :func:`plane_depth`).
GROWTH_MIN = 1.0e-3
#: MW_SHADOW_CUT_HEAD_PLANES of ``wgsl/mw_shadow.wgsl``: the deep maps' depth cut keeps this
#: many plane coordinates of hair behind the head (a receiver reads at most 2 − ρ of them).
CUT_HEAD_PLANES = 2.0
#: MW_SHADOW_CUT_SLACK of ``wgsl/mw_shadow.wgsl``: added to the cut (light clip z) for the
#: rounding of z₀ + K·Δ.
CUT_SLACK = 1.0e-6
#: MW_SHADOW_SLICE_SCALE of ``wgsl/mw_shadow.wgsl``: slice units per strand crossing of the
#: light-space splat (``effects.shadow_raster = "compute"``).
SLICE_SCALE = 4096.0
#: MW_SHADOW_SLICE_SAMPLE_MAX: the most one sample adds (α ≤ 1, c ≤ 1, k ≤ 8).
SLICE_SAMPLE_MAX = 8.0
#: MW_SHADOW_FRONT_Z_MAX: the largest light depth of the splat's first-depth word
#: (:func:`front_bits`), below 1 so that a sample's word is never 0 (the resolve's "no
#: sample"); the light frame's FRAME_MARGIN keeps every hair point below it.
FRONT_Z_MAX = 0.999999
#: WebGPU's default ``maxStorageBufferBindingSize`` (128 MiB), which every device offers: one
#: light's slices (:func:`slice_bytes`) must fit it for the splat.
SLICE_BINDING_LIMIT = 128 * 2**20
#: The mode ``effects.shadows = "auto"`` picks when it applies (:func:`plan_shadows`).
AUTO_MODE = "deep"
#: Shadings ``"auto"`` shadows (the calibrated n is Marschner's: dual scattering needs it).
AUTO_SHADINGS = ("lut", "analytic")
#: Relative margin added around the bounds in light space.
FRAME_MARGIN = 0.01


class ShadowPlan(NamedTuple):
    """What :func:`plan_shadows` decided."""

    mode: str
    reason: str
    layers: int
    passes: tuple[str, ...]
    hair_constants: dict[str, bool | int | float]
    pass_constants: dict[str, dict[str, bool | int | float]]


def plane_coord(dz: Any, layer_depth: float, growth: float = 1.0) -> np.ndarray:
    """Float64 twin of ``mw_shadow_plane_coord``: the plane coordinate x of ``dz`` = z − z₀,
    log(1 + dz·(g − 1)/Δ)/log g (x = k on plane k), dz/Δ where the planes are even (g − 1 <
    GROWTH_MIN) or dz ≤ 0."""
    dz = np.asarray(dz, dtype=np.float64)
    x = dz / max(float(layer_depth), 1e-12)
    gm = max(float(growth) - 1.0, GROWTH_MIN)
    grown = np.log1p(np.maximum(x, 0.0) * gm) / np.log1p(gm)
    return np.where((float(growth) - 1.0 < GROWTH_MIN) | (dz <= 0.0), x, grown)


def plane_depth(x: Any, layer_depth: float, growth: float = 1.0) -> np.ndarray:
    """Float64 twin of ``mw_shadow_plane_depth``: the depth behind z₀ of plane coordinate x,
    Δ·(g^x − 1)/(g − 1) (x·Δ when even)."""
    x = np.asarray(x, dtype=np.float64)
    gm = max(float(growth) - 1.0, GROWTH_MIN)
    if float(growth) - 1.0 < GROWTH_MIN:
        return x * float(layer_depth)
    return float(layer_depth) * np.expm1(x * np.log1p(gm)) / gm


def first_spacing(span: float, growth: float, layers: int) -> float:
    """Δ, the first plane spacing of K = ``layers`` planes spanning ``span`` whose spacing
    grows by ``growth`` from one to the next: span·(g − 1)/(g^K − 1) (span/K when even), so
    that :func:`plane_depth` (K) = span."""
    g, k = float(growth), int(layers)
    if g - 1.0 < GROWTH_MIN:
        return float(span) / k
    return float(span) * (g - 1.0) / (g ** k - 1.0)


def cut_depth(z0: Any, z_head: Any, layer_depth: float, layers: int,
              growth: float = 1.0) -> np.ndarray:
    """Float64 twin of ``mw_shadow_cut_depth``: the deep maps' depth cut of a texel, z₀ +
    the depth of plane coordinate min(K, x(z_head − z₀) + CUT_HEAD_PLANES), + CUT_SLACK,
    clamped to [0, 1]. The opacity pass keeps the hair fragments at or in front of it; those
    behind add to no plane (past plane K) or to planes no receiver reads (a receiver is read
    only where z − Δ < z_head, and reads planes up to 1 − ρ plane coordinates behind
    itself; a spacing is ≥ Δ)."""
    d = max(float(layer_depth), 0.0)
    z0 = np.asarray(z0, dtype=np.float64)
    x_head = plane_coord(np.asarray(z_head, dtype=np.float64) - z0, d, growth)
    planes = np.minimum(float(layers), x_head + CUT_HEAD_PLANES)
    return np.clip(z0 + plane_depth(planes, d, growth) + CUT_SLACK, 0.0, 1.0)


def shadow_slice(x: Any, layers: int) -> np.ndarray:
    """Float64 twin of ``mw_shadow_slice``: the slice a sample at plane coordinate ``x``
    (:func:`plane_coord` of z − z₀) adds to, #{k = 1..K : x ≥ k} (K: none), so that slices
    0 … k − 1 sum to O_k."""
    k = np.arange(1, int(layers) + 1, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    return np.count_nonzero(x[..., None] >= k, axis=-1)


def slice_units(x: Any) -> np.ndarray:
    """Float64 twin of ``mw_shadow_slice_units``: ⌊clamp(x, 0, SLICE_SAMPLE_MAX)·SLICE_SCALE
    + ½⌋, a sample's α·c·k in slice units."""
    return np.floor(np.clip(np.asarray(x, dtype=np.float64), 0.0, SLICE_SAMPLE_MAX)
                    * SLICE_SCALE + 0.5).astype(np.int64)


def front_bits(z: Any) -> np.ndarray:
    """Float64 twin of ``mw_shadow_front_bits``: the u32 bits of the f32 1 − clamp(z, 0,
    FRONT_Z_MAX) (never 0; larger for a nearer sample)."""
    zc = np.clip(np.asarray(z, dtype=np.float32), np.float32(0.0), np.float32(FRONT_Z_MAX))
    return (np.float32(1.0) - zc).astype(np.float32).view(np.uint32)


def front_depth(bits: Any) -> np.ndarray:
    """Float64 twin of ``mw_shadow_front_depth``: 1 − the f32 of the u32 ``bits`` (1 for 0,
    a texel without a sample)."""
    return 1.0 - np.asarray(bits, dtype=np.uint32).view(np.float32).astype(np.float64)


def slice_bytes(resolution: int, layers: int, height: int | None = None) -> int:
    """Bytes of a splat's slices: resolution² texels (a light's square map; resolution ×
    ``height`` for another target, the eye's) × K u32."""
    rows = int(resolution) if height is None else int(height)
    return int(resolution) * rows * int(layers) * 4


def plan_raster(fx: Any, layers: int) -> tuple[bool, str]:
    """(compute, reason): how the deep maps' light-space passes draw the hair
    (``effects.shadow_raster``).

    Compute (``shadow_splat`` + ``shadow_resolve``): a compute shader walks each segment's
    texels, one sample per major-axis column, keeps the first hair depth with an atomic max
    and adds each sample's α·c·k to one u32 slice with an atomic add; the resolve writes z₀
    and the cumulative planes. Lines (``shadow_depth`` + ``shadow_cut`` + ``shadow_opacity``):
    rasterised line strips, blended into every plane. "auto" is compute where one light's
    slices fit :data:`SLICE_BINDING_LIMIT`.

    Raises
    ------
    SceneError
        ``"compute"`` is asked for and the slices exceed the limit.
    """
    want = fx.shadow_raster
    need = slice_bytes(fx.shadow_resolution, layers)
    size = (f"{fx.shadow_resolution}² × {layers} slices × 4 bytes = {need / 2**20:.0f} MiB "
            "per light")
    if want == "lines":
        return False, "effects.shadow_raster = 'lines': rasterised line strips"
    if need > SLICE_BINDING_LIMIT:
        if want == "compute":
            raise SceneError(
                f"effects.shadow_raster = 'compute' needs {size}, more than the "
                f"{SLICE_BINDING_LIMIT // 2**20} MiB storage binding every WebGPU device "
                "offers: lower effects.shadow_resolution or shadow_layers, or use 'auto' or "
                "'lines'")
        return False, (f"effects.shadow_raster = 'auto': rasterised line strips, as the "
                       f"splat's slices ({size}) exceed WebGPU's default "
                       f"{SLICE_BINDING_LIMIT // 2**20} MiB storage binding")
    how = "'compute'" if want == "compute" else "'auto'"
    return True, (f"effects.shadow_raster = {how}: a compute splat walks each segment's "
                  "texels (one sample per major-axis column), keeps z₀ with an atomic max and "
                  f"adds α·c·k to one u32 slice per sample ({size}, 1/{SLICE_SCALE:g} strand "
                  "units); shadow_resolve writes z₀ and the planes (lavapipe runs compute on "
                  "every core, its line rasteriser shades and bins on one)")


def strand_coverage(view_proj: Any, radius: float, texel_size: float, tangent: Any,
                    line_rule: int = 0) -> np.ndarray:
    """Float64 twin of ``mw_shadow_strand_coverage`` (``wgsl/mw_shadow.wgsl``): the coverage c
    of one shadow-map line fragment of a strand of ``radius`` with world ``tangent`` (…, 3) in
    the light frame ``view_proj`` (4×4, row-major) of texel size ``texel_size``:
    :func:`line_coverage` of 2r/s along the unit texel-space direction of the tangent, or
    along (1, 0) when ``line_rule`` is 1 (rectangular lines); d = 0 for a tangent along the
    light (no projected direction)."""
    t = np.asarray(tangent, dtype=np.float64)
    xy = t @ np.asarray(view_proj, dtype=np.float64)[:2, :3].T
    length = np.linalg.norm(xy, axis=-1, keepdims=True)
    unit = np.broadcast_to([1.0, 0.0], xy.shape) if line_rule == 1 else xy / np.where(
        length > 0.0, length, 1.0)
    d = np.where(length > 0.0, unit, 0.0)
    return line_coverage(2.0 * max(float(radius), 0.0) / texel_size, d)


def plan_shadows(scene: Any, shading: str) -> ShadowPlan:
    """Decide ``effects.shadows`` for ``scene`` rendered with ``shading``.

    ``"auto"`` (the default) is deep opacity maps (:data:`AUTO_MODE`) when every light is
    directional and the shading is Marschner's (``lut``, ``analytic``), else ``"none"`` with
    the reason.

    Raises
    ------
    SceneError
        Shadows are requested explicitly and a light is a point light (not supported).
    """
    fx = scene.effects
    mode = fx.shadows
    if mode == "none":
        return ShadowPlan("none", "effects.shadows = 'none'", 0, (), {}, {})
    auto = mode == "auto"
    for i, light in enumerate(scene.lights):
        if light.type != "directional":
            if auto:
                return ShadowPlan("none", f"effects.shadows = 'auto': lights[{i}] is a point "
                                  "light, which has no shadow frame (directional lights only)",
                                  0, (), {}, {})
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
    if auto and shading not in AUTO_SHADINGS:
        return ShadowPlan("none", f"effects.shadows = 'auto': shading {shading!r} is not "
                          "Marschner's (set effects.shadows = 'deep' or 'opacity' to shadow "
                          "it)", 0, (), {}, {})
    if auto:
        mode = AUTO_MODE
    layers = fx.shadow_layers or DEFAULT_LAYERS[mode]
    n = len(scene.lights)
    growth = ("" if fx.shadow_deep_growth == 1.0 else
              f", each plane spacing {fx.shadow_deep_growth:g}× the one before "
              "(effects.shadow_deep_growth)")
    what = ("opacity shadow maps [KN01, GG2]" if mode == "opacity" else
            f"deep opacity maps [YK08] over {fx.shadow_deep_depth:g} scene units{growth}")
    how = ("effects.shadows = 'auto': every light is directional and the shading is "
           f"Marschner's ({shading}); " if auto else "")
    kappa = ("" if fx.shadow_kappa == 1.0 else
             f", n scaled by effects.shadow_kappa = {fx.shadow_kappa:g}")
    k = fx.shadow_strand_step
    step = ("" if k == 1 else
            f"; every {k}{'nd' if k == 2 else 'th'} strand drawn, each counting {k}× "
            f"(effects.shadow_strand_step: {k}× fewer light-space segments and samples)")
    reason = (f"{how}{what}: {layers} planes per light, {n} directional light(s), "
              f"{fx.shadow_resolution}² texels, T = exp(−n) with n the strands crossed "
              f"(strand radius over texel size){kappa}{step}")
    splat = False
    if mode == "deep":
        splat, why = plan_raster(fx, layers)
        if not splat:
            why += ("; a depth cut per texel (shadow_cut: the last plane, or "
                    f"{CUT_HEAD_PLANES:g} spacings behind the head) lets the depth test skip "
                    "the hair that adds to no plane a receiver reads")
        reason += "; " + why
    pass_constants: dict[str, dict[str, bool | int | float]] = {}
    if splat:  # shadow_depth draws the head's depth layer alone
        passes: tuple[str, ...] = ("shadow_depth", "shadow_splat", "shadow_resolve")
        size = {"MW_SHADOW_LAYERS": layers, "MW_SHADOW_SIZE": fx.shadow_resolution}
        pass_constants = {"shadow_depth": {}, "shadow_splat": size, "shadow_resolve": size}
    elif mode == "deep":
        passes = ("shadow_depth", "shadow_cut", "shadow_opacity")
        pass_constants = {"shadow_depth": {}, "shadow_cut": {"MW_SHADOW_LAYERS": layers},
                          "shadow_opacity": {"MW_SHADOW_LAYERS": layers, "MW_SHADOW_DEEP": True}}
    else:
        passes = ("shadow_opacity",)
        pass_constants = {"shadow_opacity": {"MW_SHADOW_LAYERS": layers,
                                             "MW_SHADOW_DEEP": False}}
    return ShadowPlan(mode, reason, layers, passes,
                      {"MW_SHADOWS": SHADOW_CODES[mode], "MW_SHADOW_LAYERS": layers},
                      pass_constants)


def head_constants(shadow: ShadowPlan, forward: bool) -> dict[str, bool | int | float]:
    """Override constants of the head pass (``entry_head_mesh.wgsl``): it reads the same
    shadow maps as the hair (``MW_SHADOWS``, ``MW_SHADOW_LAYERS``) and, when ``forward`` (the
    plan has dual scattering: ``lut_dual`` holds the forward albedo a_f), lets the light the
    hair scatters forward reach it (``MW_HEAD_FORWARD``: T = e^(−n(1 − ā_f)), not e^(−n))."""
    return {"MW_SHADOWS": SHADOW_CODES[shadow.mode],
            "MW_SHADOW_LAYERS": shadow.layers or DEFAULT_LAYERS["deep"],
            "MW_HEAD_FORWARD": bool(forward and shadow.mode != "none")}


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


@dataclasses.dataclass(frozen=True)
class LightFrame:
    """Orthographic light-space frame of one directional light.

    ``view_proj`` (4×4 float64, row-major, column vectors) maps world points to x, y ∈
    [−1, 1] (texture u = (1 + x)/2, v = (1 − y)/2) and depth z ∈ [0, 1], growing away from
    the light; ``right``, ``up``, ``forward`` (= −L) are its unit axes; ``depth_range`` is
    the world length that z = 0 … 1 spans, ``extent`` the world length that x = −1 … 1 spans
    (the same along y: square texels, of world size ``extent / resolution``).
    """

    view_proj: np.ndarray
    right: np.ndarray
    up: np.ndarray
    forward: np.ndarray
    depth_range: float
    extent: float

    def texel_size(self, resolution: int) -> float:
        """World size s of one texel of a ``resolution``² map of this frame."""
        return self.extent / resolution

    def wgsl_matrix(self) -> np.ndarray:
        """The 16 float32 of a column-major WGSL ``mat4x4f``."""
        return np.ascontiguousarray(self.view_proj.T.astype(np.float32)).reshape(16)

    def project(self, points: Any) -> np.ndarray:
        """(N, 3) light clip coordinates (x, y, z) of world points (float64)."""
        p = np.atleast_2d(np.asarray(points, dtype=np.float64))
        return p @ self.view_proj[:3, :3].T + self.view_proj[:3, 3]


def light_frame(to_light: Any, bounds_lo: Any, bounds_hi: Any) -> LightFrame:
    """The light-space frame of a directional light (unit vector ``to_light`` = L) that
    encloses the box ``bounds_lo``–``bounds_hi`` with a relative margin ``FRAME_MARGIN``; its
    u and v extents are equal (the larger of the two), so texels are square and a strand's
    width in texels is 2r/s whatever its direction."""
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
    # square texels: u and v span the larger of the two extents, centred
    half = 0.5 * max(rows[0][2] - rows[0][1], rows[1][2] - rows[1][1])
    for i in (0, 1):
        axis, a0, a1 = rows[i]
        mid = 0.5 * (a0 + a1)
        rows[i] = (axis, mid - half, mid + half)
    m = np.zeros((4, 4))
    for i, (axis, a0, a1) in enumerate(rows[:2]):
        m[i, :3] = 2.0 * axis / (a1 - a0)
        m[i, 3] = -2.0 * a0 / (a1 - a0) - 1.0
    axis, a0, a1 = rows[2]
    m[2, :3] = axis / (a1 - a0)
    m[2, 3] = -a0 / (a1 - a0)
    m[3, 3] = 1.0
    return LightFrame(view_proj=m, right=r, up=u, forward=f, depth_range=a1 - a0,
                      extent=2.0 * half)
