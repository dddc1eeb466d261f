"""``build_plan``: every effect of a scene decided once, with its reason, composed from the
per-effect planners (``lobes``, ``shadows``, ``primitive``, ``multiple``, the small ones here)."""

from __future__ import annotations

from typing import Any

import numpy as np

from marschner_wgpu import vocabulary
from marschner_wgpu.model.dual import DUAL_PHI, DUAL_ROWS, DUAL_THETA_R
from marschner_wgpu.model.params import MarschnerParams
from marschner_wgpu.plan.bounds import irradiance_bound
from marschner_wgpu.plan.effect_plan import Culled, Decision, EffectPlan
from marschner_wgpu.plan.evaluation import plan_dual_response, plan_evaluation
from marschner_wgpu.plan.lobes import plan_lobes
from marschner_wgpu.plan.lod import plan_lod
from marschner_wgpu.plan.multiple import plan_multiple_scattering
from marschner_wgpu.plan.primitive import plan_primitive
from marschner_wgpu.plan.shadows import head_constants, plan_shadows, plan_transparency
from marschner_wgpu.plan.visibility import plan_visibility

__all__ = ["SHADING_CODES", "build_plan", "plan_constants", "plan_eccentricity",
           "plan_fillers", "plan_lut_channels"]

#: Lobe names in channel order (``vocabulary.LOBES``).
LOBES = vocabulary.LOBES
#: MW_SHADING override values of the hair pass (``vocabulary.SHADING_CODES``).
SHADING_CODES = vocabulary.SHADING_CODES


def build_plan(scene: Any, *, hair_bounds: tuple[Any, Any] | None = None,
               shading: str | None = None, strand_alpha_min: float | None = None,
               radius_range: tuple[float, float] | None = None) -> EffectPlan:
    """Decide every effect of ``scene`` (a ``scene.Scene``).

    ``hair_bounds`` (min, max corners) lets point lights be bounded for culling.
    ``strand_alpha_min``: the smallest strand-point alpha of the hair model
    (``shadows.strand_alpha``); without it only ``material.opacity`` decides transparency.
    ``radius_range``: the smallest and largest point radius (``primitive.radius_range``), for
    ``render.primitive = "auto"`` (without it, or without bounds, auto draws lines).
    ``shading`` overrides ``scene.render.shading``; it also accepts ``"flat"`` (a flat-colour
    baseline, used by the benchmarks).
    """
    params: MarschnerParams = scene.material.params
    r = scene.render
    shading = vocabulary.check_choice("shading", shading or r.shading, tuple(SHADING_CODES))
    marschner = shading in ("lut", "analytic")
    irr = irradiance_bound(scene, hair_bounds) if scene.lights else np.zeros(3)
    lobes, decisions, culled = plan_lobes(scene, shading, irr, hair_bounds)
    diffuse, ambient, head = plan_fillers(scene, shading, decisions)
    decisions.append(Decision("RGB absorption", params.rgb, "sigma_a is an RGB triple"
                              if params.rgb else "sigma_a is a scalar: single-channel "
                              "N_TT/N_TRT"))
    decisions.append(Decision("MSAA", r.msaa > 1, f"render.msaa = {r.msaa}"))
    shadow = plan_shadows(scene, shading)
    decisions.append(Decision("shadows", shadow.mode != "none", shadow.reason))
    oit, oit_reason = plan_transparency(scene, strand_alpha_min)
    decisions.append(Decision("transparency", oit, oit_reason))
    lod = plan_lod(scene, hair_bounds)
    decisions.append(Decision("level of detail", lod.level > 1, lod.reason))
    prim = plan_primitive(scene, radius_range, hair_bounds)
    decisions.append(Decision("primitive", True, f"{prim.primitive}: {prim.reason}; fragments "
                              "weighted by coverage, blended by weighted blended OIT [MB13]"))
    vis = plan_visibility(scene, primitive=prim.primitive)
    decisions.append(Decision("visibility from the eye", vis.eye, vis.reason))
    decisions.append(Decision("longitudinal", marschner, _longitudinal_reason(params, shading)))
    eccentric = plan_eccentricity(params, shading, lobes, decisions)
    ms = plan_multiple_scattering(scene.effects.multiple_scattering, shading, bool(lobes),
                                  params, irr, r.exposure_scale, scene.effects.auto_cull)
    decisions.append(Decision("multiple scattering", ms.enabled, ms.reason))
    if not ms.enabled and ms.bound is not None:
        culled.append(Culled("multiple scattering", ms.reason, ms.bound))
    ev = plan_evaluation(scene, shading, shadows=shadow.mode, multiple_scattering=ms.enabled,
                         diffuse=diffuse, ambient=ambient)
    decisions.append(Decision("smooth terms per vertex", ev.smooth_per_vertex, ev.reason))
    response = plan_dual_response(scene, ms.enabled)
    decisions.append(Decision("multiple scattering from a table", response.table,
                              response.reason))
    uses_lut = shading == "lut" and bool(lobes)
    # The dual table: read by dual scattering and by the environment (ambient) term.
    dual_table = ms.enabled or (ambient and marschner)
    # The hair is single-sampled (coverage is its anti-aliasing): under MSAA its depth test
    # needs a single-sample depth of the head.
    passes = (["bake_m", "bake_n"] if uses_lut else []) + (
        ["bake_dual"] if dual_table else []) + (
        ["bake_dual_response"] if response.table else []) + list(shadow.passes) + (
        ["head"] if head else []) + (["head_depth"] if head and r.msaa > 1 else []) + list(
        vis.passes) + ["hair_oit", "oit_composite", "tonemap"]
    constants = plan_constants(scene, shading, lobes, uses_lut=uses_lut, dual_table=dual_table,
                               diffuse=diffuse, ambient=ambient, eccentric=eccentric,
                               multiple=ms.enabled, shadow=shadow,
                               evaluation={**ev.hair_constants, **response.hair_constants})
    constants["hair_oit"].update(vis.hair_constants)
    constants.update(vis.pass_constants)
    if head:  # the head reads the hair's shadow maps (plan.shadows.head_constants)
        constants["head"] = head_constants(shadow, ms.enabled)
    return EffectPlan(
        lobes=tuple(lobes), requested_lobes=tuple(scene.effects.lobes), rgb=params.rgb,
        trt_mode=params.trt, absorption=params.absorption, diffuse=diffuse, ambient=ambient,
        head_pass=head, msaa=r.msaa, shading=shading, shading_rate=r.shading_rate,
        lut_size=r.lut_size, lut_format=r.lut_format, lut_filter=r.lut_filter, n_axis=r.n_axis,
        supersample=r.supersample, shadows=shadow.mode, light_count=len(scene.lights),
        passes=tuple(passes), luts=tuple(plan_lut_channels(lobes, uses_lut, dual_table)),
        constants=constants, culled=tuple(culled), decisions=tuple(decisions), params=params,
        primitive=prim.primitive, strand_width_px=prim.width_px,
    )


