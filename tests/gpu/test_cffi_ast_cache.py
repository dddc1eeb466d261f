"""gpu.cffi_speedup's stored syntax trees: a process served ``wgpu.h``'s tree from the
persistent cache declares exactly what a process that parsed it declares; a corrupt entry is
parsed again with one warning line."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from marschner_wgpu import cache
from marschner_wgpu.gpu import cffi_speedup

pytestmark = pytest.mark.gpu

#: Every declaration of wgpu.h as cffi holds it: typedefs (C name, size, struct fields and
#: offsets), functions and constants by their model types' C names; and the priming's status.
CHILD = r"""
import json, warnings
warnings.simplefilter("always")
from marschner_wgpu import gpu
from marschner_wgpu.gpu import cffi_speedup
gpu.get_adapter()
from wgpu.backends.wgpu_native._ffi import ffi
out = {}
for name, (tp, quals) in sorted(ffi._parser._declarations.items()):
    row = [repr(tp), quals]
    if name.startswith("typedef "):
        t = ffi.typeof(name[8:])
        row.append(t.cname)
        if t.kind == "struct":
            row.append([(f, ft.type.cname, ft.offset) for f, ft in t.fields])
            row.append(ffi.sizeof(t))
    out[name] = row
print(json.dumps({"decls": out, "active": cffi_speedup.status()["active"]}))
"""


def _child(cache_env: str) -> tuple[dict, str]:
    env = {**os.environ, cache.CACHE_ENV: cache_env}
    proc = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True,
                          env=env, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr[-3000:]
    doc = json.loads(proc.stdout.strip().splitlines()[-1])
    assert doc["active"]
    return doc["decls"], proc.stderr


def _entries(root):
    folder = root / cffi_speedup.AST_CACHE_KIND
    return sorted(folder.glob("*.npz")) if folder.is_dir() else []


def test_stored_trees_declare_what_a_fresh_parse_declares(tmp_path):
    root = tmp_path / "c"
    parsed, _ = _child("off")
    assert len(parsed) > 400 and "typedef WGPUTextureDescriptor" in parsed
    filled, _ = _child(str(root))
    entries = _entries(root)
    assert len(entries) == 2  # wgpu.h and the batch of type strings
    served, err = _child(str(root))
    assert _entries(root) == entries and "rebuilding" not in err
    assert filled == parsed and served == parsed


def test_a_corrupt_tree_is_parsed_again_with_one_warning(tmp_path):
    root = tmp_path / "c"
    parsed, _ = _child(str(root))
    big = max(_entries(root), key=lambda p: p.stat().st_size)
    data = big.read_bytes()
    big.write_bytes(data[: len(data) // 3])
    again, err = _child(str(root))
    assert err.count("rebuilding") == 1, err
    assert again == parsed and big.is_file()
