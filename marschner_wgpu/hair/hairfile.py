"""The Cem Yuksel HAIR file format [Y]: flag bits, the 128-byte header, and the reader and
writer (``encode_hair``/``decode_hair`` on bytes, ``read_hair``/``write_hair`` on files).

The reader refuses a damaged file with a ``HairFileError`` that names the byte offset, and
checks every size against the file length before allocating; the writer picks the fewest
arrays that hold the model and replaces the target file atomically. The header layout and
every rule are in ``docs/hair.md``.

References
----------
[Y] Cem Yuksel, "HAIR model file format", http://www.cemyuksel.com/research/hairmodels/
    (reference reader/writer: cyHairFile.h).

Examples
--------
>>> m = HairModel(points=[[0, 0, 0], [0, 1, 0], [0, 2, 0]], counts=[3])
>>> read_hair(encode_hair(m)).points.shape
(3, 3)
"""

from __future__ import annotations

import os
import struct
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from marschner_wgpu.errors import ArgumentError, HairFileError
from marschner_wgpu.hair.model import (
    DEFAULT_COLOR,
    DEFAULT_THICKNESS,
    DEFAULT_TRANSPARENCY,
    HairModel,
    register_format,
)

__all__ = [
    "HAIR_FLAG_COLORS",
    "HAIR_FLAG_POINTS",
    "HAIR_FLAG_SEGMENTS",
    "HAIR_FLAG_THICKNESS",
    "HAIR_FLAG_TRANSPARENCY",
    "HAIR_HEADER_SIZE",
    "MAX_STRAND_POINTS",
    "PathLike",
    "decode_hair",
    "encode_hair",
    "read_hair",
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
#: Most points a strand can have in a HAIR file (uint16 segments + 1).
MAX_STRAND_POINTS = 65536

PathLike = str | os.PathLike[str]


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
        ``HAIR_FLAG_POINTS``). By default the minimal set is chosen (``docs/hair.md``, Writer).

    Raises
    ------
    ArgumentError
        The model cannot be written with these flags, or ``info`` is too long.
    """
    if model.n_strands == 0:
        raise ArgumentError("encode_hair(): a HAIR file needs at least one strand")
    if int(model.counts.max()) > MAX_STRAND_POINTS:
        raise ArgumentError(
            f"encode_hair(): a strand has {int(model.counts.max())} points; HAIR stores at most "
            f"{MAX_STRAND_POINTS} (uint16 segments)"
        )
    text = (model.info if info is None else info).encode("utf-8")
    if len(text) > _INFO_SIZE:
        raise ArgumentError(f"encode_hair(): info is {len(text)} bytes; at most {_INFO_SIZE} fit")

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
        if model.thickness is not None:
            # Kept even when uniform: a per-point thickness is a radius used as given, while
            # a header default is the uniform radius, tapered (HairModel.point_radius).
            flags |= HAIR_FLAG_THICKNESS
    else:
        flags = int(flags)
        if flags & ~_KNOWN_FLAGS:
            raise ArgumentError(f"encode_hair(): unknown flag bits {flags & ~_KNOWN_FLAGS:#x}")
        if not flags & HAIR_FLAG_POINTS:
            raise ArgumentError("encode_hair(): flags must include HAIR_FLAG_POINTS (2)")
        if not flags & HAIR_FLAG_SEGMENTS and not counts_uniform:
            raise ArgumentError(
                "encode_hair(): strands differ in length, so flags need HAIR_FLAG_SEGMENTS (1)"
            )
        for bit, name, values in attrs:
            if not flags & bit and not _uniform(values):
                raise ArgumentError(
                    f"encode_hair(): {name} varies per point, so flags need bit {bit}"
                )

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
        usd = " (this is a USD stage: give it a .usda/.usdc suffix, docs/usd.md)" if sig in (
            b"#usd", b"PXR-") else ""
        raise HairFileError(f"bad signature {sig!r} at byte offset 0: expected b'HAIR'{usd}")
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

    d_thick = header_default("thickness", d_thick, 20, "thickness" in arrays, DEFAULT_THICKNESS)
    d_trans = header_default(
        "transparency", d_trans, 24, "transparency" in arrays, DEFAULT_TRANSPARENCY
    )
    color = tuple(
        header_default("colour", v, 28 + 4 * k, "colors" in arrays, DEFAULT_COLOR[k])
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


def _write_hair_file(path: PathLike, model: HairModel) -> None:
    write_hair(path, model)


register_format((".hair",), read_hair, _write_hair_file)
