"""``examples/consumer``: an outside project's pytest suite using the plugin exactly as the
README's testing section says, in a fresh virtual environment that installs the built wheel
with the ``[testing]`` extra from the package index (nothing from this checkout is importable
there), run from the repository root (not the example's folder)."""

from __future__ import annotations

import os
import subprocess
import venv
from pathlib import Path

import pytest
from support.wheel import build_wheel

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "consumer"


@pytest.mark.gpu
def test_consumer_example_in_a_fresh_environment(tmp_path):
    wheel = build_wheel(tmp_path / "dist")
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=True)
    py = env_dir / "bin" / "python"
    # --no-compile: the one pytest run below imports a fraction of what pip would compile
    r = subprocess.run([str(py), "-m", "pip", "install", "-q", "--disable-pip-version-check",
                        "--no-compile", f"marschner-wgpu[testing] @ {wheel.as_uri()}"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, f"pip install of the wheel with [testing] failed:\n{r.stderr}"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["CI"] = "true"  # a missing adapter must fail, not skip
    r = subprocess.run([str(py), "-m", "pytest", "-p", "no:cacheprovider", "-q",
                        str(EXAMPLE.relative_to(ROOT))], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, f"the consumer example failed:\n{r.stdout}{r.stderr}"
    assert "2 passed" in r.stdout, r.stdout
    # the package came from the wheel, not from this checkout
    r = subprocess.run([str(py), "-c", "import marschner_wgpu; print(marschner_wgpu.__file__)"],
                       cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60)
    assert str(env_dir) in r.stdout, r.stdout
