"""Tests of marschner_wgpu.scene as a whole: defaults, bundled scenes, paths, the ``Scene``
object (construction, ``to_dict``/``to_toml`` round trips, ``hair_model``), its public names
and module imports, and a fuzz of every key. Validation messages, overrides and camera maths
have their own files: test_scene_validation.py, test_scene_overrides.py, test_scene_camera.py.

Most tests point ``assets_dir()`` at a temporary copy of the bundled scenes with a placeholder
head mesh (``fake_assets``), so they test this module and not the presence of the assets. The
``test_bundled_scene_loads`` cases use the real ``assets/`` folder: they need
``assets/head/head.obj`` (made by the hair/head work) to exist.
"""

from __future__ import annotations

import dataclasses
import importlib
import shutil
import tomllib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from support.scene_files import NO_FILES, error_of, write

from marschner_wgpu import scene as S
from marschner_wgpu.errors import HairFileError, SceneError
from marschner_wgpu.hair import HairModel, write_hair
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
from marschner_wgpu.plan.lod import plan_lod
from marschner_wgpu.scene import assets as scene_assets
from marschner_wgpu.scene.tables import SECTIONS

REPO_ASSETS = Path(__file__).resolve().parents[2] / "marschner_wgpu" / "assets"
BUNDLED_SCENES = sorted(p.name for p in (REPO_ASSETS / "scenes").glob("*.toml"))
#: Most generated strands a bundled scene *draws* (after its level of detail, plan.lod): the
#: default's 30 000 (issue 16: 960 000 points); more would make every test of a bundled scene
#: slow on lavapipe. The default asks for 120 000 (issue 23: a real head's count) and draws
#: 30 000 of them 4× as wide.
MAX_BUNDLED_STRANDS = 30_000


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
    monkeypatch.setattr(scene_assets, "assets_dir", lambda: root)
    return root


# ----------------------------------------------------------------------------------------
# Defaults
def test_empty_scene_defaults(fake_assets):
    s = load_scene({})
    assert s.source is None
    assert s.camera == Camera(eye=(0.0, 0.3, 4.5), target=(0.0, 0.2, 0.0), up=(0.0, 1.0, 0.0),
                              fov_deg=35.0)
    assert len(s.lights) == 2
    key, rim = s.lights
    assert key.type == "directional" and key.position is None
    # front (+z, toward the eye), upper (+y), left (−x: the camera's right is +x)
    assert key.direction[0] < 0 < key.direction[1] and key.direction[2] > 0
    assert key.color == (1.0, 1.0, 1.0) and key.intensity > 0
    # the rim light: behind the head (−z, away from the eye), upper
    assert rim.type == "directional" and rim.direction[2] < 0 < rim.direction[1]
    assert s.hair == HairSpec(style="long_straight", strands=120000, seed=0, scalp="head")
    assert s.hair.generator is None and s.hair.lod == "auto"
    assert s.hair.file is None and plan_lod(s).strands <= MAX_BUNDLED_STRANDS
    assert s.hair.strands >= 100_000  # a real head's count, drawn at a level of detail
    assert s.hair.segments is None and s.hair.length is None  # the style's own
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
    assert not e.diffuse and e.ambient and e.auto_cull and e.shadows == "auto"
    assert e.multiple_scattering == "dual"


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
    assert s.hair.file is not None or plan_lod(s).strands <= MAX_BUNDLED_STRANDS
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
        "n_strands": 50, "style": "curly", "seed": 0, "scalp": s.head.mesh, "curl_radius": 0.1,
        "radius": 3.5e-4, "taper": 0.15}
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
    ["hair.length=0.8", "hair.clump=0.5", "effects.lobes=['TT']", "effects.shadows='deep'"],
    ["hair={generator='wavy', jitter=0.1}", "hair.lod='full'"],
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
# Scene.hair_model: the model the renderer draws
def _hair_scenes() -> list[Scene]:
    return [
        load_scene({**NO_FILES, "hair": {"scalp": "sphere", "strands": 40, "generator": "wavy",
                                         "seed": 3}}),
        load_scene({"head": {"enabled": False},
                    "hair": {"file": str(REPO_ASSETS / "hair" / "curly_1k.hair")}}),
        load_scene({"hair": {"strands": 30, "segments": 7}}),  # roots on the bundled head
    ]


