"""``load_mesh_arrays``: the bundled head read without trimesh gives trimesh's arrays."""

from __future__ import annotations

import numpy as np
import pytest

from marschner_wgpu.hair import HEAD_MESH, asset_path, load_head_mesh
from marschner_wgpu.hair.head import TriangleMesh, load_mesh_arrays


def test_bundled_head_matches_trimesh():
    fast = load_mesh_arrays()
    ref = load_head_mesh()
    assert isinstance(fast, TriangleMesh)
    assert fast.vertices.dtype == np.float64 and fast.faces.dtype == np.int64
    np.testing.assert_array_equal(fast.vertices, np.asarray(ref.vertices))
    np.testing.assert_array_equal(fast.faces, np.asarray(ref.faces))


def test_bundled_head_by_path_is_the_same_read_only_arrays():
    by_path = load_mesh_arrays(asset_path(HEAD_MESH))
    assert by_path is load_mesh_arrays()  # read once per process
    with pytest.raises(ValueError):
        by_path.vertices[0, 0] = 0.0  # shared between callers: not writable


def test_other_meshes_go_through_trimesh(tmp_path):
    import trimesh

    path = tmp_path / "tri.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    mesh = load_mesh_arrays(path)
    assert isinstance(mesh, trimesh.Trimesh)
    np.testing.assert_array_equal(np.asarray(mesh.faces), [[0, 1, 2]])
