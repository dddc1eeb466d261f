"""Hair geometry: the strand model, the Cem Yuksel HAIR file format, and strand generators.

A hair model is a set of polyline strands stored flat: ``points`` (N, 3) holds every vertex of
every strand, root first, and ``counts`` (S,) says how many vertices each strand has, so strand
``s`` is ``points[offsets[s]:offsets[s + 1]]``. Optional per-point ``thickness``,
``transparency`` and ``colors`` arrays follow the HAIR format [Y]; where an array is absent the
model's ``default_*`` value applies to every point (``point_thickness()`` and friends resolve
either case to a full array).

Decisions
---------
Validation
    An in-memory ``HairModel`` with a bad field (shape, dtype, value) raises ``ValueError``
    naming the field; ``HairFileError`` is kept for bytes read from a file (and for a file
    that cannot be read at all). ``subset`` raises ``IndexError`` for an index out of range.
    Every strand must have at least one point; a model with no strands is allowed in
    memory (``drawable()`` can produce one) but cannot be written.
    Points, thickness, transparency and colours must be finite; thickness must be ≥ 0.
    Arrays are copied on construction and made read-only, so a validated model stays valid.
Tangents
    ``tangents()`` is the central difference of *unit* segment directions (the bisector of the
    incoming and outgoing segment), one-sided at the ends. Unlike the plain central difference
    p[i+1] − p[i−1], the bisector never points backwards along either neighbouring segment,
    even where a strand folds back on itself, so the tangent's sign is always root → tip
    ([M03] shifts R toward the tip and TT/TRT toward the root, so the sign matters).
    Segments shorter than ``4·ε_f32·max(1, max|p|)`` (a few float32 ulps) count as
    zero-length: a point skips over them to its nearest distinct neighbour. A strand with no
    distinct points at all (including a one-point strand) gets the fallback tangent
    ``FALLBACK_TANGENT`` = (0, 1, 0), +y being "up" in every bundled asset; at an exact
    hairpin (incoming = −outgoing) the outgoing direction is used. Computed in float64 with
    no per-point Python loop (nearest distinct neighbours by running min/max).
Index buffer
    ``offsets`` has S + 1 entries. ``line_strip_indices()`` skips strands of fewer than two
    points (call ``drawable()`` first to drop all-identical strands too) and puts one
    ``PRIMITIVE_RESTART`` between consecutive strands, none at the ends.
HAIR reader
    Little-endian, 128-byte header as in [Y]. The reader rejects: a file shorter than the
    header, a signature other than ``HAIR``, zero strands, flag bits above 16 (unknown
    arrays would shift every later offset, so guessing would read garbage), a file without
    the points array, per-strand point counts whose sum differs from the header's point count,
    arrays running past the end of the file, non-finite values, and negative thickness. Every
    message names the byte offset. All sizes are checked against the file length before any
    array is allocated, so memory stays bounded by the file size. Bytes after the last array
    are ignored (as cyHairFile does). A non-finite header default whose array is present in
    the file is unused and replaced by the cyHairFile default (thickness 1, transparency 0,
    colour white); one whose array is absent is an error. ``bytes``-like input is file
    *content*; ``str``/``os.PathLike`` is a path.
HAIR writer
    Chooses flags minimally: the segments array only when strands differ in length, and a
    per-point array only when its values are not all equal (a uniform array is stored as the
    header default). ``flags=`` forces an exact set of arrays; an array forced on that the
    model lacks is written filled with the default, an array forced off must be uniform.
    Strands longer than 65536 points do not fit the uint16 segments field and are refused.
    Writes go to a temporary file in the target folder followed by ``os.replace``, so a
    failed write never clobbers an existing file.
Generators
    Seeded, deterministic (``numpy.random.default_rng``) and vectorised over strands. A strand
    leaves the scalp ``lift_deg`` above its tangent plane, tilted downhill in the vertical
    plane through the normal; its elevation then relaxes exponentially toward straight down
    at a rate set by ``gravity`` while its azimuth stays that of the normal (plus jitter),
    so crown hair arcs over and falls. ``wavy`` adds a planar sine
    perpendicular to the bending plane; ``curly`` adds a helix about the centreline. The
    amplitude ramps up from zero over the first 15 % of the strand so every root lies exactly
    on the scalp. Collision is with an ellipsoid standing in for the head (points pushed
    radially out, roots untouched). ``length`` is the centreline length.
Assets
    ``scripts/make_assets.py`` writes ``assets/head/head.obj`` (the bundled head, radius ≈ 1,
    +y up, face toward +z) and ``assets/hair/{straight_2k,wavy_2k,curly_1k}.hair``, each
    ``generate_hair(n, style, scalp="head", seed=0)`` (curly with ``segments=63``).
    ``DEFAULT_HAIR`` = ``hair/wavy_2k.hair`` is the bundled example file: the same model as
    ``generate_hair(2000, "wavy", scalp="head", seed=0)`` (a test holds the two together),
    stored so that tools without the generator can load it. (The default scene grows its own
    hair procedurally: see ``marschner_wgpu.scene``.)

References
----------
[Y]   Cem Yuksel, "HAIR model file format", http://www.cemyuksel.com/research/hairmodels/
      (reference reader/writer: cyHairFile.h).
[M03] Marschner, Jensen, Cammarano, Worley, Hanrahan, "Light Scattering from Human Hair
      Fibers", SIGGRAPH 2003.

Examples
--------
>>> m = HairModel(points=[[0, 0, 0], [0, 1, 0], [0, 2, 0]], counts=[3])
>>> m.n_strands, m.n_points
(1, 3)
>>> m.tangents()[0].tolist()
[0.0, 1.0, 0.0]
>>> read_hair(encode_hair(m)).points.shape
(3, 3)
"""

