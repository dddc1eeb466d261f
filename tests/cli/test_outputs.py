"""Outputs are checked before any work (issue 14): ``files.check_output`` and the CLI.

Every command finds a bad output path (a missing folder, a file where a folder should be, a
read-only folder, a folder in the file's place, an unknown suffix, a writer that is not
installed, ``-`` where standard output makes no sense) in one line before it asks for the GPU
or makes any hair; errors name the user's path, never the hidden temporary file. Most cases
need no GPU: ``gpu.get_device`` is replaced by a tripwire that fails the test if reached.
"""

from __future__ import annotations

import errno
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from marschner_wgpu import cli, files
from marschner_wgpu.errors import ArgumentError, MarschnerError, UsageError
from marschner_wgpu.extras import MissingDependencyError

SMALL = ["--set", "render.width=32", "--set", "render.height=32", "--set", "render.msaa=1",
         "--set", "render.lut_size=16", "--set", "hair.strands=20"]


def _one_line(code: int, err: str, *needles: str) -> str:
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("marschner-wgpu: error: "), err
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    assert ".tmp" not in lines[0], lines[0]  # never the hidden temporary file
    return lines[0]


@pytest.fixture
def no_gpu(monkeypatch):
    """Fail the test if anything asks for the GPU or makes hair."""
    from marschner_wgpu import gpu, render, scene

    def tripwire(*args, **kwargs):
        raise AssertionError("GPU or hair work started before the outputs were checked")

    monkeypatch.setattr(gpu, "get_device", tripwire)
    monkeypatch.setattr(render, "Renderer", tripwire)
    monkeypatch.setattr(scene, "scene_hair_model", tripwire)


@pytest.fixture
def places(tmp_path):
    """Bad places to write to."""
    (tmp_path / "file.txt").write_text("a regular file")
    (tmp_path / "folder.png").mkdir()
    (tmp_path / "ro").mkdir()
    return tmp_path


def _no_module(monkeypatch, name):
    monkeypatch.setitem(sys.modules, name, None)  # `import name` now raises ImportError


# --- files.check_output -------------------------------------------------------------------


@pytest.mark.parametrize(("path", "kind", "fmt"), [
    ("a.png", "image", "png"), ("a.JPG", "image", "jpeg"), ("a.jpeg", "image", "jpeg"),
    ("a.gif", "image", "gif"), ("a.tiff", "image", "tiff"), ("a.gif", "animation", "gif"),
    ("a.npy", "hdr", "npy"), ("a.npz", "npz", "npz"), ("a.json", "text", "text"),
    ("plan", "text", "text"),
])
def test_check_output_resolves_the_format(tmp_path, path, kind, fmt):
    out = files.check_output(tmp_path / path, kind)
    assert (out.format, out.kind, out.path, out.is_stdout) == (fmt, kind, tmp_path / path,
                                                                False)
    assert not (tmp_path / path).exists()  # a check writes nothing


def test_check_output_refuses_bad_places_naming_the_users_path(places, monkeypatch):
    cases = [
        (places / "file.txt" / "out.png", NotADirectoryError, "is a file, not a folder"),
        (places / "no" / "such" / "out.png", FileNotFoundError, "does not exist"),
        (places / "folder.png", IsADirectoryError, "a folder is in the way"),
        (places / "fifo.png", OSError, "not a regular file"),
    ]
    os.mkfifo(places / "fifo.png")
    for path, error, needle in cases:
        with pytest.raises(error) as ei:
            files.check_output(path, "image")
        assert needle in str(ei.value) and str(path) in str(ei.value), ei.value
    # read-only folder: tests run as root, where os.access says yes; ask it to say no
    real_access = os.access
    monkeypatch.setattr(os, "access", lambda p, mode, **kw: False if Path(p) == places / "ro"
                        else real_access(p, mode, **kw))
    with pytest.raises(PermissionError, match="is not writable") as ei:
        files.check_output(places / "ro" / "out.png", "image", what="-o")
    assert str(places / "ro") in str(ei.value) and "-o folder" in str(ei.value)


