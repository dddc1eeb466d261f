"""The renderer: reads the effect plan and runs the plan's passes, offscreen, into NumPy.

A render is: scene → :func:`marschner_wgpu.plan.drawn.plan_drawn` (which alone decides lobes,
filler terms, passes and pipeline constants) → LUTs (:func:`marschner_wgpu.bake.bake_luts`,
cached by parameters) → the plan's passes in order (:mod:`marschner_wgpu.passes`), recorded
into one command buffer → one submit and a blocking readback.

Decisions
---------
- ``RenderResult.hdr`` is the resolved linear radiance **before** exposure (what the shaders
  computed; exposure is a display choice): ``image ≈ sRGB(2**exposure · hdr)``.
- Hair colour: the strand's per-point colour (``HairModel.point_colors()``, white unless the
  HAIR file has colours) multiplies the diffuse and ambient terms; the specular is coloured by
  σ_a only (RGB LUTs) or grey (single-channel LUTs: then colour comes from ``diffuse_color``).
- Near/far planes come from the bounds of the hair (and the head when drawn).
- Caches: hair models by ``(HairSpec, scalp mesh)``; their GPU buffers by model identity; the
  head mesh by path; LUTs by ``bake_luts``'s own cache; pipelines by ``gpu.render_pipeline``;
  per-frame objects (targets, uniforms) in a pool, so a sequence of renders creates nothing
  new and renders from several threads never share a per-frame object.

Threads: one ``Renderer`` may be shared between threads; each render takes its own per-frame
objects from the pool and gives them back after its readback, so results never cross. The
caches are guarded by one lock; recording and readback of two renders run concurrently.
"""

from __future__ import annotations

import contextlib
import os
import threading
import time
from collections import OrderedDict
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from marschner_wgpu import gpu
from marschner_wgpu.bake import bake_luts
from marschner_wgpu.errors import ArgumentError, DeviceError, RenderError
from marschner_wgpu.gpu.geometry import VERTEX_STRIDE, HairGeometry, HeadGeometry
from marschner_wgpu.gpu.structs import MAX_LIGHTS
from marschner_wgpu.gpu.textures import lut_bind_group, luts_from_arrays
from marschner_wgpu.gpu.uniforms import frame_record, light_records, marschner_params_array
from marschner_wgpu.hair import HairModel
from marschner_wgpu.passes import PASS_CLASSES, Frame, FrameResources, ShadowMapPass
from marschner_wgpu.plan.drawn import check_finite_points, drawn_hair_bounds, plan_drawn
from marschner_wgpu.render.result import RenderResult
from marschner_wgpu.scene import Scene, default_scene_path, load_scene, scene_hair_model

__all__ = ["DEFAULT_MAX_TOTAL_BYTES", "KNOWN_PASSES", "Renderer", "default_renderer",
           "render_scene"]

#: Default cap on the GPU memory of one hair model (vertex + index bytes, all chunks).
DEFAULT_MAX_TOTAL_BYTES = 2 * 1024**3
#: Passes the renderer knows (the plan's names).
KNOWN_PASSES = tuple(PASS_CLASSES)
#: Plan passes that the LUT step covers: LUTs are baked (or fetched) before the frame.
LUT_PASSES = ("bake_m", "bake_n")


