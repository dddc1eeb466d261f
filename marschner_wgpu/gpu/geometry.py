"""Geometry buffers shared by the passes: the hair vertex layout, chunking, strip indices,
per-point alpha, and the head mesh.

Hair vertices are 52 bytes (position, unit tangent root → tip, colour, the cross-section
major axis of :func:`marschner_wgpu.hair.cross_section.vertex_axes`, float32x3 each at byte
offsets 0, 12, 24, 36; the strand radius in scene units, float32 at 48). The vertex and index
buffers are also storage buffers: the ribbon pass reads them by vertex pulling
(``wgsl/entry_hair_ribbon.wgsl``). Strands
are grouped into chunks whose vertex and index buffers each fit ``min(max-buffer-size,
max-storage-buffer-binding-size)``; indices are line strips with the restart index 0xFFFFFFFF
between strands. A strand larger than a chunk, or a model larger than the renderer's
``max_total_bytes``, is a :class:`DeviceError` before any GPU allocation.

Large models: the buffers are written block by block (host memory bounded: see
:class:`HairGeometry`), and the passes draw them in render passes of at most
:data:`PASS_POINTS` points (:meth:`HairGeometry.pass_draws`), because lavapipe keeps a pass's
binned primitives until the pass ends (``docs/memory.md``).
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import Any

import numpy as np

from marschner_wgpu.errors import DeviceError, RenderError
from marschner_wgpu.gpu.device import get_device, import_wgpu
from marschner_wgpu.hair import HairModel, vertex_normals
from marschner_wgpu.hair.head import load_mesh_arrays
from marschner_wgpu.hair.cross_section import vertex_axes
from marschner_wgpu.hair.model import offset_blocks
from marschner_wgpu.hair.usd import split_prim_path
from marschner_wgpu.plan.shadows import strand_alpha

__all__ = [
    "ALPHA_BUFFER",
    "HAIR_BUFFER",
    "HAIR_POSITION_BUFFER",
    "HEAD_BUFFER",
    "HEAD_POSITION_BUFFER",
    "VERTEX_STRIDE",
    "PASS_POINTS",
    "Chunk",
    "Draw",
    "HairGeometry",
    "HeadGeometry",
    "hair_vertex_data",
    "plan_chunks",
    "strip_indices",
]

#: Bytes per hair vertex: position, tangent, colour, cross-section axis (float32x3 each), radius
#: (float32). Position at offset 0 and tangent at 12 (the light-space passes read those).
VERTEX_STRIDE = 52
#: Byte offset of the radius (``@location(4)`` of ``bind_hair.wgsl``).
RADIUS_OFFSET = 48
#: Bytes per head vertex: position, normal (float32x3 each).
HEAD_STRIDE = 24
#: Line-strip restart index between strands.
RESTART_INDEX = 0xFFFFFFFF
#: Most hair points one render pass draws. Mesa lavapipe (llvmpipe) holds the binned
#: primitives of a render pass until the pass ends (≈ 240 bytes per point at 4× MSAA: 2.3 GB
#: for 9.6 M points, kept by the process afterwards), so the hair passes draw a large model in
#: several passes of at most this many points (:meth:`HairGeometry.pass_draws`); the image is
#: bit-identical, and a model below this size is drawn in one pass as before.
PASS_POINTS = 1 << 18
#: Bytes of vertex and index data uploaded between two waits (:class:`_Uploader`).
FLUSH_BYTES = 32 << 20

#: Vertex buffer layout of the camera hair passes (locations 0–4).
HAIR_BUFFER = {"array_stride": VERTEX_STRIDE, "step_mode": "vertex", "attributes": [
    *({"format": "float32x3", "offset": 12 * k, "shader_location": k} for k in range(4)),
    {"format": "float32", "offset": RADIUS_OFFSET, "shader_location": 4}]}
#: The same buffer read for positions only (light-space passes, location 0).
HAIR_POSITION_BUFFER = {"array_stride": VERTEX_STRIDE, "step_mode": "vertex", "attributes": [
    {"format": "float32x3", "offset": 0, "shader_location": 0}]}
#: Head mesh (locations 0, 1).
HEAD_BUFFER = {"array_stride": HEAD_STRIDE, "step_mode": "vertex", "attributes": [
    {"format": "float32x3", "offset": 0, "shader_location": 0},
    {"format": "float32x3", "offset": 12, "shader_location": 1}]}
#: Head positions only (light-space passes).
HEAD_POSITION_BUFFER = {"array_stride": HEAD_STRIDE, "step_mode": "vertex", "attributes": [
    {"format": "float32x3", "offset": 0, "shader_location": 0}]}


def ALPHA_BUFFER(location: int) -> dict[str, Any]:  # noqa: N802  (a layout, like the others)
    """Per-point alpha (float32) at ``location`` (1 in the shadow pass, 7 in hair_oit)."""
    return {"array_stride": 4, "step_mode": "vertex", "attributes": [
        {"format": "float32", "offset": 0, "shader_location": location}]}


def hair_vertex_data(model: HairModel, strands: tuple[int, int] | None = None, *,
                     axes: bool = True) -> np.ndarray:
    """(N, 13) float32 vertex data of ``model``: position, unit tangent (root → tip), colour,
    unit cross-section major axis ⊥ tangent, radius (scene units).

    ``strands = (lo, hi)``: only the rows of strands ``lo … hi − 1`` (the same values as in
    the full array), so that :class:`HairGeometry` builds the buffers block by block.
    ``axes = False``: the axis columns are 0 instead (the shaders read the axis only for an
    elliptical fibre, ``MW_ECCENTRIC``; parallel transport costs a third of the build).

    Raises
    ------
    RenderError
        A point or colour is not finite (a ``HairModel`` built normally cannot hold one, but
        the arrays are checked again here: a NaN vertex would poison whole pixels).
    """
    lo, hi = (0, model.n_strands) if strands is None else (int(strands[0]), int(strands[1]))
    off = model.offsets
    pa, pb = int(off[lo]), int(off[hi])
    points = np.asarray(model.points[pa:pb], dtype=np.float32)
    if model.colors is not None:
        colors = np.asarray(model.colors[pa:pb], dtype=np.float32)
    else:  # the default colour, without an (N, 3) array of it
        colors = np.broadcast_to(np.asarray(model.default_color, dtype=np.float32), points.shape)
    for name, arr in (("points", points), ("colors", colors)):
        finite = np.isfinite(arr).all(axis=1) if arr.size else np.ones(0, bool)
        if not finite.all():
            bad = int(np.flatnonzero(~finite)[0])
            raise RenderError(f"hair {name}[{pa + bad}] = {arr[bad].tolist()} is not finite: "
                              "expected finite coordinates for every point")
    radius = np.asarray(model.point_radius()[pa:pb], dtype=np.float32)  # taper included
    if radius.size and not (np.isfinite(radius).all() and float(radius.min()) >= 0.0):
        bad = int(np.flatnonzero(~(np.isfinite(radius) & (radius >= 0)))[0])
        raise RenderError(f"hair radius[{pa + bad}] = {float(radius[bad])!r}: expected a "
                          "finite radius ≥ 0 for every point")
    out = np.empty((pb - pa, VERTEX_STRIDE // 4), dtype=np.float32)
    out[:, 0:3] = points
    tangents = model.tangents((lo, hi))
    out[:, 3:6] = tangents
    out[:, 6:9] = colors
    out[:, 9:12] = vertex_axes(model, (lo, hi), tangents) if axes else 0.0
    out[:, 12] = radius
    return out


def strip_indices(counts: np.ndarray, first: int = 0) -> np.ndarray:
    """Line-strip indices of consecutive strands (each ≥ 2 points), restart between; the
    first strand's root is vertex ``first``."""
    n = int(counts.sum())
    idx = np.arange(first, first + n, dtype=np.uint32)
    breaks = np.cumsum(counts.astype(np.int64))[:-1]
    return np.insert(idx, breaks, np.uint32(RESTART_INDEX))