from __future__ import annotations

import dataclasses
import os
import struct
import tempfile
from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from marschner_wgpu.errors import HairFileError

__all__ = [
    "DEFAULT_HAIR",
    "FALLBACK_TANGENT",
    "HAIR_FLAG_COLORS",
    "HAIR_FLAG_POINTS",
    "HAIR_FLAG_SEGMENTS",
    "HAIR_FLAG_THICKNESS",
    "HAIR_FLAG_TRANSPARENCY",
    "HAIR_HEADER_SIZE",
    "HEAD_MESH",
    "HEAD_SCALP_CONE",
    "PRIMITIVE_RESTART",
    "HairModel",
    "asset_path",
    "decode_hair",
    "encode_hair",
    "generate_hair",
    "grow_strands",
    "load_default_hair",
    "load_head_mesh",
    "mesh_collider",
    "read_hair",
    "sample_scalp",
    "vertex_normals",
    "write_hair",
]

#: HAIR header flag bits [Y].
HAIR_FLAG_SEGMENTS = 1
HAIR_FLAG_POINTS = 2
HAIR_FLAG_THICKNESS = 4
HAIR_FLAG_TRANSPARENCY = 8
HAIR_FLAG_COLORS = 16
_KNOWN_FLAGS = 31
#: Size of the HAIR header in bytes [Y].
HAIR_HEADER_SIZE = 128
_INFO_SIZE = 88
# signature, strands, points, flags, default segments, default thickness, default
# transparency, default colour (3), info: 4 + 4·4 + 4 + 4 + 12 + 88 = 128 bytes.
_HEADER = struct.Struct("<4sIIIIff3f88s")
assert _HEADER.size == HAIR_HEADER_SIZE
#: cyHairFile defaults [Y], used where a header default is unused and non-finite.
_CY_DEFAULT_THICKNESS = 1.0
_CY_DEFAULT_TRANSPARENCY = 0.0
_CY_DEFAULT_COLOR = (1.0, 1.0, 1.0)
#: Most points a strand can have in a HAIR file (uint16 segments + 1).
_MAX_STRAND_POINTS = 65536

#: Index value that restarts a line strip (wgpu ``strip_index_format="uint32"``).
PRIMITIVE_RESTART = 0xFFFFFFFF
#: Tangent given to every point of a strand whose points are all identical.
FALLBACK_TANGENT = (0.0, 1.0, 0.0)
#: Bundled head mesh, relative to the assets folder (see ``asset_path``).
HEAD_MESH = "head/head.obj"
#: Scalp cone on a head mesh (half-angle degrees, axis): tilted back so hair covers crown,
#: sides and back but not the face or the neck.
HEAD_SCALP_CONE = (75.0, (0.0, 1.0, -0.35))
#: Hair model of the default scene, relative to the assets folder.
DEFAULT_HAIR = "hair/wavy_2k.hair"

_F32_MAX = float(np.finfo(np.float32).max)
# Segments shorter than this many float32 ulps of the model's scale count as zero-length.
_DEGENERATE_ULPS = 4.0

Style = Literal["straight", "wavy", "curly"]
PathLike = str | os.PathLike[str]


# --------------------------------------------------------------------------------------------
# Validation helpers
# --------------------------------------------------------------------------------------------


def _float_array(field: str, value: Any, shape_tail: tuple[int, ...]) -> np.ndarray:
    """Convert ``value`` to a fresh read-only float32 array of shape (n, *shape_tail)."""
    a = np.asarray(value)
    if a.dtype.kind not in "iuf":
        raise ValueError(f"HairModel.{field} must be a real numeric array; got dtype {a.dtype}")
    if a.size == 0:
        a = a.reshape((0, *shape_tail))
    if a.ndim != 1 + len(shape_tail) or a.shape[1:] != shape_tail:
        want = "(N" + "".join(f", {d}" for d in shape_tail) + ")"
        raise ValueError(f"HairModel.{field} must have shape {want}; got {a.shape}")
    if a.dtype.kind == "f":
        finite = np.isfinite(a)
        if not finite.all():
            bad = int(np.flatnonzero(~finite.reshape(len(a), -1).all(axis=1))[0])
            raise ValueError(f"HairModel.{field}[{bad}] is not finite: {a[bad]!r}")
        if a.dtype.itemsize > 4 and a.size and float(np.abs(a).max()) > _F32_MAX:
            raise ValueError(f"HairModel.{field} has values beyond the float32 range")
    out = np.array(a, dtype=np.float32, order="C", copy=True)
    out.flags.writeable = False
    return out


def _finite_scalar(field: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"HairModel.{field} must be a real number; got {value!r}") from None
    if not np.isfinite(v) or abs(v) > _F32_MAX:
        raise ValueError(f"HairModel.{field} must be finite (float32); got {value!r}")
    return float(np.float32(v))


def _unit(v: np.ndarray) -> np.ndarray:
    """Normalise rows of a float64 array; rows of zero length stay zero."""
    n = np.sqrt(np.einsum("...i,...i->...", v, v))[..., None]
    return np.divide(v, n, out=np.zeros_like(v), where=n > 0)


