"""The renderer (marschner_wgpu.render): goldens, a physics check against the float64
reference, hard geometry, caches, occlusion, chunking, errors and the ``render`` CLI.

Renders are small (≤ 256², a few thousand strands): lavapipe has 2 CPU cores.
"""

from __future__ import annotations

import numpy as np
import pytest
from support.frame_counts import frame_dispatches
from support.hair_models import LINE_WIDE
from support.probe import (
    HARD_STRANDS,
    PHYS_E,
    PHYS_EYE,
    PHYS_L,
    PHYS_W,
    physics_pixels,
    physics_setup,
)
from support.probe import bundled_scene as _scene

from marschner_wgpu import gpu, lut
from marschner_wgpu import reference as ref
from marschner_wgpu.errors import DeviceError
from marschner_wgpu.hair import HairModel
from marschner_wgpu.lut import sampling
from marschner_wgpu.model import dual
from marschner_wgpu.render import (
    Renderer,
    RenderError,
    luts_from_arrays,
    plan_for,
)

SCENES = "marschner_wgpu/assets/scenes"


# Uniform layouts come from the WGSL structs (marschner_wgpu.gpu.structs, checked in
# tests/test_uniform_layout.py).


# --- goldens -----------------------------------------------------------------------------------
# Tolerances: the package defaults, max_abs 2/255 and mean FLIP 0.005. A render is
# deterministic on one lavapipe build (fixed seed, camera, lights; no clock); the slack covers
# rounding differences between Mesa/LLVM builds. A moved strand, a wrong lobe or a changed
# exposure moves pixels by far more than 2/255, so the tolerance does not hide real changes.

GOLDENS = {
    "render_default_256": ("default", ["render.width=256", "render.height=256"]),
    "render_backlit_256": ("backlit", ["render.width=256", "render.height=256"]),
    "render_single_channel_192": ("single_channel", ["render.width=192", "render.height=192"]),
    "render_rgb_192": ("single_channel", ["render.width=192", "render.height=192",
                                          "material.sigma_a=[0.5447, 0.9061, 1.781]"]),
    "render_head_occlusion_256": ("head_occlusion", ["render.width=256", "render.height=256"]),
    "render_kajiya_kay_128": ("default", ["render.width=128", "render.height=128",
                                          "render.shading=kajiya-kay", "render.msaa=1"]),
}


@pytest.mark.golden
@pytest.mark.parametrize("name", sorted(GOLDENS))
def test_golden(renderer, golden, name):
    scene_name, overrides = GOLDENS[name]
    result = renderer.render(_scene(scene_name, *overrides))
    assert result.image.dtype == np.uint8 and result.image.shape[2] == 4
    assert np.isfinite(result.hdr).all()
    golden(name, result.image)


def test_single_channel_and_rgb_luts_differ(renderer):
    """The single-channel scene uses a one-layer N LUT, its RGB variant two layers."""
    # Strands about a pixel wide (hair.radius): at the physical radius they are 0.03–0.06 px
    # at 64² and the pixels hold mostly the head (coverage-weighted hair, issue 17).
    wide = ("render.width=64", "render.height=64", "hair.radius=0.02", "hair.taper=0")
    single = renderer.render(_scene("single_channel", *wide))
    rgb = renderer.render(_scene("single_channel", *wide,
                                 "material.sigma_a=[0.5447, 0.9061, 1.781]"))
    assert single.plan.constants["hair"]["MW_RGB"] is False
    assert rgb.plan.constants["hair"]["MW_RGB"] is True
    assert np.abs(single.hdr - rgb.hdr).max() > 0.01
    assert np.abs(single.image.astype(np.int16) - rgb.image.astype(np.int16)).max() >= 2


# --- physics: one straight strand against the float64 reference ------------------------------

