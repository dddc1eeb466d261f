"""GPU bake of the Marschner lookup textures (WGSL compute, ``wgsl/bake_m.wgsl`` and
``wgsl/bake_n.wgsl``), matching the float64 NumPy bake :func:`marschner_wgpu.lut.bake_numpy`.

One call of :func:`bake_luts` records two dispatches (M, then N) into one compute pass, two
buffer-to-texture copies and one submit; nothing waits for the GPU until a readback
(:meth:`Luts.to_numpy`). The shaders write texel bytes of the requested format (rgba16float via
``pack2x16float`` or rgba32float) into a staging buffer that is copied into the LUT texture:
a storage texture's format is fixed by its WGSL type, and this keeps one plain WGSL file per
LUT (see ``wgsl/bake_common.wgsl`` and ``docs/lut-format.md``).

Caches
------
- Results: a bake is cached by (``params.content_hash``, sizes, format, supersample, lobes,
  N axis);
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
import functools
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from marschner_wgpu import gpu, lut, wgsl
from marschner_wgpu.model.params import MarschnerParams

__all__ = [
    "CACHE_SIZE",
    "FORMATS",
    "LOBES",
    "MARSCHNER_PARAMS_DTYPE",
    "WORKGROUP_SIZE",
    "Luts",
    "bake_luts",
    "clear_cache",
    "marschner_params_array",
    "warm_up",
]

#: LUT texture formats. rgba16float is filterable in core WebGPU; rgba32float needs the
#: ``float32-filterable`` feature for linear filtering.
FORMATS = ("rgba16float", "rgba32float")
#: Lobe names, in channel order.
LOBES = ("R", "TT", "TRT")
#: Workgroup size (MW_WG_X, MW_WG_Y) of both bake shaders. On lavapipe 8×8, 16×4, 32×2 and
#: 64×1 measured within run-to-run noise of each other (``marschner-wgpu bench bake
#: --workgroup WxH`` compares them); 8×8 keeps neighbouring texels of both axes together.
WORKGROUP_SIZE = (8, 8)
#: Number of bakes the result cache keeps (least recently used dropped first).
CACHE_SIZE = 16
SUPERSAMPLE_MAX = 8

#: Host layout of ``struct MwMarschnerParams`` (``wgsl/mw_marschner.wgsl``): 16-byte rows,
#: named padding. One layout for the bake uniform (``bake_common.wgsl``, which ignores
#: ``eccentricity``) and the hair passes' material uniform (``hair_lines.wgsl``, read by the
#: analytic path). ``tests/test_uniform_layout.py`` parses the WGSL struct and compares.
MARSCHNER_PARAMS_DTYPE = np.dtype({
    "names": ["sigma_a", "eta", "alpha", "glint_scale", "beta", "caustic_width",
              "caustic_fade", "caustic_limit", "eccentricity", "_pad0"],
    "formats": [("<f4", (3,)), "<f4", ("<f4", (3,)), "<f4", ("<f4", (3,)), "<f4",
                "<f4", "<f4", "<f4", "<f4"],
    "offsets": [0, 12, 16, 28, 32, 44, 48, 52, 56, 60],
    "itemsize": 64,
})

_BYTES_PER_TEXEL = {"rgba16float": 8, "rgba32float": 16}
_COPY_ROW_ALIGN = 256  # bytes_per_row of copy_buffer_to_texture must be a multiple of 256


def marschner_params_array(params: MarschnerParams) -> np.ndarray:
    """The ``MwMarschnerParams`` uniform of ``params`` (shape (1,),
    :data:`MARSCHNER_PARAMS_DTYPE`): the bake's and the hair passes' uniform."""
    a = np.zeros(1, dtype=MARSCHNER_PARAMS_DTYPE)
    a["sigma_a"] = params.sigma_a_rgb
    a["eta"] = params.eta
    a["alpha"] = params.alphas_rad
    a["glint_scale"] = params.glint_scale
    a["beta"] = params.betas_rad
    a["caustic_width"] = params.caustic_width_rad
    a["caustic_fade"] = params.caustic_fade
    a["caustic_limit"] = params.caustic_limit
    a["eccentricity"] = params.eccentricity
    return a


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
        The cache key (content hash, m_size, n_size, format, supersample, lobes, n_axis).
    format : str
        ``"rgba16float"`` or ``"rgba32float"``.
    n_axis : str
        First axis of ``lut_n``: ``"cos_phi"`` (cos φ = −1 + (2i + 1)/W_n) or ``"phi"``
        (φ = π(i + ½)/W_n; sample with ``mw_sample_n_phi``).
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
    n_axis: str = "cos_phi"
    _arrays: dict[str, np.ndarray] | None = field(default=None, repr=False)

    @property
    def rgb(self) -> bool:
        """True when σ_a is RGB (N_TT and N_TRT have three channels)."""
        return self.params.rgb

    @property
    def n_layers(self) -> int:
        """Layers of ``n_texture``: 2 for RGB σ_a with TRT enabled, else 1."""
        return _n_layers(self.params.rgb, self.lobes)

    def to_numpy(self) -> dict[str, np.ndarray]:
        """The arrays of the npz contract (``lut.py``), read back once and cached.

        N arrays are reassembled from the texture layout; a disabled lobe's arrays hold 0.
        Returns the same dict on every call: copy it before modifying.
        """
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
        phi_axis = self.n_axis == "phi"
        cos_phi = (np.cos(lut.texel_centers_phi(self.n_size)) if phi_axis
                   else lut.texel_centers_signed(self.n_size))
        extra = {"phi": lut.texel_centers_phi(self.n_size).astype(f32)} if phi_axis else {}
        return {
            "sin_theta_i": lut.texel_centers_signed(self.m_size).astype(f32),
            "sin_theta_r": lut.texel_centers_signed(self.m_size).astype(f32),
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
        }

    def save(self, path: Any) -> Any:
        """Write :meth:`to_numpy` as a LUT ``.npz`` (:func:`lut.save_luts`); returns the path."""
        return lut.save_luts(path, self.to_numpy(), self.params)


_cache: collections.OrderedDict[tuple, Luts] = collections.OrderedDict()


def clear_cache() -> None:
    """Forget every cached bake (textures are released once no one else holds them)."""
    _cache.clear()


def _n_layers(rgb: bool, lobes: tuple[str, ...]) -> int:
    return 2 if rgb and "TRT" in lobes else 1


def _check_lobes(lobes: Iterable[str]) -> tuple[str, ...]:
    if isinstance(lobes, str):
        raise ValueError(f"lobes = {lobes!r} is invalid: expected a sequence of names from "
                         f"{LOBES}, e.g. ('R', 'TT')")
    given = list(lobes)
    bad = [x for x in given if x not in LOBES]
    if bad or len(set(given)) != len(given):
        raise ValueError(f"lobes = {tuple(given)!r} is invalid: expected distinct names from "
                         f"{LOBES}")
    return tuple(x for x in LOBES if x in given)


def _check_args(params: Any, m_size: Any, n_size: Any, format: Any, supersample: Any,
                lobes: Any) -> tuple[int, int, str, int, tuple[str, ...]]:
    if not isinstance(params, MarschnerParams):
        raise ValueError(f"params must be a MarschnerParams, got {type(params).__name__}")
    m = lut.check_size("m_size", m_size)
    n = lut.check_size("n_size", n_size)
    if format not in FORMATS:
        raise ValueError(f"format = {format!r} is invalid: expected one of {FORMATS}")
    if isinstance(supersample, bool) or not isinstance(supersample, (int, np.integer)) or \
            not 1 <= int(supersample) <= SUPERSAMPLE_MAX:
        raise ValueError(f"supersample = {supersample!r} is invalid: expected an integer 1 … "
                         f"{SUPERSAMPLE_MAX}")
    return m, n, str(format), int(supersample), _check_lobes(lobes)


@functools.cache
def _source(name: str) -> str:
    return wgsl.source(name)


def _pipeline(name: str, entry: str, constants: dict[str, Any]) -> Any:
    return gpu.compute_pipeline(_source(name), entry, constants, label=name)


def _common_constants(size: int, fmt: str, lobes: tuple[str, ...],
                      workgroup: tuple[int, int]) -> dict[str, Any]:
    return {
        "MW_LUT_WIDTH": size, "MW_LUT_HEIGHT": size,
        "MW_WG_X": workgroup[0], "MW_WG_Y": workgroup[1],
        "MW_OUTPUT_F16": fmt == "rgba16float",
        "MW_LOBE_R": "R" in lobes, "MW_LOBE_TT": "TT" in lobes, "MW_LOBE_TRT": "TRT" in lobes,
    }


def _row_bytes(width: int, fmt: str) -> int:
    raw = width * _BYTES_PER_TEXEL[fmt]
    return -(-raw // _COPY_ROW_ALIGN) * _COPY_ROW_ALIGN


def _bake(params: MarschnerParams, m_size: int, n_size: int, fmt: str, supersample: int,
          lobes: tuple[str, ...], key: tuple, workgroup: tuple[int, int] = WORKGROUP_SIZE,
          which: str = "MN", n_axis: str = "cos_phi") -> Luts:
    """Record and submit the bake (no cache). ``which`` ("M", "N" or "MN") exists for the
    benchmark's per-dispatch profile; a partial bake leaves the other texture uninitialised."""
    import wgpu

    device = gpu.get_device()
    layers = _n_layers(params.rgb, lobes)
    tex_usage = (wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_DST
                 | wgpu.TextureUsage.COPY_SRC)
    m_tex = device.create_texture(label="lut_m", size=(m_size, m_size, 1), format=fmt,
                                  usage=tex_usage, dimension="2d", mip_level_count=1)
    n_tex = device.create_texture(label="lut_n", size=(n_size, n_size, layers), format=fmt,
                                  usage=tex_usage, dimension="2d", mip_level_count=1)
    uniform = device.create_buffer_with_data(label="MwMarschnerParams (bake)",
                                             data=marschner_params_array(params).tobytes(),
                                             usage=wgpu.BufferUsage.UNIFORM)
    m_const = _common_constants(m_size, fmt, lobes, workgroup)
    n_const = _common_constants(n_size, fmt, lobes, workgroup)
    n_const.update(MW_RGB=params.rgb, MW_TRT_CAUSTIC=params.trt == "caustic",
                   MW_ABSORPTION_PAPER=params.absorption == "paper",
                   MW_SUPERSAMPLE=supersample, MW_N_AXIS_PHI=n_axis == "phi")
    jobs = []
    if "M" in which:
        jobs.append(("entry_bake_m.wgsl", "mw_bake_m", m_const, m_tex, m_size, 1))
    if "N" in which:
        jobs.append(("entry_bake_n.wgsl", "mw_bake_n", n_const, n_tex, n_size, layers))

    encoder = device.create_command_encoder(label="lut bake")
    staged = []
    cpass = encoder.begin_compute_pass(label="lut bake")
    for name, entry, const, tex, size, n_lay in jobs:
        pipeline = _pipeline(name, entry, const)
        row = _row_bytes(size, fmt)
        staging = device.create_buffer(label=f"{name} staging", size=row * size * n_lay,
                                       usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC)
        bind = device.create_bind_group(layout=pipeline.get_bind_group_layout(0), entries=[
            {"binding": 0, "resource": {"buffer": uniform}},
            {"binding": 1, "resource": {"buffer": staging}},
        ])
        cpass.set_pipeline(pipeline)
        cpass.set_bind_group(0, bind)
        gpu.dispatch(cpass, -(-size // workgroup[0]), -(-size // workgroup[1]))
        staged.append((staging, tex, size, n_lay, row))
    cpass.end()
    for staging, tex, size, n_lay, row in staged:
        encoder.copy_buffer_to_texture(
            {"buffer": staging, "offset": 0, "bytes_per_row": row, "rows_per_image": size},
            {"texture": tex, "mip_level": 0, "origin": (0, 0, 0)},
            (size, size, n_lay))
    gpu.submit(encoder.finish())
    # The staging and uniform buffers are released when garbage-collected; wgpu keeps them
    # alive until the submitted work has finished (only an explicit destroy() is unsafe).
    return Luts(params=params, key=key, format=fmt, m_size=m_size, n_size=n_size,
                supersample=supersample, lobes=lobes, m_texture=m_tex, n_texture=n_tex,
                m_view=m_tex.create_view(dimension="2d"),
                n_view=n_tex.create_view(dimension="2d-array"), n_axis=n_axis)


def bake_luts(params: MarschnerParams, m_size: int = 256, n_size: int = 256,
              format: str = "rgba16float", supersample: int = 1, device: Any = None,
              lobes: Iterable[str] = LOBES, *, cache: bool = True,
              n_axis: str = "cos_phi") -> Luts:
    """Bake (or fetch from the cache) the M and N LUTs of ``params`` on the GPU.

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
    n_axis : {"cos_phi", "phi"}
        First axis of ``lut_n``: cos φ (default) or φ/π (texel centres φ_i = π(i + ½)/W_n),
        as :func:`lut.bake_n_numpy`; part of the cache key.

    Returns
    -------
    Luts
        GPU textures and views; :meth:`Luts.to_numpy` reads them back.

    Raises
    ------
    ValueError
        A size, format, supersample, lobe name or N axis out of range, or a foreign device.
    """
    m, n, fmt, k, lob = _check_args(params, m_size, n_size, format, supersample, lobes)
    axis = lut.check_n_axis(n_axis)
    if device is not None and device is not gpu.get_device():
        raise ValueError("device must be marschner_wgpu.gpu.get_device() (one device per "
                         "process; pipelines and textures live on it), got another device")
    key = (params.content_hash, m, n, fmt, k, lob, axis)
    if cache and key in _cache:
        _cache.move_to_end(key)
        return _cache[key]
    result = _bake(params, m, n, fmt, k, lob, key, n_axis=axis)
    _cache[key] = result
    _cache.move_to_end(key)
    while len(_cache) > CACHE_SIZE:
        _cache.popitem(last=False)
    return result


def warm_up(params: MarschnerParams | None = None, m_size: int = 256, n_size: int = 256,
            format: str = "rgba16float", supersample: int = 1,
            lobes: Iterable[str] = LOBES, n_axis: str = "cos_phi") -> None:
    """Create the pipelines of this configuration and run one bake to completion, so that
    lavapipe's first-use shader compile is not part of a later timing. The result is not
    cached."""
    params = params if params is not None else MarschnerParams()
    m, n, fmt, k, lob = _check_args(params, m_size, n_size, format, supersample, lobes)
    axis = lut.check_n_axis(n_axis)
    luts = _bake(params, m, n, fmt, k, lob, key=("warm-up",), n_axis=axis)
    _wait(luts)


def _wait(luts: Luts) -> None:
    """Block until the GPU has finished ``luts``: a one-texel readback of ``n_texture``.
    Both copies were recorded in one command buffer, and a readback completes only after
    every earlier submission, so one texel of either texture is enough."""
    gpu.get_device().queue.read_texture(
        {"texture": luts.n_texture, "mip_level": 0, "origin": (0, 0, 0)},
        {"offset": 0, "bytes_per_row": _BYTES_PER_TEXEL[luts.format], "rows_per_image": 1},
        (1, 1, 1))
