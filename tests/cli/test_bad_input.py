"""Bad input, end to end: every mistake a user can make gives ONE clear line.

The CLI prints ``marschner-wgpu: error: <message>`` on stderr and exits with status 2, without
a traceback; the API raises the documented type (a ``MarschnerError`` subclass, or
``ValueError`` for parameters: ``ParamsError`` is both). A failed run never clobbers an
existing output file. Most cases call ``cli.main`` in process (fast); a few run the CLI in a
subprocess, where the no-adapter simulation (``MARSCHNER_WGPU_NO_ADAPTER=1``) needs a fresh
process anyway.
"""

from __future__ import annotations

import errno
import os
import subprocess
import sys

import numpy as np
import pytest

from marschner_wgpu import MarschnerParams, cli
from marschner_wgpu.errors import (
    ArgumentError,
    DeviceError,
    HairFileError,
    LutFormatError,
    MarschnerError,
    ParamsError,
    SceneError,
)
from marschner_wgpu.hair import HairModel, encode_hair

KEEP = b"previous output: must survive a failed run\n"
SMALL = ["--set", "render.width=32", "--set", "render.height=32", "--set", "render.msaa=1",
         "--set", "render.lut_size=16", "--set", "hair.strands=20"]


def _one_line(code: int, err: str, *needles: str) -> str:
    assert code == 2, err
    assert "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("marschner-wgpu: error: "), lines[0]
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    return lines[0]


def run_main(capsys, *argv: str) -> tuple[int, str, str]:
    code = cli.main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def run_subprocess(*argv: str, **env: str) -> subprocess.CompletedProcess[str]:
    full_env = dict(os.environ)
    full_env.pop("MARSCHNER_WGPU_TRACEBACK", None)
    full_env.update(env)
    return subprocess.run([sys.executable, "-m", "marschner_wgpu", *argv], capture_output=True,
                          text=True, env=full_env, timeout=120)


@pytest.fixture
def files(tmp_path):
    """Broken input files and a pre-existing output, all in tmp_path."""
    f = {}
    f["bad_toml"] = tmp_path / "bad.toml"
    f["bad_toml"].write_text("[render]\nwidth = = 3\n")
    f["unknown_key"] = tmp_path / "unknown.toml"
    f["unknown_key"].write_text("[render]\nwidht = 64\n")
    f["unknown_table"] = tmp_path / "table.toml"
    f["unknown_table"].write_text("[camera]\nfov_deg = 30\n[lighting]\nx = 1\n")
    f["wrong_type"] = tmp_path / "type.toml"
    f["wrong_type"].write_text('[camera]\nfov_deg = "wide"\n')
    f["not_utf8"] = tmp_path / "latin1.toml"
    f["not_utf8"].write_bytes(b"# caf\xe9\n")
    pts = np.array([[0, 0, 0], [0, 1, 0], [0, 2, 0]], dtype=np.float32)
    data = bytearray(encode_hair(HairModel(points=pts, counts=[3])))
    data[128 + 12 + 4:128 + 12 + 8] = np.float32(np.nan).tobytes()  # y of point 1
    f["nan_hair"] = tmp_path / "nan.hair"
    f["nan_hair"].write_bytes(bytes(data))
    f["garbage_obj"] = tmp_path / "garbage.obj"
    f["garbage_obj"].write_text("this is not a mesh\n")
    f["params_bad_json"] = tmp_path / "bad.json"
    f["params_bad_json"].write_text("{eta: 1.6")
    f["params_unknown"] = tmp_path / "unknown.json"
    f["params_unknown"].write_text('{"etta": 1.6}')
    f["params_type"] = tmp_path / "type.json"
    f["params_type"].write_text('{"eta": "glass"}')
    f["params_list"] = tmp_path / "list.json"
    f["params_list"].write_text("[1.6]")
    f["out"] = tmp_path / "out.png"
    f["out"].write_bytes(KEEP)
    f["npz"] = tmp_path / "luts.npz"
    f["npz"].write_bytes(KEEP)
    f["hdr"] = tmp_path / "out.npy"
    f["hdr"].write_bytes(KEEP)
    f["dir"] = tmp_path
    return f


def _assert_outputs_untouched(files):
    for key in ("out", "npz", "hdr"):
        assert files[key].read_bytes() == KEEP, f"{files[key]} was clobbered by a failed run"
    stray = [p.name for p in files["dir"].iterdir() if p.name.startswith(".")]
    assert not stray, f"temporary files left behind: {stray}"