def _expected(p, scene, s_fn, fill: bool = True):
    """S·E·cos θ_i (+ diffuse and ambient when ``fill``) at world points p (white hair)."""
    m = scene.material
    T = np.array([1.0, 0.0, 0.0])
    V = np.array([0.0, 0.0, PHYS_EYE]) - p
    V /= np.linalg.norm(V, axis=1, keepdims=True)
    L = np.broadcast_to(PHYS_L, V.shape)
    ang = ref.hair_angles(L, V, np.broadcast_to(T, V.shape))
    cos_i = np.sqrt(1.0 - ang[:, 0] ** 2)
    S = s_fn(ang)
    spec = S * PHYS_E * cos_i[:, None]
    diffuse = m.diffuse_strength * cos_i[:, None] * np.asarray(m.diffuse_color) * PHYS_E
    if not fill:
        return spec
    # The environment term at n = 0 (no shadows), the dual rows read at θ_r like lut_dual.
    rows = dual.dual_rows_at(dual.dual_table(m.params), np.arcsin(ang[:, 1]),
                             ("a_f", "a_b", "A_b"))
    env = dual.dual_environment(m.ambient_color, rows["a_f"], rows["a_b"], rows["A_b"],
                                np.zeros(len(p)))
    return spec + diffuse + env


def test_physics_strand_matches_reference(renderer):
    """HDR = S·E·cos θ_i + k_d cos θ_i diffuse_color E + ambient, S from reference.scattering
    at each pixel's exact angles. Tolerance 1 % relative (+ 2e-4 absolute): the LUT path
    interpolates a 256² rgba16float table bilinearly, real GPUs filter with ≈8-bit weights
    (≈4e-3 relative, WGPU-NOTES) and the HDR target is f16 (≈5e-4). Measured on lavapipe:
    1.2e-3 relative (7.9e-4 absolute) at radiances 0.09–0.65."""
    model, scene, y0, f = physics_setup(256)
    result = renderer.render_hair(model, scene)
    cols, got, p = physics_pixels(result, y0, f)
    assert len(cols) > 0.5 * PHYS_W  # the strand spans most of the row
    params = scene.material.params

    def exact(ang):
        ti, tr = np.arcsin(ang[:, 0]), np.arcsin(ang[:, 1])
        return ref.scattering(ti, tr, np.arccos(ang[:, 2]), params)

    want = _expected(p, scene, exact)
    err = np.abs(got - want) / (np.abs(want) + 2e-4 / 0.01)
    assert err.max() < 0.01, f"max relative error {err.max():.4f}"
    # Specular matters here: without it the pixels would be far off.
    spec_free = _expected(p, scene, lambda a: np.zeros((len(a), 3)))
    assert np.abs(got - spec_free).max() > 0.05


def test_physics_strand_matches_lut_interpolation(renderer):
    """The same strand, against S computed from the *host* LUT (lut.bake_numpy, uploaded with
    luts_from_arrays as rgba32float) interpolated bilinearly in NumPy at the same texel
    centres: isolates the renderer's plumbing (angles, mapping, sum, cos θ_i, E) from LUT
    resolution. Tolerance 0.4 % relative + 1e-3: the f16 HDR target (≈5e-4) and f32 angles."""
    model, scene, y0, f = physics_setup(64, diffuse=False)
    scene = scene.with_overrides(["render.n_axis='cos_phi'"])  # the bilinear model below
    params = scene.material.params
    arrays = lut.bake_numpy(params, 64, 64, n_axis="cos_phi")
    host = Renderer(luts=luts_from_arrays(arrays, format="rgba32float"))
    result = host.render_hair(model, scene)
    cols, got, p = physics_pixels(result, y0, f)
    assert len(cols) > 0.5 * PHYS_W

    assert not result.plan.diffuse and not result.plan.ambient
    want = _expected(p, scene, lambda ang: sampling.lut_scattering(arrays, ang), fill=False)
    err = np.abs(got - want) / (np.abs(want) + 1e-3 / 0.004)
    assert err.max() < 0.004, f"max relative error {err.max():.5f}"


