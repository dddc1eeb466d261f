"""Groomed strands kept in the process and in the persistent cache (``groom._cached_points``):
a hit is the fresh groom point for point; the key follows every input; a corrupt entry is
regrown with one warning."""

from __future__ import annotations

import numpy as np
import pytest

from marschner_wgpu import cache
from marschner_wgpu.hair.groom import GROOM_CACHE_KIND, forget_grooms, groom_hair

N = 300


@pytest.fixture
def disk(tmp_path, monkeypatch):
    monkeypatch.setenv(cache.CACHE_ENV, str(tmp_path / "c"))
    forget_grooms()
    yield tmp_path / "c" / GROOM_CACHE_KIND
    forget_grooms()


def _fresh(monkeypatch, **kw):
    monkeypatch.setenv(cache.CACHE_ENV, "off")
    forget_grooms()
    try:
        return groom_hair(N, "wavy_bob", **kw)
    finally:
        forget_grooms()


def test_a_stored_groom_is_the_fresh_groom(disk, monkeypatch):
    root = disk.parent
    fresh = _fresh(monkeypatch)
    monkeypatch.setenv(cache.CACHE_ENV, str(root))
    filled = groom_hair(N, "wavy_bob")
    assert len(list(disk.glob("*.npz"))) == 1
    forget_grooms()
    hit = groom_hair(N, "wavy_bob")  # read from disk
    for model in (filled, hit):
        np.testing.assert_array_equal(model.points, fresh.points)
        np.testing.assert_array_equal(model.counts, fresh.counts)
        assert model.point_radius().tobytes() == fresh.point_radius().tobytes()
    assert len(list(disk.glob("*.npz"))) == 1


def test_the_key_follows_count_seed_style_controls_and_segments(disk):
    groom_hair(N, "wavy_bob")
    groom_hair(N + 1, "wavy_bob")
    groom_hair(N, "wavy_bob", seed=1)
    groom_hair(N, "short")
    groom_hair(N, "wavy_bob", length=1.0)
    groom_hair(N, "wavy_bob", segments=9)
    assert len(list(disk.glob("*.npz"))) == 6
    groom_hair(N, "wavy_bob", radius=1e-3, taper=0.2)  # applied after the points: a hit
    assert len(list(disk.glob("*.npz"))) == 6


def test_the_process_memo_serves_equal_points_and_models_stay_independent(monkeypatch):
    monkeypatch.setenv(cache.CACHE_ENV, "off")
    forget_grooms()
    a = groom_hair(N, "wavy_bob")
    b = groom_hair(N, "wavy_bob")
    np.testing.assert_array_equal(a.points, b.points)
    assert not a.points.flags.writeable and not b.points.flags.writeable
    forget_grooms()


@pytest.mark.parametrize("damage", ["truncate", "garbage"])
def test_a_corrupt_entry_is_regrown_with_one_warning(disk, monkeypatch, damage):
    root = disk.parent
    fresh = _fresh(monkeypatch)
    monkeypatch.setenv(cache.CACHE_ENV, str(root))
    groom_hair(N, "wavy_bob")
    (entry,) = disk.glob("*.npz")
    data = entry.read_bytes()
    entry.write_bytes(data[: len(data) // 2] if damage == "truncate" else b"not an npz")
    forget_grooms()
    with pytest.warns(cache.CacheWarning) as caught:
        again = groom_hair(N, "wavy_bob")
    assert len(caught) == 1 and "rebuilding" in str(caught[0].message)
    np.testing.assert_array_equal(again.points, fresh.points)
    assert entry.is_file()  # stored again


def test_a_wrong_shaped_entry_is_discarded(disk, monkeypatch):
    groom_hair(N, "wavy_bob")
    (entry,) = disk.glob("*.npz")
    with open(entry, "wb") as f:
        np.savez(f, points=np.zeros((5, 3), np.float32))
    forget_grooms()
    with pytest.warns(cache.CacheWarning, match="expected"):
        again = groom_hair(N, "wavy_bob")
    assert again.points.shape == (N * 32, 3)
