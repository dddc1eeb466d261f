"""Self-shadowing (marschner_wgpu.shadows, wgsl/mw_shadow.wgsl): a known answer for both
modes, the plan's passes and constants, draw counts, finiteness and goldens.

Known answer: a target strand lies directly below a uniform stack of n layers of strands of
known radius r (five parallel strands per layer, one per light-space texel row, exactly on the
rows' centres, so every texel around the target holds n fragments and the filtered lookup is
exact) lit from straight above. Each fragment covers c = min(1, 2r/s) of its texel (s the
texel's world size; the strands run along a texel axis), so the model (mw_shadow.wgsl)
predicts that the light's direct term on the target is multiplied by T = exp(−κ·Σ α·c) =
exp(−κ·n·α·c), α the strands' opacity, κ = 1 unless the scene sets effects.shadow_kappa.
Kajiya–Kay shading without ambient: the pixel is k_d·cos θ_i·diffuse_color·E, all direct, so
shadowed / unshadowed = T. Renders ≤ 128², shadow maps 128².
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from marschner_wgpu import gpu
from marschner_wgpu.hair import HairModel
from marschner_wgpu.hair.model import DEFAULT_RADIUS
from marschner_wgpu.plan import build_plan
from marschner_wgpu.plan.shadows import light_frame, strand_alpha
from marschner_wgpu.scene import load_scene

SIZE = 96
MAP = 128
#: Coverage of one strand fragment in the known-answer stack: 2r/s.
COVERAGE = 0.3


#: One directional light straight above, in place of the default scene's key and rim lights:
#: the known answers are for one light whose shadow the test's layers cast.
LIGHT_ABOVE = "lights=[{type='directional', direction=[0.0, 1.0, 0.0], intensity=2.0}]"


def _scene(*overrides: str):
    from marschner_wgpu.scene import assets_dir

    return load_scene(assets_dir() / "scenes" / "default.toml", overrides=[
        f"render.width={SIZE}", f"render.height={SIZE}", *overrides])


def _frame():
    return light_frame([0.0, 1.0, 0.0], np.full(3, -1.0), np.full(3, 1.0))


def _layered_model(n: int, target_y: float = 0.0, spacing: float = 0.02,
                   rows: tuple[int, ...] = (-2, -1, 0, 1, 2),
                   target_row: float = 0.5) -> HairModel:
    """Anchors fixing the bounds to [−1, 1]³, n layers of strands at y = 0.5 + spacing·m on
    the centres of light-space rows j_c + ``rows``, and the target strand at y = target_y at
    texel coordinate j_c + ``target_row`` (0.5: row j_c's centre); every strand runs along x,
    of radius COVERAGE·s/2."""
    anchors = [np.array([[-1.0, -1.0, -1.0], [-0.95, -1.0, -1.0]]),
               np.array([[1.0, 1.0, 1.0], [0.95, 1.0, 1.0]])]
    frame = _frame()
    m = frame.view_proj
    assert np.allclose(frame.up, [0, 0, 1]), "the test assumes the light's v axis is world z"

    def row_z(j: float) -> float:  # world z of light-space texel coordinate j + 0.5
        y_clip = 1.0 - 2.0 * (j + 0.5) / MAP
        return (y_clip - m[1, 3]) / m[1, 2]

    jc = MAP // 2
    strands = list(anchors)
    x = np.linspace(-0.4, 0.4, 9)
    for layer in range(n):
        for j in (jc + r for r in rows):
            strands.append(np.stack([x, np.full_like(x, 0.5 + spacing * layer),
                                     np.full_like(x, row_z(j))], axis=1))
    xt = np.linspace(-0.3, 0.3, 7)
    strands.append(np.stack([xt, np.full_like(xt, target_y),
                             np.full_like(xt, row_z(jc + target_row - 0.5))], axis=1))
    return HairModel(points=np.concatenate(strands).astype(np.float32),
                     counts=[len(s) for s in strands],
                     taper=0.0, default_thickness=COVERAGE * frame.texel_size(MAP))


def _sheet_scene(mode: str, opacity: float = 1.0, kappa: float = 1.0, *extra: str):
    """``mode``: a shadow mode, or "deep lines" (the deep maps rasterised, not splatted)."""
    mode, *raster = mode.split()
    # render.primitive=line: one fragment per pixel along each strand, weighted by its
    # coverage (2r over the pixel's size, ≈ 0.3–0.65 px here, the same in both renders of a
    # ratio), and the strands do not overlap on screen. effects.diffuse=true: Kajiya–Kay
    # shading is the diffuse filler alone (off by default since issue 16).
    return _scene("render.shading=kajiya-kay", "effects.diffuse=true", "render.msaa=1",
                  "head.enabled=false", "render.primitive=line",
                  "effects.ambient=false", "render.background=[0, 0, 0]",
                  "camera.eye=[0, 0, 3]", "camera.target=[0, 0, 0]", "camera.fov_deg=20",
                  LIGHT_ABOVE,
                  f"effects.shadows={mode}", f"effects.shadow_resolution={MAP}",
                  f"effects.shadow_kappa={kappa}", f"material.opacity={opacity}",
                  *(f"effects.shadow_raster={r}" for r in raster), *extra)


def _target_pixels(hdr: np.ndarray) -> np.ndarray:
    band = hdr[SIZE // 2 - 3:SIZE // 2 + 3, :, :3]  # the target's rows (y = 0 on screen centre)
    return band[band.max(axis=2) > 1e-3]


# Tolerance: 1 % relative. Error sources: rgba16float HDR values (≈5e-4 relative, in both
# renders), f32 exp, and f16 opacity planes (α·c = 0.3·α is not exact in f16: ≤ 2.5e-4 relative
# per fragment, and of n·α·c ≤ 0.9 in T). Measured on lavapipe: below 1e-3 for every case.
KNOWN_ANSWER_RTOL = 0.01


@pytest.mark.parametrize("mode", ["opacity", "deep lines", "deep"])
@pytest.mark.parametrize(("n", "alpha", "kappa"), [(1, 1.0, 1.0), (3, 1.0, 1.0), (2, 0.5, 1.0),
                                                   (3, 1.0, 0.5)])
def test_known_answer_transmittance(renderer, mode, n, alpha, kappa):
    """Every way of drawing the maps: opacity maps, deep maps rasterised (lines) and splatted
    (compute, the default): each gives the stack's exp(−κ·n·α·c)."""
    model = _layered_model(n)
    lit = renderer.render_hair(model, _sheet_scene("none", alpha))
    shadowed = renderer.render_hair(model, _sheet_scene(mode, alpha, kappa))
    passes = shadowed.plan.passes
    assert ("shadow_depth" in passes) == mode.startswith("deep")
    assert ("shadow_splat" in passes) == (mode == "deep") != ("shadow_opacity" in passes)
    a, b = _target_pixels(lit.hdr), _target_pixels(shadowed.hdr)
    assert len(a) > 0.3 * SIZE and len(a) == len(b)  # the target spans a third of the row
    want = math.exp(-kappa * n * alpha * COVERAGE)
    ratio = b.sum(axis=0) / a.sum(axis=0)
    np.testing.assert_allclose(ratio, want, rtol=KNOWN_ANSWER_RTOL)
    # pixel by pixel as well (the layer is uniform along the target)
    np.testing.assert_allclose(b, a * want, rtol=KNOWN_ANSWER_RTOL, atol=2e-3)


@pytest.mark.parametrize("mode", ["deep lines", "deep"])
def test_deep_filter_averages_the_transmittance_at_a_shadow_edge(renderer, mode):
    """A target just past the edge of a shadow: three layers over rows ≤ j_c, the target at
    texel coordinate j_c + 1.02, so its 2×2 footprint weighs row j_c (behind the layers) 0.48
    and row j_c + 1 (lit) 0.52. The deep filter averages transmittance, 0.48·exp(−3c) +
    0.52, not the strand count (exp(−0.48·3c), 10 % darker; docs/shadows.md, "Filtering the
    transmittance")."""
    model = _layered_model(3, rows=(-2, -1, 0), target_row=1.02)
    lit = renderer.render_hair(model, _sheet_scene("none"))
    shadowed = renderer.render_hair(model, _sheet_scene(mode))
    a, b = _target_pixels(lit.hdr), _target_pixels(shadowed.hdr)
    assert len(a) > 0.3 * SIZE and len(a) == len(b)
    ratio = b.sum(axis=0) / a.sum(axis=0)
    dark = math.exp(-3 * COVERAGE)
    np.testing.assert_allclose(ratio, 0.48 * dark + 0.52, rtol=KNOWN_ANSWER_RTOL)
    assert (ratio > 1.05 * math.exp(-0.48 * 3 * COVERAGE)).all()   # not the count's average


@pytest.mark.parametrize("mode", ["deep lines", "deep"])
@pytest.mark.parametrize(("span", "growth", "counted"), [(0.25, 1.0, 3), (2.5, 1.35, 4)])
def test_growing_planes_reach_hair_far_behind_the_first(renderer, mode, span, growth, counted):
    """Four layers 0.1 apart over a target 0.8 below the first: even planes over 0.25 (the
    default) count the three layers within 0.25 of z₀ and drop the fourth (hair past the
    last plane adds to none); planes whose spacing grows by 1.35 over 2.5 count all four,
    through the splat and the rasterised maps alike."""
    model = _layered_model(4, spacing=0.1)
    lit = renderer.render_hair(model, _sheet_scene("none"))
    shadowed = renderer.render_hair(model, _sheet_scene(
        mode, 1.0, 1.0, f"effects.shadow_deep_depth={span}",
        f"effects.shadow_deep_growth={growth}"))
    a, b = _target_pixels(lit.hdr), _target_pixels(shadowed.hdr)
    assert len(a) > 0.3 * SIZE and len(a) == len(b)
    ratio = b.sum(axis=0) / a.sum(axis=0)
    np.testing.assert_allclose(ratio, math.exp(-counted * COVERAGE), rtol=KNOWN_ANSWER_RTOL)


def test_device_line_rule(device):
    """The shadow pass measures how this device rasterises 1-px lines (fragments per texel of
    a 45° line: √2 rectangular, 1 diamond-exit); Mesa lavapipe draws rectangular lines."""
    from marschner_wgpu.passes import ShadowMapPass

    rule = ShadowMapPass().line_rule()
    assert rule in (0, 1)
    if gpu.is_lavapipe():
        assert rule == 1


#: Σ O over the map against Σ 2r·L⊥/s² (L⊥ the length across the light): each strand's two
#: ends lose up to half a fragment each (a line's last texel is not drawn), ≈ 1 of 50 per
#: strand here; measured on lavapipe 0.972–0.996.
AREA_RTOL = 0.04


@pytest.mark.parametrize("mode", ["opacity", "deep"])
@pytest.mark.parametrize("angle_deg", [0.0, 30.0, 43.0, 60.0, 90.0])
def test_shadow_map_holds_each_strands_projected_area(renderer, angle_deg, mode):
    """Eight strands across the light at angle_deg to the light-space u axis: the last plane,
    summed over the map, is the strands' projected area in texels, 2r·L/s² (the coverage
    corrects for the rasteriser's fragments per unit length at every angle). The strands sit
    at sub-texel offsets k/8: a rectangular-line rasteriser draws a 45° line through texel
    corners with one fragment per major-axis texel and one half a texel off with two, so
    only the mean over offsets is the length. Hair has random offsets; a strand at 43°
    drifts through them along its length (at exactly 45°, eight offsets measured 1.065).
    ``deep``: the deep maps' compute splat (effects.shadow_raster = "auto"), one sample per
    major-axis column at line rule 0, the same area (the strands lie in the first plane)."""
    frame = _frame()
    s = frame.texel_size(MAP)
    a = math.radians(angle_deg)
    d = math.cos(a) * frame.right + math.sin(a) * frame.up
    t = np.linspace(-0.4, 0.4, 17)[:, None]
    strands = [np.array([[-1.0, -1.0, -1.0], [-1.0, -1.0, -0.999]]),
               np.array([[1.0, 1.0, 1.0], [1.0, 1.0, 0.999]])]  # anchors, along the light's v
    step = (frame.up if abs(math.cos(a)) >= abs(math.sin(a)) - 1e-9 else frame.right)
    strands += [(k - 3.5) * (6.0 + 1.0 / 8.0) * s * step + t * d + [0.0, 0.3, 0.0]
                for k in range(8)]
    radius = 0.05 * s
    model = HairModel(points=np.concatenate(strands).astype(np.float32),
                      counts=[len(x) for x in strands], taper=0.0, default_thickness=2 * radius)
    res = renderer.render_hair(model, _sheet_scene(mode))
    assert ("shadow_splat" in res.plan.passes) == (mode == "deep")
    maps, _ = res.outputs["shadow_maps"]
    last = gpu.read_texture(maps)[3, :, :, 3].astype(np.float64)  # plane 16: every fragment
    drawn = sum(np.linalg.norm(np.diff(x, axis=0), axis=1).sum() for x in strands[2:])
    want = 2.0 * radius * drawn / s**2
    got = last[4:-4, 4:-4].sum()  # without the anchors in the corners
    np.testing.assert_allclose(got, want, rtol=AREA_RTOL)


@pytest.mark.parametrize("mode", ["opacity", "deep"])
@pytest.mark.parametrize("step", [2, 4])
def test_strand_step_draws_every_kth_strand_k_times(renderer, step, mode):
    """effects.shadow_strand_step = k: the shadow pass draws strands 0, k, 2k, … of the
    model, each adding k·α·c, and no other strand: eight strands (model indices 2 … 9, after
    the two anchors) on separate light-space rows, each row's plane-16 sum against the same
    row at k = 1 is k for a drawn strand and 0 for a skipped one (f16 planes: 1e-3)."""
    frame = _frame()
    m = frame.view_proj
    anchors = [np.array([[-1.0, -1.0, -1.0], [-0.95, -1.0, -1.0]]),
               np.array([[1.0, 1.0, 1.0], [0.95, 1.0, 1.0]])]
    rows = [MAP // 2 - 28 + 8 * j for j in range(8)]
    x = np.linspace(-0.4, 0.4, 9)
    strands = anchors + [np.stack([x, np.full_like(x, 0.5), np.full_like(
        x, (1.0 - 2.0 * (j + 0.5) / MAP - m[1, 3]) / m[1, 2])], axis=1) for j in rows]
    model = HairModel(points=np.concatenate(strands).astype(np.float32),
                      counts=[len(x) for x in strands], taper=0.0,
                      default_thickness=COVERAGE * frame.texel_size(MAP))

    def row_sums(k: int) -> np.ndarray:
        scene = _sheet_scene(mode).with_overrides([f"effects.shadow_strand_step={k}"])
        maps, _ = renderer.render_hair(model, scene).outputs["shadow_maps"]
        last = gpu.read_texture(maps)[3, :, :, 3].astype(np.float64)
        return np.array([last[j - 2:j + 3, 8:-8].sum() for j in rows])

    full, stepped = row_sums(1), row_sums(step)
    assert (full > 1.0).all()
    want = np.array([step if (2 + j) % step == 0 else 0 for j in range(8)], dtype=np.float64)
    np.testing.assert_allclose(stepped / full, want, rtol=1e-3, atol=1e-6)


def test_strand_weight_below_its_floor_counts_each_strand_once(renderer, monkeypatch):
    """The edge of MW_SHADOW_STRAND_WEIGHT_MIN: a record whose strand_weight is 0 (a host
    leaving the former padding float zero) gives the planes of strand_weight 1, bit for
    bit, not empty ones."""
    from marschner_wgpu.passes import shadow_maps
    from marschner_wgpu.wgsl.layout import const_value

    assert const_value("MW_SHADOW_STRAND_WEIGHT_MIN", "mw_shadow.wgsl") == 1.0
    model = _layered_model(2)
    scene = _sheet_scene("opacity")

    def planes() -> np.ndarray:
        maps, _ = renderer.render_hair(model, scene).outputs["shadow_maps"]
        return gpu.read_texture(maps)

    once = planes()
    records = shadow_maps.shadow_light_records

    def zero_weight(*args, **kwargs):
        out = records(*args, **kwargs)
        out["strand_weight"] = 0.0
        return out

    monkeypatch.setattr(shadow_maps, "shadow_light_records", zero_weight)
    assert once.max() > 0.0 and np.array_equal(planes(), once)


def _without_cut(plan):
    import dataclasses

    return dataclasses.replace(plan, passes=tuple(p for p in plan.passes if p != "shadow_cut"))


@pytest.mark.parametrize(("head", "growth"), [(True, 1.0), (False, 1.0), (True, 1.35)])
def test_depth_cut_changes_no_pixel(renderer, monkeypatch, head, growth):
    """The deep maps' depth cut (shadow_cut) only skips hair that adds to no plane a receiver
    reads: the frame with it is the frame without it, bit for bit (hair and head receivers,
    two lights, dual scattering; even planes, and planes growing by 1.35 over 2.5). Planted
    cuts one step too tight change it, so the test sees the cut: the last plane dropped
    (K − 1 planes kept; even planes), or no spacing kept behind the head
    (MW_SHADOW_CUT_HEAD_PLANES = 0: receivers just in front of it lose hair they read)."""
    from marschner_wgpu import wgsl
    from marschner_wgpu.render import plan_for

    span = "effects.shadow_deep_depth=2.5" if growth > 1.0 else "effects.shadow_deep_depth=0.25"
    scene = _scene("hair.strands=3000", "effects.shadow_resolution=256", "render.msaa=1",
                   f"head.enabled={str(head).lower()}", "effects.shadow_raster=lines",
                   span, f"effects.shadow_deep_growth={growth}")
    model = renderer.load_hair(scene)
    plan = plan_for(scene, model)
    assert "shadow_cut" in plan.passes
    cut = renderer.render_hair(model, scene, plan=plan).hdr
    full = renderer.render_hair(model, scene, plan=_without_cut(plan)).hdr
    assert np.isfinite(cut).all() and np.array_equal(cut, full)
    source = wgsl.source
    # (growing planes over 2.5 reach past the head everywhere: there only the head plant)
    plants = [("min(f32(layers), x_head", "min(f32(layers) - 1.0, x_head")] * (growth == 1.0)
    if head:
        plants.append(("MW_SHADOW_CUT_HEAD_PLANES: f32 = 2.0",
                       "MW_SHADOW_CUT_HEAD_PLANES: f32 = 0.0"))
    for old, new in plants:
        def planted(name, _old=old, _new=new):
            text = source(name)
            return text.replace(_old, _new) if name == "entry_shadow_cut.wgsl" else text

        assert old in source("entry_shadow_cut.wgsl")
        monkeypatch.setattr(wgsl, "source", planted)
        tight = renderer.render_hair(model, scene, plan=plan).hdr
        monkeypatch.setattr(wgsl, "source", source)
        assert not np.array_equal(tight, full), new


#: What the shadow maps are drawn from, changed one at a time (each must draw them again).
SHADOW_INPUTS = {
    "a light's direction": "lights=[{type='directional', direction=[-1.0, 1.2, 1.5]}, "
                           "{type='directional', direction=[0.7, 0.6, -1.0]}]",
    "strand opacity": "material.opacity=0.6",
    "kappa": "effects.shadow_kappa=0.5",
    "deep span": "effects.shadow_deep_depth=0.2",
    "strand step": "effects.shadow_strand_step=2",
    "planes": "effects.shadow_layers=8",
    "mode": "effects.shadows='opacity'",
    "no head": "head.enabled=false",
}


@pytest.mark.parametrize("change", sorted(SHADOW_INPUTS))
def test_moved_camera_reuses_the_maps_and_nothing_else_does(renderer, change):
    """``Renderer.reuse_shadow_maps``: after a frame, the same scene seen from elsewhere
    keeps its shadow maps (no shadow draw, the image bit for bit the one drawn afresh);
    whatever the maps are drawn from, changed, draws them again (the image again the fresh
    one: never a stale map). Two lights, deep maps, the head on."""
    scene = _scene("render.msaa=1", "render.width=48", "render.height=48",
                   "hair.strands=300", f"effects.shadow_resolution={MAP}")
    model = renderer.load_hair(scene)

    def fresh(s, m=model):
        renderer.reuse_shadow_maps = False
        try:
            return renderer.render_hair(m, s)
        finally:
            renderer.reuse_shadow_maps = True

    assert renderer.reuse_shadow_maps
    moved = scene.with_overrides(["camera.eye=[1.5, 0.6, 4.0]"])
    renderer.render_hair(model, scene)
    draws = gpu.stats.draws
    reused = renderer.render_hair(model, moved)
    reused_draws = gpu.stats.draws - draws
    assert reused.outputs.get("shadow_maps_reused") is True
    draws = gpu.stats.draws
    full = fresh(moved)
    assert "shadow_maps_reused" not in full.outputs
    assert gpu.stats.draws - draws > reused_draws
    assert np.isfinite(reused.hdr).all() and np.array_equal(reused.hdr, full.hdr)

    changed = moved.with_overrides([SHADOW_INPUTS[change]])
    renderer.render_hair(model, moved)  # the maps of `moved` in the targets again
    again = renderer.render_hair(model, changed)
    assert "shadow_maps_reused" not in again.outputs, change
    assert np.array_equal(again.hdr, fresh(changed).hdr), change


def test_other_strands_draw_the_maps_again(renderer):
    """Another drawn model in the same box (the light records, which hold the box, alike)
    never reads the maps of the first: two layers over the target strand, then four, each
    image the fresh one (one with the other's maps would shade the target alike)."""
    scene = _sheet_scene("deep")
    two, four = _layered_model(2), _layered_model(4)
    first = renderer.render_hair(two, scene)
    again = renderer.render_hair(four, scene)
    assert "shadow_maps_reused" not in again.outputs
    assert np.array_equal(first.outputs["shadow_lights"], again.outputs["shadow_lights"])
    renderer.reuse_shadow_maps = False
    try:
        assert np.array_equal(again.hdr, renderer.render_hair(four, scene).hdr)
    finally:
        renderer.reuse_shadow_maps = True


def test_strand_along_the_light_casts_no_shadow(renderer):
    """The edge of mw_shadow_strand_coverage: a strand exactly along the light projects to a
    point; its degenerate lines draw no fragment on lavapipe (measured), so it adds nothing
    (its true shadow, the cross-section πr²/s² of one texel, is lost: docs/shadows.md)."""
    anchors = [np.array([[-1.0, -1.0, -1.0], [-0.95, -1.0, -1.0]]),
               np.array([[1.0, 1.0, 1.0], [0.95, 1.0, 1.0]])]
    ys = np.linspace(0.2, 0.6, 9)
    vertical = np.stack([np.full_like(ys, 0.1), ys, np.full_like(ys, 0.1)], axis=1)
    model = HairModel(points=np.concatenate([*anchors, vertical]).astype(np.float32),
                      counts=[2, 2, 9], taper=0.0, default_thickness=0.3 * _frame().texel_size(MAP))
    res = renderer.render_hair(model, _sheet_scene("opacity"))
    maps, _ = res.outputs["shadow_maps"]
    last = gpu.read_texture(maps)[3, :, :, 3]
    assert np.isfinite(last).all()
    if gpu.is_lavapipe():
        assert last[8:-8, 8:-8].max() == 0.0
    else:  # another rasteriser may draw a fragment per degenerate segment: c ≤ √2·2r/s each
        assert last[8:-8, 8:-8].max() <= 8 * math.sqrt(2) * 0.3 + 1e-3


@pytest.mark.parametrize("mode", ["opacity", "deep"])
def test_no_self_shadowing_and_no_shadow_from_behind(renderer, mode):
    """n = 0 layers: the lone target (and the anchors) are unshadowed; a strand *below* the
    target (farther from the light) does not shadow it either."""
    model = _layered_model(0)
    lit = renderer.render_hair(model, _sheet_scene("none"))
    shadowed = renderer.render_hair(model, _sheet_scene(mode))
    np.testing.assert_allclose(_target_pixels(shadowed.hdr), _target_pixels(lit.hdr),
                               rtol=1e-3)


@pytest.mark.parametrize("mode", ["opacity", "deep"])
def test_head_is_opaque_to_light(renderer, mode):
    """Strands under the head (seen from the light straight above) receive no direct light;
    strands beside it are lit, up to their own shadow: the strands have the physical default
    radius r (``DEFAULT_RADIUS``, tapered) and the receiver reads O(z − Δ/2), so in "opacity"
    mode (planes evenly over the whole depth range) a strand may shadow itself by up to
    n = α·c/2 = r/s (docs/shadows.md), s ≥ the hair's 2.2-unit extent in x over MAP texels
    (the frame encloses at least the hair); in "deep" mode the planes start at z₀, the
    strand's own depth, and O(z₀ − Δ/2) = 0."""
    xs = np.linspace(-0.3, 0.3, 7)
    below = [np.stack([xs, np.full_like(xs, -1.6), np.full_like(xs, z)], axis=1)
             for z in (-0.1, 0.0, 0.1)]
    beside = [np.stack([xs + 1.6, np.full_like(xs, -1.6), np.full_like(xs, z)], axis=1)
              for z in (-0.1, 0.0, 0.1)]
    model = HairModel(points=np.concatenate(below + beside).astype(np.float32),
                      counts=[7] * 6)
    scene = _scene("render.shading=kajiya-kay", "effects.diffuse=true", "render.msaa=1",
                   "effects.ambient=false",
                   "render.background=[0, 0, 0]", LIGHT_ABOVE,
                   "camera.eye=[0.8, -1.6, 5]", "camera.target=[0.8, -1.6, 0]",
                   f"effects.shadows={mode}", f"effects.shadow_resolution={MAP}")
    res = renderer.render_hair(model, scene)
    lit = renderer.render_hair(model, scene.with_overrides(["effects.shadows=none"]))
    drawn = lit.hdr[..., :3].max(axis=2) > 1e-3
    cols = np.arange(SIZE)[None, :].repeat(SIZE, 0)
    left, right = drawn & (cols < SIZE // 2), drawn & (cols >= SIZE // 2)
    assert left.sum() > 10 and right.sum() > 10
    # below the head: black (no ambient; T < 1e-35)
    assert res.hdr[left][:, :3].max() < 1e-3 * lit.hdr[left][:, :3].max()
    got, want = res.hdr[right][:, :3], lit.hdr[right][:, :3]
    if mode == "deep":
        np.testing.assert_allclose(got, want, rtol=1e-3)
    else:  # 1e-3: rgba16float rounding of both renders
        self_shadow = math.exp(-DEFAULT_RADIUS / (2.2 / MAP))
        assert (got <= want * (1 + 1e-3)).all()
        assert (got >= want * self_shadow * (1 - 1e-3)).all()


def test_plan_passes_and_constants():
    none = build_plan(_scene("effects.shadows=none"))
    assert not {"shadow_depth", "shadow_opacity", "shadow_splat"} & set(none.passes)
    assert "MW_SHADOWS" not in none.constants["hair"]
    opac = build_plan(_scene("effects.shadows=opacity"))
    assert opac.passes.index("shadow_opacity") < opac.passes.index("hair_oit")
    assert "shadow_depth" not in opac.passes
    assert opac.constants["hair"]["MW_SHADOWS"] == 1
    assert opac.constants["hair"]["MW_SHADOW_LAYERS"] == 16
    assert opac.constants["shadow_opacity"] == {"MW_SHADOW_LAYERS": 16,
                                                "MW_SHADOW_DEEP": False}
    deep = build_plan(_scene("effects.shadows=deep", "effects.shadow_raster=lines"))
    # the default scene scatters dual (issue 16): its table is baked before the shadow maps
    assert deep.passes[:7] == ("bake_m", "bake_n", "bake_dual", "bake_dual_response",
                               "shadow_depth", "shadow_cut", "shadow_opacity")
    assert deep.constants["shadow_cut"] == {"MW_SHADOW_LAYERS": 16}
    assert "shadow_cut" not in opac.passes
    assert deep.constants["hair"]["MW_SHADOWS"] == 2
    assert deep.constants["shadow_opacity"]["MW_SHADOW_LAYERS"] == 16
    assert build_plan(_scene("effects.shadows=deep", "effects.shadow_layers=8")
                      ).constants["hair"]["MW_SHADOW_LAYERS"] == 8
    d = {x.effect: x for x in deep.decisions}["shadows"]
    assert d.enabled and "deep opacity maps" in d.reason and "strand drawn" not in d.reason
    assert "depth cut per texel (shadow_cut" in d.reason
    for k, word in ((2, "2nd"), (8, "8th")):
        stepped = build_plan(_scene("effects.shadows=deep", f"effects.shadow_strand_step={k}",
                                    "effects.shadow_raster=lines"))
        why = {x.effect: x for x in stepped.decisions}["shadows"].reason
        assert f"every {word} strand drawn, each counting {k}×" in why
        assert stepped.passes == deep.passes and stepped.constants == deep.constants
    js = deep.to_json_dict()
    assert "shadow_depth" in js["passes"] and js["constants"]["hair"]["MW_SHADOWS"] == 2
    # the splat (effects.shadow_raster = "auto"): the head's depth, the splat, the resolve;
    # no cut (the splat skips what adds to no plane itself)
    splat = build_plan(_scene("effects.shadows=deep"))
    assert splat.passes[4:7] == ("shadow_depth", "shadow_splat", "shadow_resolve")
    assert splat.constants["shadow_splat"] == splat.constants["shadow_resolve"] == {
        "MW_SHADOW_LAYERS": 16, "MW_SHADOW_SIZE": 1024}
    assert {"shadow_cut", "shadow_opacity"}.isdisjoint(splat.passes)
    why = {x.effect: x for x in splat.decisions}["shadows"].reason
    assert "compute splat" in why and "1024² × 16 slices × 4 bytes = 64 MiB per light" in why
    assert splat.constants["hair"] == deep.constants["hair"]  # the receivers read the same
    # too large for WebGPU's default storage binding: lines, or an error when asked for
    big = build_plan(_scene("effects.shadows=deep", "effects.shadow_resolution=2048"))
    assert "shadow_opacity" in big.passes and "shadow_splat" not in big.passes
    assert "256 MiB per light) exceed" in {x.effect: x for x in big.decisions}[
        "shadows"].reason
    from marschner_wgpu.errors import SceneError
    with pytest.raises(SceneError, match=r"shadow_raster = 'compute' needs 2048² × 16 slices"):
        build_plan(_scene("effects.shadows=deep", "effects.shadow_resolution=2048",
                          "effects.shadow_raster=compute"))
    # no lights: nothing to shadow, the plan says why
    dark = build_plan(load_scene({"lights": [], "effects": {"shadows": "opacity"}}))
    assert dark.shadows == "none" and "shadow_opacity" not in dark.passes
    assert "no lights" in {x.effect: x for x in dark.decisions}["shadows"].reason


def test_shadow_passes_do_not_run_when_off(renderer):
    """gpu.stats: shadows off draws head + hair chunks (hair_oit; the eye planes are splatted:
    three dispatches and the fullscreen ℓ₀, plan.visibility) + eye cut + OIT composite +
    tonemap only;
    opacity adds one head and one hair draw per light; deep with lines adds head depth, hair
    depth, the depth cut and hair opacity per light (its head is a depth map, not in the
    opacity planes); deep by the splat adds head depth and the fullscreen z₀ per light, and
    three dispatches (front, slices, resolve). The default
    scene's two lights (key and rim): each has its own map. Counted with
    ``reuse_shadow_maps`` off: what every frame draws (the repeat would otherwise keep its
    maps, test_moved_camera_reuses_the_maps_and_nothing_else_does)."""
    base = _scene("render.msaa=1", "hair.strands=200", "render.width=48", "render.height=48",
                  "effects.shadow_resolution=64")
    n_lights = len(base.lights)
    assert n_lights == 2
    counts = {}
    renderer.reuse_shadow_maps = False
    try:
        dispatches = {}
        for mode in ("none", "opacity", "deep", "deep lines"):
            shadows, *raster = mode.split()
            scene = base.with_overrides([f"effects.shadows={shadows}", *(
                f"effects.shadow_raster={r}" for r in raster)])
            renderer.render(scene)  # warm (bake, pipelines, the line-rule probe)
            before, before_d = gpu.stats.draws, gpu.stats.dispatches
            res = renderer.render(scene)
            counts[mode] = gpu.stats.draws - before
            dispatches[mode] = gpu.stats.dispatches - before_d
            assert np.isfinite(res.hdr).all()
    finally:
        renderer.reuse_shadow_maps = True
    # head, one hair chunk × hair_oit, the eye splat's ℓ₀ resolve, eye cut, OIT composite,
    # tonemap; the eye splat dispatches front, slices and the planes' resolve every frame
    assert counts["none"] == 1 + 1 + 1 + 1 + 1 + 1
    assert counts["opacity"] == counts["none"] + 2 * n_lights
    assert counts["deep lines"] == counts["none"] + 4 * n_lights
    assert counts["deep"] == counts["none"] + 2 * n_lights
    eye = 3
    assert dispatches["deep"] == 3 * n_lights + eye
    assert dispatches["none"] == dispatches["opacity"] == dispatches["deep lines"] == eye


@pytest.mark.parametrize("scattering", ["none", "dual"])
def test_shadows_darken_the_default_scene_and_stay_finite(renderer, scattering):
    """No NaN/Inf; shadows remove some light. Single scattering: shadows only remove light
    (ratio ≤ 1 up to f16 rounding, pixel by pixel). Dual scattering (the default): only in
    total, since the strands in front also forward-scatter light onto the receiver
    (d_f·(e^(−n(1 − ā_f)) − e^(−n)) through a lobe widened by σ̄_f², MODEL-SPEC §13), which
    can exceed the unshadowed single scattering away from its peaks (measured: up to 1.15×
    at a few hundred of 9216 pixels)."""
    ms = f"effects.multiple_scattering={scattering}"
    # 6000 of the default style's strands: dense enough that most receivers are shadowed
    lit = renderer.render(_scene("render.msaa=1", "effects.shadow_resolution=128",
                                 "effects.shadows=none", "hair.strands=6000", ms))
    for mode in ("opacity", "deep"):
        res = renderer.render(_scene("render.msaa=1", f"effects.shadows={mode}",
                                     "effects.shadow_resolution=128", "hair.strands=6000", ms))
        assert np.isfinite(res.hdr).all()
        if scattering == "none":
            assert (res.hdr[..., :3] <= lit.hdr[..., :3] * (1 + 2e-3) + 1e-4).all()
        assert res.hdr[..., :3].sum() < 0.99 * lit.hdr[..., :3].sum()


def test_point_light_with_shadows_is_refused():
    from marschner_wgpu.errors import SceneError

    with pytest.raises(SceneError, match="directional lights only"):
        build_plan(_scene("effects.shadows=deep", "lights=[{type='point', "
                          "position=[0, 2, 2]}]"))


def test_light_frame_encloses_bounds():
    lo, hi = np.array([-0.8, -1.2, -1.0]), np.array([0.8, 1.0, 0.9])
    for L in ([-1.0, 1.0, 1.5], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]):
        f = light_frame(np.asarray(L) / np.linalg.norm(L), lo, hi)
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                            for z in (lo[2], hi[2])])
        c = f.project(corners)
        assert (np.abs(c[:, :2]) < 1).all() and (c[:, 2] > 0).all() and (c[:, 2] < 1).all()
        # depth grows away from the light
        toward = f.project([lo + (hi - lo) / 2 + np.asarray(L)])[0, 2]
        assert toward < f.project([lo + (hi - lo) / 2])[0, 2]


