"""The plan's multiple-scattering decision (``plan/multiple.py``): "none" bakes, compiles and
runs nothing dual; "dual" adds the bake_dual pass, the LUT channels and the constant, or culls
when its bound says so; the bound is honest against the reference response."""

from __future__ import annotations

import math

import numpy as np
import pytest
from support.frame_counts import frame_dispatches
from support.probe import bundled_scene

from marschner_wgpu import MarschnerParams
from marschner_wgpu.model import dual
from marschner_wgpu.model import reference as ref
from marschner_wgpu.plan import build_plan
from marschner_wgpu.plan.multiple import dual_added_bound


def test_dual_is_planned_when_asked():
    plan = build_plan(bundled_scene("default", 'effects.multiple_scattering="dual"'))
    assert "bake_dual" in plan.passes and plan.passes.index("bake_dual") < plan.passes.index(
        "hair_oit")
    assert "dual_A_b" in plan.luts and plan.constants["hair"]["MW_MULTIPLE_SCATTERING"] is True
    assert "bake_dual" in plan.constants
    assert "multiple scattering" in plan.explain()
    d = {x["effect"]: x for x in plan.to_json_dict()["decisions"]}
    assert d["multiple scattering"]["enabled"] and "bound" in d["multiple scattering"]["reason"]


def test_none_turns_everything_dual_off():
    """"none" with the environment term off (the table's other reader): no dual anything.
    With the environment term on, its table is baked, but dual scattering stays off."""
    plan = build_plan(bundled_scene("default", 'effects.multiple_scattering="none"',
                                    "effects.ambient=false"))
    assert "bake_dual" not in plan.passes and "bake_dual" not in plan.constants
    assert not any(x.startswith("dual_") for x in plan.luts)
    assert "MW_MULTIPLE_SCATTERING" not in plan.constants["hair"]  # the WGSL default: false
    assert "- multiple scattering: effects.multiple_scattering = 'none'" in plan.explain()
    env = build_plan(bundled_scene("default", 'effects.multiple_scattering="none"'))
    assert env.ambient and "bake_dual" in env.passes and "dual_A_b" in env.luts
    assert "MW_MULTIPLE_SCATTERING" not in env.constants["hair"]
    assert not {d.effect: d for d in env.decisions}["multiple scattering"].enabled


def test_none_bakes_and_runs_nothing_dual(renderer, monkeypatch):
    """With the cache cleared (and no stored bake: the persistent cache off), a "none" LUT
    render records exactly the M and N dispatches (``gpu.stats``: only bakes dispatch) and the
    same scene with "dual" one more (bake_dual)."""
    monkeypatch.setenv("MARSCHNER_WGPU_CACHE", "off")
    from support.probe import physics_setup

    from marschner_wgpu import gpu
    from marschner_wgpu.bake import clear_cache

    model, _, _, _ = physics_setup(64, diffuse=False)
    base = ("render.shading=lut", "render.lut_size=64", "render.width=64", "render.height=64",
            "effects.auto_cull=false")
    counts = {}
    for mode in ("none", "dual"):
        scene = bundled_scene("physics_strand", f'effects.multiple_scattering="{mode}"', *base)
        clear_cache()
        before = gpu.stats.dispatches
        result = renderer.render_hair(model, scene)
        counts[mode] = gpu.stats.dispatches - before - frame_dispatches(result)
        assert ("bake_dual" in result.plan.passes) == (mode == "dual")
    assert counts == {"none": 2, "dual": 4}  # dual: bake_dual and bake_dual_response


def test_analytic_dual_bakes_the_dual_table_alone(renderer, monkeypatch):
    """Analytic shading samples no M/N LUT: with dual on, the render records one dispatch
    (bake_dual, no M/N bake of no lobes) and draws the same bytes as with LUTs whose M and N
    were baked (the earlier, wasted bake). No stored bake: the persistent cache off."""
    monkeypatch.setenv("MARSCHNER_WGPU_CACHE", "off")
    from support.probe import physics_setup

    from marschner_wgpu import gpu
    from marschner_wgpu.bake import bake_luts, clear_cache
    from marschner_wgpu.render import Renderer

    model, _, _, _ = physics_setup(64, diffuse=False)
    scene = bundled_scene("physics_strand", 'effects.multiple_scattering="dual"',
                          "render.shading=analytic", "render.lut_size=64", "render.width=64",
                          "render.height=64", "effects.auto_cull=false")
    clear_cache()
    before = gpu.stats.dispatches
    result = renderer.render_hair(model, scene)
    # bake_dual and bake_dual_response
    assert gpu.stats.dispatches - before - frame_dispatches(result) == 2
    plan = result.plan
    assert "bake_dual" in plan.passes and "bake_m" not in plan.passes
    full = bake_luts(plan.params, m_size=plan.lut_size, n_size=plan.lut_size,
                     format=plan.lut_format, lobes=(), n_axis=plan.n_axis, dual=True)
    assert full.mn
    other = Renderer(luts=full).render_hair(model, scene)
    np.testing.assert_array_equal(other.hdr, result.hdr)
    assert result.hdr.any()


