"""One wgpu device per process, a pipeline cache, work counters and blocking readbacks.

Every GPU path of the package goes through this module: :func:`get_device` creates the
process's single device on first use (adapter 360 ms + device 180 ms on lavapipe, so it is done
once), :func:`compute_pipeline` and :func:`render_pipeline` cache pipelines by what defines them,
and :data:`stats` counts the work that was recorded so tests can prove that a cache hit did no
GPU work, or that a bake really dispatched.

Environment variables
---------------------
``MARSCHNER_WGPU_NO_ADAPTER=1``
    Behave as if no adapter exists (tests of the error path; the message says it is simulated).
``MARSCHNER_WGPU_ADAPTER=<substring>``
    Use the best-ranked adapter whose device name contains the substring (case-insensitive),
    e.g. ``llvmpipe`` to pick lavapipe on a machine that also has a GPU.
``WGPU_BACKEND_TYPE=Vulkan|Metal|D3D12|OpenGL``
    Consider only adapters of that backend (wgpu's own variable, honoured here too).

Adapter choice
--------------
Adapters are ranked (:func:`rank_adapters`): a backend that renders every scene
(:data:`NATIVE_BACKENDS`: Vulkan, Metal, D3D12) before OpenGL, then discrete, integrated,
virtual, CPU. wgpu's own high-performance choice is that first choice whenever it is native,
so it is asked for first and every backend is enumerated only when it is not (or does not
match the variables above): see :func:`_requested_adapter`. The OpenGL backend is refused
before any GPU work with one line naming the fix (:data:`OPENGL_HINT`): wgpu's GL backend
cannot compile the hair pass (``textureLoad`` from a depth texture in a vertex stage is not
supported in GLSL) and lacks ``float32-filterable``.
A fresh Debian machine with Mesa's GL libraries but no Vulkan driver has only that adapter.

Notes
-----
See ``WGPU-NOTES.md``: ``queue.on_submitted_work_done_sync()`` is broken in wgpu 0.32, so
waiting is done by a blocking readback (:func:`read_texture`, :func:`read_buffer`), and a
resource must never be destroyed before its last submit (that aborts the process).
"""

from __future__ import annotations

import functools
import hashlib
import json
import logging
import os
import tempfile
import threading
from collections.abc import Callable, Hashable, Iterable, Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from marschner_wgpu.errors import DeviceError
from marschner_wgpu.gpu import cffi_speedup

if TYPE_CHECKING:
    import wgpu

__all__ = [
    "NATIVE_BACKENDS",
    "OPENGL_HINT",
    "OPTIONAL_FEATURES",
    "GpuStats",
    "adapter_info",
    "source_hash",
    "compute_pipeline",
    "constants_key",
    "dispatch",
    "draw",
    "draw_indexed",
    "features",
    "fullscreen_pipeline",
    "get_adapter",
    "get_device",
    "import_wgpu",
    "is_fallback",
    "is_lavapipe",
    "rank_adapters",
    "limits",
    "read_buffer",
    "read_texture",
    "render_pipeline",
    "shader_module",
    "stats",
    "submit",
]

#: Features requested whenever the adapter has them, and why. Nothing else is requested
#: unless a caller names it: asking for every advertised feature fails on newer Mesa.
OPTIONAL_FEATURES: dict[str, str] = {
    "float32-filterable": "linear filtering of rgba32float LUTs",
}

#: The limits ``info`` reports and that the package checks scenes against.
LIMITS_USED = (
    "max-storage-buffer-binding-size",
    "max-buffer-size",
    "max-uniform-buffer-binding-size",
    "max-texture-dimension-2d",
    "max-texture-array-layers",
    "max-compute-workgroups-per-dimension",
    "max-compute-workgroup-size-x",
    "max-compute-workgroup-size-y",
    "max-compute-invocations-per-workgroup",
    "max-bind-groups",
)


