"""The strand model: ``HairModel``, polyline strands stored flat, root first.

``points`` (N, 3) holds every vertex of every strand and ``counts`` (S,) how many each strand
has; optional per-point thickness, transparency and colours follow the HAIR format. Besides
validation the model computes what drawing needs: tangents (root → tip, never NaN), the
per-point strand radius with its tip taper (``point_radius``), the line-strip index buffer
with ``PRIMITIVE_RESTART``, bounds, and the drawable subset. The
edge cases (degenerate segments, hairpins, empty models) are written down in ``docs/hair.md``.

Examples
--------
>>> m = HairModel(points=[[0, 0, 0], [0, 1, 0], [0, 2, 0]], counts=[3])
>>> m.n_strands, m.n_points
(1, 3)
>>> m.tangents()[0].tolist()
[0.0, 1.0, 0.0]
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from marschner_wgpu.errors import ArgumentError

__all__ = [
    "DEFAULT_COLOR",
    "DEFAULT_RADIUS",
    "DEFAULT_TAPER",
    "DEFAULT_THICKNESS",
    "DEFAULT_TRANSPARENCY",
    "FALLBACK_TANGENT",
    "PRIMITIVE_RESTART",
    "TAPER_TIP_FRACTION",
    "HairModel",
    "offset_blocks",
    "register_format",
    "unit_rows",
]

#: Index value that restarts a line strip (wgpu ``strip_index_format="uint32"``).
PRIMITIVE_RESTART = 0xFFFFFFFF
#: Tangent given to every point of a strand whose points are all identical.
FALLBACK_TANGENT = (0.0, 1.0, 0.0)
#: cyHairFile defaults (docs/hair.md): the per-point values of a model that lacks the
#: per-point array, and what the HAIR reader uses where a header default is unused and
#: non-finite. A ``default_thickness`` of exactly DEFAULT_THICKNESS is a placeholder, "no
#: size given": such points get DEFAULT_RADIUS (``HairModel.uniform_radius``).
DEFAULT_THICKNESS = 1.0
DEFAULT_TRANSPARENCY = 0.0
DEFAULT_COLOR = (1.0, 1.0, 1.0)

#: Strand radius (scene units) of a point with no thickness of its own: a 70 µm-diameter fibre
#: on a head of radius ≈ 10 cm, the bundled head's radius being ≈ 1 unit. The one source of
#: the scene's ``hair.radius`` default and of the Mitsuba export's radii (docs/hair.md, Radius).
DEFAULT_RADIUS = 3.5e-4
#: Fraction of each strand's arc length, at the tip end, over which the uniform radius tapers
#: (0: no taper); the scene's ``hair.taper`` default.
DEFAULT_TAPER = 0.15
#: Radius at the very tip as a fraction of the root radius: the taper ends here, not at 0, so
#: no drawn or path-traced strand point has zero width.
TAPER_TIP_FRACTION = 0.1

#: Points per block of the blockwise geometry (``tangents``, ``drawable``): their float64
#: temporaries are ≈ 250 bytes × this, whatever the model's size (a block holds whole strands,
#: so one longer strand makes a longer block).
BLOCK_POINTS = 1 << 18

_F32_MAX = float(np.finfo(np.float32).max)
# Segments shorter than this many float32 ulps of the model's scale count as zero-length.
_DEGENERATE_ULPS = 4.0


def _float_array(field: str, value: Any, shape_tail: tuple[int, ...]) -> np.ndarray:
    """Convert ``value`` to a fresh read-only float32 array of shape (n, *shape_tail); a
    read-only float32 array that owns its data is kept as it is (no copy)."""
    a = np.asarray(value)
    if a.dtype.kind not in "iuf":
        raise ArgumentError(f"HairModel.{field} must be a real numeric array; got dtype {a.dtype}")
    if a.size == 0:
        a = a.reshape((0, *shape_tail))
    if a.ndim != 1 + len(shape_tail) or a.shape[1:] != shape_tail:
        want = "(N" + "".join(f", {d}" for d in shape_tail) + ")"
        raise ArgumentError(f"HairModel.{field} must have shape {want}; got {a.shape}")
    if a.dtype.kind == "f":
        finite = np.isfinite(a)
        if not finite.all():
            bad = int(np.flatnonzero(~finite.reshape(len(a), -1).all(axis=1))[0])
            raise ArgumentError(f"HairModel.{field}[{bad}] is not finite: {a[bad]!r}")
        if a.dtype.itemsize > 4 and a.size and float(np.abs(a).max()) > _F32_MAX:
            raise ArgumentError(f"HairModel.{field} has values beyond the float32 range")
    if (a.dtype == np.float32 and a.flags.c_contiguous and not a.flags.writeable
            and a.flags.owndata):
        return a  # frozen already (another model's, a cached groom's): no copy to make
    out = np.array(a, dtype=np.float32, order="C", copy=True)
    out.flags.writeable = False
    return out


def _finite_scalar(field: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ArgumentError(f"HairModel.{field} must be a real number; got {value!r}") from None
    if not np.isfinite(v) or abs(v) > _F32_MAX:
        raise ArgumentError(f"HairModel.{field} must be finite (float32); got {value!r}")
    return float(np.float32(v))


def _diameter(radius: float) -> float:
    """``default_thickness`` for uniform radius ``radius``: 2·radius in float32, moved one ulp
    up where it would equal the placeholder ``DEFAULT_THICKNESS`` (1.0), which means "no size
    given" (``HairModel.uniform_radius``)."""
    d = np.float32(2.0 * radius)
    if d == np.float32(DEFAULT_THICKNESS):
        d = np.nextafter(d, np.float32(2.0))
    return float(d)


