"""Tests of marschner_wgpu.scene.overrides: ``section.key=value`` strings and dicts, their
errors, and how the hair source follows the last override."""

from __future__ import annotations

import numpy as np
import pytest
from support.scene_files import NO_FILES, error_of, write

from marschner_wgpu.scene import HairSpec, load_scene


@pytest.fixture(autouse=True)
def _raise_on_fp_errors():
    with np.errstate(all="raise"):
        yield


# ----------------------------------------------------------------------------------------
# Overrides
def test_overrides_parse_toml_values_with_string_fallback(tmp_path, monkeypatch):
    (tmp_path / "x.hair").write_bytes(b"x")
    path = write(tmp_path, "[head]\nenabled = false\n[hair]\nscalp = 'sphere'\nstrands = 500\n",
                 name="scenes/s.toml")
    monkeypatch.chdir(tmp_path)
    s = load_scene(path, overrides=[
        "render.width=256", "render.shading=analytic", "render.exposure = -1.5",
        "effects.lobes=['R', 'TT']", "camera.eye=[0, 1, 3]", "lights[0].intensity=2",
        'render.lut_format="rgba32float"', "material.sigma_a=0.5"])
    assert s.render.width == 256 and s.render.shading == "analytic"
    assert s.render.exposure == -1.5 and s.render.lut_format == "rgba32float"
    assert s.effects.lobes == ("R", "TT") and s.effects.lobe_mask == 0b011
    assert s.camera.eye == (0.0, 1.0, 3.0) and s.lights[0].intensity == 2.0
    assert s.material.params.sigma_a == 0.5 and s.hair.strands == 500
    # hair.file=x.hair is a bare string; override paths resolve against the working directory
    s2 = s.with_overrides(["hair.file=x.hair"])
    assert s2.hair.file == tmp_path / "x.hair" and s2.source == path
    assert s2.hair.generator is None  # the file replaced the generator keys
    assert s.with_overrides(["hair={file='x.hair'}"]).hair == s2.hair
    # and a generator key switches back from the file to the generator, whose keys the file
    # dropped: strands is the generator's built-in default again, not the 500 (the default
    # scene's 120 000 is hair.style's default: test_scene.py)
    s3 = s2.with_overrides(["hair.generator=curly", "hair.scalp=sphere"])
    assert s3.hair.file is None and s3.hair.generator == "curly"
    assert s3.hair.strands == HairSpec.DEFAULTS["strands"] != 500


def test_override_errors(tmp_path):
    base = {**NO_FILES}
    assert error_of(base, overrides=["post.bloom=1"]).startswith(
        "<dict>: override 'post.bloom=1': post: unknown table; expected one of camera")
    # a value an override set that fails validation names the override too
    assert error_of(base, overrides=["render.bogus=1"]).startswith(
        "<dict>: override 'render.bogus=1': render.bogus: unknown key")
    assert error_of(base, overrides=["render.width"]) == (
        "<dict>: override 'render.width': expected section.key=value")
    assert error_of(base, overrides=["lights[3].intensity=1"]).startswith(
        "<dict>: override 'lights[3].intensity=1': expected a light index below 2")
    assert error_of(base, overrides=["lights.intensity=1"]).startswith(
        "<dict>: override 'lights.intensity=1': expected lights[N].key=value")
    # the string fallback still gets type-checked
    assert error_of(base, overrides=["render.width=abc"]) == (
        "<dict>: override 'render.width=abc': render.width: expected an integer in [16, 4096], "
        "found 'abc' (string)")
    path = write(tmp_path, "[head]\nenabled = false\n[hair]\nscalp = 'sphere'\n")
    assert error_of(path, overrides=["render.msaa=2"]).startswith(
        f"{path}: override 'render.msaa=2': render.msaa: ")


def test_dict_overrides():
    s = load_scene(NO_FILES, overrides={"render.width": 300, "camera": {"fov_deg": 50},
                                        "lights[0].color": [1, 0, 0]})
    assert s.render.width == 300 and s.camera.fov_deg == 50.0
    assert s.lights[0].color == (1.0, 0.0, 0.0)
    s2 = load_scene(s, overrides={"render.height": 200})
    assert (s2.render.width, s2.render.height) == (300, 200)
    assert load_scene(s) is s


def test_errors_say_they_came_from_set(tmp_path):
    """``--set render.widht=256``: the message says the key came from ``--set`` (the CLI's
    name for overrides), not from the file; a mistake in the file itself does not."""
    path = write(tmp_path, "[head]\nenabled = false\n[hair]\nscalp = 'sphere'\n")
    err = error_of(path, overrides=["render.widht=256"], overrides_label="--set")
    assert err.startswith(f"{path}: --set 'render.widht=256': render.widht: unknown key"), err
    err = error_of(path, overrides=["lights[0].intensity=-1"], overrides_label="--set")
    assert err.startswith(f"{path}: --set 'lights[0].intensity=-1': lights[0].intensity"), err
    err = error_of(path, overrides=["camera={fov_deg='wide'}"], overrides_label="--set")
    assert err.startswith(f"{path}: --set \"camera={{fov_deg='wide'}}\": camera.fov_deg"), err
    err = error_of(path, overrides=["post.x=1"], overrides_label="--set")
    assert err.startswith(f"{path}: --set 'post.x=1': post: unknown table"), err
    bad_file = write(tmp_path, "[render]\nwidht = 64\n", name="bad.toml")
    err = error_of(bad_file, overrides=["render.width=64"], overrides_label="--set")
    assert err.startswith(f"{bad_file}: render.widht: unknown key"), err  # the file's own
    # a Scene given with overrides is blamed the same way
    scene = load_scene(path)
    err = error_of(scene, overrides=["render.msaa=3"], overrides_label="--set")
    assert err.startswith(f"{path}: --set 'render.msaa=3': render.msaa"), err


def test_scene_file_with_utf8_bom_parses(tmp_path):
    """Windows editors start UTF-8 files with a byte-order mark: skipped, with or without
    overrides; a BOM anywhere else is still invalid TOML."""
    text = "[head]\nenabled = false\n[hair]\nscalp = 'sphere'\n[render]\nwidth = 64\n"
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + text.encode("utf-8"))
    assert load_scene(path).render.width == 64
    assert load_scene(path, overrides=["render.height=32"]).render.height == 32
    (tmp_path / "mid.toml").write_bytes(text.encode() + b"\xef\xbb\xbf")
    assert "invalid TOML" in error_of(tmp_path / "mid.toml")
