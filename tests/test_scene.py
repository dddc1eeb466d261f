"""Tests of marschner_wgpu.scene: defaults, validation messages, paths, overrides, camera math.

Most tests point ``assets_dir()`` at a temporary copy of the bundled scenes with a placeholder
head mesh (``fake_assets``), so they test this module and not the presence of the assets. The
``test_bundled_scene_loads`` cases use the real ``assets/`` folder: they need
``assets/head/head.obj`` (made by the hair/head work) to exist.
"""

from __future__ import annotations

import dataclasses
import math
import shutil
import tomllib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from marschner_wgpu import scene as S
from marschner_wgpu.errors import SceneError
from marschner_wgpu.model.params import MarschnerParams
from marschner_wgpu.scene import (
    Camera,
    Effects,
    HairSpec,
    Light,
    RenderSettings,
    Scene,
    assets_dir,
    default_scene_path,
    load_scene,
)

REPO_ASSETS = Path(__file__).resolve().parents[1] / "marschner_wgpu" / "assets"
BUNDLED_SCENES = sorted(p.name for p in (REPO_ASSETS / "scenes").glob("*.toml"))
# A scene that needs no files at all.
NO_FILES = {"head": {"enabled": False}, "hair": {"scalp": "sphere"}}


@pytest.fixture(autouse=True)
def _raise_on_fp_errors():
    with np.errstate(all="raise"):
        yield


@pytest.fixture
def fake_assets(tmp_path, monkeypatch):
    """An assets folder with the bundled scenes, a placeholder head and a hair file."""
    root = tmp_path / "fake_assets"
    shutil.copytree(REPO_ASSETS / "scenes", root / "scenes")
    (root / "head").mkdir()
    (root / "head" / "head.obj").write_text("v 0 0 0\n")
    (root / "hair").mkdir()
    (root / "hair" / "wavy_2k.hair").write_bytes(b"HAIR")
    monkeypatch.setattr(S, "assets_dir", lambda: root)
    return root


def write(tmp_path: Path, text: str, name: str = "scene.toml") -> Path:
    path = tmp_path / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def error_of(source, **kw) -> str:
    with pytest.raises(SceneError) as info:
        load_scene(source, **kw)
    return str(info.value)


# ----------------------------------------------------------------------------------------
# Defaults
def test_empty_scene_defaults(fake_assets):
    s = load_scene({})
    assert s.source is None
    assert s.camera == Camera(eye=(0.0, 0.3, 4.5), target=(0.0, 0.2, 0.0), up=(0.0, 1.0, 0.0),
                              fov_deg=35.0)
    assert len(s.lights) == 1
    key = s.lights[0]
    assert key.type == "directional" and key.position is None
    # front (+z, toward the eye), upper (+y), left (−x: the camera's right is +x)
    assert key.direction[0] < 0 < key.direction[1] and key.direction[2] > 0
    assert key.color == (1.0, 1.0, 1.0) and key.intensity > 0
    assert s.hair == HairSpec(generator="straight", strands=6000, seed=0, scalp="head")
    assert s.hair.file is None and s.hair.strands <= 10_000
    assert s.hair.segments is None and s.hair.length is None  # generate_hair's defaults
    assert s.head.mesh == fake_assets / "head" / "head.obj" and s.head.enabled
    assert s.material.params == MarschnerParams()
    assert all(0 <= c <= 1 for c in s.material.diffuse_color)
    assert s.render == RenderSettings()
    r = s.render
    assert (r.width, r.height, r.msaa, r.lut_size, r.supersample) == (512, 512, 4, 256, 1)
    assert (r.lut_format, r.shading, r.shading_rate, r.lut_filter, r.n_axis) == (
        "rgba16float", "lut", "fragment", "linear", "phi")
    assert r.exposure == 0.0 and r.exposure_scale == 1.0
    e = s.effects
    assert e.lobes == ("R", "TT", "TRT") and e.lobe_mask == 0b111
    assert e.diffuse and e.ambient and e.auto_cull and e.shadows == "none"


