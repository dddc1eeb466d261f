"""The marschner-wgpu command line, atomic writes, and the README/CI command contract."""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from marschner_wgpu import cli
from marschner_wgpu.files import atomic_write, write_text_atomic
from marschner_wgpu.model.params import MarschnerParams

ROOT = Path(__file__).resolve().parents[2]
HAVE_LUT = importlib.util.find_spec("marschner_wgpu.lut") is not None


def _run_cli(*args: str, **env: str) -> subprocess.CompletedProcess[str]:
    full_env = dict(os.environ)
    full_env.pop("XDG_RUNTIME_DIR", None)  # gpu.py must provide one before importing wgpu
    full_env.pop("MARSCHNER_WGPU_TRACEBACK", None)
    full_env.update(env)
    return subprocess.run([sys.executable, "-m", "marschner_wgpu", *args], capture_output=True,
                          text=True, env=full_env, timeout=120)


def _assert_one_line_error(proc: subprocess.CompletedProcess[str], *needles: str) -> None:
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("marschner-wgpu: error: ")
    assert "Traceback" not in proc.stderr
    for needle in needles:
        assert needle in lines[0]


# --- info ----------------------------------------------------------------------------------------


def test_info_prints_adapter_and_limits(device, capsys):
    assert cli.main(["info"]) == 0
    out = capsys.readouterr().out
    from marschner_wgpu import gpu

    assert gpu.adapter_info()["name"] in out
    assert "max-storage-buffer-binding-size" in out
    assert "max-texture-dimension-2d" in out


