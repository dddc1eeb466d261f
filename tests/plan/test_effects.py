"""Simulate only the effects a scene calls for (issue 7): the plan's decisions on the bundled
scenes and variants (extending ``test_plan.py``), proof from ``gpu.stats`` and the baked LUTs
that excluded work did not run, the 8-bit error of automatic culling, the golden of a scene
that enables everything, and the ``render --explain / --plan-json / --dry-run`` CLI.

Renders are ≤ 256² (lavapipe has 2 CPU cores); most are 128².
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from support.frame_counts import frame_dispatches

from marschner_wgpu import bake, gpu
from marschner_wgpu import plan as planmod
from marschner_wgpu.plan import bounds as planbounds
from marschner_wgpu.plan import build_plan
from marschner_wgpu.render import plan_for
from marschner_wgpu.scene import assets_dir, load_scene

SMALL = ("render.width=128", "render.height=128")
BLACK = "material.sigma_a=[20.0, 30.0, 40.0]"  # very dark hair: TT and TRT invisible
# Every effect the default scene asks for, with automatic culling off. The Kajiya–Kay diffuse
# filler is not among them: it is off by default (issue 16), dual scattering is its physical form.
ALL_ON = ("effects.lobes=['R', 'TT', 'TRT']", "effects.ambient=true",
          "effects.multiple_scattering='dual'", "effects.auto_cull=false")
# Both readers of the dual table (dual scattering, the environment term) off, for tests about
# the M/N bake of the lobes alone.
NO_DUAL = ("effects.multiple_scattering='none'", "effects.ambient=false")
# The dual table's LUT channels (docs/lut-format.md, lut_dual rows 0–8).
DUAL_LUTS = ("dual_a_f", "dual_a_b", "dual_A_b", "dual_delta_b", "dual_sigma_b", "dual_beta_f",
             "dual_NG_R", "dual_NG_TT", "dual_NG_TRT")


def _scene(name: str, *overrides: str):
    return load_scene(assets_dir() / "scenes" / f"{name}.toml", overrides=list(overrides))


def _decision(plan, effect: str):
    (d,) = [d for d in plan.decisions if d.effect == effect]
    return d


# --- plans of the bundled scenes and of variants (CPU only) -----------------------------------


def test_minimal_scene_plans_as_the_default():
    assert _scene("minimal").replace(source=None) == load_scene({})
    assert build_plan(_scene("minimal")).to_json() == build_plan(_scene("default")).to_json()


def test_backlit_plan_two_lights_nothing_culled():
    p = build_plan(_scene("backlit"))
    assert p.lobes == ("R", "TT", "TRT") and p.culled == ()
    assert p.light_count == 2 and p.constants["hair"]["MW_LIGHT_COUNT"] == 2
    assert p.passes == ("bake_m", "bake_n", "bake_dual", "bake_dual_response",
                        "shadow_depth", "shadow_splat", "shadow_resolve",
                        "head", "head_depth", "eye_splat", "eye_resolve", "eye_cut", "hair_oit",
                        "oit_composite", "tonemap")
    # every enabled lobe's bound is recorded in its decision, and is above the threshold
    for lobe in ("R", "TT", "TRT"):
        d = _decision(p, f"lobe {lobe}")
        assert d.enabled and "above the cull threshold" in d.reason


def test_single_channel_plan():
    p = build_plan(_scene("single_channel"))
    assert not p.rgb
    assert not _decision(p, "RGB absorption").enabled
    assert p.constants["bake_n"]["MW_RGB"] is False and p.constants["hair"]["MW_RGB"] is False
    assert p.head_pass  # the [head] section is left out: the default head is drawn


def test_physics_strand_plan_analytic_no_bake_no_fillers():
    p = build_plan(_scene("physics_strand"))
    assert p.shading == "analytic" and p.constants["hair"]["MW_SHADING"] == 3
    assert p.lobes == ("R", "TT", "TRT")  # analytic evaluates the lobes, auto_cull off
    # single scattering, unshadowed (the scene turns dual scattering and shadows off): no LUT
    assert p.luts == () and "bake_n" not in p.constants and "bake_m" not in p.constants
    assert p.passes == ("eye_splat", "eye_resolve", "eye_cut", "hair_oit", "oit_composite",
                        "tonemap")
    assert not p.diffuse and not p.ambient and not p.head_pass
    assert _decision(p, "diffuse").reason == "off in effects"
    assert _decision(p, "head pass").reason == "head.enabled = false"
    assert not _decision(p, "MSAA").enabled


@pytest.mark.parametrize(("overrides", "effect", "reason"), [
    # the filler is off by default: each diffuse case asks for it, so its own reason shows
    (["effects.diffuse=true", "material.diffuse_strength=0.0"], "diffuse",
     "diffuse_strength or diffuse_color is zero"),
    (["effects.diffuse=true", "material.diffuse_color=[0.0, 0.0, 0.0]"], "diffuse",
     "diffuse_strength or diffuse_color is zero"),
    (["effects.diffuse=true", "lights=[]"], "diffuse", "the scene has no lights"),
    ([], "diffuse", "off in effects"),
    (["material.ambient_color=[0.0, 0.0, 0.0]"], "ambient", "ambient_color is black"),
    (["effects.ambient=false"], "ambient", "off in effects"),
    (["render.shading='kajiya-kay'"], "lobe R", "shading 'kajiya-kay' has no Marschner lobes"),
    (["lights=[]"], "lobe TT", "the scene has no lights"),
])
def test_each_dropped_filler_and_lobe_says_why(overrides, effect, reason):
    p = build_plan(_scene("default", *overrides))
    d = _decision(p, effect)
    assert not d.enabled and d.reason == reason
    key = {"diffuse": "MW_DIFFUSE", "ambient": "MW_AMBIENT"}.get(effect)
    if key:
        assert p.constants["hair"][key] is False


def test_material_modes_reach_the_bake_constants():
    p = build_plan(_scene("default", "material.trt='plain'", "material.absorption='paper'",
                          "render.supersample=3", "render.shading_rate='vertex'",
                          "render.msaa=1"))
    n = p.constants["bake_n"]
    assert n["MW_TRT_CAUSTIC"] is False and n["MW_ABSORPTION_PAPER"] is True
    assert n["MW_SUPERSAMPLE"] == 3
    assert p.constants["hair"]["MW_PER_VERTEX"] is True
    assert not _decision(p, "MSAA").enabled and p.msaa == 1


MELANIN_8 = "material.sigma_a=[3.352, 5.576, 10.96]"  # MarschnerParams.from_melanin(8): black


def test_black_hair_culls_trt_only_by_the_lut_texel_bound():
    """Black hair (melanin 8) under the default light: the LUT texel bound drops TRT and keeps
    TT; the direction-free bound alone (analytic shading) drops nothing; +6 EV keeps all."""
    dark = build_plan(_scene("default", MELANIN_8, *NO_DUAL))
    assert dark.lobes == ("R", "TT") and [c.effect for c in dark.culled] == ["lobe TRT"]
    assert "LUT texel bound" in dark.culled[0].reason
    assert dark.luts == ("M_R", "M_TT", "cos_theta_d", "N_R", "N_TT")
    assert dark.constants["bake_n"]["MW_LOBE_TRT"] is False
    analytic = build_plan(_scene("default", MELANIN_8, "render.shading=analytic"))
    assert analytic.lobes == ("R", "TT", "TRT")
    bright = build_plan(_scene("default", MELANIN_8, "render.exposure=6.0"))
    assert bright.lobes == ("R", "TT", "TRT")


def test_dark_low_exposure_culls_trt_only_without_the_lut_bound():
    """Culling by exposure with the direction-free bound (analytic shading): dark (not black)
    hair at −2 EV keeps TT and drops TRT; the same hair at +2 EV keeps all three."""
    dark = build_plan(_scene("default", "render.exposure=-2.0", "render.shading=analytic",
                             "material.sigma_a=[8.0, 12.0, 20.0]"))
    assert dark.lobes == ("R", "TT") and [c.effect for c in dark.culled] == ["lobe TRT"]
    assert "direction-free bound" in dark.culled[0].reason
    bright = build_plan(_scene("default", "render.exposure=2.0", "render.shading=analytic",
                               "material.sigma_a=[8.0, 12.0, 20.0]"))
    assert bright.lobes == ("R", "TT", "TRT")


@pytest.mark.parametrize("lobe", ["TT", "TRT"])
@pytest.mark.parametrize("fmt", ["rgba16float", "rgba32float"])
def test_lut_texel_bound_covers_the_gpu_texels(lobe, fmt):
    """The bound's CPU texels, widened by the stated slack, are ≥ every texel the GPU bake
    wrote, row by row: the premise that makes the LUT texel bound honest."""
    params = load_scene({"material": {"sigma_a": [3.352, 5.576, 10.96]}}).material.params
    luts = bake.bake_luts(params, m_size=32, n_size=64, format=fmt, n_axis="cos_phi")
    gpu_n = np.asarray(luts.to_numpy()[f"N_{lobe}"], dtype=np.float64)
    cpu_n = np.asarray(planbounds._n_texels(params, 64, "cos_phi")[f"N_{lobe}"], np.float64)
    chan_max = cpu_n.max(axis=(0, 1))
    widened = cpu_n.max(axis=1) * (1 + planmod.LUT_BOUND_REL_SLACK) + (
        planmod.LUT_BOUND_ABS_SLACK * chan_max + planmod.F16_SUBNORMAL_STEP)
    assert np.all(gpu_n.max(axis=1) <= widened)
    # and the slack is not what carries it: the plain CPU maxima are within 1 % of the GPU's
    assert np.all(gpu_n.max(axis=1) <= cpu_n.max(axis=1) * 1.01 + 1e-7)


def test_explain_and_json_name_every_decision_and_bound():
    p = build_plan(_scene("backlit", BLACK))
    text = p.explain()
    for d in p.decisions:
        assert f"{d.effect}: {d.reason}" in text
    for c in p.culled:
        assert f"culled {c.effect}" in text and f"{c.bound:.3g}" in text
    doc = json.loads(p.to_json())
    assert doc == json.loads(json.dumps(p.to_json_dict()))
    assert doc["culled"] == [{"effect": c.effect, "reason": c.reason, "bound": c.bound}
                             for c in p.culled]
    assert doc["passes"] == list(p.passes) and doc["luts"] == list(p.luts)
    assert set(doc["constants"]) >= {"bake_m", "bake_n", "hair"}


def test_plan_for_bounds_point_lights_by_the_hair():
    """``plan_for`` (what the renderer builds) passes the drawn hair's box, so a distant
    point light on black hair is bounded and TT/TRT culled; ``build_plan`` without bounds
    cannot bound it and keeps them."""
    scene = _scene("default", BLACK, "lights=[{type='point', position=[0.0, 1.0, 8.0], "
                                     "intensity=20.0}]")
    assert build_plan(scene).lobes == ("R", "TT", "TRT")
    p = plan_for(scene)
    assert p.lobes == ("R",) and [c.effect for c in p.culled] == ["lobe TT", "lobe TRT"]


# --- excluded work does not run (gpu.stats, baked LUTs) ---------------------------------------


def _delta(fn):
    before = gpu.stats.snapshot()
    out = fn()
    after = gpu.stats.snapshot()
    return out, {k: after[k] - before[k] for k in after}


def _used_luts(plan):
    """The Luts the renderer sampled for ``plan``: the same key is a cache hit (no dispatch)."""
    luts, d = _delta(lambda: bake.bake_luts(plan.params, m_size=plan.lut_size,
                                            n_size=plan.lut_size, format=plan.lut_format,
                                            supersample=plan.supersample,
                                            lobes=plan.bake_lobes, n_axis=plan.n_axis,
                                            dual="bake_dual" in plan.passes))
    assert d["dispatches"] == 0, "expected the renderer's cached bake"
    return luts


@pytest.mark.parametrize("scene_name", ["default", "single_channel"])
def test_trt_off_bakes_but_writes_no_trt(renderer, scene_name, monkeypatch):
    monkeypatch.setenv("MARSCHNER_WGPU_CACHE", "off")  # no stored bake: the bake dispatches
    bake.clear_cache()
    # auto_cull off: with format-2 LUTs the light-direction bound proves TT invisible here
    # 3000 strands: the test is about what is baked and written, not the default's density
    off = _scene(scene_name, *SMALL, "render.lut_size=64", "effects.lobes=['R', 'TT']",
                 "effects.auto_cull=false", "hair.strands=3000", *NO_DUAL)
    res, d = _delta(lambda: renderer.render(off))
    assert d["dispatches"] == 2 + frame_dispatches(res)  # bake_m and bake_n ran
    assert res.plan.bake_lobes == ("R", "TT")
    luts = _used_luts(res.plan)
    a = luts.to_numpy()
    assert luts.n_layers == 1  # RGB: no second (N_TRT) layer allocated; single: one anyway
    assert not a["N_TRT"].any() and not a["M"][..., 2].any()  # TRT channels never written
    assert a["N_TT"].max() > 0 and a["M"][..., 1].max() > 0
    full, d = _delta(lambda: renderer.render(off.with_overrides(ALL_ON)))
    # bake_m, bake_n and bake_dual (ALL_ON reads the dual table), and bake_dual_response
    # with dual scattering
    assert d["dispatches"] == 3 + ("bake_dual_response" in full.plan.passes) + (
        frame_dispatches(full))
    full_luts = _used_luts(full.plan)
    assert full_luts.n_layers == (2 if off.material.params.rgb else 1)
    assert full_luts.to_numpy()["N_TRT"].max() > 0


@pytest.mark.parametrize(("overrides", "dual_table"), [
    (["render.shading='kajiya-kay'"], False),
    # the Marschner environment (ambient) term still needs the dual table: one dispatch
    (["lights=[]"], True),
])
def test_no_lobes_means_no_bake_dispatch(renderer, overrides, dual_table, monkeypatch):
    monkeypatch.setenv("MARSCHNER_WGPU_CACHE", "off")  # no stored bake: the bake dispatches
    bake.clear_cache()
    res, d = _delta(lambda: renderer.render(_scene("default", *SMALL, *overrides)))
    assert d["dispatches"] == (1 if dual_table else 0) + frame_dispatches(res)
    assert "bake_m" not in res.plan.passes and "bake_n" not in res.plan.passes
    assert ("bake_dual" in res.plan.passes) == dual_table
    assert res.plan.luts == (DUAL_LUTS if dual_table else ())
    assert res.image[..., :3].max() > 0  # still a picture (head, ambient)


def test_head_disabled_draws_one_fewer(renderer):
    # 6000 strands × 32 points fit one hair pass (geometry.PASS_POINTS): one draw per chunk
    scene = _scene("default", *SMALL, "render.msaa=1", "effects.shadows=none",
                   "hair.strands=6000")
    renderer.render(scene)  # warm: bake and pipelines
    with_head, d_on = _delta(lambda: renderer.render(scene))
    no_head, d_off = _delta(lambda: renderer.render(scene.with_overrides(["head.enabled=false"])))
    assert "head" in with_head.plan.passes and "head" not in no_head.plan.passes
    assert with_head.stats["chunks"] == no_head.stats["chunks"]
    assert d_on["draws"] - d_off["draws"] == 1  # the head is one indexed draw
    # head + hair chunks × hair_oit + the eye splat's resolve (ℓ₀) + eye cut + OIT
    # composite + tonemap; the eye splat's dispatches are not draws
    assert d_on["draws"] == with_head.stats["chunks"] + 5


# --- auto-culled vs forced full render ---------------------------------------------------------

#: The default scene's key light alone: the default has a rim light behind the head too
#: (issue 23), whose forward scattering no front-lit case may cull.
KEY_ONLY = "lights=[{direction=[-1.0, 1.0, 1.5], intensity=3.0}]"

CULL_SCENES = {
    "very dark hair, front-lit": ("default", [KEY_ONLY, BLACK], ["lobe TT", "lobe TRT"]),
    "very dark hair, back-lit": ("backlit", [BLACK], ["lobe TT", "lobe TRT"]),
    "dark hair, −2 EV": ("default", [KEY_ONLY, "render.exposure=-2.0",
                                     "material.sigma_a=[8.0, 12.0, 20.0]"],
                         ["lobe TT", "lobe TRT"]),
    "dark hair back-lit, −3 EV": ("backlit", ["render.exposure=-3.0",
                                               "material.sigma_a=[8.0, 12.0, 20.0]"],
                                  ["lobe TT", "lobe TRT"]),
    # TT culled by the light-direction bound, TRT by the LUT texel bound
    "black hair (melanin 8), front-lit": ("default", [KEY_ONLY, MELANIN_8],
                                          ["lobe TT", "lobe TRT"]),
    # TT culled by the light-direction bound alone: brown hair, key light beside the camera,
    # on the generator's head of before issue 23 (the long style's larger bounding box widens
    # the view cone the bound is taken over, and TT then stays)
    "brown hair, front-lit": ("default", [KEY_ONLY, "hair={generator='straight', "
                                                    "strands=30000}"], ["lobe TT"]),
    # bounds 0.31 and 0.16 of a step: close to the threshold, the hardest case for honesty
    "dim light, −8 EV": ("default", [KEY_ONLY, "render.exposure=-8.0",
                                     "lights[0].intensity=0.5",
                                     "material.sigma_a=[6.0, 9.0, 15.0]"],
                         ["lobe TT", "lobe TRT"]),
}


@pytest.mark.parametrize("case", sorted(CULL_SCENES))
def test_culled_render_within_bound_of_full_render(renderer, case):
    """A culled lobe adds at most its bound: the auto-culled frame is within
    CULLED_MAX_8BIT_DIFF of the frame with every lobe. Unshadowed (effects.shadows = none):
    the bound assumes every light unblocked, so the shadowless frame is where a culled lobe
    shows most (and the frame skips the two lights' 1024² shadow maps)."""
    name, overrides, expect_culled = CULL_SCENES[case]
    scene = _scene(name, *SMALL, *overrides, "effects.shadows=none")
    culled = renderer.render(scene, hdr=False)
    full = renderer.render(scene.with_overrides(["effects.auto_cull=false"]), hdr=False)
    assert [c.effect for c in culled.plan.culled] == expect_culled  # culling happened
    assert full.plan.culled == () and len(full.plan.lobes) > len(culled.plan.lobes)
    assert culled.plan.constants["hair"] != full.plan.constants["hair"]  # other pipeline
    diff = int(np.abs(culled.image.astype(np.int16) - full.image.astype(np.int16)).max())
    assert diff <= planmod.CULLED_MAX_8BIT_DIFF, f"{case}: max 8-bit difference {diff}"
    assert full.image[..., :3].max() > 0


@pytest.mark.golden
def test_everything_enabled_renders_the_default_golden(renderer, golden):
    base = _scene("default", "render.width=256", "render.height=256")
    every = base.with_overrides(ALL_ON)
    a, b = renderer.render(base, hdr=False), renderer.render(every, hdr=False)
    # The default scene's rim light is behind the hair, where TT shows, so auto-cull keeps
    # every lobe: the default is everything enabled, the same plan, and the images agree to
    # the culling bound (as before).
    assert a.plan.culled == () and b.plan.culled == ()
    assert b.plan.passes == a.plan.passes
    assert b.plan.constants == a.plan.constants
    diff = int(np.abs(a.image.astype(np.int16) - b.image.astype(np.int16)).max())
    assert diff <= planmod.CULLED_MAX_8BIT_DIFF
    golden("render_default_256", b.image)  # the golden of tests/test_render.py


# --- the CLI -----------------------------------------------------------------------------------


def test_cli_dry_run_explains_and_writes_plan_without_rendering(tmp_path, capsys):
    from marschner_wgpu.cli import main

    out, pj = tmp_path / "o.png", tmp_path / "plan.json"
    rc = main(["render", "--explain", "--dry-run", "--plan-json", str(pj), "-o", str(out),
               "--set", "material.sigma_a=[20.0, 30.0, 40.0]"])
    assert rc == 0
    stdout = capsys.readouterr().out
    assert stdout.startswith("Effect plan:") and "culled lobe TT" in stdout
    assert "dry run: nothing rendered" in stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.json"]  # no image, no temp
    doc = json.loads(pj.read_text())
    for key in ("lobes", "culled", "passes", "luts", "constants"):
        assert key in doc
    assert doc["lobes"] == ["R"] and all(set(c) == {"effect", "reason", "bound"}
                                         for c in doc["culled"])


def test_cli_explain_renders_from_the_printed_plan(device, tmp_path, capsys):
    import imageio.v3 as iio

    from marschner_wgpu.cli import main

    out, pj = tmp_path / "o.png", tmp_path / "plan.json"
    sets = ["render.width=48", "render.height=32", "lights=[{type='point', "
            "position=[0.0, 1.0, 8.0], intensity=20.0}]", "material.sigma_a=[20.0, 30.0, 40.0]"]
    argv = ["render", "--explain", "--plan-json", str(pj), "-o", str(out)]
    for s in sets:
        argv += ["--set", s]
    assert main(argv) == 0
    stdout = capsys.readouterr().out
    assert stdout.index("Effect plan:") < stdout.index(f"wrote {out}")
    assert iio.imread(out).shape == (32, 48, 4)
    want = plan_for(_scene("default", *sets))
    assert json.loads(pj.read_text()) == json.loads(want.to_json())
    assert want.culled  # the point light was bounded by the hair: renderer bounds reached it


def test_cli_plan_json_missing_folder_exits_2(tmp_path, capsys):
    from marschner_wgpu.cli import main

    assert main(["render", "--dry-run", "--plan-json", str(tmp_path / "no" / "p.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--plan-json folder" in err[0]