# --- robustness --------------------------------------------------------------------------------


def test_hard_geometry_is_finite(renderer):
    """Strands along the view direction, tangent ∥ light, zero-length segments, one-point and
    all-identical strands, a hairpin, a right-angle turn: every HDR value is finite."""
    eye = np.array([0.0, 0.0, 3.0])
    strands = HARD_STRANDS
    model = HairModel(points=np.concatenate(strands), counts=[len(s) for s in strands])
    scene = _scene("physics_strand", "render.width=64", "render.height=64",
                   "render.shading=lut", "lights[0].direction=[0, 1, 0]",
                   f"camera.eye=[{eye[0]}, {eye[1]}, {eye[2]}]")
    for msaa in (1, 4):
        result = renderer.render_hair(model, scene.with_overrides([f"render.msaa={msaa}"]))
        assert np.isfinite(result.hdr).all()
        assert result.hdr[..., :3].max() > 0  # something was drawn


def test_non_finite_points_are_rejected(renderer):
    model = HairModel(points=[[0, 0, 0], [0, 1, 0]], counts=[2])
    bad = np.array([[0, 0, 0], [np.nan, 1, 0]], dtype=np.float32)
    object.__setattr__(model, "points", bad)  # a HairModel validates; simulate a corrupt one
    with pytest.raises(RenderError, match="not finite"):
        renderer.render_hair(model, _scene("physics_strand", "render.width=32",
                                           "render.height=32", "render.shading=lut"))


def test_camera_change_does_not_rebake(renderer):
    # auto_cull off: the light-direction bound culls TT from one eye and not the other (new
    # constants, a new pipeline), which earlier tests of this module used to have warmed.
    # 3000 strands: what is counted is bakes and pipelines, not the default's 120 000 strands
    scene = _scene("default", "render.width=64", "render.height=64", "render.msaa=1",
                   "effects.auto_cull=false", "hair.strands=3000")
    renderer.render(scene)
    before = gpu.stats.snapshot()
    moved = scene.with_overrides(["camera.eye=[1.0, 0.5, 4.0]"])
    result = renderer.render(moved)
    after = gpu.stats.snapshot()
    assert after["dispatches"] == before["dispatches"] + frame_dispatches(result)  # no bake
    assert after["pipelines_created"] == before["pipelines_created"]
    assert result.timings["bake"] < 50
    # while a material change does bake again
    renderer.render(moved.with_overrides(["material.eta=1.6"]))
    assert gpu.stats.dispatches > after["dispatches"]


def test_plan_is_remembered_per_scene_and_model(renderer):
    """The renderer plans a (scene, drawn model) once (``Renderer._plan``): the same scene
    again renders with the very plan it had; a changed scene, or another model, gets its own
    plan, equal to ``plan_for``'s (a memo keyed on the model alone would serve the first)."""
    scene = _scene("default", "render.width=32", "render.height=32", "render.msaa=1",
                   "hair.strands=100")
    model = renderer.load_hair(scene)
    first = renderer.render_hair(model, scene, hdr=False).plan
    assert renderer.render_hair(model, scene, hdr=False).plan is first
    assert first == plan_for(scene, model)
    unshadowed = scene.with_overrides(["effects.shadows='none'"])
    plan = renderer.render_hair(model, unshadowed, hdr=False).plan
    assert "shadow_depth" in first.passes and "shadow_depth" not in plan.passes
    assert plan == plan_for(unshadowed, model)
    other = renderer.load_hair(scene.with_overrides(["hair.strands=50"]))
    plan = renderer.render_hair(other, scene, hdr=False).plan
    assert plan is not first and plan == plan_for(scene, other)


