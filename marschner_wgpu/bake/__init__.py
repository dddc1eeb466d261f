"""GPU bake of the Marschner lookup textures (WGSL compute, ``entry_bake_m.wgsl`` and
``entry_bake_n.wgsl``, recorded by :class:`marschner_wgpu.passes.lut_bake.LutBakePass`),
matching the float64 NumPy bake :func:`marschner_wgpu.lut.bake_numpy`.

One call of :func:`bake_luts` records two dispatches (M, then N; a third, ``bake_dual``,
with ``dual=True``: the dual-scattering table ``lut_dual``, ``docs/lut-format.md``) into one
compute pass, one buffer-to-texture copy per texture and one submit; nothing waits for the
GPU until a readback (:meth:`Luts.to_numpy`). The shaders write texel bytes of the
requested format (rgba16float via ``pack2x16float`` or rgba32float) into a staging buffer
that is copied into the LUT texture:
a storage texture's format is fixed by its WGSL type, and this keeps one plain WGSL file per
LUT (see ``wgsl/bind_bake.wgsl`` and ``docs/lut-format.md``).

Caches
------
- Results: a bake is cached by (``params.content_hash``, sizes, format, supersample, lobes,
  N axis, dual table size or 0; a dual-only bake, ``mn=False``, keys its sizes as 0);
  a second identical request returns the same :class:`Luts` and records no GPU work
  (``gpu.stats.dispatches`` does not move). The cache holds the last :data:`CACHE_SIZE` bakes.
- Pipelines: :func:`marschner_wgpu.gpu.compute_pipeline` caches them by (source, entry point,
  constants). Each distinct constant set (size, modes, lobes, supersample, format) pays
  lavapipe's first-use compile (100–300 ms): :func:`warm_up` pays it ahead of time.

The GPU texture layout is in ``docs/lut-format.md`` and in ``wgsl/mw_lut.wgsl`` (the shader-side
readers); :meth:`Luts.to_numpy` turns it back into the arrays of the npz contract.
"""

from __future__ import annotations

import collections
import threading
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from marschner_wgpu import gpu, lut, vocabulary
from marschner_wgpu.errors import ArgumentError
from marschner_wgpu.gpu.structs import MARSCHNER_PARAMS_DTYPE
from marschner_wgpu.gpu.uniforms import marschner_params_array
from marschner_wgpu.model import dual as dual_model
from marschner_wgpu.model.params import MarschnerParams
from marschner_wgpu.passes.lut_bake import (
    BYTES_PER_TEXEL,
    WORKGROUP_SIZE,
    BakeRequest,
    LutBakePass,
    n_layers,
)

__all__ = [
    "CACHE_SIZE",
    "FORMATS",
    "LOBES",
    "MARSCHNER_PARAMS_DTYPE",
    "WORKGROUP_SIZE",
    "Luts",
    "bake_luts",
    "bake_uncached",
    "check_args",
    "clear_cache",
    "marschner_params_array",
    "wait_until_baked",
    "warm_up",
]

#: LUT texture formats (``vocabulary.LUT_FORMATS``). rgba16float is filterable in core
#: WebGPU; rgba32float needs the ``float32-filterable`` feature for linear filtering.
FORMATS = vocabulary.LUT_FORMATS
#: Lobe names, in channel order (``vocabulary.LOBES``).
LOBES = vocabulary.LOBES
#: Number of bakes the result cache keeps (least recently used dropped first).
CACHE_SIZE = 16
#: Largest supersampling factor k (``vocabulary.SUPERSAMPLE_MAX``).
SUPERSAMPLE_MAX = vocabulary.SUPERSAMPLE_MAX

