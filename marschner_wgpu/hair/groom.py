"""The groom generator of the named hairstyles (``hair.style``): roots on the scalp inside the
hairline, a few hundred simulated guide strands, and interpolated children.

1. **Scalp** (``sample_hairline_scalp``): area-weighted points on the head mesh at or above
   the hairline (``head.HAIRLINE``, in head coordinates ``head.HEAD_FRAME_CENTRE``), the
   density fading in over ``head.HAIRLINE_SOFT_DEG``.
2. **Guides** (``simulate_guides``): ``GroomStyle.guides`` roots spread by farthest-point
   selection; each leaves the scalp combed away from the parting (or back, or forward for the
   bangs), then a vectorised Verlet / follow-the-leader simulation lets it fall under gravity
   with its segment lengths kept, its root stiff, and every point pushed out of the head,
   neck and shoulder colliders (``head.HEAD_COLLIDERS``).
3. **Children** (``groom_hair``): every strand interpolates its three nearest guides on the
   same side of the parting (inverse-square distance weights on their root offsets), is
   pulled toward its nearest guide toward the tip (clumping), gets a wave or helix in the
   guide's frame, is cut (length variation, bangs length, ``cut_y``) by resampling the first
   part of its curve, gets frizz, and is pushed out of the colliders again.

Deterministic by seed, and *prefix-stable*: every per-strand quantity comes from its own
random stream, drawn in a fixed order, so ``groom_hair(n, ...)`` is exactly the first ``n``
strands of ``groom_hair(m, ...)`` for any ``m ≥ n`` (the level of detail draws such a
prefix: ``plan.lod``). Vectorised over strands in blocks; no per-strand Python loop.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import threading
from typing import Any

import numpy as np
import numpy.typing as npt

from marschner_wgpu import cache
from marschner_wgpu.errors import ArgumentError
from marschner_wgpu.hair.hairfile import MAX_STRAND_POINTS
from marschner_wgpu.hair.head import (
    HAIRLINE,
    HAIRLINE_SOFT_DEG,
    HEAD_COLLIDERS,
    head_angles,
    hairline_elevation,
    load_mesh_arrays,
    vertex_normals,
)
from marschner_wgpu.hair.model import DEFAULT_RADIUS, DEFAULT_TAPER, HairModel, unit_rows
from marschner_wgpu.hair.styles import GroomStyle, get_style

__all__ = [
    "GROOM_CACHE_KIND",
    "GROOM_SEGMENTS",
    "forget_grooms",
    "groom_hair",
    "push_out_of_colliders",
    "sample_hairline_scalp",
    "simulate_guides",
]

#: Segments per strand when ``segments`` is not given.
GROOM_SEGMENTS = 31
#: Candidate roots drawn per block of the scalp's rejection sampling (fixed, so a prefix of
#: the roots does not depend on how many are asked for).
_ROOT_BLOCK = 16384
#: Children generated per block (bounds the float64 temporaries to ≈ 40 MB).
_CHILD_BLOCK = 8192
#: Distance added between a child and a guide of another group (other side of the parting,
#: bangs / not): children never interpolate across a parting.
_GROUP_PENALTY = 100.0
#: Guide simulation: iterations, velocity damping, gravity displacement per iteration.
_SIM_ITERATIONS = 120
_SIM_DAMPING = 0.5
_SIM_GRAVITY_STEP = 0.02
#: The root stiffness acts over this length from the root (head units: ≈ 3 cm).
_STIFF_SPAN = 0.3
#: Bangs are the roots within this many degrees of elevation above the front hairline, at
#: |φ| below ``_BANGS_PHI_DEG``.
_BANGS_BAND_DEG = 22.0
_BANGS_PHI_DEG = 55.0
#: Height over which the face region's half-width rounds in from 0 at its top.
_FACE_ROUND = 0.35
#: Simulated guides by (style, segments, seed, mesh, colliders): 16 at most, oldest dropped.
_GUIDE_CACHE: dict[tuple, tuple[np.ndarray, ...]] = {}
_GUIDE_LOCK = threading.Lock()
#: Persistent-cache kind of groomed points (``_cached_points``).
GROOM_CACHE_KIND = "groom"
#: The process's last grooms (``_cached_points``): at most this many, and this many bytes
#: (a 120 000-strand groom is 46 MB).
_POINTS_MEMO: dict[tuple, np.ndarray] = {}
_POINTS_MEMO_ENTRIES = 4
_POINTS_MEMO_BYTES = 200 << 20
#: Shortest cut, as a fraction of the strand length (keeps every strand drawable).
_MIN_LENGTH_FRACTION = 0.02


def sample_hairline_scalp(n: int, mesh: Any = None, *,
                          seed: int | np.random.SeedSequence = 0) -> tuple[np.ndarray,
                                                                           np.ndarray]:
    """``n`` roots (n, 3) and unit normals (n, 3), float64, on the scalp of ``mesh`` (default
    the bundled head): area-weighted, at or above the hairline (``head.HAIRLINE``), fading in
    over ``HAIRLINE_SOFT_DEG``. Prefix-stable in ``n``.

    Raises
    ------
    ArgumentError
        ``n`` < 0, or no face of the mesh reaches above the hairline.
    """
    roots, normals, _ = _scalp_samples(n, mesh, seed)
    return roots, normals


def _scalp_samples(n: int, mesh: Any, seed: int | np.random.SeedSequence
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``sample_hairline_scalp`` plus the face index of each root."""
    n = int(n)
    if n < 0:
        raise ArgumentError(f"sample_hairline_scalp(): n must be >= 0; got {n}")
    mesh = load_mesh_arrays() if mesh is None else mesh
    verts = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    tri = verts[faces]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area = 0.5 * np.sqrt(np.einsum("ij,ij->i", cross, cross))
    phi, elev = head_angles(tri)  # (F, 3)
    margin = hairline_elevation(phi) - HAIRLINE_SOFT_DEG
    reach = (elev >= margin).any(axis=1)
    weight = np.where(reach, area, 0.0)
    total = float(weight.sum())
    if not total > 0:
        raise ArgumentError("sample_hairline_scalp(): no face of the mesh reaches above the "
                            f"hairline {HAIRLINE}")
    cdf = np.cumsum(weight) / total
    vn = vertex_normals(verts, faces)
    rng = np.random.default_rng(seed)
    roots: list[np.ndarray] = []
    normals: list[np.ndarray] = []
    face_ids: list[np.ndarray] = []
    have = 0
    while have < n:
        u = rng.random((_ROOT_BLOCK, 4))
        f = np.minimum(np.searchsorted(cdf, u[:, 0], side="right"), len(faces) - 1)
        r1 = np.sqrt(u[:, 1])
        bary = np.stack([1.0 - r1, r1 * (1.0 - u[:, 2]), r1 * u[:, 2]], axis=1)
        p = np.einsum("nk,nkj->nj", bary, tri[f])
        ph, el = head_angles(p)
        keep = el >= hairline_elevation(ph) + HAIRLINE_SOFT_DEG * (2.0 * u[:, 3] - 1.0)
        nrm = np.einsum("nk,nkj->nj", bary[keep], vn[faces[f[keep]]])
        bad = np.einsum("ij,ij->i", nrm, nrm) < 0.25
        nrm[bad] = cross[f[keep]][bad]
        roots.append(p[keep])
        normals.append(unit_rows(nrm))
        face_ids.append(f[keep])
        have += int(keep.sum())
    if not roots:
        return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
    return (np.concatenate(roots)[:n], np.concatenate(normals)[:n],
            np.concatenate(face_ids)[:n])