@dataclass
class GpuStats:
    """Counts of GPU work recorded through this module since the last :meth:`reset`.

    ``pipelines_created`` and ``shader_modules_created`` count cache misses only; the others
    count calls of :func:`dispatch`, :func:`draw`, :func:`draw_indexed` and :func:`submit` (or
    code that increments them itself).
    """

    dispatches: int = 0
    draws: int = 0
    submits: int = 0
    pipelines_created: int = 0
    shader_modules_created: int = 0

    def reset(self) -> None:
        """Set every counter back to zero."""
        for f in fields(self):
            setattr(self, f.name, 0)

    def snapshot(self) -> dict[str, int]:
        """The counters as a plain dict (compare two snapshots to see what ran in between)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


#: The process-wide work counters.
stats = GpuStats()

_adapter: Any = None
_device: Any = None
_features: frozenset[str] = frozenset()
_modules: dict[str, Any] = {}
_pipelines: dict[Hashable, Any] = {}
#: Guards the adapter, the device and both caches. Re-entrant: a pipeline factory runs under
#: it and creates its shader module; holding it across creation makes two threads that want
#: the same pipeline create it once.
_lock = threading.RLock()


def import_wgpu() -> Any:
    """Import wgpu, first giving Mesa an ``XDG_RUNTIME_DIR`` (else it prints an error line)."""
    if not os.environ.get("XDG_RUNTIME_DIR"):
        folder = Path(tempfile.gettempdir()) / f"marschner-wgpu-xdg-{os.getuid()}"
        folder.mkdir(mode=0o700, exist_ok=True)
        os.environ["XDG_RUNTIME_DIR"] = str(folder)
    import wgpu

    return wgpu


def _describe(adapter: Any) -> str:
    info = adapter.info
    return f"{info.get('device', '?')} ({info.get('adapter_type', '?')}, " \
           f"{info.get('backend_type', '?')})"


#: Backends that render every default and bundled scene.
NATIVE_BACKENDS = ("Vulkan", "Metal", "D3D12")
#: Adapter types, best first.
ADAPTER_TYPE_RANK = ("DiscreteGPU", "IntegratedGPU", "VirtualGPU", "CPU")
#: What to do when only an unsupported adapter (or none) is found.
OPENGL_HINT = ("install lavapipe, Mesa's Vulkan CPU driver (Debian: apt-get install "
               "mesa-vulkan-drivers, or run scripts/setup.sh), or force a Vulkan adapter with "
               "WGPU_BACKEND_TYPE=Vulkan")
NO_ADAPTER_HINT = ("install a Vulkan driver (on Debian: apt-get install mesa-vulkan-drivers, "
                   "which provides the lavapipe CPU adapter) or run scripts/setup.sh")


def rank_adapters(infos: Iterable[Mapping[str, Any]]) -> list[int]:
    """Indices of adapter ``infos`` (``adapter.info`` dicts), best first: a native backend
    (Vulkan, Metal, D3D12) before OpenGL and others, then by adapter type (discrete first);
    ties keep wgpu's order."""
    infos = list(infos)

    def key(i: int) -> tuple[int, int, int]:
        info = infos[i]
        native = str(info.get("backend_type", "")) in NATIVE_BACKENDS
        kind = str(info.get("adapter_type", ""))
        rank = ADAPTER_TYPE_RANK.index(kind) if kind in ADAPTER_TYPE_RANK else len(
            ADAPTER_TYPE_RANK)
        return (0 if native else 1, rank, i)

    return sorted(range(len(infos)), key=key)


def is_fallback(info: Mapping[str, Any]) -> bool:
    """True for a software (CPU) adapter such as lavapipe: usable, but slow."""
    return str(info.get("adapter_type", "")) == "CPU"


def get_adapter() -> wgpu.GPUAdapter:
    """The process's adapter (cached): the best-ranked of :func:`rank_adapters`.

    Raises
    ------
    DeviceError
        No adapter, none matches ``MARSCHNER_WGPU_ADAPTER``/``WGPU_BACKEND_TYPE``, or the best
        one is an OpenGL adapter (refused: see the module docstring), before any GPU work.
    """
    with _lock:
        return _get_adapter()


