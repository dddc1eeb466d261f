"""``pathtrace.mitsuba_scene``: the XML and curve file a scene becomes (no Mitsuba needed)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from marschner_wgpu.hair import HairModel
from marschner_wgpu.hair.model import TAPER_TIP_FRACTION
from marschner_wgpu.pathtrace import mitsuba_scene as ms
from marschner_wgpu.scene import load_scene


def _props(elem):
    return {c.get("name"): c.get("value") for c in elem if c.get("name")}


def _scene(**tables):
    base = {"head": {"enabled": False}, "hair": {"strands": 3, "scalp": "sphere"}}
    base.update(tables)
    return load_scene(base)


def test_camera_lights_and_film(tmp_path):
    scene = _scene(
        camera={"eye": [0, 1, 5], "target": [0, 0.5, 0], "fov_deg": 40},
        lights=[{"direction": [0, 0, 2], "intensity": 2.0, "color": [1, 0.5, 0.25]},
                {"type": "point", "position": [1, 2, 3], "intensity": 4.0}],
        render={"width": 40, "height": 30})
    xml = ms.write_mitsuba_scene(scene, tmp_path, spp=8, max_depth=2, seed=3)
    root = ET.parse(xml).getroot()
    sensor = root.find("sensor")
    assert _props(sensor)["fov"] == "40" and _props(sensor)["fov_axis"] == "y"
    look = sensor.find("transform/lookat")
    assert look.get("origin") == "0, 1, 5" and look.get("target") == "0, 0.5, 0"
    assert _props(sensor.find("film")) == {"width": "40", "height": "30",
                                           "pixel_format": "rgba"}
    assert _props(sensor.find("sampler")) == {"sample_count": "8", "seed": "3"}
    assert _props(root.find("integrator")) == {"max_depth": "2"}
    directional, point = root.findall("emitter")
    assert directional.get("type") == "directional"
    # direction of travel = −(toward the light); irradiance = intensity · colour
    assert _props(directional) == {"direction": "0, 0, -1", "irradiance": "2, 1, 0.5"}
    assert point.get("type") == "point"
    assert _props(point) == {"position": "1, 2, 3", "intensity": "4, 4, 4"}
    hair = root.find("shape[@type='bsplinecurve']")
    assert hair.find("bsdf").get("type") == "hair"
    assert root.find("shape[@type='obj']") is None  # head disabled


def test_head_is_a_two_sided_diffuse_obj(tmp_path):
    scene = load_scene({"head": {"color": [0.5, 0.4, 0.3]}, "hair": {"strands": 2}})
    root = ET.parse(ms.write_mitsuba_scene(scene, tmp_path)).getroot()
    head = root.find("shape[@type='obj']")
    assert _props(head)["filename"] == str(scene.head.mesh)
    inner = head.find("bsdf[@type='twosided']/bsdf[@type='diffuse']")
    assert _props(inner)["reflectance"] == "0.5, 0.4, 0.3"


def test_unshadowed_integrator_is_named(tmp_path):
    xml = ms.write_mitsuba_scene(_scene(), tmp_path, integrator="mw_single_unshadowed")
    assert ET.parse(xml).getroot().find("integrator").get("type") == "mw_single_unshadowed"


def test_curves_span_root_to_tip_with_extrapolated_ends(tmp_path):
    pts = [[0, 0, 0], [0, 1, 0], [0, 1, 0], [1, 2, 0],  # a duplicate point is dropped
           [5, 5, 5],                                   # one point: undrawable, dropped
           [0, 0, 1], [0, 0, 2]]
    model = HairModel(points=pts, counts=[4, 1, 2])
    n = ms.write_curves(model, tmp_path / "c.txt", radius=0.01)
    assert n == 2
    blocks = (tmp_path / "c.txt").read_text().strip().split("\n\n")
    a = np.loadtxt(blocks[0].splitlines())
    assert a.shape == (5, 4) and np.all(a[:, 3] == 0.01)
    np.testing.assert_allclose(a[0, :3], [0, -1, 0])  # 2·p0 − p1
    np.testing.assert_allclose(a[-1, :3], [2, 3, 0])  # 2·pn − pn−1
    # a uniform cubic B-spline's ends: (P0 + 4P1 + P2)/6 = root, likewise the tip
    np.testing.assert_allclose((a[0, :3] + 4 * a[1, :3] + a[2, :3]) / 6, [0, 0, 0], atol=1e-12)
    np.testing.assert_allclose((a[-3, :3] + 4 * a[-2, :3] + a[-1, :3]) / 6, [1, 2, 0])
    assert np.loadtxt(blocks[1].splitlines()).shape == (4, 4)


def test_strand_radius_sources():
    pts = np.zeros((2, 3))
    pts[1, 1] = 1
    tip = TAPER_TIP_FRACTION  # a 2-point strand: root at arc length 0, tip at 1 (tapered)
    plain = HairModel(points=pts, counts=[2])
    np.testing.assert_allclose(ms.strand_radii(plain), [3.5e-4, 3.5e-4 * tip], rtol=1e-6)
    assert ms.DEFAULT_RADIUS == 3.5e-4
    header = HairModel(points=pts, counts=[2], default_thickness=0.002)
    np.testing.assert_allclose(ms.strand_radii(header), [0.001, 0.001 * tip], rtol=1e-6)
    per_point = HairModel(points=pts, counts=[2], thickness=[0.004, 0.002])
    np.testing.assert_allclose(ms.strand_radii(per_point), [0.002, 0.001])
    np.testing.assert_allclose(ms.strand_radii(per_point, 0.5), 0.5)
    with pytest.raises(ValueError):
        ms.strand_radii(plain, -1.0)


def test_export_radii_are_the_models_point_radius(tmp_path):
    # A bundled file (header default thickness 0.002) drawn by a scene takes hair.radius.
    scene = load_scene({"hair": {"file": "bundled:hair/curly_1k.hair", "radius": 5e-4}})
    model = scene.hair_model()
    radii = ms.strand_radii(model)
    np.testing.assert_array_equal(radii, model.point_radius())
    assert radii.max() == pytest.approx(5e-4) and radii.min() == pytest.approx(5e-5)
    # The curve file carries them: each strand's control radii are its points' radii
    # (curly_1k has no duplicate points), plus one copy at each extrapolated end.
    small = model.subset([0, 1])
    ms.write_curves(small, tmp_path / "c.txt")
    blocks = (tmp_path / "c.txt").read_text().strip().split("\n\n")
    for s, block in enumerate(blocks):
        r = np.loadtxt(block.splitlines())[:, 3]
        own = small.point_radius()[small.offsets[s]:small.offsets[s + 1]]
        np.testing.assert_allclose(r, np.concatenate([[own[0]], own, [own[-1]]]), rtol=1e-8)