# --- the CLI: one line, exit 2, no traceback, output untouched --------------------------------

RENDER_CASES = {
    # parameters out of range, unknown, wrong type
    "eta_out_of_range": (["--set", "material.eta=0.5"], ["material.eta", "0.5", "(1, 3]"]),
    "beta_out_of_range": (["--set", "material.beta_r_deg=0.1"], ["material.beta_r_deg"]),
    "unknown_material_key": (["--set", "material.etaa=1.5"], ["material.etaa"]),
    "eta_wrong_type": (["--set", "material.eta=glass"], ["material.eta"]),
    "unknown_render_key": (["--set", "render.widht=64"], ["render.widht"]),
    "width_wrong_type": (["--set", "render.width=1.5"], ["render.width"]),
    "width_out_of_range": (["--set", "render.width=100000"], ["render.width"]),
    "msaa_bad_value": (["--set", "render.msaa=2"], ["render.msaa"]),
    "nan_vector": (["--set", "camera.eye=[nan, 0, 1]"], ["camera.eye"]),
    "set_without_equals": (["--set", "render.width"], ["--set expects key=value"]),
    # malformed or wrong scene files
    "malformed_toml": (["{bad_toml}"], ["invalid TOML", "bad.toml"]),
    "not_utf8_toml": (["{not_utf8}"], ["not UTF-8"]),
    "unknown_key_in_file": (["{unknown_key}"], ["render.widht", "unknown.toml"]),
    "unknown_table_in_file": (["{unknown_table}"], ["lighting"]),
    "wrong_type_in_file": (["{wrong_type}"], ["camera.fov_deg", "wide"]),
    # missing files
    "missing_scene": (["{dir}/nope.toml"], ["nope.toml", "not found"]),
    "missing_hair_file": (["--set", "hair.file={dir}/nope.hair"], ["hair.file", "nope.hair"]),
    "missing_head_mesh": (["--set", "head.mesh={dir}/nope.obj"], ["head.mesh", "nope.obj"]),
    "missing_output_folder": (["-o", "{dir}/no/such/folder/out.png"], ["does not exist"]),
    # bad content
    "nan_in_hair_file": (["--set", "hair.file={nan_hair}"], ["nan.hair", "NaN", "byte offset"]),
    "garbage_head_mesh": (["--set", "head.mesh={garbage_obj}"], ["garbage.obj"]),
}


def _fill(argv, files):
    return [a.format(**{k: str(v) for k, v in files.items()}) for a in argv]


@pytest.mark.parametrize("name", list(RENDER_CASES))
def test_render_cli_bad_input_is_one_line(device, capsys, files, name):
    argv, needles = RENDER_CASES[name]
    argv = _fill(argv, files)
    out = ["-o", str(files["out"])] if "-o" not in argv else []
    code, _, err = run_main(capsys, "render", *SMALL, *argv, *out, "--hdr", str(files["hdr"]))
    _one_line(code, err, *needles)
    _assert_outputs_untouched(files)


BAKE_CASES = {
    "eta_out_of_range": (["--set", "eta=0.5"], ["MarschnerParams.eta", "0.5"]),
    "sigma_negative": (["--set", "sigma_a=[0.1, -1, 0.2]"], ["sigma_a"]),
    "unknown_param": (["--set", "etaa=1.5"], ["etaa"]),
    "wrong_type": (["--set", "eta=[1, 2]"], ["MarschnerParams.eta"]),
    "trt_bad_choice": (["--set", "trt=glint"], ["trt", "glint"]),
    "params_missing": (["--params", "{dir}/nope.json"], ["--params", "nope.json"]),
    "params_is_a_folder": (["--params", "{dir}"], ["--params"]),
    "params_bad_json": (["--params", "{params_bad_json}"], ["not valid JSON"]),
    "params_unknown_key": (["--params", "{params_unknown}"], ["etta"]),
    "params_wrong_type": (["--params", "{params_type}"], ["MarschnerParams.eta", "glass"]),
    "params_not_an_object": (["--params", "{params_list}"], ["must be an object"]),
    "wrong_suffix": (["-o", "{dir}/luts.txt"], [".npz"]),
}