def push_out_of_colliders(p: np.ndarray, colliders: dict[str, Any] = HEAD_COLLIDERS,
                          side: np.ndarray | None = None) -> None:
    """Move every point of ``p`` (..., 3; any float dtype, views allowed) inside a collider
    onto its surface, in place: radially from an ellipsoid's centre, horizontally from a
    cylinder's axis, sideways out of the face region (``head.HEAD_COLLIDERS``) toward
    ``side`` (±1, broadcast against ``p[..., 0]``: each strand's side; default the point's
    own side of x = 0). Only the points inside are touched (the test is a few passes over
    ``p``)."""
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    for centre, radii in colliders.get("ellipsoids", ()):
        (cx, cy, cz), (rx, ry, rz) = centre, radii
        rho2 = ((x - cx) / rx) ** 2
        rho2 += ((y - cy) / ry) ** 2
        rho2 += ((z - cz) / rz) ** 2
        idx = np.nonzero((rho2 < 1.0) & (rho2 > 0.0))
        if idx[0].size:
            q = p[idx].astype(np.float64)
            scale = 1.0 / np.sqrt(rho2[idx].astype(np.float64))
            c = np.array([cx, cy, cz])
            p[idx] = c + (q - c) * scale[:, None]
    for cx, cz, radius, y0, y1 in colliders.get("cylinders", ()):
        h2 = (x - cx) ** 2
        h2 += (z - cz) ** 2
        idx = np.nonzero((h2 < radius * radius) & (h2 > 0.0) & (y > y0) & (y < y1))
        if idx[0].size:
            q = p[idx].astype(np.float64)
            scale = radius / np.sqrt(h2[idx].astype(np.float64))
            q[:, 0] = cx + (q[:, 0] - cx) * scale
            q[:, 2] = cz + (q[:, 2] - cz) * scale
            p[idx] = q
    for x_half, y0, y1, z0 in colliders.get("face", ()):
        # Rounded top: the half-width grows from 0 at y1 to x_half over _FACE_ROUND below.
        half = x_half * np.sqrt(np.clip((y1 - y) / _FACE_ROUND, 0.0, 1.0))
        sgn = np.where(x >= 0.0, 1.0, -1.0) if side is None else np.broadcast_to(side, x.shape)
        idx = np.nonzero((sgn * x < half) & (y > y0) & (y < y1) & (z > z0))
        if idx[0].size:
            x[idx] = sgn[idx] * half[idx]


