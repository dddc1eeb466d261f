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

#: Every declaration of wgpu.h as cffi's parser holds it: each model type's C name, and a
#: struct's or union's fields, field types and bit sizes (model objects only: no parse per
#: name); and the priming's status.
CHILD = r"""
import json
from marschner_wgpu import gpu
from marschner_wgpu.gpu import cffi_speedup
gpu.get_adapter()
from wgpu.backends.wgpu_native._ffi import ffi
out = {}
for name, (tp, quals) in sorted(ffi._parser._declarations.items()):
    row = [repr(tp), quals]
    if getattr(tp, "fldnames", None) is not None:
        row += [list(tp.fldnames), [repr(t) for t in tp.fldtypes], list(tp.fldbitsize)]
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
    assert any(len(row) == 5 and row[2] for row in parsed.values())  # struct fields compared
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