@pytest.mark.parametrize("backend", ["numpy", "gpu"])
@pytest.mark.parametrize("name", list(BAKE_CASES))
def test_bake_cli_bad_input_is_one_line(capsys, files, name, backend):
    argv, needles = BAKE_CASES[name]
    argv = _fill(argv, files)
    out = ["-o", str(files["npz"])] if "-o" not in argv else []
    code, _, err = run_main(capsys, "bake", "--backend", backend, "--m-size", "16",
                            "--n-size", "16", *argv, *out)
    _one_line(code, err, *needles)
    _assert_outputs_untouched(files)


def test_output_path_that_is_a_folder_is_one_line(device, capsys, files, tmp_path):
    folder = tmp_path / "folder.png"
    folder.mkdir()
    code, _, err = run_main(capsys, "render", *SMALL, "-o", str(folder))
    _one_line(code, err, "folder.png", "a folder is in the way")
    assert folder.is_dir() and not any(folder.iterdir())
    _assert_outputs_untouched(files)


# --- over the device's limits ---------------------------------------------------------------


def _patched_limits(monkeypatch, **changes):
    from marschner_wgpu import gpu

    real = gpu.limits()
    patched = {**real, **changes}
    monkeypatch.setattr(gpu, "limits", lambda: dict(patched))
    return real


def test_width_beyond_max_texture_dimension(device, monkeypatch, capsys, files):
    from marschner_wgpu.render import Renderer
    from marschner_wgpu.scene import default_scene_path, load_scene

    _patched_limits(monkeypatch, **{"max-texture-dimension-2d": 48})
    scene = load_scene(default_scene_path(), overrides=SMALL[1::2] + ["render.width=64"])
    with pytest.raises(DeviceError, match="max-texture-dimension-2d = 48"):
        Renderer().render(scene)
    code, _, err = run_main(capsys, "render", *SMALL, "--set", "render.width=64", "-o",
                            str(files["out"]))
    _one_line(code, err, "64×32", "max-texture-dimension-2d")
    _assert_outputs_untouched(files)


def test_hair_model_larger_than_the_renderer_allows(device, monkeypatch, capsys, files):
    from marschner_wgpu.render import Renderer
    from marschner_wgpu.scene import assets_dir, load_scene

    scene = load_scene(assets_dir() / "scenes" / "physics_strand.toml",
                       overrides=["render.width=32", "render.height=32"])
    x = np.linspace(0, 1, 400)
    model = HairModel(points=np.stack([x, x, x], 1), counts=[100] * 4)
    with pytest.raises(DeviceError, match="more than the renderer's limit"):
        Renderer(max_total_bytes=10_000).render_hair(model, scene)
    # a strand larger than one buffer of the device (limits patched down): CLI one line
    _patched_limits(monkeypatch, **{"max-buffer-size": 512})
    with pytest.raises(DeviceError, match="more than one buffer may hold"):
        Renderer().render_hair(model, scene)
    code, _, err = run_main(capsys, "render", *SMALL, "-o", str(files["out"]))
    _one_line(code, err, "more than one buffer may hold")
    _assert_outputs_untouched(files)


# --- failures after the work is done still leave the old output ---------------------------


def test_failure_while_writing_the_png_keeps_the_old_file(device, monkeypatch, capsys, files):
    from PIL import Image  # PNGs are written by Pillow directly (files._save_png)

    def broken_write(self, path, *args, **kwargs):
        with open(path, "wb") as fh:
            fh.write(b"half a png")
        raise OSError(errno.ENOSPC, "disk full (simulated)")

    monkeypatch.setattr(Image.Image, "save", broken_write)
    code, _, err = run_main(capsys, "render", *SMALL, "-o", str(files["out"]))
    _one_line(code, err, "disk full")
    _assert_outputs_untouched(files)


def test_failure_while_writing_the_npz_keeps_the_old_file(device, monkeypatch, capsys, files):
    """Both backends write through an atomic temporary file (numpy: lut.save_luts; gpu:
    cli's atomic_write around Luts.save), so np.savez failing half-way changes nothing."""
    def broken_savez(path, *args, **kwargs):
        with open(path, "wb") as fh:
            fh.write(b"half an npz")
        raise OSError(28, "No space left on device (simulated)", str(path))

    monkeypatch.setattr(np, "savez_compressed", broken_savez)
    monkeypatch.setattr(np, "savez", broken_savez)
    for backend in ("numpy", "gpu"):
        code, _, err = run_main(capsys, "bake", "--backend", backend, "--m-size", "16",
                                "--n-size", "16", "-o", str(files["npz"]))
        _one_line(code, err, "No space left on device")
        _assert_outputs_untouched(files)


