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
                      default_thickness=width_px * UNIT)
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
# defaults (see tests/render/test_render.py).

HEAD_GOLDENS = {
    "coverage_head_far_128": ["render.width=128", "render.height=128",
                              "camera.eye=[0.0, 0.3, 12.0]"],
    "coverage_head_close_128": ["render.width=128", "render.height=128",
                                "camera.eye=[0.35, 0.55, 1.25]", "camera.target=[0.35, 0.5, 0.6]"],
}


@pytest.mark.golden
@pytest.mark.parametrize("name", sorted(HEAD_GOLDENS))
def test_head_golden(renderer, golden, name):
    from marschner_wgpu.scene import default_scene_path

    res = renderer.render(default_scene_path(), overrides=HEAD_GOLDENS[name])
    golden(name, res.image)
