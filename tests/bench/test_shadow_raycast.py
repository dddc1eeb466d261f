"""scripts/shadow_raycast.py's ray cast (``TubeIndex``) against answers known by construction."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "shadow_raycast.py"


def _module():
    spec = importlib.util.spec_from_file_location("shadow_raycast", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_a_tube_blocks_what_lies_behind_it_within_its_radius_only():
    """One tube along x at depth 1, radius 0.1, strand 0: a point behind it and within the
    radius is blocked; one outside the radius, one in front of it, one past its end, and
    one of the same strand are not."""
    index = _module().TubeIndex(a=[[-1.0, 0.0]], b=[[1.0, 0.0]], za=[1.0], zb=[1.0],
                                radius=[0.1], strand=[0], cell=0.05)
    q = np.array([[0.0, 0.05], [0.0, 0.15], [0.5, -0.09], [0.0, 0.0], [1.2, 0.0],
                  [0.0, 0.0]])
    zq = np.array([2.0, 2.0, 2.0, 0.5, 2.0, 2.0])
    strand = np.array([1, 1, 1, 1, 1, 0])
    got = index.blocked(q, zq, strand)
    assert got.tolist() == [True, False, True, False, False, False]


def test_the_depth_along_a_slanted_tube_is_interpolated():
    """A tube from depth 0 to depth 2 along x: a point at depth 1.5 is behind it at x < 0.5
    (the tube's depth there is below 1.5) and in front of it at x > 0.5."""
    index = _module().TubeIndex(a=[[-1.0, 0.0]], b=[[1.0, 0.0]], za=[0.0], zb=[2.0],
                                radius=[0.1], strand=[0], cell=0.05)
    q = np.array([[0.25, 0.0], [0.75, 0.0]])
    got = index.blocked(q, np.array([1.5, 1.5]), np.array([1, 1]))
    assert got.tolist() == [True, False]


def test_many_tubes_in_many_cells_agree_with_brute_force():
    """200 random short tubes, 500 random queries: the cell index gives what testing every
    tube gives."""
    rng = np.random.default_rng(3)
    a = rng.uniform(-1, 1, (200, 2))
    b = a + rng.normal(0, 0.1, (200, 2))
    za, zb = rng.uniform(0, 1, 200), rng.uniform(0, 1, 200)
    r = rng.uniform(0.005, 0.03, 200)
    sid = rng.integers(0, 50, 200)
    q = rng.uniform(-1, 1, (500, 2))
    zq = rng.uniform(0, 1.2, 500)
    qs = rng.integers(0, 50, 500)
    got = _module().TubeIndex(a, b, za, zb, r, sid, cell=0.07).blocked(q, zq, qs, chunk=97)
    d = b - a
    t = np.clip(((q[:, None] - a[None]) * d[None]).sum(-1) / (d * d).sum(-1)[None], 0, 1)
    dist2 = ((q[:, None] - a[None] - t[..., None] * d[None]) ** 2).sum(-1)
    z = za[None] + t * (zb - za)[None]
    want = ((dist2 < r[None] ** 2) & (z < zq[:, None] - 1e-5) & (sid[None] != qs[:, None])).any(1)
    assert want.sum() > 20 and np.array_equal(got, want)