class _Uploader:
    """Writes arrays into buffers with ``queue.write_buffer`` and, every :data:`FLUSH_BYTES`,
    submits and waits, so that wgpu frees the staging copies it made: the host memory in
    flight stays ≈ 2 × FLUSH_BYTES whatever the model's size (a buffer mapped at creation
    would keep a staging copy of its whole chunk, up to 128 MiB, until the frame's submit)."""

    def __init__(self, device: Any) -> None:
        self.device = device
        self.pending = 0
        self._fence: Any = None

    def write(self, buffer: Any, offset: int, data: np.ndarray) -> int:
        data = np.ascontiguousarray(data)
        self.device.queue.write_buffer(buffer, offset, data)
        self.pending += data.nbytes
        if self.pending >= FLUSH_BYTES:
            self.flush()
        return offset + data.nbytes

    def flush(self) -> None:
        """Submit the pending writes and wait for them (a 4-byte readback)."""
        if not self.pending:
            return
        if self._fence is None:
            wgpu = import_wgpu()
            self._fence = self.device.create_buffer(
                label="HairGeometry.upload_fence", size=4,
                usage=wgpu.BufferUsage.COPY_SRC | wgpu.BufferUsage.COPY_DST)
        self.device.queue.submit([])
        self.device.queue.read_buffer(self._fence)
        self.pending = 0