def test_strand_alpha():
    m = HairModel(points=np.zeros((3, 3)) + np.arange(3)[:, None], counts=[3],
                  transparency=[0.0, 0.25, 1.5])
    np.testing.assert_allclose(strand_alpha(m, 0.5), [0.5, 0.375, 0.0])


GOLDENS = {
    "shadow_none_160": "none",
    "shadow_opacity_160": "opacity",
    "shadow_deep_160": "deep",
}


@pytest.mark.golden
@pytest.mark.parametrize("name", sorted(GOLDENS))
def test_shadow_golden(renderer, golden, name):
    """The default scene at 160², shadow maps 256², without and with each shadow mode."""
    res = renderer.render(_scene("render.width=160", "render.height=160",
                                 f"effects.shadows={GOLDENS[name]}",
                                 "effects.shadow_resolution=256"))
    assert np.isfinite(res.hdr).all()
    golden(name, res.image)


# --------------------------------------------------------------------------------------------
# Several shadowed lights, each render in a subprocess: lavapipe (Mesa 22.3) crashed its shader
# compiler with SIGSEGV on the hair shader with exactly two shadowed lights in "opacity" mode
# (a divergent early return in mw_shadow_light_transmittance inside the unrolled light loop),
# which killed the whole process; in a child process such a crash fails the test instead.

