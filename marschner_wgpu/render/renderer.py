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
objects from the pool and gives them back after its readback, so results never cross (an
image is bit-identical to the same render made alone: ``tests/render/test_threads.py``). The
caches are guarded by one lock, which is never held while a model is generated or uploaded
(a per-key lock makes two threads that want the same model build it once); the process's
pipeline, shader-module and LUT caches have locks of their own (``gpu.device``, ``bake``).
Recording, submit and readback of two renders run concurrently.

Memory: repeated renders allocate nothing that lives on (400 renders of one scene grow the
resident memory by well under 1 MB after warm-up: ``tests/render/test_memory.py``); large
models are uploaded block by block and drawn in passes of bounded size
(:class:`~marschner_wgpu.gpu.geometry.HairGeometry`), and a model that would need more memory
than the machine has, or more than :data:`LONG_RENDER_POINTS` points, gets a
:class:`LargeModelWarning` before any work. Figures and causes: ``docs/memory.md``.
"""

from __future__ import annotations

import contextlib
import inspect
import os
import threading
import time
import warnings
import weakref
from collections import OrderedDict
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from marschner_wgpu import gpu
from marschner_wgpu.bake import Luts, bake_luts
from marschner_wgpu.errors import (
    ArgumentError,
    DeviceError,
    LargeModelWarning,
    LutMaterialWarning,
    MarschnerWarning,
    RenderError,
)
from marschner_wgpu.gpu.geometry import VERTEX_STRIDE, HairGeometry, HeadGeometry
from marschner_wgpu.gpu.structs import MAX_LIGHTS
from marschner_wgpu.gpu.textures import HostLuts, lut_bind_group, luts_from_arrays
from marschner_wgpu.gpu.uniforms import frame_record, light_records, marschner_params_array
from marschner_wgpu.hair import HairModel, grow_strands
from marschner_wgpu.lut import REBAKE_DUAL_COMMAND, load_luts
from marschner_wgpu.passes import PASS_CLASSES, Frame, FrameResources, ShadowMapPass
from marschner_wgpu.passes.lut_bake import bake_dual_response
from marschner_wgpu.plan.drawn import (
    check_finite_points,
    drawn_hair_bounds,
    lod_hair_model,
    plan_drawn,
)
from marschner_wgpu.render.result import RenderResult
from marschner_wgpu.scene import Scene, default_scene_path, load_scene, scene_hair_model
from marschner_wgpu.vocabulary import N_AXIS_UNMARKED

__all__ = ["DEFAULT_MAX_TOTAL_BYTES", "KNOWN_PASSES", "LONG_RENDER_POINTS", "LargeModelWarning",
           "LutMaterialWarning", "MarschnerWarning", "Renderer", "default_renderer",
           "estimate_host_bytes", "render_scene"]

#: Default cap on the GPU memory of one hair model (vertex + index bytes, all chunks).
DEFAULT_MAX_TOTAL_BYTES = 2 * 1024**3
#: Passes the renderer knows (the plan's names).
KNOWN_PASSES = tuple(PASS_CLASSES)
#: Plan passes that the LUT step covers: LUTs are baked (or fetched) before the frame.
LUT_PASSES = ("bake_m", "bake_n", "bake_dual", "bake_dual_response")
#: Plans remembered per drawn hair model (:meth:`Renderer._plan`): a turntable or a sweep
#: renders one model under a few scenes in turn.
PLANS_PER_MODEL = 8
#: More hair points than this get a :class:`LargeModelWarning` ("will take very long"):
#: lavapipe draws ≈ 1 M points per second at 512² 4× MSAA, and generating or reading a
#: model costs about as much again.
LONG_RENDER_POINTS = 10_000_000
#: Host memory of rendering a model on a CPU adapter (lavapipe), where the GPU buffers live in
#: host memory: a fixed part (wgpu's staging of at most 64 MiB while uploading, lavapipe's
#: raster data of one pass of ``geometry.PASS_POINTS`` points) and ≈ 80 bytes per point: the
#: model's float32 points (12; 24 while it is being built), its vertex, index and alpha
#: buffers (56), heap the allocator keeps. Fitted to the peak above a ready process of the
#: default scene (deep shadows, dual scattering, OIT; 128², 4× MSAA): 1.92 M points 366 MB,
#: 9.6 M points (300 000 strands) 945 MB, i.e. 79 bytes per point and 222 MiB fixed, here
#: with 256 MiB (10 % margin at 1.92 M points). Before issues 16–17: 296 MB and 857 MB.
HOST_BYTES_FIXED_CPU = 256 << 20
HOST_BYTES_PER_POINT_CPU = 80
#: The same on a GPU adapter (the buffers are in GPU memory): staging and the model with its
#: one-off copy while it is built.
HOST_BYTES_FIXED_GPU = 64 << 20
HOST_BYTES_PER_POINT_GPU = 24


def estimate_host_bytes(n_points: int, cpu_adapter: bool = True) -> int:
    """Estimated peak host memory (bytes) of rendering a model of ``n_points`` hair points
    above the process ready to render (:data:`HOST_BYTES_PER_POINT_CPU`,
    :data:`HOST_BYTES_FIXED_CPU` and their ``_GPU`` twins)."""
    if cpu_adapter:
        return HOST_BYTES_FIXED_CPU + int(n_points) * HOST_BYTES_PER_POINT_CPU
    return HOST_BYTES_FIXED_GPU + int(n_points) * HOST_BYTES_PER_POINT_GPU


def _physical_memory() -> int | None:
    try:
        return int(os.sysconf("SC_PHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):  # not on this platform
        return None


#: Points per strand of a generated model when ``hair.segments`` is not given.
_DEFAULT_SEGMENTS = int(inspect.signature(grow_strands).parameters["segments"].default)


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
    luts : Luts, HostLuts, dict of arrays, str or PathLike, optional
        LUTs to use instead of ``bake_luts``: a :class:`marschner_wgpu.bake.Luts` (a GPU
        bake), a :class:`~marschner_wgpu.gpu.textures.HostLuts` (from
        :func:`luts_from_arrays`), the dict of arrays of :func:`marschner_wgpu.lut.load_luts`
        or :func:`~marschner_wgpu.lut.bake_numpy` (uploaded as rgba16float), or the path of
        a LUT ``.npz`` (loaded with ``load_luts``, then uploaded). The plan still decides
        whether they are sampled; when their material parameters differ from a scene's, the
        first such render gives a :class:`LutMaterialWarning`. A plan with dual scattering
        (pass ``bake_dual``) needs their dual table (``Luts`` baked with ``dual=True``, a
        format-3 file or arrays with ``dual``): without one its render is a ``RenderError``
        naming the bake command (the table is not baked behind the caller's LUTs).

    Attributes
    ----------
    reuse_shadow_maps : bool
        True (the default): a frame keeps the shadow maps its targets already hold when they
        were drawn from the same strands, head, lights and shadow settings, so a camera
        sweep or a turntable draws them once; the image is the same bit for bit
        (``docs/shadows.md``, "Maps kept from frame to frame"). False: every frame draws
        them (benchmarks that time frames).

    Raises
    ------
    ArgumentError
        ``device`` is not the process's device, ``max_chunk_bytes`` is too small, or
        ``luts`` is none of the accepted kinds.
    LutFormatError
        ``luts`` is a path to a file that is not a valid LUT npz.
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
        self.luts_override = _accept_luts(luts, self.device)
        self._lut_warned = False
        self._lock = threading.RLock()
        self._building: dict[tuple, threading.Lock] = {}
        self._size_checked: weakref.WeakSet[HairModel] = weakref.WeakSet()
        #: Keep the shadow maps a frame's targets already hold when the next frame draws
        #: them from the same strands, head, lights and shadow settings (the camera is not
        #: among them: a turntable draws its maps once). The image is the same bit for bit;
        #: benchmarks that time whole frames turn it off.
        self.reuse_shadow_maps = True
        self._plans: weakref.WeakKeyDictionary[HairModel, OrderedDict[Scene, Any]] = (
            weakref.WeakKeyDictionary())
        self._passes: dict[type, Any] = {}
        self._hair_models: OrderedDict[tuple, HairModel] = OrderedDict()
        self._hair_geometry: OrderedDict[int, HairGeometry] = OrderedDict()
        self._heads: dict[tuple, HeadGeometry] = {}
        self._lut_groups: dict[tuple, tuple[Any, Any]] = {}
        self._dummy_luts: Any = None
        self._pool: dict[tuple, list[FrameResources]] = {}

    # ---- loading -----------------------------------------------------------------------

    def load_hair(self, scene: Any) -> HairModel:
        """The scene's hair model (read or generated once per ``HairSpec`` and level of
        detail, :func:`~marschner_wgpu.plan.drawn.lod_hair_model`).

        A generated model's size is checked (:class:`LargeModelWarning`) before it is
        generated."""
        return lod_hair_model(scene, lambda level: self._hair_model(scene, level))[0]

    def _hair_model(self, scene: Any, level: int) -> HairModel:
        """The scene's hair at a level of detail (strands / level, level × as wide), cached
        (the last four)."""
        spec = scene.hair
        if spec.from_file:
            st = os.stat(spec.file)
            key: tuple = (spec, st.st_mtime_ns, st.st_size)
        else:
            key = (spec, scene.head.mesh if spec.scalp == "head" else None, level)
        with self._lock:
            model = self._hair_models.get(key)
            if model is not None:
                self._hair_models.move_to_end(key)
                return model
        with self._building_lock(("hair", key)):
            with self._lock:
                model = self._hair_models.get(key)
            if model is None:
                if not spec.from_file:
                    segments = _DEFAULT_SEGMENTS if spec.segments is None else spec.segments
                    strands = max(1, round(spec.strands / level))
                    self._check_size(strands * (segments + 1),
                                     f"hair.strands = {strands} × {segments + 1} points",
                                     stacklevel=7)
                model = scene_hair_model(scene, level)
                if not spec.from_file:
                    self._size_checked.add(model)
            with self._lock:
                self._hair_models[key] = model
                self._hair_models.move_to_end(key)
                while len(self._hair_models) > 4:
                    self._hair_models.popitem(last=False)
        return model

    @contextlib.contextmanager
    def _building_lock(self, key: tuple) -> Iterator[None]:
        """A lock per thing being built (a model, its GPU buffers): a second thread that wants
        the same thing waits for the first instead of building it again, while the renderer's
        own lock stays free for other renders."""
        with self._lock:
            lock = self._building.setdefault(key, threading.Lock())
        try:
            with lock:
                yield
        finally:
            with self._lock:
                if self._building.get(key) is lock and not lock.locked():
                    del self._building[key]

    def _check_size(self, n_points: int, what: str, stacklevel: int = 4) -> None:
        """Warn (:class:`LargeModelWarning`) before work on a model that would need more
        memory than the machine has or more than :data:`LONG_RENDER_POINTS` points."""
        phys = _physical_memory()
        need = estimate_host_bytes(n_points, gpu.is_fallback(gpu.get_adapter().info))
        if phys is not None and need > phys:
            warnings.warn(f"{what}: the hair model has {n_points:,} points and needs about "
                          f"{need / 2**30:.1f} GiB of host memory, more than this machine's "
                          f"{phys / 2**30:.1f} GiB: the render will likely fail or swap; use "
                          "fewer strands or segments", LargeModelWarning, stacklevel=stacklevel)
        elif n_points > LONG_RENDER_POINTS:
            warnings.warn(f"{what}: the hair model has {n_points:,} points (more than "
                          f"{LONG_RENDER_POINTS:,}): the render will take very long (about "
                          f"{n_points / 1e6:.0f} s or more on a CPU adapter) and need about "
                          f"{need / 2**30:.1f} GiB of host memory", LargeModelWarning,
                          stacklevel=stacklevel)

    def _head(self, path: Path) -> HeadGeometry:
        key = HeadGeometry.cache_key(path)
        with self._lock:
            head = self._heads.get(key)
            if head is None:
                head = HeadGeometry.load(path)
                self._heads = {key: head}  # one head at a time
        return head

    def _hair(self, model: HairModel, axes: bool = True) -> HairGeometry:
        """The GPU buffers of ``model``, cached by model identity; ``axes``: with the
        cross-section axes (an elliptical fibre's plan reads them; buffers without them are
        built again with them when such a plan comes).

        An evicted geometry is dropped, not ``destroy()``ed: another thread's frame may still
        be recording with it (destroying a buffer before its last submit aborts the process),
        and wgpu frees a dropped buffer at the first submit after its last use."""
        with self._lock:
            geo = self._hair_geometry.get(id(model))
            if geo is not None and geo.model is model and (geo.axes or not axes):
                self._hair_geometry.move_to_end(id(model))
                return geo
        with self._building_lock(("geometry", id(model))):
            with self._lock:
                geo = self._hair_geometry.get(id(model))
            if geo is None or geo.model is not model or (axes and not geo.axes):
                geo = HairGeometry(model, self.chunk_bytes, self.max_total_bytes, axes=axes)
            with self._lock:
                self._hair_geometry[id(model)] = geo
                self._hair_geometry.move_to_end(id(model))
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

    def _lut_group(self, luts: Any, lut_filter: str, filterable: bool,
                   response: Any = None) -> Any:
        key = (id(luts.m_texture), id(luts.n_texture), lut_filter, filterable, id(response))
        with self._lock:
            hit = self._lut_groups.get(key)
            if hit is not None and hit[0] is luts:
                return hit[1]
            group = lut_bind_group(luts, lut_filter, filterable, response)
            if len(self._lut_groups) > 8:
                self._lut_groups.clear()
            self._lut_groups[key] = (luts, group)
            return group

    def _dual_response(self, plan: Any, luts: Any) -> Any:
        """``lut_dual_response`` baked from ``luts``' dual table when the plan reads it."""
        if "bake_dual_response" not in plan.passes:
            return None
        return bake_dual_response(luts.dual_texture, plan.params)

    def _luts(self, plan: Any) -> Any:
        """The LUT step of the plan (``bake_m``/``bake_n``): the LUTs the hair passes
        sample, baked or fetched from the cache before the frame is recorded; a 1×1 dummy
        when the plan samples none."""
        if not any(p in plan.passes for p in LUT_PASSES):
            return self._dummy()
        luts = self.luts_override
        dual = "bake_dual" in plan.passes
        if luts is None:
            # the analytic path with dual scattering samples lut_dual only: no M/N bake
            luts = bake_luts(plan.params, m_size=plan.lut_size, n_size=plan.lut_size,
                             format=plan.lut_format, supersample=plan.supersample,
                             lobes=plan.bake_lobes, n_axis=plan.n_axis, dual=dual,
                             mn="bake_m" in plan.passes)
        else:
            self._warn_lut_material(luts, plan.params)
            if dual and getattr(luts, "dual_view", None) is None:
                readers = [what for what, on in (
                    ("dual scattering (effects.multiple_scattering = 'dual')",
                     "MW_MULTIPLE_SCATTERING" in plan.constants.get("hair", {})),
                    ("the environment term (effects.ambient)", plan.ambient)) if on]
                raise RenderError(
                    f"the plan reads the dual table (pass bake_dual) for "
                    f"{' and '.join(readers) or 'dual scattering'} but the LUTs given to "
                    "Renderer(luts=...) have no dual table (lut_dual; a format-2 file or "
                    "arrays without 'dual'): bake them again with it, "
                    + REBAKE_DUAL_COMMAND.format(path="LUTS.npz")
                    + " or bake_luts(..., dual=True), or render with "
                    "effects.multiple_scattering = 'none' and effects.ambient = false")
        if getattr(luts, "n_axis", N_AXIS_UNMARKED) != plan.n_axis:
            raise RenderError(f"the LUTs index N by {getattr(luts, 'n_axis', N_AXIS_UNMARKED)!r} "
                              f"but render.n_axis = {plan.n_axis!r}: bake or load LUTs "
                              "with the plan's N axis")
        return luts

    def _warn_lut_material(self, luts: Any, params: Any) -> None:
        """One :class:`LutMaterialWarning` per renderer when the given LUTs' parameters are
        known and differ from the scene's."""
        lut_params = getattr(luts, "params", None)
        if lut_params is None or lut_params == params:
            return
        with self._lock:
            if self._lut_warned:
                return
            self._lut_warned = True
        a, b = lut_params.to_dict(), params.to_dict()
        diff = ", ".join(f"{k} {a.get(k)!r} (LUTs) vs {b.get(k)!r} (scene)"
                         for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k))
        warnings.warn(f"the LUTs given to this Renderer were baked for other material "
                      f"parameters than the scene's: {diff}; the specular follows the LUTs "
                      "(warned once per Renderer)", LutMaterialWarning, stacklevel=5)

    def _plan(self, scene: Scene, model: HairModel) -> Any:
        """``plan_drawn(scene, model)``, remembered for the last :data:`PLANS_PER_MODEL`
        scenes drawn with ``model`` (a drawn model, immutable): the plan is a pure function
        of the two, and its cull bounds cost ≈ 15 ms a frame, the largest host cost of a
        small render (``bench render``). A ``Scene`` is frozen, hashed by value."""
        with self._lock:
            plans = self._plans.get(model)
            plan = None if plans is None else plans.get(scene)
            if plan is not None:
                plans.move_to_end(scene)
                return plan
        plan = plan_drawn(scene, model)
        with self._lock:
            plans = self._plans.setdefault(model, OrderedDict())
            plans[scene] = plan
            while len(plans) > PLANS_PER_MODEL:
                plans.popitem(last=False)
        return plan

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
                    plan: Any = None, pass_timings: bool = False) -> RenderResult:
        """Render ``hair_model`` (world space) with everything else from ``scene`` (a
        ``Scene``, path or dict): camera, lights, material, head, render settings, effects.

        ``pass_timings``: time each pass (``RenderResult.timings["pass:<names>"]``, ms) by
        recording it into a command buffer of its own, submitting it and waiting for it with a
        one-texel readback (:func:`_wait_for_queue`), and inside a pass object each part it
        marks (``Frame.mark``: the OIT pass's eye planes, eye cut, hair and composite apart),
        ``<names>`` the plan passes of that part: wall clock per pass, the measured
        fallback for GPU timestamps (the device is not asked for ``timestamp-query``, and on
        Mesa 22.3 lavapipe timestamps are unreliable, ``WGPU-NOTES.md``). The waits add a
        little to the frame; the image is the same."""
        t0 = time.perf_counter()
        if not isinstance(scene, Scene):
            scene = load_scene(scene)
        if hair_model not in self._size_checked:
            self._check_size(hair_model.n_points, "the hair model", stacklevel=3)
            self._size_checked.add(hair_model)
        check_finite_points(hair_model)  # before drawable(): NaN segments look "empty"
        model, _ = hair_model.drawable()
        bounds = drawn_hair_bounds(model)
        if plan is None:
            plan = self._plan(scene, model)  # the same plan as plan_for()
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
        # the axes only for an elliptical fibre (MW_ECCENTRIC: the one reader)
        axes = bool(plan.constants.get("hair", {}).get("MW_ECCENTRIC", False))
        hair = self._hair(model, axes=axes) if draws_hair else None
        with self._frame_resources(r.width, r.height, plan.msaa) as res:
            frame = Frame(scene=scene, plan=plan, resources=res, hair=hair, head=head,
                          bounds=bounds, luts=luts,
                          lut_group=self._lut_group(luts, plan.lut_filter, lut_filterable,
                                                    self._dual_response(plan, luts)),
                          lut_filterable=lut_filterable,
                          shadow_group=self._pass(ShadowMapPass).dummy_group(),
                          reuse_shadow_maps=self.reuse_shadow_maps)
            planes = {"bounds": bounds} if bounds is not None else {}
            q = self.device.queue
            q.write_buffer(res.frame_buf, 0, frame_record(scene, plan, planes).tobytes())
            q.write_buffer(res.lights_buf, 0, light_records(scene).tobytes())
            q.write_buffer(res.material_buf, 0, marschner_params_array(plan.params).tobytes())
            per_pass: dict[str, float] = {}
            if pass_timings:
                encode_ms = (time.perf_counter() - t2) * 1e3
                t3 = time.perf_counter()
                _wait_for_queue(res.ldr)
                # each pass object alone, and inside it each part it marks (Frame.mark)
                state: dict[str, Any] = {}

                def split(enc: Any, names: str) -> Any:
                    gpu.submit(enc.finish())
                    _wait_for_queue(res.ldr)
                    now = time.perf_counter()
                    key = f"pass:{names}"  # a part marked once per light adds up
                    per_pass[key] = per_pass.get(key, 0.0) + (now - state["t"]) * 1e3
                    state["t"] = now
                    state["marked"].update(names.split("+"))
                    state["enc"] = self.device.create_command_encoder(label="render (timed)")
                    return state["enc"]

                frame.split = split
                for p in self._frame_passes(plan):
                    state.update(t=time.perf_counter(), marked=set(),
                                 enc=self.device.create_command_encoder(label="render (timed)"))
                    p.encode(state["enc"], frame)
                    gpu.submit(state["enc"].finish())
                    _wait_for_queue(res.ldr)
                    rest = "+".join(n for n in self._pass_label(p, plan).split("+")
                                    if n not in state["marked"])
                    if rest:
                        per_pass[f"pass:{rest}"] = (time.perf_counter() - state["t"]) * 1e3
                frame.split = None
            else:
                encoder = self.device.create_command_encoder(label="render")
                for p in self._frame_passes(plan):
                    p.encode(encoder, frame)
                command_buffer = encoder.finish()
                encode_ms = (time.perf_counter() - t2) * 1e3

                t3 = time.perf_counter()
                gpu.submit(command_buffer)
            for note in frame.after_submit:
                note()
            image = gpu.read_texture(res.ldr)
            hdr_img = gpu.read_texture(res.resolved) if hdr else None
            gpu_ms = (time.perf_counter() - t3) * 1e3
        if hdr_img is not None and not np.isfinite(hdr_img).all():
            bad = int(np.count_nonzero(~np.isfinite(hdr_img)))
            raise RenderError(f"the render produced {bad} non-finite HDR values: this is a "
                              "renderer bug (every shading term is guarded); please report it")
        timings = {"load": load_ms, "bake": bake_ms, "encode": encode_ms, "gpu": gpu_ms,
                   **per_pass, "total": (time.perf_counter() - t0) * 1e3}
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
    def _pass_label(pass_object: Any, plan: Any) -> str:
        """The plan pass names that ``pass_object`` records, joined by '+'."""
        return "+".join(n for n in plan.passes if n not in LUT_PASSES
                        and PASS_CLASSES[n] is type(pass_object))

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