def test_minimal_and_default_toml_equal_the_builtin_defaults(fake_assets):
    empty = load_scene({}).to_dict()
    minimal = load_scene(fake_assets / "scenes" / "minimal.toml")
    assert minimal.source == fake_assets / "scenes" / "minimal.toml"
    assert minimal.to_dict() == empty
    assert load_scene(S.default_scene_path()).to_dict() == empty


def test_default_scene_path_and_assets_dir_in_source_tree():
    assert assets_dir() == REPO_ASSETS
    assert default_scene_path() == REPO_ASSETS / "scenes" / "default.toml"
    assert default_scene_path().is_file()


def test_exposure_is_stops():
    assert RenderSettings(exposure=2).exposure_scale == 4.0
    assert RenderSettings(exposure=-1.0).exposure_scale == 0.5


# ----------------------------------------------------------------------------------------
# Bundled scenes (real assets folder)
@pytest.mark.parametrize("name", BUNDLED_SCENES)
def test_bundled_scene_loads(name):
    s = load_scene(REPO_ASSETS / "scenes" / name)
    assert s.source == REPO_ASSETS / "scenes" / name
    assert s.hair.file is not None or s.hair.strands <= 10_000
    assert s.to_dict() == load_scene(s.to_dict()).to_dict()


def test_bundled_scenes_are_the_ones_promised():
    assert set(BUNDLED_SCENES) >= {"default.toml", "backlit.toml", "single_channel.toml",
                                   "head_occlusion.toml", "physics_strand.toml",
                                   "minimal.toml"}


def test_bundled_scene_properties(fake_assets):
    d = fake_assets / "scenes"
    default = load_scene(d / "default.toml")
    assert default.material.params.rgb and default.head.enabled
    assert (default.render.width, default.render.height, default.render.msaa) == (512, 512, 4)
    assert default.lights[0].direction[2] > 0  # front-lit: light on the camera's side

    backlit = load_scene(d / "backlit.toml")
    key = max(backlit.lights, key=lambda x: x.intensity)
    view = backlit.camera.forward
    assert float(np.dot(key.to_light(), view)) > 0.5  # light behind the hair, facing the eye

    assert load_scene(d / "single_channel.toml").material.params.channels == 1

    occl = load_scene(d / "head_occlusion.toml")
    assert occl.head.enabled and occl.hair.scalp == "head"

    phys = load_scene(d / "physics_strand.toml")
    assert len(phys.lights) == 1 and phys.lights[0].type == "directional"
    assert not phys.head.enabled and not phys.effects.diffuse and not phys.effects.ambient


# ----------------------------------------------------------------------------------------
# Validation: unknown keys, wrong types, ranges, non-finite values
@pytest.mark.parametrize(("text", "key"), [
    ("[camera]\neyes = [0, 0, 1]", "camera.eyes"),
    ("[render]\nmsac = 4", "render.msac"),
    ("[effects]\nbloom = true", "effects.bloom"),
    ("[hair]\ncolour = 1", "hair.colour"),
    ("[head]\nmeshes = 'x'", "head.meshes"),
    ("[material]\nior = 1.5", "material.ior"),
    ("[[lights]]\nradius = 1.0", "lights[0].radius"),
    ("[[lights]]\n[[lights]]\nkind = 'point'", "lights[1].kind"),
    ("[post]\nbloom = 1", "post"),
    ("width = 512", "width"),
])
def test_unknown_key_names_key_and_file(tmp_path, text, key):
    path = write(tmp_path, text)
    msg = error_of(path)
    assert msg.startswith(f"{path}: {key}: unknown")
    assert "expected one of" in msg