_MULTI_LIGHT_CHILD = r"""
import sys
import numpy as np
from marschner_wgpu.render import Renderer
from marschner_wgpu.scene import assets_dir, load_scene

mode, layers, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
extra = sys.argv[4:]
LIGHTS = {"a": "{type='directional', direction=[0.3, 0.5, -1.0], intensity=2.0}",
          "b": "{type='directional', direction=[0.6, 0.2, 1.0], intensity=1.0}",
          "c": "{type='directional', direction=[-0.8, 0.6, 0.2], intensity=1.0}"}
renderer = Renderer()

def render(keys, shadows):
    scene = load_scene(assets_dir() / "scenes" / "default.toml", overrides=[
        "lights=[" + ", ".join(LIGHTS[k] for k in keys) + "]", f"effects.shadows='{shadows}'",
        f"effects.shadow_layers={layers}", "effects.ambient=false",
        "render.background=[0, 0, 0]", "render.width=64", "render.height=64",
        "hair.strands=400", "hair.radius=0.01", "effects.shadow_resolution=64", *extra])
    return renderer.render(scene).hdr[..., :3]

res = {k: render(k, mode) for k in ("a", "b", "c", "ab", "abc")}
res["b_lit"] = render("b", "none")
np.savez(out, **res)
"""


def _run_child(tmp_path, cache, mode: str, layers: int, *extra: str) -> dict[str, np.ndarray]:
    import os
    import subprocess
    import sys

    out = tmp_path / f"{mode}_{layers}.npz"
    env = {k: v for k, v in os.environ.items() if k != "MARSCHNER_WGPU_TRACEBACK"}
    env["MARSCHNER_WGPU_CACHE"] = str(cache)  # the children share plan bounds, bakes, grooms
    proc = subprocess.run([sys.executable, "-c", _MULTI_LIGHT_CHILD, mode, str(layers),
                           str(out), *extra], capture_output=True, text=True, env=env,
                          timeout=300)
    assert proc.returncode == 0, (
        f"the child render process exited with {proc.returncode} (-11/139: a segfault in "
        f"the Vulkan driver):\n{proc.stderr[-3000:]}")
    with np.load(out) as z:
        return {k: z[k].astype(np.float64) for k in z.files}


