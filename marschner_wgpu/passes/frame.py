"""One frame's inputs and per-frame GPU objects, shared by the passes that record it.

Per-frame objects (the camera targets, the uniform buffers and bind groups written with
``queue.write_buffer``, each pass's own per-frame objects) live in a :class:`FrameResources`
taken from the renderer's pool for one render and given back after its readback: two frames
in flight at once never share one (``queue.write_buffer`` takes effect at the next submit,
so a shared uniform buffer would give one thread's frame the other's camera), and a
sequence of renders reuses the same objects instead of creating new ones.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

from marschner_wgpu import gpu
from marschner_wgpu.errors import DeviceError
from marschner_wgpu.gpu import layouts
from marschner_wgpu.gpu.structs import (
    FRAME_DTYPE,
    LIGHT_DTYPE,
    MARSCHNER_PARAMS_DTYPE,
    MAX_LIGHTS,
)

__all__ = ["ADDITIVE_BLEND", "DEPTH_FORMAT", "HDR_FORMAT", "LDR_FORMAT", "Frame",
           "FrameResources"]

#: HDR colour target format (linear radiance, clamps at 65504).
HDR_FORMAT = "rgba16float"
#: Camera depth target format.
DEPTH_FORMAT = "depth32float"
#: Output format (sRGB encoded in the tonemap pass).
LDR_FORMAT = "rgba8unorm"
#: Blend state that sums every fragment into the target (opacity planes, OIT accumulation).
ADDITIVE_BLEND = {"color": {"src_factor": "one", "dst_factor": "one", "operation": "add"},
                  "alpha": {"src_factor": "one", "dst_factor": "one", "operation": "add"}}


class FrameResources:
    """The per-frame GPU objects of one (width, height, msaa): camera targets, the MwFrame /
    MwLights / MwMarschnerParams uniforms with their bind group, and a slot per pass.

    The hair is drawn single-sampled whatever ``msaa`` (its anti-aliasing is its coverage,
    ``docs/coverage.md``): under MSAA ``hair_depth_view`` is a single-sample depth target that
    the ``head_depth`` pass fills with the head's depth; at 1× it is the camera depth."""

    def __init__(self, width: int, height: int, msaa: int) -> None:
        wgpu = gpu.import_wgpu()
        lim = gpu.limits()["max-texture-dimension-2d"]
        if width > lim or height > lim:
            raise DeviceError(f"image {width}×{height} exceeds the device's "
                              f"max-texture-dimension-2d = {lim}")
        dev = gpu.get_device()
        tu = wgpu.TextureUsage
        self.key = (width, height, msaa)
        self.resolved = dev.create_texture(
            label="Frame.hdr_resolved", size=(width, height, 1), format=HDR_FORMAT,
            usage=tu.RENDER_ATTACHMENT | tu.TEXTURE_BINDING | tu.COPY_SRC)
        color = self.resolved if msaa == 1 else dev.create_texture(
            label="Frame.hdr_msaa", size=(width, height, 1), format=HDR_FORMAT,
            sample_count=msaa, usage=tu.RENDER_ATTACHMENT)
        depth = dev.create_texture(label="Frame.depth", size=(width, height, 1),
                                   format=DEPTH_FORMAT, sample_count=msaa,
                                   usage=tu.RENDER_ATTACHMENT)
        self.ldr = dev.create_texture(label="Frame.ldr", size=(width, height, 1),
                                      format=LDR_FORMAT, usage=tu.RENDER_ATTACHMENT | tu.COPY_SRC)
        self.resolved_view = self.resolved.create_view()
        self.color_view = color.create_view()
        self.depth_view = depth.create_view()
        self.ldr_view = self.ldr.create_view()
        hair_depth = depth if msaa == 1 else dev.create_texture(
            label="Frame.hair_depth", size=(width, height, 1), format=DEPTH_FORMAT,
            usage=tu.RENDER_ATTACHMENT)
        self.hair_depth_view = self.depth_view if msaa == 1 else hair_depth.create_view()
        self._keep = (color, depth, hair_depth)
        u = wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST
        self.frame_buf = dev.create_buffer(label="Frame.MwFrame", size=FRAME_DTYPE.itemsize,
                                           usage=u)
        self.lights_buf = dev.create_buffer(label="Frame.MwLights",
                                            size=LIGHT_DTYPE.itemsize * MAX_LIGHTS, usage=u)
        self.material_buf = dev.create_buffer(label="Frame.MwMarschnerParams",
                                              size=MARSCHNER_PARAMS_DTYPE.itemsize, usage=u)
        self.frame_group = dev.create_bind_group(
            label="Frame.MwFrame + MwLights", layout=layouts.frame_layout(), entries=[
                {"binding": 0, "resource": {"buffer": self.frame_buf}},
                {"binding": 1, "resource": {"buffer": self.lights_buf}},
                {"binding": 2, "resource": {"buffer": self.material_buf}},
            ])
        self._slots: dict[type, Any] = {}

    def slot(self, owner: object, make: Callable[[], Any]) -> Any:
        """The per-frame objects of pass ``owner`` (made by ``make()`` on first use)."""
        key = type(owner)
        value = self._slots.get(key)
        if value is None:
            value = self._slots[key] = make()
        return value