@pytest.mark.parametrize(("path", "kind", "needle"), [
    ("a.xyz", "image", "must name a .png / .jpg"),
    ("a", "image", "(no suffix)"),
    ("a.png", "animation", "must name a .gif / .mp4 file"),
    ("a.tiff", "hdr", "must name a .npy / .exr file"),
    ("a.hdr", "hdr", "'.hdr'"),
    ("a.txt", "npz", "must name a .npz file"),
])
def test_check_output_refuses_unknown_formats(tmp_path, path, kind, needle):
    with pytest.raises(ArgumentError, match="must name") as ei:
        files.check_output(tmp_path / path, kind)
    assert needle in str(ei.value) and str(tmp_path / path) in str(ei.value)


def test_check_output_names_the_extra_of_a_missing_writer(tmp_path, monkeypatch):
    _no_module(monkeypatch, "OpenEXR")
    _no_module(monkeypatch, "imageio_ffmpeg")
    with pytest.raises(MissingDependencyError, match=r"marschner-wgpu\[exr\]"):
        files.check_output(tmp_path / "h.exr", "hdr")
    with pytest.raises(MissingDependencyError, match=r"marschner-wgpu\[video\]"):
        files.check_output(tmp_path / "t.mp4", "animation")
    assert list(tmp_path.iterdir()) == []


def test_standard_output_only_where_it_makes_sense(monkeypatch):
    assert files.check_output("-", "image", stdout=True).format == "png"
    assert files.check_output("-", "text", stdout=True).is_stdout
    for kind in ("animation", "hdr", "npz"):
        with pytest.raises(UsageError, match="cannot go to standard output"):
            files.check_output("-", kind, what="-o", stdout=True)
    assert files.check_output("-", "text").path == Path("-")  # without stdout=True: a name
    monkeypatch.setattr(sys.stdout, "isatty", lambda: True, raising=False)
    with pytest.raises(UsageError, match="refusing to write PNG bytes to a terminal"):
        files.check_output("-", "image", stdout=True)


def test_jpeg_drops_alpha_and_png_keeps_it(tmp_path):
    import imageio.v3 as iio

    img = np.zeros((8, 8, 4), np.uint8)
    img[..., 0], img[..., 3] = 200, 255
    for name, channels in (("a.png", 4), ("a.jpg", 3), ("a.bmp", 3), ("a.tif", 4)):
        path = files.check_output(tmp_path / name, "image").write(img)
        back = iio.imread(path, plugin="pillow")
        assert back.shape == (8, 8, channels), name
        assert abs(int(back[0, 0, 0]) - 200) <= 2, name  # JPEG is lossy


# --- errors name the destination, not the temporary file ------------------------------------


def test_atomic_write_errors_name_the_destination(tmp_path):
    dest = tmp_path / "x.png"
    with pytest.raises(OSError) as ei:
        with files.atomic_write(dest) as tmp:
            raise OSError(errno.ENOSPC, "No space left on device", str(tmp))
    assert ei.value.filename == str(dest)
    with pytest.raises(ValueError) as ei:
        with files.atomic_write(dest) as tmp:
            raise ValueError(f"Could not find a backend to open `{tmp}` with iomode `w`")
    assert str(dest) in str(ei.value) and ".tmp" not in str(ei.value)
    with pytest.raises(OSError) as ei:  # imageio's OSError without errno: its args
        with files.atomic_write(dest) as tmp:
            raise OSError(f"cannot write {tmp.name}")
    assert str(ei.value) == "cannot write x.png"
    assert list(tmp_path.iterdir()) == []