def test_head_occludes_hair(renderer):
    """Strands behind the head: where the head is, the pixels are the head's; outside it the
    hair shows; without the head the same strands show through. The strands are drawn as
    lines of coverage 1 (``LINE_WIDE``, ``render.primitive=line``): a pixel holds whole
    strand fragments, so the comparison is of shading, not of sub-pixel coverage."""
    xs = np.linspace(-2.0, 2.0, 9)
    strands = [np.stack([xs, np.full_like(xs, y), np.full_like(xs, -1.6)], axis=1)
               for y in np.linspace(-0.6, 0.9, 40)]
    model = HairModel(points=np.concatenate(strands), counts=[len(s) for s in strands],
                      **LINE_WIDE)
    empty = HairModel(points=np.zeros((0, 3)), counts=np.zeros(0, dtype=np.uint32))
    base = _scene("default", "render.width=96", "render.height=96", "render.msaa=1",
                  "render.background=[0, 0, 0]", "render.primitive=line",
                  "effects.shadows=none")  # no cast shadow
    with_hair = renderer.render_hair(model, base)
    head_only = renderer.render_hair(empty, base)
    no_head = renderer.render_hair(model, base.with_overrides(["head.enabled=false"]))
    head_mask = head_only.hdr[..., :3].max(axis=2) > 0
    hair_mask = no_head.hdr[..., :3].max(axis=2) > 0
    behind = head_mask & hair_mask
    assert behind.sum() > 50  # the test set-up really puts hair behind the head
    np.testing.assert_array_equal(with_hair.hdr[behind], head_only.hdr[behind])
    visible = hair_mask & ~head_mask
    assert visible.sum() > 50
    # Where strands overlap, weighted blended OIT averages them with weights of their window
    # depth, and the near/far planes move with the head's bounds: 0.5 % (measured 0.22 % with
    # LINE_WIDE lines).
    np.testing.assert_allclose(with_hair.hdr[visible], no_head.hdr[visible], rtol=0.005)


def test_chunked_draw_matches_single_draw(renderer):
    scene = _scene("default", "render.width=64", "render.height=64", "render.msaa=1",
                   "hair.strands=300")
    whole = renderer.render(scene)
    small = Renderer(max_chunk_bytes=64 * 1024)
    chunked = small.render(scene)
    assert whole.stats["chunks"] == 1 and chunked.stats["chunks"] > 3
    np.testing.assert_array_equal(whole.image, chunked.image)


def test_too_large_models_raise_before_allocating(device):
    model = HairModel(points=np.zeros((64, 3)) + np.arange(64)[:, None], counts=[64])
    scene = _scene("physics_strand", "render.width=32", "render.height=32",
                   "render.shading=lut")
    with pytest.raises(DeviceError, match="renderer's limit"):
        Renderer(max_total_bytes=1000).render_hair(model, scene)
    with pytest.raises(DeviceError, match="strand 0 has 64 points"):
        Renderer(max_chunk_bytes=1000).render_hair(model, scene)


def test_rgba32float_linear_needs_feature(renderer, monkeypatch):
    monkeypatch.setattr(gpu, "features", lambda: frozenset())
    scene = _scene("physics_strand", "render.width=32", "render.height=32",
                   "render.shading=lut", "render.lut_format=rgba32float")
    with pytest.raises(DeviceError, match="float32-filterable"):
        renderer.render(scene)


def test_tonemap_applies_exposure_and_srgb(renderer):
    scene = _scene("default", "render.width=64", "render.height=64", "render.msaa=1",
                   "hair.strands=3000")
    a = renderer.render(scene)
    b = renderer.render(scene.with_overrides(["render.exposure=1.0"]))
    np.testing.assert_array_equal(a.hdr, b.hdr)  # hdr is before exposure
    for res, scale in ((a, 1.0), (b, 2.0)):
        x = np.clip(res.hdr[..., :3] * scale, 0, 1)
        srgb = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
        assert np.abs(np.round(srgb * 255) - res.image[..., :3]).max() <= 1
    assert (res.image[..., 3] == 255).all()