class Renderer:
    """Renders scenes on the process's wgpu device, reusing pipelines, LUTs and buffers.

    Parameters
    ----------
    device : GPUDevice, optional
        Must be ``gpu.get_device()`` when given (one device per process).
    max_chunk_bytes : int, optional
        Largest vertex or index buffer of one hair chunk; default (and upper bound)
        ``min(max-buffer-size, max-storage-buffer-binding-size)`` of the device. Smaller values
        force chunking (tests).
    max_total_bytes : int
        Largest total of a hair model's vertex and index buffers.
    luts : object, optional
        LUT textures to use instead of ``bake_luts`` (e.g. :func:`luts_from_arrays` of a NumPy
        bake); the plan still decides whether they are sampled.
    """

    def __init__(self, device: Any = None, *, max_chunk_bytes: int | None = None,
                 max_total_bytes: int = DEFAULT_MAX_TOTAL_BYTES, luts: Any = None) -> None:
        if device is not None and device is not gpu.get_device():
            raise ArgumentError("device must be marschner_wgpu.gpu.get_device() (one device "
                                "per process), got another device")
        self.device = gpu.get_device()
        lim = gpu.limits()
        device_chunk = min(int(lim["max-buffer-size"]),
                           int(lim["max-storage-buffer-binding-size"]))
        self.chunk_bytes = device_chunk if max_chunk_bytes is None else min(
            int(max_chunk_bytes), device_chunk)
        if self.chunk_bytes < VERTEX_STRIDE * 2:
            raise ArgumentError(f"max_chunk_bytes = {max_chunk_bytes}: expected at least "
                                f"{VERTEX_STRIDE * 2}")
        self.max_total_bytes = int(max_total_bytes)
        self.luts_override = luts
        self._lock = threading.RLock()
        self._passes: dict[type, Any] = {}
        self._hair_models: OrderedDict[tuple, HairModel] = OrderedDict()
        self._hair_geometry: OrderedDict[int, HairGeometry] = OrderedDict()
        self._heads: dict[tuple, HeadGeometry] = {}
        self._lut_groups: dict[tuple, tuple[Any, Any]] = {}
        self._dummy_luts: Any = None
        self._pool: dict[tuple, list[FrameResources]] = {}

    # ---- loading -----------------------------------------------------------------------

    def load_hair(self, scene: Any) -> HairModel:
        """The scene's hair model (read or generated once per ``HairSpec``)."""
        spec = scene.hair
        if spec.from_file:
            st = os.stat(spec.file)
            key: tuple = (spec, st.st_mtime_ns, st.st_size)
        else:
            key = (spec, scene.head.mesh if spec.scalp == "head" else None)
        with self._lock:
            model = self._hair_models.get(key)
        if model is None:
            model = scene_hair_model(scene)
        with self._lock:
            self._hair_models[key] = model
            self._hair_models.move_to_end(key)
            while len(self._hair_models) > 4:
                self._hair_models.popitem(last=False)
        return model

    def _head(self, path: Path) -> HeadGeometry:
        key = HeadGeometry.cache_key(path)
        with self._lock:
            head = self._heads.get(key)
            if head is None:
                head = HeadGeometry.load(path)
                self._heads = {key: head}  # one head at a time
        return head

    def _hair(self, model: HairModel) -> HairGeometry:
        """The GPU buffers of ``model``, cached by model identity."""
        with self._lock:
            geo = self._hair_geometry.get(id(model))
            if geo is not None and geo.model is model:
                self._hair_geometry.move_to_end(id(model))
                return geo
            geo = HairGeometry(model, self.chunk_bytes, self.max_total_bytes)
            self._hair_geometry[id(model)] = geo
            while len(self._hair_geometry) > 4:
                self._hair_geometry.popitem(last=False)
            return geo

    def _pass(self, cls: type) -> Any:
        with self._lock:
            p = self._passes.get(cls)
            if p is None:
                p = self._passes[cls] = cls()
            return p

    @contextlib.contextmanager
    def _frame_resources(self, width: int, height: int, msaa: int) -> Iterator[FrameResources]:
        """Per-frame objects for one render, from the pool (created when none is free)."""
        key = (width, height, msaa)
        with self._lock:
            for k in [k for k in self._pool if k != key]:  # a new size replaces the others
                del self._pool[k]
            free = self._pool.setdefault(key, [])
            res = free.pop() if free else None
        if res is None:
            res = FrameResources(width, height, msaa)
        try:
            yield res
        finally:
            with self._lock:
                if self._pool.get(key) is not None and len(self._pool[key]) < 4:
                    self._pool[key].append(res)

    def _dummy(self) -> Any:
        with self._lock:
            if self._dummy_luts is None:
                zeros = {"M": np.zeros((1, 1, 4)), "N_R": np.zeros((1, 1)),
                         "N_TT": np.zeros((1, 1, 1)), "N_TRT": np.zeros((1, 1, 1))}
                self._dummy_luts = luts_from_arrays(zeros, self.device, "rgba16float")
            return self._dummy_luts

    def _lut_group(self, luts: Any, lut_filter: str, filterable: bool) -> Any:
        key = (id(luts.m_texture), id(luts.n_texture), lut_filter, filterable)
        with self._lock:
            hit = self._lut_groups.get(key)
            if hit is not None and hit[0] is luts:
                return hit[1]
            group = lut_bind_group(luts, lut_filter, filterable)
            if len(self._lut_groups) > 8:
                self._lut_groups.clear()
            self._lut_groups[key] = (luts, group)
            return group

    def _luts(self, plan: Any) -> Any:
        """The LUT step of the plan (``bake_m``/``bake_n``): the LUTs the hair passes
        sample, baked or fetched from the cache before the frame is recorded; a 1×1 dummy
        when the plan samples none."""
        if not any(p in plan.passes for p in LUT_PASSES):
            return self._dummy()
        luts = self.luts_override
        if luts is None:
            luts = bake_luts(plan.params, m_size=plan.lut_size, n_size=plan.lut_size,
                             format=plan.lut_format, supersample=plan.supersample,
                             lobes=plan.bake_lobes, n_axis=plan.n_axis)
        if getattr(luts, "n_axis", "cos_phi") != plan.n_axis:
            raise RenderError(f"the LUTs index N by {getattr(luts, 'n_axis', 'cos_phi')!r} "
                              f"but render.n_axis = {plan.n_axis!r}: bake or load LUTs "
                              "with the plan's N axis")
        return luts

    # ---- rendering ---------------------------------------------------------------------

    def render(self, scene: Any, *, overrides: Mapping[str, Any] | Sequence[str] | None = None,
               hdr: bool = True, plan: Any = None) -> RenderResult:
        """Render a scene (path, dict or ``Scene``; ``overrides`` as ``load_scene``).

        ``plan`` replaces the scene's own plan (benchmarks use ``build_plan(scene,
        shading="flat")``). ``hdr=False`` skips the HDR readback.
        """
        t0 = time.perf_counter()
        scene = load_scene(scene, overrides=overrides)
        model = self.load_hair(scene)
        load_ms = (time.perf_counter() - t0) * 1e3
        result = self.render_hair(model, scene, hdr=hdr, plan=plan)
        result.timings["load"] += load_ms
        result.timings["total"] = (time.perf_counter() - t0) * 1e3
        return result

    def render_hair(self, hair_model: HairModel, scene: Any, *, hdr: bool = True,
                    plan: Any = None) -> RenderResult:
        """Render ``hair_model`` (world space) with everything else from ``scene`` (a
        ``Scene``, path or dict): camera, lights, material, head, render settings, effects."""
        t0 = time.perf_counter()
        if not isinstance(scene, Scene):
            scene = load_scene(scene)
        check_finite_points(hair_model)  # before drawable(): NaN segments look "empty"
        model, _ = hair_model.drawable()
        bounds = drawn_hair_bounds(model)
        if plan is None:
            plan = plan_drawn(scene, model)  # the same plan as plan_for()
        self._check_plan(plan)
        head = self._head(scene.head.mesh) if "head" in plan.passes else None
        if head is not None:
            bounds = (head.lo, head.hi) if bounds is None else (
                np.minimum(bounds[0], head.lo), np.maximum(bounds[1], head.hi))
        load_ms = (time.perf_counter() - t0) * 1e3

        t1 = time.perf_counter()
        filterable = plan.lut_filter == "linear"
        if filterable and plan.lut_format == "rgba32float" and \
                "float32-filterable" not in gpu.features():
            raise DeviceError("render.lut_format = 'rgba32float' with lut_filter = 'linear' "
                              "needs the wgpu feature 'float32-filterable', which this device "
                              "lacks: use lut_format = 'rgba16float' or lut_filter = 'nearest'")
        luts = self._luts(plan)
        # Nearest sampling binds the LUTs as unfilterable (works for any float format).
        lut_filterable = filterable and (luts.format == "rgba16float"
                                         or "float32-filterable" in gpu.features())
        bake_ms = (time.perf_counter() - t1) * 1e3

        t2 = time.perf_counter()
        r = scene.render
        draws_hair = ("hair" in plan.passes or "hair_oit" in plan.passes) and model.n_points
        hair = self._hair(model) if draws_hair else None
        with self._frame_resources(r.width, r.height, plan.msaa) as res:
            frame = Frame(scene=scene, plan=plan, resources=res, hair=hair, head=head,
                          bounds=bounds, luts=luts,
                          lut_group=self._lut_group(luts, plan.lut_filter, lut_filterable),
                          lut_filterable=lut_filterable,
                          shadow_group=self._pass(ShadowMapPass).dummy_group())
            planes = {"bounds": bounds} if bounds is not None else {}
            q = self.device.queue
            q.write_buffer(res.frame_buf, 0, frame_record(scene, plan, planes).tobytes())
            q.write_buffer(res.lights_buf, 0, light_records(scene).tobytes())
            q.write_buffer(res.material_buf, 0, marschner_params_array(plan.params).tobytes())
            encoder = self.device.create_command_encoder(label="render")
            for p in self._frame_passes(plan):
                p.encode(encoder, frame)
            command_buffer = encoder.finish()
            encode_ms = (time.perf_counter() - t2) * 1e3

            t3 = time.perf_counter()
            gpu.submit(command_buffer)
            image = gpu.read_texture(res.ldr)
            hdr_img = gpu.read_texture(res.resolved) if hdr else None
            gpu_ms = (time.perf_counter() - t3) * 1e3
        if hdr_img is not None and not np.isfinite(hdr_img).all():
            bad = int(np.count_nonzero(~np.isfinite(hdr_img)))
            raise RenderError(f"the render produced {bad} non-finite HDR values: this is a "
                              "renderer bug (every shading term is guarded); please report it")
        timings = {"load": load_ms, "bake": bake_ms, "encode": encode_ms, "gpu": gpu_ms,
                   "total": (time.perf_counter() - t0) * 1e3}
        return RenderResult(image=image, hdr=hdr_img, timings=timings, plan=plan, scene=scene,
                            stats={"chunks": len(hair) if hair else 0,
                                   "strands": model.n_strands},
                            outputs=frame.outputs)

    def _frame_passes(self, plan: Any) -> list[Any]:
        """The pass objects of the plan's frame passes, in the plan's order, each once."""
        out: list[Any] = []
        for name in plan.passes:
            if name in LUT_PASSES:
                continue
            p = self._pass(PASS_CLASSES[name])
            if p not in out:
                out.append(p)
        return out

    @staticmethod
    def _check_plan(plan: Any) -> None:
        unknown = [p for p in plan.passes if p not in KNOWN_PASSES]
        if unknown:
            raise RenderError(f"the effect plan has pass(es) {unknown} this renderer does not "
                              f"implement: expected a subset of {list(KNOWN_PASSES)}")
        if "tonemap" not in plan.passes:
            raise RenderError(f"the effect plan has no 'tonemap' pass ({list(plan.passes)}): "
                              "the renderer's output image is the tonemap pass's target")
        if plan.passes[-1] != "tonemap":
            raise RenderError(f"the effect plan's last pass is {plan.passes[-1]!r}, not "
                              "'tonemap': the output image is the tonemap pass's target")
        hair = plan.constants.get("hair", {})
        if plan.shading_rate == "vertex" and not hair.get("MW_PER_VERTEX", False):
            raise RenderError("render.shading_rate = 'vertex' needs the hair constant "
                              "MW_PER_VERTEX, which the effect plan does not set: use "
                              "'fragment'")
        if int(hair.get("MW_LIGHT_COUNT", 0)) > MAX_LIGHTS:
            raise RenderError(f"MW_LIGHT_COUNT = {hair['MW_LIGHT_COUNT']} exceeds "
                              f"{MAX_LIGHTS} lights")


_default_renderer: Renderer | None = None
_default_lock = threading.Lock()


def default_renderer() -> Renderer:
    """The process's shared :class:`Renderer` (created on first use)."""
    global _default_renderer
    with _default_lock:
        if _default_renderer is None:
            _default_renderer = Renderer()
        return _default_renderer


def render_scene(scene: Any = None, *, overrides: Mapping[str, Any] | Sequence[str] | None = None,
                 hdr: bool = True) -> RenderResult:
    """Render ``scene`` (path, dict or ``Scene``; None: the bundled default scene) with the
    shared :func:`default_renderer`."""
    return default_renderer().render(scene if scene is not None else default_scene_path(),
                                     overrides=overrides, hdr=hdr)