def _get_adapter() -> Any:
    global _adapter
    if _adapter is not None:
        return _adapter
    if os.environ.get("MARSCHNER_WGPU_NO_ADAPTER") == "1":
        raise DeviceError(f"no wgpu adapter found (simulated by MARSCHNER_WGPU_NO_ADAPTER=1): "
                          f"{NO_ADAPTER_HINT}")
    wgpu = import_wgpu()
    cffi_speedup.install()
    wanted = os.environ.get("MARSCHNER_WGPU_ADAPTER", "").strip().lower()
    backend = os.environ.get("WGPU_BACKEND_TYPE", "").strip().lower()
    adapter = _requested_adapter(wgpu, wanted, backend)
    if adapter is not None:
        _adapter = adapter
        return adapter
    try:
        adapters = list(wgpu.gpu.enumerate_adapters_sync())
    except Exception as e:  # wgpu-native reports "no adapter" as a RuntimeError
        raise DeviceError(f"no wgpu adapter found ({' '.join(str(e).split())}): "
                          f"{NO_ADAPTER_HINT}") from e
    found = ", ".join(_describe(a) for a in adapters) or "none"
    if backend:
        adapters = [a for a in adapters if str(a.info.get("backend_type", "")).lower() == backend]
        if not adapters:
            raise DeviceError(f"no wgpu adapter has the backend WGPU_BACKEND_TYPE={backend!r}: "
                              f"found {found}")
    if wanted:
        adapters = [a for a in adapters if wanted in str(a.info.get("device", "")).lower()]
        if not adapters:
            raise DeviceError(f"no wgpu adapter matches MARSCHNER_WGPU_ADAPTER={wanted!r}: "
                              f"found {found}")
    if not adapters:
        raise DeviceError(f"no wgpu adapter found: {NO_ADAPTER_HINT}")
    adapter = adapters[rank_adapters([a.info for a in adapters])[0]]
    if str(adapter.info.get("backend_type", "")) not in NATIVE_BACKENDS:
        raise DeviceError(f"the only usable wgpu adapter is {_describe(adapter)}, and the "
                          f"{adapter.info.get('backend_type', '?')} backend cannot draw the "
                          f"hair pass: {OPENGL_HINT}")
    _adapter = adapter
    return adapter


