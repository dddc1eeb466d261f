"""A small render imports none of the heavy optional libraries (issue 22: start-up time)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

#: Top-level packages a 16×16 render of 10 straight strands must not import.
HEAVY = ("trimesh", "imageio", "scipy", "mitsuba", "matplotlib", "pxr", "OpenEXR")

SCRIPT = """
import json, sys
from marschner_wgpu.cli import main
code = main(["render", "-o", sys.argv[1], "--set", "render.width=16", "--set",
             "render.height=16", "--set", "hair.generator=straight", "--set",
             "hair.strands=10"])
print(json.dumps([code, sorted({m.split(".")[0] for m in sys.modules})]))
"""


@pytest.mark.gpu
def test_tiny_render_imports_no_heavy_library(tmp_path):
    out = tmp_path / "t.png"
    proc = subprocess.run([sys.executable, "-c", SCRIPT, str(out)], capture_output=True,
                          text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr
    code, modules = json.loads(proc.stdout.strip().splitlines()[-1])
    assert code in (0, None) and out.stat().st_size > 0
    assert [m for m in HEAVY if m in modules] == []
