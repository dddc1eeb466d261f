"""The renderer: hair as line strips with LUT Marschner shading, offscreen, into NumPy arrays.

A render is: scene → :func:`marschner_wgpu.plan.build_plan` (which alone decides lobes,
filler terms, passes and the hair pipeline's override constants) → LUT bake
(:func:`marschner_wgpu.bake.bake_luts`, cached by parameters) → one render pass (opaque head,
then hair line strips, into an rgba16float HDR target with depth, optionally 4× MSAA with
resolve) → a tonemap pass (exposure 2**EV and sRGB encode into rgba8unorm) → one blocking
readback.

Passes and files
----------------
``head``     ``wgsl/head_mesh.wgsl``  Lambert + ambient, triangle list, depth write.
``hair``     ``wgsl/hair_lines.wgsl`` line strips, ``strip_index_format="uint32"``, restart
             0xFFFFFFFF between strands; shading from ``wgsl/mw_hair_shading.wgsl``.
``tonemap``  ``wgsl/tonemap.wgsl``    fullscreen triangle, HDR → sRGB uint8.
``bake_m``/``bake_n``  the LUT bake (both in one ``bake_luts`` call).
``shadow_depth``/``shadow_opacity``  light-space passes of ``effects.shadows``
             (``wgsl/shadow_deep.wgsl``, ``wgsl/shadow_opacity.wgsl``), before the camera pass;
             the hair pass reads them as bind group 2 (a dummy group when off).
``hair_oit``/``oit_composite``  transparent hair instead of ``hair`` (weighted blended OIT,
             ``wgsl/hair_oit.wgsl``, ``wgsl/oit_composite.wgsl``) when some strand alpha < 1.
             Encoding, the choice of OIT over sorting and its artefacts: ``shadows.py``.
Only the passes listed in ``plan.passes`` are encoded; an unknown pass name is an error.

Decisions
---------
- ``RenderResult.hdr`` is the resolved linear radiance **before** exposure (what the shaders
  computed; exposure is a display choice): ``image ≈ sRGB(2**exposure · hdr)``.
- Hair colour: the strand's per-point colour (``HairModel.point_colors()``, white unless the
  HAIR file has colours) multiplies the diffuse and ambient terms; the specular is coloured by
  σ_a only (RGB LUTs) or grey (single-channel LUTs: then colour comes from ``diffuse_color``).
- cos θ_d is the exact value from the angles, not the M LUT's filtered fourth channel.
- Vertex data are vertex buffers (48 bytes per point: position, tangent, colour, and the
  cross-section major axis of ``analytic.vertex_axes`` that the eccentric analytic path
  measures φ_h from). Strands are
  grouped into chunks whose vertex and index buffers each fit ``min(max-buffer-size,
  max-storage-buffer-binding-size)`` (so a later storage-buffer path has the same bound), one
  draw per chunk. A single strand larger than a chunk, or a model larger than
  ``max_total_bytes``, is a :class:`DeviceError` raised before any GPU allocation.
- Near/far planes come from the bounds of the hair (and the head when drawn).
- Hair models are cached by ``(HairSpec, scalp mesh)``; their GPU buffers by model identity;
  the head mesh by path; LUTs by ``bake_luts``'s own cache; pipelines by ``gpu.render_pipeline``.

Example
-------
>>> from marschner_wgpu.render import render_scene            # doctest: +SKIP
>>> result = render_scene("bundled-scene.toml", overrides=["render.width=256"])  # doctest: +SKIP
>>> result.image.shape, result.hdr.dtype                        # doctest: +SKIP
((512, 256, 4), dtype('float32'))
"""

from __future__ import annotations

import dataclasses
import os
import time
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from marschner_wgpu import gpu, wgsl

from marschner_wgpu.render import shadows as shadows
from marschner_wgpu.errors import DeviceError, RenderError
from marschner_wgpu.hair import HairModel
from marschner_wgpu.model.reference import LUT_VALUE_MAX

__all__ = [
    "FRAME_DTYPE",
    "LIGHT_DTYPE",
    "TONEMAP_DTYPE",
    "VERTEX_STRIDE",
    "RenderError",
    "RenderResult",
    "Renderer",
    "hair_vertex_data",
    "drawn_hair_bounds",
    "luts_from_arrays",
    "plan_for",
    "render_scene",
    "scene_hair_model",
]

#: HDR colour target format (linear radiance, clamps at 65504).
HDR_FORMAT = "rgba16float"
#: Depth target format.
DEPTH_FORMAT = "depth32float"
#: Output format (sRGB encoded in ``tonemap.wgsl``).
LDR_FORMAT = "rgba8unorm"
#: Bytes per hair vertex: position, tangent, colour, cross-section axis (float32x3 each).
VERTEX_STRIDE = 48
#: Default cap on the GPU memory of one hair model (vertex + index bytes, all chunks).
DEFAULT_MAX_TOTAL_BYTES = 2 * 1024**3
#: Passes the renderer knows.
KNOWN_PASSES = ("bake_m", "bake_n", "shadow_depth", "shadow_opacity", "head", "hair",
                "hair_oit", "oit_composite", "tonemap")
_MAX_LIGHTS = 8  # scene.MAX_LIGHTS; MW_MAX_LIGHTS in mw_hair_shading.wgsl