class _DropForcingBackend(logging.Filter):
    """Drops wgpu-py's "Forcing backend: …" warning (the variable was the user's own choice)."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not str(record.getMessage()).startswith("Forcing backend:")


def _requested_adapter(wgpu: Any, wanted: str, backend: str) -> Any:
    """The adapter :func:`rank_adapters` would choose, found without enumerating every
    backend, or None when only the full enumeration can tell.

    wgpu's own choice (``request_adapter_sync``, high performance: discrete, integrated,
    virtual, CPU, over all backends) is the ranking's first choice whenever it is a native
    backend: no adapter of a better type exists on any backend, and among equals both keep
    wgpu's order. It is taken when it is native and matches ``MARSCHNER_WGPU_ADAPTER`` and
    ``WGPU_BACKEND_TYPE`` (which wgpu-py honours in the request itself); otherwise (an
    OpenGL choice, a name that does not match, no adapter at all) the caller enumerates,
    ranks and refuses as before. Enumerating creates every backend's adapters and queries
    their limits and features (issue 22: wgpu-py issue #789)."""
    log = logging.getLogger("wgpu")
    quiet = _DropForcingBackend()
    log.addFilter(quiet)  # wgpu-py logs a warning line for every WGPU_BACKEND_TYPE request
    try:
        adapter = wgpu.gpu.request_adapter_sync(power_preference="high-performance")
    except Exception:  # noqa: BLE001 - "no adapter": the enumeration says so in full
        return None
    finally:
        log.removeFilter(quiet)
    if adapter is None:
        return None
    info = adapter.info
    if str(info.get("backend_type", "")) not in NATIVE_BACKENDS:
        return None
    if backend and str(info.get("backend_type", "")).lower() != backend:
        return None
    if wanted and wanted not in str(info.get("device", "")).lower():
        return None
    return adapter


def get_device(required_features: Iterable[str] = ()) -> wgpu.GPUDevice:
    """The process's one device, created on first call and then returned unchanged.

    Parameters
    ----------
    required_features : iterable of str
        Features the caller needs. On the first call they are requested together with the
        :data:`OPTIONAL_FEATURES` the adapter has. A later call naming a feature the existing
        device lacks raises :class:`DeviceError` (one device per process: request it up front).

    Raises
    ------
    DeviceError
        No adapter, the adapter lacks a required feature, or device creation failed.
    """
    required = frozenset(required_features)
    device = _device
    if device is not None and not required:  # the common call, without the lock
        return device
    with _lock:
        return _get_device(required)


def _get_device(required: frozenset[str]) -> Any:
    global _device, _features
    if _device is not None:
        missing = sorted(required - _features)
        if missing:
            raise DeviceError(f"the wgpu device was created without feature(s) {missing}: "
                              f"it has {sorted(_features)}; request them on the first "
                              f"get_device() call")
        return _device
    adapter = get_adapter()
    available = set(adapter.features)
    missing = sorted(required - available)
    if missing:
        raise DeviceError(f"adapter {_describe(adapter)} lacks required feature(s) {missing}")
    wanted = required | {f for f in OPTIONAL_FEATURES if f in available}
    try:
        device = adapter.request_device_sync(label="marschner_wgpu device",
                                             required_features=sorted(wanted))
    except Exception as e:
        raise DeviceError(f"could not create a wgpu device on {_describe(adapter)} with "
                          f"features {sorted(wanted)}: {' '.join(str(e).split())}") from e
    _device, _features = device, frozenset(wanted)
    return device


def features() -> frozenset[str]:
    """The features the device was created with (creates the device if needed)."""
    get_device()
    return _features


def limits() -> dict[str, int]:
    """The device's limits, keyed like WebGPU (``"max-texture-dimension-2d"``)."""
    return dict(get_device().limits)


def adapter_info() -> dict[str, Any]:
    """What ``marschner-wgpu info`` prints: adapter, backend, versions, features, limits used."""
    wgpu = import_wgpu()
    adapter = get_adapter()
    get_device()
    info = adapter.info
    lim = limits()
    try:
        from wgpu.backends.wgpu_native import __version__ as native_version
    except ImportError:  # pragma: no cover - other backends
        native_version = "unknown"
    return {
        "name": info.get("device", ""),
        "vendor": info.get("vendor", ""),
        "description": info.get("description", ""),
        "adapter_type": info.get("adapter_type", ""),
        "backend_type": info.get("backend_type", ""),
        "wgpu_version": wgpu.__version__,
        "wgpu_native_version": native_version,
        "features": sorted(_features),
        "limits": {k: lim[k] for k in LIMITS_USED if k in lim},
        "lavapipe": is_lavapipe(),
        "fallback": is_fallback(info),
        "cffi_speedup": cffi_speedup.status(),
    }


def is_lavapipe() -> bool:
    """True when the process's adapter is Mesa lavapipe, the Vulkan CPU adapter (judged by
    backend and adapter type, not by name: Mesa's OpenGL llvmpipe has the same name); False
    for another adapter or when there is none."""
    try:
        info = get_adapter().info
    except DeviceError:
        return False
    return str(info.get("backend_type", "")) == "Vulkan" and \
        str(info.get("adapter_type", "")) == "CPU"


# --- shaders and pipelines ------------------------------------------------------------------


@functools.lru_cache(maxsize=256)
def source_hash(source: str) -> str:
    """SHA-256 of a shader's text (pipeline cache keys), remembered for the last 256 texts:
    the passes look their pipelines up by it at every frame."""
    return hashlib.sha256(source.encode()).hexdigest()


def shader_module(source: str, label: str) -> wgpu.GPUShaderModule:
    """A shader module for ``source``, created once per distinct source text.

    ``label`` should name the file(s) the source came from: naga's error report uses it.
    """
    key = source_hash(source)
    with _lock:
        module = _modules.get(key)
        if module is None:
            module = get_device().create_shader_module(label=label, code=source)
            _modules[key] = module
            stats.shader_modules_created += 1
        return module


def constants_key(constants: Mapping[str, float | int | bool]) -> tuple:
    """Pipeline-overridable constants as a sorted, hashable key (pipeline cache keys)."""
    return tuple(sorted((str(k), v) for k, v in constants.items()))


def compute_pipeline(shader_source: str, entry_point: str,
                     constants: Mapping[str, float | int | bool] | None = None,
                     label: str = "", *, layout: Any = None) -> wgpu.GPUComputePipeline:
    """A compute pipeline, cached by (source hash, entry point, sorted constants, layout).

    Parameters
    ----------
    shader_source : str
        Complete WGSL (already concatenated).
    entry_point : str
        ``@compute`` function name.
    constants : mapping, optional
        Values of ``override`` constants (key ``"7"`` for one declared ``@id(7)``).
        Every distinct set is a separate pipeline that pays lavapipe's first-use compile.
    label : str
        Label of the pipeline and, on first use, of the shader module.
    layout : GPUPipelineLayout, optional
        Explicit layout; ``"auto"`` when omitted.
    """
    constants = dict(constants or {})
    key = ("compute", source_hash(shader_source), entry_point, constants_key(constants),
           layout)
    with _lock:
        pipeline = _pipelines.get(key)
        if pipeline is None:
            label = label or entry_point
            module = shader_module(shader_source, label)
            stage: dict[str, Any] = {"module": module, "entry_point": entry_point}
            if constants:
                stage["constants"] = {str(k): v for k, v in constants.items()}
            pipeline = get_device().create_compute_pipeline(
                label=label, layout=layout if layout is not None else "auto", compute=stage)
            _pipelines[key] = pipeline
            stats.pipelines_created += 1
        return pipeline


def render_pipeline(key: Hashable, factory: Callable[[wgpu.GPUDevice], Any]) -> Any:
    """A render pipeline made by ``factory(device)`` once per ``key``.

    Render pipelines take many descriptors, so the caller builds the key from what defines
    its pipeline (e.g. ``(source_hash, entry points, sorted constants, formats, samples)``);
    use :func:`shader_module` inside the factory so modules are shared too.
    """
    full_key = ("render", key)
    with _lock:
        pipeline = _pipelines.get(full_key)
        if pipeline is None:
            pipeline = factory(get_device())
            _pipelines[full_key] = pipeline
            stats.pipelines_created += 1
        return pipeline


def fullscreen_pipeline(source: str, name: str, label: str, entries: tuple[str, str],
                        targets: Sequence[Mapping[str, Any]], *,
                        depth_stencil: Mapping[str, Any] | None = None,
                        constants: Mapping[str, float | int | bool] | None = None,
                        bind_group_layouts: Sequence[Any] | None = None) -> Any:
    """A pipeline that draws one fullscreen triangle (3 vertices, no vertex buffer) with the
    WGSL ``source`` (``name``: its file, for naga's report), ``entries`` = (vertex, fragment),
    colour ``targets``, an optional depth state, fragment ``constants`` and either the given
    bind group layouts or ``"auto"``; made once per (label, source, entries, targets, depth,
    constants), as :func:`render_pipeline`."""
    consts = {str(k): v for k, v in (constants or {}).items()}
    targets = [dict(t) for t in targets]
    depth = None if depth_stencil is None else dict(depth_stencil)

    def factory(device: Any) -> Any:
        module = shader_module(source, name)
        layout = "auto" if bind_group_layouts is None else device.create_pipeline_layout(
            label=label, bind_group_layouts=list(bind_group_layouts))
        fragment = {"module": module, "entry_point": entries[1], "targets": targets}
        if consts:
            fragment["constants"] = consts
        return device.create_render_pipeline(
            label=label, layout=layout,
            vertex={"module": module, "entry_point": entries[0], "buffers": []},
            primitive={"topology": "triangle-list"}, depth_stencil=depth, fragment=fragment)

    shape = json.dumps([targets, depth], sort_keys=True, default=str)
    return render_pipeline(("fullscreen", label, source_hash(source), tuple(entries), shape,
                            constants_key(consts)), factory)


# --- recording helpers that count -----------------------------------------------------------


def dispatch(compute_pass: Any, x: int, y: int = 1, z: int = 1) -> None:
    """``compute_pass.dispatch_workgroups(x, y, z)``, counted in :data:`stats`."""
    compute_pass.dispatch_workgroups(x, y, z)
    stats.dispatches += 1


def draw(render_pass: Any, vertex_count: int, instance_count: int = 1,
         first_vertex: int = 0, first_instance: int = 0) -> None:
    """``render_pass.draw(...)``, counted in :data:`stats`."""
    render_pass.draw(vertex_count, instance_count, first_vertex, first_instance)
    stats.draws += 1


def draw_indexed(render_pass: Any, vertex_buffers: Iterable[Any], index_buffer: Any,
                 index_count: int, first_index: int = 0) -> None:
    """Bind ``vertex_buffers`` to slots 0, 1, … and ``index_buffer`` (uint32 indices), then
    ``render_pass.draw_indexed(index_count, 1, first_index)``, counted in :data:`stats`."""
    for slot, buffer in enumerate(vertex_buffers):
        render_pass.set_vertex_buffer(slot, buffer)
    render_pass.set_index_buffer(index_buffer, "uint32")
    render_pass.draw_indexed(index_count, 1, first_index)
    stats.draws += 1


def submit(*command_buffers: Any) -> None:
    """Submit command buffers to the device's queue, counted in :data:`stats`."""
    get_device().queue.submit(list(command_buffers))
    stats.submits += 1


# --- readback -------------------------------------------------------------------------------

#: texture format -> (numpy dtype of one component, components per texel)
_FORMATS: dict[str, tuple[type, int]] = {
    "rgba16float": (np.float16, 4),
    "rgba32float": (np.float32, 4),
    "r32float": (np.float32, 1),
    "rg32float": (np.float32, 2),
    "rgba8unorm": (np.uint8, 4),
    "rgba8unorm-srgb": (np.uint8, 4),
    "bgra8unorm": (np.uint8, 4),
    "r8unorm": (np.uint8, 1),
}


def read_texture(texture: Any, size: tuple[int, ...] | None = None,
                 format: str | None = None) -> np.ndarray:
    """Copy a texture's mip level 0 to the host (blocks until the GPU is done).

    Parameters
    ----------
    texture : GPUTexture
        Needs ``COPY_SRC`` usage.
    size : (width, height) or (width, height, layers), optional
        Defaults to the texture's size.
    format : str, optional
        Defaults to the texture's format.

    Returns
    -------
    numpy.ndarray
        ``(height, width, channels)`` for a 2-tuple size (or a one-layer texture when ``size``
        is omitted), else ``(layers, height, width, channels)``. Float formats come back as
        float32 (rgba16float is widened exactly); 8-bit formats as uint8.
    """
    if size is None:
        tw, th, tl = (int(v) for v in texture.size)
        size = (tw, th) if tl == 1 else (tw, th, tl)
    fmt = str(format or texture.format)
    if fmt not in _FORMATS:
        raise DeviceError(f"read_texture does not handle format {fmt!r}: expected one of "
                          f"{sorted(_FORMATS)}")
    dtype, comps = _FORMATS[fmt]
    width, height = int(size[0]), int(size[1])
    layers = int(size[2]) if len(size) > 2 else 1
    bpr = width * comps * np.dtype(dtype).itemsize
    data = get_device().queue.read_texture(
        {"texture": texture, "mip_level": 0, "origin": (0, 0, 0)},
        {"offset": 0, "bytes_per_row": bpr, "rows_per_image": height},
        (width, height, layers),
    )
    arr = np.frombuffer(data, dtype=dtype, count=layers * height * width * comps)
    arr = arr.reshape(layers, height, width, comps)
    if arr.dtype == np.float16:
        arr = arr.astype(np.float32)
    else:
        arr = arr.copy()
    return arr if len(size) > 2 else arr[0]


def read_buffer(buffer: Any, dtype: Any = np.uint8, offset: int = 0,
                size: int | None = None) -> np.ndarray:
    """Copy a buffer (needs ``COPY_SRC``) to the host as a 1-D array of ``dtype`` (blocks)."""
    data = get_device().queue.read_buffer(buffer, offset, size)
    return np.frombuffer(data, dtype=dtype).copy()