def test_flat_shading_is_diffuse_colour(renderer):
    from marschner_wgpu.plan import build_plan

    # physics_strand draws lines; LINE_WIDE: each line fragment covers its pixel (coverage 1)
    scene = _scene("physics_strand", "render.width=32", "render.height=32")
    model = HairModel(points=[[-0.5, 0.01, 0], [0.5, 0.01, 0]], counts=[2], **LINE_WIDE)
    res = renderer.render_hair(model, scene, plan=build_plan(scene, shading="flat"))
    drawn = res.hdr[..., :3].max(axis=2) > 0
    assert drawn.sum() > 5
    want = np.broadcast_to(np.asarray(scene.material.diffuse_color), (drawn.sum(), 3))
    # one f16 step (lavapipe rounds f32 → f16 toward zero: 0.15 → 0.14990)
    np.testing.assert_allclose(res.hdr[drawn][:, :3], want, rtol=2**-10)


def test_result_save_and_repr_png(renderer, tmp_path):
    import imageio.v3 as iio

    # 300 strands: what is checked is the file and the PNG repr, not the default's 120 000
    res = renderer.render(_scene("default", "render.width=32", "render.height=32",
                                 "hair.strands=300"))
    path = res.save(tmp_path / "x.png")
    np.testing.assert_array_equal(iio.imread(path), res.image)
    assert res._repr_png_().startswith(b"\x89PNG")
    assert set(res.timings) >= {"load", "bake", "encode", "gpu"}


def test_render_scene_default(device):
    from marschner_wgpu.render import render_scene

    # the bundled default scene, drawing 300 of its strands (what is checked is the path)
    res = render_scene(overrides=["render.width=32", "render.height=32", "hair.strands=300"])
    assert res.image.shape == (32, 32, 4)
    assert res.scene.hair.style == "long_straight" and res.stats["strands"] == 300


# --- CLI --------------------------------------------------------------------------------------


def test_cli_render_png_and_hdr(device, tmp_path, capsys):
    import imageio.v3 as iio

    from marschner_wgpu.cli import main

    png, npy = tmp_path / "o.png", tmp_path / "o.npy"
    rc = main(["render", "--set", "render.width=48", "--set", "render.height=32",
               "--set", "hair.strands=300", "-o", str(png), "--hdr", str(npy)])
    assert rc == 0
    assert iio.imread(png).shape == (32, 48, 4)
    hdr = np.load(npy)
    assert hdr.shape == (32, 48, 4) and hdr.dtype == np.float32 and np.isfinite(hdr).all()


def test_cli_turntable_gif(device, tmp_path, capsys):
    import imageio.v3 as iio

    from marschner_wgpu.cli import main

    gif = tmp_path / "t.gif"
    assert main(["render", "--set", "render.width=32", "--set", "render.height=32",
                 "--set", "hair.strands=2000", "--turntable", "3", "-o", str(gif)]) == 0
    assert iio.imread(gif).shape[0] == 3
    captured = capsys.readouterr()  # stderr is no terminal here: no progress line (issue 14)
    assert "(3 frames)" in captured.out and captured.err == ""


def test_cli_turntable_eyes_rotate_about_up():
    from marschner_wgpu.scene.camera import turntable_eyes

    eyes = np.array(turntable_eyes((0, 1, 2), (0, 1, 0), (0, 1, 0), 4))
    np.testing.assert_allclose(eyes, [[0, 1, 2], [2, 1, 0], [0, 1, -2], [-2, 1, 0]], atol=1e-12)


@pytest.mark.parametrize("args", [["--set", "render.msaa=3"], ["--set", "nope.key=1"],
                                  ["--turntable", "2", "-o", "x.png"]])
def test_cli_bad_input_exits_2(device, tmp_path, capsys, args, monkeypatch):
    from marschner_wgpu.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["render", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("marschner-wgpu: error:")