def _assert_same_hair(a, b) -> None:
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.counts, b.counts)
    np.testing.assert_array_equal(a.point_thickness(), b.point_thickness())


def test_hair_model_is_the_renderers_scene_hair_model():
    from marschner_wgpu.render import scene_hair_model as render_scene_hair_model

    for scene in _hair_scenes():
        model = scene.hair_model()
        _assert_same_hair(model, render_scene_hair_model(scene))
        _assert_same_hair(model, S.scene_hair_model(scene))
        again = scene.hair_model()
        assert again is not model  # uncached: read or generated on every call
        _assert_same_hair(model, again)


def test_hair_model_is_what_the_renderer_loads(renderer):
    for scene in _hair_scenes():
        _assert_same_hair(scene.hair_model(), renderer.load_hair(scene))


def test_hair_model_of_a_damaged_file_is_a_hair_file_error(tmp_path):
    (tmp_path / "a.hair").write_bytes(b"HAIR")
    scene = load_scene({"head": {"enabled": False}, "hair": {"file": str(tmp_path / "a.hair")}})
    with pytest.raises(HairFileError, match="truncated header"):
        scene.hair_model()


# ----------------------------------------------------------------------------------------
# docs/scene-format.md: every key of every table, with the dataclasses' defaults
SCENE_FORMAT = Path(__file__).resolve().parents[2] / "docs" / "scene-format.md"


def _documented_tables() -> dict[str, dict[str, str]]:
    """``{table: {key: default cell}}`` from the key tables of docs/scene-format.md."""
    tables: dict[str, dict[str, str]] = {}
    current = None
    for line in SCENE_FORMAT.read_text(encoding="utf-8").splitlines():
        if line.startswith("## "):
            heading = line[3:].strip().strip("`")
            current = heading.strip("[]") if heading.startswith("[") else None
            if current is not None:
                tables[current] = {}
        elif current is not None and line.startswith("| `"):
            cells = [c.strip() for c in line.strip("|").split(" | ")]
            tables[current][cells[0].strip("`")] = cells[2]
    return tables


def test_scene_format_doc_lists_every_key_with_its_default():
    defaults = {
        "camera": [Camera()], "lights": [Light()], "hair": [HairSpec()],
        "head": [S.HeadSpec()], "material": [MarschnerParams(), S.Material()],
        "render": [RenderSettings()], "effects": [Effects()],
    }
    tables = _documented_tables()
    assert set(tables) == set(defaults)
    for table, objs in defaults.items():
        fields = {f.name: getattr(o, f.name) for o in objs for f in dataclasses.fields(o)
                  if f.name != "params"}
        assert set(tables[table]) == set(fields), table
        for key, cell in tables[table].items():
            where = f"[{table}] {key}: documented default {cell}"
            if cell == "absent":
                assert fields[key] is None, where
                continue
            assert cell.startswith("`") and cell.endswith("`"), where
            value = tomllib.loads(f"v = {cell.strip('`')}")["v"]
            if key == "mesh":
                value = scene_assets.resolve_path(value, Path.cwd())
            expected = fields[key]
            expected = list(expected) if isinstance(expected, tuple) else expected
            assert value == expected, where
            assert isinstance(value, bool) == isinstance(expected, bool), where


# ----------------------------------------------------------------------------------------
# The package: public names and module imports
#: Every public name importable from marschner_wgpu.scene before it was split into modules,
#: and the module that now owns it.
PUBLIC = {
    "assets": ["BUNDLED_PREFIX", "assets_dir", "default_scene_path"],
    "camera": ["DEFAULT_FAR", "DEFAULT_NEAR", "MIN_EYE_TARGET", "NEAR_FAR_MIN_RATIO", "Camera"],
    "fields": ["COORD_MAX"],
    "load": ["load_scene"],
    "scene": ["MAX_LIGHTS", "Scene", "scene_hair_model"],
    "sections": ["LOBES", "Effects", "HairSpec", "HeadSpec", "Light", "Material",
                 "RenderSettings"],
}