@dataclass(eq=False)
class Luts:
    """A baked LUT pair on the GPU (layout: ``docs/lut-format.md``).

    Attributes
    ----------
    m_texture, n_texture : GPUTexture
        ``lut_m`` (W_m × H_m, one layer) and ``lut_n`` (W_n × H_n, :attr:`n_layers` layers).
        Usage TEXTURE_BINDING | COPY_SRC | COPY_DST.
    m_view, n_view : GPUTextureView
        ``texture_2d<f32>`` and ``texture_2d_array<f32>`` views (the array view even for one
        layer, as ``mw_sample_n`` expects).
    params : MarschnerParams
    key : tuple
        The cache key (content hash, m_size, n_size, format, supersample, lobes, n_axis,
        dual table size or 0).
    format : str
        ``"rgba16float"`` or ``"rgba32float"``.
    n_axis : str
        First axis of ``lut_n``: ``"phi"`` (φ = π·i/(W_n − 1); sample with
        ``mw_sample_n_phi``; the default, ``vocabulary.DEFAULT_N_AXIS``) or ``"cos_phi"``
        (cos φ = −1 + 2i/(W_n − 1)); docs/lut-format.md, format version 2.
    dual_texture, dual_view : GPUTexture, GPUTextureView or None
        ``lut_dual`` (:attr:`dual_size` × 9 rows, ``mw_dual.wgsl``) when baked with
        ``dual=True``, else None.
    mn : bool
        False for a dual-only bake (``bake_luts(..., dual=True, mn=False)``, the analytic
        path with multiple scattering): ``m_texture`` and ``n_texture`` are then
        ``LUT_SIZE_MIN``² placeholders of zeros (bound, never sampled), and
        :meth:`to_numpy` refuses.
    """

    params: MarschnerParams
    key: tuple
    format: str
    m_size: int
    n_size: int
    supersample: int
    lobes: tuple[str, ...]
    m_texture: Any
    n_texture: Any
    m_view: Any
    n_view: Any
    n_axis: str = vocabulary.DEFAULT_N_AXIS
    dual_texture: Any = None
    dual_view: Any = None
    dual_size: int = 0
    mn: bool = True
    _arrays: dict[str, np.ndarray] | None = field(default=None, repr=False)

    @property
    def rgb(self) -> bool:
        """True when σ_a is RGB (N_TT and N_TRT have three channels)."""
        return self.params.rgb

    @property
    def n_layers(self) -> int:
        """Layers of ``n_texture``: 2 for RGB σ_a with TRT enabled, else 1."""
        return n_layers(self.params.rgb, self.lobes)

    def to_numpy(self) -> dict[str, np.ndarray]:
        """The arrays of the npz contract (:mod:`marschner_wgpu.lut`), read back once and cached.

        N arrays are reassembled from the texture layout; a disabled lobe's arrays hold 0.
        Returns the same dict on every call: copy it before modifying. ``ArgumentError`` for a
        dual-only bake (``mn=False``), which has no M and N to read.
        """
        if not self.mn:
            raise ArgumentError("these Luts hold lut_dual only (bake_luts(..., mn=False)): "
                                "there are no M and N LUTs to read back or save; bake with "
                                "mn=True (the default) for the arrays of the npz contract")
        if self._arrays is None:
            self._arrays = self._read_back()
        return self._arrays

    def _read_back(self) -> dict[str, np.ndarray]:
        m = gpu.read_texture(self.m_texture, (self.m_size, self.m_size), self.format)
        n = gpu.read_texture(self.n_texture, (self.n_size, self.n_size, self.n_layers),
                             self.format)
        l0 = n[0]
        if self.rgb:
            n_tt = l0[..., 1:4]
            n_trt = n[1][..., 0:3] if self.n_layers > 1 else np.zeros_like(n_tt)
        else:
            n_tt = l0[..., 1:2]
            n_trt = l0[..., 2:3]
        f32 = np.float32
        if self.dual_texture is not None:
            rows = len(dual_model.DUAL_ROWS)
            extra_dual = {"dual": np.ascontiguousarray(gpu.read_texture(
                self.dual_texture, (self.dual_size, rows), self.format), dtype=f32),
                "dual_theta": dual_model.dual_texel_centers(self.dual_size).astype(f32)}
        else:
            extra_dual = {}
        phi_axis = self.n_axis == "phi"
        cos_phi = (np.cos(lut.texel_centers_phi(self.n_size)) if phi_axis
                   else lut.texel_centers_signed(self.n_size))
        extra = {"phi": lut.texel_centers_phi(self.n_size).astype(f32)} if phi_axis else {}
        return {
            "theta_i": lut.texel_centers_theta(self.m_size).astype(f32),
            "theta_r": lut.texel_centers_theta(self.m_size).astype(f32),
            "M": np.ascontiguousarray(m, dtype=f32),
            "cos_phi": cos_phi.astype(f32),
            **extra,
            "cos_theta_d": lut.texel_centers_unsigned(self.n_size).astype(f32),
            "N_R": np.ascontiguousarray(l0[..., 0], dtype=f32),
            "N_TT": np.ascontiguousarray(n_tt, dtype=f32),
            "N_TRT": np.ascontiguousarray(n_trt, dtype=f32),
            "params_json": np.array(self.params.to_json()),
            "format_version": np.array(lut.FORMAT_VERSION, dtype=np.int32),
            "n_axis": np.array(self.n_axis),
            **extra_dual,
        }

    def save(self, path: Any) -> Any:
        """Write :meth:`to_numpy` as a LUT ``.npz`` (:func:`lut.save_luts`); returns the path."""
        return lut.save_luts(path, self.to_numpy(), self.params)


