"""Adapter choice by backend, the OpenGL-only machine (simulated: ``VK_ICD_FILENAMES`` naming
no file hides every Vulkan driver, as on a fresh Debian 12 with Mesa's GL libraries only), and
``scripts/setup.sh`` on such a machine (with a stand-in ``apt-get``, so no network is used)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from support.expect import skip_unless

from marschner_wgpu import gpu

ROOT = Path(__file__).resolve().parents[2]
#: The environment of a machine whose only wgpu adapter is Mesa's OpenGL llvmpipe.
OPENGL_ONLY = {"VK_ICD_FILENAMES": "/nonexistent.json"}


def _env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("MARSCHNER_WGPU_ADAPTER",
                                                             "WGPU_BACKEND_TYPE")}
    env.update(extra)
    return env


def _opengl_adapter_exists() -> bool:
    code = ("import wgpu, sys\n"
            "sys.exit(0 if any(a.info['backend_type'] == 'OpenGL' for a in "
            "wgpu.gpu.enumerate_adapters_sync()) else 1)\n")
    return subprocess.run([sys.executable, "-c", code], env=_env(**OPENGL_ONLY),
                          capture_output=True, timeout=60).returncode == 0


@pytest.fixture(scope="module")
def opengl_only():
    """The simulated OpenGL-only machine; it needs Mesa's GL libraries, which CI's machines
    have (issue 13: CI proves the OpenGL-only path), so there a missing GL adapter fails."""
    skip_unless(_opengl_adapter_exists(), "no OpenGL adapter on this machine (Mesa's GL "
                "libraries are needed to simulate the OpenGL-only machine)")


needs_gl = pytest.mark.usefixtures("opengl_only")


def test_rank_prefers_native_backends_then_hardware():
    infos = [{"backend_type": "OpenGL", "adapter_type": "DiscreteGPU"},
             {"backend_type": "Vulkan", "adapter_type": "CPU"},
             {"backend_type": "Vulkan", "adapter_type": "IntegratedGPU"},
             {"backend_type": "Metal", "adapter_type": "DiscreteGPU"},
             {"backend_type": "D3D12", "adapter_type": "Unknown"}]
    assert gpu.rank_adapters(infos) == [3, 2, 1, 4, 0]


def test_fallback_means_software():
    assert gpu.is_fallback({"adapter_type": "CPU"})
    assert not gpu.is_fallback({"adapter_type": "DiscreteGPU"})


@pytest.mark.gpu
def test_vulkan_chosen_over_opengl_when_both_exist():
    info = gpu.get_adapter().info
    assert info["backend_type"] in gpu.NATIVE_BACKENDS
    assert gpu.is_lavapipe() == (info["backend_type"] == "Vulkan"
                                 and info["adapter_type"] == "CPU")


@needs_gl
def test_opengl_only_machine_is_refused_in_one_line_before_any_work(tmp_path):
    out = tmp_path / "out.png"
    proc = subprocess.run([sys.executable, "-m", "marschner_wgpu", "render", "-o", str(out)],
                          env=_env(**OPENGL_ONLY), capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0
    lines = [ln for ln in proc.stderr.splitlines() if not ln.startswith("error: XDG")]
    assert len(lines) == 1, proc.stderr
    assert "OpenGL" in lines[0] and "mesa-vulkan-drivers" in lines[0]
    assert "WGPU_BACKEND_TYPE=Vulkan" in lines[0]
    assert "Traceback" not in proc.stderr
    assert not out.exists()


@needs_gl
def test_opengl_only_machine_is_not_lavapipe():
    code = ("from marschner_wgpu import gpu\n"
            "print(gpu.is_lavapipe())\n"
            "try:\n    gpu.get_device()\nexcept gpu.DeviceError as e:\n"
            "    print('DeviceError:', e)\n")
    proc = subprocess.run([sys.executable, "-c", code], env=_env(**OPENGL_ONLY),
                          capture_output=True, text=True, timeout=60)
    first, second = proc.stdout.strip().splitlines()
    assert first == "False"  # the OpenGL llvmpipe has lavapipe's name, not its backend
    assert second.startswith("DeviceError: the only usable wgpu adapter is llvmpipe")


@needs_gl
def test_forcing_opengl_is_refused_too():
    code = "from marschner_wgpu import gpu\ngpu.get_device()\n"
    proc = subprocess.run([sys.executable, "-c", code],
                          env=_env(WGPU_BACKEND_TYPE="OpenGL"), capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode != 0 and "DeviceError" in proc.stderr
    assert "cannot draw the hair pass" in proc.stderr


@needs_gl
def test_setup_installs_lavapipe_on_an_opengl_only_machine(tmp_path):
    """setup.sh renders a tiny scene; on the OpenGL-only machine that fails, so it installs
    mesa-vulkan-drivers (here a stand-in apt-get that records its arguments; the simulated
    machine stays without Vulkan, so setup then fails with the render's reason) and never
    says "ready"."""
    if not (ROOT / ".venv" / "bin" / "python").exists():
        pytest.skip("setup.sh needs the repository's .venv (made by setup.sh itself)")
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    log = tmp_path / "apt.log"
    fake = bin_dir / "apt-get"
    fake.write_text(f"#!/bin/sh\necho \"$@\" >> {log}\nexit 0\n")
    fake.chmod(0o755)
    env = _env(**OPENGL_ONLY, PATH=f"{bin_dir}:{os.environ['PATH']}")
    proc = subprocess.run(["bash", str(ROOT / "scripts" / "setup.sh")], env=env, cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0, out
    assert "install -y -qq mesa-vulkan-drivers" in log.read_text(), out
    assert "no adapter can render here" in out and "OpenGL" in out
    assert "ready" not in proc.stdout
