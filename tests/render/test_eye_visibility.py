"""Visibility from the eye (plan.visibility, wgsl/mw_visibility.wgsl, passes.oit): the float64
twin's composite against the exact front-to-back one, the GPU's pixel against the twin for
layered strands, the plan's passes and reasons, and the guards at their edges."""

from __future__ import annotations

import math

import numpy as np
import pytest

from marschner_wgpu.hair import HairModel
from marschner_wgpu.model import visibility as vis
from marschner_wgpu.plan import build_plan
from marschner_wgpu.scene import load_scene

from tests.support.probe import cols, probe

SIZE = 64
LAYERS = 8


def _exact(colors, alphas):
    """Front-to-back 'over' of layers sorted front first, over black."""
    out, t = np.zeros(3), 1.0
    for c, a in zip(colors, alphas, strict=True):
        out += t * a * np.asarray(c, dtype=np.float64)
        t *= 1.0 - a
    return out


# --- the float64 twin ---------------------------------------------------------------------


def test_layers_two_planes_apart_composite_exactly():
    """Layers just over 2Δ apart: every fragment reads exactly the optical depth of the layers
    in front (the half-plane offset lands between two planes holding the same sum), so the
    composite is the exact front-to-back one."""
    d = 0.01
    colors = [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 1)]
    alphas = [0.5, 0.3, 0.8, 0.6]
    depths = [0.2 + 2.05 * d * i for i in range(4)]  # just over 2Δ: no plane on a layer
    got = vis.eye_composite(colors, depths, alphas, LAYERS, d)
    np.testing.assert_allclose(got, _exact(colors, alphas), rtol=1e-12, atol=1e-15)


def test_a_dense_stack_gives_the_front_layer_nearly_its_exact_share():
    """Ten layers of α = 0.5 within 0.1 (a dense pixel), only the front one lit: the eye
    weight gives it nearly its exact share, 0.5 (what [MB13]'s depth weight spreads over the
    hidden layers: the GPU test below)."""
    colors = [(1, 1, 1)] + [(0, 0, 0)] * 9
    alphas = [0.5] * 10
    depths = np.linspace(0.3, 0.4, 10)
    exact = _exact(colors, alphas)[0]
    eye = vis.eye_composite(colors, depths, alphas, LAYERS, 0.1 / LAYERS)[0]
    assert exact == pytest.approx(0.5)
    assert abs(eye - exact) < 0.1 * exact   # nearly the exact share


def test_visibility_constants_are_the_same_in_wgsl_and_python():
    """Each guard of mw_visibility.wgsl is named once per language and held equal here; the
    eye planes have their own receiver offset (½ of a plane, as the shadow maps')."""
    from marschner_wgpu.plan.shadows import RECEIVER_OFFSET
    from marschner_wgpu.wgsl.layout import const_value

    f = "mw_visibility.wgsl"
    assert const_value("MW_EYE_ALPHA_MAX", f) == vis.ALPHA_MAX
    assert const_value("MW_EYE_VISIBLE_MIN", f) == vis.VISIBLE_MIN
    assert const_value("MW_EYE_CUT_DEPTH", f) == pytest.approx(vis.CUT_DEPTH, rel=1e-15)
    assert vis.RECEIVER_OFFSET == const_value("MW_EYE_RECEIVER_OFFSET", f) == 0.5
    assert RECEIVER_OFFSET == const_value("MW_SHADOW_RECEIVER_OFFSET", "mw_shadow.wgsl")


def test_alpha_guard_at_its_edge():
    """ALPHA_MAX: a fully covering fragment counts as τ = −ln(1e-3), finite."""
    assert vis.eye_optical_depth(1.0) == pytest.approx(-math.log(1 - vis.ALPHA_MAX))
    assert vis.eye_optical_depth(vis.ALPHA_MAX) == vis.eye_optical_depth(1.0)
    assert vis.eye_optical_depth(-0.5) == 0.0
    assert np.isfinite(vis.eye_optical_depth(np.array([0.0, 0.5, 1.0, 2.0]))).all()