@pytest.mark.parametrize(("table", "key", "value", "found"), [
    ("render", "msaa", "4", "'4' (string)"),
    ("render", "width", 512.0, "512.0 (float)"),
    ("render", "width", True, "True (boolean)"),
    ("render", "supersample", False, "False (boolean)"),
    ("camera", "fov_deg", "35", "'35' (string)"),
    ("camera", "fov_deg", True, "True (boolean)"),
    ("camera", "eye", [0, 1], "[0, 1] (array)"),
    ("camera", "eye", "0,1,2", "'0,1,2' (string)"),
    ("camera", "eye", [0, True, 1], "[0, True, 1] (array)"),
    ("effects", "diffuse", 1, "1 (integer)"),
    ("effects", "lobes", "R", "'R' (string)"),
    ("head", "enabled", "yes", "'yes' (string)"),
    ("head", "mesh", 3, "3 (integer)"),
    ("hair", "strands", 2.5, "2.5 (float)"),
    ("hair", "seed", True, "True (boolean)"),
    ("material", "eta", "1.55", "'1.55' (string)"),
    ("material", "sigma_a", [1, 2], "[1, 2] (array)"),
    ("material", "sigma_a", True, "True (boolean)"),
    ("material", "trt", 1, "1 (integer)"),
    ("material", "diffuse_strength", True, "True (boolean)"),
])
def test_wrong_type(table, key, value, found):
    msg = error_of({**NO_FILES, table: {**NO_FILES.get(table, {}), key: value}})
    assert msg.startswith(f"<dict>: {table}.{key}: expected ")
    assert msg.endswith(f"found {found}")


def test_table_of_wrong_type(tmp_path):
    assert error_of({"render": 3}) == "<dict>: render: expected a table, found 3 (integer)"
    msg = error_of({"lights": {"type": "point"}})
    assert msg.startswith("<dict>: lights: expected an array of tables")
    assert error_of({"lights": [1]}).startswith("<dict>: lights[0]: expected a table")


@pytest.mark.parametrize(("table", "key", "value"), [
    ("render", "width", 8), ("render", "width", 5000), ("render", "height", 15),
    ("render", "msaa", 2), ("render", "msaa", 8), ("render", "lut_size", 4096),
    ("render", "supersample", 0), ("render", "supersample", 9),
    ("render", "exposure", 21), ("render", "background", [0, -0.1, 0]),
    ("render", "lut_format", "rgba8unorm"), ("render", "shading", "phong"),
    ("render", "shading_rate", "pixel"), ("render", "lut_filter", "cubic"),
    ("render", "n_axis", "theta"),
    ("camera", "fov_deg", 170), ("camera", "fov_deg", 1), ("camera", "eye", [0, 0, 1e7]),
    ("head", "color", [1.5, 0, 0]),
    ("material", "diffuse_color", [0.2, 1.2, 0.1]), ("material", "diffuse_strength", -1),
    ("material", "ambient_color", [-1, 0, 0]),
    ("effects", "shadows", "soft"), ("effects", "lobes", ["R", "R"]),
    ("effects", "lobes", ["R", "X"]),
    ("hair", "generator", "braided"), ("hair", "strands", 0), ("hair", "scalp", "mesh"),
    ("hair", "length", 0.0), ("hair", "jitter", -0.1), ("hair", "seed", -1),
])
def test_out_of_range(table, key, value):
    msg = error_of({**NO_FILES, table: {**NO_FILES.get(table, {}), key: value}})
    assert msg.startswith(f"<dict>: {table}.{key}: expected ")
    assert f"found {value!r}" in msg


@pytest.mark.parametrize(("text", "key"), [
    ("[camera]\neye = [nan, 0, 1]", "camera.eye"),
    ("[camera]\nfov_deg = inf", "camera.fov_deg"),
    ("[[lights]]\nintensity = nan", "lights[0].intensity"),
    ("[[lights]]\ncolor = [1, -inf, 1]", "lights[0].color"),
    ("[render]\nexposure = -inf", "render.exposure"),
    ("[material]\neta = nan", "material.eta"),
    ("[material]\nsigma_a = [0.1, inf, 0.2]", "material.sigma_a"),
])
def test_non_finite_rejected(tmp_path, text, key):
    path = write(tmp_path, "[head]\nenabled = false\n[hair]\nscalp = 'sphere'\n" + text)
    assert error_of(path).startswith(f"{path}: {key}: ")