#: File suffix → (reader, writer) of the formats ``HairModel.load``/``save`` dispatch to; each
#: format module registers itself (``hairfile``: ``.hair``; ``usd``: ``.usd*``) when the
#: ``marschner_wgpu.hair`` package is imported, which any import of this module does first.
FILE_FORMATS: dict[str, tuple[Callable[..., HairModel], Callable[..., Any]]] = {}


def register_format(suffixes: Sequence[str], reader: Callable[..., HairModel],
                    writer: Callable[..., Any]) -> None:
    """Make ``HairModel.load(path)`` and ``save(path)`` use ``reader(path, **options)`` and
    ``writer(path, model)`` for files ending in any of ``suffixes`` (lower case, dot first)."""
    for suffix in suffixes:
        FILE_FORMATS[suffix] = (reader, writer)


def _format_of(path: str | os.PathLike[str], what: str) -> tuple[Callable[..., HairModel],
                                                                  Callable[..., Any]]:
    suffix = Path(path).suffix.lower()
    if suffix not in FILE_FORMATS:
        known = ", ".join(sorted(FILE_FORMATS))
        raise ArgumentError(f"HairModel.{what}(): {os.fspath(path)!r} has no hair file "
                            f"suffix; expected one of {known}")
    return FILE_FORMATS[suffix]


def unit_rows(v: np.ndarray) -> np.ndarray:
    """Normalise the rows (last axis) of a float64 array; rows of zero length stay zero."""
    n = np.sqrt(np.einsum("...i,...i->...", v, v))[..., None]
    return np.divide(v, n, out=np.zeros_like(v), where=n > 0)


