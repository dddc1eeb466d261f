"""``reference_render`` and ``marschner-wgpu reference``: the one-line refusal without Mitsuba,
and small renders with it."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from marschner_wgpu.errors import RenderError
from marschner_wgpu.extras import MissingDependencyError
from marschner_wgpu.pathtrace import reference_render
from marschner_wgpu.pathtrace import render as render_mod
from marschner_wgpu.scene import load_scene
from marschner_wgpu.testing import load_png

TINY = {"head": {"enabled": False}, "hair": {"strands": 40, "scalp": "sphere"},
        "render": {"width": 24, "height": 16, "background": [0.0, 0.0, 0.0]}}


@pytest.fixture
def no_mitsuba(monkeypatch):
    monkeypatch.setitem(sys.modules, "mitsuba", None)  # `import mitsuba` raises ImportError


def test_missing_mitsuba_is_one_line_before_any_work(no_mitsuba, cli_main, capsys, tmp_path):
    # the scene does not exist: the Mitsuba check must come first
    rc = cli_main(["reference", str(tmp_path / "nope.toml"), "-o", str(tmp_path / "r.png")])
    assert rc == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1, err
    assert "pip install 'marschner-wgpu[reference]'" in err[0] and "nope.toml" not in err[0]
    assert captured.out == "" and not (tmp_path / "r.png").exists()


def test_missing_mitsuba_in_the_api(no_mitsuba):
    with pytest.raises(MissingDependencyError, match=r"marschner-wgpu\[reference\]"):
        reference_render(load_scene(TINY))


def test_a_failing_worker_is_a_render_error(mitsuba, monkeypatch):
    def crashed(cmd, **kw):
        return subprocess.CompletedProcess(cmd, -11, "", "line 1\nSegmentation fault\n")

    monkeypatch.setattr(render_mod.subprocess, "run", crashed)
    with pytest.raises(RenderError, match="exit -11.*Segmentation fault"):
        reference_render(load_scene(TINY), spp=1)


def test_arguments_are_checked(mitsuba):
    scene = load_scene(TINY)
    with pytest.raises(ValueError, match="spp"):
        reference_render(scene, spp=0)
    with pytest.raises(ValueError, match="single scattering only"):
        reference_render(scene, bounces=3, shadows=False)


def test_reference_command_writes_png_and_hdr(mitsuba, cli_main, capsys, tmp_path):
    out, hdr = tmp_path / "r.png", tmp_path / "r.npy"
    args = ["reference", "-o", str(out), "--hdr", str(hdr), "--spp", "4", "--bounces", "2",
            "--set", "head.enabled=false",
            # a whole hair table: the default scene's hair is a hair.style (head scalp only)
            "--set", "hair={generator='straight', strands=40, scalp='sphere'}", "--width", "24", "--height", "16",
            "--keep-scene", str(tmp_path / "scene")]
    assert cli_main(args) == 0
    text = capsys.readouterr()
    assert "wrote" in text.out and "24×16, 4 spp, single scattering" in text.out
    assert "note: not in the reference" in text.err  # the caustic TRT, at least
    image, film = load_png(out), np.load(hdr)
    assert image.shape == (16, 24, 4) and film.shape == (16, 24, 4)
    assert film.dtype == np.float32 and np.all(np.isfinite(film))
    assert 0.0 <= film[..., 3].min() and film[..., 3].max() <= 1.0
    assert (tmp_path / "scene" / "scene.xml").is_file()
    assert (tmp_path / "scene" / "hair.txt").is_file()
    # exposure changes the PNG only: the HDR is before exposure
    assert cli_main([*args[:-2], "--hdr", str(tmp_path / "e.npy"), "-o",
                     str(tmp_path / "e.png"), "--set", "render.exposure=2"]) == 0
    np.testing.assert_array_equal(np.load(tmp_path / "e.npy"), film)
    assert load_png(tmp_path / "e.png")[..., :3].sum() > image[..., :3].sum()


def test_default_scene_renders_with_head_and_full_multiple_scattering(mitsuba):
    scene = load_scene({"hair": {"strands": 200}, "render": {"width": 32, "height": 32}})
    result = reference_render(scene, spp=2)
    assert result.max_depth == 32 and result.integrator == "path"
    assert result.image.shape == (32, 32, 4) and result.image.dtype == np.uint8
    # the head is lit (the middle of the frame is the face), the corner is the background
    assert result.hdr[16, 16, :3].sum() > 0.1
    np.testing.assert_allclose(result.hdr[0, 0, :3], scene.render.background, rtol=1e-6)
