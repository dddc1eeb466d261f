"""The persistent cache: where it lives, keys, atomic entries, corrupt entries, size bound."""

from __future__ import annotations

import multiprocessing
import os
from pathlib import Path

import numpy as np
import pytest

from marschner_wgpu import cache
from marschner_wgpu.errors import ArgumentError


@pytest.fixture
def root(tmp_path, monkeypatch) -> Path:
    monkeypatch.setenv(cache.CACHE_ENV, str(tmp_path / "c"))
    monkeypatch.delenv(cache.MAX_MB_ENV, raising=False)
    return tmp_path / "c"


def test_root_follows_env_and_xdg(tmp_path, monkeypatch):
    monkeypatch.setenv(cache.CACHE_ENV, str(tmp_path / "mine"))
    assert cache.cache_root() == tmp_path / "mine"
    for off in ("off", "OFF", "0", "none"):
        monkeypatch.setenv(cache.CACHE_ENV, off)
        assert cache.cache_root() is None
    monkeypatch.delenv(cache.CACHE_ENV)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache.cache_root() == tmp_path / "xdg" / "marschner-wgpu"


def test_keys_are_stable_and_depend_on_every_input():
    a = {"size": 256, "params": [1.55, 0.5], "lut": np.arange(4.0)}
    k = cache.entry_key("luts", a)
    assert k == cache.entry_key("luts", dict(reversed(list(a.items()))))
    assert k != cache.entry_key("luts", {**a, "size": 128})
    assert k != cache.entry_key("luts", {**a, "lut": np.arange(4.0) + 1e-12})
    assert k != cache.entry_key("luts", {**a, "lut": np.arange(4.0, dtype=np.float32)})
    assert k != cache.entry_key("bounds", a)
    with pytest.raises(ArgumentError, match="cache kind"):
        cache.entry_key("../x", a)


def test_round_trip_arrays_and_json(root):
    k = cache.entry_key("t", {"x": 1})
    assert cache.load_arrays("t", k) is None
    arrays = {"m": np.linspace(0, 1, 12, dtype=np.float32).reshape(3, 4), "n": np.arange(3)}
    path = cache.store_arrays("t", k, arrays)
    assert path is not None and path.parent.parent == root
    got = cache.load_arrays("t", k)
    assert set(got) == {"m", "n"}
    np.testing.assert_array_equal(got["m"], arrays["m"])
    assert got["m"].dtype == np.float32
    cache.store_json("j", k, {"bound": 0.25, "why": "test"})
    assert cache.load_json("j", k) == {"bound": 0.25, "why": "test"}
    assert not list(root.glob("*/.*tmp*")), "temporary files left behind"


def test_off_stores_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv(cache.CACHE_ENV, "off")
    k = cache.entry_key("t", {"x": 1})
    assert cache.store_arrays("t", k, {"a": np.zeros(2)}) is None
    assert cache.load_arrays("t", k) is None
    assert cache.cache_info()["enabled"] is False


@pytest.mark.parametrize("damage", ["truncate", "garbage", "empty"])
def test_corrupt_entry_warns_once_and_misses(root, damage):
    k = cache.entry_key("t", {"x": damage})
    path = cache.store_arrays("t", k, {"a": np.arange(1000.0)})
    data = path.read_bytes()
    path.write_bytes({"truncate": data[: len(data) // 2], "garbage": b"\x00not a zip" * 9,
                      "empty": b""}[damage])
    with pytest.warns(cache.CacheWarning, match="rebuilding") as rec:
        assert cache.load_arrays("t", k) is None
    assert len(rec) == 1
    assert not path.exists(), "the bad entry is removed so the rebuild can replace it"
    cache.store_arrays("t", k, {"a": np.arange(3.0)})
    np.testing.assert_array_equal(cache.load_arrays("t", k)["a"], np.arange(3.0))


def test_corrupt_json_warns_and_misses(root):
    k = cache.entry_key("j", {})
    path = cache.store_json("j", k, [1, 2])
    path.write_text("{not json")
    with pytest.warns(cache.CacheWarning):
        assert cache.load_json("j", k) is None


def test_size_bound_drops_least_recently_used(root, monkeypatch):
    monkeypatch.setenv(cache.MAX_MB_ENV, str(2.5 * 8000 * 8 / (1 << 20)))  # about 2.5 entries
    keys = [cache.entry_key("t", {"i": i}) for i in range(4)]
    for i, k in enumerate(keys):
        p = cache.store_arrays("t", k, {"a": np.full(8000, float(i))})
        os.utime(p, (1000 + i, 1000 + i))
        if i == 1:  # a hit refreshes entry 0: entry 1 becomes the oldest
            cache.load_arrays("t", keys[0])
    info = cache.cache_info()
    assert info["bytes"] <= cache.max_bytes()
    assert cache.load_arrays("t", keys[1]) is None
    assert cache.load_arrays("t", keys[3]) is not None


def test_bad_size_bound_is_named(root, monkeypatch):
    monkeypatch.setenv(cache.MAX_MB_ENV, "lots")
    with pytest.raises(ArgumentError, match="MARSCHNER_WGPU_CACHE_MAX_MB"):
        cache.max_bytes()


def test_info_and_clear(root):
    for i in range(3):
        cache.store_arrays("a", cache.entry_key("a", {"i": i}), {"x": np.zeros(10)})
    cache.store_json("b", cache.entry_key("b", {}), 1)
    info = cache.cache_info()
    assert info["entries"] == 4 and info["kinds"]["a"]["entries"] == 3
    assert info["bytes"] > 0 and info["root"] == str(root)
    n, freed = cache.clear_cache()
    assert n == 4 and freed == info["bytes"]
    assert cache.cache_info()["entries"] == 0


def _writer(args):
    root, i = args
    os.environ[cache.CACHE_ENV] = root
    k = cache.entry_key("race", {"same": True})
    for _ in range(20):
        cache.store_arrays("race", k, {"a": np.full(50_000, 7.0)})
        got = cache.load_arrays("race", k)
        assert got is None or (got["a"].shape == (50_000,) and got["a"][0] == 7.0)
    return i


def test_concurrent_writers_of_one_entry_all_succeed(root):
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(2) as pool:
        assert sorted(pool.map(_writer, [(str(root), i) for i in range(2)])) == [0, 1]
    got = cache.load_arrays("race", cache.entry_key("race", {"same": True}))
    assert got["a"].shape == (50_000,)