_cache: collections.OrderedDict[tuple, Luts] = collections.OrderedDict()
#: Guards ``_cache`` and is held across a cache miss's bake, so that threads asking for the
#: same LUTs at once bake them once (a bake only records and submits: it does not wait).
_cache_lock = threading.RLock()


def clear_cache() -> None:
    """Forget every cached bake (textures are released once no one else holds them)."""
    with _cache_lock:
        _cache.clear()


_check_lobes = vocabulary.check_lobes  # distinct names from LOBES, in canonical order


def check_args(params: Any, m_size: Any, n_size: Any, format: Any, supersample: Any,
                lobes: Any) -> tuple[int, int, str, int, tuple[str, ...]]:
    """The bake's arguments, validated and normalised; ``ArgumentError`` names a bad one."""
    if not isinstance(params, MarschnerParams):
        raise ArgumentError(f"params must be a MarschnerParams, got {type(params).__name__}")
    m = vocabulary.check_lut_size("m_size", m_size)
    n = vocabulary.check_lut_size("n_size", n_size)
    fmt = vocabulary.check_lut_format(format)
    k = vocabulary.check_supersample(supersample)
    return m, n, fmt, k, _check_lobes(lobes)


def bake_uncached(params: MarschnerParams, m_size: int, n_size: int, fmt: str,
                  supersample: int, lobes: tuple[str, ...], key: tuple,
                  workgroup: tuple[int, int] = WORKGROUP_SIZE,
                  which: str = "MN", n_axis: str = vocabulary.DEFAULT_N_AXIS,
                  dual_size: int = 0) -> Luts:
    """Record the bake with :class:`LutBakePass` and submit it, bypassing the cache; arguments
    already checked by :func:`check_args` (benchmarks: ``which`` = "M" or "N" bakes one LUT,
    leaving the other texture uninitialised; "" bakes neither, a dual-only bake)."""
    req = BakeRequest(params, m_size, n_size, fmt, supersample, lobes, n_axis, workgroup, which,
                      dual_size)
    encoder = gpu.get_device().create_command_encoder(label="lut bake")
    rec = LutBakePass().encode(encoder, req)
    gpu.submit(encoder.finish())
    # The staging and uniform buffers (rec.buffers) are released when garbage-collected; wgpu
    # keeps them alive until the submitted work has finished (only destroy() is unsafe).
    m_tex, n_tex = rec.m_texture, rec.n_texture
    return Luts(params=params, key=key, format=fmt, m_size=m_size, n_size=n_size,
                supersample=supersample, lobes=lobes, m_texture=m_tex, n_texture=n_tex,
                m_view=m_tex.create_view(dimension="2d"),
                n_view=n_tex.create_view(dimension="2d-array"), n_axis=n_axis,
                dual_texture=rec.dual_texture, dual_size=dual_size,
                dual_view=(rec.dual_texture.create_view(dimension="2d")
                           if rec.dual_texture is not None else None), mn=bool(which))