@pytest.mark.parametrize(("mode", "layers", "extra"), [
    ("opacity", 4, ()), ("opacity", 16, ()), ("deep", 4, ()), ("deep", 8, ()),
    ("opacity", 8, ("render.msaa=4",))])
def test_multi_light_shadows_subprocess(device, tmp_path, child_cache, mode, layers, extra):
    """Two and three shadowed directional lights render (no crash), stay finite, and each
    light is shadowed by its own map: without ambient or background the HDR image is
    linear in the lights, so render(a, b) = render(a) + render(b) and render(a, b, c) =
    render(a) + render(b) + render(c), with render(b) itself visibly darker than b
    unshadowed (a second light that read the first light's planes, or none, would break
    the sums). Tolerance: rgba16float HDR rounding in each term (≈5e-4 relative).
    The 400 strands have radius 0.01 (Σ r ≈ 4, the default 30 000 × 3.5e-4 ≈ 10): at the
    physical radius 400 strands cast almost no shadow (b/b_lit = 0.9996 in total)."""
    r = _run_child(tmp_path, child_cache, mode, layers, *extra)
    for v in r.values():
        assert np.isfinite(v).all()
    assert r["b"].sum() < 0.995 * r["b_lit"].sum()  # light b casts self-shadows
    # Visibly: 2 % of the brightest unshadowed pixel (thin strands cover a fraction of theirs)
    scale = r["b_lit"].max()
    assert (r["b_lit"] - r["b"]).max() > 0.02 * scale
    for combo in ("ab", "abc"):
        want = sum(r[k] for k in combo)
        np.testing.assert_allclose(r[combo], want, rtol=5e-3, atol=5e-3, err_msg=combo)
    # and light b's shadow shows in the pair: unshadowed b does not fit
    assert np.abs(r["ab"] - (r["a"] + r["b_lit"])).max() > 0.02 * scale