def plan_fillers(scene: Any, shading: str, decisions: list[Decision]
                 ) -> tuple[bool, bool, bool]:
    """(diffuse, ambient, head pass), each decision appended to ``decisions``."""
    fx, m, n_lights = scene.effects, scene.material, len(scene.lights)
    marschner = shading in ("lut", "analytic")
    diffuse = (fx.diffuse and n_lights > 0 and m.diffuse_strength > 0
               and max(m.diffuse_color) > 0 and shading != "flat")
    decisions.append(Decision("diffuse", diffuse, "effects.diffuse with a light, non-zero "
                              "diffuse_strength and colour" if diffuse else
                              _why_not_diffuse(fx, n_lights, m, shading)))
    ambient = fx.ambient and max(m.ambient_color) > 0 and shading != "flat"
    decisions.append(Decision("ambient", ambient, (
        "environment: a uniform sky of radiance ambient_color × the fibre's albedo toward "
        "the eye (dual table) × the forward transmittance along the first light"
        if marschner else "effects.ambient with non-zero ambient_color (Kajiya–Kay filler "
        "ambient_color·c)") if ambient else
                              ("off in effects" if not fx.ambient else
                               "ambient_color is black" if shading != "flat" else
                               "flat shading")))
    head = bool(scene.head.enabled)
    decisions.append(Decision("head pass", head, "head.enabled" if head else
                              "head.enabled = false"))
    return diffuse, ambient, head


