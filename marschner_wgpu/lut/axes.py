"""The axes of the LUT file contract (docs/lut-format.md): texel centres on the end points of
each range and the maps between axis values and texture coordinates; each map has a WGSL twin
of the same name in ``mw_lut.wgsl``."""

from __future__ import annotations

from typing import Any

import numpy as np

from marschner_wgpu import vocabulary as vocab

__all__ = [
    "LUT_SIZE_MAX",
    "LUT_SIZE_MIN",
    "N_AXES",
    "N_AXIS_UNMARKED",
    "check_n_axis",
    "check_size",
    "fraction_to_u",
    "phi_to_u",
    "signed_to_u",
    "texel_centers_fraction",
    "texel_centers_phi",
    "texel_centers_signed",
    "texel_centers_theta",
    "texel_centers_unsigned",
    "texel_step",
    "theta_to_u",
    "u_to_fraction",
    "u_to_phi",
    "u_to_signed",
    "u_to_theta",
    "u_to_unsigned",
    "unsigned_to_u",
]

#: Texels per axis, inclusive (``vocabulary``; kept here for importers).
LUT_SIZE_MIN = vocab.LUT_SIZE_MIN
LUT_SIZE_MAX = vocab.LUT_SIZE_MAX
#: First axis of the N LUT: cos φ ∈ [−1, 1] or φ/π ∈ [0, 1] (``vocabulary``).
N_AXES = vocab.N_AXES
#: N axis of a file without the ``n_axis`` key (v0.1 files): cos φ. The file contract.
N_AXIS_UNMARKED = vocab.N_AXIS_UNMARKED


def check_size(name: str, n: Any) -> int:
    """Validate one LUT axis size (16 … 2048); ``ArgumentError`` otherwise."""
    return vocab.check_lut_size(name, n)


# ---- axis maps (WGSL twins of the same names in mw_lut.wgsl: mw_theta_to_u, ...) ----------
# One rule for every axis: n texels, centres at the fractions t_i = i/(n − 1) of the range,
# u = (t(n − 1) + ½)/n. The named axes only scale t to their range.


def _n(n: Any) -> int:
    n = int(n)
    if n < 2:
        raise ValueError(f"an axis needs at least 2 texels (one on each end point), got {n}")
    return n


def texel_centers_fraction(n: int) -> np.ndarray:
    """Axis fractions t_i = i/(n − 1) of the n texel centres: 0 and 1 are centres.

    >>> texel_centers_fraction(5).tolist()
    [0.0, 0.25, 0.5, 0.75, 1.0]
    """
    return np.arange(_n(n)) / (n - 1.0)


def texel_step(n: int) -> float:
    """The fraction of its range between neighbouring texel centres, 1/(n − 1)."""
    return 1.0 / (_n(n) - 1.0)


def fraction_to_u(t: Any, n: int) -> np.ndarray:
    """u = (t(n − 1) + ½)/n: texture coordinate of axis fraction t; t_i → (i + ½)/n.

    >>> fraction_to_u([0.0, 0.5, 1.0], 4).tolist()
    [0.125, 0.5, 0.875]
    """
    n = _n(n)
    return (np.asarray(t, dtype=np.float64) * (n - 1.0) + 0.5) / n


def u_to_fraction(u: Any, n: int) -> np.ndarray:
    """t = (u·n − ½)/(n − 1), the inverse of :func:`fraction_to_u`."""
    n = _n(n)
    return (np.asarray(u, dtype=np.float64) * n - 0.5) / (n - 1.0)


def texel_centers_theta(n: int) -> np.ndarray:
    """Centres θ_i = π(i/(n − 1) − ½) of an M axis over [−π/2, π/2] (θ_i and θ_r)."""
    return np.pi * (texel_centers_fraction(n) - 0.5)


def theta_to_u(theta: Any, n: int) -> np.ndarray:
    """u of θ ∈ [−π/2, π/2] on an n-texel M axis: t = θ/π + ½."""
    return fraction_to_u(np.asarray(theta, dtype=np.float64) / np.pi + 0.5, n)


def u_to_theta(u: Any, n: int) -> np.ndarray:
    """θ = π(t − ½) at texture coordinate u of an n-texel M axis."""
    return np.pi * (u_to_fraction(u, n) - 0.5)


def texel_centers_signed(n: int) -> np.ndarray:
    """Centres −1 + 2i/(n − 1) of an axis over [−1, 1] (cos φ)."""
    return 2.0 * texel_centers_fraction(n) - 1.0


def signed_to_u(s: Any, n: int) -> np.ndarray:
    """u of s ∈ [−1, 1] on an n-texel signed axis: t = (s + 1)/2."""
    return fraction_to_u((np.asarray(s, dtype=np.float64) + 1.0) * 0.5, n)


def u_to_signed(u: Any, n: int) -> np.ndarray:
    """s = 2t − 1 at texture coordinate u of an n-texel signed axis."""
    return u_to_fraction(u, n) * 2.0 - 1.0


def texel_centers_unsigned(n: int) -> np.ndarray:
    """Centres j/(n − 1) of an axis over [0, 1] (cos θ_d)."""
    return texel_centers_fraction(n)


def unsigned_to_u(c: Any, n: int) -> np.ndarray:
    """u of c ∈ [0, 1] on an n-texel unsigned axis: t = c."""
    return fraction_to_u(c, n)


def u_to_unsigned(u: Any, n: int) -> np.ndarray:
    """c = t at texture coordinate u of an n-texel unsigned axis."""
    return u_to_fraction(u, n)


def texel_centers_phi(n: int) -> np.ndarray:
    """Centres π·i/(n − 1) of a φ axis over [0, π] (``n_axis = "phi"``)."""
    return np.pi * texel_centers_fraction(n)


def phi_to_u(phi: Any, n: int) -> np.ndarray:
    """u of φ ∈ [0, π] on an n-texel φ axis: t = φ/π."""
    return fraction_to_u(np.asarray(phi, dtype=np.float64) / np.pi, n)


def u_to_phi(u: Any, n: int) -> np.ndarray:
    """φ = πt at texture coordinate u of an n-texel φ axis."""
    return np.pi * u_to_fraction(u, n)


check_n_axis = vocab.check_n_axis  # an N-axis name (``N_AXES``); ``ArgumentError`` otherwise
