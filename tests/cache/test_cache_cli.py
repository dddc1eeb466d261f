"""``marschner-wgpu cache info|clear``: root, entries and bytes per kind, the bound; clear
empties the cache; the cache switched off says so."""

from __future__ import annotations

import json

import numpy as np
import pytest

from marschner_wgpu import cache
from marschner_wgpu.cli import main


@pytest.fixture
def root(tmp_path, monkeypatch):
    monkeypatch.setenv(cache.CACHE_ENV, str(tmp_path / "c"))
    monkeypatch.setenv(cache.MAX_MB_ENV, "64")
    return tmp_path / "c"


def _fill() -> None:
    cache.store_arrays("lut-bake", cache.entry_key("lut-bake", {"a": 1}),
                       {"m": np.zeros(1000, np.uint8)})
    cache.store_arrays("lut-bake", cache.entry_key("lut-bake", {"a": 2}),
                       {"m": np.zeros(500, np.uint8)})
    cache.store_json("plan-dual-bound", cache.entry_key("plan-dual-bound", {"a": 1}),
                     [0.5, 0.25, 0.125])


def test_info_reports_root_kinds_and_bound(root, capsys):
    _fill()
    assert main(["cache", "info"]) == 0
    out = capsys.readouterr().out
    assert f"root:    {root}" in out
    assert "bound:   64.0 MiB" in out
    assert "entries: 3" in out
    lines = {ln.split()[0]: ln.split() for ln in out.splitlines() if ln.startswith("  ")}
    assert lines["lut-bake"][1] == "2" and lines["plan-dual-bound"][1] == "1"


def test_info_json_counts_bytes_per_kind(root, capsys):
    _fill()
    assert main(["cache", "info", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["root"] == str(root) and info["enabled"] is True
    assert info["max_bytes"] == 64 << 20
    assert info["entries"] == 3
    kinds = info["kinds"]
    assert kinds["lut-bake"]["entries"] == 2
    on_disk = sum(p.stat().st_size for p in (root / "lut-bake").iterdir())
    assert kinds["lut-bake"]["bytes"] == on_disk > 1500
    assert info["bytes"] == on_disk + kinds["plan-dual-bound"]["bytes"]


def test_clear_empties_it(root, capsys):
    _fill()
    assert main(["cache", "clear"]) == 0
    out = capsys.readouterr().out
    assert "cleared 3 entries" in out and str(root) in out
    assert cache.cache_info()["entries"] == 0
    assert main(["cache", "info"]) == 0
    assert "entries: 0" in capsys.readouterr().out


def test_off(monkeypatch, capsys):
    monkeypatch.setenv(cache.CACHE_ENV, "off")
    assert main(["cache", "info"]) == 0
    assert "cache: off" in capsys.readouterr().out
    assert main(["cache", "clear"]) == 0
    assert "nothing to clear" in capsys.readouterr().out


def test_an_action_is_required(capsys):
    with pytest.raises(SystemExit) as e:
        main(["cache"])
    assert e.value.code == 2
    assert "ACTION" in capsys.readouterr().err


def test_info_names_mesas_shader_cache_and_clear_leaves_it(root, tmp_path, monkeypatch, capsys):
    mesa = tmp_path / "mesa"
    (mesa / "mesa_shader_cache" / "ab").mkdir(parents=True)
    (mesa / "mesa_shader_cache" / "ab" / "entry").write_bytes(b"x" * 3000)
    monkeypatch.setenv("MESA_SHADER_CACHE_DIR", str(mesa))
    monkeypatch.delenv("MESA_SHADER_CACHE_DISABLE", raising=False)
    assert main(["cache", "info", "--json"]) == 0
    m = json.loads(capsys.readouterr().out)["mesa_shader_cache"]
    assert m == {"folder": str(mesa / "mesa_shader_cache"), "enabled": True, "bytes": 3000}
    assert main(["cache", "clear"]) == 0
    assert (mesa / "mesa_shader_cache" / "ab" / "entry").exists()
    monkeypatch.setenv("MESA_SHADER_CACHE_DISABLE", "true")
    capsys.readouterr()
    assert main(["cache", "info"]) == 0
    assert "mesa:    off" in capsys.readouterr().out
