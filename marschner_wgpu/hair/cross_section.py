"""Host side of the analytic shading path (``render.shading = "analytic"``): the fibre
cross-section frame that eccentricity needs.

The analytic path evaluates M_p and N_p per fragment with the WGSL functions the LUT bake uses
(``mw_analytic_scattering`` in ``wgsl/mw_hair_shading.wgsl``), so it needs the Marschner
parameters at draw time — the bake's own uniform, ``MwMarschnerParams``
(:data:`marschner_wgpu.bake.MARSCHNER_PARAMS_DTYPE`, filled by
:func:`marschner_wgpu.bake.marschner_params_array`) — and, for an elliptical fibre ([M03]
§5.2.3, [SPEC] §8: η*(φ_h) in place of η for TRT), the orientation of each fibre's cross
section, from which φ_h = (φ_i + φ_r)/2 is measured.

The cross-section frame
-----------------------
The major axis of the cross section is a unit vector ⊥ T stored per vertex
(:func:`vertex_axes`, vertex attribute 3 of ``bind_hair.wgsl``), chosen so that it is
deterministic (a function of the model alone: the same strands give the same frame on every
frame and every machine) and stable along the strand (it never jumps or spins):

1. At the root, a reference axis r = the world axis (x, y or z, first of equals) least aligned
   with the root tangent T₀, made ⊥ T₀ and normalised; the strand's axis is r rotated about T₀
   by ψ_s = 2π·frac(s·(√5 − 1)/2), s the strand's index in the drawn model (a golden-ratio
   sequence: neighbouring strands get well-spread orientations, as real fibres have; strand 0
   gets ψ = 0, i.e. r itself).
2. Along the strand, parallel transport (projection form): a_k = normalise(a_{k−1} −
   (a_{k−1}·T_k)T_k). The axis turns only as much as the tangent does (no twist about T), so
   a straight strand keeps one axis. If a_{k−1} ∥ T_k (a 90° turn within one segment), the
   reference axis of T_k is taken instead (rule 1 with ψ = 0).
3. Per fragment (``mw_half_azimuth``), the interpolated axis is made ⊥ the interpolated T
   again and normalised (â), b̂ = T × â, and φ_i, φ_r are the azimuths of L and V about T from
   â; φ_h = (φ_i + φ_r)/2 up to a multiple of π (η* depends on cos 2φ_h only). The reference
   twin is ``reference.half_azimuth``.

The frame does not model fibre twist, and ψ_s depends on the strand order of the model.

Example
-------
>>> import numpy as np
>>> from marschner_wgpu.hair import HairModel
>>> m = HairModel(points=np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0.0]]), counts=[3])
>>> vertex_axes(m).tolist()  # T = +x: r = +y, ψ_0 = 0
[[0.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0]]
"""

from __future__ import annotations

import math

import numpy as np

from marschner_wgpu.hair.model import HairModel

__all__ = ["GOLDEN_FRACTION", "strand_angles", "vertex_axes"]

#: (√5 − 1)/2: ψ_s = 2π·frac(s·GOLDEN_FRACTION) rotates strand s's cross section.
GOLDEN_FRACTION = (math.sqrt(5.0) - 1.0) / 2.0
#: Below this |a − (a·T)T|², the transported axis is replaced by T's reference axis.
_AXIS_NORM2_MIN = 1e-12


def strand_angles(n_strands: int) -> np.ndarray:
    """ψ_s = 2π·frac(s·GOLDEN_FRACTION) for s = 0 … n_strands − 1 (radians)."""
    s = np.arange(n_strands, dtype=np.float64)
    return 2.0 * math.pi * np.mod(s * GOLDEN_FRACTION, 1.0)


def _reference_axis(t: np.ndarray) -> np.ndarray:
    """The world axis least aligned with each unit t (..., 3), made ⊥ t and normalised."""
    k = np.argmin(np.abs(t), axis=-1)
    e = np.zeros_like(t)
    np.put_along_axis(e, k[..., None], 1.0, axis=-1)
    r = e - np.sum(e * t, axis=-1, keepdims=True) * t
    return r / np.linalg.norm(r, axis=-1, keepdims=True)  # |r|² ≥ 2/3 for a unit t


def vertex_axes(model: HairModel, strands: tuple[int, int] | None = None,
                tangents: np.ndarray | None = None) -> np.ndarray:
    """(N, 3) float32 unit major axes of the cross section, ⊥ the vertex tangents: see the
    module docstring (reference axis rotated by ψ_s at the root, parallel transport along the
    strand). Vectorised over strands; the loop runs over the longest strand's vertex count.

    ``strands = (lo, hi)``: only the rows of strands ``lo … hi − 1`` (the same values as in
    the full array: ψ_s keeps each strand's index in ``model``), for building vertex data
    block by block. ``tangents``: ``model.tangents(strands)`` when the caller has them
    already (:func:`marschner_wgpu.gpu.geometry.hair_vertex_data`: computed once, not twice)."""
    lo, hi = (0, model.n_strands) if strands is None else (int(strands[0]), int(strands[1]))
    offsets = model.offsets
    n = int(offsets[hi] - offsets[lo])
    out = np.zeros((n, 3), dtype=np.float64)
    if n == 0:
        return out.astype(np.float32)
    if tangents is None:
        tangents = model.tangents((lo, hi))
    elif tangents.shape != (n, 3):
        raise ValueError(f"tangents of shape {tangents.shape}: expected ({n}, 3), the points "
                         f"of strands {lo} … {hi - 1}")
    t = tangents.astype(np.float64)
    t /= np.linalg.norm(t, axis=1, keepdims=True)  # unit up to float32 rounding already
    counts = np.asarray(model.counts[lo:hi], dtype=np.int64)
    starts = offsets[lo:hi] - offsets[lo]
    live = counts > 0
    s_idx, t0 = starts[live], t[starts[live]]
    r = _reference_axis(t0)
    b = np.cross(t0, r)
    psi = strand_angles(hi)[lo:][live][:, None]
    out[s_idx] = np.cos(psi) * r + np.sin(psi) * b
    for k in range(1, int(counts.max())):
        idx = starts[counts > k] + k
        prev, tk = out[idx - 1], t[idx]
        a = prev - np.sum(prev * tk, axis=1, keepdims=True) * tk
        n2 = np.sum(a * a, axis=1, keepdims=True)
        bad = n2[:, 0] < _AXIS_NORM2_MIN
        a = a / np.sqrt(np.maximum(n2, _AXIS_NORM2_MIN))
        if bad.any():
            a[bad] = _reference_axis(tk[bad])
        out[idx] = a
    return out.astype(np.float32)