def bake_luts(params: MarschnerParams, m_size: int = vocabulary.DEFAULT_LUT_SIZE,
              n_size: int = vocabulary.DEFAULT_LUT_SIZE,
              format: str = vocabulary.DEFAULT_LUT_FORMAT, supersample: int = 1,
              device: Any = None, lobes: Iterable[str] = LOBES, *, cache: bool = True,
              n_axis: str = vocabulary.DEFAULT_N_AXIS, dual: bool = False,
              mn: bool = True) -> Luts:
    """Bake (or fetch from the cache) the M and N LUTs of ``params`` on the GPU, and with
    ``dual`` the dual-scattering table ``lut_dual``.

    Parameters
    ----------
    params : MarschnerParams
    m_size, n_size : int
        Texels per axis of ``lut_m`` (W_m = H_m) and ``lut_n`` (W_n = H_n), 16 … 2048.
    format : {"rgba16float", "rgba32float"}
        Texture format of both LUTs. Values are clamped to 65504 (``LUT_VALUE_MAX``) in both.
    supersample : int
        k = 1 … 8: N_TT and N_TRT averaged over k×k sub-texel samples (as
        :func:`lut.bake_n_numpy`); N_R and M are always point-sampled.
    device : GPUDevice, optional
        Must be ``gpu.get_device()`` when given (the package keeps one device per process).
    lobes : iterable of {"R", "TT", "TRT"}
        Lobes to bake; the channels of the others hold 0, and with RGB σ_a and no TRT the N
        texture has one layer.
    cache : bool
        False bakes again even when an identical bake is cached (benchmarks); the result
        still replaces the cache entry.
    n_axis : {"phi", "cos_phi"}
        First axis of ``lut_n``: φ/π (texel centres φ_i = π·i/(W_n − 1); the default, as for
        scenes' ``render.n_axis``) or cos φ, as :func:`lut.bake_n_numpy`; part of the cache
        key.
    dual : bool
        Also bake ``lut_dual`` (``dual.DUAL_SIZE`` θ texels, ``entry_bake_dual.wgsl``; the
        plan's ``bake_dual`` pass); part of the cache key.
    mn : bool
        False (with ``dual``) bakes ``lut_dual`` alone: no M or N dispatch, ``m_texture`` and
        ``n_texture`` ``LUT_SIZE_MIN``² placeholders of zeros, sizes, supersample and lobes
        ignored (the analytic path with multiple scattering, which samples no M/N LUT).

    Returns
    -------
    Luts
        GPU textures and views; :meth:`Luts.to_numpy` reads them back.

    Raises
    ------
    ArgumentError
        A size, format, supersample, lobe name or N axis out of range, ``mn=False`` without
        ``dual``, or a foreign device (``ArgumentError`` is a ``MarschnerError`` and a
        ``ValueError``).
    """
    m, n, fmt, k, lob = check_args(params, m_size, n_size, format, supersample, lobes)
    axis = lut.check_n_axis(n_axis)
    if device is not None and device is not gpu.get_device():
        raise ArgumentError("device must be marschner_wgpu.gpu.get_device() (one device per "
                         "process; pipelines and textures live on it), got another device")
    dual_size = dual_model.DUAL_SIZE if dual else 0
    if not mn:
        if not dual:
            raise ArgumentError("bake_luts(mn=False) bakes the dual table alone: expected "
                                "dual=True with it (mn=False, dual=False would bake nothing)")
        m = n = vocabulary.LUT_SIZE_MIN  # placeholders, never sampled
        k, lob = 1, ()
    which = "MN" if mn else ""
    # a dual-only bake's sizes are keyed as 0: no M/N bake of any size is the same entry
    key = (params.content_hash, m if mn else 0, n if mn else 0, fmt, k, lob, axis, dual_size)
    with _cache_lock:
        if cache and key in _cache:
            _cache.move_to_end(key)
            return _cache[key]
        result = bake_uncached(params, m, n, fmt, k, lob, key, n_axis=axis,
                               dual_size=dual_size, which=which)
        _cache[key] = result
        _cache.move_to_end(key)
        while len(_cache) > CACHE_SIZE:
            _cache.popitem(last=False)
        return result


def warm_up(params: MarschnerParams | None = None,
            m_size: int = vocabulary.DEFAULT_LUT_SIZE,
            n_size: int = vocabulary.DEFAULT_LUT_SIZE,
            format: str = vocabulary.DEFAULT_LUT_FORMAT, supersample: int = 1,
            lobes: Iterable[str] = LOBES, n_axis: str = vocabulary.DEFAULT_N_AXIS) -> None:
    """Create the pipelines of this configuration and run one bake to completion, so that
    lavapipe's first-use shader compile is not part of a later timing. The result is not
    cached."""
    params = params if params is not None else MarschnerParams()
    m, n, fmt, k, lob = check_args(params, m_size, n_size, format, supersample, lobes)
    axis = lut.check_n_axis(n_axis)
    luts = bake_uncached(params, m, n, fmt, k, lob, key=("warm-up",), n_axis=axis)
    wait_until_baked(luts)


def wait_until_baked(luts: Luts) -> None:
    """Block until the GPU has finished ``luts``: a one-texel readback of ``n_texture``.
    Both copies were recorded in one command buffer, and a readback completes only after
    every earlier submission, so one texel of either texture is enough."""
    gpu.get_device().queue.read_texture(
        {"texture": luts.n_texture, "mip_level": 0, "origin": (0, 0, 0)},
        {"offset": 0, "bytes_per_row": BYTES_PER_TEXEL[luts.format], "rows_per_image": 1},
        (1, 1, 1))