def _groups(roots: np.ndarray, style: GroomStyle) -> np.ndarray:
    """Group of each root: side of the parting (−1, 0, +1) + 3 for the bangs."""
    side = np.zeros(len(roots), dtype=np.int64)
    if style.parting is not None:
        side = np.where(roots[:, 0] >= style.parting, 1, -1)
    if style.bangs is not None:
        phi, elev = head_angles(roots)
        bangs = (np.abs(phi) < _BANGS_PHI_DEG) & (elev < hairline_elevation(phi)
                                                  + _BANGS_BAND_DEG)
        side = side + 3 * bangs
    return side


def _sides(roots: np.ndarray, style: GroomStyle) -> np.ndarray:
    """±1: the side of the parting (of x = 0 without one) each strand is combed to."""
    return np.where(roots[:, 0] >= (style.parting or 0.0), 1.0, -1.0)


def _comb_directions(roots: np.ndarray, normals: np.ndarray, groups: np.ndarray,
                     style: GroomStyle) -> np.ndarray:
    """Unit first direction of each strand: ``lift`` between the scalp's tangent plane (the
    comb direction projected onto it) and the normal."""
    side = np.where(groups >= 2, groups - 3, groups).astype(np.float64)
    if style.parting is None:
        v = np.tile([0.0, -0.3, -1.0], (len(roots), 1))
    else:
        v = np.stack([side, np.full_like(side, -0.35), np.full_like(side, -0.45)], axis=1)
        front = np.clip(roots[:, 2] / 0.6, 0.0, 1.0)  # toward the face: to the side and back
        v[:, 0] *= 1.0 + front
        v[:, 2] -= 1.5 * front
    v[groups >= 2] = (0.0, -0.4, 1.0)  # bangs: forward over the forehead
    t = v - np.einsum("ij,ij->i", v, normals)[:, None] * normals
    weak = np.einsum("ij,ij->i", t, t) < 1e-6
    down = np.array([0.0, -1.0, 0.0])
    t[weak] = down - (normals[weak] @ down)[:, None] * normals[weak]
    t = unit_rows(t)
    return unit_rows(style.lift * normals + (1.0 - style.lift) * t)