#: Host layout of ``struct MwLight`` (``wgsl/mw_hair_shading.wgsl``).
LIGHT_DTYPE = np.dtype({
    "names": ["vector", "kind", "radiance", "_pad0"],
    "formats": [("<f4", (3,)), "<u4", ("<f4", (3,)), "<f4"],
    "offsets": [0, 12, 16, 28],
    "itemsize": 32,
})
#: Host layout of ``struct MwFrame`` (``wgsl/mw_hair_shading.wgsl``).
FRAME_DTYPE = np.dtype({
    "names": ["view_proj", "model", "eye", "light_count", "diffuse_color", "diffuse_strength",
              "ambient_color", "head_ambient", "head_color", "_pad0"],
    "formats": [("<f4", (16,)), ("<f4", (16,)), ("<f4", (3,)), "<u4", ("<f4", (3,)), "<f4",
                ("<f4", (3,)), "<f4", ("<f4", (3,)), "<f4"],
    "offsets": [0, 64, 128, 140, 144, 156, 160, 172, 176, 188],
    "itemsize": 192,
})
#: Host layout of ``struct MwTonemap`` (``wgsl/tonemap.wgsl``).
TONEMAP_DTYPE = np.dtype({
    "names": ["exposure_scale", "_pad0", "_pad1", "_pad2"],
    "formats": ["<f4", "<f4", "<f4", "<f4"],
    "offsets": [0, 4, 8, 12],
    "itemsize": 16,
})


# --------------------------------------------------------------------------------------------
# Result


