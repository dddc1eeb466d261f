"""gpu.cffi_speedup: wgpu-py's C type strings are parsed by cffi in one batch, into exactly the
ctype objects cffi builds one string at a time; untested versions leave cffi alone."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from marschner_wgpu import gpu
from marschner_wgpu.gpu import cffi_speedup

pytestmark = pytest.mark.gpu


@pytest.fixture(scope="module")
def ffi():
    gpu.get_adapter()  # installs the speed-up
    from wgpu.backends.wgpu_native._ffi import ffi

    return ffi


def test_active_on_the_pinned_versions(ffi):
    st = cffi_speedup.status()
    assert st["active"], st["reason"]
    assert st["reason"] is None
    # wgpu-py 0.32's backend hands cffi about 110 distinct type strings
    assert st["primed"] >= 80, st


def test_every_primed_type_is_the_one_cffi_parses_itself(ffi):
    from pathlib import Path

    from wgpu.backends.wgpu_native import _ffi

    strings = cffi_speedup.wgpu_type_strings(Path(_ffi.__file__).parent)
    assert "WGPUTextureDescriptor *" in strings and "WGPUAdapter[]" in strings
    assert "WGPURequestAdapterCallbackInfo *" in strings  # new_struct(...) adds " *"
    checked = 0
    for cdecl in strings:
        primed = ffi._parsed_types.get(cdecl)
        assert primed is not None, f"{cdecl!r} was not primed"
        del ffi._parsed_types[cdecl]
        try:
            with ffi._lock:
                fresh = ffi._typeof_locked(cdecl)  # cffi's own one-string path
        finally:
            ffi._parsed_types[cdecl] = primed
        assert fresh[0] is primed[0], f"{cdecl!r}: {fresh[0]} != {primed[0]}"
        assert fresh[1] == primed[1], cdecl
        checked += 1
    assert checked == len(strings) >= 80


def test_a_primed_struct_still_works(ffi):
    s = ffi.new("WGPUExtent3D *")
    s.width, s.height, s.depthOrArrayLayers = 3, 4, 5
    assert (s.width, s.height, s.depthOrArrayLayers) == (3, 4, 5)
    assert ffi.sizeof(s[0]) == 12


@pytest.mark.parametrize(("wgpu_v", "cffi_v", "off"), [
    ("0.32.0", "2.1.1", False),
    ("0.32.3", "1.17.1", False),
    ("0.33.0", "2.1.1", True),
    ("0.31.2", "2.1.1", True),
    ("0.32.0", "2.2.0", True),
    ("0.32.0", "1.16.0", True),
])
def test_untested_versions_are_refused(wgpu_v, cffi_v, off):
    why = cffi_speedup._versions_supported(wgpu_v, cffi_v)
    assert (why is not None) == off
    if off:
        assert ("wgpu" in why) if wgpu_v[:4] != "0.32" else ("cffi" in why)


def test_switched_off_by_the_variable_and_info_warns():
    code = ("from marschner_wgpu import gpu\nfrom marschner_wgpu.cli import main\n"
            "main(['info'])\n")
    env = dict(os.environ, **{cffi_speedup.ENV: "0"})
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    line = next(ln for ln in proc.stdout.splitlines() if ln.startswith("cffi:"))
    assert "warning: type parsing not batched" in line and "MARSCHNER_WGPU_CFFI_SPEEDUP=0" in line


def test_info_says_it_is_active(ffi, capsys):
    from marschner_wgpu.cli import main

    assert main(["info"]) == 0
    line = next(ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("cffi:"))
    assert "C types primed" in line
