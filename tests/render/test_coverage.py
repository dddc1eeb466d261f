"""Strands with a width (issue 17): the summed radiance of one strand equals its projected
area 2r·L (pixels²) at any width, segment length, sub-pixel offset, orientation, MSAA setting
and primitive; and goldens of a zoomed-out and a close-up head.

Set-up: ambient 1, no lights, white strands on a black background, exposure 0, read from the
linear HDR result: a fragment's value is its coverage. Many strands in one image, one per
square cell, each summed over its cell; the camera looks straight at the plane z = 0, so a
scene unit there is focal/D pixels and every strand has the same projected width.

Tolerance: 5 % (the issue's). What is not exact is the strand's two ends: a straight strand
crosses f·L major-axis columns (f = max(|u_x|, |u_y|) ≥ 1/√2) and each end can gain or lose up
to one column (the end column's nearest pixel centre may lie beyond the end), ≤ 2/(f·L) =
3.7 % at L = 76 px (measured 5.6 % at 48 px, 45°); the sides are exact (docs/coverage.md).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from marschner_wgpu.hair import HairModel
from marschner_wgpu.plan.primitive import LINE_MAX_WIDTH_PX

pytestmark = pytest.mark.gpu

CELL = 90                     # pixels per cell side
GRID = 15                     # cells per image side: 1350² pixels, 225 cells
LENGTH_PX = 76.0              # strand length, pixels
D = 10.0                      # camera distance to the strand plane
FOV = 35.0
SIZE = CELL * GRID
FOCAL = 0.5 * SIZE / math.tan(math.radians(FOV) / 2)
UNIT = D / FOCAL              # scene units per pixel on the plane
ANGLES = np.arange(0.0, 360.0, 5.0)           # every orientation in 5° steps (72)
OFFSETS = (0.0, 0.3, 0.5)                     # sub-pixel offsets along the normal
REL_TOL = 0.05


def _scene(msaa, primitive):
    from marschner_wgpu.scene import load_scene

    return load_scene({
        "camera": {"eye": [0.0, 0.0, D], "target": [0.0, 0.0, 0.0], "fov_deg": FOV},
        "lights": [], "head": {"enabled": False},
        "material": {"ambient_color": [1.0, 1.0, 1.0]},
        "render": {"width": SIZE, "height": SIZE, "msaa": msaa, "background": [0, 0, 0],
                   "shading": "kajiya-kay", "primitive": primitive, "exposure": 0.0},
        "effects": {"diffuse": False}})


def _strands(width_px, segment_px):
    """One straight strand per (angle, offset) cell, centred in its cell (plus the offset along
    its normal): the model (thickness = 2r) and each strand's cell and unit direction."""
    points, counts, cells, dirs = [], [], [], []
    n_seg = int(round(LENGTH_PX / segment_px))
    t = np.linspace(-0.5 * LENGTH_PX, 0.5 * LENGTH_PX, n_seg + 1)
    k = 0
    for off in OFFSETS:
        for a in np.deg2rad(ANGLES):
            i, j = divmod(k, GRID)
            k += 1
            u = np.array([math.cos(a), math.sin(a)])         # pixels, y down
            n = np.array([-u[1], u[0]])
            c = np.array([(j + 0.5) * CELL, (i + 0.5) * CELL]) + off * n
            px = c[None] + t[:, None] * u[None]
            world = np.stack([(px[:, 0] - 0.5 * SIZE) * UNIT, (0.5 * SIZE - px[:, 1]) * UNIT,
                              np.zeros(len(t))], axis=-1)
            points.append(world)
            counts.append(len(t))
            cells.append((i, j))
            dirs.append(u)
    assert k <= GRID * GRID
    model = HairModel(points=np.concatenate(points), counts=counts,
                      taper=0.0, default_thickness=width_px * UNIT)
    return model, cells, np.array(dirs)


def _cell_sums(hdr, cells):
    img = hdr[..., 0].astype(np.float64)
    return np.array([img[i * CELL:(i + 1) * CELL, j * CELL:(j + 1) * CELL].sum()
                     for i, j in cells])


def _case_label(ratio):
    worst = int(np.argmax(np.abs(ratio - 1.0)))
    off, ang = divmod(worst, len(ANGLES))
    return (f"worst {ratio[worst]:.4f} at {ANGLES[ang]:g}° offset {OFFSETS[off]} px; "
            f"range {ratio.min():.4f}–{ratio.max():.4f}")