@dataclasses.dataclass(eq=False)
class RenderResult:
    """One rendered frame.

    Attributes
    ----------
    image : numpy.ndarray
        (H, W, 4) uint8, sRGB encoded after exposure; alpha 255.
    hdr : numpy.ndarray or None
        (H, W, 4) float32 linear radiance **before** exposure (MSAA resolved); None when the
        render was asked not to read it back.
    timings : dict of str to float
        Milliseconds: ``load`` (scene, hair and head), ``bake`` (LUT bake recording, 0 on a
        cache hit), ``encode`` (uniforms, buffers and command recording), ``gpu`` (submit to
        the end of the blocking readback), ``total``.
    plan : EffectPlan
        The plan the frame was rendered from.
    scene : Scene
    """

    image: np.ndarray
    hdr: np.ndarray | None
    timings: dict[str, float]
    plan: Any
    scene: Any
    stats: dict[str, int] = dataclasses.field(default_factory=dict)

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write :attr:`image` (PNG, or any format imageio picks from the suffix) atomically."""
        import imageio.v3 as iio

        from marschner_wgpu.files import atomic_write

        path = Path(path)
        with atomic_write(path) as tmp:
            iio.imwrite(tmp, self.image, extension=path.suffix or ".png")
        return path

    def save_hdr(self, path: str | os.PathLike[str]) -> Path:
        """Write :attr:`hdr` as a ``.npy`` file atomically."""
        if self.hdr is None:
            raise RenderError("this result has no HDR image (rendered with hdr=False)")
        from marschner_wgpu.files import atomic_write

        path = Path(path)
        with atomic_write(path) as tmp, open(tmp, "wb") as fh:
            np.save(fh, self.hdr)
        return path

    def _repr_png_(self) -> bytes:
        import imageio.v3 as iio

        return bytes(iio.imwrite("<bytes>", self.image, extension=".png"))


# --------------------------------------------------------------------------------------------
# Host-side data


def hair_vertex_data(model: HairModel) -> np.ndarray:
    """(N, 12) float32 vertex data of ``model``: position, unit tangent (root → tip), colour,
    unit cross-section major axis ⊥ tangent (:func:`marschner_wgpu.analytic.vertex_axes`).

    Raises
    ------
    RenderError
        A point or colour is not finite (a ``HairModel`` built normally cannot hold one, but
        the arrays are checked again here: a NaN vertex would poison whole pixels).
    """
    points = np.asarray(model.points, dtype=np.float32)
    colors = np.asarray(model.point_colors(), dtype=np.float32)
    for name, arr in (("points", points), ("colors", colors)):
        finite = np.isfinite(arr).all(axis=1) if arr.size else np.ones(0, bool)
        if not finite.all():
            bad = int(np.flatnonzero(~finite)[0])
            raise RenderError(f"hair {name}[{bad}] = {arr[bad].tolist()} is not finite: "
                              "expected finite coordinates for every point")
    from marschner_wgpu.hair.cross_section import vertex_axes

    out = np.empty((model.n_points, 12), dtype=np.float32)
    out[:, 0:3] = points
    out[:, 3:6] = model.tangents()
    out[:, 6:9] = colors
    out[:, 9:12] = vertex_axes(model)
    return out


def _strip_indices(counts: np.ndarray) -> np.ndarray:
    """Local line-strip indices of consecutive strands (each ≥ 2 points), restart between."""
    n = int(counts.sum())
    idx = np.arange(n, dtype=np.uint32)
    breaks = np.cumsum(counts.astype(np.int64))[:-1]
    return np.insert(idx, breaks, np.uint32(0xFFFFFFFF))


@dataclasses.dataclass(frozen=True)
class _Chunk:
    strand_lo: int
    strand_hi: int
    point_lo: int
    point_hi: int

    @property
    def vertex_bytes(self) -> int:
        return (self.point_hi - self.point_lo) * VERTEX_STRIDE

    @property
    def index_count(self) -> int:
        return (self.point_hi - self.point_lo) + (self.strand_hi - self.strand_lo) - 1


def _plan_chunks(counts: np.ndarray, chunk_bytes: int, max_total_bytes: int) -> list[_Chunk]:
    """Group strands into chunks whose vertex and index buffers fit ``chunk_bytes`` each.

    Raises DeviceError (before any allocation) when one strand cannot fit a chunk or when the
    whole model exceeds ``max_total_bytes``.
    """
    counts = counts.astype(np.int64)
    s = len(counts)
    if s == 0:
        return []
    # Per strand: vertex bytes and index bytes (points + one restart); a chunk's index buffer
    # has one restart fewer than strands, so the per-strand sum is an upper bound.
    vbytes = counts * VERTEX_STRIDE
    ibytes = (counts + 1) * 4
    total = int(vbytes.sum() + ibytes.sum())
    if total > max_total_bytes:
        raise DeviceError(
            f"the hair model needs {total / 2**20:.1f} MiB of vertex and index buffers "
            f"({s} strands, {int(counts.sum())} points, {VERTEX_STRIDE} bytes per point), more "
            f"than the renderer's limit of {max_total_bytes / 2**20:.1f} MiB: use fewer "
            "strands or segments")
    worst = int(np.argmax(np.maximum(vbytes, ibytes)))
    if max(int(vbytes[worst]), int(ibytes[worst])) > chunk_bytes:
        raise DeviceError(
            f"strand {worst} has {int(counts[worst])} points ({int(vbytes[worst])} bytes of "
            f"vertex data), more than one buffer may hold on this device ({chunk_bytes} bytes: "
            "min of max-buffer-size and max-storage-buffer-binding-size)")
    cum_v = np.concatenate([[0], np.cumsum(vbytes)])
    cum_i = np.concatenate([[0], np.cumsum(ibytes)])
    cum_p = np.concatenate([[0], np.cumsum(counts)])
    chunks = []
    lo = 0
    while lo < s:
        hi_v = int(np.searchsorted(cum_v, cum_v[lo] + chunk_bytes, side="right")) - 1
        hi_i = int(np.searchsorted(cum_i, cum_i[lo] + chunk_bytes, side="right")) - 1
        hi = max(lo + 1, min(hi_v, hi_i, s))
        chunks.append(_Chunk(lo, hi, int(cum_p[lo]), int(cum_p[hi])))
        lo = hi
    return chunks


def scene_hair_model(scene: Any) -> HairModel:
    """The hair model of ``scene`` (a ``Scene``), read or generated, uncached and without a
    device (:meth:`Renderer.load_hair` caches it)."""
    from marschner_wgpu import hair as hair_mod

    spec = scene.hair
    if spec.from_file:
        return hair_mod.read_hair(spec.file)
    return hair_mod.generate_hair(**spec.generator_kwargs(scene.head))


def drawn_hair_bounds(model: HairModel) -> tuple[np.ndarray, np.ndarray] | None:
    """float64 ``(lo, hi)`` of ``model`` (already ``drawable()``), None when it has no points."""
    if not model.n_points:
        return None
    lo, hi = model.bounds()
    return lo.astype(np.float64), hi.astype(np.float64)


def plan_for(scene: Any, hair_model: HairModel | None = None, *,
             shading: str | None = None) -> Any:
    """The effect plan :meth:`Renderer.render_hair` builds for ``scene`` (a ``Scene``) and
    ``hair_model`` (default: :func:`scene_hair_model`); needs no device (``render
    --explain --dry-run``).

    ``hair_bounds`` is the box of the drawn strands only, not the head's: the culled lobes
    shade hair fragments alone, which lie inside that box, so it is the tightest valid box for
    bounding point-light irradiance (adding the head could only loosen the bound).
    """
    if hair_model is None:
        hair_model = scene_hair_model(scene)
    hair_vertex_data_check(hair_model)
    model, _ = hair_model.drawable()
    return _plan_drawn(scene, model, shading)


def _plan_drawn(scene: Any, model: HairModel, shading: str | None = None) -> Any:
    """The one place the renderer builds a plan (``model`` is already ``drawable()``): what
    the plan learns from the hair model is added here, for render_hair and plan_for alike."""
    from marschner_wgpu.plan import build_plan
    from marschner_wgpu.render.shadows import strand_alpha_min

    return build_plan(scene, hair_bounds=drawn_hair_bounds(model), shading=shading,
                      strand_alpha_min=strand_alpha_min(model))


def luts_from_arrays(arrays: Mapping[str, np.ndarray], device: Any = None,
                     format: str = "rgba16float") -> Any:
    """Upload LUT arrays of the npz contract (``lut.bake_numpy``, ``lut.load_luts``) into GPU
    textures in the layout of ``wgsl/mw_lut.wgsl``; a fallback to :func:`bake.bake_luts` and
    a way for tests to render from reference-baked LUTs.

    Returns an object with ``m_texture``, ``n_texture``, ``m_view`` (2d), ``n_view``
    (2d-array), ``format``, ``rgb``, ``n_layers`` and ``n_axis`` (the arrays' optional
    ``n_axis``, default "cos_phi").
    """
    import wgpu

    from marschner_wgpu.lut import lut_n_axis

    if format not in ("rgba16float", "rgba32float"):
        raise ValueError(f"format = {format!r}: expected 'rgba16float' or 'rgba32float'")
    device = device if device is not None else gpu.get_device()
    m = np.asarray(arrays["M"], dtype=np.float64)
    n_r = np.asarray(arrays["N_R"], dtype=np.float64)
    n_tt = np.asarray(arrays["N_TT"], dtype=np.float64)
    n_trt = np.asarray(arrays["N_TRT"], dtype=np.float64)
    rgb = n_tt.shape[-1] == 3
    h_n, w_n = n_r.shape
    if rgb:
        layers = np.zeros((2, h_n, w_n, 4))
        layers[0, ..., 0] = n_r
        layers[0, ..., 1:4] = n_tt
        layers[1, ..., 0:3] = n_trt
    else:
        layers = np.zeros((1, h_n, w_n, 4))
        layers[0, ..., 0] = n_r
        layers[0, ..., 1] = n_tt[..., 0]
        layers[0, ..., 2] = n_trt[..., 0]
    dtype = np.float16 if format == "rgba16float" else np.float32
    bpt = 8 if format == "rgba16float" else 16
    usage = wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_DST | \
        wgpu.TextureUsage.COPY_SRC

    def upload(label: str, data: np.ndarray) -> Any:
        data = np.ascontiguousarray(np.minimum(data, LUT_VALUE_MAX).astype(dtype))
        nl, h, w, _ = data.shape
        tex = device.create_texture(label=label, size=(w, h, nl), format=format, usage=usage,
                                    dimension="2d", mip_level_count=1)
        device.queue.write_texture({"texture": tex, "mip_level": 0, "origin": (0, 0, 0)},
                                   data.tobytes(),
                                   {"offset": 0, "bytes_per_row": w * bpt, "rows_per_image": h},
                                   (w, h, nl))
        return tex

    m_tex = upload("lut_m (host)", m[None])
    n_tex = upload("lut_n (host)", layers)
    return _HostLuts(m_texture=m_tex, n_texture=n_tex, m_view=m_tex.create_view(dimension="2d"),
                     n_view=n_tex.create_view(dimension="2d-array"), format=format, rgb=rgb,
                     n_layers=len(layers), n_axis=lut_n_axis(dict(arrays)))


@dataclasses.dataclass(eq=False)
class _HostLuts:
    m_texture: Any
    n_texture: Any
    m_view: Any
    n_view: Any
    format: str
    rgb: bool
    n_layers: int
    n_axis: str = "cos_phi"


# --------------------------------------------------------------------------------------------
# The renderer


def _shader(name: str) -> tuple[str, Any]:
    src = wgsl.source(name)
    return src, gpu.shader_module(src, name)


def _constants_key(constants: Mapping[str, Any]) -> tuple:
    return tuple(sorted((str(k), v) for k, v in constants.items()))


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
            raise ValueError("device must be marschner_wgpu.gpu.get_device() (one device per "
                             "process), got another device")
        self.device = gpu.get_device()
        lim = gpu.limits()
        device_chunk = min(int(lim["max-buffer-size"]),
                           int(lim["max-storage-buffer-binding-size"]))
        self.chunk_bytes = device_chunk if max_chunk_bytes is None else min(
            int(max_chunk_bytes), device_chunk)
        if self.chunk_bytes < VERTEX_STRIDE * 2:
            raise ValueError(f"max_chunk_bytes = {max_chunk_bytes}: expected at least "
                             f"{VERTEX_STRIDE * 2}")
        self.max_total_bytes = int(max_total_bytes)
        self.luts_override = luts
        self._hair_models: OrderedDict[tuple, HairModel] = OrderedDict()
        self._hair_buffers: OrderedDict[int, tuple[HairModel, list]] = OrderedDict()
        self._heads: dict[tuple, tuple[Any, Any, int, np.ndarray, np.ndarray]] = {}
        self._targets: dict[tuple, dict[str, Any]] = {}
        self._lut_groups: dict[tuple, tuple[Any, Any]] = {}
        self._layouts: dict[tuple, Any] = {}
        self._dummy_luts: Any = None
        import wgpu

        u = wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST
        self._frame_buf = self.device.create_buffer(label="MwFrame", size=FRAME_DTYPE.itemsize,
                                                    usage=u)
        self._lights_buf = self.device.create_buffer(
            label="MwLights", size=LIGHT_DTYPE.itemsize * _MAX_LIGHTS, usage=u)
        self._tonemap_buf = self.device.create_buffer(
            label="MwTonemap", size=TONEMAP_DTYPE.itemsize, usage=u)
        from marschner_wgpu.bake import MARSCHNER_PARAMS_DTYPE

        self._material_buf = self.device.create_buffer(
            label="MwMarschnerParams (hair)", size=MARSCHNER_PARAMS_DTYPE.itemsize, usage=u)

    # ---- loading -----------------------------------------------------------------------

    def load_hair(self, scene: Any) -> HairModel:
        """The scene's hair model (read or generated once per ``HairSpec``)."""
        spec = scene.hair
        if spec.from_file:
            st = os.stat(spec.file)
            key: tuple = (spec, st.st_mtime_ns, st.st_size)
        else:
            key = (spec, scene.head.mesh if spec.scalp == "head" else None)
        model = self._hair_models.get(key)
        if model is None:
            model = scene_hair_model(scene)
            self._hair_models[key] = model
            while len(self._hair_models) > 4:
                self._hair_models.popitem(last=False)
        self._hair_models.move_to_end(key)
        return model

    def _head(self, path: Path) -> tuple[Any, Any, int, np.ndarray, np.ndarray]:
        st = os.stat(path)
        key = (Path(path), st.st_mtime_ns, st.st_size)
        entry = self._heads.get(key)
        if entry is None:
            import wgpu

            from marschner_wgpu.hair import load_head_mesh, vertex_normals

            mesh = load_head_mesh(path)
            v = np.asarray(mesh.vertices, dtype=np.float32)
            nrm = vertex_normals(mesh.vertices, mesh.faces).astype(np.float32)
            if not (np.isfinite(v).all() and np.isfinite(nrm).all()):
                raise RenderError(f"head mesh {path}: vertices or normals are not finite")
            data = np.ascontiguousarray(np.concatenate([v, nrm], axis=1))
            idx = np.ascontiguousarray(np.asarray(mesh.faces, dtype=np.uint32).reshape(-1))
            vb = self.device.create_buffer_with_data(label="head vertices", data=data.tobytes(),
                                                     usage=wgpu.BufferUsage.VERTEX)
            ib = self.device.create_buffer_with_data(label="head indices", data=idx.tobytes(),
                                                     usage=wgpu.BufferUsage.INDEX)
            entry = (vb, ib, int(idx.size), v.min(axis=0), v.max(axis=0))
            self._heads = {key: entry}  # one head at a time
        return entry

    def _hair_gpu(self, model: HairModel) -> list[tuple[Any, Any, int]]:
        """(vertex buffer, index buffer, index count) per chunk, cached by model identity."""
        hit = self._hair_buffers.get(id(model))
        if hit is not None and hit[0] is model:
            self._hair_buffers.move_to_end(id(model))
            return hit[1]
        import wgpu

        chunks = _plan_chunks(model.counts, self.chunk_bytes, self.max_total_bytes)
        data = hair_vertex_data(model)
        out = []
        for c in chunks:
            verts = np.ascontiguousarray(data[c.point_lo:c.point_hi])
            idx = _strip_indices(model.counts[c.strand_lo:c.strand_hi])
            vb = self.device.create_buffer_with_data(
                label=f"hair vertices [{c.strand_lo}:{c.strand_hi}]", data=verts.tobytes(),
                usage=wgpu.BufferUsage.VERTEX)
            ib = self.device.create_buffer_with_data(
                label=f"hair indices [{c.strand_lo}:{c.strand_hi}]", data=idx.tobytes(),
                usage=wgpu.BufferUsage.INDEX)
            out.append((vb, ib, int(idx.size)))
        self._hair_buffers[id(model)] = (model, out)
        while len(self._hair_buffers) > 4:
            self._hair_buffers.popitem(last=False)
        return out

    # ---- GPU objects -------------------------------------------------------------------

    def _targets_for(self, width: int, height: int, msaa: int) -> dict[str, Any]:
        key = (width, height, msaa)
        t = self._targets.get(key)
        if t is not None:
            return t
        import wgpu

        lim = gpu.limits()["max-texture-dimension-2d"]
        if width > lim or height > lim:
            raise DeviceError(f"image {width}×{height} exceeds the device's "
                              f"max-texture-dimension-2d = {lim}")
        tu = wgpu.TextureUsage
        dev = self.device
        resolved = dev.create_texture(label="hdr resolved", size=(width, height, 1),
                                      format=HDR_FORMAT,
                                      usage=tu.RENDER_ATTACHMENT | tu.TEXTURE_BINDING
                                      | tu.COPY_SRC)
        color = resolved if msaa == 1 else dev.create_texture(
            label="hdr msaa", size=(width, height, 1), format=HDR_FORMAT, sample_count=msaa,
            usage=tu.RENDER_ATTACHMENT)
        depth = dev.create_texture(label="depth", size=(width, height, 1), format=DEPTH_FORMAT,
                                   sample_count=msaa, usage=tu.RENDER_ATTACHMENT)
        ldr = dev.create_texture(label="ldr", size=(width, height, 1), format=LDR_FORMAT,
                                 usage=tu.RENDER_ATTACHMENT | tu.COPY_SRC)
        tonemap = self._tonemap_pipeline()
        group = dev.create_bind_group(label="tonemap", layout=tonemap.get_bind_group_layout(0),
                                      entries=[
            {"binding": 0, "resource": resolved.create_view()},
            {"binding": 1, "resource": {"buffer": self._tonemap_buf}},
        ])
        t = {"resolved": resolved, "resolved_view": resolved.create_view(),
             "color_view": color.create_view(), "depth_view": depth.create_view(),
             "ldr": ldr, "ldr_view": ldr.create_view(), "tonemap_group": group}
        self._targets = {key: t}  # keep one size: a turntable reuses it, a new size replaces it
        return t

    def _frame_layout(self) -> Any:
        key = ("frame",)
        if key not in self._layouts:
            import wgpu

            vis = wgpu.ShaderStage.VERTEX | wgpu.ShaderStage.FRAGMENT
            self._layouts[key] = self.device.create_bind_group_layout(
                label="MwFrame + MwLights", entries=[
                    {"binding": 0, "visibility": vis, "buffer": {"type": "uniform"}},
                    {"binding": 1, "visibility": vis, "buffer": {"type": "uniform"}},
                    {"binding": 2, "visibility": vis, "buffer": {"type": "uniform"}},
                ])
        return self._layouts[key]

    def _lut_layout(self, filterable: bool) -> Any:
        key = ("lut", filterable)
        if key not in self._layouts:
            import wgpu

            vis = wgpu.ShaderStage.VERTEX | wgpu.ShaderStage.FRAGMENT
            sample = "float" if filterable else "unfilterable-float"
            self._layouts[key] = self.device.create_bind_group_layout(
                label=f"LUTs ({sample})", entries=[
                    {"binding": 0, "visibility": vis,
                     "texture": {"sample_type": sample, "view_dimension": "2d"}},
                    {"binding": 1, "visibility": vis,
                     "texture": {"sample_type": sample, "view_dimension": "2d-array"}},
                    {"binding": 2, "visibility": vis,
                     "sampler": {"type": "filtering" if filterable else "non-filtering"}},
                ])
        return self._layouts[key]

    def _frame_group(self) -> Any:
        key = ("frame-group",)
        if key not in self._layouts:
            self._layouts[key] = self.device.create_bind_group(
                label="MwFrame + MwLights", layout=self._frame_layout(), entries=[
                    {"binding": 0, "resource": {"buffer": self._frame_buf}},
                    {"binding": 1, "resource": {"buffer": self._lights_buf}},
                    {"binding": 2, "resource": {"buffer": self._material_buf}},
                ])
        return self._layouts[key]

    def _hair_pipeline(self, constants: Mapping[str, Any], msaa: int, filterable: bool) -> Any:
        src, module = _shader("entry_hair_lines.wgsl")
        consts = {str(k): v for k, v in constants.items()}
        key = ("hair_lines", gpu.source_hash(src), _constants_key(consts), msaa, filterable)

        def factory(device: Any) -> Any:
            layout = device.create_pipeline_layout(
                label="hair", bind_group_layouts=[self._frame_layout(),
                                                  self._lut_layout(filterable),
                                                  shadows.hair_bind_group_layout(self)])
            return device.create_render_pipeline(
                label="hair_lines", layout=layout,
                vertex={"module": module, "entry_point": "vs_hair", "constants": consts,
                        "buffers": [{"array_stride": VERTEX_STRIDE, "step_mode": "vertex",
                                     "attributes": [
                                         {"format": "float32x3", "offset": 0,
                                          "shader_location": 0},
                                         {"format": "float32x3", "offset": 12,
                                          "shader_location": 1},
                                         {"format": "float32x3", "offset": 24,
                                          "shader_location": 2},
                                         {"format": "float32x3", "offset": 36,
                                          "shader_location": 3}]}]},
                primitive={"topology": "line-strip", "strip_index_format": "uint32"},
                depth_stencil={"format": DEPTH_FORMAT, "depth_write_enabled": True,
                               "depth_compare": "less"},
                multisample={"count": msaa},
                fragment={"module": module, "entry_point": "fs_hair", "constants": consts,
                          "targets": [{"format": HDR_FORMAT}]},
            )
        return gpu.render_pipeline(key, factory)

    def _head_pipeline(self, msaa: int) -> Any:
        src, module = _shader("entry_head_mesh.wgsl")
        key = ("head_mesh", gpu.source_hash(src), msaa)

        def factory(device: Any) -> Any:
            layout = device.create_pipeline_layout(label="head",
                                                   bind_group_layouts=[self._frame_layout()])
            return device.create_render_pipeline(
                label="head_mesh", layout=layout,
                vertex={"module": module, "entry_point": "vs_head",
                        "buffers": [{"array_stride": 24, "step_mode": "vertex", "attributes": [
                            {"format": "float32x3", "offset": 0, "shader_location": 0},
                            {"format": "float32x3", "offset": 12, "shader_location": 1}]}]},
                primitive={"topology": "triangle-list", "cull_mode": "none"},
                depth_stencil={"format": DEPTH_FORMAT, "depth_write_enabled": True,
                               "depth_compare": "less"},
                multisample={"count": msaa},
                fragment={"module": module, "entry_point": "fs_head",
                          "targets": [{"format": HDR_FORMAT}]},
            )
        return gpu.render_pipeline(key, factory)

    def _tonemap_pipeline(self) -> Any:
        src, module = _shader("entry_tonemap.wgsl")
        key = ("tonemap", gpu.source_hash(src))

        def factory(device: Any) -> Any:
            return device.create_render_pipeline(
                label="tonemap", layout="auto",
                vertex={"module": module, "entry_point": "vs_fullscreen", "buffers": []},
                primitive={"topology": "triangle-list"},
                fragment={"module": module, "entry_point": "fs_tonemap",
                          "targets": [{"format": LDR_FORMAT}]},
            )
        return gpu.render_pipeline(key, factory)

    def _dummy(self) -> Any:
        if self._dummy_luts is None:
            zeros = {"M": np.zeros((1, 1, 4)), "N_R": np.zeros((1, 1)),
                     "N_TT": np.zeros((1, 1, 1)), "N_TRT": np.zeros((1, 1, 1))}
            self._dummy_luts = luts_from_arrays(zeros, self.device, "rgba16float")
        return self._dummy_luts

    def _lut_group(self, luts: Any, lut_filter: str, filterable: bool) -> Any:
        key = (id(luts.m_texture), id(luts.n_texture), lut_filter, filterable)
        hit = self._lut_groups.get(key)
        if hit is not None and hit[0] is luts:
            return hit[1]
        mode = "linear" if lut_filter == "linear" else "nearest"
        sampler = self.device.create_sampler(
            label=f"lut sampler ({mode})", address_mode_u="clamp-to-edge",
            address_mode_v="clamp-to-edge", address_mode_w="clamp-to-edge",
            mag_filter=mode, min_filter=mode, mipmap_filter="nearest")
        group = self.device.create_bind_group(label="LUTs", layout=self._lut_layout(filterable),
                                              entries=[
            {"binding": 0, "resource": luts.m_view},
            {"binding": 1, "resource": luts.n_view},
            {"binding": 2, "resource": sampler},
        ])
        if len(self._lut_groups) > 8:
            self._lut_groups.clear()
        self._lut_groups[key] = (luts, group)
        return group

    # ---- rendering ---------------------------------------------------------------------

    def render(self, scene: Any, *, overrides: Mapping[str, Any] | Sequence[str] | None = None,
               hdr: bool = True, plan: Any = None) -> RenderResult:
        """Render a scene (path, dict or ``Scene``; ``overrides`` as ``load_scene``).

        ``plan`` replaces ``build_plan(scene)`` (benchmarks use ``build_plan(scene,
        shading="flat")``). ``hdr=False`` skips the HDR readback.
        """
        from marschner_wgpu.scene import load_scene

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
        from marschner_wgpu.scene import load_scene

        t0 = time.perf_counter()
        if not isinstance(scene, _scene_cls()):
            scene = load_scene(scene)
        hair_vertex_data_check(hair_model)  # before drawable(): NaN segments look "empty"
        model, _ = hair_model.drawable()
        bounds = drawn_hair_bounds(model)
        bounds_lo, bounds_hi = bounds if bounds is not None else (None, None)
        if plan is None:
            plan = _plan_drawn(scene, model)  # the same plan as plan_for()
        self._check_plan(plan)
        head = None
        if "head" in plan.passes:
            head = self._head(scene.head.mesh)
            lo, hi = head[3].astype(np.float64), head[4].astype(np.float64)
            bounds_lo = lo if bounds_lo is None else np.minimum(bounds_lo, lo)
            bounds_hi = hi if bounds_hi is None else np.maximum(bounds_hi, hi)
        load_ms = (time.perf_counter() - t0) * 1e3

        # LUTs
        t1 = time.perf_counter()
        filterable = plan.lut_filter == "linear"
        if filterable and plan.lut_format == "rgba32float" and \
                "float32-filterable" not in gpu.features():
            raise DeviceError("render.lut_format = 'rgba32float' with lut_filter = 'linear' "
                              "needs the wgpu feature 'float32-filterable', which this device "
                              "lacks: use lut_format = 'rgba16float' or lut_filter = 'nearest'")
        if "bake_m" in plan.passes or "bake_n" in plan.passes:
            luts = self.luts_override
            if luts is None:
                from marschner_wgpu.bake import bake_luts

                luts = bake_luts(plan.params, m_size=plan.lut_size, n_size=plan.lut_size,
                                 format=plan.lut_format, supersample=plan.supersample,
                                 lobes=plan.bake_lobes, n_axis=plan.n_axis)
            if getattr(luts, "n_axis", "cos_phi") != plan.n_axis:
                raise RenderError(f"the LUTs index N by {getattr(luts, 'n_axis', 'cos_phi')!r} "
                                  f"but render.n_axis = {plan.n_axis!r}: bake or load LUTs "
                                  "with the plan's N axis")
        else:
            luts = self._dummy()
        # Nearest sampling binds the LUTs as unfilterable (works for any float format).
        lut_filterable = filterable and (luts.format == "rgba16float"
                                         or "float32-filterable" in gpu.features())
        bake_ms = (time.perf_counter() - t1) * 1e3

        # Uniforms, buffers, commands
        t2 = time.perf_counter()
        r = scene.render
        w, h, msaa = r.width, r.height, plan.msaa
        targets = self._targets_for(w, h, msaa)
        planes: dict[str, Any] = {}
        if bounds_lo is not None:
            planes["bounds"] = (bounds_lo, bounds_hi)
        self._write_uniforms(scene, plan, planes)
        oit = "hair_oit" in plan.passes
        chunks = self._hair_gpu(model) if (("hair" in plan.passes or oit)
                                           and model.n_points) else []

        encoder = self.device.create_command_encoder(label="render")
        shadow_group = shadows.encode_shadows(  # the plan's shadow passes, or a dummy group
            self, encoder, plan, scene, model, chunks, head,
            None if bounds_lo is None else (bounds_lo, bounds_hi))
        bg = scene.render.background
        color_att: dict[str, Any] = {
            "view": targets["color_view"], "load_op": "clear", "store_op": "store",
            "clear_value": (float(bg[0]), float(bg[1]), float(bg[2]), 1.0)}
        if msaa > 1:
            color_att["resolve_target"] = targets["resolved_view"]
            color_att["store_op"] = "discard"
        rpass = encoder.begin_render_pass(
            label="head + hair", color_attachments=[color_att],
            depth_stencil_attachment={"view": targets["depth_view"], "depth_clear_value": 1.0,
                                      "depth_load_op": "clear",
                                      "depth_store_op": "store" if oit else "discard"})
        if head is not None:
            rpass.set_pipeline(self._head_pipeline(msaa))
            rpass.set_bind_group(0, self._frame_group())
            gpu.draw_indexed(rpass, [head[0]], head[1], head[2])
        if chunks and not oit:
            rpass.set_pipeline(self._hair_pipeline(plan.constants["hair"], msaa, lut_filterable))
            rpass.set_bind_group(0, self._frame_group())
            rpass.set_bind_group(1, self._lut_group(luts, plan.lut_filter, lut_filterable))
            rpass.set_bind_group(2, shadow_group)
            for vb, ib, n in chunks:
                gpu.draw_indexed(rpass, [vb], ib, n)
        rpass.end()
        if oit:  # transparent hair: weighted blended OIT over the opaque image (shadows.py)
            shadows.encode_oit(self, encoder, plan, scene, model, targets, chunks, (
                self._frame_group(), self._lut_group(luts, plan.lut_filter, lut_filterable),
                shadow_group), lut_filterable)
        tpass = encoder.begin_render_pass(label="tonemap", color_attachments=[{
            "view": targets["ldr_view"], "load_op": "clear", "store_op": "store",
            "clear_value": (0.0, 0.0, 0.0, 0.0)}])
        tpass.set_pipeline(self._tonemap_pipeline())
        tpass.set_bind_group(0, targets["tonemap_group"])
        gpu.draw(tpass, 3)
        tpass.end()
        command_buffer = encoder.finish()
        encode_ms = (time.perf_counter() - t2) * 1e3

        t3 = time.perf_counter()
        gpu.submit(command_buffer)
        image = gpu.read_texture(targets["ldr"])
        hdr_img = gpu.read_texture(targets["resolved"]) if hdr else None
        gpu_ms = (time.perf_counter() - t3) * 1e3
        if hdr_img is not None and not np.isfinite(hdr_img).all():
            bad = int(np.count_nonzero(~np.isfinite(hdr_img)))
            raise RenderError(f"the render produced {bad} non-finite HDR values: this is a "
                              "renderer bug (every shading term is guarded); please report it")
        timings = {"load": load_ms, "bake": bake_ms, "encode": encode_ms, "gpu": gpu_ms,
                   "total": (time.perf_counter() - t0) * 1e3}
        return RenderResult(image=image, hdr=hdr_img, timings=timings, plan=plan, scene=scene,
                            stats={"chunks": len(chunks), "strands": model.n_strands})

    # ---- helpers -----------------------------------------------------------------------

    @staticmethod
    def _check_plan(plan: Any) -> None:
        unknown = [p for p in plan.passes if p not in KNOWN_PASSES]
        if unknown:
            raise RenderError(f"the effect plan has pass(es) {unknown} this renderer does not "
                              f"implement: expected a subset of {list(KNOWN_PASSES)}")
        if "tonemap" not in plan.passes:
            raise RenderError(f"the effect plan has no 'tonemap' pass ({list(plan.passes)}): "
                              "the renderer's output image is the tonemap pass's target")
        hair = plan.constants.get("hair", {})
        if plan.shading_rate == "vertex" and not hair.get("MW_PER_VERTEX", False):
            raise RenderError("render.shading_rate = 'vertex' needs the hair constant "
                              "MW_PER_VERTEX, which the effect plan does not set: use "
                              "'fragment'")
        if int(hair.get("MW_LIGHT_COUNT", 0)) > _MAX_LIGHTS:
            raise RenderError(f"MW_LIGHT_COUNT = {hair['MW_LIGHT_COUNT']} exceeds "
                              f"{_MAX_LIGHTS} lights")

    def _write_uniforms(self, scene: Any, plan: Any, planes: Mapping[str, Any]) -> None:
        r = scene.render
        cam = scene.camera
        frame = np.zeros(1, dtype=FRAME_DTYPE)
        frame["view_proj"] = cam.view_proj_for_wgsl(r.width, r.height, **planes).reshape(16)
        frame["model"] = np.eye(4, dtype=np.float32).reshape(16)
        frame["eye"] = cam.eye
        frame["light_count"] = len(scene.lights)
        m = scene.material
        frame["diffuse_color"] = m.diffuse_color
        frame["diffuse_strength"] = m.diffuse_strength
        frame["ambient_color"] = m.ambient_color
        frame["head_ambient"] = 1.0 if plan.ambient else 0.0
        frame["head_color"] = scene.head.color
        lights = np.zeros(_MAX_LIGHTS, dtype=LIGHT_DTYPE)
        for i, light in enumerate(scene.lights):
            if light.type == "directional":
                lights[i]["vector"] = light.to_light()
                lights[i]["kind"] = 0
            else:
                lights[i]["vector"] = light.position
                lights[i]["kind"] = 1
            lights[i]["radiance"] = np.asarray(light.color) * light.intensity
        tone = np.zeros(1, dtype=TONEMAP_DTYPE)
        tone["exposure_scale"] = r.exposure_scale
        q = self.device.queue
        q.write_buffer(self._frame_buf, 0, frame.tobytes())
        q.write_buffer(self._lights_buf, 0, lights.tobytes())
        q.write_buffer(self._tonemap_buf, 0, tone.tobytes())
        from marschner_wgpu.bake import marschner_params_array

        q.write_buffer(self._material_buf, 0, marschner_params_array(plan.params).tobytes())


def hair_vertex_data_check(model: HairModel) -> None:
    """Raise :class:`RenderError` if a point of ``model`` is not finite (cheap)."""
    pts = np.asarray(model.points)
    if pts.size and not np.isfinite(pts).all():
        bad = int(np.flatnonzero(~np.isfinite(pts).all(axis=1))[0])
        raise RenderError(f"hair points[{bad}] = {pts[bad].tolist()} is not finite: expected "
                          "finite coordinates for every point")


def _scene_cls() -> type:
    from marschner_wgpu.scene import Scene

    return Scene


_default_renderer: Renderer | None = None


def default_renderer() -> Renderer:
    """The process's shared :class:`Renderer` (created on first use)."""
    global _default_renderer
    if _default_renderer is None:
        _default_renderer = Renderer()
    return _default_renderer


def render_scene(scene: Any = None, *, overrides: Mapping[str, Any] | Sequence[str] | None = None,
                 hdr: bool = True) -> RenderResult:
    """Render ``scene`` (path, dict or ``Scene``; None: the bundled default scene) with the
    shared :func:`default_renderer`."""
    from marschner_wgpu.scene import default_scene_path

    return default_renderer().render(scene if scene is not None else default_scene_path(),
                                     overrides=overrides, hdr=hdr)
