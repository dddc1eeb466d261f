"""Host memory: repeated renders do not grow the process, large models stay bounded.

Each measurement runs ``scripts/memory.py`` in a subprocess, so that the other tests of the
session (their models, caches, LUTs) neither add to nor hide the growth. The causes of the
growth these tests guard against, and the figures before and after, are in
``docs/memory.md``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.gpu

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "memory.py"


def _run(*args: str, timeout: float = 300) -> object:
    env = dict(os.environ, PYTHONWARNINGS="error")
    proc = subprocess.run([sys.executable, str(SCRIPT), *args, "--json"], capture_output=True,
                          text=True, timeout=timeout, env=env, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_400_renders_of_one_scene_do_not_grow():
    """One Renderer, 20 warm-up renders, then 400 of the same small scene: the resident set
    grows by less than 8 MB. Before the fix it grew by ≈ 0.86 MB per render (345 MB over
    400): Mesa lavapipe re-compiled the hair and head shaders at every draw and kept each
    copy (an ``if`` on a uniform, inlined by lavapipe; ``docs/memory.md``)."""
    (row,) = _run("growth", "--renders", "400", "--warmup", "20", "--every", "100")
    curve = row["curve"]
    assert curve[-1][0] == 400
    growth = max(mb for _, mb in curve)
    assert growth < 8.0, f"RSS grew by {growth:.1f} MB over 400 renders: {curve}"


def test_no_pipeline_grows_per_render():
    """Every hair pipeline (LUT, analytic, Kajiya–Kay and per-vertex shading, point lights,
    both shadow modes, transparency, 4× MSAA): 60 renders each grow the process by less than
    4 MB. A shader that lavapipe re-compiles per draw leaks ≥ 0.15 MB per draw, ≥ 9 MB here."""
    variants = ["default", "analytic", "kajiya-kay", "per-vertex", "point-light",
                "shadows-deep", "shadows-opacity", "transparent", "msaa4"]
    args = ["growth", "--renders", "60", "--warmup", "10", "--every", "60"]
    for v in variants:
        args += ["--variant", v]
    rows = _run(*args, timeout=400)
    grown = {row["variant"]: row["curve"][-1][1] for row in rows}
    assert set(grown) == set(variants)
    bad = {k: v for k, v in grown.items() if not v < 4.0}
    assert not bad, f"RSS growth over 60 renders (MB): {grown}"


def test_large_model_peak_stays_within_the_estimate():
    """60 000 strands × 32 points (1.92 M points) at 128² with 4× MSAA: the peak resident
    set above the process ready to render stays within ``estimate_host_bytes`` (256 MiB +
    80 bytes per point on lavapipe: 402 MB; measured ≈ 366 MB with the default deep shadows,
    dual scattering and OIT, ≈ 300 MB before issues 16–17). Before the streaming
    upload and the bounded passes the same render took 698 MB (generator temporaries, the
    whole vertex array and its copies, lavapipe's binned primitives of one 1.9 M-point
    pass)."""
    from marschner_wgpu import gpu
    from marschner_wgpu.render.renderer import estimate_host_bytes

    # hair.lod=full: every one of the 60 000 strands drawn (the default styled hair would draw
    # 30 000 of them under its level of detail, plan.lod).
    row = _run("peak", "--set", "hair.strands=60000", "--set", "hair.lod=full",
               "--set", "render.width=128", "--set", "render.height=128",
               "--set", "render.lut_size=64")
    assert row["points"] == 60000 * 32
    bound = estimate_host_bytes(row["points"], gpu.is_fallback(gpu.get_adapter().info))
    used = (row["peak_mb"] - row["base_mb"]) * 2**20
    assert used < bound, (f"peak {used / 2**20:.0f} MB above the base, estimate "
                          f"{bound / 2**20:.0f} MB: {row}")