_CRASH_MATRIX_CHILD = r"""
import sys
import numpy as np
from marschner_wgpu.render import Renderer
from marschner_wgpu.scene import assets_dir, load_scene

DIRS = [[0.3, 0.5, -1.0], [0.6, 0.2, 1.0], [-0.8, 0.6, 0.2], [0, 1, 0], [1, 0.1, 0],
        [-0.2, 0.3, 1], [0.5, -0.5, 0.7], [-1, 0.2, -0.3]]
renderer = Renderer()
for line in sys.argv[1:]:
    mode, layers, n, *extra = line.split()
    lights = ", ".join(f"{{type='directional', direction={DIRS[i]}}}" for i in range(int(n)))
    scene = load_scene(assets_dir() / "scenes" / "default.toml", overrides=[
        f"lights=[{lights}]", f"effects.shadows='{mode}'", f"effects.shadow_layers={layers}",
        "render.width=32", "render.height=32", "hair.strands=150",
        "effects.shadow_resolution=32", *extra])
    hdr = renderer.render(scene).hdr
    assert np.isfinite(hdr).all(), line
    print("ok", line, flush=True)
"""


def test_shadow_light_and_layer_matrix_subprocess(device, child_cache):
    """Every plane count with 1, 2, 3 and 8 lights, and 2 lights with MSAA, OIT, per-vertex
    shading and other shading models, in a child process (a driver crash fails the test
    and names the configuration reached)."""
    import os
    import subprocess
    import sys

    configs = [f"{m} {k} {n} render.msaa=1" for m in ("opacity", "deep")
               for k in (4, 8, 12, 16) for n in (1, 2, 3, 8)]
    configs += [f"{m} {k} 2 {x}" for m in ("opacity", "deep") for k, x in (
        (16, "render.msaa=4"), (4, "head.enabled=false"), (8, "material.opacity=0.5"),
        (8, "render.shading_rate='vertex'"),
        (8, "render.shading_rate='vertex' material.opacity=0.5"),
        (4, "render.shading='kajiya-kay'"), (12, "render.shading='analytic'"))]
    env = {k: v for k, v in os.environ.items() if k != "MARSCHNER_WGPU_TRACEBACK"}
    env["MARSCHNER_WGPU_CACHE"] = str(child_cache)
    proc = subprocess.run([sys.executable, "-c", _CRASH_MATRIX_CHILD, *configs],
                          capture_output=True, text=True, env=env, timeout=600)
    done = [ln[3:] for ln in proc.stdout.splitlines() if ln.startswith("ok ")]
    assert proc.returncode == 0, (
        f"exit {proc.returncode} after {len(done)}/{len(configs)} configurations; failed "
        f"at {configs[len(done)] if len(done) < len(configs) else '?'!r}:\n"
        f"{proc.stderr[-3000:]}")
    assert done == configs