def test_dual_only_luts_refuse_a_readback_and_need_dual(device):
    from marschner_wgpu.bake import bake_luts
    from marschner_wgpu.errors import ArgumentError

    p = MarschnerParams()
    only = bake_luts(p, dual=True, mn=False)
    assert not only.mn and only.dual_view is not None and only.m_size == 16
    assert bake_luts(p, m_size=32, dual=True, mn=False) is only  # sizes are not its key
    with pytest.raises(ArgumentError, match="lut_dual only"):
        only.to_numpy()
    with pytest.raises(ArgumentError, match="expected dual=True"):
        bake_luts(p, mn=False)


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
    where R's Fresnel → 1 and ā_b ≈ 0.8 whatever the colour): 0.90 per unit irradiance with
    d_f = 0.3 (1.43 with [Z08]'s 0.7), ≈ 3e3 8-bit steps for E = 1 — dual is not culled for
    black hair by this bound (the cull threshold is 0.5 of a step)."""
    b = dual_added_bound(MarschnerParams.from_melanin(8.0))
    assert 0.5 < b.max() < 2.0


#: Materials of the estimate's band: blond and black (melanin 0.3 and 8; their bounds are
#: the ones the tests above compute, so the band costs only the coarse table). Measured
#: estimate ÷ bound per channel: 0.94–1.15 over these and six more (brown, σ_a 0.1–30, a 2°
#: and a 15° R lobe, [M03]'s printed M, η = 1.9): docs/cache.md.
ESTIMATE_MATERIALS = [MarschnerParams.from_melanin(0.3), MarschnerParams.from_melanin(8.0)]


@pytest.mark.parametrize("params", ESTIMATE_MATERIALS, ids=["blond", "black"])
def test_the_coarse_estimate_is_within_a_band_of_the_bound(params):
    """dual_added_estimate (the coarse grid) against dual_added_bound: within [0.8, 1.25] per
    channel, so an estimate ≥ ESTIMATE_FACTOR (4) × the threshold implies a bound ≥ 3.2 ×
    the threshold: the decision is the bound's."""
    from marschner_wgpu.plan.multiple import ESTIMATE_FACTOR, dual_added_estimate

    ratio = dual_added_estimate(params) / dual_added_bound(params)
    assert np.all((ratio >= 0.8) & (ratio <= 1.25)), ratio
    assert ESTIMATE_FACTOR * 0.8 > 1.0


def test_far_above_the_threshold_the_bound_is_not_computed(monkeypatch):
    """The default scene's estimate is ≈ 2e4 8-bit steps, ≫ 4 × 0.5: dual scattering is
    planned without the full table (its computation would raise here), and the reason says
    the number is an estimate. A black, −16 EV frame's estimate is close to the threshold: the
    bound is computed and decides (it culls)."""
    import marschner_wgpu.plan.multiple as multiple

    calls = []

    def full(params):  # the bound's place in the flow; its value: the estimate (cheap)
        calls.append(params)
        return multiple.dual_added_estimate(params)

    monkeypatch.setattr(multiple, "dual_added_bound", full)
    plan = build_plan(bundled_scene("default"))
    d = {x.effect: x for x in plan.decisions}["multiple scattering"]
    assert d.enabled and "estimated bound" in d.reason and not calls
    dark = build_plan(bundled_scene("default", "render.exposure=-16.0",
                                    "material.sigma_a=[8.0, 12.0, 20.0]"))
    d = {x.effect: x for x in dark.decisions}["multiple scattering"]
    assert len(calls) == 1 and not d.enabled and "estimated" not in d.reason
