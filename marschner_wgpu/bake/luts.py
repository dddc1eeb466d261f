"""``Luts``: a baked LUT set on the GPU, and its read-back to the arrays of the npz contract."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from marschner_wgpu import gpu, lut, vocabulary
from marschner_wgpu.errors import ArgumentError
from marschner_wgpu.model import dual as dual_model
from marschner_wgpu.model.params import MarschnerParams
from marschner_wgpu.passes.lut_bake import n_layers

__all__ = ["Luts"]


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
