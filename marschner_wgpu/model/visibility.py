"""Float64 twin of ``wgsl/mw_visibility.wgsl``: each hair fragment's visibility from the eye
(``eye_<name>`` ↔ ``mw_eye_<name>``); the planes' derivation is in that file's header and in
``docs/coverage.md`` ("Visibility from the eye"). Used by the tests and by anyone who wants
the expected composite of a pixel's fragments without a GPU.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["ALPHA_MAX", "CUT_DEPTH", "RECEIVER_OFFSET", "VISIBLE_MIN", "eye_composite",
           "eye_cut", "eye_optical_depth", "eye_planes", "eye_visibility", "plane_opacity"]

#: MW_EYE_ALPHA_MAX: the largest α whose optical depth is stored.
ALPHA_MAX = 0.999
#: MW_EYE_VISIBLE_MIN: visibility below which a fragment is not shaded (2^-10).
VISIBLE_MIN = 2.0 ** -10
#: MW_EYE_CUT_DEPTH = −ln VISIBLE_MIN.
CUT_DEPTH = -math.log(VISIBLE_MIN)
#: MW_EYE_RECEIVER_OFFSET (the planes are read half a plane toward the eye; the shadow maps
#: have their own, ``plan.shadows.RECEIVER_OFFSET``; tests/render/test_eye_visibility.py).
RECEIVER_OFFSET = 0.5


def eye_optical_depth(alpha: Any) -> np.ndarray:
    """τ = −ln(1 − min(α, ALPHA_MAX)), α < 0 counted as 0."""
    a = np.clip(np.asarray(alpha, dtype=np.float64), 0.0, ALPHA_MAX)
    return -np.log1p(-a)


def eye_planes(depths: Any, alphas: Any, layers: int, layer_depth: float) -> np.ndarray:
    """The K = ``layers`` cumulative planes τ_k (k = 1..K) of one pixel's fragments at ℓ =
    ``depths`` with ``alphas``: Σ τ over the fragments with ℓ − ℓ₀ < kΔ, ℓ₀ = min ℓ."""
    d = np.asarray(depths, dtype=np.float64)
    tau = eye_optical_depth(alphas)
    if d.size == 0:
        return np.zeros(layers)
    dz = d - d.min()
    k = np.arange(1, layers + 1)
    return (tau[None, :] * (dz[None, :] < k[:, None] * layer_depth)).sum(axis=1)


def plane_opacity(planes: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The piecewise-linear interpolation through (0, 0), (k, τ_k), constant past K
    (``mw_shadow_plane_weights``; ``mw_shadow_opacity_texel`` reads it from the two planes
    around t)."""
    k = len(planes)
    xs = np.arange(0, k + 1, dtype=np.float64)
    ys = np.concatenate([[0.0], planes])
    return np.interp(np.clip(t, 0.0, k), xs, ys)


def eye_visibility(planes: Any, first: float, depth: Any, layer_depth: float) -> np.ndarray:
    """V = exp(−τ(ℓ − ρΔ)) of fragments at ℓ = ``depth`` in a pixel whose first hair depth is
    ``first`` and whose planes are ``planes`` (:func:`eye_planes`)."""
    t = (np.asarray(depth, dtype=np.float64) - first) / max(layer_depth, 1e-12) - RECEIVER_OFFSET
    return np.exp(-plane_opacity(np.asarray(planes, dtype=np.float64), t))


def eye_cut(planes: Any, first: float, layer_depth: float) -> float | None:
    """ℓ₀ + (k + ρ)Δ for the first plane k with τ_k ≥ CUT_DEPTH, None when none reaches it."""
    p = np.asarray(planes, dtype=np.float64)
    hit = np.nonzero(p >= CUT_DEPTH)[0]
    if hit.size == 0:
        return None
    return first + (hit[0] + 1 + RECEIVER_OFFSET) * layer_depth


def eye_composite(colors: Any, depths: Any, alphas: Any, layers: int,
                  layer_depth: float) -> np.ndarray:
    """The hair pass's composite of one pixel's fragments over black: Σ C α V / Σ α V ·
    (1 − Π(1 − α)), fragments with V < VISIBLE_MIN left out, as the GPU does."""
    c = np.asarray(colors, dtype=np.float64).reshape(-1, 3)
    d = np.asarray(depths, dtype=np.float64)
    a = np.clip(np.asarray(alphas, dtype=np.float64), 0.0, 1.0)
    planes = eye_planes(d, a, layers, layer_depth)
    v = eye_visibility(planes, float(d.min()), d, layer_depth)
    w = np.where(v < VISIBLE_MIN, 0.0, a * v)
    coverage = 1.0 - np.prod(1.0 - a)
    return (c * w[:, None]).sum(axis=0) / max(w.sum(), 1e-5) * coverage
