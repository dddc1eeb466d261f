"""Host emulation of the shader's LUT reads: the functions of ``mw_lut.wgsl`` over the npz
arrays (``docs/lut-format.md``), in float64.

A WGSL read is a texture coordinate u ∈ [0, 1] per axis (the axis maps of
:mod:`marschner_wgpu.lut`, which take the axis' texel count from the table as WGSL's
``textureDimensions``) and a clamp-to-edge sampler; here a table is an (H, W) or (H, W, C)
array, u runs along W (columns) and v along H (rows), as in the npz layout. Every in-range
value maps into [½/n, 1 − ½/n], between the outermost centres (the end points of the range),
so clamp-to-edge only acts on values outside the range.

- ``filter = "linear"``: ``textureSampleLevel`` with a linear, clamp-to-edge sampler, i.e.
  bilinear between the four texels around x = u·W − ½, y = v·H − ½, each clamped to
  [0, W − 1], [0, H − 1]. A texel centre u = (i + ½)/W reads texel i exactly. Full-precision
  weights, as lavapipe filters; real GPUs use ≈ 8-bit sub-texel weights (WGPU-NOTES).
- ``filter = "nearest"``: texel (⌊u·W⌋, ⌊v·H⌋) clamped to the table (``mw_u_to_texel``):
  what ``mw_load_*`` (``textureLoad``) and a nearest clamp-to-edge sampler both read.

The N functions return the unpacked lobes ``(n_r, n_tt, n_trt)`` (``MwNSample``); the npz
arrays already hold them unpacked, so ``mw_unpack_n`` has no twin here. A single-channel N
table gives n_tt, n_trt with one channel, which broadcasts as WGSL's ``vec3f(layer0.y)``.
All inputs broadcast against each other: 1-D ``u`` against ``v[:, None]`` reads a grid.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from marschner_wgpu import lut
from marschner_wgpu.model import reference as ref

__all__ = [
    "FILTERS",
    "load_texel",
    "lut_scattering",
    "lut_scattering_phi",
    "sample",
    "sample_bilinear",
    "sample_m",
    "sample_m_theta",
    "sample_n",
    "sample_n_phi",
    "sample_n_uv",
    "u_to_texel",
]

#: Sampler filters of ``render.lut_filter``.
FILTERS = ("linear", "nearest")

NSample = tuple[np.ndarray, np.ndarray, np.ndarray]


def u_to_texel(u: Any, n: int) -> np.ndarray:
    """Index of the texel whose cell holds u on an n-texel axis: clamp(⌊u·n⌋, 0, n − 1).

    Twin of ``mw_u_to_texel`` (``mw_lut.wgsl``).

    >>> u_to_texel([-0.1, 0.0, 0.49, 0.5, 1.0], 2).tolist()
    [0, 0, 0, 1, 1]
    """
    u = np.asarray(u, dtype=np.float64)
    return np.clip(np.floor(u * n).astype(np.int64), 0, n - 1)


def load_texel(table: Any, u: Any, v: Any) -> np.ndarray:
    """Nearest texel of ``table`` at (u, v): ``textureLoad`` at (``mw_u_to_texel(u, W)``,
    ``mw_u_to_texel(v, H)``), also what a nearest clamp-to-edge sampler reads.

    Returns shape ``broadcast(u, v).shape`` (+ (C,) for an (H, W, C) table), float64.
    """
    t = np.asarray(table, dtype=np.float64)
    h, w = t.shape[:2]
    u, v = np.broadcast_arrays(np.asarray(u, dtype=np.float64), np.asarray(v, dtype=np.float64))
    return t[u_to_texel(v, h), u_to_texel(u, w)]


def sample_bilinear(table: Any, u: Any, v: Any) -> np.ndarray:
    """``textureSampleLevel(table, s, vec2f(u, v), 0.0)`` with a linear clamp-to-edge sampler
    ``s``: bilinear at x = clamp(u·W − ½, 0, W − 1), y = clamp(v·H − ½, 0, H − 1).

    Returns shape ``broadcast(u, v).shape`` (+ (C,) for an (H, W, C) table), float64.

    >>> sample_bilinear([[0.0, 2.0]], [0.25, 0.5, 0.75, 2.0], 0.5).tolist()
    [0.0, 1.0, 2.0, 2.0]
    """
    t = np.asarray(table, dtype=np.float64)
    h, w = t.shape[:2]
    u, v = np.broadcast_arrays(np.asarray(u, dtype=np.float64), np.asarray(v, dtype=np.float64))
    x = np.clip(u * w - 0.5, 0.0, w - 1.0)
    y = np.clip(v * h - 0.5, 0.0, h - 1.0)
    x0, y0 = np.floor(x).astype(np.int64), np.floor(y).astype(np.int64)
    x1, y1 = np.minimum(x0 + 1, w - 1), np.minimum(y0 + 1, h - 1)
    fx, fy = x - x0, y - y0
    if t.ndim == 3:
        fx, fy = fx[..., None], fy[..., None]
    return ((t[y0, x0] * (1 - fx) + t[y0, x1] * fx) * (1 - fy)
            + (t[y1, x0] * (1 - fx) + t[y1, x1] * fx) * fy)


def sample(table: Any, u: Any, v: Any, filter: str = "linear") -> np.ndarray:
    """``table`` at (u, v) through a clamp-to-edge sampler with ``filter`` ("linear":
    :func:`sample_bilinear`, "nearest": :func:`load_texel`)."""
    if filter == "linear":
        return sample_bilinear(table, u, v)
    if filter == "nearest":
        return load_texel(table, u, v)
    raise ValueError(f"filter = {filter!r} is invalid: expected one of {FILTERS}")


def sample_m_theta(arrays: Mapping[str, Any], theta_i: Any, theta_r: Any,
                   filter: str = "linear") -> np.ndarray:
    """(M_R, M_TT, M_TRT, cos θ_d), shape (..., 4), of ``arrays["M"]`` at (θ_i, θ_r).

    Twin of ``mw_sample_m_theta`` (``filter = "linear"``) and ``mw_load_m_theta``
    ("nearest"): u = ``theta_to_u(θ_i, W_m)``, v = ``theta_to_u(θ_r, H_m)``.
    """
    h, w = np.shape(arrays["M"])[:2]
    return sample(arrays["M"], lut.theta_to_u(theta_i, w), lut.theta_to_u(theta_r, h), filter)


def sample_m(arrays: Mapping[str, Any], sin_theta_i: Any, sin_theta_r: Any,
             filter: str = "linear") -> np.ndarray:
    """:func:`sample_m_theta` at θ = ``reference.safe_asin(sin θ)`` (the angles the shader
    has are sines).

    Twin of ``mw_sample_m`` (``filter = "linear"``) and ``mw_load_m`` ("nearest").
    """
    return sample_m_theta(arrays, ref.safe_asin(sin_theta_i), ref.safe_asin(sin_theta_r),
                          filter)


def sample_n_uv(arrays: Mapping[str, Any], u: Any, v: Any, filter: str = "linear") -> NSample:
    """(n_r, n_tt, n_trt) of ``arrays["N_R"]``, ``["N_TT"]``, ``["N_TRT"]`` at texture
    coordinate (u, v): n_r of shape (...), n_tt and n_trt (..., C).

    Twin of ``mw_sample_n_uv`` (``filter = "linear"``) and ``mw_load_n_uv`` ("nearest").
    """
    return (sample(arrays["N_R"], u, v, filter), sample(arrays["N_TT"], u, v, filter),
            sample(arrays["N_TRT"], u, v, filter))


def _n_size(arrays: Mapping[str, Any]) -> tuple[int, int]:
    h, w = np.shape(arrays["N_R"])[:2]
    return int(h), int(w)


def sample_n(arrays: Mapping[str, Any], cos_phi: Any, cos_theta_d: Any,
             filter: str = "linear") -> NSample:
    """N lobes of a cos φ-axis N LUT at (cos φ, cos θ_d) (see :func:`sample_n_uv`).

    Twin of ``mw_sample_n`` / ``mw_load_n``: u = ``signed_to_u(cos φ, W_n)``,
    v = ``unsigned_to_u(cos θ_d, H_n)``.
    """
    h, w = _n_size(arrays)
    return sample_n_uv(arrays, lut.signed_to_u(cos_phi, w), lut.unsigned_to_u(cos_theta_d, h),
                       filter)


def sample_n_phi(arrays: Mapping[str, Any], phi: Any, cos_theta_d: Any,
                 filter: str = "linear") -> NSample:
    """N lobes of a φ-axis N LUT at (φ, cos θ_d), φ ∈ [0, π] (see :func:`sample_n_uv`).

    Twin of ``mw_sample_n_phi`` / ``mw_load_n_phi``: u = ``phi_to_u(φ, W_n)``,
    v = ``unsigned_to_u(cos θ_d, H_n)``.
    """
    h, w = _n_size(arrays)
    return sample_n_uv(arrays, lut.phi_to_u(phi, w), lut.unsigned_to_u(cos_theta_d, h),
                       filter)


def _scattering_from_lobes(m: np.ndarray, n: NSample, cos_theta_d: np.ndarray,
                           lobes: Sequence[float]) -> np.ndarray:
    """``mw_scattering_from_lobes``: S = min(max(Σ_p w_p M_p N_p, 0) / max(cos²θ_d,
    COS2_THETA_D_MIN), S_MAX), shape (..., 3)."""
    n_r, n_tt, n_trt = n
    w_r, w_tt, w_trt = (float(x) for x in lobes)
    total = (w_r * m[..., 0:1] * n_r[..., None] + w_tt * m[..., 1:2] * n_tt
             + w_trt * m[..., 2:3] * n_trt)
    cos2 = np.maximum(cos_theta_d * cos_theta_d, ref.COS2_THETA_D_MIN)[..., None]
    s = np.minimum(np.maximum(total, 0.0) / cos2, ref.S_MAX)
    return np.broadcast_to(s, s.shape[:-1] + (3,))


def lut_scattering(arrays: Mapping[str, Any], angles: Any, lobes: Sequence[float] = (1, 1, 1),
                   filter: str = "linear") -> np.ndarray:
    """S from a LUT set with a cos φ-axis N LUT, shape (..., 3).

    Twin of ``mw_lut_scattering`` (``mw_hair_shading.wgsl``): M = :func:`sample_m` at
    (sin θ_i, sin θ_r), N = :func:`sample_n` at (cos φ, cos θ_d), then
    S = min(max(Σ_p w_p M_p N_p, 0) / max(cos²θ_d, COS2_THETA_D_MIN), S_MAX).

    Parameters
    ----------
    arrays : mapping
        npz-contract LUT arrays (``lut.bake_numpy``, ``Luts.to_numpy``, ``lut.load_luts``).
    angles : array_like, (..., 4)
        (sin θ_i, sin θ_r, cos φ, cos θ_d), as ``reference.hair_angles`` returns them.
    lobes : (w_R, w_TT, w_TRT)
        Lobe weights (the plan's enabled lobes: 1 or 0).
    filter : {"linear", "nearest"}
        The sampler's filter (``render.lut_filter``).
    """
    a = np.asarray(angles, dtype=np.float64)
    m = sample_m(arrays, a[..., 0], a[..., 1], filter)
    return _scattering_from_lobes(m, sample_n(arrays, a[..., 2], a[..., 3], filter), a[..., 3],
                                  lobes)


def lut_scattering_phi(arrays: Mapping[str, Any], angles: Any,
                       lobes: Sequence[float] = (1, 1, 1), filter: str = "linear") -> np.ndarray:
    """S from a LUT set with a φ-axis N LUT (``n_axis = "phi"``), shape (..., 3): as
    :func:`lut_scattering` with N = :func:`sample_n_phi` at φ = ``reference.safe_acos(cos φ)``.

    Twin of ``mw_lut_scattering_phi``.
    """
    a = np.asarray(angles, dtype=np.float64)
    m = sample_m(arrays, a[..., 0], a[..., 1], filter)
    n = sample_n_phi(arrays, ref.safe_acos(a[..., 2]), a[..., 3], filter)
    return _scattering_from_lobes(m, n, a[..., 3], lobes)