def plan_eccentricity(params: MarschnerParams, shading: str, lobes: list[str],
                      decisions: list[Decision]) -> bool:
    """Whether the analytic TRT uses η*(φ_h) (an elliptical fibre); the decision appended."""
    marschner = shading in ("lut", "analytic")
    eccentric = shading == "analytic" and "TRT" in lobes and params.eccentricity < 1.0
    if marschner and params.eccentricity < 1.0:
        decisions.append(Decision("eccentricity", eccentric, (
            f"a = {params.eccentricity:g}: η*(φ_h) for TRT, per fragment" if eccentric else
            "lobe TRT is off" if shading == "analytic" else
            f"a = {params.eccentricity:g} ignored: the LUTs hold a round fibre (needs "
            "render.shading = 'analytic')")))
    return eccentric


def plan_lut_channels(lobes: list[str], uses_lut: bool, dual_table: bool) -> list[str]:
    """The LUT channels baked: M and N of each drawn lobe, cos θ_d, the dual table's rows."""
    luts: list[str] = []
    if uses_lut:
        luts = [f"M_{lobe}" for lobe in lobes] + ["cos_theta_d"] + [f"N_{lobe}" for lobe in
                                                                       lobes]
    if dual_table:
        luts += [f"dual_{q}" for q in DUAL_ROWS]
    return luts


def plan_constants(scene: Any, shading: str, lobes: list[str], *, uses_lut: bool,
                   dual_table: bool, diffuse: bool, ambient: bool, eccentric: bool,
                   multiple: bool, shadow: Any,
                   evaluation: dict[str, bool | int] | None = None) -> dict[str, dict[str, bool | int | float]]:
    """The pipeline-overridable constants of every pass the plan runs."""
    params: MarschnerParams = scene.material.params
    r = scene.render
    lobe_consts = {f"MW_LOBE_{lobe}": lobe in lobes for lobe in LOBES}
    modes = {"MW_TRT_CAUSTIC": params.trt == "caustic",
             "MW_ABSORPTION_PAPER": params.absorption == "paper"}
    constants: dict[str, dict[str, bool | int | float]] = {}
    if uses_lut:
        constants["bake_m"] = dict(lobe_consts)
        constants["bake_n"] = {**lobe_consts, "MW_RGB": params.rgb, **modes,
                               "MW_SUPERSAMPLE": int(r.supersample),
                               "MW_N_AXIS_PHI": r.n_axis == "phi"}
    if dual_table:
        constants["bake_dual"] = {**modes, "MW_DUAL_THETA_R": DUAL_THETA_R,
                                  "MW_DUAL_PHI": DUAL_PHI}
    constants["hair"] = {
        "MW_SHADING": SHADING_CODES[shading],
        **lobe_consts,
        "MW_RGB": params.rgb,
        "MW_DIFFUSE": diffuse,
        "MW_AMBIENT": ambient,
        "MW_LIGHT_COUNT": len(scene.lights),
        "MW_PER_VERTEX": r.shading_rate == "vertex",
        "MW_N_AXIS_PHI": uses_lut and r.n_axis == "phi",
        **modes,
        "MW_ECCENTRIC": eccentric,
        **shadow.hair_constants,
        # Only when on: the WGSL default is false, and a "none" plan stays as before.
        **({"MW_MULTIPLE_SCATTERING": True} if multiple else {}),
        # Where the smooth terms are evaluated (plan.evaluation).
        **(evaluation or {}),
    }
    constants.update(shadow.pass_constants)
    constants["hair_oit"] = dict(constants["hair"])
    return constants


def _longitudinal_reason(params: MarschnerParams, shading: str) -> str:
    """Why the Marschner lobes have the brightness they have: the M of ``longitudinal``."""
    if params.longitudinal == "paper":
        what = ("paper ([M03] as printed: unit-area Gaussian over θ_h, S = Σ M N / cos²θ_d; "
                "≈ 2× the energy a white fibre intercepts)")
    else:
        what = ("energy_conserving (d'Eon 2011 M normalised over θ_r, √v = 2β_p, "
                "S = Σ M N / cos θ_d; white-fibre furnace ρ ≈ 0.93–0.99)")
    if shading not in ("lut", "analytic"):
        return f"{what}; unused: shading {shading!r} has no Marschner lobes"
    return what


def _why_not_diffuse(fx: Any, n_lights: int, m: Any, shading: str) -> str:
    if shading == "flat":
        return "flat shading"
    if not fx.diffuse:
        return "off in effects"
    if n_lights == 0:
        return "the scene has no lights"
    return "diffuse_strength or diffuse_color is zero"
