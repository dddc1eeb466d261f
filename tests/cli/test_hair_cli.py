"""``marschner-wgpu hair convert|info``, a USD stage in ``render --explain``, ``render --luts``,
and a plain ``bake -o`` whose file renders the default scene (issue 25)."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from marschner_wgpu import cli
from marschner_wgpu.hair import read_hair
from marschner_wgpu.hair.head import asset_path

try:
    import pxr  # noqa: F401
except ImportError:  # the [usd] extra is in the test extra, so CI has it
    pxr = None

needs_usd = pytest.mark.skipif(pxr is None, reason="usd-core (the [usd] extra) not installed")
SMALL = ["--set", "render.width=48", "--set", "render.height=48", "--set", "render.msaa=1",
         "--set", "hair.strands=60"]


def _run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ)
    env.pop("MARSCHNER_WGPU_TRACEBACK", None)
    return subprocess.run([sys.executable, "-m", "marschner_wgpu", *args], capture_output=True,
                          text=True, env=env, timeout=300)


def _one_line_error(capsys, argv) -> str:
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("marschner-wgpu: error: "), err
    return err[0]


# --- hair convert / info ----------------------------------------------------------------------


@needs_usd
def test_convert_hair_to_usd_and_back_gives_the_same_bytes(tmp_path, capsys):
    src = asset_path("hair/wavy_2k.hair")
    usd, back = tmp_path / "groom.usdc", tmp_path / "back.hair"
    assert cli.main(["hair", "convert", str(src), str(usd)]) == 0
    assert cli.main(["hair", "convert", str(usd), str(back)]) == 0
    assert back.read_bytes() == src.read_bytes()
    out = capsys.readouterr().out
    assert f"wrote {usd} (2000 strands," in out


@needs_usd
def test_convert_with_prim_and_info(tmp_path, capsys):
    two = read_hair(asset_path("hair/curly_1k.hair")).subset([0, 1, 2])
    two.save(tmp_path / "a.usda")
    proc = _run_cli("hair", "info", str(tmp_path / "a.usda"))  # a fresh process: no pxr yet
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert "strands:    3" in out and "prims:      /hair" in out
    assert "metersPerUnit 0.01, upAxis Y (reported, not applied)" in out
    assert cli.main(["hair", "convert", str(tmp_path / "a.usda"), str(tmp_path / "b.hair"),
                     "--prim", "/hair"]) == 0
    assert read_hair(tmp_path / "b.hair").n_strands == 3
    msg = _one_line_error(capsys, ["hair", "convert", str(tmp_path / "a.usda"),
                                   str(tmp_path / "c.hair"), "--prim", "/nothing"])
    assert "no prim at /nothing" in msg


def test_convert_checks_the_output_before_reading(tmp_path, capsys):
    missing_input = str(tmp_path / "nothing.hair")  # never read: the output is wrong first
    assert "expected a .hair, .usda, .usdc, .usd file" in _one_line_error(
        capsys, ["hair", "convert", missing_input, str(tmp_path / "x.obj")])
    assert "does not exist" in _one_line_error(
        capsys, ["hair", "convert", missing_input, str(tmp_path / "no" / "x.hair")])
    assert "cannot be standard output" in _one_line_error(
        capsys, ["hair", "convert", missing_input, "-"])
    src = str(asset_path("hair/curly_1k.hair"))
    assert "--prim and --time apply to a USD input only" in _one_line_error(
        capsys, ["hair", "convert", src, str(tmp_path / "x.hair"), "--time", "1"])


def test_convert_without_usd_core_is_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "pxr", None)
    msg = _one_line_error(capsys, ["hair", "convert", str(asset_path("hair/curly_1k.hair")),
                                   str(tmp_path / "x.usda")])
    assert "usd-core" in msg and "pip install 'marschner-wgpu[usd]'" in msg
    assert not (tmp_path / "x.usda").exists()


# --- render with a USD stage ------------------------------------------------------------------


@needs_usd
def test_render_explain_reports_the_stage_units(tmp_path, capsys):
    read_hair(asset_path("hair/curly_1k.hair")).subset(np.arange(20)).save(tmp_path / "g.usda")
    argv = ["render", "--dry-run", "--explain", "--set", f"hair.file={tmp_path / 'g.usda'}",
            "--set", "head.enabled=false"]
    assert cli.main(argv) == 0
    out = capsys.readouterr().out
    assert f"hair: USD stage {tmp_path / 'g.usda'}: 1 BasisCurves prim(s) (/hair)" in out
    assert "metersPerUnit 0.01, upAxis Y (reported, not applied" in out


def test_render_of_a_usd_scene_without_usd_core_is_one_line(tmp_path, capsys, monkeypatch):
    (tmp_path / "g.usda").write_text("#usda 1.0\n")
    monkeypatch.setitem(sys.modules, "pxr", None)
    msg = _one_line_error(capsys, ["render", "--dry-run", "--set",
                                   f"hair.file={tmp_path / 'g.usda'}"])
    assert "hair.file" in msg and "pip install 'marschner-wgpu[usd]'" in msg


# --- bake defaults and render --luts ----------------------------------------------------------


@pytest.mark.gpu
def test_a_plain_bake_renders_the_default_scene(tmp_path, device, capsys):
    """``bake -o luts.npz`` with no other option writes the dual table the default scene
    reads (dual scattering, the environment light), so ``Renderer(luts=...)`` draws it."""
    from marschner_wgpu.lut import load_luts
    from marschner_wgpu.render import Renderer

    out = tmp_path / "luts.npz"
    assert cli.main(["bake", "-o", str(out)]) == 0
    assert "dual" in load_luts(out)
    result = Renderer(luts=str(out)).render(
        "bundled:scenes/default.toml",
        overrides=["render.width=48", "render.height=48", "render.msaa=1", "hair.strands=60"])
    assert "bake_dual" in result.plan.passes  # the scene does read the table
    assert np.isfinite(result.hdr).all() and result.image[..., :3].any()


@pytest.mark.gpu
def test_render_luts_renders_with_the_given_luts_and_warns_once(tmp_path, device):
    """``render --luts`` equals ``Renderer(luts=FILE)``; LUTs of another material change the
    image and warn once, even over the frames of a turntable."""
    from marschner_wgpu.render import Renderer
    from marschner_wgpu.scene import default_scene_path

    same, other = tmp_path / "same.npz", tmp_path / "other.npz"
    for path, extra in ((same, []), (other, ["--set", "eta=1.8"])):
        proc = _run_cli("bake", "--m-size", "32", "--n-size", "32", *extra, "-o", str(path))
        assert proc.returncode == 0, proc.stderr
    proc = _run_cli("render", *SMALL, "--luts", str(same), "-o", str(tmp_path / "a.png"),
                    "--hdr", str(tmp_path / "a.npy"), "-q")
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    want = Renderer(luts=str(same)).render(default_scene_path(), overrides=[
        s for s in SMALL if s != "--set"])
    np.testing.assert_array_equal(np.load(tmp_path / "a.npy"), want.hdr)

    proc = _run_cli("render", *SMALL, "--luts", str(other), "--turntable", "2",
                    "-o", str(tmp_path / "t.gif"), "-q")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("marschner-wgpu: warning: the LUTs given"), \
        proc.stderr
    assert "eta 1.8 (LUTs) vs 1.55 (scene)" in lines[0]


def test_render_luts_checks_the_file_first(tmp_path, capsys):
    msg = _one_line_error(capsys, ["render", "--luts", str(tmp_path / "none.npz"),
                                   "-o", str(tmp_path / "x.png")])
    assert "none.npz: no such file" in msg
    assert not (tmp_path / "x.png").exists()
