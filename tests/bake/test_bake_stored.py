"""Bakes kept in the persistent cache (bake.stored): a disk hit uploads the stored texel bytes,
records no dispatch and creates no pipeline, and is byte for byte the fresh bake; a corrupt or
wrong-sized entry is rebaked with one warning; the key follows parameters and adapter."""

from __future__ import annotations

import numpy as np
import pytest

from marschner_wgpu import MarschnerParams, bake, cache, gpu
from marschner_wgpu.bake import stored
from marschner_wgpu.gpu.upload import texture_bytes

pytestmark = pytest.mark.gpu

RGB = MarschnerParams()
SINGLE = MarschnerParams(sigma_a=0.3, trt="plain", absorption="paper")
#: (params, bake_luts keyword arguments)
CASES = {
    "rgb-f16-dual": (RGB, dict(m_size=32, n_size=32, dual=True)),
    "single-f32-cosphi": (SINGLE, dict(m_size=16, n_size=24, format="rgba32float",
                                       n_axis="cos_phi", supersample=2)),
    "rgb-no-trt": (RGB, dict(m_size=16, n_size=16, lobes=("R", "TT"))),
    "dual-only": (RGB, dict(dual=True, mn=False)),
}


@pytest.fixture
def disk(tmp_path, monkeypatch):
    monkeypatch.setenv(cache.CACHE_ENV, str(tmp_path / "c"))
    bake.clear_cache()
    yield tmp_path / "c"
    bake.clear_cache()


def _bytes(luts) -> dict[str, np.ndarray]:
    out = {}
    if luts.mn:
        out["m"] = texture_bytes(luts.m_texture, (luts.m_size, luts.m_size, 1), luts.format)
        out["n"] = texture_bytes(luts.n_texture, (luts.n_size, luts.n_size, luts.n_layers),
                                 luts.format)
    if luts.dual_texture is not None:
        out["dual"] = texture_bytes(luts.dual_texture, (luts.dual_size, 9, 1), luts.format)
    return out


def _entries(root) -> list:
    return sorted((root / stored.KIND).glob("*.npz")) if (root / stored.KIND).is_dir() else []


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_stored_bake_is_the_fresh_bake_byte_for_byte(device, disk, monkeypatch, case):
    params, kw = CASES[case]
    monkeypatch.setenv(cache.CACHE_ENV, "off")
    fresh = _bytes(bake.bake_luts(params, **kw))
    bake.clear_cache()
    monkeypatch.setenv(cache.CACHE_ENV, str(disk))
    filled = bake.bake_luts(params, **kw)  # bakes, reads back, stores
    assert len(_entries(disk)) == 1
    assert {k: v.tobytes() for k, v in _bytes(filled).items()} == \
        {k: v.tobytes() for k, v in fresh.items()}
    bake.clear_cache()  # as a new process would start: nothing in memory
    before = gpu.stats.snapshot()
    hit = bake.bake_luts(params, **kw)
    after = gpu.stats.snapshot()
    assert hit is not filled
    assert after["dispatches"] == before["dispatches"], "a disk hit ran the bake"
    assert after["pipelines_created"] == before["pipelines_created"]
    got = _bytes(hit)
    assert sorted(got) == sorted(fresh)
    for name in fresh:
        assert got[name].tobytes() == fresh[name].tobytes(), f"{case}: {name} differs"
    assert (hit.m_size, hit.n_size, hit.format, hit.n_axis, hit.lobes, hit.dual_size,
            hit.mn) == (filled.m_size, filled.n_size, filled.format, filled.n_axis,
                        filled.lobes, filled.dual_size, filled.mn)
    if hit.mn:  # the read-back contract works on uploaded textures too
        a, b = hit.to_numpy(), filled.to_numpy()
        for k in ("M", "N_R", "N_TT", "N_TRT"):
            np.testing.assert_array_equal(a[k], b[k])


def test_a_corrupt_entry_is_rebaked_with_one_warning(device, disk):
    params, kw = CASES["rgb-f16-dual"]
    want = _bytes(bake.bake_luts(params, **kw))
    (entry,) = _entries(disk)
    entry.write_bytes(entry.read_bytes()[: entry.stat().st_size // 3])  # truncated
    bake.clear_cache()
    before = gpu.stats.snapshot()["dispatches"]
    with pytest.warns(cache.CacheWarning, match="unreadable entry") as rec:
        got = _bytes(bake.bake_luts(params, **kw))
    assert len(rec) == 1
    assert gpu.stats.snapshot()["dispatches"] > before  # baked again
    assert {k: v.tobytes() for k, v in got.items()} == {k: v.tobytes() for k, v in want.items()}
    assert np.load(entry)["m"].size == want["m"].size  # stored again, whole


def test_an_entry_of_the_wrong_size_is_discarded(device, disk):
    params, kw = CASES["rgb-no-trt"]
    luts = bake.bake_luts(params, **kw)
    skey = stored.stored_key(params, luts.key)
    cache.store_arrays(stored.KIND, skey, {"m": np.zeros(7, np.uint8),
                                           "n": np.zeros(7, np.uint8)})
    bake.clear_cache()
    with pytest.warns(cache.CacheWarning, match="bytes for a 16×16×1"):
        again = bake.bake_luts(params, **kw)
    assert _bytes(again)["m"].tobytes() == _bytes(luts)["m"].tobytes()


def test_cache_false_neither_reads_nor_writes_the_disk(device, disk):
    params, kw = CASES["rgb-no-trt"]
    bake.bake_luts(params, cache=False, **kw)
    assert _entries(disk) == []


def test_the_key_follows_parameters_bake_and_adapter(device, disk, monkeypatch):
    a = bake.bake_luts(RGB, m_size=16, n_size=16)
    k = stored.stored_key(RGB, a.key)
    assert k == stored.stored_key(RGB, a.key)
    assert k != stored.stored_key(RGB.replace(eta=1.6), a.key)
    assert k != stored.stored_key(RGB, a.key[:1] + (32,) + a.key[2:])
    real = gpu.get_adapter().info

    class Other:
        info = {**real, "device": "another GPU"}

    monkeypatch.setattr(gpu, "get_adapter", lambda: Other())
    assert stored.stored_key(RGB, a.key) != k
    monkeypatch.setenv(cache.CACHE_ENV, "off")
    assert stored.stored_key(RGB, a.key) is None
