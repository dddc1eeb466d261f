"""Strand generators: sample roots on a scalp (``sample_scalp``), grow a strand from each
(``grow_strands``: straight, wavy or curly, drooping under gravity and pushed out of an
ellipsoid standing in for the head, ``mesh_collider``), or both at once (``generate_hair``).

Seeded and deterministic (``numpy.random.default_rng``) and vectorised over strands. The
growth model and the per-style defaults are described in ``docs/hair.md`` (Generators).
"""

from __future__ import annotations

import os
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from marschner_wgpu.errors import ArgumentError
from marschner_wgpu.hair.hairfile import MAX_STRAND_POINTS, PathLike
from marschner_wgpu.hair.head import HEAD_SCALP_CONE, load_mesh_arrays, vertex_normals
from marschner_wgpu.hair.model import (
    BLOCK_POINTS,
    DEFAULT_RADIUS,
    DEFAULT_TAPER,
    HairModel,
    unit_rows,
)

__all__ = [
    "Seed",
    "Style",
    "generate_hair",
    "grow_strands",
    "mesh_collider",
    "sample_scalp",
]

Style = Literal["straight", "wavy", "curly"]
_F32_MAX = float(np.finfo(np.float32).max)
Seed = int | np.random.SeedSequence


def _axis(axis: npt.ArrayLike) -> np.ndarray:
    a = np.asarray(axis, dtype=np.float64).reshape(-1)
    if a.shape != (3,) or not np.isfinite(a).all() or not np.dot(a, a) > 0:
        raise ArgumentError(f"axis must be a finite non-zero 3-vector; got {axis!r}")
    return a / np.sqrt(np.dot(a, a))