@dataclasses.dataclass(frozen=True)
class Chunk:
    """Strands ``[strand_lo, strand_hi)`` = points ``[point_lo, point_hi)`` of one draw."""

    strand_lo: int
    strand_hi: int
    point_lo: int
    point_hi: int

    @property
    def vertex_bytes(self) -> int:
        return (self.point_hi - self.point_lo) * VERTEX_STRIDE

    @property
    def index_count(self) -> int:
        return (self.point_hi - self.point_lo) + (self.strand_hi - self.strand_lo) - 1


def plan_chunks(counts: np.ndarray, chunk_bytes: int, max_total_bytes: int) -> list[Chunk]:
    """Group strands into chunks whose vertex and index buffers fit ``chunk_bytes`` each.

    Raises DeviceError (before any allocation) when one strand cannot fit a chunk or when the
    whole model exceeds ``max_total_bytes``.
    """
    counts = counts.astype(np.int64)
    s = len(counts)
    if s == 0:
        return []
    # Per strand: vertex bytes and index bytes (points + one restart); a chunk's index buffer
    # has one restart fewer than strands, so the per-strand sum is an upper bound.
    vbytes = counts * VERTEX_STRIDE
    ibytes = (counts + 1) * 4
    total = int(vbytes.sum() + ibytes.sum())
    if total > max_total_bytes:
        raise DeviceError(
            f"the hair model needs {total / 2**20:.1f} MiB of vertex and index buffers "
            f"({s} strands, {int(counts.sum())} points, {VERTEX_STRIDE} bytes per point), more "
            f"than the renderer's limit of {max_total_bytes / 2**20:.1f} MiB: use fewer "
            "strands or segments")
    worst = int(np.argmax(np.maximum(vbytes, ibytes)))
    if max(int(vbytes[worst]), int(ibytes[worst])) > chunk_bytes:
        raise DeviceError(
            f"strand {worst} has {int(counts[worst])} points ({int(vbytes[worst])} bytes of "
            f"vertex data), more than one buffer may hold on this device ({chunk_bytes} bytes: "
            "min of max-buffer-size and max-storage-buffer-binding-size)")
    cum_v = np.concatenate([[0], np.cumsum(vbytes)])
    cum_i = np.concatenate([[0], np.cumsum(ibytes)])
    cum_p = np.concatenate([[0], np.cumsum(counts)])
    chunks = []
    lo = 0
    while lo < s:
        hi_v = int(np.searchsorted(cum_v, cum_v[lo] + chunk_bytes, side="right")) - 1
        hi_i = int(np.searchsorted(cum_i, cum_i[lo] + chunk_bytes, side="right")) - 1
        hi = max(lo + 1, min(hi_v, hi_i, s))
        chunks.append(Chunk(lo, hi, int(cum_p[lo]), int(cum_p[hi])))
        lo = hi
    return chunks


@dataclasses.dataclass(frozen=True)
class Draw:
    """One indexed draw of a hair chunk: indices ``[first_index, first_index + index_count)``
    of chunk ``chunk``'s index buffer, whole strands only."""

    chunk: int
    vertices: Any
    indices: Any
    first_index: int
    index_count: int
    points: int