@pytest.mark.parametrize("msaa", [1, 4])
@pytest.mark.parametrize("segment_px", [0.25, 3.0])
@pytest.mark.parametrize("width_px", [0.25, 3.0])
@pytest.mark.parametrize("primitive", ["line", "ribbon"])
def test_summed_radiance_is_the_projected_area(renderer, primitive, width_px, segment_px, msaa):
    model, cells, dirs = _strands(width_px, segment_px)
    res = renderer.render_hair(model, _scene(msaa, primitive))
    assert res.plan.primitive == primitive
    assert "head_depth" not in res.plan.passes  # no head: nothing to depth-test against
    sums = _cell_sums(res.hdr, cells)
    area = width_px * LENGTH_PX
    if primitive == "line" and width_px > LINE_MAX_WIDTH_PX:
        # Lines cap coverage at 1 per fragment: a strand wider than f counts as f·L (one
        # fragment per major-axis column), not w·L. The cap is documented; assert it.
        f = np.max(np.abs(dirs), axis=1)
        ratio = sums / (f * LENGTH_PX)
        assert np.all(sums < 0.5 * area), "capped lines must not reach the strand's area"
        assert np.all(np.abs(ratio - 1.0) < REL_TOL), "capped: " + _case_label(ratio)
        return
    ratio = sums / area
    assert np.all(np.abs(ratio - 1.0) < REL_TOL), _case_label(ratio)


def test_auto_picks_lines_for_thin_and_ribbons_for_wide_strands(renderer):
    thin, _, _ = _strands(0.25, 3.0)
    wide, _, _ = _strands(3.0, 3.0)
    from marschner_wgpu.plan.drawn import plan_for

    scene = _scene(1, "auto")
    p_thin, p_wide = plan_for(scene, thin), plan_for(scene, wide)
    assert p_thin.primitive == "line" and p_wide.primitive == "ribbon"
    assert p_thin.strand_width_px == pytest.approx((0.25, 0.25), rel=1e-3)
    assert p_wide.strand_width_px == pytest.approx((3.0, 3.0), rel=1e-3)
    assert "0.25" in p_thin.explain() and "ribbons" in p_wide.explain()


# --- goldens: a zoomed-out and a close-up head ---------------------------------------------
# Default scene and its physical strand radius (auto primitive). Tolerances: the package
# defaults (see tests/render/test_render.py). The close-up grows 40 000 strands, not the
# default 120 000: its nearest strands hold the level of detail at 1 (plan.lod: they stay
# lines), so it draws every strand it grows, and 40 000 lines test the near coverage as
# 120 000 do at a third of the frame (≈ 6 s of the suite's 18 s for this golden).

HEAD_GOLDENS = {
    "coverage_head_far_128": ["render.width=128", "render.height=128",
                              "camera.eye=[0.0, 0.3, 12.0]"],
    "coverage_head_close_128": ["render.width=128", "render.height=128",
                                "camera.eye=[0.35, 0.55, 1.25]", "camera.target=[0.35, 0.5, 0.6]",
                                "hair.strands=40000"],
}


@pytest.mark.golden
@pytest.mark.parametrize("name", sorted(HEAD_GOLDENS))
def test_head_golden(renderer, golden, name):
    from marschner_wgpu.scene import default_scene_path

    res = renderer.render(default_scene_path(), overrides=HEAD_GOLDENS[name])
    golden(name, res.image)


# --- ribbons: joins, chunks; the head under MSAA --------------------------------------------

def _arc_model(width_px, radius_px=24.0, segment_px=8.0):
    """A quarter circle of radius_px pixels about the image centre, in segments of about
    segment_px: every joint bends by segment/radius (≈ 20°). Returns the model and the
    polyline in pixels."""
    n = int(round(0.5 * math.pi * radius_px / segment_px))
    a = np.linspace(0.0, 0.5 * math.pi, n + 1)
    px = np.stack([0.5 * SIZE + radius_px * np.cos(a), 0.5 * SIZE - radius_px * np.sin(a)], -1)
    world = np.stack([(px[:, 0] - 0.5 * SIZE) * UNIT, (0.5 * SIZE - px[:, 1]) * UNIT,
                      np.zeros(len(a))], axis=-1)
    model = HairModel(points=world, counts=[len(a)], taper=0.0, default_thickness=width_px * UNIT)
    return model, px


def _distance_to_polyline(q, px):
    """Distance of the points q (…, 2) to the polyline px (n, 2), and whether the nearest
    point is an interior point of the polyline (not one of its two ends)."""
    best = np.full(q.shape[:-1], np.inf)
    t_best = np.zeros(q.shape[:-1])
    for k in range(len(px) - 1):
        a, b = px[k], px[k + 1]
        ab = b - a
        t = np.clip(((q - a) @ ab) / (ab @ ab), 0.0, 1.0)
        dist = np.linalg.norm(q - (a + t[..., None] * ab), axis=-1)
        closer = dist < best
        best = np.where(closer, dist, best)
        t_best = np.where(closer, k + t, t_best)
    return best, (t_best > 0.5) & (t_best < len(px) - 1.5)


