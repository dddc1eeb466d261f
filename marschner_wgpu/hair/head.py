"""The bundled assets and the head mesh: ``asset_path`` under ``marschner_wgpu/assets``, the
head (``HEAD_MESH``, its scalp cone, ``load_head_mesh``, ``vertex_normals``) and the example
hair file ``DEFAULT_HAIR``. How the assets were made is in ``docs/hair.md`` (Assets).
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from marschner_wgpu.errors import ArgumentError
from marschner_wgpu.hair.hairfile import PathLike, read_hair
from marschner_wgpu.hair.model import HairModel, unit_rows
from marschner_wgpu.hair.usd import is_usd_path, read_usd_mesh

__all__ = [
    "DEFAULT_HAIR",
    "HEAD_MESH",
    "HEAD_SCALP_CONE",
    "asset_path",
    "load_default_hair",
    "load_head_mesh",
    "vertex_normals",
]

#: Bundled head mesh, relative to the assets folder (see ``asset_path``).
HEAD_MESH = "head/head.obj"
#: Scalp cone on a head mesh (half-angle degrees, axis): tilted back so hair covers crown,
#: sides and back but not the face or the neck.
HEAD_SCALP_CONE = (75.0, (0.0, 1.0, -0.35))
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