def test_info_json(device, capsys):
    assert cli.main(["info", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["limits"]["max-buffer-size"] > 0
    assert isinstance(info["features"], list)


def test_info_subprocess_has_clean_stderr(device):
    """No Mesa complaint about XDG_RUNTIME_DIR (unset in the child) or anything else."""
    proc = _run_cli("info")
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    assert "adapter:" in proc.stdout


def test_info_without_adapter_is_one_line_error():
    _assert_one_line_error(_run_cli("info", MARSCHNER_WGPU_NO_ADAPTER="1"), "no wgpu adapter")


# --- --set and --params -----------------------------------------------------------------------


@pytest.mark.parametrize(("item", "expected"), [
    ("eta=1.6", ("eta", 1.6)),
    ("eta = 2", ("eta", 2)),
    ("sigma_a=[0.1, 0.2, 0.3]", ("sigma_a", [0.1, 0.2, 0.3])),
    ('trt="plain"', ("trt", "plain")),
    ("trt=plain", ("trt", "plain")),  # not TOML: kept as a string
    ("note=a=b", ("note", "a=b")),  # only the first '=' splits
    ("flag=true", ("flag", True)),
])
def test_parse_set(item, expected):
    assert cli.parse_set(item) == expected


@pytest.mark.parametrize("item", ["eta", "=1.5", ""])
def test_parse_set_rejects_missing_key_or_equals(item):
    with pytest.raises(cli.UsageError, match="key=value"):
        cli.parse_set(item)


def _ns(params=None, sets=()):
    return argparse.Namespace(params=params, set_items=list(sets))


def test_params_from_file_then_set(tmp_path):
    f = tmp_path / "p.json"
    f.write_text(MarschnerParams(eta=1.7, trt="plain").to_json())
    p = cli.params_from_args(_ns(f, ["beta_r_deg=6", "sigma_a=[0.2, 0.3, 0.4]"]))
    assert p == MarschnerParams(eta=1.7, trt="plain", beta_r_deg=6.0,
                                sigma_a=(0.2, 0.3, 0.4))
    assert cli.params_from_args(_ns()) == MarschnerParams()


def test_params_errors_name_the_problem(tmp_path):
    with pytest.raises(ValueError, match="no field 'foo'"):
        cli.params_from_args(_ns(sets=["foo=1"]))
    with pytest.raises(ValueError, match="cannot read --params"):
        cli.params_from_args(_ns(tmp_path / "missing.json"))


def test_bad_param_is_one_line_exit_2_no_traceback(tmp_path):
    out = tmp_path / "luts.npz"
    proc = _run_cli("bake", "--backend", "numpy", "--set", "eta=99", "-o", str(out))
    _assert_one_line_error(proc, "eta")
    assert not out.exists()


def test_errors_in_process_return_2(tmp_path, capsys):
    assert cli.main(["bake", "--set", "nonsense", "-o", str(tmp_path / "a.npz")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("marschner-wgpu: error: --set")


def test_format_with_numpy_backend_is_refused(tmp_path, capsys):
    assert cli.main(["bake", "--backend", "numpy", "--format", "rgba32float",
                     "-o", str(tmp_path / "a.npz")]) == 2
    assert "--format applies to --backend gpu only" in capsys.readouterr().err


def test_gpu_backend_without_baker_is_a_clean_error(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "marschner_wgpu.bake", None)  # import now fails
    assert cli.main(["bake", "--backend", "gpu", "-o", str(tmp_path / "a.npz")]) == 2
    assert "use --backend numpy" in capsys.readouterr().err


def test_bake_numpy_writes_npz_and_previews(tmp_path, capsys):
    """Needs the lead's marschner_wgpu.lut: fails (not skips) until it exists."""
    if not HAVE_LUT:
        pytest.fail("marschner_wgpu.lut is not written yet (the lead's module)")
    from marschner_wgpu import lut

    out = tmp_path / "luts.npz"
    assert cli.main(["bake", "--backend", "numpy", "--m-size", "16", "--n-size", "16",
                     "--set", "eta=1.6", "-o", str(out)]) == 0
    printed = capsys.readouterr().out.splitlines()
    assert printed[0] == f"wrote {out}"
    assert len(printed) >= 2  # at least one preview
    for line in printed:
        assert Path(line.removeprefix("wrote ")).is_file()
    assert lut.load_luts(out)
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


# --- atomic writes -----------------------------------------------------------------------------


def test_atomic_write_replaces_on_success(tmp_path):
    target = tmp_path / "data.npz"
    target.write_text("old")
    with atomic_write(target) as tmp:
        assert tmp.parent == target.parent and tmp.suffix == ".npz" and tmp != target
        tmp.write_text("new")
        assert target.read_text() == "old"  # nothing visible before the body finishes
    assert target.read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["data.npz"]


def test_atomic_write_keeps_existing_file_on_failure(tmp_path):
    target = tmp_path / "data.txt"
    write_text_atomic(target, "precious")
    with pytest.raises(RuntimeError, match="disk on fire"):
        with atomic_write(target) as tmp:
            tmp.write_text("half writ")
            raise RuntimeError("disk on fire")
    assert target.read_text() == "precious"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["data.txt"]  # temp file removed


def test_atomic_write_body_that_writes_nothing_fails(tmp_path):
    target = tmp_path / "x.txt"
    with pytest.raises(FileNotFoundError, match="did not write"):
        with atomic_write(target):
            pass
    assert not target.exists()


# --- the README and CI run the same command ---------------------------------------------------


def test_readme_first_lines_and_ci_command():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert lines[0] == "bash scripts/setup.sh && .venv/bin/marschner-wgpu render -o out.png"
    assert lines[1] == 'bash scripts/setup.sh && .venv/bin/python -m pytest -m "not slow"'
    ci = (ROOT / ".ci" / "run").read_text()
    assert lines[1] in ci
    assert "set -euo pipefail" in ci
    assert os.access(ROOT / ".ci" / "run", os.X_OK)


@pytest.mark.gpu
def test_bake_n_axis_phi_on_both_backends_agree(tmp_path, device):
    """``bake --n-axis phi``: both backends record the axis and agree at the f16 bound."""
    import numpy as np

    from marschner_wgpu import load_luts

    out = {}
    for backend in ("gpu", "numpy"):
        path = tmp_path / f"{backend}.npz"
        assert cli.main(["bake", "--backend", backend, "--n-axis", "phi", "--m-size", "16",
                         "--n-size", "32", "-o", str(path)]) == 0
        out[backend] = load_luts(path)
        assert str(out[backend]["n_axis"]) == "phi"
    for key in ("N_R", "N_TT", "N_TRT"):
        a, b = out["gpu"][key], out["numpy"][key]
        # rgba16float: 2^-11 relative rounding plus f16 subnormal spacing
        with np.errstate(under="ignore"):  # rtol·|b| of tiny texels
            np.testing.assert_allclose(a, b, rtol=2.0**-10, atol=1e-7, err_msg=key)


# --- one error family: user errors are one line, bugs keep their traceback ----------------------


@pytest.mark.parametrize(("argv", "needle"), [
    (["bake", "--backend", "numpy", "--m-size", "8", "-o", "{tmp}/a.npz"], "m_size = 8"),
    (["bake", "--backend", "numpy", "--supersample", "9", "-o", "{tmp}/a.npz"], "supersample"),
    (["bake", "--backend", "numpy", "-o", "{tmp}/a.txt"], "-o must name a .npz"),
    (["render", "--dry-run", "--set", "render.widht=64", "-o", "{tmp}/a.png"], "render.widht"),
    (["render", "--dry-run", "-o", "{tmp}/no/such/dir/a.png"], "does not exist"),
    (["bench", "bake", "--sizes", "8"], "m_size = 8"),
    (["wgsl", "no_such_file"], "no file 'no_such_file.wgsl'"),
])
def test_user_error_in_each_command_is_one_line_exit_2(tmp_path, capsys, argv, needle):
    """Each is a MarschnerError (ArgumentError, SceneError, UsageError) raised before any GPU
    work; the CLI prints one line and returns 2."""
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("marschner-wgpu: error: "), err
    assert needle in err, err


def test_info_device_error_is_one_line_exit_2(monkeypatch, capsys):
    from marschner_wgpu import gpu
    from marschner_wgpu.errors import DeviceError

    def no_adapter():
        raise DeviceError("no wgpu adapter (simulated)")

    monkeypatch.setattr(gpu, "adapter_info", no_adapter)
    assert cli.main(["info"]) == 2
    assert capsys.readouterr().err == "marschner-wgpu: error: no wgpu adapter (simulated)\n"


@pytest.mark.parametrize("bug", [ValueError("boom"), ZeroDivisionError("boom"),
                                 TypeError("boom")])
def test_internal_bug_in_info_propagates(monkeypatch, capsys, bug):
    """Not a MarschnerError or OSError: a bug, so main lets it through with its traceback."""
    from marschner_wgpu import gpu

    def broken():
        raise bug

    monkeypatch.setattr(gpu, "adapter_info", broken)
    with pytest.raises(type(bug), match="boom"):
        cli.main(["info"])
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("bug", [ValueError("boom"), ZeroDivisionError("boom")])
def test_internal_bug_in_bake_propagates(tmp_path, monkeypatch, bug):
    from marschner_wgpu import lut

    def broken(*args, **kwargs):
        raise bug

    monkeypatch.setattr(lut, "bake_numpy", broken)
    with pytest.raises(type(bug), match="boom"):
        cli.main(["bake", "--backend", "numpy", "-o", str(tmp_path / "a.npz")])
    assert not (tmp_path / "a.npz").exists()


def test_keyboard_interrupt_exits_130(monkeypatch, capsys):
    from marschner_wgpu import gpu

    def interrupted():
        raise KeyboardInterrupt

    monkeypatch.setattr(gpu, "adapter_info", interrupted)
    assert cli.main(["info"]) == 130
    assert capsys.readouterr().err == "marschner-wgpu: interrupted\n"


# --- one n_axis default ----------------------------------------------------------------------


def test_bake_cli_defaults_are_the_vocabulary_defaults():
    from marschner_wgpu import vocabulary

    sub = next(a for a in cli.build_parser()._actions
               if isinstance(a, argparse._SubParsersAction))
    args = sub.choices["bake"].parse_args([])
    assert args.n_axis == vocabulary.DEFAULT_N_AXIS == "phi"
    assert args.m_size == args.n_size == vocabulary.DEFAULT_LUT_SIZE
    assert args.format is None  # gpu backend: vocabulary.DEFAULT_LUT_FORMAT


@pytest.mark.gpu
def test_luts_baked_with_cli_defaults_render_the_default_scene(tmp_path, device):
    """``marschner-wgpu bake --dual -o x.npz`` with every other default, loaded and handed to
    a Renderer, draws the default scene: the bake's N axis is the scene's (no n_axis
    refusal). ``--dual``: the default scene runs dual scattering and the environment light,
    which read the dual table (a bake without it is refused: tests/cli/test_bake_cli.py)."""
    import numpy as np

    from marschner_wgpu import load_luts
    from marschner_wgpu.render import Renderer, luts_from_arrays
    from marschner_wgpu.scene import default_scene_path

    out = tmp_path / "x.npz"
    assert cli.main(["bake", "--dual", "-o", str(out)]) == 0
    arrays = load_luts(out)
    assert str(arrays["n_axis"]) == "phi" and "dual" in arrays
    result = Renderer(luts=luts_from_arrays(arrays)).render(
        default_scene_path(),
        overrides=["render.width=64", "render.height=64", "render.msaa=1", "hair.strands=50"])
    assert result.plan.n_axis == "phi" and result.plan.shading == "lut"
    assert result.image.shape[:2] == (64, 64)
    assert np.isfinite(result.hdr).all() and result.image[..., :3].any()


# --- a reader that stops early ---------------------------------------------------------------


def _env_without_traceback() -> dict[str, str]:
    env = dict(os.environ)
    env.pop("MARSCHNER_WGPU_TRACEBACK", None)
    return env


@pytest.mark.parametrize("argv", [["wgsl", "--list"], ["wgsl", "entry_hair_lines.wgsl"]])
def test_closed_stdout_exits_quietly(argv):
    """Standard output closed before anything is written (deterministic: the read end of the
    pipe is closed up front): no "error: Broken pipe", no traceback, status 141."""
    r, w = os.pipe()
    os.close(r)
    try:
        proc = subprocess.run([sys.executable, "-m", "marschner_wgpu", *argv], stdout=w,
                              stderr=subprocess.PIPE, text=True, timeout=120,
                              env=_env_without_traceback())
    finally:
        os.close(w)
    assert proc.stderr == "", proc.stderr
    assert proc.returncode == cli.EXIT_BROKEN_PIPE == 141


def test_piping_into_head_prints_no_error():
    """``marschner-wgpu wgsl --list | head -1`` and a long module into ``head -1``."""
    for args in ("wgsl --list", "wgsl entry_hair_lines.wgsl"):
        proc = subprocess.run(
            ["bash", "-c", f'"$0" -m marschner_wgpu {args} | head -1; '
                           'exit "${PIPESTATUS[0]}"', sys.executable],
            capture_output=True, text=True, timeout=120, env=_env_without_traceback())
        assert proc.stderr == "", proc.stderr
        assert len(proc.stdout.splitlines()) == 1
        assert proc.returncode in (0, 141)  # 0 when everything fit in the pipe first


# --- info: a software adapter says so --------------------------------------------------------


@pytest.mark.parametrize(("fallback", "lavapipe", "line"), [
    (True, True, "fallback:   yes (software rasteriser: slow, but the golden images are made "
                 "on it)"),
    (True, False, "fallback:   yes (software rasteriser: slow)"),
    (False, False, "fallback:   no"),
])
def test_info_says_when_the_adapter_is_a_fallback(monkeypatch, capsys, fallback, lavapipe,
                                                  line):
    from marschner_wgpu import gpu

    info = {"name": "x", "adapter_type": "CPU", "backend_type": "Vulkan", "description": "d",
            "lavapipe": lavapipe, "fallback": fallback, "wgpu_version": "0", "features": [],
            "wgpu_native_version": "0", "limits": {"max-buffer-size": 1}}
    monkeypatch.setattr(gpu, "adapter_info", lambda: info)
    assert cli.main(["info"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert line in out and out.index(line) == out.index("backend:    Vulkan") + 3


def test_params_file_with_a_utf8_bom(tmp_path):
    f = tmp_path / "p.json"
    f.write_bytes(b"\xef\xbb\xbf" + MarschnerParams(eta=1.7).to_json().encode())
    assert cli.params_from_args(_ns(f)).eta == 1.7


def test_set_errors_in_render_say_they_came_from_set(tmp_path, capsys):
    assert cli.main(["render", "--dry-run", "--set", "render.widht=256",
                     "-o", str(tmp_path / "a.png")]) == 2
    err = capsys.readouterr().err
    assert "--set 'render.widht=256': render.widht: unknown key" in err, err


def test_marschner_warnings_print_as_one_line(monkeypatch, capsys):
    """A MarschnerWarning raised by a command reaches the user as one 'warning:' line."""
    import warnings

    from marschner_wgpu import cli
    from marschner_wgpu.errors import LargeModelWarning

    def run(args):
        warnings.warn("the model needs\n  about 30 GB", LargeModelWarning, stacklevel=1)
        return 0

    parser = cli.build_parser()
    monkeypatch.setattr(cli, "build_parser", lambda: parser)
    args_ns = parser.parse_args(["info"])
    monkeypatch.setattr(parser, "parse_args", lambda argv=None: args_ns)
    monkeypatch.setattr(args_ns, "_run", run)
    with warnings.catch_warnings():
        warnings.simplefilter("default")
        assert cli.main(["info"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["marschner-wgpu: warning: the model needs about 30 GB"]