def test_cli_write_failure_names_the_users_path(monkeypatch, capsys, tmp_path):
    import imageio.v3 as iio

    def full_disk(path, *args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(iio, "imwrite", full_disk)
    out = tmp_path / "luts.npz"
    code = cli.main(["bake", "--backend", "numpy", "--m-size", "16", "--n-size", "16",
                     "-o", str(out)])
    line = _one_line(code, capsys.readouterr().err, "No space left on device")
    assert f"{tmp_path}/luts_M_R.png" in line  # the preview's name, not .luts_M_R.….tmp.png


# --- the CLI: every command checks before the work ------------------------------------------


RENDER_CASES = {
    "under_a_file": (["-o", "{d}/file.txt/out.png"], ["is a file, not a folder", "file.txt"]),
    "missing_folder": (["-o", "{d}/no/such/out.png"], ["does not exist", "no/such"]),
    "folder_in_the_way": (["-o", "{d}/folder.png"], ["a folder is in the way", "folder.png"]),
    "unknown_image_format": (["-o", "{d}/out.xyz"], ["must name a .png", "out.xyz"]),
    "hdr_unknown_format": (["--hdr", "{d}/h.hdr"], ["--hdr must name a .npy / .exr", "h.hdr"]),
    "hdr_under_a_file": (["--hdr", "{d}/file.txt/h.npy"], ["is a file, not a folder"]),
    "hdr_to_stdout": (["--hdr", "-"], ["--hdr -", "cannot go to standard output"]),
    "plan_missing_folder": (["--plan-json", "{d}/no/p.json"], ["--plan-json folder"]),
    "turntable_png": (["--turntable", "3", "-o", "{d}/t.png"], ["--turntable writes a .gif"]),
    "turntable_stdout": (["--turntable", "3", "-o", "-"], ["cannot go to standard output"]),
    "turntable_hdr": (["--turntable", "3", "-o", "{d}/t.gif", "--hdr", "{d}/h.npy"],
                      ["--hdr is not available with --turntable"]),
    "two_stdouts": (["-o", "-", "--plan-json", "-"], ["both name standard output"]),
}


@pytest.mark.parametrize("name", list(RENDER_CASES))
def test_render_checks_outputs_before_gpu_work(no_gpu, places, capsys, name):
    argv, needles = RENDER_CASES[name]
    argv = [a.replace("{d}", str(places)) for a in argv]
    if "-o" not in argv:
        argv += ["-o", str(places / "out.png")]
    code = cli.main(["render", *SMALL, *argv])
    _one_line(code, capsys.readouterr().err, *needles)
    assert sorted(p.name for p in places.iterdir()) == ["file.txt", "folder.png", "ro"]


def test_render_refuses_a_read_only_folder_before_gpu_work(no_gpu, places, monkeypatch,
                                                           capsys):
    real_access = os.access
    monkeypatch.setattr(os, "access", lambda p, mode, **kw: False if Path(p) == places / "ro"
                        else real_access(p, mode, **kw))
    code = cli.main(["render", *SMALL, "-o", str(places / "ro" / "out.png")])
    _one_line(code, capsys.readouterr().err, "is not writable", str(places / "ro"))


def test_missing_writers_are_refused_before_gpu_work(no_gpu, tmp_path, monkeypatch, capsys):
    _no_module(monkeypatch, "OpenEXR")
    _no_module(monkeypatch, "imageio_ffmpeg")
    code = cli.main(["render", *SMALL, "-o", str(tmp_path / "a.png"), "--hdr",
                     str(tmp_path / "h.exr")])
    _one_line(code, capsys.readouterr().err, "h.exr", "OpenEXR", "marschner-wgpu[exr]")
    code = cli.main(["render", *SMALL, "--turntable", "4", "-o", str(tmp_path / "t.mp4")])
    _one_line(code, capsys.readouterr().err, "t.mp4", "imageio-ffmpeg", "marschner-wgpu[video]")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(("argv", "needles"), [
    (["-o", "-"], ["-o -", "cannot go to standard output"]),
    (["-o", "{d}/file.txt/luts.npz"], ["is a file, not a folder"]),
    (["-o", "{d}/no/luts.npz"], ["does not exist"]),
    (["-o", "{d}/folder.png"], ["must name a .npz"]),
])
@pytest.mark.parametrize("backend", ["gpu", "numpy"])
def test_bake_checks_outputs_before_the_bake(no_gpu, places, monkeypatch, capsys, argv,
                                             needles, backend):
    from marschner_wgpu import lut

    monkeypatch.setattr(lut, "bake_numpy", lambda *a, **k: pytest.fail("baked first"))
    argv = [a.replace("{d}", str(places)) for a in argv]
    code = cli.main(["bake", "--backend", backend, "--m-size", "16", "--n-size", "16", *argv])
    _one_line(code, capsys.readouterr().err, *needles)


def test_wgsl_output_checked_and_dash_is_stdout(places, capsys):
    from marschner_wgpu import wgsl

    code = cli.main(["wgsl", "mw_angles", "-o", str(places / "file.txt" / "a.wgsl")])
    _one_line(code, capsys.readouterr().err, "is a file, not a folder")
    assert cli.main(["wgsl", "mw_angles", "-o", "-"]) == 0
    assert capsys.readouterr().out == wgsl.source("mw_angles.wgsl")


@pytest.mark.parametrize("fps", ["0", "-1", "nan", "inf", "fast"])
def test_fps_must_be_finite_and_positive(capsys, fps):
    with pytest.raises(SystemExit) as ei:
        cli.main(["render", "--turntable", "2", "--fps", fps, "-o", "t.gif"])
    assert ei.value.code == 2
    err = capsys.readouterr().err
    assert "--fps" in err and ("finite number > 0" in err or "positive number" in err), err


def test_plan_json_to_stdout_with_messages_on_stderr(tmp_path, capsys):
    assert cli.main(["render", "--dry-run", "--explain", "--plan-json", "-",
                     "-o", str(tmp_path / "o.png")]) == 0
    captured = capsys.readouterr()
    doc = json.loads(captured.out)  # only the plan on stdout
    assert "passes" in doc and "lobes" in doc
    assert "Effect plan:" in captured.err and "dry run: nothing rendered" in captured.err


@pytest.mark.gpu
def test_render_png_to_stdout(device, tmp_path):
    import imageio.v3 as iio

    env = {k: v for k, v in os.environ.items() if k != "MARSCHNER_WGPU_TRACEBACK"}
    proc = subprocess.run([sys.executable, "-m", "marschner_wgpu", "render", *SMALL, "-o", "-",
                           "--hdr", str(tmp_path / "h.npy")], capture_output=True, env=env,
                          timeout=120, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith(b"\x89PNG\r\n\x1a\n")
    assert iio.imread(proc.stdout, extension=".png").shape == (32, 32, 4)
    assert b"wrote " + str(tmp_path / "h.npy").encode() in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["h.npy"]


# --- the GPU is asked for before the hair ---------------------------------------------------


def test_render_gets_the_device_before_the_hair(monkeypatch, tmp_path, capsys):
    """No usable adapter: one line before the Renderer is made or any hair is generated."""
    from marschner_wgpu import gpu, render, scene
    from marschner_wgpu.errors import DeviceError

    calls = []

    def no_device(*args, **kwargs):
        calls.append("device")
        raise DeviceError("no wgpu adapter found (simulated)")

    monkeypatch.setattr(gpu, "get_device", no_device)
    monkeypatch.setattr(render, "Renderer", lambda *a, **k: calls.append("renderer"))
    monkeypatch.setattr(scene, "scene_hair_model", lambda *a, **k: calls.append("hair"))
    code = cli.main(["render", *SMALL, "-o", str(tmp_path / "o.png")])
    _one_line(code, capsys.readouterr().err, "no wgpu adapter found")
    assert calls == ["device"]


def test_every_check_error_is_a_marschner_error_or_os_error(tmp_path):
    """What check_output raises is what cli.main turns into one line."""
    for path, kind in ((tmp_path / "a.xyz", "image"), ("-", "npz"),
                       (tmp_path / "no" / "a.png", "image")):
        with pytest.raises((MarschnerError, OSError)):
            files.check_output(path, kind, stdout=True)
