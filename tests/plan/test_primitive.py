"""render.primitive and the plan's choice of line or ribbon (marschner_wgpu.plan.primitive):
the projected width range from camera, radius and bounds, what auto picks and what
--explain says (no GPU)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from marschner_wgpu.errors import SceneError
from marschner_wgpu.hair import HairModel
from marschner_wgpu.plan import build_plan
from marschner_wgpu.plan import primitive as prim
from marschner_wgpu.plan.drawn import plan_for
from marschner_wgpu.scene import load_scene
from marschner_wgpu.scene.sections import RenderSettings


def _scene(**render):
    return load_scene({"camera": {"eye": [0.0, 0.0, 10.0], "target": [0.0, 0.0, 0.0],
                                  "fov_deg": 30.0},
                       "head": {"enabled": False},
                       "render": {"width": 200, "height": 100, **render}})


def test_the_scene_key_takes_the_plan_values_only():
    assert RenderSettings().primitive == "auto"
    for p in prim.PRIMITIVES:
        assert _scene(primitive=p).render.primitive == p
    with pytest.raises(SceneError, match="primitive"):
        _scene(primitive="tube")


def test_focal_length_and_width_range_by_hand():
    s = _scene()
    focal = 50.0 / math.tan(math.radians(15.0))  # height/2 over tan(fov/2)
    assert prim.focal_px(s.camera, 100) == pytest.approx(focal)
    # A box from depth 9 to 11 (z = +1 … −1), radii 0.01 … 0.02.
    w = prim.width_range(s, (0.01, 0.02), (np.array([-1.0, -1, -1]), np.array([1.0, 1, 1])))
    assert w == pytest.approx((2 * 0.01 * focal / 11.0, 2 * 0.02 * focal / 9.0))
    assert prim.width_range(s, None, (np.zeros(3), np.ones(3))) is None
    assert prim.width_range(s, (0.1, 0.1), None) is None
    behind = (np.array([-1.0, -1, 11]), np.array([1.0, 1, 12]))
    assert prim.width_range(s, (0.1, 0.1), behind) is None
    # The eye inside the box: the nearest depth is floored, the bound stays finite.
    # Depths −5 … 5: the nearest is floored at DEPTH_MIN_RATIO·5.
    inside = prim.width_range(s, (0.01, 0.01), (np.array([-1.0, -1, 5]), np.array([1, 1, 15])))
    assert inside[1] == pytest.approx(2 * 0.01 * focal / (prim.DEPTH_MIN_RATIO * 5.0))


def _strand(thickness):
    x = np.linspace(-1.0, 1.0, 9)
    return HairModel(points=np.stack([x, np.zeros_like(x), np.zeros_like(x)], axis=1),
                     counts=[9], taper=0.0, default_thickness=thickness)


def test_auto_draws_lines_up_to_one_over_root_two_pixels_then_ribbons():
    s = _scene()
    focal = prim.focal_px(s.camera, 100)
    at = prim.LINE_MAX_WIDTH_PX * 10.0 / focal  # thickness (= 2r) of a strand that wide
    thin, wide = plan_for(s, _strand(0.999 * at)), plan_for(s, _strand(1.001 * at))
    assert thin.primitive == "line" and wide.primitive == "ribbon"
    assert thin.strand_width_px[1] == pytest.approx(0.999 * prim.LINE_MAX_WIDTH_PX)
    reason = {d.effect: d.reason for d in wide.decisions}["primitive"]
    assert reason.startswith("ribbon: auto: projected strand width") and "lines would cap" in \
        reason
    assert "+ primitive: line: auto: projected strand width 0.706" in thin.explain()
    assert thin.to_json_dict()["primitive"] == "line"
    assert wide.to_json_dict()["strand_width_px"] == pytest.approx(list(wide.strand_width_px))


def test_forced_line_on_wide_strands_says_it_caps_coverage():
    s = _scene(primitive="line")
    p = plan_for(s, _strand(0.1))
    assert p.primitive == "line" and p.strand_width_px[0] > 1.0
    assert "capped at one pixel of width" in {d.effect: d.reason for d in p.decisions}[
        "primitive"]
    thin = plan_for(s, _strand(1e-4))
    assert "capped" not in {d.effect: d.reason for d in thin.decisions}["primitive"]
    assert plan_for(_scene(primitive="ribbon"), _strand(1e-4)).primitive == "ribbon"


def test_without_a_model_auto_draws_lines_and_says_the_width_is_unknown():
    p = build_plan(_scene())
    assert p.primitive == "line" and p.strand_width_px is None
    assert "strand width unknown" in {d.effect: d.reason for d in p.decisions}["primitive"]


def test_radius_range_is_the_models_point_radius_range():
    m = _strand(0.5)
    np.testing.assert_array_equal(m.point_radius(), np.full(9, 0.25, np.float32))
    assert prim.radius_range(m) == (0.25, 0.25)

    class WithRadius:
        n_points = 2

        def point_radius(self):
            return np.array([1.0, 3.0])

    assert prim.radius_range(WithRadius()) == (1.0, 3.0)
    empty = HairModel(points=np.zeros((0, 3)), counts=np.zeros(0, dtype=np.uint32))
    assert prim.radius_range(empty) is None


def test_head_depth_runs_only_with_a_head_under_msaa():
    head = load_scene({})
    assert "head_depth" in build_plan(head).passes  # default: head, 4× MSAA
    assert "head_depth" not in build_plan(head.with_overrides(["render.msaa=1"])).passes
    assert "head_depth" not in build_plan(head.with_overrides(["head.enabled=false"])).passes
