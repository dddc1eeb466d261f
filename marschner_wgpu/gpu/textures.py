"""LUT textures uploaded from host arrays (the npz contract of :mod:`marschner_wgpu.lut`) in
the layout of ``mw_lut.wgsl``: a fallback to the GPU bake and a way for tests to render
from reference-baked LUTs."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np

from marschner_wgpu.errors import ArgumentError, MarschnerError
from marschner_wgpu.gpu import layouts
from marschner_wgpu.gpu.device import get_device, import_wgpu
from marschner_wgpu.lut import lut_n_axis
from marschner_wgpu.model.dual import DUAL_ROWS
from marschner_wgpu.model.params import MarschnerParams
from marschner_wgpu.model.reference import LUT_VALUE_MAX
from marschner_wgpu.vocabulary import check_lut_format

__all__ = ["HostLuts", "lut_bind_group", "luts_from_arrays"]


@dataclasses.dataclass(eq=False)
class HostLuts:
    """LUT textures uploaded from arrays (same attributes the passes read from ``Luts``)."""

    m_texture: Any
    n_texture: Any
    m_view: Any
    n_view: Any
    format: str
    rgb: bool
    n_layers: int
    n_axis: str = "cos_phi"
    #: The MarschnerParams the arrays were baked for (their ``params``, or ``params_json``),
    #: None when the arrays do not say.
    params: Any = None
    #: ``lut_dual`` (the arrays' ``dual``, rows × W × 4) or None when the arrays have none.
    dual_texture: Any = None
    dual_view: Any = None
    dual_size: int = 0


def luts_from_arrays(arrays: Mapping[str, np.ndarray], device: Any = None,
                     format: str = "rgba16float") -> HostLuts:
    """Upload LUT arrays of the npz contract (``lut.bake_numpy``, ``lut.load_luts``) into GPU
    textures in the layout of ``wgsl/mw_lut.wgsl``.

    Returns an object with ``m_texture``, ``n_texture``, ``m_view`` (2d), ``n_view``
    (2d-array), ``format``, ``rgb``, ``n_layers``, ``n_axis`` (the arrays' optional
    ``n_axis``; a file without one has a cos φ axis), ``params`` (the material the arrays
    were baked for: ``load_luts``'s ``params`` or the ``params_json`` of ``bake_numpy``;
    None when neither is there) and, when the arrays hold the dual-scattering table
    ``dual`` (len(DUAL_ROWS), W, 4) (a format-3 file, ``bake_numpy(..., dual=True)``,
    ``Luts.to_numpy()``), ``dual_texture``/``dual_view`` (W × 9) and ``dual_size`` W; else
    None, None and 0. ``ArgumentError`` for a ``dual`` of another shape.
    """
    wgpu = import_wgpu()
    format = check_lut_format(format)
    device = device if device is not None else get_device()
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
        with np.errstate(under="ignore"):  # tiny texels become float16 subnormals or 0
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
    dual_tex, dual_size = None, 0
    if arrays.get("dual") is not None:
        dual = np.asarray(arrays["dual"], dtype=np.float64)
        if dual.ndim != 3 or dual.shape[0] != len(DUAL_ROWS) or dual.shape[2] != 4 \
                or dual.shape[1] < 2:
            raise ArgumentError(f"the LUT arrays' dual has shape {dual.shape}, expected "
                                f"({len(DUAL_ROWS)}, W, 4) with W >= 2 (rows "
                                f"{', '.join(DUAL_ROWS)}; r, g, b, alpha)")
        dual_tex, dual_size = upload("lut_dual (host)", dual[None]), dual.shape[1]
    return HostLuts(m_texture=m_tex, n_texture=n_tex, m_view=m_tex.create_view(dimension="2d"),
                    n_view=n_tex.create_view(dimension="2d-array"), format=format, rgb=rgb,
                    n_layers=len(layers), n_axis=lut_n_axis(dict(arrays)),
                    params=_arrays_params(arrays), dual_texture=dual_tex,
                    dual_view=None if dual_tex is None else dual_tex.create_view(dimension="2d"),
                    dual_size=dual_size)


def _arrays_params(arrays: Mapping[str, Any]) -> MarschnerParams | None:
    """The MarschnerParams LUT arrays carry: ``params`` (``load_luts``) or ``params_json``."""
    params = arrays.get("params")
    if isinstance(params, MarschnerParams):
        return params
    if "params_json" in arrays:
        try:
            return MarschnerParams.from_json(str(np.asarray(arrays["params_json"])[()]))
        except (ValueError, TypeError, MarschnerError):
            return None  # not readable: the arrays do not say (load_luts validates files)
    return None


#: Zero rgba16float textures bound where a LUT is absent, per (device, label): (texture, view).
_zero_textures: dict[tuple[int, str], Any] = {}


def _zero_view(label: str, size: tuple[int, int, int], dimension: str) -> Any:
    """The view of a zero rgba16float texture of ``size`` (made once per device and label)."""
    device = get_device()
    key = (id(device), label)
    if key not in _zero_textures:
        wgpu = import_wgpu()
        w, h, d = size
        tex = device.create_texture(label=label, size=size, format="rgba16float",
                                    dimension=dimension, mip_level_count=1,
                                    usage=wgpu.TextureUsage.TEXTURE_BINDING
                                    | wgpu.TextureUsage.COPY_DST)
        device.queue.write_texture({"texture": tex, "mip_level": 0, "origin": (0, 0, 0)},
                                   bytes(w * h * d * 8), {"offset": 0, "bytes_per_row": w * 8,
                                                          "rows_per_image": h}, size)
        _zero_textures[key] = (tex, tex.create_view(dimension=dimension))
    return _zero_textures[key][1]


def _dual_view(luts: Any) -> Any:
    """``luts``' ``lut_dual`` view, or a 2 × 9 zero texture's (bound, never read: the hair
    shader reads it only with MW_MULTIPLE_SCATTERING)."""
    view = getattr(luts, "dual_view", None)
    if view is not None:
        return view
    return _zero_view("lut_dual (dummy)", (2, 9, 1), "2d")


def _response_view(response: Any) -> Any:
    """The 3d view of ``response`` (``lut_dual_response``), or a 2 × 2 × 2 zero texture's."""
    if response is not None:
        return response.create_view(dimension="3d")
    return _zero_view("lut_dual_response (dummy)", (2, 2, 2), "3d")


def lut_bind_group(luts: Any, lut_filter: str, filterable: bool, response: Any = None) -> Any:
    """Group 1 of the hair passes over ``luts`` with a clamp-to-edge sampler; binding 3 is
    ``luts.dual_view`` (a zero dummy when ``luts`` has no dual table), binding 4 the 3d
    texture ``response`` (``lut_dual_response``; a zero dummy when None)."""
    device = get_device()
    mode = "linear" if lut_filter == "linear" else "nearest"
    sampler = device.create_sampler(
        label=f"lut sampler ({mode})", address_mode_u="clamp-to-edge",
        address_mode_v="clamp-to-edge", address_mode_w="clamp-to-edge",
        mag_filter=mode, min_filter=mode, mipmap_filter="nearest")
    return device.create_bind_group(label="LUTs", layout=layouts.lut_layout(filterable),
                                    entries=[{"binding": 0, "resource": luts.m_view},
                                             {"binding": 1, "resource": luts.n_view},
                                             {"binding": 2, "resource": sampler},
                                             {"binding": 3, "resource": _dual_view(luts)},
                                             {"binding": 4,
                                              "resource": _response_view(response)}])