def simulate_guides(roots: np.ndarray, normals: np.ndarray, groups: np.ndarray,
                    style: GroomStyle, segments: int,
                    colliders: dict[str, Any] = HEAD_COLLIDERS) -> np.ndarray:
    """(G, segments + 1, 3) float64 guide strands at rest: combed, then simulated.

    Verlet steps under gravity (velocity damped by ``_SIM_DAMPING``), then a follow-the-leader
    pass from the root that keeps each segment's length and bends it toward the previous
    segment's direction by the root stiffness (``stiffness`` at the root, fading to 0 over
    ``_STIFF_SPAN`` from the root; the first segment keeps the combed direction in that
    proportion), and pushes each point out of the colliders."""
    g = len(roots)
    n_pts = segments + 1
    seg = style.length / segments
    d0 = _comb_directions(roots, normals, groups, style)
    side = _sides(roots, style)
    k = np.arange(n_pts, dtype=np.float64)
    t = k / segments
    bend = style.stiffness * np.clip(1.0 - t * style.length / _STIFF_SPAN, 0.0, 1.0) ** 2
    bend[1] = max(bend[1], 0.5 * (1.0 + style.stiffness))  # the root leaves combed
    x = roots[:, None, :] + (k * seg)[None, :, None] * d0[:, None, :]
    push_out_of_colliders(x[:, 1:], colliders, side[:, None])  # start outside
    prev = x.copy()
    gravity = np.array([0.0, -_SIM_GRAVITY_STEP * style.gravity, 0.0])
    for it in range(_SIM_ITERATIONS + 1):
        last = it == _SIM_ITERATIONS
        if not last:
            vel = (x - prev) * _SIM_DAMPING
            prev = x.copy()
            x[:, 1:] += vel[:, 1:] + gravity
            push_out_of_colliders(x[:, 1:], colliders, side[:, None])
        direction = d0
        for j in range(1, n_pts):  # follow the leader, with bending stiffness
            d = x[:, j] - x[:, j - 1]
            d = d / np.maximum(np.sqrt(np.einsum("ij,ij->i", d, d)), 1e-12)[:, None]
            d = (1.0 - bend[j]) * d + bend[j] * direction
            direction = d / np.maximum(np.sqrt(np.einsum("ij,ij->i", d, d)), 1e-12)[:, None]
            x[:, j] = x[:, j - 1] + seg * direction
            if last:  # the final pass: every point outside the colliders
                push_out_of_colliders(x[:, j], colliders, side)
    x[:, 0] = roots
    assert x.shape == (g, n_pts, 3)
    return x


