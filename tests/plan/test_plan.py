"""The effect plan: each decision for a set of scenes, and the honesty of the cull bounds."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from marschner_wgpu import MarschnerParams, SceneError
from marschner_wgpu import plan as planmod
from marschner_wgpu import reference as ref
from marschner_wgpu.model import dual
from marschner_wgpu.plan import build_plan, lobe_radiance_bound
from marschner_wgpu.scene import load_scene

BLACK = [20.0, 30.0, 40.0]  # σ_a of very dark hair: TT and TRT are invisible
#: The LUT channels of the dual table (docs/lut-format.md, lut_dual: rows 0–8), baked after the
#: M and N channels whenever dual scattering or the environment (ambient) term runs.
DUAL_LUTS = ("dual_a_f", "dual_a_b", "dual_A_b", "dual_delta_b", "dual_sigma_b", "dual_beta_f",
             "dual_NG_R", "dual_NG_TT", "dual_NG_TRT")
#: Both readers of the dual table off, for tests about the M/N channels of the lobes alone.
NO_DUAL = {"multiple_scattering": "none", "ambient": False}


def plan_of(d, **kw):
    return build_plan(load_scene(d), **kw)


def test_default_plan_runs_everything():
    p = plan_of({})
    assert p.lobes == ("R", "TT", "TRT") and p.culled == ()
    # effects.shadows = "auto": deep opacity maps; the hair is single-sampled and
    # coverage-weighted (issue 17): under MSAA the head's depth is drawn again, single-sampled,
    # for the hair's depth test; the dual table serves dual scattering and the environment.
    # The deep maps' hair is splatted in compute (effects.shadow_raster = "auto").
    assert p.passes == ("bake_m", "bake_n", "bake_dual", "bake_dual_response",
                        "shadow_depth", "shadow_splat", "shadow_resolve",
                        "head", "head_depth", "eye_splat", "eye_resolve", "eye_cut", "hair_oit",
                        "oit_composite", "tonemap")
    assert p.primitive == "line" and p.strand_width_px is None  # no model: width unknown
    assert p.luts == ("M_R", "M_TT", "M_TRT", "cos_theta_d", "N_R", "N_TT", "N_TRT") + DUAL_LUTS
    # the Kajiya–Kay filler is off by default (issue 16: dual scattering is its physical form)
    assert p.rgb and not p.diffuse and p.ambient and p.head_pass and p.msaa == 4
    assert p.constants["hair"] == {
        "MW_SHADING": 2, "MW_LOBE_R": True, "MW_LOBE_TT": True, "MW_LOBE_TRT": True,
        "MW_RGB": True, "MW_DIFFUSE": False, "MW_AMBIENT": True, "MW_LIGHT_COUNT": 2,
        "MW_PER_VERTEX": False, "MW_N_AXIS_PHI": True, "MW_TRT_CAUSTIC": True,
        "MW_ABSORPTION_PAPER": False, "MW_ECCENTRIC": False, "MW_SHADOWS": 2,
        "MW_SHADOW_LAYERS": 16, "MW_MULTIPLE_SCATTERING": True,
        "MW_SMOOTH_PER_VERTEX": True, "MW_DUAL_TABLE": True}  # plan.evaluation (issue 21)
    # the dual bake: the material's modes, and the quadrature of the float64 table it mirrors
    assert p.constants["bake_dual"] == {"MW_TRT_CAUSTIC": True, "MW_ABSORPTION_PAPER": False,
                                        "MW_DUAL_THETA_R": dual.DUAL_THETA_R,
                                        "MW_DUAL_PHI": dual.DUAL_PHI}
    assert p.constants["bake_n"]["MW_TRT_CAUSTIC"] is True
    assert p.constants["bake_n"]["MW_SUPERSAMPLE"] == 1
    # the head reads the same shadow maps as the hair (deep, 16 planes)
    assert p.constants["head"] == {"MW_SHADOWS": 2, "MW_SHADOW_LAYERS": 16,
                                   "MW_HEAD_FORWARD": True}


def test_only_requested_lobes_are_baked_and_compiled():
    p = plan_of({"effects": {"lobes": ["R", "TT"], **NO_DUAL}})
    assert p.lobes == ("R", "TT")
    assert p.luts == ("M_R", "M_TT", "cos_theta_d", "N_R", "N_TT")
    for name in ("bake_m", "bake_n", "hair", "hair_oit"):
        assert p.constants[name]["MW_LOBE_TRT"] is False
        assert p.constants[name]["MW_LOBE_TT"] is True
    assert any(d.effect == "lobe TRT" and not d.enabled and "effects.lobes" in d.reason
               for d in p.decisions)


def test_dark_hair_culls_tt_and_trt_with_recorded_bound():
    p = plan_of({"material": {"sigma_a": BLACK}, "effects": NO_DUAL})
    assert p.lobes == ("R",)
    assert [c.effect for c in p.culled] == ["lobe TT", "lobe TRT"]
    assert all(c.bound < planmod.CULL_THRESHOLD_8BIT for c in p.culled)
    assert p.luts == ("M_R", "cos_theta_d", "N_R")
    full = plan_of({"material": {"sigma_a": BLACK}, "effects": {"auto_cull": False}})
    assert full.lobes == ("R", "TT", "TRT") and full.culled == ()


def test_brighter_exposure_keeps_what_darker_culls():
    base = {"material": {"sigma_a": 14.0}}
    dark = plan_of({**base, "render": {"exposure": -4.0}})
    bright = plan_of({**base, "render": {"exposure": 8.0}})
    assert "TT" not in dark.lobes and "TT" in bright.lobes


def test_no_lights_means_no_specular_no_diffuse_no_bake():
    """No lights: no lobe, no M/N bake; the environment term still runs and bakes the dual
    table alone (it needs ā_f, ā_b, Ā_b), and dual scattering of no light is off."""
    p = plan_of({"lights": [], "effects": {"diffuse": True}})
    assert p.lobes == () and not p.diffuse and p.ambient
    assert "bake_m" not in p.passes and "bake_n" not in p.passes
    assert "bake_dual" in p.passes and p.luts == DUAL_LUTS
    assert p.constants["hair"]["MW_LIGHT_COUNT"] == 0
    assert "bake_n" not in p.constants
    assert "MW_MULTIPLE_SCATTERING" not in p.constants["hair"]


def test_head_off_and_kajiya_kay():
    p = plan_of({"head": {"enabled": False}, "render": {"shading": "kajiya-kay"}})
    assert p.passes == ("eye_splat", "eye_resolve", "eye_cut", "hair_oit", "oit_composite",
                        "tonemap") and p.luts == () and p.lobes == ()
    assert p.constants["hair"]["MW_SHADING"] == 1


def test_single_channel_and_flat_baseline():
    p = plan_of({"material": {"sigma_a": 0.5}})
    assert not p.rgb and p.constants["bake_n"]["MW_RGB"] is False
    f = build_plan(load_scene({}), shading="flat")
    assert f.constants["hair"]["MW_SHADING"] == 0 and not f.diffuse and not f.ambient
    assert f.luts == ()


def test_point_light_without_bounds_is_never_culled():
    scene = {"material": {"sigma_a": BLACK},
             "lights": [{"type": "point", "position": [0, 1, 3], "intensity": 1.0}]}
    assert plan_of(scene).lobes == ("R", "TT", "TRT")
    far = plan_of(scene, hair_bounds=([-1, -1, -1], [1, 1, 1]))
    assert far.lobes == ("R",)
    inside = plan_of({**scene, "lights": [{"type": "point", "position": [0, 0, 0]}]},
                     hair_bounds=([-1, -1, -1], [1, 1, 1]))
    assert inside.lobes == ("R", "TT", "TRT")


def test_shadows_with_a_point_light_are_a_clear_scene_error():
    """Shadows are implemented for directional lights (issue 9; tests/test_shadows.py)."""
    with pytest.raises(SceneError, match=r"directional lights only: lights\[0\] is a point"):
        plan_of({"effects": {"shadows": "opacity"},
                 "lights": [{"type": "point", "position": [0, 1, 3]}]})


def test_plan_json_keys():
    d = json.loads(plan_of({"material": {"sigma_a": BLACK}}).to_json())
    for k in ("lobes", "culled", "passes", "luts", "constants"):
        assert k in d
    assert set(d["culled"][0]) == {"effect", "reason", "bound"}
    assert "Effect plan" in plan_of({}).explain()


@np.errstate(under="ignore")  # tails multiply to below f64 range: 0 is right
def _per_lobe_s(params, ti, tr, phi):
    td = 0.5 * (tr - ti)
    m = ref.longitudinal(ti, tr, params)
    n = ref.azimuthal(phi, td, params, phi_h=phi / 2)
    return np.minimum(m[..., :, None] * n / np.maximum(np.cos(td) ** 2,
                                                       ref.COS2_THETA_D_MIN)[..., None, None],
                      ref.S_MAX)


@pytest.mark.parametrize("params", [
    MarschnerParams(),
    MarschnerParams(sigma_a=0.0, trt="plain", beta_r_deg=0.5),
    MarschnerParams(sigma_a=(1.0, 3.0, 6.0), absorption="paper", eccentricity=0.85),
    MarschnerParams(sigma_a=5.0, glint_scale=5.0, caustic_width_deg=10.0),
])
def test_bound_is_an_upper_bound_of_every_lobe(params):
    rng = np.random.default_rng(7)
    n = 200_000
    ti = rng.uniform(-math.pi / 2, math.pi / 2, n)
    tr = np.concatenate([rng.uniform(-math.pi / 2, math.pi / 2, n // 2),
                         -ti[: n // 2] + rng.normal(0, 0.05, n // 2)])  # near θ_h = 0
    tr = np.clip(tr, -math.pi / 2, math.pi / 2)
    phi = rng.uniform(-math.pi, math.pi, n)
    s = _per_lobe_s(params, ti, tr, phi)  # (n, lobe, colour)
    for p, lobe in enumerate(("R", "TT", "TRT")):
        bound = lobe_radiance_bound(params, lobe)
        assert np.all(s[:, p, :].max(axis=0) <= bound + 1e-12), lobe


@pytest.mark.parametrize("params", [
    MarschnerParams(),
    MarschnerParams(sigma_a=0.0, beta_r_deg=10.0, alpha_r_deg=-10.0),
    MarschnerParams(sigma_a=(0.2, 0.5, 1.0), absorption="paper", eta=1.3, beta_r_deg=5.0),
])
@pytest.mark.parametrize("kappa", [1.0, 0.95, 0.7, 0.3, 0.0, -0.6, -1.0])
@np.errstate(under="ignore")
def test_tt_geometric_bound_is_an_upper_bound(params, kappa):
    """Over a dense (θ_i, θ_r, φ) grid with edges, every configuration whose L·V ≥ κ has
    S_TT·cos θ_i below ``tt_geometric_bound(κ)`` (and the LUT variant is no smaller)."""
    th = np.concatenate([np.linspace(-math.pi / 2, math.pi / 2, 61), [0.0, 0.13]])
    ph = np.concatenate([np.linspace(0.0, math.pi, 61), [2 * math.asin(1 / params.eta)]])
    ti, tr, phi = np.meshgrid(th, th, ph, indexing="ij")
    lv = np.sin(ti) * np.sin(tr) + np.cos(ti) * np.cos(tr) * np.cos(phi)
    keep = lv >= kappa - 1e-12
    ti, tr, phi = ti[keep], tr[keep], phi[keep]
    td = 0.5 * (tr - ti)
    m_tt = ref.longitudinal(ti, tr, params)[:, 1]
    n_tt = ref.azimuthal(phi, td, params)[:, 1, :]
    s_tt = np.minimum(m_tt[:, None] * n_tt / np.maximum(np.cos(td) ** 2,
                                                       ref.COS2_THETA_D_MIN)[:, None],
                      ref.S_MAX) * np.cos(ti)[:, None]
    bound = planmod.tt_geometric_bound(params, kappa)
    assert np.all(s_tt.max(axis=0) <= bound * (1 + 1e-12) + 1e-300)
    lut_bound = planmod.tt_geometric_bound(params, kappa, lut=(64, 64, "cos_phi"))
    assert np.all(lut_bound >= bound)
    # and it is not vacuous: far below the direction-free bound when the light is near V
    if kappa >= 0.7:
        assert np.all(bound < 1e-6 * lobe_radiance_bound(params, "TT") + 1e-300)


def test_front_light_culls_tt_by_light_direction_with_hair_bounds():
    from marschner_wgpu.render import plan_for

    # the default scene's key light alone (its rim light is behind the hair, where TT shows)
    key = {"type": "directional", "direction": [-1.0, 1.0, 1.5], "intensity": 3.0}
    scene = load_scene({"head": {"enabled": False}, "hair": {"strands": 50}, "lights": [key]})
    p = plan_for(scene)  # the key light is on the camera's side
    assert "TT" not in p.lobes
    assert any(c.effect == "lobe TT" and "light-direction bound" in c.reason for c in p.culled)
    # without hair bounds the light direction cannot be used
    assert "TT" in build_plan(scene).lobes
    back = scene.with_overrides(["lights[0].direction=[0.3, 0.5, -1.0]"])
    assert "TT" in plan_for(back).lobes


def test_bad_arguments_are_argument_errors():
    from marschner_wgpu.errors import ArgumentError

    with pytest.raises(ArgumentError, match="shading = 'toon' is invalid: expected one of"):
        plan_of({}, shading="toon")
    with pytest.raises(ArgumentError, match="lobe = 'TTT' is invalid"):
        lobe_radiance_bound(MarschnerParams(), "TTT")
    with pytest.raises(ArgumentError, match="lobe"):
        planmod.lut_lobe_bound(MarschnerParams(), "X", 16, "phi")
    assert build_plan(load_scene({}), shading="flat").shading == "flat"  # the bench baseline
