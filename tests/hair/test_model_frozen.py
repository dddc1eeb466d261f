"""``HairModel`` keeps a frozen float32 array instead of copying it (a 120 000-strand groom is
46 MB: ``with_radius`` and a cached groom share it), and copies everything else."""

from __future__ import annotations

import numpy as np

from marschner_wgpu.hair import HairModel


def test_writable_arrays_and_read_only_views_are_copied():
    p = np.random.default_rng(0).random((6, 3)).astype(np.float32)
    model = HairModel(points=p, counts=[6])
    assert model.points is not p and not model.points.flags.writeable
    p[0, 0] = 5.0
    assert model.points[0, 0] != 5.0
    view = p.view()
    view.flags.writeable = False  # p can still change it
    assert HairModel(points=view, counts=[6]).points is not view


def test_a_frozen_array_is_shared_and_still_checked():
    model = HairModel(points=np.ones((4, 3)), counts=[4])
    assert model.with_radius(0.01).points is model.points
    frozen = np.ones((4, 3), np.float32)
    frozen.flags.writeable = False
    assert HairModel(points=frozen, counts=[4]).points is frozen
    bad = np.full((4, 3), np.nan, np.float32)
    bad.flags.writeable = False
    try:
        HairModel(points=bad, counts=[4])
    except Exception as e:  # noqa: BLE001
        assert "not finite" in str(e)
    else:
        raise AssertionError("a non-finite frozen array was accepted")