def test_ints_accepted_where_floats_expected():
    s = load_scene({**NO_FILES, "camera": {"fov_deg": 40, "eye": [0, 1, 5]},
                    "material": {"eta": 2, "sigma_a": 1}, "render": {"exposure": -1}})
    assert s.camera.fov_deg == 40.0 and type(s.camera.fov_deg) is float
    assert s.camera.eye == (0.0, 1.0, 5.0) and all(type(c) is float for c in s.camera.eye)
    assert s.material.params.eta == 2.0 and s.material.params.sigma_a == 1.0
    assert s.render.exposure == -1.0


def test_camera_geometry_errors():
    msg = error_of({**NO_FILES, "camera": {"eye": [0, 0, 1], "target": [0, 0, 1]}})
    assert msg.startswith("<dict>: camera.target: expected a point at least")
    msg = error_of({**NO_FILES, "camera": {"eye": [0, 0, 4], "target": [0, 0, 0],
                                           "up": [0, 0, -2]}})
    assert msg.startswith("<dict>: camera.up: expected a vector not parallel")
    assert error_of({**NO_FILES, "camera": {"up": [0, 0, 0]}}).startswith(
        "<dict>: camera.up: expected ")
    # a slightly tilted up vector is fine
    load_scene({**NO_FILES, "camera": {"eye": [0, 0, 4], "target": [0, 0, 0],
                                       "up": [0.1, 0, 1]}})


def test_light_rules():
    def lights(*ls):
        return {**NO_FILES, "lights": list(ls)}

    assert error_of(lights({"direction": [0, 0, 0]})).startswith(
        "<dict>: lights[0].direction: expected ")
    assert error_of(lights({}, {"type": "point"})) == (
        "<dict>: lights[1].position: expected a position for a point light, found none")
    assert error_of(lights({"position": [0, 1, 0]})).startswith(
        "<dict>: lights[0].position: expected no position for a directional light")
    assert error_of(lights({"type": "point", "position": [0, 1, 0],
                            "direction": [1, 0, 0]})).startswith(
        "<dict>: lights[0].direction: expected no direction for a point light")
    assert error_of(lights({"type": "spot"})).startswith("<dict>: lights[0].type: expected one of")
    assert error_of(lights(*[{}] * (S.MAX_LIGHTS + 1))) == (
        f"<dict>: lights: expected at most {S.MAX_LIGHTS} lights, found {S.MAX_LIGHTS + 1}")

    s = load_scene(lights({"type": "point", "position": [0, 2, 0], "intensity": 5}))
    (p,) = s.lights
    assert p.direction is None and p.position == (0.0, 2.0, 0.0)
    np.testing.assert_allclose(p.to_light((0, 0, 0)), [0, 1, 0])
    assert load_scene(lights()).lights == ()  # lights = [] means no direct light


def test_directional_direction_points_toward_the_light():
    light = Light(direction=(0, 0, 2))
    np.testing.assert_allclose(light.to_light((5, 5, 5)), [0, 0, 1])


