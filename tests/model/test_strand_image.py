"""The float64 CPU image of the strand sheet (marschner_wgpu.model.strand_image), the reference
of the accuracy benchmark's ``strand`` scene: the sheet puts one strand on each pixel row's
centre line, and the image is the reference shading of the covered pixels, tone-mapped and
quantised as the tonemap pass does. No GPU: the render side is checked in
test_bench_accuracy.py (analytic and LUT renders against this image)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from marschner_wgpu import reference as ref
from marschner_wgpu.model import dual
from marschner_wgpu.model import strand_image as si
from marschner_wgpu.scene import assets_dir, load_scene

W, H = 24, 16


def _scene(*overrides: str):
    return load_scene(assets_dir() / "scenes" / "physics_strand.toml", overrides=[
        f"render.width={W}", f"render.height={H}", "render.background=[0.1, 0.2, 0.3]",
        f"lights[0].direction=[{si.STRAND_L[0]}, {si.STRAND_L[1]}, {si.STRAND_L[2]}]",
        f"lights[0].intensity={si.STRAND_E}", *overrides])


def test_srgb_encode_endpoints_and_both_branches():
    np.testing.assert_allclose(si.srgb_encode(np.array([-1.0, 0.0, 1.0, 2.0])),
                               [0.0, 0.0, 1.0, 1.0])
    assert si.srgb_encode(0.002) == pytest.approx(12.92 * 0.002)
    assert si.srgb_encode(0.5) == pytest.approx(1.055 * 0.5 ** (1 / 2.4) - 0.055)
    # continuous at the break point 0.0031308 (the two branches meet to 1e-7)
    lo, hi = si.srgb_encode([0.0031308 - 1e-12, 0.0031308 + 1e-12])
    assert abs(hi - lo) < 1e-7


def test_strand_sheet_puts_one_strand_on_each_row_centre():
    scene = _scene()
    model, ys = si.strand_sheet(scene)
    assert model.n_strands == H and len(ys) == H
    pts = np.asarray(model.points, dtype=np.float64).reshape(H, si.STRAND_POINTS, 3)
    np.testing.assert_allclose(pts[:, :, 2], 0.0)                      # in the plane z = 0
    np.testing.assert_allclose(pts[:, :, 1], np.repeat(ys[:, None], si.STRAND_POINTS, 1),
                               atol=1e-6)                               # along +x
    np.testing.assert_allclose(pts[:, [0, -1], 0], [[-si.STRAND_HALF, si.STRAND_HALF]] * H,
                               atol=1e-6)
    # projected through the camera (eye on +z, looking at the origin), row r is at NDC y
    # 1 − 2(r + ½)/H, its pixel centre line
    cam = scene.camera
    f = 1.0 / math.tan(math.radians(cam.fov_deg) / 2)
    ndc_y = ys * f / float(np.linalg.norm(np.subtract(cam.eye, cam.target)))
    np.testing.assert_allclose(ndc_y, 1.0 - 2.0 * (np.arange(H) + 0.5) / H, atol=1e-12)


def test_uncovered_pixels_are_the_background():
    scene = _scene()
    img = si.cpu_strand_image(scene, np.zeros((H, W), dtype=bool))
    want = np.round(si.srgb_encode(np.array([0.1, 0.2, 0.3])) * 255) / 255
    np.testing.assert_array_equal(img, np.broadcast_to(want, (H, W, 3)))


def test_covered_pixel_is_the_reference_shading_quantised():
    """One pixel by hand: p on z = 0 through its centre, T = +x, V toward the eye; L_o =
    S·E·cos θ_i + k_d·cos θ_i·diffuse·E + L_sky·(ā_f + ā_b + d_b Ā_b)(θ_r), sRGB, 8 bits
    (single scattering: multiple_scattering off)."""
    scene = _scene("effects.diffuse=true", "effects.ambient=true", "render.exposure=0.5",
                   "effects.multiple_scattering='none'")
    r, c = 5, 17
    covered = np.zeros((H, W), dtype=bool)
    covered[r, c] = True
    img = si.cpu_strand_image(scene, covered)
    cam, m = scene.camera, scene.material
    f = 1.0 / math.tan(math.radians(cam.fov_deg) / 2)
    d = float(np.linalg.norm(np.subtract(cam.eye, cam.target)))
    p = np.array([(2 * (c + 0.5) / W - 1) * d / f * W / H, (1 - 2 * (r + 0.5) / H) * d / f, 0])
    V = np.asarray(cam.eye) - p
    V /= np.linalg.norm(V)
    L = np.asarray(si.STRAND_L) / np.linalg.norm(si.STRAND_L)
    s_i, s_r, c_phi, _ = ref.hair_angles(L[None], V[None], np.array([[1.0, 0, 0]]))[0]
    S = ref.scattering(math.asin(s_i), math.asin(s_r), math.acos(c_phi), m.params)
    cos_i = math.sqrt(1 - s_i * s_i)
    E = si.STRAND_E
    table = dual.dual_table(m.params)
    a = {k: np.array([np.interp(math.asin(s_r), table["theta"], table[k][:, ch])
                      for ch in range(3)]) for k in ("a_f", "a_b", "A_b")}
    env = np.asarray(m.ambient_color) * (a["a_f"] + a["a_b"] + dual.DENSITY_BACK * a["A_b"])
    lo = S * E * cos_i + m.diffuse_strength * cos_i * np.asarray(m.diffuse_color) * E + env
    want = np.round(si.srgb_encode(lo * 2 ** 0.5) * 255) / 255
    np.testing.assert_allclose(img[r, c], want, atol=1e-12)
    assert np.abs(S).max() > 0  # the specular term is part of this pixel
    others = np.ones((H, W), dtype=bool)
    others[r, c] = False
    bg = np.round(si.srgb_encode(np.array([0.1, 0.2, 0.3]) * 2 ** 0.5) * 255) / 255
    np.testing.assert_array_equal(img[others], np.broadcast_to(bg, (others.sum(), 3)))


def test_effects_switch_the_terms():
    covered = np.zeros((H, W), dtype=bool)
    covered[3, 4] = True
    dark = si.cpu_strand_image(_scene("effects.lobes=[]", "effects.diffuse=false",
                                      "effects.ambient=false"), covered)
    assert (dark[3, 4] == 0).all()
    amb = si.cpu_strand_image(_scene("effects.lobes=[]", "effects.diffuse=false",
                                     "effects.ambient=true"), covered)
    m = _scene().material
    # The environment term only: a uniform sky times the fibre's albedo, below the sky itself.
    assert (amb[3, 4] > 0).all()
    assert (amb[3, 4] < np.round(si.srgb_encode(m.ambient_color) * 255) / 255).all()


def test_one_directional_light_is_required():
    scene = _scene("lights=[{direction=[0, 0, 1]}, {direction=[0, 1, 0]}]")
    with pytest.raises(ValueError, match="one directional light"):
        si.cpu_strand_image(scene, np.zeros((H, W), dtype=bool))
