"""effects.shadows = "auto" (the default): what marschner_wgpu.plan.shadows decides and why,
and the light frame's square texels that the strand coverage relies on."""

from __future__ import annotations

import numpy as np
import pytest

from marschner_wgpu import SceneError
from marschner_wgpu.plan import build_plan
from marschner_wgpu.plan.shadows import AUTO_MODE, light_frame
from marschner_wgpu.scene import load_scene

POINT = {"type": "point", "position": [0.0, 2.0, 2.0]}
SUN = {"type": "directional", "direction": [0.0, 1.0, 0.0]}


def _shadows(plan):
    return {d.effect: d for d in plan.decisions}["shadows"]


def test_auto_is_the_default_and_picks_deep_maps_for_marschner_under_directional_lights():
    for shading in ("lut", "analytic"):
        p = build_plan(load_scene({"render": {"shading": shading}}))
        assert load_scene({}).effects.shadows == "auto"
        assert p.shadows == AUTO_MODE == "deep"
        assert p.passes.index("shadow_depth") < p.passes.index("shadow_splat") < (
            p.passes.index("shadow_resolve")) < p.passes.index("hair_oit")
        assert p.constants["hair"]["MW_SHADOWS"] == 2
        d = _shadows(p)
        assert d.enabled and "effects.shadows = 'auto'" in d.reason
        assert "every light is directional" in d.reason and "deep opacity maps" in d.reason
        assert "16 planes" in d.reason


@pytest.mark.parametrize(("scene", "why"), [
    ({"lights": [SUN, POINT]}, "lights[1] is a point light"),
    ({"render": {"shading": "kajiya-kay"}}, "shading 'kajiya-kay' is not Marschner"),
    ({"lights": []}, "no lights"),
])
def test_auto_turns_shadows_off_with_the_reason(scene, why):
    p = build_plan(load_scene(scene))
    assert p.shadows == "none"
    assert not {"shadow_depth", "shadow_opacity", "shadow_splat"} & set(p.passes)
    assert "MW_SHADOWS" not in p.constants["hair"]
    d = _shadows(p)
    assert not d.enabled and why in d.reason, d.reason
    assert "auto" in d.reason


def test_auto_with_flat_shading_is_off():
    p = build_plan(load_scene({}), shading="flat")
    assert p.shadows == "none" and "flat shading" in _shadows(p).reason


def test_explicit_modes_keep_their_meaning():
    assert build_plan(load_scene({"effects": {"shadows": "none"}})).shadows == "none"
    assert build_plan(load_scene({"effects": {"shadows": "opacity"}})).shadows == "opacity"
    kk = build_plan(load_scene({"effects": {"shadows": "deep"},
                                "render": {"shading": "kajiya-kay"}}))
    assert kk.shadows == "deep"  # asked for explicitly: shadowed whatever the shading
    with pytest.raises(SceneError, match=r"directional lights only: lights\[1\] is a point"):
        build_plan(load_scene({"effects": {"shadows": "deep"}, "lights": [SUN, POINT]}))


def test_growing_planes_are_named_in_the_reason_and_even_ones_are_not():
    even = _shadows(build_plan(load_scene({}))).reason
    grown = _shadows(build_plan(load_scene({"effects": {"shadow_deep_depth": 2.5,
                                                        "shadow_deep_growth": 1.35}}))).reason
    assert "over 0.25 scene units:" in even and "shadow_deep_growth" not in even
    assert ("over 2.5 scene units, each plane spacing 1.35× the one before "
            "(effects.shadow_deep_growth)") in grown


def test_shadow_kappa_is_a_calibration_factor_defaulting_to_one():
    assert load_scene({}).effects.shadow_kappa == 1.0
    p = build_plan(load_scene({"effects": {"shadow_kappa": 0.5}}))  # old scene files load
    assert "effects.shadow_kappa = 0.5" in _shadows(p).reason
    assert "shadow_kappa" not in _shadows(build_plan(load_scene({}))).reason


def test_explain_names_the_auto_decision():
    text = build_plan(load_scene({"lights": [POINT]})).explain()
    assert "shadows" in text and "point light" in text


def test_light_frame_texels_are_square():
    lo, hi = np.array([-0.3, -1.2, -0.1]), np.array([0.3, 1.0, 0.2])
    for L in ([-1.0, 1.0, 1.5], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]):
        f = light_frame(np.asarray(L) / np.linalg.norm(L), lo, hi)
        m = f.view_proj
        # clip x and y per world unit along the frame's axes are equal: square texels
        assert np.linalg.norm(m[0, :3]) == pytest.approx(np.linalg.norm(m[1, :3]), rel=1e-12)
        assert 2.0 / np.linalg.norm(m[0, :3]) == pytest.approx(f.extent, rel=1e-12)
        assert f.texel_size(512) == pytest.approx(f.extent / 512)