@pytest.mark.parametrize("module", sorted(PUBLIC))
def test_package_reexports_every_public_name(module):
    mod = importlib.import_module(f"marschner_wgpu.scene.{module}")
    for name in PUBLIC[module]:
        assert getattr(S, name) is getattr(mod, name), name
        assert name in mod.__all__ and name in S.__all__, name
    assert set(S.__all__) == {n for names in PUBLIC.values() for n in names}




# ----------------------------------------------------------------------------------------
# Fuzz: any value in any key gives a Scene or a SceneError naming that key
_values = st.one_of(
    st.none(), st.booleans(), st.integers(-10**6, 10**6),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8),
    st.lists(st.one_of(st.integers(-5, 5), st.floats(-2, 2), st.booleans(), st.text(max_size=3)),
             max_size=4),
)
_keys = st.sampled_from(sorted(
    (sec, f.name) for sec, cls in SECTIONS.items() for f in dataclasses.fields(cls)
    if f.name != "params") + [("material", f.name) for f in dataclasses.fields(MarschnerParams)]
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


def test_bundled_prefix_names_a_packaged_scene_file():
    """README: ``marschner-wgpu render bundled:scenes/backlit.toml`` (assets live in the
    package, so a path into the source tree is not what users have)."""
    from marschner_wgpu.scene import assets_dir, load_scene

    a = load_scene("bundled:scenes/backlit.toml")
    b = load_scene(assets_dir() / "scenes" / "backlit.toml")
    assert a.to_dict() == b.to_dict() and a.source == b.source


def test_hair_radius_and_taper_reach_the_model(tmp_path):
    sphere = {"scalp": "sphere", "strands": 20}
    gen = load_scene({**NO_FILES, "hair": {**sphere, "radius": 2e-3, "taper": 0.0}})
    np.testing.assert_allclose(gen.hair_model().point_radius(), 2e-3, rtol=1e-6)
    # The default: 3.5e-4 at every root, 10 % of it at every tip.
    dflt = load_scene({**NO_FILES, "hair": sphere})
    assert (dflt.hair.radius, dflt.hair.taper) == (3.5e-4, 0.15)
    model = dflt.hair_model()
    r, off = model.point_radius(), model.offsets
    np.testing.assert_allclose(r[off[:-1]], 3.5e-4, rtol=1e-6)
    np.testing.assert_allclose(r[off[1:] - 1], 3.5e-5, rtol=1e-5)
    # A file without per-point thickness takes hair.radius, whatever its header default
    # (0.002 here, as in the bundled files); radius and taper survive a hair.file override.
    write_hair(tmp_path / "h.hair", HairModel(points=[[0, 0, 0], [0, 1, 0]], counts=[2],
                                              default_thickness=0.002))
    s = load_scene({**NO_FILES, "hair": {**sphere, "radius": 1e-3, "taper": 0.0}},
                   overrides=[f"hair.file={tmp_path / 'h.hair'}"])
    assert s.hair.radius == 1e-3 and s.hair.from_file
    np.testing.assert_allclose(s.hair_model().point_radius(), 1e-3, rtol=1e-6)


def test_hair_file_thickness_overrides_hair_radius(tmp_path):
    pts = [[0, 0, 0], [0, 1, 0], [0, 2, 0], [1, 0, 0], [1, 1, 0]]
    write_hair(tmp_path / "t.hair", HairModel(points=pts, counts=[3, 2],
                                              thickness=[0.02, 0.0, 0.01, 0.004, 0.004]))
    s = load_scene({"head": {"enabled": False}, "hair": {"file": str(tmp_path / "t.hair"),
                                                          "radius": 0.05, "taper": 0.0}})
    # Per point: thickness / 2 where positive; the zero-thickness point gets hair.radius.
    np.testing.assert_allclose(s.hair_model().point_radius(),
                               [0.01, 0.05, 0.005, 0.002, 0.002], rtol=1e-6)
