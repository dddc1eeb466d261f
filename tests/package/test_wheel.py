"""The built wheel carries its WGSL and assets and finds them without the source tree.

The wheel is built offline (``pip wheel --no-deps --no-build-isolation --no-index``, hatchling
from the venv), unzipped into a temporary folder, and imported by a child Python with that
folder first on ``PYTHONPATH`` and its working directory elsewhere. The child asserts that the
package, its WGSL root and its assets all come from the unzipped folder.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

from support.wheel import build_wheel

ROOT = Path(__file__).resolve().parents[2]

_CHILD = r"""
import json, sys
from pathlib import Path
import marschner_wgpu
from marschner_wgpu import hair, scene, wgsl
print(json.dumps({
    "package": marschner_wgpu.__file__,
    "wgsl_root": str(wgsl._root()),
    "files": wgsl.list_files(),
    "bake_m": wgsl.source("entry_bake_m.wgsl"),
    "assets": str(scene.assets_dir()),
    "default_scene": str(scene.default_scene_path()),
    "default_scene_exists": scene.default_scene_path().is_file(),
    "head": str(hair.asset_path(hair.HEAD_MESH)),
    "head_exists": hair.asset_path(hair.HEAD_MESH).is_file(),
}))
"""


def test_wheel_finds_its_wgsl_and_assets(tmp_path):
    wheel = build_wheel(tmp_path / "dist")
    site = tmp_path / "site"
    with zipfile.ZipFile(wheel) as z:
        z.extractall(site)
    assert (site / "marschner_wgpu" / "py.typed").is_file()

    elsewhere = tmp_path / "cwd"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(site)
    r = subprocess.run([sys.executable, "-c", _CHILD], cwd=elsewhere, env=env,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, f"importing the unzipped wheel failed:\n{r.stderr}"
    got = json.loads(r.stdout)

    pkg = site / "marschner_wgpu"
    for key in ("package", "wgsl_root", "assets", "default_scene", "head"):
        assert Path(got[key]).is_relative_to(pkg), f"{key} = {got[key]} is not inside {pkg}"
    assert Path(got["wgsl_root"]) == pkg / "wgsl"
    assert got["default_scene_exists"] and got["head_exists"]
    assert got["files"] == sorted(p.name for p in (ROOT / "marschner_wgpu" / "wgsl").glob("*.wgsl"))
    # The composed source from the wheel is the one the repository's files give.
    entry = ROOT / "marschner_wgpu" / "wgsl" / "entry_bake_m.wgsl"
    assert got["bake_m"].endswith(entry.read_text(encoding="utf-8"))
    assert "// ---- mw_constants.wgsl ----" in got["bake_m"]