def test_cut_is_where_visibility_falls_below_its_minimum():
    """eye_cut: every fragment behind the cut has V ≤ VISIBLE_MIN, one just in front more."""
    d = 0.01
    depths = 0.1 + d * np.arange(12)
    planes = vis.eye_planes(depths, np.full(12, 0.6), LAYERS, d)
    cut = vis.eye_cut(planes, float(depths[0]), d)
    assert cut is not None
    behind = vis.eye_visibility(planes, depths[0], np.array([cut, cut + 0.03]), d)
    assert (behind <= vis.VISIBLE_MIN * (1 + 1e-12)).all()
    before = vis.eye_visibility(planes, depths[0], np.array([cut - d]), d)
    assert before[0] > vis.VISIBLE_MIN
    assert vis.eye_cut(np.full(LAYERS, 0.1), 0.0, d) is None
    assert vis.CUT_DEPTH == pytest.approx(-math.log(vis.VISIBLE_MIN))


def test_wgsl_twin_optical_depth_and_depth_mapping(device):
    """mw_eye_optical_depth and the window-depth ↔ ℓ mapping against the twin, at the alpha
    guard's edge too."""
    a = np.array([0.0, 0.25, 0.5, 0.9, 0.999, 1.0, 1.5, -0.1])
    got = probe("o[0] = vec4f(mw_eye_optical_depth(a.x), 0.0, 0.0, 0.0);", cols(a),
                requires="mw_visibility.wgsl")[:, 0, 0]
    np.testing.assert_allclose(got, vis.eye_optical_depth(a), rtol=2e-6, atol=2e-6)
    near, far = 2.5, 7.0
    body = f"""
        var v: MwEyeVisibility;
        v.near = {near};
        v.inv_range = {1.0 / (far - near)};
        v.depth_a = {near * far / (near - far)};
        v.depth_b = {far / (far - near)};
        let d = mw_eye_window_of_depth(v, a.x);
        o[0] = vec4f(d, mw_eye_depth_of_window(v, d), 0.0, 0.0);"""
    ell = np.linspace(0.0, 1.0, 11)
    out = probe(body, cols(ell), requires="mw_visibility.wgsl")[:, 0]
    w = near + ell * (far - near)
    want_d = (near * far / (near - far)) / w + far / (far - near)
    np.testing.assert_allclose(out[:, 0], want_d, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(out[:, 1], ell, atol=2e-5)


# --- the plan -------------------------------------------------------------------------------


def _scene(*overrides: str):
    from marschner_wgpu.scene import assets_dir

    return load_scene(assets_dir() / "scenes" / "physics_strand.toml", overrides=[
        f"render.width={SIZE}", f"render.height={SIZE}", "render.msaa=1",
        "render.background=[0.0, 0.0, 0.0]", *overrides])


@pytest.mark.parametrize(("raster", "build"), [
    ("auto", ("eye_splat", "eye_resolve")), ("compute", ("eye_splat", "eye_resolve")),
    ("lines", ("eye_depth", "eye_opacity"))])
def test_plan_runs_the_eye_passes_with_a_reason(raster, build):
    p = build_plan(_scene(f"effects.eye_raster='{raster}'"))
    assert p.primitive == "line"
    i = p.passes.index("hair_oit")
    assert p.passes[i - 3:i] == (*build, "eye_cut")
    d = {x.effect: x for x in p.decisions}["visibility from the eye"]
    assert d.enabled and "2^-10" in d.reason and f"eye_raster = '{raster}'" in d.reason
    assert all(name in d.reason for name in build)
    assert p.constants["hair_oit"]["MW_EYE_VISIBILITY"] is True
    assert p.constants[build[1]]["MW_EYE_LAYERS"] == LAYERS
    if raster == "lines":  # the eye passes' vertex stage is the transform alone
        assert p.constants["eye_depth"]["MW_SMOOTH_PER_VERTEX"] is False
        assert p.constants["eye_opacity"]["MW_PER_VERTEX"] is False
    else:
        assert p.constants["eye_splat"] == p.constants["eye_resolve"] == {
            "MW_EYE_LAYERS": LAYERS}
    off = build_plan(_scene("effects.visibility='weighted'", f"effects.eye_raster='{raster}'"))
    assert not {*build, "eye_cut"} & set(off.passes)
    assert "MW_EYE_VISIBILITY" not in off.constants["hair_oit"]
    assert "'weighted'" in {x.effect: x for x in off.decisions}["visibility from the eye"].reason


def test_ribbons_and_oversized_targets_rasterise_the_eye_planes():
    """"auto" falls back to the rasterised passes, with the reason, where the splat does not
    apply (ribbons: several pixels of a column each with its own coverage) or does not fit
    (slices beyond WebGPU's default 128 MiB storage binding: 4096² × 8 × 4 bytes = 512 MiB);
    "compute" there is an error naming what to change, raised by build_plan (before any GPU
    work)."""
    from marschner_wgpu.errors import SceneError
    from marschner_wgpu.plan.shadows import SLICE_BINDING_LIMIT
    from marschner_wgpu.plan.visibility import eye_slice_bytes

    ribbon = build_plan(_scene("render.primitive='ribbon'"))
    assert "eye_depth" in ribbon.passes and "eye_splat" not in ribbon.passes
    assert "as the strands are ribbons" in {
        x.effect: x for x in ribbon.decisions}["visibility from the eye"].reason
    with pytest.raises(SceneError, match="eye_raster = 'compute'.*ribbons"):
        build_plan(_scene("render.primitive='ribbon'", "effects.eye_raster='compute'"))
    assert eye_slice_bytes(4096, 4096, LAYERS) > SLICE_BINDING_LIMIT
    assert eye_slice_bytes(2048, 2048, LAYERS) == SLICE_BINDING_LIMIT  # at the edge: fits
    big = ("render.width=4096", "render.height=4096", "render.primitive='line'")
    p = build_plan(_scene(*big))
    assert "eye_opacity" in p.passes and "exceed WebGPU's default 128 MiB" in {
        x.effect: x for x in p.decisions}["visibility from the eye"].reason
    with pytest.raises(SceneError, match="512.0 MiB, more than the 128 MiB"):
        build_plan(_scene(*big, "effects.eye_raster='compute'"))
    edge = build_plan(_scene("render.width=2048", "render.height=2048",
                             "render.primitive='line'", "effects.eye_raster='compute'"))
    assert "eye_splat" in edge.passes


def test_bad_visibility_values_are_refused():
    from marschner_wgpu.errors import SceneError

    with pytest.raises(SceneError, match="visibility"):
        _scene("effects.visibility='sorted'")
    with pytest.raises(SceneError, match="visibility_depth"):
        _scene("effects.visibility_depth=0")
    with pytest.raises(SceneError, match="eye_raster"):
        _scene("effects.eye_raster='splat'")


# --- the GPU against the twin -----------------------------------------------------------------


def _sheets(depth_gap: float, y: float = 0.0):
    """Three wide strands along x, one behind the other (z = 0, −gap, −2 gap), red, green and
    blue, each covering the middle rows fully: a pixel there holds three fragments. ``y``:
    their height (a row centre for line strands, :data:`LINE_ROW_Y`)."""
    x = np.linspace(-0.8, 0.8, 9)
    strands, colors = [], []
    for i, c in enumerate([(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)]):
        strands.append(np.stack([x, np.full_like(x, y), np.full_like(x, -depth_gap * i)], 1))
        colors.append(np.tile(c, (len(x), 1)))
    return HairModel(points=np.concatenate(strands), counts=[len(x)] * 3,
                     colors=np.concatenate(colors), default_thickness=0.3, taper=0.0)


#: World height that the physics-strand camera (eye at z = 3, fov 30°) puts half a pixel
#: below the centre of the 64² target: the centre of row 32 for strands 3–3.1 units away
#: (within 1/60 px of it), so each line strand lights one pixel per column there.
LINE_ROW_Y = -0.5 * 3.05 * math.tan(math.radians(15.0)) / (SIZE / 2)


def _flat_plan(scene):
    return build_plan(scene, shading="flat", strand_alpha_min=1.0)


@pytest.mark.parametrize(("primitive", "raster"), [
    ("ribbon", "lines"), ("line", "lines"), ("line", "compute")])
@pytest.mark.parametrize("alpha", [0.5, 0.8])
def test_layered_strands_composite_front_to_back(renderer, alpha, primitive, raster):
    """Three half-transparent strands 2.2 planes apart (gap 0.05, Δ = 0.18/8), each covering
    its pixels fully: those pixels are the exact front-to-back composite (red in front), which
    [MB13]'s depth weight does not give, whether the eye planes are rasterised or splatted in
    compute. Ribbons: the middle rows; lines: the row they run along (coverage capped at 1).
    Tolerance 2e-3: f16 targets (accumulation, planes) and flat colours."""
    model = _sheets(0.05, y=LINE_ROW_Y if primitive == "line" else 0.0)
    scene = _scene(f"material.opacity={alpha}", "material.diffuse_color=[1.0, 1.0, 1.0]",
                   f"render.primitive='{primitive}'", "effects.visibility_depth=0.18",
                   f"effects.eye_raster='{raster}'")
    # flat shading (diffuse_color · c): the strand colours themselves
    res = renderer.render_hair(model, scene, plan=_flat_plan(scene))
    assert ("eye_splat" if raster == "compute" else "eye_opacity") in res.plan.passes
    rows = slice(SIZE // 2 - 2, SIZE // 2 + 2) if primitive == "ribbon" else slice(
        SIZE // 2, SIZE // 2 + 1)
    mid = res.hdr[rows, SIZE // 4:3 * SIZE // 4, :3].reshape(-1, 3)
    want = _exact([(1, 0, 0), (0, 1, 0), (0, 0, 1)], [alpha] * 3)
    np.testing.assert_allclose(mid, np.broadcast_to(want, mid.shape), atol=2e-3)
    wscene = scene.with_overrides(["effects.visibility='weighted'"])
    weighted = renderer.render_hair(model, wscene, plan=_flat_plan(wscene))
    wmid = weighted.hdr[SIZE // 2, SIZE // 2, :3]
    assert np.abs(wmid - want).max() > 0.02  # [MB13]'s weight shares it otherwise


#: The eye splat against the rasterised eye passes (test below): mean FLIP of the frames,
#: the image means, and the planes' sums (the same expected optical depth per pixel row).
EYE_SPLAT_FLIP_MAX, EYE_SPLAT_MEAN_RTOL, EYE_SPLAT_TAU_RTOL = 0.01, 0.01, 0.03


def test_the_eye_splat_and_the_lines_shade_the_same(renderer):
    """The eye planes splatted in compute (``effects.eye_raster = "auto"``) and rasterised:
    the same frame up to the pixel pattern (lavapipe's rectangular lines light one or two
    pixels per column, of which the nearest keeps the coverage; the splat adds to that one
    directly). The default scene's style at 3000 strands, 128², dual scattering and deep
    shadows. The last plane (all the hair within K·Δ of each pixel's first depth), summed over
    the image: the same optical depth within 3 %."""
    from marschner_wgpu import gpu
    from marschner_wgpu.scene import default_scene_path
    from marschner_wgpu.testing import compare_images

    scene = load_scene(default_scene_path(), overrides=[
        "hair.strands=3000", "render.width=128", "render.height=128", "render.msaa=1",
        "effects.shadow_resolution=256"])
    model = renderer.load_hair(scene)
    tau = []
    for raster in ("auto", "lines"):
        res = renderer.render_hair(model, scene.with_overrides([
            f"effects.eye_raster='{raster}'"]))
        # read now: the next frame of this size reuses the texture
        tau.append(gpu.read_texture(res.outputs["eye_planes"])[LAYERS // 4 - 1, :, :, 3]
                   .astype(np.float64))
        if raster == "auto":
            splat = res
        else:
            lines = res
    assert "eye_splat" in splat.plan.passes and "eye_opacity" in lines.plan.passes
    c = compare_images(lines.image, splat.image)
    assert c.mean_flip <= EYE_SPLAT_FLIP_MAX, c
    np.testing.assert_allclose(splat.hdr[..., :3].mean(axis=(0, 1)),
                               lines.hdr[..., :3].mean(axis=(0, 1)), rtol=EYE_SPLAT_MEAN_RTOL)
    assert tau[1].sum() > 100.0  # the hair is there
    assert tau[0].sum() == pytest.approx(tau[1].sum(), rel=EYE_SPLAT_TAU_RTOL)