def _wait_for_queue(texture: Any) -> None:
    """Block until every submitted command buffer has run: a one-texel readback of
    ``texture`` (rgba8unorm, ``COPY_SRC``) completes only after every earlier submission
    (``queue.on_submitted_work_done_sync`` is broken in wgpu-py 0.32, ``WGPU-NOTES.md``)."""
    gpu.get_device().queue.read_texture(
        {"texture": texture, "mip_level": 0, "origin": (0, 0, 0)},
        {"offset": 0, "bytes_per_row": 4, "rows_per_image": 1}, (1, 1, 1))


#: What ``Renderer(luts=...)`` accepts, for the error message.
_LUTS_ACCEPTED = ("a marschner_wgpu.bake.Luts (bake_luts), a HostLuts (luts_from_arrays), the "
                  "dict of arrays of lut.load_luts or lut.bake_numpy, or the path (str or "
                  "PathLike) of a LUT .npz")


def _accept_luts(luts: Any, device: Any) -> Any:
    """``Renderer(luts=...)`` as LUT textures (None stays None), or ``ArgumentError``."""
    if luts is None or isinstance(luts, Luts | HostLuts):
        return luts
    if isinstance(luts, str | os.PathLike):
        return luts_from_arrays(load_luts(luts), device)
    if isinstance(luts, Mapping):
        missing = [k for k in ("M", "N_R", "N_TT", "N_TRT") if k not in luts]
        if missing:
            raise ArgumentError(f"Renderer(luts=...): the dict of LUT arrays lacks "
                                f"{missing} (it has {sorted(map(str, luts))}): expected "
                                f"{_LUTS_ACCEPTED}")
        return luts_from_arrays(luts, device)
    raise ArgumentError(f"Renderer(luts=...): got {type(luts).__module__}."
                        f"{type(luts).__qualname__}; expected {_LUTS_ACCEPTED}")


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
