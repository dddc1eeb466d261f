"""The head's shading in float64: twins of ``wgsl/mw_head_shading.wgsl`` (same names without
``mw_``, same guards), and :func:`head_radiance`, the whole of ``fs_head``
(``wgsl/entry_head_mesh.wgsl``) for given transmittances.

L_o = Σ_l (ρ/π)·E_l·T_l·max(N·L_l, 0) + w·ρ·A: a Lambert surface of albedo ρ under the scene's
lights, each times its shadow transmittance T_l (per channel: e^(−n), or e^(−n(1 − ā_f)) with
the light the hair scatters forward, :func:`head_transmittance`), and under a uniform sky of
radiance A (the hair's environment term, ``ambient_color``), w = 1 when the plan has the
ambient term.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["HEAD_FORWARD_SAMPLES", "HEAD_SHADOW_NORMAL_OFFSET", "HEAD_SHADOW_PLANE_OFFSET",
           "head_environment", "head_forward_albedo", "head_lambert", "head_radiance",
           "head_shadow_point", "head_transmittance"]

#: MW_HEAD_SHADOW_NORMAL_OFFSET: a head receiver reads its shadow this many shadow-map texels
#: along its normal turned toward the light (``docs/shadows.md``, "The head in the light").
HEAD_SHADOW_NORMAL_OFFSET = 1.5
#: MW_HEAD_SHADOW_PLANE_OFFSET: opacity maps only, a further offset toward the light in plane
#: spacings (the head is drawn into the planes there).
HEAD_SHADOW_PLANE_OFFSET = 1.0
#: MW_HEAD_FORWARD_SAMPLES: midpoints over θ of the forward-albedo average.
HEAD_FORWARD_SAMPLES = 8


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.sum(a * b, axis=-1, keepdims=True)


def head_lambert(albedo: Any, n: Any, l: Any, irradiance: Any,  # noqa: E741 (L of the text)
                 transmittance: Any) -> np.ndarray:
    """(ρ/π)·E·clamp(T, 0, 1)·max(N·L, 0), (…, 3); ``n`` and ``l`` unit (…, 3), T per
    channel (anything broadcasting against (…, 3))."""
    n, l = np.asarray(n, np.float64), np.asarray(l, np.float64)
    t = np.clip(np.asarray(transmittance, np.float64), 0.0, 1.0)
    return (np.asarray(albedo, np.float64) / np.pi * np.asarray(irradiance, np.float64)
            * t * np.maximum(_dot(n, l), 0.0))


def head_environment(albedo: Any, ambient_color: Any, weight: Any) -> np.ndarray:
    """w·ρ·A: a Lambert surface under a uniform sky of radiance A."""
    return (np.asarray(weight, np.float64)[..., None] * np.asarray(albedo, np.float64)
            * np.asarray(ambient_color, np.float64))


def head_transmittance(n_strands: Any, forward_albedo: Any, forward: bool) -> np.ndarray:
    """T (…, 3) behind ``n_strands`` crossings: e^(−n(1 − ā_f)) when ``forward`` (Poisson
    crossings, each passing ā_f on: E[ā_f^N]), else e^(−n); n clamped to [0, 88], ā_f to
    [0, 1]."""
    n = np.clip(np.asarray(n_strands, np.float64), 0.0, 88.0)[..., None]
    a = np.clip(np.asarray(forward_albedo, np.float64), 0.0, 1.0) if forward else 0.0
    return np.exp(-n * (1.0 - a))


def head_forward_albedo(a_f_at: Any) -> np.ndarray:
    """ā_f: ``a_f_at(θ)`` ((K,) → (K, 3), e.g. lut_dual's a_f row interpolated) averaged over
    θ_k = π((k + ½)/K − ½), K = :data:`HEAD_FORWARD_SAMPLES`, weights cos θ_k."""
    k = np.arange(HEAD_FORWARD_SAMPLES)
    theta = np.pi * ((k + 0.5) / HEAD_FORWARD_SAMPLES - 0.5)
    w = np.cos(theta)
    return (w[:, None] * np.asarray(a_f_at(theta), np.float64)).sum(axis=0) / w.sum()


def head_shadow_point(p: Any, n: Any, l: Any, texel_size: float, layer_depth: float,
                      depth_range: float, deep: bool) -> np.ndarray:
    """Where a head receiver at ``p`` reads its shadow: p + N'·(1.5 s), N' = n turned toward
    the light, plus (opacity maps) 1·Δ toward the light, Δ = layer_depth·depth_range."""
    p, n, l = (np.asarray(x, np.float64) for x in (p, n, l))
    toward = np.where(_dot(n, l) >= 0.0, n, -n)
    planes = 0.0 if deep else HEAD_SHADOW_PLANE_OFFSET * layer_depth * depth_range
    return p + toward * (HEAD_SHADOW_NORMAL_OFFSET * texel_size) + l * planes


def head_radiance(albedo: Sequence[float], n: Any, lights: Sequence[tuple[Any, Any]],
                  transmittances: Sequence[Any], ambient_color: Sequence[float],
                  ambient: bool) -> np.ndarray:
    """``fs_head``'s radiance: Σ over ``lights`` (each (unit L, E)) of :func:`head_lambert`
    with its transmittance, plus :func:`head_environment` when ``ambient``."""
    n = np.asarray(n, np.float64)
    out = head_environment(albedo, ambient_color, np.full(n.shape[:-1], float(ambient)))
    for (l, e), t in zip(lights, transmittances, strict=True):
        out = out + head_lambert(albedo, n, np.broadcast_to(l, n.shape), e, t)
    return out
