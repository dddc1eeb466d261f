"""Geometry buffers shared by the passes: the hair vertex layout, chunking, strip indices,
per-point alpha, and the head mesh.

Hair vertices are 48 bytes (position, unit tangent root → tip, colour, the cross-section
major axis of :func:`marschner_wgpu.hair.cross_section.vertex_axes`; float32x3 each). Strands
are grouped into chunks whose vertex and index buffers each fit ``min(max-buffer-size,
max-storage-buffer-binding-size)``, one draw per chunk; indices are line strips with the
restart index 0xFFFFFFFF between strands. A strand larger than a chunk, or a model larger than
the renderer's ``max_total_bytes``, is a :class:`DeviceError` before any GPU allocation.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import Any

import numpy as np

from marschner_wgpu.errors import DeviceError, RenderError
from marschner_wgpu.gpu.device import get_device, import_wgpu
from marschner_wgpu.hair import HairModel, load_head_mesh, vertex_normals
from marschner_wgpu.hair.cross_section import vertex_axes
from marschner_wgpu.plan.shadows import strand_alpha

__all__ = [
    "ALPHA_BUFFER",
    "HAIR_BUFFER",
    "HAIR_POSITION_BUFFER",
    "HEAD_BUFFER",
    "HEAD_POSITION_BUFFER",
    "VERTEX_STRIDE",
    "Chunk",
    "HairGeometry",
    "HeadGeometry",
    "hair_vertex_data",
    "plan_chunks",
    "strip_indices",
]

#: Bytes per hair vertex: position, tangent, colour, cross-section axis (float32x3 each).
VERTEX_STRIDE = 48
#: Bytes per head vertex: position, normal (float32x3 each).
HEAD_STRIDE = 24
#: Line-strip restart index between strands.
RESTART_INDEX = 0xFFFFFFFF

#: Vertex buffer layout of the camera hair passes (locations 0–3).
HAIR_BUFFER = {"array_stride": VERTEX_STRIDE, "step_mode": "vertex", "attributes": [
    {"format": "float32x3", "offset": 12 * k, "shader_location": k}
    for k in range(VERTEX_STRIDE // 12)]}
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


def hair_vertex_data(model: HairModel) -> np.ndarray:
    """(N, 12) float32 vertex data of ``model``: position, unit tangent (root → tip), colour,
    unit cross-section major axis ⊥ tangent.

    Raises
    ------
    RenderError
        A point or colour is not finite (a ``HairModel`` built normally cannot hold one, but
        the arrays are checked again here: a NaN vertex would poison whole pixels).
    """
    points = np.asarray(model.points, dtype=np.float32)
    colors = np.asarray(model.point_colors(), dtype=np.float32)
    for name, arr in (("points", points), ("colors", colors)):
        finite = np.isfinite(arr).all(axis=1) if arr.size else np.ones(0, bool)
        if not finite.all():
            bad = int(np.flatnonzero(~finite)[0])
            raise RenderError(f"hair {name}[{bad}] = {arr[bad].tolist()} is not finite: "
                              "expected finite coordinates for every point")
    out = np.empty((model.n_points, 12), dtype=np.float32)
    out[:, 0:3] = points
    out[:, 3:6] = model.tangents()
    out[:, 6:9] = colors
    out[:, 9:12] = vertex_axes(model)
    return out


def strip_indices(counts: np.ndarray) -> np.ndarray:
    """Local line-strip indices of consecutive strands (each ≥ 2 points), restart between."""
    n = int(counts.sum())
    idx = np.arange(n, dtype=np.uint32)
    breaks = np.cumsum(counts.astype(np.int64))[:-1]
    return np.insert(idx, breaks, np.uint32(RESTART_INDEX))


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


class HairGeometry:
    """The GPU buffers of one drawable hair model: per chunk a vertex buffer, an index
    buffer and its index count; per-point alpha buffers on demand (:meth:`alpha`)."""

    def __init__(self, model: HairModel, chunk_bytes: int, max_total_bytes: int) -> None:
        wgpu = import_wgpu()
        device = get_device()
        self.model = model
        self.chunks = plan_chunks(model.counts, chunk_bytes, max_total_bytes)
        data = hair_vertex_data(model)
        self.draws: list[tuple[Any, Any, int]] = []
        for c in self.chunks:
            verts = np.ascontiguousarray(data[c.point_lo:c.point_hi])
            idx = strip_indices(model.counts[c.strand_lo:c.strand_hi])
            vb = device.create_buffer_with_data(
                label=f"HairGeometry.vertices [{c.strand_lo}:{c.strand_hi}]",
                data=verts.tobytes(), usage=wgpu.BufferUsage.VERTEX)
            ib = device.create_buffer_with_data(
                label=f"HairGeometry.indices [{c.strand_lo}:{c.strand_hi}]",
                data=idx.tobytes(), usage=wgpu.BufferUsage.INDEX)
            self.draws.append((vb, ib, int(idx.size)))
        self._alpha: dict[float, list[Any]] = {}

    def __len__(self) -> int:
        return len(self.draws)

    def alpha(self, opacity: float) -> list[Any]:
        """One float32 alpha vertex buffer per chunk: ``opacity·(1 − transparency)``."""
        key = float(opacity)
        bufs = self._alpha.get(key)
        if bufs is None:
            wgpu = import_wgpu()
            alpha = strand_alpha(self.model, opacity)
            bufs = [get_device().create_buffer_with_data(
                label=f"HairGeometry.alpha [{c.strand_lo}:{c.strand_hi}]",
                data=np.ascontiguousarray(alpha[c.point_lo:c.point_hi]).tobytes(),
                usage=wgpu.BufferUsage.VERTEX) for c in self.chunks]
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
        st = os.stat(path)
        return (Path(path), st.st_mtime_ns, st.st_size)

    @classmethod
    def load(cls, path: Path) -> HeadGeometry:
        """Load the mesh at ``path`` and upload it."""
        wgpu = import_wgpu()
        device = get_device()
        mesh = load_head_mesh(path)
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
