"""Two processes rendering different scenes at once with one shared cache folder, one of them
meeting a corrupted entry: both succeed, the corrupted entry is rebuilt with one warning line,
and the cache is whole afterwards (issue 22)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from marschner_wgpu import cache

pytestmark = pytest.mark.gpu

TINY = ["--set", "render.width=16", "--set", "render.height=16", "--set", "hair.strands=10",
        "--set", "render.lut_size=32"]
#: A second scene: another material and no dual scattering (different bake, different plan).
OTHER = [*TINY, "--set", "material.sigma_a=0.25", "--set", "effects.multiple_scattering='none'"]


def _render(root, out, extra) -> subprocess.Popen:
    env = {k: v for k, v in os.environ.items() if k != cache.MAX_MB_ENV}
    env[cache.CACHE_ENV] = str(root)
    return subprocess.Popen([sys.executable, "-m", "marschner_wgpu", "render", *extra, "-o",
                             str(out), "--quiet"], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _finish(proc: subprocess.Popen) -> tuple[int, str]:
    _, err = proc.communicate(timeout=600)
    return proc.returncode, "\n".join(ln for ln in err.splitlines()
                                      if not ln.startswith("error: XDG_RUNTIME_DIR"))


def test_two_renders_at_once_one_with_a_corrupt_entry(tmp_path):
    root = tmp_path / "shared-cache"
    code, err = _finish(_render(root, tmp_path / "fill.png", TINY))  # fills the cache
    assert code == 0, err
    bakes = sorted((root / "lut-bake").glob("*.npz"))
    assert len(bakes) == 1
    bakes[0].write_bytes(b"PK\x03\x04 this is not an npz any more")  # corrupted
    a = _render(root, tmp_path / "a.png", TINY)
    b = _render(root, tmp_path / "b.png", OTHER)
    (code_a, err_a), (code_b, err_b) = _finish(a), _finish(b)
    assert code_a == 0, err_a
    assert code_b == 0, err_b
    assert (tmp_path / "a.png").stat().st_size > 0 and (tmp_path / "b.png").stat().st_size > 0
    warn = [ln for ln in err_a.splitlines() if "warning" in ln]
    assert len(warn) == 1 and "cache" in warn[0] and "rebuilding" in warn[0], err_a
    assert "Traceback" not in err_a + err_b
    assert err_b == "", err_b
    # both bakes are stored, whole: a third run reads them without a warning
    assert len(list((root / "lut-bake").glob("*.npz"))) == 2
    code, err = _finish(_render(root, tmp_path / "c.png", TINY))
    assert code == 0 and err == "", err
    assert (tmp_path / "c.png").read_bytes() == (tmp_path / "a.png").read_bytes()
