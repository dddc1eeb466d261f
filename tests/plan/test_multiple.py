"""The plan's multiple-scattering decision (``plan/multiple.py``): "none" bakes, compiles and
runs nothing dual; "dual" adds the bake_dual pass, the LUT channels and the constant, or culls
when its bound says so; the bound is honest against the reference response."""

from __future__ import annotations

import math

import numpy as np
from support.probe import bundled_scene

from marschner_wgpu import MarschnerParams
from marschner_wgpu.model import dual
from marschner_wgpu.model import reference as ref
from marschner_wgpu.plan import build_plan
from marschner_wgpu.plan.multiple import dual_added_bound


def test_dual_is_planned_when_asked():
    plan = build_plan(bundled_scene("default", 'effects.multiple_scattering="dual"'))
    assert "bake_dual" in plan.passes and plan.passes.index("bake_dual") < plan.passes.index(
        "hair")
    assert "dual_A_b" in plan.luts and plan.constants["hair"]["MW_MULTIPLE_SCATTERING"] is True
    assert "bake_dual" in plan.constants
    assert "multiple scattering" in plan.explain()
    d = {x["effect"]: x for x in plan.to_json_dict()["decisions"]}
    assert d["multiple scattering"]["enabled"] and "bound" in d["multiple scattering"]["reason"]


def test_none_turns_everything_dual_off():
    plan = build_plan(bundled_scene("default", 'effects.multiple_scattering="none"'))
    assert "bake_dual" not in plan.passes and "bake_dual" not in plan.constants
    assert not any(x.startswith("dual_") for x in plan.luts)
    assert "MW_MULTIPLE_SCATTERING" not in plan.constants["hair"]  # the WGSL default: false
    assert "- multiple scattering: effects.multiple_scattering = 'none'" in plan.explain()


def test_none_bakes_and_runs_nothing_dual(renderer):
    from support.probe import physics_setup

    from marschner_wgpu.bake import clear_cache

    model, scene, _, _ = physics_setup(64, diffuse=False)
    scene_none = bundled_scene("physics_strand", 'effects.multiple_scattering="none"',
                               "render.shading=lut", "render.lut_size=64",
                               "render.width=64", "render.height=64")
    clear_cache()
    result = renderer.render_hair(model, scene_none)
    assert "bake_dual" not in result.plan.passes
    from marschner_wgpu.bake import _cache  # noqa: PLC2701 (the test inspects the cache)

    assert all(luts.dual_texture is None for luts in _cache.values())


def test_kajiya_kay_has_no_dual():
    plan = build_plan(bundled_scene("default", "render.shading=kajiya-kay"))
    assert "bake_dual" not in plan.passes


def test_bound_is_above_the_reference_response():
    """The bound ≥ F − e^(−n)S (S = 0) over a grid of θ_i, θ_r and n (blond)."""
    p = MarschnerParams.from_melanin(0.3)
    bound = dual_added_bound(p)
    t = dual.dual_table(p)
    tr = np.linspace(-1.5, 1.5, 61)
    for i in range(0, dual.DUAL_SIZE, 7):
        si = np.full(tr.shape, math.sin(t["theta"][i]))
        sr = np.sin(tr)
        cd = ref.cos_theta_d_from_sines(si, sr)
        at = {k: np.broadcast_to(t[k][i], tr.shape + (3,)) for k in dual.DUAL_ROWS}
        for n in (0.0, 0.5, 1.0, 3.0, 10.0):
            f = dual.dual_response(si, sr, cd, np.full(tr.shape, n), np.zeros(tr.shape + (3,)),
                                   at, at, p)
            assert np.all(f <= bound), (i, n)


def test_black_hair_bound_measured():
    """Black hair (melanin 8): the bound is dominated by the grazing columns (θ = ±90°,
    where R's Fresnel → 1 and ā_b ≈ 0.8 whatever the colour): 1.43 per unit irradiance,
    ≈ 4.7e3 8-bit steps for E = 1 — dual is not culled for black hair by this bound."""
    b = dual_added_bound(MarschnerParams.from_melanin(8.0))
    assert 1.0 < b.max() < 2.0
