"""Build this repository's wheel offline (hatchling from the test environment, no index)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def build_wheel(dist: Path) -> Path:
    """``pip wheel --no-deps --no-build-isolation --no-index`` of the repository into
    ``dist``; returns the wheel's path (fails the test with pip's output otherwise)."""
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                        "--no-index", "--disable-pip-version-check", "-q", "-w", str(dist),
                        str(ROOT)], capture_output=True, text=True, timeout=180)
    assert r.returncode == 0, f"pip wheel failed:\n{r.stdout}{r.stderr}"
    (wheel,) = dist.glob("marschner_wgpu-*.whl")
    return wheel
