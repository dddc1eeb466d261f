"""The float64 NumPy reference bake of the LUTs (the GPU bake is checked against it)."""

from __future__ import annotations

from typing import Any

import numpy as np

from marschner_wgpu import vocabulary as vocab
from marschner_wgpu.errors import ArgumentError
from marschner_wgpu.lut.axes import (
    check_n_axis,
    check_size,
    texel_centers_phi,
    texel_centers_signed,
    texel_centers_theta,
    texel_centers_unsigned,
    texel_step,
)
from marschner_wgpu.lut.npz import FORMAT_VERSION
from marschner_wgpu.model import dual as dual_model
from marschner_wgpu.model import reference as ref
from marschner_wgpu.model.params import MarschnerParams

__all__ = ["bake_dual_numpy", "bake_m_numpy", "bake_n_numpy", "bake_numpy"]


def bake_m_numpy(params: MarschnerParams, size: int) -> dict[str, np.ndarray]:
    """M LUT (size, size, 4) at the texel centres θ_i (columns), θ_r (rows), float64."""
    th = texel_centers_theta(size)
    th_i = th[None, :]  # columns
    th_r = th[:, None]  # rows
    m = ref.longitudinal(*np.broadcast_arrays(th_i, th_r), params)
    cos_d = ref.cos_theta_d_from_sines(*np.broadcast_arrays(np.sin(th_i), np.sin(th_r)))
    out = np.concatenate([m, cos_d[..., None]], axis=-1)
    return {"theta_i": th, "theta_r": th, "M": out}


def bake_n_numpy(params: MarschnerParams, size: int, supersample: int = 1,
                 n_axis: str = vocab.DEFAULT_N_AXIS) -> dict[str, np.ndarray]:
    """N LUTs at texel centres; N_TT and N_TRT averaged over k×k sub-texel samples when
    ``supersample`` = k > 1 (the lobes with a support edge or a caustic). N_R is smooth and
    always point-sampled at the centre. ``n_axis``: columns at cos φ_i = −1 + 2i/(W − 1)
    ("cos_phi") or at φ_i = π·i/(W − 1) ("phi"); rows at cos θ_d = j/(H − 1). A sub-texel
    offset of o texels is o times the centre spacing (2/(W − 1) in cos φ, π/(W − 1) in φ,
    1/(H − 1) in cos θ_d), clamped to the axis range."""
    n_axis = check_n_axis(n_axis)
    cd = texel_centers_unsigned(size)
    step = texel_step(size)
    if n_axis == "phi":
        phi_c = texel_centers_phi(size)
        cphi = np.cos(phi_c)

        def column_phi(ox: float) -> np.ndarray:
            return np.clip(phi_c + ox * np.pi * step, 0.0, np.pi)
    else:
        cphi = texel_centers_signed(size)

        def column_phi(ox: float) -> np.ndarray:
            return ref.safe_acos(np.clip(cphi + ox * 2.0 * step, -1.0, 1.0))
    phi = column_phi(0.0)[None, :]
    cdg = cd[:, None]
    phi_b, cd_b = np.broadcast_arrays(phi, cdg)
    n = ref.azimuthal_cos(phi_b, cd_b, params)  # (H, W, 3 lobes, 3 colours)
    C = params.channels
    n_r = n[..., 0, 0]
    n_tt = n[..., 1, :C]
    n_trt = n[..., 2, :C]
    k = int(supersample)
    if k > 1:
        acc_tt = np.zeros_like(n_tt)
        acc_trt = np.zeros_like(n_trt)
        offs = (np.arange(k) + 0.5) / k - 0.5  # in texels
        for ox in offs:
            for oy in offs:
                cdd = np.clip(cd + oy * step, 0.0, 1.0)
                pb, cb = np.broadcast_arrays(column_phi(ox)[None, :], cdd[:, None])
                ns = ref.azimuthal_cos(pb, cb, params)
                acc_tt += ns[..., 1, :C]
                acc_trt += ns[..., 2, :C]
        n_tt = acc_tt / (k * k)
        n_trt = acc_trt / (k * k)
    out = {"cos_phi": cphi, "cos_theta_d": cd, "N_R": n_r, "N_TT": n_tt, "N_TRT": n_trt}
    if n_axis == "phi":
        out["phi"] = column_phi(0.0)
    return out


def bake_dual_numpy(params: MarschnerParams, size: int = dual_model.DUAL_SIZE
                    ) -> dict[str, np.ndarray]:
    """``dual`` (rows, size, 4) and ``dual_theta`` (size,) from the float64
    ``dual.dual_table``: row r holds ``dual.DUAL_ROWS[r]`` in r, g, b; alpha 0 (as
    ``entry_bake_dual.wgsl`` writes it), float64."""
    t = dual_model.dual_table(params, size)
    table = np.zeros((len(dual_model.DUAL_ROWS), size, 4))
    for r, name in enumerate(dual_model.DUAL_ROWS):
        table[r, :, :3] = t[name]
    return {"dual": table, "dual_theta": t["theta"]}


def bake_numpy(params: MarschnerParams, m_size: int = vocab.DEFAULT_LUT_SIZE,
               n_size: int = vocab.DEFAULT_LUT_SIZE, supersample: int = 1,
               n_axis: str = vocab.DEFAULT_N_AXIS, *, dual: bool = False
               ) -> dict[str, np.ndarray]:
    """The whole LUT set of the npz contract, computed by the float64 reference and stored as
    float32 (values clamped to ``LUT_VALUE_MAX``); ``n_axis`` as :func:`bake_n_numpy`;
    ``dual`` adds the dual-scattering table (:func:`bake_dual_numpy`, ``dual.DUAL_SIZE``
    columns).

    Raises ``ArgumentError`` for a size, supersample or N axis out of range."""
    if not isinstance(params, MarschnerParams):
        raise ArgumentError(f"params must be a MarschnerParams, got {type(params).__name__}")
    m_size = check_size("m_size", m_size)
    n_size = check_size("n_size", n_size)
    supersample = vocab.check_supersample(supersample)
    n_axis = check_n_axis(n_axis)
    out: dict[str, Any] = {}
    out.update(bake_m_numpy(params, m_size))
    out.update(bake_n_numpy(params, n_size, supersample, n_axis))
    if dual:
        out.update(bake_dual_numpy(params))
    for k in ("M", "N_R", "N_TT", "N_TRT", *(("dual",) if dual else ())):
        out[k] = np.minimum(out[k], ref.LUT_VALUE_MAX)
    with np.errstate(under="ignore"):  # tails below f32's range are stored as 0
        arrays = {k: np.asarray(v, dtype=np.float32) for k, v in out.items()}
    arrays["params_json"] = np.array(params.to_json())
    arrays["format_version"] = np.array(FORMAT_VERSION, dtype=np.int32)
    arrays["n_axis"] = np.array(n_axis)
    return arrays