def _orthonormal_basis(w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors completing unit ``w`` (3,) to an orthonormal basis."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(w[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    e1 = np.cross(w, helper)
    e1 /= np.sqrt(np.dot(e1, e1))
    return e1, np.cross(w, e1)


def sample_scalp(
    n: int,
    *,
    mesh: Any = None,
    seed: Seed = 0,
    cap_angle_deg: float | None = 60.0,
    axis: npt.ArrayLike = (0.0, 1.0, 0.0),
    radius: float = 1.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Sample ``n`` hair roots and their outward unit normals.

    Without ``mesh``: uniformly on the cap of the sphere of ``radius`` about the origin within
    ``cap_angle_deg`` of ``axis``. With a ``trimesh.Trimesh``: area-weighted on its faces,
    restricted (unless ``cap_angle_deg`` is None) to faces whose normal *and* whose centroid
    direction seen from the mesh's bounding-box centre both lie within ``cap_angle_deg`` of
    ``axis`` (the second test keeps roots off a neck); normals are the interpolated vertex
    normals.

    Returns
    -------
    roots, normals : ndarray, shape (n, 3), float64
    """
    n = int(n)
    if n < 0:
        raise ArgumentError(f"sample_scalp(): n must be >= 0; got {n}")
    ax = _axis(axis)
    rng = np.random.default_rng(seed)
    cos_cap = -1.0 if cap_angle_deg is None else float(np.cos(np.radians(cap_angle_deg)))
    if mesh is None:
        if not radius > 0:
            raise ArgumentError(f"sample_scalp(): radius must be > 0; got {radius}")
        u = rng.random((n, 2))
        cos_t = 1.0 - u[:, 0] * (1.0 - cos_cap)
        sin_t = np.sqrt(np.clip(1.0 - cos_t * cos_t, 0.0, 1.0))
        phi = 2.0 * np.pi * u[:, 1]
        e1, e2 = _orthonormal_basis(ax)
        normals = (
            sin_t[:, None] * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2)
            + cos_t[:, None] * ax
        )
        normals = unit_rows(normals)
        return radius * normals, normals

    verts = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    tri = verts[faces]  # (F, 3, 3)
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area = 0.5 * np.sqrt(np.einsum("ij,ij->i", cross, cross))
    weight = area.copy()
    if cap_angle_deg is not None:
        centre = 0.5 * (verts.min(axis=0) + verts.max(axis=0))
        face_dir = unit_rows(tri.mean(axis=1) - centre)
        within = (unit_rows(cross) @ ax >= cos_cap) & (face_dir @ ax >= cos_cap)
        weight = np.where(within, area, 0.0)
    total = float(weight.sum())
    if not total > 0:
        raise ArgumentError("sample_scalp(): no mesh face of positive area lies in the scalp cone")
    cdf = np.cumsum(weight) / total
    u = rng.random((n, 3))
    f = np.minimum(np.searchsorted(cdf, u[:, 0], side="right"), len(faces) - 1)
    # Uniform barycentric coordinates (Osada et al. 2002): sqrt trick.
    r1 = np.sqrt(u[:, 1])
    bary = np.stack([1.0 - r1, r1 * (1.0 - u[:, 2]), r1 * u[:, 2]], axis=1)
    roots = np.einsum("nk,nkj->nj", bary, tri[f])
    vn = vertex_normals(verts, faces)
    normals = unit_rows(np.einsum("nk,nkj->nj", bary, vn[faces[f]]))
    flat = unit_rows(cross[f])
    bad = np.einsum("ij,ij->i", normals, normals) < 0.5
    normals[bad] = flat[bad]
    return roots, normals


_STYLE_DEFAULTS: dict[str, dict[str, float]] = {
    # curl_radius and length in model units (head radius ≈ 1); curl_frequency in periods per
    # unit of centreline length.
    "straight": {"length": 0.9, "curl_radius": 0.0, "curl_frequency": 0.0},
    "wavy": {"length": 0.9, "curl_radius": 0.035, "curl_frequency": 4.0},
    "curly": {"length": 0.7, "curl_radius": 0.045, "curl_frequency": 9.0},
}


def grow_strands(
    roots: npt.ArrayLike,
    normals: npt.ArrayLike,
    *,
    style: Style = "straight",
    segments: int = 31,
    length: float | None = None,
    curl_radius: float | None = None,
    curl_frequency: float | None = None,
    jitter: float = 0.15,
    gravity: float = 2.5,
    lift_deg: float = 30.0,
    collider: tuple[npt.ArrayLike, npt.ArrayLike] | None = None,
    radius: float = DEFAULT_RADIUS,
    taper: float = DEFAULT_TAPER,
    seed: Seed = 0,
) -> HairModel:
    """Grow one strand of ``segments + 1`` points from every root.

    Parameters
    ----------
    roots, normals : array_like, shape (S, 3)
        Root positions and outward unit normals (e.g. from ``sample_scalp``).
    style : {"straight", "wavy", "curly"}
        ``wavy``: planar sine perpendicular to the bending plane; ``curly``: helix.
    segments : int
        Segments per strand (1 to 65535).
    length : float, optional
        Centreline length (default per style: 0.9, 0.9, 0.7 model units).
    curl_radius : float, optional
        Wave amplitude or helix radius (default 0, 0.035, 0.045).
    curl_frequency : float, optional
        Periods per unit centreline length (default 0, 4, 9).
    jitter : float
        Per-strand randomness: azimuth and elevation noise (radians, σ = ``jitter``), length
        ×(1 ± ``jitter``), curl phase.
    gravity : float
        Rate (per strand length) at which the elevation relaxes toward straight down;
        0 keeps strands straight.
    lift_deg : float
        Angle (0–90°) between a strand's first direction and the scalp's tangent plane, in
        the vertical plane through the normal, tilted downhill: 90 grows along the normal,
        small values comb the hair down the scalp.
    collider : (centre, radii), optional
        An ellipsoid standing in for the head: every point but the root that falls inside
        ``1.02 ×`` it is pushed radially (from ``centre``) onto that shell, so strands
        drape over the head instead of passing through it (segment lengths are not kept
        there). None: no collision.
    radius : float
        Strand radius at the root, model units (``HairModel.with_radius``; no per-point
        array is stored). Default: a 70 µm fibre on the bundled head (:data:`DEFAULT_RADIUS`).
    taper : float
        Fraction of each strand's length over which its radius tapers to the tip
        (``HairModel.taper``; 0: none).
    seed : int or numpy.random.SeedSequence

    Returns
    -------
    HairModel
    """
    if style not in _STYLE_DEFAULTS:
        raise ArgumentError(
            f"grow_strands(): style must be one of {list(_STYLE_DEFAULTS)}; got {style!r}"
        )
    segments = int(segments)
    if not 1 <= segments < MAX_STRAND_POINTS:
        raise ArgumentError(f"grow_strands(): segments must be 1..65535; got {segments}")
    d = _STYLE_DEFAULTS[style]
    length = d["length"] if length is None else float(length)
    curl_radius = d["curl_radius"] if curl_radius is None else float(curl_radius)
    curl_frequency = d["curl_frequency"] if curl_frequency is None else float(curl_frequency)
    for name, v in (
        ("length", length),
        ("curl_radius", curl_radius),
        ("curl_frequency", curl_frequency),
        ("jitter", jitter),
        ("gravity", gravity),
        ("lift_deg", lift_deg),
        ("radius", radius),
        ("taper", taper),
    ):
        if not (np.isfinite(v) and v >= 0):
            raise ArgumentError(f"grow_strands(): {name} must be finite and >= 0; got {v!r}")
    if not length > 0:
        raise ArgumentError("grow_strands(): length must be > 0")
    if not radius > 0:
        raise ArgumentError(f"grow_strands(): radius must be > 0; got {radius!r}")
    if taper > 1:
        raise ArgumentError(f"grow_strands(): taper must be in [0, 1]; got {taper!r}")
    if lift_deg > 90:
        raise ArgumentError(f"grow_strands(): lift_deg must be in [0, 90]; got {lift_deg!r}")
    r = np.asarray(roots, dtype=np.float64)
    nrm = unit_rows(np.asarray(normals, dtype=np.float64))
    if r.ndim != 2 or r.shape[1] != 3 or nrm.shape != r.shape:
        raise ArgumentError(
            f"grow_strands(): roots and normals must both be (S, 3); got {r.shape}, {nrm.shape}"
        )
    if not (np.isfinite(r).all() and np.isfinite(nrm).all()):
        raise ArgumentError("grow_strands(): roots and normals must be finite")
    s_count = len(r)
    rng = np.random.default_rng(seed)
    noise = rng.standard_normal((s_count, 2)) * jitter
    len_scale = 1.0 + jitter * rng.uniform(-1.0, 1.0, s_count)
    phase = rng.uniform(0.0, 2.0 * np.pi, s_count)
    fallback_az = rng.uniform(0.0, 2.0 * np.pi, s_count)

    # Bending plane spanned by the up axis y and the normal's horizontal direction h.
    up = np.array([0.0, 1.0, 0.0])
    horiz = nrm * np.array([1.0, 0.0, 1.0])
    hlen = np.sqrt(np.einsum("ij,ij->i", horiz, horiz))
    vertical = hlen < 1e-6
    az = np.where(vertical, fallback_az, np.arctan2(horiz[:, 2], horiz[:, 0])) + noise[:, 0]
    # The normal's elevation, tilted downhill to `lift_deg` above the tangent plane.
    elev_n = np.arcsin(np.clip(nrm[:, 1], -1.0, 1.0))
    elev0 = elev_n - (0.5 * np.pi - np.radians(lift_deg)) + noise[:, 1]
    elev0 = np.clip(elev0, -0.5 * np.pi, 0.5 * np.pi)
    h = np.stack([np.cos(az), np.zeros(s_count), np.sin(az)], axis=1)
    w = np.cross(h, up)  # horizontal, perpendicular to the bending plane

    seg_len = length * len_scale / segments  # (S,)
    if collider is not None:
        collider = _collider_arrays(collider)
    # Strand by strand arithmetic only, so blocks of strands give the same points as one
    # pass: the float64 temporaries stay ≈ 400 bytes × BLOCK_POINTS, the result is float32.
    n_pts = segments + 1
    points = np.empty((s_count * n_pts, 3), dtype=np.float32)
    block = max(1, BLOCK_POINTS // n_pts)
    for a in range(0, s_count, block):
        sl = slice(a, min(a + block, s_count))
        centre = _centrelines(r[sl], h[sl], w[sl], elev0[sl], seg_len[sl], len_scale[sl],
                              phase[sl], style=style, segments=segments, length=length,
                              curl_radius=curl_radius, curl_frequency=curl_frequency,
                              gravity=gravity)
        if collider is not None:
            _push_out(centre[:, 1:], collider, 1.02)
        if not float(np.abs(centre).max()) <= _F32_MAX:  # as HairModel checks float64 input
            raise ArgumentError("grow_strands(): the strands leave the float32 range "
                                "(HairModel.points are float32)")
        points[sl.start * n_pts:sl.stop * n_pts] = centre.reshape(-1, 3)

    return HairModel(
        points=points,
        counts=np.full(s_count, n_pts, dtype=np.uint32),
        info=f"marschner_wgpu {style}",
    ).with_radius(radius, taper)


def _centrelines(r: np.ndarray, h: np.ndarray, w: np.ndarray, elev0: np.ndarray,
                 seg_len: np.ndarray, len_scale: np.ndarray, phase: np.ndarray, *,
                 style: str, segments: int, length: float, curl_radius: float,
                 curl_frequency: float, gravity: float) -> np.ndarray:
    """(S, segments + 1, 3) float64 points of the strands with roots ``r`` (``grow_strands``'s
    per-strand values, one row per strand)."""
    s_count = len(r)
    up = np.array([0.0, 1.0, 0.0])
    seg_len = seg_len[:, None]  # (S, 1)
    k = np.arange(segments + 1, dtype=np.float64)
    s_frac = k / segments  # (P,) fraction of length at each point
    mid = (k[:-1] + 0.5) / segments  # fraction at segment midpoints
    # Elevation relaxes from elev0 toward −π/2: α(s) = −π/2 + (α0 + π/2)·exp(−g·s).
    alpha = -0.5 * np.pi + (elev0[:, None] + 0.5 * np.pi) * np.exp(-gravity * mid)[None, :]
    dirs = (
        np.cos(alpha)[..., None] * h[:, None, :] + np.sin(alpha)[..., None] * up[None, None, :]
    )  # (S, P-1, 3)
    centre = np.empty((s_count, segments + 1, 3))
    centre[:, 0] = r
    centre[:, 1:] = r[:, None, :] + np.cumsum(dirs * seg_len[..., None], axis=1)

    if curl_radius > 0 and style != "straight":
        # Frame along the centreline: direction t(s) at points, w ⟂ plane, e = t × w.
        alpha_p = -0.5 * np.pi + (elev0[:, None] + 0.5 * np.pi) * np.exp(-gravity * s_frac)[None, :]
        t = (
            np.cos(alpha_p)[..., None] * h[:, None, :]
            + np.sin(alpha_p)[..., None] * up[None, None, :]
        )
        e = np.cross(t, w[:, None, :])
        arc = s_frac[None, :] * (length * len_scale)[:, None]  # (S, P)
        angle = 2.0 * np.pi * curl_frequency * arc + phase[:, None]
        ramp = np.clip(s_frac / 0.15, 0.0, 1.0)
        amp = curl_radius * (ramp * ramp * (3.0 - 2.0 * ramp))[None, :, None]  # smoothstep
        if style == "wavy":
            offset = amp * np.sin(angle)[..., None] * w[:, None, :]
        else:
            offset = amp * (np.cos(angle)[..., None] * w[:, None, :] + np.sin(angle)[..., None] * e)
        centre += offset
    return centre


def _collider_arrays(collider: tuple[npt.ArrayLike, npt.ArrayLike]) -> tuple[np.ndarray,
                                                                              np.ndarray]:
    """(centre, radii) as float64 (3,) arrays, checked."""
    c = np.asarray(collider[0], dtype=np.float64).reshape(3)
    radii = np.asarray(collider[1], dtype=np.float64).reshape(3)
    if not (np.isfinite(c).all() and np.isfinite(radii).all() and (radii > 0).all()):
        raise ArgumentError(
            f"collider must be a finite centre and positive radii; got {collider!r}"
        )
    return c, radii


def _push_out(p: np.ndarray, collider: tuple[np.ndarray, np.ndarray], shell: float) -> None:
    """Move points of ``p`` (..., 3) inside ``shell`` × the ellipsoid radially onto it."""
    c, radii = collider
    q = (p - c) / radii
    rho = np.sqrt(np.einsum("...i,...i->...", q, q))
    scale = np.divide(shell, rho, out=np.ones_like(rho), where=(rho < shell) & (rho > 0))
    p[...] = c + (p - c) * scale[..., None]


def mesh_collider(mesh: Any) -> tuple[np.ndarray, np.ndarray]:
    """An ellipsoid ``(centre, radii)`` standing in for a head mesh's cranium.

    Fitted to the vertices above the bounding-box centre: its centre is at that height and
    at the middle of their x and z extents; its radii are their half extents in x and z and
    the height from the centre to the top.
    """
    v = np.asarray(mesh.vertices, dtype=np.float64)
    mid_y = 0.5 * (v[:, 1].min() + v[:, 1].max())
    upper = v[v[:, 1] >= mid_y]
    lo, hi = upper.min(axis=0), upper.max(axis=0)
    centre = np.array([0.5 * (lo[0] + hi[0]), mid_y, 0.5 * (lo[2] + hi[2])])
    radii = np.array([0.5 * (hi[0] - lo[0]), hi[1] - mid_y, 0.5 * (hi[2] - lo[2])])
    return centre, radii


def generate_hair(
    n_strands: int = 2000,
    style: Style = "straight",
    scalp: Literal["sphere", "head"] | PathLike | Any = "sphere",
    seed: int = 0,
    *,
    cap_angle_deg: float | None = None,
    axis: npt.ArrayLike | None = None,
    **grow: Any,
) -> HairModel:
    """Sample a scalp and grow hair on it.

    Parameters
    ----------
    n_strands : int
    style : {"straight", "wavy", "curly"}
    scalp : "sphere", "head", a mesh path, or a ``trimesh.Trimesh``
        "sphere": unit-sphere cap about +y (60°); "head": the bundled head, with the cone
        tilted back (axis (0, 1, −0.35), 75°) so hair covers crown and back, not face or neck.
    seed : int
        One seed for both the scalp samples and the growth (independent streams via
        ``SeedSequence.spawn``).
    cap_angle_deg, axis
        Override the scalp cone.
    **grow
        Keyword arguments of ``grow_strands``. ``collider`` defaults to the unit sphere, or
        to ``mesh_collider(mesh)`` on a mesh.
    """
    s_scalp, s_grow = np.random.SeedSequence(seed).spawn(2)
    mesh: Any
    if isinstance(scalp, str) and scalp in ("sphere", "head"):
        mesh = load_mesh_arrays() if scalp == "head" else None
    elif isinstance(scalp, str | os.PathLike):
        mesh = load_mesh_arrays(scalp)
    else:
        mesh = scalp  # a trimesh.Trimesh
    if mesh is None:
        cone = (60.0, (0.0, 1.0, 0.0))
        grow.setdefault("collider", ((0.0, 0.0, 0.0), (1.0, 1.0, 1.0)))
    else:
        cone = HEAD_SCALP_CONE
        grow.setdefault("collider", mesh_collider(mesh))
    roots, normals = sample_scalp(
        n_strands,
        mesh=mesh,
        seed=s_scalp,
        cap_angle_deg=cone[0] if cap_angle_deg is None else cap_angle_deg,
        axis=cone[1] if axis is None else axis,
    )
    return grow_strands(roots, normals, style=style, seed=s_grow, **grow)
