"""``examples/standalone_render.py``: another wgpu app using only the ``.wgsl`` files and a LUT
npz from the CLI, run in a subprocess where importing ``marschner_wgpu`` raises."""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "examples" / "standalone_render.py"
SIZE = 96

# Runs the script as __main__ with marschner_wgpu made unimportable (sys.modules[...] = None
# makes every `import marschner_wgpu...` raise ImportError), so the example cannot lean on it.
_RUNNER = ("import runpy, sys; sys.modules['marschner_wgpu'] = None; "
           "sys.argv = sys.argv[1:]; runpy.run_path(sys.argv[0], run_name='__main__')")


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env.setdefault("XDG_RUNTIME_DIR", "/tmp")
    env.pop("PYTHONPATH", None)
    return env


@pytest.fixture(scope="module")
def cli_luts(tmp_path_factory) -> Path:
    """A small RGB LUT npz written by ``marschner-wgpu bake`` (the GPU bake)."""
    out = tmp_path_factory.mktemp("luts") / "luts.npz"
    r = subprocess.run([sys.executable, "-m", "marschner_wgpu", "bake", "--dual", "--m-size",
                        "32", "--n-size", "32", "-o", str(out)], capture_output=True, text=True,
                       timeout=120, env=_env())
    assert r.returncode == 0, f"marschner-wgpu bake failed:\n{r.stdout}{r.stderr}"
    return out


def test_standalone_script_does_not_import_the_package():
    tree = ast.parse(SCRIPT.read_text(encoding="utf-8"))
    imported = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import)
                for a in n.names}
    imported |= {(n.module or "").split(".")[0] for n in ast.walk(tree)
                 if isinstance(n, ast.ImportFrom)}
    assert "marschner_wgpu" not in imported
    assert imported <= {"__future__", "argparse", "json", "math", "re", "struct", "sys", "zlib",
                        "pathlib", "numpy", "wgpu"}, imported


@pytest.mark.gpu
def test_standalone_render_writes_a_shaded_png(cli_luts, tmp_path):
    png, hdr_path = tmp_path / "strands.png", tmp_path / "hdr.npy"
    r = subprocess.run([sys.executable, "-c", _RUNNER, str(SCRIPT), str(cli_luts), "-o",
                        str(png), "--size", str(SIZE), "--hdr", str(hdr_path)],
                       cwd=tmp_path, capture_output=True, text=True, timeout=120, env=_env())
    assert r.returncode == 0, f"standalone_render.py failed:\n{r.stdout}{r.stderr}"
    report = json.loads(r.stdout.strip().splitlines()[-1])
    assert report["rgb"] is True  # the CLI's default parameters have an RGB σ_a

    hdr = np.load(hdr_path)
    assert hdr.shape == (SIZE, SIZE, 4)
    assert np.isfinite(hdr).all(), "the HDR image holds NaN or inf"

    img = iio.imread(png)
    assert img.shape == (SIZE, SIZE, 4) and img.dtype == np.uint8
    rgb = img[..., :3].astype(np.int16)
    background = rgb[0, 0]
    assert (rgb[0, :] == background).all() and (rgb[:, 0] == background).all(), (
        "the image border should be background (the strands sit inside the frame)")
    hair = np.any(np.abs(rgb - background) > 2, axis=-1)
    fraction = hair.mean()
    assert 0.02 < fraction < 0.6, f"hair covers {fraction:.1%} of the image"
    # Shading varies along and across strands (not one flat colour).
    assert rgb[hair].std(axis=0).max() > 5.0
    assert np.isclose(hair.sum(), report["hair_pixels"], rtol=0.5)


def test_standalone_uniform_layouts_match_the_package():
    """The script's WGSL struct-layout reader against the package's NumPy dtypes."""
    sys.path.insert(0, str(SCRIPT.parent))
    try:
        import standalone_render as sr
    finally:
        sys.path.remove(str(SCRIPT.parent))
    from marschner_wgpu import bake, render, wgsl
    from marschner_wgpu.gpu.structs import MAX_LIGHTS

    code = wgsl.source("entry_hair_lines.wgsl") + wgsl.source("entry_bake_m.wgsl")
    for name, dtype in (("MwFrame", render.FRAME_DTYPE), ("MwLight", render.LIGHT_DTYPE),
                        ("MwMarschnerParams", bake.MARSCHNER_PARAMS_DTYPE)):
        fields, _, size = sr.struct_layout(code, name)
        assert [(f[0], f[1]) for f in fields] == [(n, dtype.fields[n][1]) for n in dtype.names]
        assert size == dtype.itemsize, name
    assert sr.struct_layout(code, "MwLights")[2] == MAX_LIGHTS * render.LIGHT_DTYPE.itemsize
    for name in wgsl.list_files():
        assert sr.compose(name) == wgsl.source(name), name