@dataclasses.dataclass(eq=False)
class Frame:
    """What the passes of one frame read and write.

    Attributes
    ----------
    scene, plan
        The ``Scene`` and its ``EffectPlan``.
    resources : FrameResources
        This frame's targets and uniforms (see the module docstring).
    hair : HairGeometry or None
        The drawable hair's buffers (None: no hair points, or no hair pass in the plan).
    head : HeadGeometry or None
        The head mesh when the plan draws it.
    bounds : (lo, hi) or None
        Box of hair and head (light-space frames are fitted to it).
    luts, lut_group, lut_filterable
        The LUT textures (or a dummy), their bind group, and whether they are sampled with
        a filtering sampler.
    shadow_group
        Group 2 of the hair passes: the shadow maps (set by the shadow pass; a dummy group
        when the plan has none).
    outputs : dict
        What passes leave for the caller (``"shadow_maps"``: the planes, for tests).
    reuse_shadow_maps : bool
        The shadow pass may keep the planes these resources already hold when they were
        drawn from the same strands, head, lights and settings (``Renderer.reuse_shadow_maps``;
        the camera is not among them).
    after_submit : list of callables
        Run by the renderer once the frame's commands are submitted (a pass notes there
        what its targets hold, never for a frame that failed before its submit).
    split : callable or None
        Set by the renderer for a frame with per-pass timings (``render_hair(...,
        pass_timings=True)``): ``split(encoder, names)`` submits what ``encoder`` holds, waits
        for it, adds the time since the last split to ``names`` and returns a fresh encoder
        (:meth:`mark`).
    """

    scene: Any
    plan: Any
    resources: FrameResources
    hair: Any
    head: Any
    bounds: tuple[Any, Any] | None
    luts: Any
    lut_group: Any
    lut_filterable: bool
    shadow_group: Any
    outputs: dict[str, Any] = dataclasses.field(default_factory=dict)
    reuse_shadow_maps: bool = False
    after_submit: list[Any] = dataclasses.field(default_factory=list)
    split: Any = None
    _cleared: bool = False
    _hair_depth_written: bool = False

    @property
    def msaa(self) -> int:
        return int(self.plan.msaa)

    def color_attachment(self) -> dict[str, Any]:
        """The HDR colour attachment of a camera pass: cleared to the background by the first
        camera pass of the frame, loaded by later ones; resolved when multisampled."""
        res = self.resources
        bg = self.scene.render.background
        att: dict[str, Any] = {"view": res.color_view, "store_op": "store"}
        if self._cleared:
            att["load_op"] = "load"
        else:
            att["load_op"] = "clear"
            att["clear_value"] = (float(bg[0]), float(bg[1]), float(bg[2]), 1.0)
        if self.msaa > 1:
            att["resolve_target"] = res.resolved_view
        return att

    def depth_attachment(self) -> dict[str, Any]:
        """The camera depth attachment (cleared by the first camera pass, then loaded)."""
        att: dict[str, Any] = {"view": self.resources.depth_view, "depth_store_op": "store"}
        if self._cleared:
            att["depth_load_op"] = "load"
        else:
            att["depth_load_op"] = "clear"
            att["depth_clear_value"] = 1.0
        return att

    def camera_pass(self, encoder: Any, label: str) -> Any:
        """Begin a render pass on the camera targets (colour + depth)."""
        rpass = encoder.begin_render_pass(label=label,
                                          color_attachments=[self.color_attachment()],
                                          depth_stencil_attachment=self.depth_attachment())
        self._cleared = True
        return rpass

    def hair_depth_attachment(self, write: bool = False, keep: bool = True) -> dict[str, Any]:
        """The single-sample depth attachment of the hair passes (see
        :class:`FrameResources`): loaded once written (by the camera passes at 1×, by
        ``head_depth`` under MSAA), else cleared to 1. ``write``: the caller writes it (the
        head-depth pass); ``keep``: store it for a later pass."""
        res = self.resources
        written = self._cleared if res.hair_depth_view is res.depth_view else (
            self._hair_depth_written)
        att: dict[str, Any] = {"view": res.hair_depth_view,
                               "depth_store_op": "store" if keep else "discard"}
        if written:
            att["depth_load_op"] = "load"
        else:
            att["depth_load_op"] = "clear"
            att["depth_clear_value"] = 1.0
        if write:
            self._hair_depth_written = True
        return att

    def mark(self, encoder: Any, names: str) -> Any:
        """The end of plan pass(es) ``names`` (joined by '+') inside a pass object's
        ``encode``: the encoder to go on recording with. In a timed frame (:attr:`split`) what
        was recorded so far is submitted and timed as ``names`` (added up over the marks of
        the same names: the shadow pass marks its parts once per light); otherwise
        ``encoder`` itself. What follows a pass object's last mark is booked under the names
        it did not mark."""
        return encoder if self.split is None else self.split(encoder, names)

    def ensure_cleared(self, encoder: Any) -> None:
        """Clear the camera targets to the background if no camera pass has run yet (a frame
        with neither head nor hair still shows its background)."""
        if not self._cleared:
            self.camera_pass(encoder, "Frame.clear").end()
