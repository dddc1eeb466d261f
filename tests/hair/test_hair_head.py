"""Tests of marschner_wgpu.hair.head: the bundled head mesh and hair files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from marschner_wgpu import hair as H
from marschner_wgpu.hair import generate_hair, read_hair


@pytest.fixture(autouse=True)
def _fp_raise():
    with np.errstate(all="raise"):
        yield


# --------------------------------------------------------------------------------------------
# Assets
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "strands", "points"),
    [("straight_2k", 2000, 32), ("wavy_2k", 2000, 32), ("curly_1k", 1000, 64)],
)
def test_bundled_hair(name, strands, points):
    path = H.asset_path(f"hair/{name}.hair")
    assert path.stat().st_size < 1 << 20
    m = read_hair(path)
    assert m.n_strands == strands and (m.counts == points).all()
    _, skipped = m.drawable()
    assert skipped == 0


def test_default_hair_matches_generator():
    # The bundled file is the default scene's procedural hair (tolerance: float32 storage,
    # and libm sin/cos may differ in the last ulp between machines).
    stored = H.load_default_hair()
    fresh = generate_hair(2000, "wavy", scalp="head", seed=0)
    np.testing.assert_array_equal(stored.counts, fresh.counts)
    np.testing.assert_allclose(stored.points, fresh.points, atol=1e-5)


def test_head_mesh():
    head = H.load_head_mesh()
    assert isinstance(head, trimesh.Trimesh)
    assert head.is_watertight and head.volume > 0
    assert len(head.faces) <= 5000
    lo, hi = head.bounds
    assert (np.abs(lo) < 1.4).all() and (np.abs(hi) < 1.4).all()
    assert hi[1] == pytest.approx(1.0, abs=0.05)  # top of the head at y ≈ 1
    nose = head.vertices[np.argmax(head.vertices[:, 2])]
    assert abs(nose[0]) < 0.1 and nose[1] < 0.2  # face toward +z
    assert Path(H.asset_path(H.HEAD_MESH)).name == "head.obj"