# ----------------------------------------------------------------------------------------
# Material: MarschnerParams is the source of truth
@pytest.mark.parametrize(("key", "value"), [
    ("eta", 0.9), ("eta", 3.5), ("sigma_a", -1.0), ("sigma_a", [0.1, -0.2, 0.3]),
    ("caustic_fade", 5.0), ("beta_r_deg", 0.1), ("trt", "glint"), ("absorption", "exact"),
])
def test_params_error_surfaces_as_scene_error(tmp_path, key, value):
    other = "" if key == "eta" else "eta = 1.6\n"  # a valid neighbour must not be blamed
    path = write(tmp_path, "[head]\nenabled = false\n[hair]\nscalp = 'sphere'\n[material]\n"
                 + other + f"{key} = {S._toml_value(value)}\n")
    with pytest.raises(SceneError) as info:
        load_scene(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: material.{key}: MarschnerParams.{key} = ")
    assert "expected" in msg


def test_material_fields_pass_through():
    s = load_scene({**NO_FILES, "material": {
        "eta": 1.6, "sigma_a": [0.1, 0.2, 0.3], "trt": "plain", "absorption": "paper",
        "alpha_r_deg": -5, "diffuse_color": [0.1, 0.1, 0.1], "diffuse_strength": 0.5}})
    assert s.material.params == MarschnerParams(eta=1.6, sigma_a=(0.1, 0.2, 0.3), trt="plain",
                                                absorption="paper", alpha_r_deg=-5.0)
    assert s.material.diffuse_strength == 0.5


# ----------------------------------------------------------------------------------------
# Paths
def test_relative_paths_resolve_against_scene_folder(tmp_path, monkeypatch):
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "a.hair").write_bytes(b"x")
    (tmp_path / "data" / "h.obj").write_text("v 0 0 0\n")
    path = write(tmp_path, "[hair]\nfile = '../data/a.hair'\n[head]\nmesh = '../data/h.obj'\n",
                 name="scenes/s.toml")
    monkeypatch.chdir(tmp_path / "data")  # the working directory must not matter
    s = load_scene(path)
    assert s.hair.file == tmp_path / "data" / "a.hair"
    assert s.head.mesh == tmp_path / "data" / "h.obj"
    assert s.hair.generator is None and s.hair.strands is None and s.hair.from_file


def test_dict_paths_resolve_against_cwd(tmp_path, monkeypatch):
    (tmp_path / "a.hair").write_bytes(b"x")
    monkeypatch.chdir(tmp_path)
    s = load_scene({"hair": {"file": "a.hair"}, "head": {"enabled": False}})
    assert s.hair.file == tmp_path / "a.hair"


def test_bundled_prefix(fake_assets, tmp_path):
    path = write(tmp_path, "[hair]\nfile = 'bundled:hair/wavy_2k.hair'\n")
    s = load_scene(path)
    assert s.hair.file == fake_assets / "hair" / "wavy_2k.hair"


def test_missing_files_name_key_and_resolved_path(tmp_path):
    path = write(tmp_path, "[hair]\nfile = 'nope.hair'\n[head]\nenabled = false\n",
                 name="sub/s.toml")
    assert error_of(path) == (f"{path}: hair.file: expected an existing file, found no file "
                              f"at {tmp_path / 'sub' / 'nope.hair'}")
    path = write(tmp_path, "[head]\nmesh = 'gone.obj'\n", name="sub/t.toml")
    assert error_of(path) == (f"{path}: head.mesh: expected an existing file, found no file "
                              f"at {tmp_path / 'sub' / 'gone.obj'}")
    # an undrawn head is still needed as the scalp ...
    path = write(tmp_path, "[head]\nmesh = 'gone.obj'\nenabled = false\n", name="sub/u.toml")
    assert "head.mesh" in error_of(path)
    # ... but not with a sphere scalp
    path = write(tmp_path, "[head]\nmesh = 'gone.obj'\nenabled = false\n[hair]\n"
                 "scalp = 'sphere'\n", name="sub/v.toml")
    assert load_scene(path).head.mesh == tmp_path / "sub" / "gone.obj"


def test_hair_file_excludes_generator_keys(tmp_path):
    (tmp_path / "a.hair").write_bytes(b"x")
    path = write(tmp_path, "[hair]\nfile = 'a.hair'\nstrands = 10\n[head]\nenabled = false\n")
    assert error_of(path) == (f"{path}: hair.strands: expected no generator keys together "
                              "with file (give one or the other), found 10 (integer)")


def test_generator_kwargs(fake_assets):
    s = load_scene({"hair": {"generator": "curly", "strands": 50, "curl_radius": 0.1}})
    assert s.hair.generator_kwargs(s.head) == {
        "n_strands": 50, "style": "curly", "seed": 0, "scalp": s.head.mesh, "curl_radius": 0.1}
    s = load_scene({**NO_FILES})
    assert s.hair.generator_kwargs(s.head)["scalp"] == "sphere"