class HairGeometry:
    """The GPU buffers of one drawable hair model: per chunk a vertex buffer, an index
    buffer and its index count; per-point alpha buffers on demand (:meth:`alpha`).

    Host memory
    -----------
    The buffers are filled block by block (:data:`marschner_wgpu.hair.model.BLOCK_POINTS`
    points at a time), never from one array of the whole model: host memory while building
    is ≤ the model + one block's temporaries (≈ 64 MB) + wgpu's staging copies of at most
    2 × :data:`FLUSH_BYTES` (64 MiB), whatever the model's size. On a CPU adapter (lavapipe)
    the buffers themselves live in host memory too: ``VERTEX_STRIDE + 4`` bytes per point
    and 4 per strand.
    """

    def __init__(self, model: HairModel, chunk_bytes: int, max_total_bytes: int, *,
                 axes: bool = True) -> None:
        wgpu = import_wgpu()
        device = get_device()
        self.model = model
        #: The cross-section axes were written (else zeros: ``hair_vertex_data(axes=False)``).
        self.axes = bool(axes)
        self.chunks = plan_chunks(model.counts, chunk_bytes, max_total_bytes)
        uploader = _Uploader(device)
        self.draws: list[tuple[Any, Any, int]] = [self._upload(device, wgpu, uploader, c)
                                                  for c in self.chunks]
        uploader.flush()
        self._alpha: dict[float, list[Any]] = {}
        self._pass_draws: dict[tuple[int, int], list[list[Draw]]] = {}

    def _upload(self, device: Any, wgpu: Any, uploader: _Uploader,
                c: Chunk) -> tuple[Any, Any, int]:
        """Vertex and index buffer of chunk ``c``, written block by block (COPY_SRC: tests read
        them back; STORAGE: the ribbon pass pulls its vertices from them)."""
        model = self.model
        usage = wgpu.BufferUsage
        vb = device.create_buffer(
            label=f"HairGeometry.vertices [{c.strand_lo}:{c.strand_hi}]",
            size=c.vertex_bytes,
            usage=usage.VERTEX | usage.STORAGE | usage.COPY_DST | usage.COPY_SRC)
        ib = device.create_buffer(
            label=f"HairGeometry.indices [{c.strand_lo}:{c.strand_hi}]",
            size=c.index_count * 4,
            usage=usage.INDEX | usage.STORAGE | usage.COPY_DST | usage.COPY_SRC)
        off = model.offsets
        restart = np.full(1, RESTART_INDEX, dtype=np.uint32)
        v_at = i_at = 0
        for a, b in model.strand_blocks(c.strand_lo, c.strand_hi):
            v_at = uploader.write(vb, v_at, hair_vertex_data(model, (a, b), axes=self.axes))
            idx = strip_indices(model.counts[a:b], int(off[a]) - c.point_lo)
            if a > c.strand_lo:
                idx = np.concatenate([restart, idx])
            i_at = uploader.write(ib, i_at, idx)
        assert v_at == c.vertex_bytes and i_at == c.index_count * 4, (c, v_at, i_at)
        return vb, ib, c.index_count

    def pass_draws(self, max_points: int | None = None, step: int = 1) -> list[list[Draw]]:
        """The draws of the model grouped into render passes of at most ``max_points``
        points each (default :data:`PASS_POINTS`; a single longer strand gets a pass of its
        own), in strand order. One group when the model is that small.

        ``step = k > 1``: only every k-th strand (strands 0, k, 2k, … of each chunk), from an
        index buffer of those strands made once per k (:meth:`_step_spans`), for the
        light-space passes of ``effects.shadow_strand_step``."""
        max_points = PASS_POINTS if max_points is None else int(max_points)
        step = int(step)
        if step < 1:
            raise ValueError(f"step = {step}: expected an integer ≥ 1")
        groups = self._pass_draws.get((max_points, step))
        if groups is not None:
            return groups
        model, off = self.model, self.model.offsets
        groups, current, size = [], [], 0
        for k, (c, (vb, ib, _)) in enumerate(zip(self.chunks, self.draws, strict=True)):
            if step == 1:
                spans = [(ib, int(off[a]) - c.point_lo + (a - c.strand_lo),
                          int(off[b] - off[a]), b - a)
                         for a, b in model.strand_blocks(c.strand_lo, c.strand_hi, max_points)]
            else:
                spans = self._step_spans(k, c, step, max_points)
            for buf, first, points, strands in spans:
                if current and size + points > max_points:
                    groups.append(current)
                    current, size = [], 0
                current.append(Draw(k, vb, buf, first, points + strands - 1, points))
                size += points
        if current:
            groups.append(current)
        self._pass_draws[(max_points, step)] = groups
        return groups

    def _step_spans(self, k: int, c: Chunk, step: int,
                    max_points: int) -> list[tuple[Any, int, int, int]]:
        """(index buffer, first index, points, strands) of runs of chunk ``k``'s every
        ``step``-th strand, each run of at most ``max_points`` points (or one strand)."""
        counts = self.model.counts[c.strand_lo:c.strand_hi:step].astype(np.int64)
        if not counts.size:
            return []
        starts = self.model.offsets[c.strand_lo:c.strand_hi:step].astype(np.int64) - c.point_lo
        cum = np.concatenate([[0], np.cumsum(counts)])
        # The strips of these strands as if consecutive, each shifted to its own first point.
        idx = strip_indices(counts)
        idx[idx != RESTART_INDEX] += np.repeat(starts - cum[:-1], counts).astype(np.uint32)
        wgpu = import_wgpu()
        buf = get_device().create_buffer_with_data(
            label=f"HairGeometry.indices [{c.strand_lo}:{c.strand_hi}:{step}]",
            data=idx.tobytes(),
            usage=wgpu.BufferUsage.INDEX | wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC)
        # Run a … b − 1 starts at index cum[a] + a (a restart before each earlier strand).
        return [(buf, int(cum[a]) + a, int(cum[b] - cum[a]), b - a)
                for a, b in offset_blocks(cum, 0, len(counts), max_points)]

    def __len__(self) -> int:
        return len(self.draws)

    def alpha(self, opacity: float) -> list[Any]:
        """One float32 alpha buffer per chunk (vertex and storage): ``opacity·(1 −
        transparency)``."""
        key = float(opacity)
        bufs = self._alpha.get(key)
        if bufs is None:
            wgpu = import_wgpu()
            alpha = strand_alpha(self.model, opacity)
            bufs = [get_device().create_buffer_with_data(
                label=f"HairGeometry.alpha [{c.strand_lo}:{c.strand_hi}]",
                data=np.ascontiguousarray(alpha[c.point_lo:c.point_hi]).tobytes(),
                usage=wgpu.BufferUsage.VERTEX | wgpu.BufferUsage.STORAGE)
                for c in self.chunks]
            self._alpha = {key: bufs}  # one opacity at a time
        return bufs