def offset_blocks(offsets: np.ndarray, lo: int, hi: int,
                  block_points: int) -> list[tuple[int, int]]:
    """Consecutive ranges ``[a, b)`` covering items ``[lo, hi)`` of cumulative point
    ``offsets`` (item i holds points offsets[i] … offsets[i + 1] − 1), each of at most
    ``block_points`` points (one item when that item alone has more)."""
    out = []
    a = lo
    while a < hi:
        b = int(np.searchsorted(offsets, offsets[a] + block_points, side="right")) - 1
        b = min(max(b, a + 1), hi)
        out.append((a, b))
        a = b
    return out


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
        Values for every point when the per-point array is absent (cyHairFile defaults);
        ``default_thickness`` is a diameter, 1.0 (and 0) meaning "no size": see
        ``uniform_radius``.
    info : str
        Free text stored in the HAIR header (at most 88 bytes of UTF-8 when written).
    taper : float
        Fraction in [0, 1] of each strand's arc length, at the tip, over which the uniform
        radius tapers linearly to ``TAPER_TIP_FRACTION`` of itself (``point_radius``); not
        stored in HAIR files (the format has no field for it).

    Raises
    ------
    ArgumentError
        A field has the wrong shape, a non-finite value, or ``counts`` does not sum to N.
    """

    points: np.ndarray
    counts: np.ndarray
    thickness: np.ndarray | None = None
    transparency: np.ndarray | None = None
    colors: np.ndarray | None = None
    default_thickness: float = DEFAULT_THICKNESS
    default_transparency: float = DEFAULT_TRANSPARENCY
    default_color: tuple[float, float, float] = DEFAULT_COLOR
    info: str = ""
    taper: float = DEFAULT_TAPER

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        points = _float_array("points", self.points, (3,))
        set_(self, "points", points)
        c = np.asarray(self.counts)
        if c.size == 0:
            c = c.reshape(0)
        if c.ndim != 1:
            raise ArgumentError(f"HairModel.counts must have shape (S,); got {c.shape}")
        if c.dtype.kind == "f" and c.size:
            if not (np.isfinite(c).all() and (c == np.round(c)).all()):
                raise ArgumentError("HairModel.counts must hold whole numbers")
        elif c.dtype.kind not in "iuf":
            raise ArgumentError(f"HairModel.counts must be integers; got dtype {c.dtype}")
        if c.size and (c.min() < 1 or c.max() > 0xFFFFFFFF):
            bad = int(np.flatnonzero((c < 1) | (c > 0xFFFFFFFF))[0])
            raise ArgumentError(
                f"HairModel.counts[{bad}] = {c[bad].item()!r}: every strand needs 1 to "
                "2^32-1 points"
            )
        counts = np.array(c, dtype=np.uint32, copy=True)
        counts.flags.writeable = False
        set_(self, "counts", counts)
        total = int(counts.sum(dtype=np.int64))
        if total != len(points):
            raise ArgumentError(
                f"HairModel.counts sums to {total} but HairModel.points has {len(points)} rows"
            )
        n = len(points)
        for field, tail in (("thickness", ()), ("transparency", ()), ("colors", (3,))):
            v = getattr(self, field)
            if v is None:
                continue
            a = _float_array(field, v, tail)
            if len(a) != n:
                raise ArgumentError(f"HairModel.{field} has {len(a)} rows; points has {n}")
            set_(self, field, a)
        if self.thickness is not None and n and float(self.thickness.min()) < 0:
            bad = int(np.flatnonzero(self.thickness < 0)[0])
            raise ArgumentError(f"HairModel.thickness[{bad}] = {self.thickness[bad]} is negative")
        set_(self, "default_thickness", _finite_scalar("default_thickness", self.default_thickness))
        if self.default_thickness < 0:
            raise ArgumentError(f"HairModel.default_thickness = {self.default_thickness} < 0")
        set_(
            self,
            "default_transparency",
            _finite_scalar("default_transparency", self.default_transparency),
        )
        dc = tuple(self.default_color) if np.ndim(self.default_color) == 1 else ()
        if len(dc) != 3:
            raise ArgumentError(f"HairModel.default_color must be 3 numbers; got {dc!r}")
        set_(
            self,
            "default_color",
            tuple(_finite_scalar(f"default_color[{i}]", x) for i, x in enumerate(dc)),
        )
        if not isinstance(self.info, str):
            raise ArgumentError(f"HairModel.info must be a str; got {type(self.info).__name__}")
        set_(self, "taper", _finite_scalar("taper", self.taper))
        if not 0.0 <= self.taper <= 1.0:
            raise ArgumentError(f"HairModel.taper = {self.taper} must be in [0, 1]")

    # ---- files ---------------------------------------------------------------------------

    @classmethod
    def load(cls, path: str | os.PathLike[str], **options: Any) -> HairModel:
        """Read a hair file, its format picked by the suffix: ``.hair`` (``read_hair``) or
        ``.usd``/``.usda``/``.usdc``/``.usdz`` (``read_usd``, which takes the ``prim`` and
        ``time`` options; needs the ``[usd]`` extra).

        Raises
        ------
        ArgumentError
            An unknown suffix, or an option the format does not take.
        HairFileError
            The file is missing or malformed.
        """
        reader = _format_of(path, "load")[0]
        given = {k: v for k, v in options.items() if v is not None}
        if given and Path(path).suffix.lower() == ".hair":
            raise ArgumentError(f"HairModel.load(): {', '.join(sorted(given))} appl"
                                f"{'ies' if len(given) == 1 else 'y'} to USD files only, "
                                f"not to {os.fspath(path)!r}")
        return reader(path, **given)

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the model, in the format of the suffix: ``.hair`` (``write_hair``) or
        ``.usda``/``.usdc``/``.usd`` (``write_usd``: one linear ``BasisCurves`` prim; needs
        the ``[usd]`` extra). Written atomically; returns the path.

        Raises
        ------
        ArgumentError
            An unknown suffix, or a model the format cannot hold.
        """
        _format_of(path, "save")[1](path, self)
        return Path(path)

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
        ArgumentError
            The model has no points.
        """
        if self.n_points == 0:
            raise ArgumentError("HairModel.bounds(): the model has no points")
        cached = self.__dict__.get("_bounds")
        if cached is None:  # the model is immutable: computed once (the plan asks twice)
            lo, hi = self.points.min(axis=0), self.points.max(axis=0)
            lo.flags.writeable = hi.flags.writeable = False
            cached = (lo, hi)
            object.__setattr__(self, "_bounds", cached)
        return cached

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

    # ---- strand radius -------------------------------------------------------------------

    @property
    def uniform_radius(self) -> float:
        """Radius (scene units) of a point without a thickness of its own, before the taper:
        ``default_thickness / 2``, or :data:`DEFAULT_RADIUS` where ``default_thickness`` is
        0 or cyHairFile's placeholder 1.0 (most public HAIR files carry it; see
        ``docs/hair.md``, Radius)."""
        d = self.default_thickness
        return d / 2.0 if 0.0 < d != DEFAULT_THICKNESS else DEFAULT_RADIUS

    def with_radius(self, radius: float, taper: float | None = None) -> HairModel:
        """The same strands with uniform radius ``radius`` (scene units: every point without
        a positive per-point thickness) and, when given, tip ``taper``.

        Raises
        ------
        ArgumentError
            ``radius`` is not a positive finite number, or ``taper`` is not in [0, 1].
        """
        r = _finite_scalar("radius", radius)
        if not r > 0:
            raise ArgumentError(f"HairModel.with_radius(): radius must be > 0; got {radius!r}")
        return self._replace(default_thickness=_diameter(r),
                             taper=self.taper if taper is None else taper)

    def point_radius(self) -> np.ndarray:
        """(N,) float32 strand radius per point, scene units, tip taper included.

        A point's radius is its per-point ``thickness / 2`` where the model has a positive
        one (the HAIR thickness is a diameter; a per-point profile is used as given, not
        tapered again); else ``uniform_radius`` times the taper profile: 1 over the root
        ``1 − taper`` of the strand's arc length, then linear down to
        :data:`TAPER_TIP_FRACTION` at the tip. A strand of zero length keeps its full radius.
        Computed once per model (block by block, :data:`BLOCK_POINTS`) and remembered.
        """
        cached = self.__dict__.get("_point_radius")
        if cached is None:
            cached = self._point_radius()
            cached.flags.writeable = False
            object.__setattr__(self, "_point_radius", cached)
        return cached

    def _point_radius(self) -> np.ndarray:
        th = self.thickness
        if th is not None and (th > 0).all():
            return (th * np.float32(0.5)).astype(np.float32)
        out = np.full(self.n_points, self.uniform_radius, dtype=np.float32)
        if self.taper > 0 and self.n_points >= 2:
            off = self.offsets
            for a, b in self.strand_blocks():
                pa, pb = int(off[a]), int(off[b])
                out[pa:pb] *= self._block_taper(self.points[pa:pb].astype(np.float64),
                                                self.counts[a:b], self.taper)
        if th is not None:
            out = np.where(th > 0, th * np.float32(0.5), out).astype(np.float32)
        return out

    @staticmethod
    def _block_taper(p: np.ndarray, counts: np.ndarray, taper: float) -> np.ndarray:
        """(n,) float64 taper factor of the float64 points ``p`` of whole strands ``counts``."""
        d = p[1:] - p[:-1]
        seg = np.sqrt(np.einsum("ij,ij->i", d, d))
        counts = counts.astype(np.int64)
        off = np.zeros(len(counts) + 1, dtype=np.int64)
        np.cumsum(counts, out=off[1:])
        seg[off[1:-1] - 1] = 0.0  # the segment from a strand's tip to the next root
        arc = np.concatenate([[0.0], np.cumsum(seg)])  # arc length from the block's first point
        start = np.repeat(arc[off[:-1]], counts)
        length = np.repeat(arc[off[1:] - 1], counts) - start
        t = np.divide(arc - start, length, out=np.zeros_like(arc), where=length > 0)
        u = np.clip((t - (1.0 - taper)) / taper, 0.0, 1.0)
        return 1.0 - (1.0 - TAPER_TIP_FRACTION) * u

    # ---- geometry ------------------------------------------------------------------------

    def strand_blocks(self, lo: int = 0, hi: int | None = None,
                      block_points: int | None = None) -> list[tuple[int, int]]:
        """Consecutive strand ranges ``[a, b)`` covering strands ``[lo, hi)``, each of at most
        ``block_points`` points (default :data:`BLOCK_POINTS`; one strand when that strand
        alone has more)."""
        hi = self.n_strands if hi is None else int(hi)
        block_points = BLOCK_POINTS if block_points is None else int(block_points)
        return offset_blocks(self.offsets, int(lo), hi, block_points)

    def _degenerate_tolerance(self) -> float:
        """Segments shorter than this are zero-length: ``_DEGENERATE_ULPS`` float32 ulps of
        the model's scale max(1, max |p|) (one scale for the whole model)."""
        scale = 1.0
        if self.n_points:  # max |p| without an (N, 3) temporary
            scale = max(1.0, float(self.points.max()), -float(self.points.min()))
        return _DEGENERATE_ULPS * float(np.finfo(np.float32).eps) * scale

    @staticmethod
    def _distinct_in_block(p: np.ndarray, counts: np.ndarray, tol: float) -> np.ndarray:
        """(n − 1,) bool for the float64 points ``p`` (n, 3) of whole strands ``counts``:
        segment j lies inside a strand and is longer than ``tol``."""
        d = p[1:] - p[:-1]
        with np.errstate(under="ignore"):  # squares of tiny steps underflow to 0: correct
            ok = np.einsum("ij,ij->i", d, d) > tol * tol
        ends = np.cumsum(counts.astype(np.int64))[:-1] - 1  # last point of all but the final
        ok[ends] = False
        return ok

    def _segment_is_distinct(self) -> np.ndarray:
        """(max(N-1, 0),) bool: segment j (point j → j+1) lies inside a strand and has length.

        Computed block by block (:data:`BLOCK_POINTS`) with one tolerance for the model."""
        n = self.n_points
        if n < 2:
            return np.zeros(max(n - 1, 0), dtype=bool)
        tol = self._degenerate_tolerance()
        off = self.offsets
        ok = np.zeros(n - 1, dtype=bool)  # the segment that leaves a block crosses strands
        for a, b in self.strand_blocks():
            pa, pb = int(off[a]), int(off[b])
            if pb - pa >= 2:
                p = self.points[pa:pb].astype(np.float64)
                ok[pa:pb - 1] = self._distinct_in_block(p, self.counts[a:b], tol)
        return ok

    def tangents(self, strands: tuple[int, int] | None = None) -> np.ndarray:
        """Unit tangents (N, 3) float32, root → tip; never NaN.

        The tangent at point i is the normalised sum of the unit directions of its nearest
        distinct incoming and outgoing segments (one of them at a strand's ends); see
        ``docs/hair.md`` (Tangents) for the degenerate cases.

        Parameters
        ----------
        strands : (lo, hi), optional
            Only the points of strands ``lo … hi − 1`` (the same values as the rows of the
            full array). Computed block by block, so the temporaries stay bounded
            (:data:`BLOCK_POINTS`) for any model size.
        """
        lo, hi = (0, self.n_strands) if strands is None else (int(strands[0]), int(strands[1]))
        off = self.offsets
        base = int(off[lo])
        out = np.empty((int(off[hi]) - base, 3), dtype=np.float32)
        out[:] = FALLBACK_TANGENT
        if self.n_points < 2:
            return out
        tol = self._degenerate_tolerance()
        for a, b in self.strand_blocks(lo, hi):
            pa, pb = int(off[a]), int(off[b])
            out[pa - base:pb - base] = self._block_tangents(
                self.points[pa:pb].astype(np.float64), self.counts[a:b], tol)
        return out

    @classmethod
    def _block_tangents(cls, p: np.ndarray, counts: np.ndarray, tol: float) -> np.ndarray:
        """Tangents (n, 3) float32 of the float64 points ``p`` of whole strands ``counts``."""
        n = len(p)
        out = np.empty((n, 3), dtype=np.float32)
        out[:] = FALLBACK_TANGENT
        if n < 2:
            return out
        ok = cls._distinct_in_block(p, counts, tol)
        u = unit_rows(p[1:] - p[:-1])  # (n-1, 3)
        seg = np.arange(n - 1)
        # Nearest distinct outgoing segment j >= i, and incoming segment j <= i-1.
        nxt = np.where(ok, seg, n - 1)
        nxt = np.minimum.accumulate(nxt[::-1])[::-1]
        nxt = np.append(nxt, n - 1)  # point n-1 has no outgoing segment
        prv = np.maximum.accumulate(np.where(ok, seg, -1))
        prv = np.insert(prv, 0, -1)  # point 0 has no incoming segment
        counts = counts.astype(np.int64)
        off = np.zeros(len(counts) + 1, dtype=np.int64)
        np.cumsum(counts, out=off[1:])
        sid = np.repeat(np.arange(len(counts), dtype=np.int64), counts)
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
            out[good] = unit_rows(t[good])
        return out

    def drawable(self) -> tuple[HairModel, int]:
        """Drop strands that cannot be drawn: fewer than 2 points, or all points identical.

        Computed once per model and remembered (the model is immutable), so the renderer's
        GPU buffers, cached by the drawn model, are reused from render to render.

        Returns
        -------
        model : HairModel
            The remaining strands, in order.
        skipped : int
            How many strands were dropped.
        """
        cached = self.__dict__.get("_drawable")
        if cached is None:  # the arrays are read-only, so the answer cannot change
            model, skipped = self._drawable()
            # Remember ``self`` as None: a model holding itself would be a reference cycle,
            # freed only by the garbage collector instead of when the last user drops it.
            cached = (None if model is self else model, skipped)
            object.__setattr__(self, "_drawable", cached)
        return (self if cached[0] is None else cached[0]), cached[1]

    def _drawable(self) -> tuple[HairModel, int]:
        if self.n_strands == 0:
            return self, 0
        ok = self._segment_is_distinct()
        # A strand is drawable when it contains at least one distinct segment.
        off = self.offsets
        keep = np.zeros(self.n_strands, dtype=bool)
        for a, b in self.strand_blocks():
            pa, pb = int(off[a]), int(off[b])
            seg = ok[pa:max(pb - 1, pa)]
            csum = np.concatenate([[0], np.cumsum(seg, dtype=np.int64)])
            lo = off[a:b] - pa
            hi = np.maximum(off[a + 1:b + 1] - 1 - pa, lo)  # segments lo .. hi-1: the strand's
            keep[a:b] = csum[np.minimum(hi, len(seg))] - csum[np.minimum(lo, len(seg))] > 0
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

        Thickness and radius (array and uniform) scale by ``|det M₃ₓ₃|^(1/3)``, the mean
        linear scale; the taper, a fraction of length, is kept.

        Raises
        ------
        ArgumentError
            ``matrix`` is not a finite 4×4 affine matrix, or the result leaves float32 range.
        """
        m = np.asarray(matrix, dtype=np.float64)
        if m.shape != (4, 4) or not np.isfinite(m).all():
            raise ArgumentError(f"transformed(): matrix must be a finite 4x4 array; got {m.shape}")
        if not np.array_equal(m[3], [0.0, 0.0, 0.0, 1.0]):
            raise ArgumentError(
                f"transformed(): matrix must be affine (last row 0 0 0 1); got {m[3]}"
            )
        with np.errstate(over="ignore", invalid="ignore"):
            p = self.points.astype(np.float64) @ m[:3, :3].T + m[:3, 3]
        if p.size and not (np.isfinite(p).all() and float(np.abs(p).max()) <= _F32_MAX):
            raise ArgumentError("transformed(): the transformed points leave the float32 range")
        s = float(abs(np.linalg.det(m[:3, :3]))) ** (1.0 / 3.0)
        th = None if self.thickness is None else self.thickness.astype(np.float64) * s
        return self._replace(points=p, thickness=th,
                             default_thickness=_diameter(self.uniform_radius * s))

    def subset(self, strands: npt.ArrayLike) -> HairModel:
        """The strands selected by an index array (in that order) or a boolean mask (S,).

        Raises
        ------
        IndexError
            An index is out of range.
        ArgumentError
            A boolean mask has the wrong length.
        """
        sel = np.asarray(strands)
        if sel.dtype == bool:
            if sel.shape != (self.n_strands,):
                raise ArgumentError(
                    f"subset(): mask has shape {sel.shape}; expected ({self.n_strands},)"
                )
            sel = np.flatnonzero(sel)
        sel = sel.reshape(-1)
        if sel.size and sel.dtype.kind not in "iu":
            raise ArgumentError(f"subset(): strand indices must be integers; got {sel.dtype}")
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
        """Join models strand after strand; defaults, taper and info come from the first.

        A per-point array is kept when any model has it or the models' defaults differ;
        models without it contribute their own default values. Thickness likewise, except
        that where an array is needed (or the models' tapers differ) it holds each model's
        ``2 · point_radius()``, so the joined model's radii are the parts' radii, tapers
        included.
        """
        models = list(models)
        if not models:
            raise ArgumentError("HairModel.concat(): need at least one model")
        first = models[0]

        def join(field: str, getter: str, default: str) -> np.ndarray | None:
            if all(getattr(m, field) is None for m in models) and all(
                getattr(m, default) == getattr(first, default) for m in models
            ):
                return None
            return np.concatenate([getattr(m, getter)() for m in models])

        thickness = None
        if any(m.taper != first.taper for m in models) or join(
                "thickness", "point_thickness", "default_thickness") is not None:
            thickness = np.concatenate([2.0 * m.point_radius() for m in models])
        return cls(
            points=np.concatenate([m.points for m in models]),
            counts=np.concatenate([m.counts for m in models]),
            thickness=thickness,
            transparency=join("transparency", "point_transparency", "default_transparency"),
            colors=join("colors", "point_colors", "default_color"),
            default_thickness=first.default_thickness,
            default_transparency=first.default_transparency,
            default_color=first.default_color,
            info=first.info,
            taper=first.taper,
        )
