"""The bundled assets and the head mesh: ``asset_path`` under ``marschner_wgpu/assets``, the
head (``HEAD_MESH``, its scalp cone, ``load_head_mesh``, ``vertex_normals``) and the example
hair file ``DEFAULT_HAIR``. How the assets were made is in ``docs/hair.md`` (Assets).
"""

from __future__ import annotations

import functools
import os
from importlib import resources
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from marschner_wgpu.errors import ArgumentError
from marschner_wgpu.hair.hairfile import PathLike, read_hair
from marschner_wgpu.hair.model import HairModel, unit_rows
from marschner_wgpu.hair.usd import is_usd_path, read_usd_mesh

__all__ = [
    "DEFAULT_HAIR",
    "HEAD_MESH",
    "HAIRLINE",
    "HAIRLINE_SOFT_DEG",
    "HEAD_COLLIDERS",
    "HEAD_FRAME_CENTRE",
    "HEAD_SCALP_CONE",
    "asset_path",
    "hairline_elevation",
    "head_angles",
    "load_default_hair",
    "TriangleMesh",
    "load_head_mesh",
    "load_mesh_arrays",
    "vertex_normals",
]

#: Bundled head mesh, relative to the assets folder (see ``asset_path``).
HEAD_MESH = "head/head.obj"
#: Scalp cone on a head mesh (half-angle degrees, axis): tilted back so hair covers crown,
#: sides and back but not the face or the neck.
HEAD_SCALP_CONE = (75.0, (0.0, 1.0, -0.35))
#: Origin of the head coordinates of the hairline: the centre of the bundled head's cranium
#: ellipsoid (``scripts/make_assets.py``). Azimuth φ is measured about +y from the face
#: (+z, φ = 0) toward the head's left (+x, φ = 90°); the back is |φ| = 180°. Elevation is
#: the angle above the horizontal plane through this centre.
HEAD_FRAME_CENTRE = (0.0, 0.12, -0.05)
#: The hairline: (|φ| degrees, lowest elevation of the scalp in degrees) at the forehead,
#: the temples, in front of the ears (sideburns), over the ears, behind them and at the nape;
#: linear in between, symmetric left/right. The scalp is every point of the head at or above.
HAIRLINE = ((0.0, 28.0), (45.0, 18.0), (75.0, 2.0), (95.0, 12.0), (120.0, -22.0),
            (180.0, -50.0))
#: Width (degrees of elevation) over which the density fades in above the hairline.
HAIRLINE_SOFT_DEG = 4.0
#: Collision shapes of the bundled head for the groom's simulation (``hair.groom``): the
#: cranium and jaw ellipsoids the mesh is made of, inflated by 0.04 (the mesh is their smooth
#: union, up to 0.04 outside either); an ellipsoid for the shoulders, which the mesh lacks
#: (top at y ≈ −1.2, 3.8 wide: a 38 cm shoulder span at the head's scale; not drawn); a
#: vertical cylinder for the neck (centre x, z, radius, y0, y1); and the face, a region kept
#: clear as a groom keeps it: points with |x| < x_half, y0 < y < y1 and z > z0 move sideways
#: to |x| = x_half (from the eyebrows, y ≈ 0.05, down: a fringe cut above it is untouched).
HEAD_COLLIDERS = {
    "ellipsoids": (((0.0, 0.12, -0.05), (0.84, 0.92, 0.97)),
                   ((0.0, -0.38, 0.14), (0.59, 0.56, 0.70)),
                   ((0.0, -1.64, -0.12), (1.9, 0.44, 0.62))),
    "cylinders": ((0.0, -0.12, 0.44, -1.7, -0.2),),
    "face": ((0.56, -2.0, 0.05, 0.2),),
}

#: The bundled example hair file, relative to the assets folder (the default scene grows its
#: hair with the generator instead: docs/scene-format.md).
DEFAULT_HAIR = "hair/wavy_2k.hair"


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
    ArgumentError
        The file holds no triangles.
    """
    import trimesh

    p = asset_path(HEAD_MESH) if path is None else Path(path)
    # a USD stage, or one Mesh prim of it ("groom.usda#/head": docs/usd.md)
    mesh = read_usd_mesh(p) if is_usd_path(p) else trimesh.load(p, force="mesh")
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise ArgumentError(f"load_head_mesh(): {os.fspath(p)!r} holds no triangle mesh")
    return mesh


class TriangleMesh(NamedTuple):
    """A triangle mesh as the hair generators and the renderer read it: ``vertices`` (V, 3)
    float64 and ``faces`` (F, 3) int64, both read-only (``load_mesh_arrays``)."""

    vertices: np.ndarray
    faces: np.ndarray


def load_mesh_arrays(path: PathLike | None = None) -> Any:
    """The mesh at ``path`` (default: the bundled head) for reading its vertices and faces.

    The bundled head is read here, without trimesh, as a :class:`TriangleMesh` (once per
    process and file version): importing trimesh is about a third of a small render's
    start-up (issue 22). Its ``v`` and ``f`` lines give the same arrays as
    ``load_head_mesh`` (``tests/hair/test_head_arrays.py``). Any other file is
    ``load_head_mesh(path)``, a ``trimesh.Trimesh``.
    """
    bundled = asset_path(HEAD_MESH)
    if path is not None and Path(path).resolve() != bundled.resolve():
        return load_head_mesh(path)
    st = os.stat(bundled)
    return _read_bundled_obj(bundled, st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=2)
def _read_bundled_obj(path: Path, mtime_ns: int, size: int) -> TriangleMesh:
    """The ``v`` and ``f`` lines of the bundled head's OBJ (triangles, ``f a//a b//b c//c``)."""
    del mtime_ns, size  # the cache key only
    verts, faces = [], []
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("v "):
            verts.append(line.split()[1:4])
        elif line.startswith("f "):
            faces.append([t.split("/", 1)[0] for t in line.split()[1:]])
    v = np.array(verts, dtype=np.float64)
    f = np.array(faces, dtype=np.int64) - 1
    if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3 or not len(f):
        raise ArgumentError(f"load_mesh_arrays(): {os.fspath(path)!r} is not a triangle "
                            "mesh of 'v x y z' and 'f a b c' lines")
    v.flags.writeable = False
    f.flags.writeable = False
    return TriangleMesh(v, f)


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
    return unit_rows(acc)


def head_angles(points: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Azimuth φ and elevation (degrees) of ``points`` (..., 3) in the head coordinates
    (``HEAD_FRAME_CENTRE``): φ = 0 at the face, ±180 at the back."""
    d = np.asarray(points, dtype=np.float64) - np.asarray(HEAD_FRAME_CENTRE)
    phi = np.degrees(np.arctan2(d[..., 0], d[..., 2]))
    elev = np.degrees(np.arctan2(d[..., 1], np.hypot(d[..., 0], d[..., 2])))
    return phi, elev


def hairline_elevation(phi_deg: npt.ArrayLike) -> np.ndarray:
    """Lowest scalp elevation (degrees) at azimuth ``phi_deg``: ``HAIRLINE`` interpolated."""
    table = np.asarray(HAIRLINE, dtype=np.float64)
    return np.interp(np.abs(np.asarray(phi_deg, dtype=np.float64)), table[:, 0], table[:, 1])