#: The splat against the lines (test below): mean FLIP of the frames, and the image means.
SPLAT_FLIP_MAX, SPLAT_MEAN_RTOL = 0.01, 0.01


@pytest.mark.parametrize("head", [True, False])
def test_the_splat_and_the_lines_shade_the_same(renderer, head):
    """The deep maps drawn by the compute splat (``effects.shadow_raster = "auto"``) and by
    rasterised line strips: the same frame up to the texel pattern (lavapipe's rectangular
    lines against one sample per major-axis column, the same expected n). 3000 strands, two
    lights, dual scattering, 256² maps. Without the head, the planes hold the same strand
    crossings too."""
    from marschner_wgpu.testing import compare_images

    scene = _scene("hair.strands=3000", "effects.shadow_resolution=256", "render.msaa=1",
                   f"head.enabled={str(head).lower()}")
    model = renderer.load_hair(scene)
    splat = renderer.render_hair(model, scene)
    lines = renderer.render_hair(model, scene.with_overrides(["effects.shadow_raster=lines"]))
    assert "shadow_splat" in splat.plan.passes and "shadow_opacity" in lines.plan.passes
    c = compare_images(lines.image, splat.image)
    assert c.mean_flip <= SPLAT_FLIP_MAX, c
    np.testing.assert_allclose(splat.hdr[..., :3].mean(axis=(0, 1)),
                               lines.hdr[..., :3].mean(axis=(0, 1)), rtol=SPLAT_MEAN_RTOL)
    # plane 16 of each light (array layers 3 and 7), summed: the hair within K·Δ of each
    # texel's z₀, as strand crossings; the two rasterisations' areas agree (AREA_RTOL). With
    # the head, the lines' depth cut drops the hair behind it, which the splat keeps and no
    # receiver reads (measured +13 % in the key light's planes), so only without it.
    if head:
        return
    last = [gpu.read_texture(r.outputs["shadow_maps"][0])[3::4, :, :, 3].astype(np.float64)
            for r in (splat, lines)]
    np.testing.assert_allclose(last[0].sum(axis=(1, 2)), last[1].sum(axis=(1, 2)),
                               rtol=AREA_RTOL)