def test_ribbon_joins_neither_overlap_nor_gap(renderer):
    """A 6-px ribbon bent by ≈ 20° at each joint: every pixel whose footprint lies inside the
    band is fully covered (a gap between two quads, as without the miter, leaves some below
    1) and the sum is the band's area, w·(polyline length), up to the two ends."""
    w = 6.0
    model, px = _arc_model(w)
    res = renderer.render_hair(model, _scene(1, "ribbon"))
    img = res.hdr[..., 0].astype(np.float64)
    lo = int(0.5 * SIZE - 40)
    win = img[lo:lo + 80, lo + 40:lo + 120]
    y, x = np.mgrid[lo:lo + 80, lo + 40:lo + 120] + 0.5
    dist, interior = _distance_to_polyline(np.stack([x, y], axis=-1), px)
    inner = interior & (dist < 0.5 * w - 0.8)      # the footprint (≤ ½√2 px) inside the band
    assert inner.sum() > 100
    np.testing.assert_allclose(win[inner], 1.0, atol=2e-3)  # rgba16float rounding
    # A pixel centre inside the band covers at least half its footprint (a join without the
    # miter leaves a wedge of uncovered pixels at its outer edge).
    band = interior & (dist < 0.5 * w - 0.05)
    assert win[band].min() > 0.45
    length = float(np.linalg.norm(np.diff(px, axis=0), axis=1).sum())
    # Ends: ≤ one column of w each (12 px² of the 226 px² band); a 20° join without a miter
    # changes the area by ≈ h²·tan(10°) per joint.
    assert img.sum() == pytest.approx(w * length, rel=0.06)
    assert img.sum() == pytest.approx(win.sum())  # nothing outside the window


@pytest.mark.parametrize("primitive", ["line", "ribbon"])
def test_the_same_image_in_chunks_and_passes(device, monkeypatch, primitive):
    """The ribbon draw indexes the chunk's storage buffers by segment (first vertex 6·first
    index): several chunks, and several render passes per chunk (geometry.PASS_POINTS, the
    OIT targets loaded from pass to pass), draw the same image as one draw."""
    from marschner_wgpu.gpu import geometry
    from marschner_wgpu.render import Renderer

    model, _, _ = _strands(3.0, 3.0)
    scene = _scene(1, primitive)
    whole = Renderer().render_hair(model, scene)
    chunked = Renderer(max_chunk_bytes=16 * 1024)
    res = chunked.render_hair(model, scene)
    assert whole.stats["chunks"] == 1 and res.stats["chunks"] > 3
    np.testing.assert_array_equal(whole.hdr, res.hdr)
    monkeypatch.setattr(geometry, "PASS_POINTS", 1000)
    passes = Renderer().render_hair(model, scene)
    np.testing.assert_array_equal(whole.hdr, passes.hdr)


def test_head_hides_hair_behind_it_under_msaa(renderer):
    """Under 4× MSAA the hair (single-sampled) is depth-tested against the head_depth pass."""
    from marschner_wgpu.scene import default_scene_path, load_scene

    xs = np.linspace(-2.0, 2.0, 41)
    strands = [np.stack([xs, np.full_like(xs, y), np.full_like(xs, -1.6)], axis=1)
               for y in np.linspace(-0.6, 0.9, 40)]
    model = HairModel(points=np.concatenate(strands), counts=[len(s) for s in strands],
                      taper=0.0, default_thickness=0.02)
    empty = HairModel(points=np.zeros((0, 3)), counts=np.zeros(0, dtype=np.uint32))
    # shadows off: the head receives shadows in a light frame fitted to the bounds, which the
    # hair changes (so the head's pixels would differ by the shadow maps' texels, not by
    # occlusion)
    base = load_scene(default_scene_path(), overrides=[
        "render.width=96", "render.height=96", "render.msaa=4", "render.background=[0, 0, 0]",
        "effects.shadows='none'"])
    with_hair = renderer.render_hair(model, base)
    head_only = renderer.render_hair(empty, base)
    no_head = renderer.render_hair(model, base.with_overrides(["head.enabled=false"]))
    assert "head_depth" in with_hair.plan.passes
    head = head_only.hdr[..., :3].max(axis=2) > 0
    # the head's interior (away from its anti-aliased silhouette)
    interior = head & np.roll(head, 1, 0) & np.roll(head, -1, 0) & np.roll(head, 1, 1) & \
        np.roll(head, -1, 1)
    hair = no_head.hdr[..., :3].max(axis=2) > 0
    assert (interior & hair).sum() > 50
    np.testing.assert_array_equal(with_hair.hdr[interior], head_only.hdr[interior])
    assert (with_hair.hdr[hair & ~head] > 0).any()