# --------------------------------------------------------------------------------------------
# The model
# --------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True, eq=False)
class HairModel:
    """Polyline strands stored flat, root first.

    Parameters
    ----------
    points : array_like, shape (N, 3)
        Every vertex of every strand, strand after strand, each root to tip (float32).
    counts : array_like, shape (S,)
        Number of vertices of each strand (uint32, each ≥ 1, summing to N).
    thickness, transparency : array_like, shape (N,), optional
        Per-point values; where absent, ``default_thickness``/``default_transparency`` apply.
    colors : array_like, shape (N, 3), optional
        Per-point linear RGB; where absent, ``default_color`` applies.
    default_thickness, default_transparency, default_color
        Values for every point when the per-point array is absent (cyHairFile defaults).
    info : str
        Free text stored in the HAIR header (at most 88 bytes of UTF-8 when written).

    Raises
    ------
    ValueError
        A field has the wrong shape, a non-finite value, or ``counts`` does not sum to N.
    """

    points: np.ndarray
    counts: np.ndarray
    thickness: np.ndarray | None = None
    transparency: np.ndarray | None = None
    colors: np.ndarray | None = None
    default_thickness: float = _CY_DEFAULT_THICKNESS
    default_transparency: float = _CY_DEFAULT_TRANSPARENCY
    default_color: tuple[float, float, float] = _CY_DEFAULT_COLOR
    info: str = ""

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        points = _float_array("points", self.points, (3,))
        set_(self, "points", points)
        c = np.asarray(self.counts)
        if c.size == 0:
            c = c.reshape(0)
        if c.ndim != 1:
            raise ValueError(f"HairModel.counts must have shape (S,); got {c.shape}")
        if c.dtype.kind == "f" and c.size:
            if not (np.isfinite(c).all() and (c == np.round(c)).all()):
                raise ValueError("HairModel.counts must hold whole numbers")
        elif c.dtype.kind not in "iuf":
            raise ValueError(f"HairModel.counts must be integers; got dtype {c.dtype}")
        if c.size and (c.min() < 1 or c.max() > 0xFFFFFFFF):
            bad = int(np.flatnonzero((c < 1) | (c > 0xFFFFFFFF))[0])
            raise ValueError(
                f"HairModel.counts[{bad}] = {c[bad].item()!r}: every strand needs 1 to "
                "2^32-1 points"
            )
        counts = np.array(c, dtype=np.uint32, copy=True)
        counts.flags.writeable = False
        set_(self, "counts", counts)
        total = int(counts.sum(dtype=np.int64))
        if total != len(points):
            raise ValueError(
                f"HairModel.counts sums to {total} but HairModel.points has {len(points)} rows"
            )
        n = len(points)
        for field, tail in (("thickness", ()), ("transparency", ()), ("colors", (3,))):
            v = getattr(self, field)
            if v is None:
                continue
            a = _float_array(field, v, tail)
            if len(a) != n:
                raise ValueError(f"HairModel.{field} has {len(a)} rows; points has {n}")
            set_(self, field, a)
        if self.thickness is not None and n and float(self.thickness.min()) < 0:
            bad = int(np.flatnonzero(self.thickness < 0)[0])
            raise ValueError(f"HairModel.thickness[{bad}] = {self.thickness[bad]} is negative")
        set_(self, "default_thickness", _finite_scalar("default_thickness", self.default_thickness))
        if self.default_thickness < 0:
            raise ValueError(f"HairModel.default_thickness = {self.default_thickness} < 0")
        set_(
            self,
            "default_transparency",
            _finite_scalar("default_transparency", self.default_transparency),
        )
        dc = tuple(self.default_color) if np.ndim(self.default_color) == 1 else ()
        if len(dc) != 3:
            raise ValueError(f"HairModel.default_color must be 3 numbers; got {dc!r}")
        set_(
            self,
            "default_color",
            tuple(_finite_scalar(f"default_color[{i}]", x) for i, x in enumerate(dc)),
        )
        if not isinstance(self.info, str):
            raise ValueError(f"HairModel.info must be a str; got {type(self.info).__name__}")

    # ---- sizes ---------------------------------------------------------------------------

    @property
    def n_strands(self) -> int:
        """Number of strands S."""
        return len(self.counts)

    @property
    def n_points(self) -> int:
        """Number of points N over all strands."""
        return len(self.points)

    @property
    def offsets(self) -> np.ndarray:
        """(S + 1,) int64 prefix sums: strand ``s`` is ``points[offsets[s]:offsets[s + 1]]``."""
        out = np.zeros(self.n_strands + 1, dtype=np.int64)
        np.cumsum(self.counts, dtype=np.int64, out=out[1:])
        return out

    def strand_ids(self) -> np.ndarray:
        """(N,) int64: index of the strand each point belongs to."""
        return np.repeat(np.arange(self.n_strands, dtype=np.int64), self.counts)

    def strand(self, s: int) -> np.ndarray:
        """Points (count, 3) of strand ``s``."""
        o = self.offsets
        if not -self.n_strands <= s < self.n_strands:
            raise IndexError(f"strand {s} out of range for {self.n_strands} strands")
        s %= self.n_strands
        return self.points[o[s] : o[s + 1]]

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounds ``(lo, hi)``, each (3,) float32.

        Raises
        ------
        ValueError
            The model has no points.
        """
        if self.n_points == 0:
            raise ValueError("HairModel.bounds(): the model has no points")
        return self.points.min(axis=0), self.points.max(axis=0)

    # ---- per-point attributes ------------------------------------------------------------

    def point_thickness(self) -> np.ndarray:
        """(N,) float32 thickness: the array, or the default repeated."""
        if self.thickness is not None:
            return self.thickness
        return np.full(self.n_points, self.default_thickness, dtype=np.float32)

    def point_transparency(self) -> np.ndarray:
        """(N,) float32 transparency: the array, or the default repeated."""
        if self.transparency is not None:
            return self.transparency
        return np.full(self.n_points, self.default_transparency, dtype=np.float32)

    def point_colors(self) -> np.ndarray:
        """(N, 3) float32 colours: the array, or the default repeated."""
        if self.colors is not None:
            return self.colors
        return np.tile(np.asarray(self.default_color, dtype=np.float32), (self.n_points, 1))

    # ---- geometry ------------------------------------------------------------------------

    def _segment_is_distinct(self) -> np.ndarray:
        """(max(N-1, 0),) bool: segment j (point j → j+1) lies inside a strand and has length."""
        n = self.n_points
        if n < 2:
            return np.zeros(max(n - 1, 0), dtype=bool)
        p = self.points.astype(np.float64)
        d = p[1:] - p[:-1]
        scale = max(1.0, float(np.abs(p).max()))
        tol = _DEGENERATE_ULPS * float(np.finfo(np.float32).eps) * scale
        with np.errstate(under="ignore"):  # squares of tiny steps underflow to 0: correct
            ok = np.einsum("ij,ij->i", d, d) > tol * tol
        ends = self.offsets[1:-1] - 1  # last point of every strand but the final one
        ok[ends] = False
        return ok

    def tangents(self) -> np.ndarray:
        """Unit tangents (N, 3) float32, root → tip; never NaN.

        The tangent at point i is the normalised sum of the unit directions of its nearest
        distinct incoming and outgoing segments (one of them at a strand's ends); see the
        module docstring for the degenerate cases.
        """
        n = self.n_points
        out = np.empty((n, 3), dtype=np.float32)
        out[:] = FALLBACK_TANGENT
        if n < 2:
            return out
        p = self.points.astype(np.float64)
        ok = self._segment_is_distinct()
        u = _unit(p[1:] - p[:-1])  # (N-1, 3)
        seg = np.arange(n - 1)
        # Nearest distinct outgoing segment j >= i, and incoming segment j <= i-1.
        nxt = np.where(ok, seg, n - 1)
        nxt = np.minimum.accumulate(nxt[::-1])[::-1]
        nxt = np.append(nxt, n - 1)  # point N-1 has no outgoing segment
        prv = np.maximum.accumulate(np.where(ok, seg, -1))
        prv = np.insert(prv, 0, -1)  # point 0 has no incoming segment
        sid = self.strand_ids()
        off = self.offsets
        start, end = off[sid], off[sid + 1] - 1  # first and last point of each point's strand
        has_f = nxt < end  # segment nxt joins nxt → nxt+1 ≤ end
        has_b = prv >= start
        f = np.where(has_f[:, None], u[np.minimum(nxt, n - 2)], 0.0)
        b = np.where(has_b[:, None], u[np.maximum(prv, 0)], 0.0)
        t = f + b
        # Hairpin (f ≈ −b, the bisector is lost in rounding): use the outgoing direction.
        lost = (np.einsum("ij,ij->i", t, t) < 1e-12) & has_f
        t[lost] = f[lost]
        good = has_f | has_b
        with np.errstate(under="ignore"):  # a component below f32's range is 0: correct
            out[good] = _unit(t[good])
        return out

    def drawable(self) -> tuple[HairModel, int]:
        """Drop strands that cannot be drawn: fewer than 2 points, or all points identical.

        Returns
        -------
        model : HairModel
            The remaining strands, in order.
        skipped : int
            How many strands were dropped.
        """
        if self.n_strands == 0:
            return self, 0
        ok = self._segment_is_distinct()
        # A strand is drawable when it contains at least one distinct segment.
        csum = np.concatenate([[0], np.cumsum(ok, dtype=np.int64)])
        off = self.offsets
        lo = off[:-1]
        hi = np.maximum(off[1:] - 1, lo)  # segments lo .. hi-1 lie inside the strand
        keep = csum[np.minimum(hi, len(ok))] - csum[np.minimum(lo, len(ok))] > 0
        keep &= self.counts >= 2
        skipped = int((~keep).sum())
        if skipped == 0:
            return self, 0
        return self.subset(np.flatnonzero(keep)), skipped

    def line_strip_indices(self) -> np.ndarray:
        """Index buffer (uint32) for a line-strip draw with primitive restart.

        Strands of fewer than two points are skipped; ``PRIMITIVE_RESTART`` (0xFFFFFFFF)
        separates consecutive strands (none before the first or after the last).
        """
        keep = self.counts >= 2
        if not keep.any():
            return np.zeros(0, dtype=np.uint32)
        point_keep = np.repeat(keep, self.counts)
        idx = np.flatnonzero(point_keep).astype(np.uint32)
        kept_counts = self.counts[keep].astype(np.int64)
        breaks = np.cumsum(kept_counts)[:-1]
        return np.insert(idx, breaks, np.uint32(PRIMITIVE_RESTART))

    # ---- derived models ------------------------------------------------------------------

    def _replace(self, **kw: Any) -> HairModel:
        return dataclasses.replace(self, **kw)

    def transformed(self, matrix: npt.ArrayLike) -> HairModel:
        """Apply a 4×4 affine matrix (column-vector convention, ``p' = M @ [p, 1]``).

        Thickness (array and default) scales by ``|det M₃ₓ₃|^(1/3)``, the mean linear scale.

        Raises
        ------
        ValueError
            ``matrix`` is not a finite 4×4 affine matrix, or the result leaves float32 range.
        """
        m = np.asarray(matrix, dtype=np.float64)
        if m.shape != (4, 4) or not np.isfinite(m).all():
            raise ValueError(f"transformed(): matrix must be a finite 4x4 array; got {m.shape}")
        if not np.array_equal(m[3], [0.0, 0.0, 0.0, 1.0]):
            raise ValueError(f"transformed(): matrix must be affine (last row 0 0 0 1); got {m[3]}")
        with np.errstate(over="ignore", invalid="ignore"):
            p = self.points.astype(np.float64) @ m[:3, :3].T + m[:3, 3]
        if p.size and not (np.isfinite(p).all() and float(np.abs(p).max()) <= _F32_MAX):
            raise ValueError("transformed(): the transformed points leave the float32 range")
        s = float(abs(np.linalg.det(m[:3, :3]))) ** (1.0 / 3.0)
        th = None if self.thickness is None else self.thickness.astype(np.float64) * s
        return self._replace(points=p, thickness=th, default_thickness=self.default_thickness * s)

    def subset(self, strands: npt.ArrayLike) -> HairModel:
        """The strands selected by an index array (in that order) or a boolean mask (S,).

        Raises
        ------
        IndexError
            An index is out of range.
        ValueError
            A boolean mask has the wrong length.
        """
        sel = np.asarray(strands)
        if sel.dtype == bool:
            if sel.shape != (self.n_strands,):
                raise ValueError(
                    f"subset(): mask has shape {sel.shape}; expected ({self.n_strands},)"
                )
            sel = np.flatnonzero(sel)
        sel = sel.reshape(-1)
        if sel.size and sel.dtype.kind not in "iu":
            raise ValueError(f"subset(): strand indices must be integers; got {sel.dtype}")
        sel = sel.astype(np.int64)
        if sel.size and (sel.min() < -self.n_strands or sel.max() >= self.n_strands):
            raise IndexError(f"subset(): strand index out of range for {self.n_strands} strands")
        sel %= max(self.n_strands, 1)
        counts = self.counts[sel].astype(np.int64)
        starts = self.offsets[:-1][sel]
        out_start = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
        pidx = np.repeat(starts - out_start, counts) + np.arange(int(counts.sum()))

        def take(a: np.ndarray | None) -> np.ndarray | None:
            return None if a is None else a[pidx]

        return self._replace(
            points=self.points[pidx],
            counts=counts,
            thickness=take(self.thickness),
            transparency=take(self.transparency),
            colors=take(self.colors),
        )

    @classmethod
    def concat(cls, models: Sequence[HairModel]) -> HairModel:
        """Join models strand after strand; defaults and info come from the first.

        A per-point array is kept when any model has it or the models' defaults differ;
        models without it contribute their own default values.
        """
        models = list(models)
        if not models:
            raise ValueError("HairModel.concat(): need at least one model")
        first = models[0]

        def join(field: str, getter: str, default: str) -> np.ndarray | None:
            if all(getattr(m, field) is None for m in models) and all(
                getattr(m, default) == getattr(first, default) for m in models
            ):
                return None
            return np.concatenate([getattr(m, getter)() for m in models])

        return cls(
            points=np.concatenate([m.points for m in models]),
            counts=np.concatenate([m.counts for m in models]),
            thickness=join("thickness", "point_thickness", "default_thickness"),
            transparency=join("transparency", "point_transparency", "default_transparency"),
            colors=join("colors", "point_colors", "default_color"),
            default_thickness=first.default_thickness,
            default_transparency=first.default_transparency,
            default_color=first.default_color,
            info=first.info,
        )


# --------------------------------------------------------------------------------------------
# HAIR format
# --------------------------------------------------------------------------------------------


def _uniform(a: np.ndarray) -> bool:
    return len(a) == 0 or bool((a == a[0]).all())


def encode_hair(model: HairModel, info: str | None = None, *, flags: int | None = None) -> bytes:
    """Serialise ``model`` to HAIR bytes [Y].

    Parameters
    ----------
    model : HairModel
        At least one strand, each of at most 65536 points.
    info : str, optional
        Header text (≤ 88 bytes of UTF-8); defaults to ``model.info``.
    flags : int, optional
        Exact set of arrays to write (bits of ``HAIR_FLAG_*``, must include
        ``HAIR_FLAG_POINTS``). By default the minimal set is chosen (see module docstring).

    Raises
    ------
    ValueError
        The model cannot be written with these flags, or ``info`` is too long.
    """
    if model.n_strands == 0:
        raise ValueError("encode_hair(): a HAIR file needs at least one strand")
    if int(model.counts.max()) > _MAX_STRAND_POINTS:
        raise ValueError(
            f"encode_hair(): a strand has {int(model.counts.max())} points; HAIR stores at most "
            f"{_MAX_STRAND_POINTS} (uint16 segments)"
        )
    text = (model.info if info is None else info).encode("utf-8")
    if len(text) > _INFO_SIZE:
        raise ValueError(f"encode_hair(): info is {len(text)} bytes; at most {_INFO_SIZE} fit")

    counts_uniform = bool((model.counts == model.counts[0]).all())
    attrs = (
        (HAIR_FLAG_THICKNESS, "thickness", model.point_thickness()),
        (HAIR_FLAG_TRANSPARENCY, "transparency", model.point_transparency()),
        (HAIR_FLAG_COLORS, "colors", model.point_colors()),
    )
    if flags is None:
        flags = HAIR_FLAG_POINTS | (0 if counts_uniform else HAIR_FLAG_SEGMENTS)
        for bit, _, values in attrs:
            if not _uniform(values):
                flags |= bit
    else:
        flags = int(flags)
        if flags & ~_KNOWN_FLAGS:
            raise ValueError(f"encode_hair(): unknown flag bits {flags & ~_KNOWN_FLAGS:#x}")
        if not flags & HAIR_FLAG_POINTS:
            raise ValueError("encode_hair(): flags must include HAIR_FLAG_POINTS (2)")
        if not flags & HAIR_FLAG_SEGMENTS and not counts_uniform:
            raise ValueError(
                "encode_hair(): strands differ in length, so flags need HAIR_FLAG_SEGMENTS (1)"
            )
        for bit, name, values in attrs:
            if not flags & bit and not _uniform(values):
                raise ValueError(f"encode_hair(): {name} varies per point, so flags need bit {bit}")

    def default_of(values: np.ndarray, fallback: Any) -> Any:
        # Header default: the uniform value when the array is omitted, else the model's.
        return values[0] if len(values) else fallback

    d_thick = model.default_thickness
    d_trans = model.default_transparency
    d_color: Sequence[float] = model.default_color
    if not flags & HAIR_FLAG_THICKNESS:
        d_thick = float(default_of(attrs[0][2], d_thick))
    if not flags & HAIR_FLAG_TRANSPARENCY:
        d_trans = float(default_of(attrs[1][2], d_trans))
    if not flags & HAIR_FLAG_COLORS:
        d_color = [float(x) for x in default_of(attrs[2][2], d_color)]

    d_segments = int(model.counts[0]) - 1
    parts = [
        _HEADER.pack(
            b"HAIR",
            model.n_strands,
            model.n_points,
            flags,
            d_segments,
            d_thick,
            d_trans,
            *d_color,
            text.ljust(_INFO_SIZE, b"\0"),
        )
    ]
    if flags & HAIR_FLAG_SEGMENTS:
        parts.append((model.counts.astype(np.int64) - 1).astype("<u2").tobytes())
    parts.append(model.points.astype("<f4").tobytes())
    for bit, _, values in attrs:
        if flags & bit:
            parts.append(values.astype("<f4").tobytes())
    return b"".join(parts)


def write_hair(
    path: PathLike, model: HairModel, info: str | None = None, *, flags: int | None = None
) -> int:
    """Write ``model`` to a HAIR file atomically; returns the flags written.

    The bytes are built first (so a model that cannot be written touches no file), then
    written to a temporary file in the same folder, flushed, and moved over ``path`` with
    ``os.replace``. See ``encode_hair`` for the parameters.
    """
    data = encode_hair(model, info, flags=flags)
    path = Path(path)
    try:
        mode = path.stat().st_mode & 0o777  # keep an existing file's permissions
    except FileNotFoundError:
        mode = 0o644
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.chmod(tmp, mode)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return struct.unpack_from("<I", data, 12)[0]


def _check_finite(name: str, a: np.ndarray, offset: int, item_bytes: int) -> None:
    rows = a.reshape(len(a), -1)
    finite = np.isfinite(rows).all(axis=1)
    if not finite.all():
        i = int(np.flatnonzero(~finite)[0])
        kind = "NaN" if np.isnan(rows[i]).any() else "infinite"
        raise HairFileError(
            f"{name} {i} is {kind} ({rows[i].tolist()}) at byte offset {offset + i * item_bytes}"
        )


def decode_hair(data: bytes | bytearray | memoryview) -> HairModel:
    """Parse HAIR file content [Y]; see ``read_hair``."""
    buf = memoryview(data).cast("B")
    size = len(buf)
    if size < HAIR_HEADER_SIZE:
        raise HairFileError(
            f"truncated header: the file has {size} bytes, the header needs "
            f"{HAIR_HEADER_SIZE} (data ends at byte offset {size})"
        )
    (sig, n_strands, n_points, flags, d_segments, d_thick, d_trans, cr, cg, cb, info_raw) = (
        _HEADER.unpack_from(buf, 0)
    )
    if sig != b"HAIR":
        raise HairFileError(f"bad signature {sig!r} at byte offset 0: expected b'HAIR'")
    if n_strands == 0:
        raise HairFileError("no strands: the strand count at byte offset 4 is 0")
    if flags & ~_KNOWN_FLAGS:
        raise HairFileError(
            f"unknown flag bits {flags & ~_KNOWN_FLAGS:#x} in flags {flags:#x} at byte offset 12 "
            f"(known: {_KNOWN_FLAGS:#x})"
        )
    if not flags & HAIR_FLAG_POINTS:
        raise HairFileError(
            f"no points array: flags {flags:#x} at byte offset 12 lack bit 2, so the file has "
            "no geometry"
        )

    def need(name: str, offset: int, nbytes: int) -> None:
        if offset + nbytes > size:
            raise HairFileError(
                f"truncated {name} array: it needs {nbytes} bytes from byte offset {offset} "
                f"(to {offset + nbytes}) but the file ends at byte offset {size}"
            )

    offset = HAIR_HEADER_SIZE
    if flags & HAIR_FLAG_SEGMENTS:
        need("segments", offset, 2 * n_strands)
        segments = np.frombuffer(buf, dtype="<u2", count=n_strands, offset=offset)
        counts = segments.astype(np.int64) + 1
        total = int(counts.sum())
        if total != n_points:
            raise HairFileError(
                f"counts disagree: the segments array at byte offset {offset} gives "
                f"{total} points (sum of segments + 1) but the header says {n_points} "
                "(byte offset 8)"
            )
        offset += 2 * n_strands
    else:
        total = n_strands * (d_segments + 1)
        if total != n_points:
            raise HairFileError(
                f"counts disagree: {n_strands} strands × (default segments {d_segments} + 1) "
                f"= {total} points (byte offsets 4, 16) but the header says {n_points} "
                "(byte offset 8)"
            )
        counts = None  # allocated once the arrays are known to fit in the file

    layout = [("points", HAIR_FLAG_POINTS, 3)]
    layout += [("thickness", HAIR_FLAG_THICKNESS, 1), ("transparency", HAIR_FLAG_TRANSPARENCY, 1)]
    layout += [("colors", HAIR_FLAG_COLORS, 3)]
    # Check every array fits in the file before reading (and so allocating) any of them.
    starts: dict[str, int] = {}
    end = offset
    for name, bit, width in layout:
        if flags & bit:
            need(name, end, 4 * width * n_points)
            starts[name] = end
            end += 4 * width * n_points

    if counts is None:
        counts = np.full(n_strands, d_segments + 1, dtype=np.int64)
    arrays: dict[str, np.ndarray] = {}
    for name, _bit, width in layout:
        if name not in starts:
            continue
        a = np.frombuffer(buf, dtype="<f4", count=width * n_points, offset=starts[name])
        a = a.reshape(n_points, 3) if width == 3 else a
        label = {"points": "point"}.get(name, f"{name} of point")
        _check_finite(label, a, starts[name], 4 * width)
        arrays[name] = a
    if "thickness" in arrays and n_points and float(arrays["thickness"].min()) < 0:
        i = int(np.flatnonzero(arrays["thickness"] < 0)[0])
        raise HairFileError(
            f"thickness of point {i} is negative ({arrays['thickness'][i]}) at byte offset "
            f"{starts['thickness'] + 4 * i}"
        )

    def header_default(name: str, value: float, off: int, present: bool, cy: float) -> float:
        if np.isfinite(value) and (name != "thickness" or value >= 0):
            return value
        if present:
            return cy  # unused: its array is in the file
        raise HairFileError(
            f"default {name} {value} at byte offset {off} is invalid and the file has no "
            f"{name} array"
        )

    d_thick = header_default("thickness", d_thick, 20, "thickness" in arrays, _CY_DEFAULT_THICKNESS)
    d_trans = header_default(
        "transparency", d_trans, 24, "transparency" in arrays, _CY_DEFAULT_TRANSPARENCY
    )
    color = tuple(
        header_default("colour", v, 28 + 4 * k, "colors" in arrays, _CY_DEFAULT_COLOR[k])
        for k, v in enumerate((cr, cg, cb))
    )
    info = info_raw.split(b"\0", 1)[0].decode("utf-8", errors="replace")
    return HairModel(
        points=arrays["points"],
        counts=counts,
        thickness=arrays.get("thickness"),
        transparency=arrays.get("transparency"),
        colors=arrays.get("colors"),
        default_thickness=d_thick,
        default_transparency=d_trans,
        default_color=color,
        info=info,
    )


def read_hair(source: PathLike | bytes | bytearray | memoryview) -> HairModel:
    """Read a HAIR file [Y].

    Parameters
    ----------
    source : str, os.PathLike, or bytes-like
        A path, or the file's content.

    Raises
    ------
    HairFileError
        The file cannot be read or is malformed; the message names the problem and the byte
        offset.
    """
    if isinstance(source, bytes | bytearray | memoryview):
        return decode_hair(source)
    try:
        data = Path(source).read_bytes()
    except OSError as e:
        raise HairFileError(f"cannot read HAIR file {os.fspath(source)!r}: {e}") from e
    try:
        return decode_hair(data)
    except HairFileError as e:
        raise HairFileError(f"{os.fspath(source)}: {e}") from None


# --------------------------------------------------------------------------------------------
# Assets
# --------------------------------------------------------------------------------------------


def asset_path(relative: str) -> Path:
    """Path of a bundled asset (e.g. ``HEAD_MESH``, ``DEFAULT_HAIR``) under
    ``marschner_wgpu/assets``."""
    return Path(str(resources.files("marschner_wgpu"))) / "assets" / relative


def load_default_hair() -> HairModel:
    """The bundled example hair, ``DEFAULT_HAIR`` (``generate_hair(2000, "wavy", ...)``)."""
    return read_hair(asset_path(DEFAULT_HAIR))


def load_head_mesh(path: PathLike | None = None) -> Any:
    """Load a triangle mesh (default: the bundled head ``HEAD_MESH``) as a ``trimesh.Trimesh``.

    Raises
    ------
    ValueError
        The file holds no triangles.
    """
    import trimesh

    p = asset_path(HEAD_MESH) if path is None else Path(path)
    mesh = trimesh.load(p, force="mesh")
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise ValueError(f"load_head_mesh(): {os.fspath(p)!r} holds no triangle mesh")
    return mesh


# --------------------------------------------------------------------------------------------
# Generators
# --------------------------------------------------------------------------------------------

Seed = int | np.random.SeedSequence


def _axis(axis: npt.ArrayLike) -> np.ndarray:
    a = np.asarray(axis, dtype=np.float64).reshape(-1)
    if a.shape != (3,) or not np.isfinite(a).all() or not np.dot(a, a) > 0:
        raise ValueError(f"axis must be a finite non-zero 3-vector; got {axis!r}")
    return a / np.sqrt(np.dot(a, a))


def _orthonormal_basis(w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors completing unit ``w`` (3,) to an orthonormal basis."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(w[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    e1 = np.cross(w, helper)
    e1 /= np.sqrt(np.dot(e1, e1))
    return e1, np.cross(w, e1)


def vertex_normals(vertices: npt.ArrayLike, faces: npt.ArrayLike) -> np.ndarray:
    """Area-weighted unit vertex normals (V, 3) float64 of a triangle mesh.

    The sum of the adjacent faces' edge cross products, normalised. Computed here rather
    than with ``trimesh.Trimesh.vertex_normals``, which needs scipy.
    """
    verts = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    tri = verts[faces]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    acc = np.zeros_like(verts)
    for k in range(3):
        np.add.at(acc, faces[:, k], cross)
    return _unit(acc)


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
        raise ValueError(f"sample_scalp(): n must be >= 0; got {n}")
    ax = _axis(axis)
    rng = np.random.default_rng(seed)
    cos_cap = -1.0 if cap_angle_deg is None else float(np.cos(np.radians(cap_angle_deg)))
    if mesh is None:
        if not radius > 0:
            raise ValueError(f"sample_scalp(): radius must be > 0; got {radius}")
        u = rng.random((n, 2))
        cos_t = 1.0 - u[:, 0] * (1.0 - cos_cap)
        sin_t = np.sqrt(np.clip(1.0 - cos_t * cos_t, 0.0, 1.0))
        phi = 2.0 * np.pi * u[:, 1]
        e1, e2 = _orthonormal_basis(ax)
        normals = (
            sin_t[:, None] * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2)
            + cos_t[:, None] * ax
        )
        normals = _unit(normals)
        return radius * normals, normals

    verts = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    tri = verts[faces]  # (F, 3, 3)
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area = 0.5 * np.sqrt(np.einsum("ij,ij->i", cross, cross))
    weight = area.copy()
    if cap_angle_deg is not None:
        centre = 0.5 * (verts.min(axis=0) + verts.max(axis=0))
        face_dir = _unit(tri.mean(axis=1) - centre)
        within = (_unit(cross) @ ax >= cos_cap) & (face_dir @ ax >= cos_cap)
        weight = np.where(within, area, 0.0)
    total = float(weight.sum())
    if not total > 0:
        raise ValueError("sample_scalp(): no mesh face of positive area lies in the scalp cone")
    cdf = np.cumsum(weight) / total
    u = rng.random((n, 3))
    f = np.minimum(np.searchsorted(cdf, u[:, 0], side="right"), len(faces) - 1)
    # Uniform barycentric coordinates (Osada et al. 2002): sqrt trick.
    r1 = np.sqrt(u[:, 1])
    bary = np.stack([1.0 - r1, r1 * (1.0 - u[:, 2]), r1 * u[:, 2]], axis=1)
    roots = np.einsum("nk,nkj->nj", bary, tri[f])
    vn = vertex_normals(verts, faces)
    normals = _unit(np.einsum("nk,nkj->nj", bary, vn[faces[f]]))
    flat = _unit(cross[f])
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
    thickness: float = 0.002,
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
    thickness : float
        ``default_thickness`` of the model (no per-point array is stored).
    seed : int or numpy.random.SeedSequence

    Returns
    -------
    HairModel
    """
    if style not in _STYLE_DEFAULTS:
        raise ValueError(
            f"grow_strands(): style must be one of {list(_STYLE_DEFAULTS)}; got {style!r}"
        )
    segments = int(segments)
    if not 1 <= segments < _MAX_STRAND_POINTS:
        raise ValueError(f"grow_strands(): segments must be 1..65535; got {segments}")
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
        ("thickness", thickness),
    ):
        if not (np.isfinite(v) and v >= 0):
            raise ValueError(f"grow_strands(): {name} must be finite and >= 0; got {v!r}")
    if not length > 0:
        raise ValueError("grow_strands(): length must be > 0")
    if lift_deg > 90:
        raise ValueError(f"grow_strands(): lift_deg must be in [0, 90]; got {lift_deg!r}")
    r = np.asarray(roots, dtype=np.float64)
    nrm = _unit(np.asarray(normals, dtype=np.float64))
    if r.ndim != 2 or r.shape[1] != 3 or nrm.shape != r.shape:
        raise ValueError(
            f"grow_strands(): roots and normals must both be (S, 3); got {r.shape}, {nrm.shape}"
        )
    if not (np.isfinite(r).all() and np.isfinite(nrm).all()):
        raise ValueError("grow_strands(): roots and normals must be finite")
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

    seg_len = (length * len_scale / segments)[:, None]  # (S, 1)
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

    if collider is not None:
        _push_out(centre[:, 1:], collider, 1.02)

    return HairModel(
        points=centre.reshape(-1, 3),
        counts=np.full(s_count, segments + 1, dtype=np.uint32),
        default_thickness=thickness,
        info=f"marschner_wgpu {style}",
    )


def _push_out(p: np.ndarray, collider: tuple[npt.ArrayLike, npt.ArrayLike], shell: float) -> None:
    """Move points of ``p`` (..., 3) inside ``shell`` × the ellipsoid radially onto it."""
    c = np.asarray(collider[0], dtype=np.float64).reshape(3)
    radii = np.asarray(collider[1], dtype=np.float64).reshape(3)
    if not (np.isfinite(c).all() and np.isfinite(radii).all() and (radii > 0).all()):
        raise ValueError(f"collider must be a finite centre and positive radii; got {collider!r}")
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
        mesh = load_head_mesh() if scalp == "head" else None
    elif isinstance(scalp, str | os.PathLike):
        mesh = load_head_mesh(scalp)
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
