"""Tests of scene validation (marschner_wgpu.scene.fields, .sections, .build): unknown keys,
wrong types, ranges and non-finite values give a SceneError naming the file and dotted key;
MarschnerParams errors surface as scene errors."""

from __future__ import annotations

import numpy as np
import pytest
from support.scene_files import NO_FILES, error_of, write

from marschner_wgpu import scene as S
from marschner_wgpu.errors import SceneError
from marschner_wgpu.model.params import MarschnerParams
from marschner_wgpu.scene import Light, load_scene
from marschner_wgpu.scene.tables import toml_value


@pytest.fixture(autouse=True)
def _raise_on_fp_errors():
    with np.errstate(all="raise"):
        yield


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
    ("effects", "shadow_deep_growth", 0.99), ("effects", "shadow_deep_growth", 2.5),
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
                 + other + f"{key} = {toml_value(value)}\n")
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


@pytest.mark.parametrize("value", [0, 0.0, -1e-4, "thin", True, [3.5e-4]])
def test_hair_radius_must_be_positive_finite(value):
    msg = error_of({**NO_FILES, "hair": {"scalp": "sphere", "radius": value}})
    assert msg.startswith("<dict>: hair.radius: expected a finite number in (0, 1e+06], found ")


def test_hair_radius_non_finite_in_a_file(tmp_path):
    for text in ("inf", "nan", "-inf"):
        path = write(tmp_path, f"[head]\nenabled = false\n[hair]\nradius = {text}\n")
        assert error_of(path).startswith(f"{path}: hair.radius: expected a finite number in "
                                         "(0, 1e+06], found ")


@pytest.mark.parametrize("value", [-0.01, 1.01, float("nan"), "none"])
def test_hair_taper_must_be_a_fraction(value):
    msg = error_of({**NO_FILES, "hair": {"scalp": "sphere", "taper": value}})
    assert msg.startswith("<dict>: hair.taper: expected a finite number in [0, 1], found ")