@dataclasses.dataclass(frozen=True)
class HeadGeometry:
    """The head mesh on the GPU: vertex buffer (position, normal), uint32 index buffer,
    index count and the float64 bounds of its vertices."""

    vertices: Any
    indices: Any
    index_count: int
    lo: np.ndarray
    hi: np.ndarray

    @staticmethod
    def cache_key(path: Path) -> tuple:
        """(path, mtime, size): a changed file is loaded again."""
        st = os.stat(split_prim_path(path)[0])  # "groom.usda#/head": the stage's file
        return (Path(path), st.st_mtime_ns, st.st_size)

    @classmethod
    def load(cls, path: Path) -> HeadGeometry:
        """Load the mesh at ``path`` and upload it."""
        wgpu = import_wgpu()
        device = get_device()
        mesh = load_mesh_arrays(path)
        v = np.asarray(mesh.vertices, dtype=np.float32)
        nrm = vertex_normals(mesh.vertices, mesh.faces).astype(np.float32)
        if not (np.isfinite(v).all() and np.isfinite(nrm).all()):
            raise RenderError(f"head mesh {path}: vertices or normals are not finite")
        data = np.ascontiguousarray(np.concatenate([v, nrm], axis=1))
        idx = np.ascontiguousarray(np.asarray(mesh.faces, dtype=np.uint32).reshape(-1))
        vb = device.create_buffer_with_data(label="HeadGeometry.vertices", data=data.tobytes(),
                                            usage=wgpu.BufferUsage.VERTEX)
        ib = device.create_buffer_with_data(label="HeadGeometry.indices", data=idx.tobytes(),
                                            usage=wgpu.BufferUsage.INDEX)
        return cls(vb, ib, int(idx.size), v.min(axis=0).astype(np.float64),
                   v.max(axis=0).astype(np.float64))