def _frames(guides: np.ndarray, normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors (G, P, 3) normal to each guide: n1 along the scalp (⟂ the root
    normal), n2 = t × n1 away from it."""
    t = np.gradient(guides, axis=1)
    t /= np.maximum(np.linalg.norm(t, axis=-1, keepdims=True), 1e-12)
    n1 = np.cross(t, normals[:, None, :])
    weak = np.einsum("...i,...i->...", n1, n1) < 1e-8
    n1[weak] = np.cross(t[weak], [1.0, 0.0, 0.0])
    n1 /= np.maximum(np.linalg.norm(n1, axis=-1, keepdims=True), 1e-12)
    return n1, np.cross(t, n1)


def _farthest_points(p: np.ndarray, k: int) -> np.ndarray:
    """Indices of ``k`` rows of ``p`` picked by farthest-point selection from row 0."""
    k = min(k, len(p))
    chosen = np.empty(k, dtype=np.int64)
    chosen[0] = 0
    d = np.einsum("ij,ij->i", p - p[0], p - p[0])
    for i in range(1, k):
        chosen[i] = int(np.argmax(d))
        q = p - p[chosen[i]]
        d = np.minimum(d, np.einsum("ij,ij->i", q, q))
    return chosen


def _face_candidates(mesh: Any, g_roots: np.ndarray, g_groups: np.ndarray,
                     k: int = 8) -> np.ndarray:
    """(F, 6, k) indices of the ``k`` guides nearest each face's centroid, per child group
    (−1 to 4, stored at group + 1), guides of another group counted ``_GROUP_PENALTY``
    farther: a child picks its 3 nearest guides among its face's candidates."""
    verts = np.asarray(mesh.vertices, dtype=np.float64)
    centroid = verts[np.asarray(mesh.faces, dtype=np.int64)].mean(axis=1)
    diff = centroid[:, None, :] - g_roots[None, :, :]
    d = np.sqrt(np.einsum("fgj,fgj->fg", diff, diff))
    k = min(k, len(g_roots))
    out = np.empty((len(centroid), 6, k), dtype=np.int64)
    for group in range(-1, 5):
        dg = d + _GROUP_PENALTY * (g_groups != group)[None, :]
        out[:, group + 1] = np.argsort(dg, axis=1)[:, :k]
    return out


def _length_fractions(curve: np.ndarray, groups: np.ndarray, u: np.ndarray,
                      st: GroomStyle, segments: int) -> np.ndarray:
    """Fraction of each curve (C, P, 3) kept: length variation, the bangs' length and the
    ``cut_y`` plane (the first crossing below it, interpolated), at least
    ``_MIN_LENGTH_FRACTION``."""
    frac = 1.0 - st.length_variation * u
    if st.bangs is not None:
        frac = np.where(groups >= 2, np.minimum(frac, st.bangs / st.length), frac)
    if st.cut_y is not None:
        y = curve[:, :, 1].astype(np.float64)
        below = y < st.cut_y
        k = np.argmax(below, axis=1)
        km = np.maximum(k - 1, 0)
        y0 = np.take_along_axis(y, km[:, None], 1)[:, 0]
        y1 = np.take_along_axis(y, k[:, None], 1)[:, 0]
        cut = (km + np.clip((y0 - st.cut_y) / np.maximum(y0 - y1, 1e-12), 0.0, 1.0)) / segments
        cut = np.where(k == 0, 0.0, cut)
        frac = np.where(below.any(axis=1), np.minimum(frac, cut), frac)
    return np.maximum(frac, _MIN_LENGTH_FRACTION)


def _guides(st: GroomStyle, mesh: Any, segments: int, seed: np.random.SeedSequence,
            colliders: dict[str, Any]) -> tuple[np.ndarray, ...]:
    """Guide roots, groups, simulated strands and frames; cached (``_GUIDE_CACHE``) by the
    style, segments, seed, mesh contents and colliders, as they do not depend on the count."""
    verts = np.ascontiguousarray(mesh.vertices, dtype=np.float64)
    faces = np.ascontiguousarray(mesh.faces, dtype=np.int64)
    digest = hashlib.sha1(verts.tobytes() + faces.tobytes()).hexdigest()
    key = (st, segments, seed.entropy, seed.spawn_key, digest, repr(colliders))
    with _GUIDE_LOCK:
        hit = _GUIDE_CACHE.get(key)
    if hit is not None:
        return hit
    cand, cand_n = sample_hairline_scalp(6 * st.guides, mesh, seed=seed)
    pick = _farthest_points(cand, st.guides)
    g_roots, g_normals = cand[pick], cand_n[pick]
    g_groups = _groups(g_roots, st)
    guides = simulate_guides(g_roots, g_normals, g_groups, st, segments, colliders)
    n1, n2 = _frames(guides, g_normals)
    out = (g_roots, g_groups, guides, n1, n2)
    for a in out:
        a.setflags(write=False)
    with _GUIDE_LOCK:  # renderers may generate from several threads
        while len(_GUIDE_CACHE) >= 16:
            _GUIDE_CACHE.pop(next(iter(_GUIDE_CACHE)))
        _GUIDE_CACHE[key] = out
    return out


def groom_hair(n_strands: int, style: str | GroomStyle = "long_straight", *,
               mesh: Any = None, seed: int = 0, segments: int | None = None,
               radius: float = DEFAULT_RADIUS, taper: float = DEFAULT_TAPER,
               colliders: dict[str, Any] = HEAD_COLLIDERS, **controls: Any) -> HairModel:
    """Grow ``n_strands`` strands of a hairstyle on the head (see the module docstring).

    Parameters
    ----------
    n_strands : int
        Strands (children; the guides are not drawn), ≥ 0.
    style : str or GroomStyle
        A name of ``styles.STYLES`` or a ``GroomStyle``.
    mesh : trimesh.Trimesh or path, optional
        The scalp (default: the bundled head). The hairline and the colliders are in the
        bundled head's coordinates.
    seed : int
    segments : int, optional
        Segments per strand (default ``GROOM_SEGMENTS``).
    radius, taper
        Strand root radius (scene units) and tip taper, as ``grow_strands``.
    colliders
        Collision shapes (default ``head.HEAD_COLLIDERS``).
    **controls
        ``GroomStyle`` fields overriding the style's (``length=``, ``clump=``, ...).
    """
    st = get_style(style) if isinstance(style, str) else style
    if not isinstance(st, GroomStyle):
        raise ArgumentError(f"groom_hair(): style must be a style name or a GroomStyle; got "
                            f"{style!r}")
    if controls:
        unknown = sorted(set(controls) - set(GroomStyle.__dataclass_fields__))
        if unknown:
            raise ArgumentError(f"groom_hair(): unknown controls {unknown}; expected GroomStyle "
                                f"fields {list(GroomStyle.__dataclass_fields__)}")
        st = st.replace(**controls)
    n = int(n_strands)
    if n < 0:
        raise ArgumentError(f"groom_hair(): n_strands must be >= 0; got {n}")
    segments = GROOM_SEGMENTS if segments is None else int(segments)
    if not 1 <= segments < MAX_STRAND_POINTS:
        raise ArgumentError(f"groom_hair(): segments must be 1..65535; got {segments}")
    if not (np.isfinite(radius) and radius > 0) or not 0 <= taper <= 1:
        raise ArgumentError(f"groom_hair(): expected radius > 0 and taper in [0, 1]; got "
                            f"{radius!r}, {taper!r}")
    if mesh is None or isinstance(mesh, str | os.PathLike):
        mesh = load_mesh_arrays(mesh)
    points = _cached_points(st, n, mesh, seed, segments, colliders)
    name = style if isinstance(style, str) else "custom"
    return HairModel(points=points, counts=np.full(n, segments + 1, dtype=np.uint32),
                     info=f"marschner_wgpu style {name}").with_radius(radius, taper)


def _cached_points(st: GroomStyle, n: int, mesh: Any, seed: int, segments: int,
                   colliders: dict[str, Any]) -> np.ndarray:
    """``_groom_points``, from the process's last grooms (``_POINTS_MEMO``) or the persistent
    cache (``marschner_wgpu.cache``, kind :data:`GROOM_CACHE_KIND`) when it was grown before:
    the default scene's 120 000 strands take seconds to groom, on every render (issue 22).
    Keyed by everything the points depend on (the style's fields, count, seed, segments, the
    mesh's contents and the colliders; the persistent key also by the code's fingerprint)."""
    if not isinstance(seed, int | np.integer):  # a SeedSequence etc.: not keyed, grown
        return _groom_points(st, n, mesh, seed, segments, colliders)
    verts = np.ascontiguousarray(mesh.vertices, dtype=np.float64)
    faces = np.ascontiguousarray(mesh.faces, dtype=np.int64)
    digest = hashlib.sha1(verts.tobytes() + faces.tobytes()).hexdigest()
    memo_key = (st, n, int(seed), segments, digest, repr(colliders))
    with _GUIDE_LOCK:
        hit = _POINTS_MEMO.get(memo_key)
    if hit is not None:
        return hit
    shape = (n * (segments + 1), 3)
    points, key = None, None
    if cache.cache_root() is not None:
        key = cache.entry_key(GROOM_CACHE_KIND, {
            "style": dataclasses.asdict(st), "n": n, "seed": int(seed), "segments": segments,
            "mesh": digest, "colliders": repr(colliders)})
        stored = cache.load_arrays(GROOM_CACHE_KIND, key)
        points = None if stored is None else stored.get("points")
        if points is not None and (points.shape != shape or points.dtype != np.float32):
            cache.discard(GROOM_CACHE_KIND, key, f"points {points.shape} {points.dtype}, "
                          f"expected {shape} float32")
            points = None
    if points is None:
        points = _groom_points(st, n, mesh, seed, segments, colliders)
        if key is not None:
            cache.store_arrays(GROOM_CACHE_KIND, key, {"points": points})
    points.setflags(write=False)
    with _GUIDE_LOCK:
        while _POINTS_MEMO and (len(_POINTS_MEMO) >= _POINTS_MEMO_ENTRIES
                                or sum(p.nbytes for p in _POINTS_MEMO.values())
                                + points.nbytes > _POINTS_MEMO_BYTES):
            _POINTS_MEMO.pop(next(iter(_POINTS_MEMO)))
        if points.nbytes <= _POINTS_MEMO_BYTES:
            _POINTS_MEMO[memo_key] = points
    return points


def forget_grooms() -> None:
    """Forget the process's last grooms (``groom_hair`` then reads the persistent cache or
    grows the strands again); the persistent cache is kept."""
    with _GUIDE_LOCK:
        _POINTS_MEMO.clear()


def _groom_points(st: GroomStyle, n: int, mesh: Any, seed: Any, segments: int,
                  colliders: dict[str, Any]) -> np.ndarray:
    """The points (n · (segments + 1), 3) float32 of ``groom_hair``'s strands."""
    n_pts = segments + 1
    (s_roots, s_guides, s_len, s_phase, s_jit, s_amp, s_freq, s_frizz,
     s_clump) = np.random.SeedSequence(seed).spawn(9)

    g_roots, g_groups, guides, n1, n2 = _guides(st, mesh, segments, s_guides, colliders)
    g_phase = np.random.default_rng(s_phase).uniform(0.0, 2.0 * np.pi, len(guides))

    roots, _, faces = _scalp_samples(n, mesh, s_roots)
    groups = _groups(roots, st)
    sides = _sides(roots, st).astype(np.float32)
    cands = _face_candidates(mesh, g_roots, g_groups)
    u_len = np.random.default_rng(s_len).random(n)
    phase_jit = np.random.default_rng(s_jit).standard_normal(n)
    amp = np.random.default_rng(s_amp).uniform(0.7, 1.3, n)
    freq = np.random.default_rng(s_freq).uniform(0.85, 1.15, n)
    clump_c = np.random.default_rng(s_clump).uniform(0.75, 1.0, n)
    frizz_rng = np.random.default_rng(s_frizz)

    f32 = np.float32
    g_off = (guides - g_roots[:, None, :]).astype(f32)  # (G, P, 3) offsets from the root
    guides32 = guides.astype(f32)
    n1, n2 = n1.astype(f32), n2.astype(f32)
    t = np.arange(n_pts, dtype=np.float64) / segments
    pull = (st.clump * t ** st.clump_shape).astype(f32)[None, :, None]
    ramp = np.clip(t / 0.1, 0.0, 1.0)
    ramp = ramp * ramp * (3.0 - 2.0 * ramp)
    frizz_profile = (st.frizz * t ** 1.5).astype(f32)[None, :, None]
    curls = st.curl != "none" and st.curl_radius > 0 and st.curl_frequency > 0
    points = np.empty((n * n_pts, 3), dtype=np.float32)
    for a in range(0, n, _CHILD_BLOCK):
        sl = slice(a, min(a + _CHILD_BLOCK, n))
        c = sl.stop - sl.start
        r = roots[sl]
        # The 3 nearest guides of the same group among the face's candidates.
        cand = cands[faces[sl], groups[sl] + 1]  # (C, K)
        diff = r[:, None, :] - g_roots[cand]
        d = np.sqrt(np.einsum("ckj,ckj->ck", diff, diff))
        d += _GROUP_PENALTY * (g_groups[cand] != groups[sl, None])
        order = np.argsort(d, axis=1)[:, :3]
        near = np.take_along_axis(cand, order, axis=1)
        w = 1.0 / (np.take_along_axis(d, order, axis=1) + 1e-3) ** 2
        w = (w / w.sum(axis=1, keepdims=True)).astype(f32)
        curve = r.astype(f32)[:, None, :] + w[:, 0, None, None] * g_off[near[:, 0]]
        curve += w[:, 1, None, None] * g_off[near[:, 1]]
        curve += w[:, 2, None, None] * g_off[near[:, 2]]
        j0 = near[:, 0]
        curve += (clump_c[sl].astype(f32)[:, None, None] * pull) * (guides32[j0] - curve)
        if curls:
            arc = t * st.length
            ang = (2.0 * np.pi * st.curl_frequency * freq[sl, None] * arc[None, :]
                   + g_phase[j0][:, None] + 0.6 * phase_jit[sl, None])
            a_k = (st.curl_radius * amp[sl, None] * ramp[None, :])
            if st.curl == "wave":
                curve += (a_k * np.sin(ang)).astype(f32)[..., None] * n1[j0]
            else:
                curve += (a_k * np.cos(ang)).astype(f32)[..., None] * n1[j0]
                curve += (a_k * np.sin(ang)).astype(f32)[..., None] * n2[j0]
        frac = _length_fractions(curve, groups[sl], u_len[sl], st, segments)
        # Cut: resample the first `frac` of each curve at n_pts evenly spaced indices.
        fi = t[None, :] * segments * frac[:, None]
        lo = np.minimum(fi.astype(np.int64), segments - 1)
        fr = (fi - lo).astype(f32)[..., None]
        flat = curve.reshape(-1, 3)
        base = (np.arange(c) * n_pts)[:, None] + lo
        curve = flat[base] * (1.0 - fr) + flat[base + 1] * fr
        if st.frizz > 0:
            curve += frizz_profile * frizz_rng.standard_normal((c, n_pts, 3), dtype=f32)
        push_out_of_colliders(curve[:, 1:], colliders, sides[sl, None])
        points[sl.start * n_pts:sl.stop * n_pts] = curve.reshape(-1, 3)
    return points
