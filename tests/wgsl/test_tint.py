"""The WGSL on a second WebGPU implementation: Dawn/Tint through the npm package ``webgpu``.

- Every ``wgsl/*.wgsl`` file, composed alone from its own header, is valid for Tint
  (``examples/node/validate.mjs``), and the validator does report a Tint-only error with
  ``file:line:col`` (so a passing run means something).
- The JavaScript composer (``examples/node/compose.mjs``) gives byte for byte the text of
  :func:`marschner_wgpu.wgsl.source`.
- Where Dawn can execute (OpenGL backend on llvmpipe), its LUT bake (``examples/node/bake.mjs``)
  matches :func:`marschner_wgpu.bake.bake_luts` with the same parameters.

Node or the npm package missing: a skip with the reason, a failure where lavapipe is expected
(``CI=true`` or ``MARSCHNER_EXPECT_LAVAPIPE=1``, where ``scripts/setup.sh`` has run
``npm install``). Dawn unable to execute (bake.mjs exit status 3): a skip with bake.mjs's
message, a failure when ``MARSCHNER_EXPECT_DAWN=1``.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from marschner_wgpu import wgsl
from marschner_wgpu.testing import lavapipe_expected

ROOT = Path(__file__).resolve().parents[2]
NODE_DIR = ROOT / "examples" / "node"
TIMEOUT_S = 60


def _node() -> str:
    """Path of ``node`` once the npm package is installed; skip or fail otherwise."""
    node = shutil.which("node")
    if node is None:
        reason = "node is not installed (Debian 12: apt-get install nodejs npm)"
    elif not (ROOT / "node_modules" / "webgpu" / "package.json").is_file():
        reason = "the npm package 'webgpu' is not installed: run 'npm install' in the repo root"
    else:
        return node
    if lavapipe_expected():
        pytest.fail(f"Tint validation is expected here (CI / MARSCHNER_EXPECT_LAVAPIPE) but "
                    f"{reason}")
    pytest.skip(reason)


def _run(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([_node(), *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=TIMEOUT_S, env={**os.environ, **(env or {})})


def test_every_wgsl_file_is_valid_for_tint():
    r = _run(str(NODE_DIR / "validate.mjs"))
    assert r.returncode == 0, f"Tint rejected WGSL (exit {r.returncode}):\n{r.stdout}{r.stderr}"
    lines = r.stdout.splitlines()
    for name in wgsl.list_files():
        assert any(ln.startswith(f"ok   {name}  ") for ln in lines), (
            f"validate.mjs printed no 'ok' line for {name}:\n{r.stdout}")
    # The compute entry files also went through pipeline creation (override-dependent checks).
    assert any(ln.startswith("ok   entry_bake_m.wgsl ") and "mw_bake_m" in ln for ln in lines)
    assert any(ln.startswith("ok   entry_bake_n.wgsl ") and "mw_bake_n" in ln for ln in lines)


def test_validator_reports_a_tint_only_error_with_its_position(tmp_path):
    # naga accepts an integer varying without @interpolate(flat); Tint rejects it.
    (tmp_path / "mw_dep.wgsl").write_text("// requires:\nconst MW_ONE: u32 = 1u;\n")
    (tmp_path / "bad.wgsl").write_text(
        "// requires: mw_dep.wgsl\n"
        "struct VOut {\n"
        "    @builtin(position) p: vec4f,\n"
        "    @location(0) id: u32,\n"
        "}\n"
        "@vertex fn vs() -> VOut { return VOut(vec4f(0.0), MW_ONE); }\n")
    r = _run(str(NODE_DIR / "validate.mjs"), env={"MW_WGSL_DIR": str(tmp_path)})
    assert r.returncode == 1, f"expected exit 1, got {r.returncode}:\n{r.stdout}{r.stderr}"
    assert any(ln.startswith("ok   mw_dep.wgsl") for ln in r.stdout.splitlines()), r.stdout
    assert "FAIL bad.wgsl" in r.stdout
    # The position is mapped back from the composed text (dependency + banners) to bad.wgsl.
    assert f"{tmp_path / 'bad.wgsl'}:4:18: error:" in r.stdout, r.stdout
    assert "interpolate(flat)" in r.stdout


def test_js_composer_matches_python():
    for name in wgsl.list_files():
        r = _run(str(NODE_DIR / "compose.mjs"), name)
        assert r.returncode == 0, r.stderr
        assert r.stdout == wgsl.source(name), f"compose.mjs and wgsl.source differ for {name}"


# ---- Dawn bake vs wgpu-py bake --------------------------------------------------------------

# Tolerances (|dawn − wgpu| ≤ ATOL + RTOL·|wgpu|, per channel). Both run the same WGSL in f32 on
# Mesa's llvmpipe (Dawn: OpenGL, wgpu-py: Vulkan/lavapipe), but through different compilers
# (Tint → GLSL, naga → SPIR-V), so contraction and transcendental lowering may differ by a few
# ulp; measured here: M bit-identical, N ≤ 4.5e-7 relative. rgba32float: 1e-5 relative.
# rgba16float: both round to f16, so a 1-ulp f16 difference (2^-10 relative) is allowed.
TOLERANCE = {"rgba32float": (1e-5, 1e-6), "rgba16float": (2.0 ** -10, 1e-6)}

CASES = {
    "rgb-f32": dict(params={}, m=32, n=32, format="rgba32float", supersample=1,
                    lobes=("R", "TT", "TRT")),
    "single-f16-ss2-plain-paper": dict(
        params=dict(sigma_a=0.8, trt="plain", absorption="paper"), m=16, n=24,
        format="rgba16float", supersample=2, lobes=("R", "TRT")),
}


def _dawn_bake(tmp_path: Path, case: dict, params) -> dict:
    from marschner_wgpu.bake import marschner_params_array

    u = marschner_params_array(params)[0]
    uniform = {name: np.asarray(u[name]).tolist() for name in u.dtype.names}
    (tmp_path / "uniform.json").write_text(json.dumps(uniform))
    out = tmp_path / "dawn"
    r = _run(str(NODE_DIR / "bake.mjs"), "--out", str(out),
             "--uniform", str(tmp_path / "uniform.json"),
             "--m-size", str(case["m"]), "--n-size", str(case["n"]), "--format", case["format"],
             "--supersample", str(case["supersample"]), "--lobes", ",".join(case["lobes"]),
             "--rgb", "true" if params.rgb else "false", "--trt", params.trt,
             "--absorption", params.absorption)
    if r.returncode == 3:
        # bake.mjs's own message last, Dawn's adapter-discovery warnings (e.g. "eglInitialize
        # failed with EGL_NOT_INITIALIZED") before it.
        lines = [ln.strip() for ln in r.stderr.splitlines()
                 if ln.strip() and "XDG_RUNTIME_DIR" not in ln and "artificially reduced" not in ln]
        reason = " | ".join(lines[-4:])
        if os.environ.get("MARSCHNER_EXPECT_DAWN") == "1":
            pytest.fail(f"MARSCHNER_EXPECT_DAWN=1 but Dawn cannot execute: {reason}")
        pytest.skip(f"Dawn cannot execute here: {reason}")
    assert r.returncode == 0, f"bake.mjs failed (exit {r.returncode}):\n{r.stdout}{r.stderr}"
    meta = json.loads((out / "meta.json").read_text())
    m = np.fromfile(out / "lut_m.f32", "<f4").reshape(meta["lut_m"]["shape"])
    n = np.fromfile(out / "lut_n.f32", "<f4").reshape(meta["lut_n"]["shape"])
    layers = meta["n_layers"]
    if params.rgb:
        n_tt = n[0, ..., 1:4]
        n_trt = n[1, ..., 0:3] if layers > 1 else np.zeros_like(n_tt)
    else:
        n_tt, n_trt = n[0, ..., 1:2], n[0, ..., 2:3]
    return {"M": m, "N_R": n[0, ..., 0], "N_TT": n_tt, "N_TRT": n_trt, "meta": meta}


@pytest.mark.parametrize("case_name", sorted(CASES))
def test_dawn_bake_matches_wgpu(device, tmp_path, case_name):
    from marschner_wgpu.bake import bake_luts
    from marschner_wgpu.model.params import MarschnerParams

    case = CASES[case_name]
    params = MarschnerParams(**case["params"])
    dawn = _dawn_bake(tmp_path, case, params)
    ours = bake_luts(params, case["m"], case["n"], case["format"], case["supersample"],
                     lobes=case["lobes"], n_axis="cos_phi").to_numpy()
    assert dawn["meta"]["adapter"]["backend"] == "opengl"
    rtol, atol = TOLERANCE[case["format"]]
    channels = [("M", i, f"M[..., {i}] ({c})")
                for i, c in enumerate(("M_R", "M_TT", "M_TRT", "cos_theta_d"))]
    channels += [(k, None, k) for k in ("N_R", "N_TT", "N_TRT")]
    for key, i, label in channels:
        a = dawn[key] if i is None else dawn[key][..., i]
        b = ours[key] if i is None else ours[key][..., i]
        assert a.shape == b.shape, f"{label}: Dawn shape {a.shape}, wgpu shape {b.shape}"
        assert np.isfinite(a).all(), f"{label}: Dawn bake holds non-finite values"
        a64, b64 = a.astype(np.float64), b.astype(np.float64)
        err = np.abs(a64 - b64)
        bound = atol + rtol * np.abs(b64)
        worst = tuple(int(j) for j in np.unravel_index(np.argmax(err - bound), err.shape))
        assert (err <= bound).all(), (
            f"{case_name} {label}: Dawn and wgpu differ by {err[worst]:.3g} at {worst} "
            f"(Dawn {a[worst]:.6g}, wgpu {b[worst]:.6g}; allowed {bound[worst]:.3g})")
    # The disabled lobe (TT in the second case) must really be zero on both sides.
    if "TT" not in case["lobes"]:
        assert not dawn["N_TT"].any() and not dawn["M"][..., 1].any()