# --- the API raises the documented types ----------------------------------------------------


def test_api_raises_documented_types(device, files):
    from marschner_wgpu import lut
    from marschner_wgpu.bake import bake_luts
    from marschner_wgpu.hair import read_hair
    from marschner_wgpu.scene import load_scene

    with pytest.raises(ParamsError):  # also a ValueError
        MarschnerParams(eta=0.5)
    with pytest.raises(ValueError, match="MarschnerParams.eta"):
        MarschnerParams(eta=float("nan"))
    with pytest.raises(ParamsError, match="no field 'etta'"):
        MarschnerParams.from_json('{"etta": 1.6}')
    for source in (files["bad_toml"], files["unknown_key"], files["wrong_type"],
                   files["dir"] / "nope.toml", {"render": {"widht": 3}},
                   {"material": {"eta": 0.5}}, {"hair": {"file": str(files["dir"] / "x.hair")}}):
        with pytest.raises(SceneError):
            load_scene(source)
    with pytest.raises(HairFileError, match="NaN"):
        read_hair(files["nan_hair"])
    with pytest.raises(HairFileError, match="cannot read"):
        read_hair(files["dir"] / "nope.hair")
    for kwargs in ({"m_size": 8}, {"format": "rgba8unorm"}, {"supersample": 0},
                   {"lobes": ("R", "XX")}, {"lobes": 3}, {"n_axis": "theta"}):
        with pytest.raises(ArgumentError):  # a MarschnerError and a ValueError
            bake_luts(MarschnerParams(), **kwargs)
    with pytest.raises(ArgumentError, match="params must be a MarschnerParams"):
        bake_luts({"eta": 1.55})
    with pytest.raises(ParamsError, match="no field 'etta'"):
        MarschnerParams().replace(etta=1.6)
    with pytest.raises(LutFormatError):
        lut.load_luts(files["npz"])  # not an npz
    with pytest.raises(LutFormatError):
        lut.load_luts(files["dir"] / "nope.npz")
    assert issubclass(ParamsError, MarschnerError) and issubclass(ParamsError, ValueError)


# --- subprocesses: a real process, and no GPU adapter ---------------------------------------


def test_render_subprocess_bad_parameter_is_one_line(files):
    proc = run_subprocess("render", "--set", "material.eta=0.5", "-o", str(files["out"]))
    _one_line(proc.returncode, proc.stderr, "material.eta")
    assert proc.stdout == ""
    _assert_outputs_untouched(files)


def test_no_adapter_cli_is_one_line_and_numpy_bake_still_works(files):
    env = {"MARSCHNER_WGPU_NO_ADAPTER": "1"}
    for argv in (["render", *SMALL, "-o", str(files["out"])],
                 ["bake", "--m-size", "16", "--n-size", "16", "-o", str(files["npz"])]):
        proc = run_subprocess(*argv, **env)
        _one_line(proc.returncode, proc.stderr, "no wgpu adapter", "MARSCHNER_WGPU_NO_ADAPTER")
    _assert_outputs_untouched(files)
    out = files["dir"] / "numpy.npz"
    proc = run_subprocess("bake", "--backend", "numpy", "--m-size", "16", "--n-size", "16",
                          "-o", str(out), **env)
    assert proc.returncode == 0, proc.stderr
    assert out.is_file()


def test_no_adapter_api_raises_device_error():
    code = (
        "from marschner_wgpu import MarschnerParams, gpu\n"
        "from marschner_wgpu.errors import DeviceError\n"
        "from marschner_wgpu.bake import bake_luts\n"
        "from marschner_wgpu.render import Renderer\n"
        "for f in (gpu.get_device, lambda: bake_luts(MarschnerParams(), 16, 16), Renderer):\n"
        "    try:\n"
        "        f()\n"
        "    except DeviceError as e:\n"
        "        print('DeviceError', str(e).splitlines()[0][:40])\n"
    )
    env = {**os.environ, "MARSCHNER_WGPU_NO_ADAPTER": "1"}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.count("DeviceError no wgpu adapter found") == 3, proc.stdout