def test_scene_file_errors(tmp_path):
    missing = tmp_path / "none.toml"
    assert error_of(missing) == f"{missing}: scene file not found"
    bad = write(tmp_path, "[camera\n")
    assert error_of(bad).startswith(f"{bad}: invalid TOML: ")
    bad = tmp_path / "latin1.toml"
    bad.write_bytes(b"# \xe9\n")
    assert error_of(bad).startswith(f"{bad}: invalid TOML: ")
    assert error_of(42).startswith("load_scene: expected a path, dict or Scene")


# ----------------------------------------------------------------------------------------
# Overrides
def test_overrides_parse_toml_values_with_string_fallback(tmp_path, monkeypatch):
    (tmp_path / "x.hair").write_bytes(b"x")
    path = write(tmp_path, "[head]\nenabled = false\n[hair]\nscalp = 'sphere'\n",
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
    assert s.material.params.sigma_a == 0.5
    # hair.file=x.hair is a bare string; override paths resolve against the working directory
    s2 = s.with_overrides(["hair.file=x.hair"])
    assert s2.hair.file == tmp_path / "x.hair" and s2.source == path
    assert s2.hair.generator is None  # the file replaced the generator keys
    assert s.with_overrides(["hair={file='x.hair'}"]).hair == s2.hair
    # and a generator key switches back from the file to the generator
    s3 = s2.with_overrides(["hair.generator=curly", "hair.scalp=sphere"])
    assert s3.hair.file is None and s3.hair.generator == "curly" and s3.hair.strands == 6000


def test_override_errors(tmp_path):
    base = {**NO_FILES}
    assert error_of(base, overrides=["post.bloom=1"]).startswith(
        "<dict>: override 'post.bloom=1': post: unknown table; expected one of camera")
    assert error_of(base, overrides=["render.bogus=1"]).startswith(
        "<dict>: render.bogus: unknown key")
    assert error_of(base, overrides=["render.width"]) == (
        "<dict>: override 'render.width': expected section.key=value")
    assert error_of(base, overrides=["lights[3].intensity=1"]).startswith(
        "<dict>: override 'lights[3].intensity=1': expected a light index below 1")
    assert error_of(base, overrides=["lights.intensity=1"]).startswith(
        "<dict>: override 'lights.intensity=1': expected lights[N].key=value")
    # the string fallback still gets type-checked
    assert error_of(base, overrides=["render.width=abc"]) == (
        "<dict>: render.width: expected an integer in [16, 4096], found 'abc' (string)")
    path = write(tmp_path, "[head]\nenabled = false\n[hair]\nscalp = 'sphere'\n")
    assert error_of(path, overrides=["render.msaa=2"]).startswith(f"{path}: render.msaa: ")


def test_dict_overrides():
    s = load_scene(NO_FILES, overrides={"render.width": 300, "camera": {"fov_deg": 50},
                                        "lights[0].color": [1, 0, 0]})
    assert s.render.width == 300 and s.camera.fov_deg == 50.0
    assert s.lights[0].color == (1.0, 0.0, 0.0)
    s2 = load_scene(s, overrides={"render.height": 200})
    assert (s2.render.width, s2.render.height) == (300, 200)
    assert load_scene(s) is s


def test_tiny_components_do_not_raise():
    # under np.seterr(all="raise") a harmless underflow must not escape the camera maths
    cam = Camera(eye=(0.0, 5e-324, 0.0), target=(1.0, 0.0, 1e-300), up=(1e-200, 1.0, 0.0))
    assert np.all(np.isfinite(cam.view_proj(64, 64, bounds=((-1, -1, -1), (1, 1, 1)))))


def test_python_construction_is_validated():
    with pytest.raises(SceneError, match=r"^RenderSettings\.msaa: expected one of 1, 4, found 2"):
        RenderSettings(msaa=2)
    with pytest.raises(SceneError, match=r"^Camera\.target: "):
        Camera(eye=(1, 2, 3), target=(1, 2, 3))
    with pytest.raises(SceneError, match=r"^Scene\.camera: expected a Camera"):
        Scene(camera="front")
    s = Scene().replace(effects=Effects(lobes=["TRT", "R"]))
    assert s.effects.lobes == ("R", "TRT")


# ----------------------------------------------------------------------------------------
# to_dict round trip
@pytest.mark.parametrize("overrides", [
    [], ["material.sigma_a=0.7", "render.msaa=1"], ["lights=[]"],
    ["lights=[{type='point', position=[1, 2, 3], color=[1, 0.5, 0]}, {}]"],
    ["hair={file='bundled:hair/wavy_2k.hair'}", "head.enabled=false"],
    ["hair.length=0.8", "hair.jitter=0.1", "effects.lobes=['TT']", "effects.shadows='deep'"],
])
def test_to_dict_round_trip(fake_assets, overrides):
    s = load_scene(fake_assets / "scenes" / "default.toml", overrides=overrides)
    d = s.to_dict()
    assert load_scene(d) == s.replace(source=None)
    assert tomllib.loads(s.to_toml()) == d
    text_path = fake_assets / "dumped.toml"
    text_path.write_text(s.to_toml(), encoding="utf-8")
    assert load_scene(text_path).replace(source=None) == s.replace(source=None)


# ----------------------------------------------------------------------------------------
# Camera math
def ndc(m: np.ndarray, p) -> np.ndarray:
    c = m.astype(np.float64) @ np.append(np.asarray(p, dtype=np.float64), 1.0)
    return c[:3] / c[3]


def test_view_matrix_is_right_handed_looking_down_minus_z():
    cam = Camera(eye=(1, 2, 5), target=(1, 2, 0))
    v = cam.view_matrix()
    np.testing.assert_allclose(v @ [1, 2, 5, 1], [0, 0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(v @ [1, 2, 0, 1], [0, 0, -5, 1], atol=1e-12)
    np.testing.assert_allclose(v[:3, :3] @ v[:3, :3].T, np.eye(3), atol=1e-12)
    assert np.linalg.det(v[:3, :3]) == pytest.approx(1.0)


def test_projection_maps_target_to_centre_and_near_far_to_0_1():
    cam = Camera(eye=(0.5, 1.0, 4.0), target=(0.0, 0.2, 0.0), up=(0, 1, 0), fov_deg=35)
    near, far = 0.5, 20.0
    m = cam.view_proj(640, 480, near=near, far=far)
    assert m.dtype == np.float32 and m.shape == (4, 4)
    np.testing.assert_allclose(ndc(m, cam.target)[:2], [0, 0], atol=1e-6)
    eye, f = np.asarray(cam.eye), cam.forward
    assert ndc(m, eye + near * f)[2] == pytest.approx(0.0, abs=1e-5)
    assert ndc(m, eye + far * f)[2] == pytest.approx(1.0, abs=1e-5)
    # screen orientation: up is +y, the camera's right is +x
    right = np.cross(f, [0, 1, 0])
    assert ndc(m, np.asarray(cam.target) + 0.1 * np.array([0, 1, 0]))[1] > 0
    assert ndc(m, np.asarray(cam.target) + 0.1 * right)[0] > 0
    # the vertical field of view reaches the top edge; aspect scales x
    top = eye + 3.0 * (f * math.cos(math.radians(17.5)) +
                       np.cross(right / np.linalg.norm(right), f) * math.sin(math.radians(17.5)))
    assert ndc(m, top)[1] == pytest.approx(1.0, abs=1e-5)


def test_view_proj_for_wgsl_is_column_major():
    cam = Camera()
    m = cam.view_proj(512, 256, near=0.1, far=10.0)
    w = cam.view_proj_for_wgsl(512, 256, near=0.1, far=10.0)
    assert w.dtype == np.float32 and w.flags.c_contiguous and w.nbytes == 64
    cols = np.frombuffer(w.tobytes(), dtype=np.float32).reshape(4, 4)  # row i = column i
    np.testing.assert_array_equal(cols.T, m)


def test_near_far_encloses_bounds():
    cam = Camera()
    lo, hi = np.array([-1.0, -1.2, -1.0]), np.array([1.0, 1.5, 1.0])
    near, far = cam.near_far(lo, hi)
    assert 0 < near < far
    m = cam.view_proj(512, 512, bounds=(lo, hi))
    for x in (lo[0], hi[0]):
        for y in (lo[1], hi[1]):
            for z in (lo[2], hi[2]):
                assert 0.0 < ndc(m, (x, y, z))[2] < 1.0
    # eye inside the box: near is floored, not ≤ 0
    n2, f2 = cam.near_far([-10, -10, -10], [10, 10, 10])
    assert n2 == pytest.approx(f2 * S.NEAR_FAR_MIN_RATIO)
    # box behind the eye: nothing visible, the defaults come back
    assert cam.near_far([-1, -1, 10], [1, 1, 11]) == (S.DEFAULT_NEAR, S.DEFAULT_FAR)
    with pytest.raises(SceneError, match="bounds_min ≤ bounds_max"):
        cam.near_far(hi, lo)
    with pytest.raises(SceneError, match="finite 3-vectors"):
        cam.near_far([0, 0, math.nan], hi)


_coord = st.integers(-500, 500).map(lambda i: i / 10)  # a grid: no subnormal noise


@settings(max_examples=60, deadline=None)
@given(eye=st.tuples(_coord, _coord, _coord), target=st.tuples(_coord, _coord, _coord),
       fov=st.floats(5, 150), t=st.floats(0, 1))
def test_projection_depth_is_monotone_in_0_1(eye, target, fov, t):
    d = np.subtract(target, eye)
    if np.linalg.norm(d) < 1e-3 or np.linalg.norm(np.cross(d / np.linalg.norm(d),
                                                           [0, 1, 0])) < 1e-2:
        return
    cam = Camera(eye=eye, target=target, fov_deg=fov)
    near, far = 0.1, 100.0
    m = cam.view_proj(300, 200, near=near, far=far)
    depth = near + t * (far - near)
    z = ndc(m, np.asarray(eye) + depth * cam.forward)[2]
    # float32 matrix: the eye translation (|eye| ≤ 87) rounds at ~5e-6 absolute, which
    # the near plane (0.1) magnifies in z_ndc = f(1 − near/d)/(f − near): allow 1e-4
    assert -1e-4 <= z <= 1 + 1e-4
    z2 = ndc(m, np.asarray(eye) + min(far, depth * 1.01 + 1e-3) * cam.forward)[2]
    assert z2 >= z - 1e-4


# ----------------------------------------------------------------------------------------
# Fuzz: any value in any key gives a Scene or a SceneError naming that key
_values = st.one_of(
    st.none(), st.booleans(), st.integers(-10**6, 10**6),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8),
    st.lists(st.one_of(st.integers(-5, 5), st.floats(-2, 2), st.booleans(), st.text(max_size=3)),
             max_size=4),
)
_keys = st.sampled_from(sorted(
    (sec, f.name) for sec, cls in S._SECTIONS.items() for f in dataclasses.fields(cls)
    if f.name != "params") + [("material", name) for name in S._PARAM_FIELDS]
    + [("lights[0]", f.name) for f in dataclasses.fields(Light)])


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(key=_keys, value=_values)
def test_fuzz_values_give_scene_or_scene_error(key, value):
    section, name = key
    raw = {"head": {"enabled": False}, "hair": {"scalp": "sphere"}}
    if value is None:  # TOML has no null: a missing value is a missing key
        return
    if section == "lights[0]":
        raw["lights"] = [{name: value}]
    else:
        raw.setdefault(section, {})[name] = value
    try:
        load_scene(raw)
    except SceneError as e:
        msg = str(e)
        # a cross-key rule may name another key of the same table (lights[0].type = "point"
        # needs lights[0].position), and head.enabled = true needs head.mesh to exist
        assert msg.startswith((f"<dict>: {section}.", "<dict>: head.mesh: ")), msg
