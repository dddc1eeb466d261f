"""The multiple-scattering response from its baked table (effects.dual_response = "table",
plan.evaluation.plan_dual_response) against the widened lobes evaluated per vertex
("analytic"): the plan's decision and reasons, and the render."""

from __future__ import annotations

import pytest
from support.probe import bundled_scene

from marschner_wgpu.errors import SceneError
from marschner_wgpu.plan import build_plan
from marschner_wgpu.scene import default_scene_path, load_scene
from marschner_wgpu.testing import compare_images

#: As tests/render/test_split_evaluation.py: 1500 strands at 128².
SMALL = ("hair.strands=1500", "render.width=128", "render.height=128", "render.lut_size=64")


def _decision(plan):
    return next(d for d in plan.decisions if d.effect == "multiple scattering from a table")


def test_default_plan_bakes_the_response_table():
    plan = build_plan(load_scene(default_scene_path()))
    assert plan.constants["hair_oit"]["MW_DUAL_TABLE"] is True
    assert plan.passes.index("bake_dual") < plan.passes.index("bake_dual_response")
    d = _decision(plan)
    assert d.enabled and "(θ_i, θ_r, n)" in d.reason
    assert "multiple scattering from a table" in plan.explain()


@pytest.mark.parametrize("overrides, why", [
    (("effects.dual_response='analytic'",), "effects.dual_response = 'analytic'"),
    (("effects.multiple_scattering='none'",), "no multiple scattering"),
    (("render.lut_filter='nearest'",), "render.lut_filter = 'nearest'"),
])
def test_plan_evaluates_the_lobes_when_the_table_does_not_apply(overrides, why):
    plan = build_plan(load_scene(default_scene_path(), overrides=list(overrides)))
    assert "MW_DUAL_TABLE" not in plan.constants["hair_oit"]
    assert "bake_dual_response" not in plan.passes
    d = _decision(plan)
    assert not d.enabled and why in d.reason


def test_bad_dual_response_is_a_scene_error_naming_the_choices():
    with pytest.raises(SceneError, match=r"dual_response.*table.*analytic"):
        load_scene(default_scene_path(), overrides=["effects.dual_response='lobes'"])


@pytest.mark.parametrize("name", ["default", "backlit"])
def test_table_render_agrees_with_the_analytic_response(renderer, name):
    """Mean FLIP ≤ 0.01 (issue 21's band) between the table and the analytic response, both
    with the default split evaluation; and multiple scattering shows: without it the image
    differs by far more."""
    scene = bundled_scene(name, *SMALL)
    model = renderer.load_hair(scene)
    table = renderer.render_hair(model, scene, hdr=False)
    assert table.plan.constants["hair_oit"].get("MW_DUAL_TABLE") is True
    lobes = renderer.render_hair(model, scene.with_overrides(["effects.dual_response='analytic'"]),
                                 hdr=False)
    none = renderer.render_hair(model, scene.with_overrides(
        ["effects.multiple_scattering='none'"]), hdr=False)
    agree = compare_images(lobes.image, table.image, max_abs=1.0, max_flip=0.01)
    assert agree.passed, agree.describe()
    apart = compare_images(none.image, table.image, max_abs=1.0, max_flip=0.0)
    assert apart.mean_flip > 5 * agree.mean_flip, (apart.mean_flip, agree.mean_flip)
    print(name, "table vs analytic mean FLIP", agree.mean_flip, "vs none", apart.mean_flip)
