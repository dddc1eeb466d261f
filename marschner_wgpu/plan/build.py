"""``build_plan``: every effect of a scene decided once, with its reason."""

from __future__ import annotations

from typing import Any

import numpy as np

from marschner_wgpu import vocabulary
from marschner_wgpu.model.dual import DUAL_PHI, DUAL_ROWS, DUAL_THETA_R
from marschner_wgpu.model.params import MarschnerParams
from marschner_wgpu.plan.bounds import (
    CULL_THRESHOLD_8BIT,
    LUT_BOUND_TRY_BELOW_8BIT,
    irradiance_bound,
    lobe_radiance_bound,
    lut_lobe_bound,
    output_bound_8bit,
    tt_geometric_radiance,
)
from marschner_wgpu.plan.effect_plan import Culled, Decision, EffectPlan
from marschner_wgpu.plan.multiple import plan_multiple_scattering
from marschner_wgpu.plan.primitive import plan_primitive
from marschner_wgpu.plan.shadows import plan_shadows, plan_transparency

__all__ = ["SHADING_CODES", "build_plan"]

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
    fx = scene.effects
    shading = shading or r.shading
    shading = vocabulary.check_choice("shading", shading, tuple(SHADING_CODES))
    decisions: list[Decision] = []
    culled: list[Culled] = []
    n_lights = len(scene.lights)
    marschner = shading in ("lut", "analytic")

    irr = irradiance_bound(scene, hair_bounds) if n_lights else np.zeros(3)
    lobes: list[str] = []
    for lobe in LOBES:
        name = f"lobe {lobe}"
        if not marschner:
            decisions.append(Decision(name, False, f"shading {shading!r} has no Marschner "
                                                   "lobes"))
            continue
        if lobe not in fx.lobes:
            decisions.append(Decision(name, False, "not in effects.lobes"))
            continue
        if n_lights == 0:
            decisions.append(Decision(name, False, "the scene has no lights"))
            continue
        if fx.auto_cull:
            bound = output_bound_8bit(lobe_radiance_bound(params, lobe) * irr,
                                      r.exposure_scale)
            how = "direction-free"
            if (shading == "lut" and r.supersample == 1 and lobe != "R"
                    and CULL_THRESHOLD_8BIT <= bound < LUT_BOUND_TRY_BELOW_8BIT):
                lut_bound = output_bound_8bit(
                    lut_lobe_bound(params, lobe, r.lut_size, r.n_axis, r.lut_size) * irr,
                    r.exposure_scale)
                if lut_bound < bound:
                    bound, how = lut_bound, "LUT texel"
            if lobe == "TT" and bound >= CULL_THRESHOLD_8BIT and shading in ("lut",
                                                                            "analytic"):
                lut_dims = ((r.lut_size, r.lut_size, r.n_axis) if shading == "lut" else None)
                geo = tt_geometric_radiance(scene, params, hair_bounds, lut_dims)
                if geo is not None:
                    geo_bound = output_bound_8bit(geo, r.exposure_scale)
                    if geo_bound < bound:
                        bound, how = geo_bound, "light-direction"
            if bound < CULL_THRESHOLD_8BIT:
                reason = (f"largest possible contribution {bound:.3g} of an 8-bit step "
                          f"({how} bound) is below {CULL_THRESHOLD_8BIT}")
                culled.append(Culled(name, reason, bound))
                decisions.append(Decision(name, False, "auto-culled: " + reason))
                continue
            decisions.append(Decision(name, True, f"requested; bound {bound:.3g} 8-bit steps "
                                                  "is above the cull threshold"))
        else:
            decisions.append(Decision(name, True, "requested (auto_cull off)"))
        lobes.append(lobe)

    m = scene.material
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
    rgb = params.rgb
    decisions.append(Decision("RGB absorption", rgb, "sigma_a is an RGB triple" if rgb else
                              "sigma_a is a scalar: single-channel N_TT/N_TRT"))
    decisions.append(Decision("MSAA", r.msaa > 1, f"render.msaa = {r.msaa}"))

    shadow = plan_shadows(scene, shading)
    decisions.append(Decision("shadows", shadow.mode != "none", shadow.reason))
    oit, oit_reason = plan_transparency(scene, strand_alpha_min)
    decisions.append(Decision("transparency", oit, oit_reason))
    prim = plan_primitive(scene, radius_range, hair_bounds)
    decisions.append(Decision("primitive", True, f"{prim.primitive}: {prim.reason}; fragments "
                              "weighted by coverage, blended by weighted blended OIT [MB13]"))
    # The hair is single-sampled (coverage is its anti-aliasing): under MSAA its depth test
    # needs a single-sample depth of the head.
    head_depth = head and r.msaa > 1

    decisions.append(Decision("longitudinal", marschner, _longitudinal_reason(params, shading)))
    uses_lut = shading == "lut" and bool(lobes)
    eccentric = shading == "analytic" and "TRT" in lobes and params.eccentricity < 1.0
    if marschner and params.eccentricity < 1.0:
        decisions.append(Decision("eccentricity", eccentric, (
            f"a = {params.eccentricity:g}: η*(φ_h) for TRT, per fragment" if eccentric else
            "lobe TRT is off" if shading == "analytic" else
            f"a = {params.eccentricity:g} ignored: the LUTs hold a round fibre (needs "
            "render.shading = 'analytic')")))
    ms = plan_multiple_scattering(fx.multiple_scattering, shading, bool(lobes), params, irr,
                                  r.exposure_scale, fx.auto_cull, output_bound_8bit,
                                  CULL_THRESHOLD_8BIT)
    decisions.append(Decision("multiple scattering", ms.enabled, ms.reason))
    if not ms.enabled and ms.bound is not None:
        culled.append(Culled("multiple scattering", ms.reason, ms.bound))
    luts: list[str] = []
    if uses_lut:
        luts = [f"M_{lobe}" for lobe in lobes] + ["cos_theta_d"] + [f"N_{lobe}" for lobe in
                                                                       lobes]
    # The dual table: read by dual scattering and by the environment (ambient) term.
    dual_table = ms.enabled or (ambient and marschner)
    if dual_table:
        luts += [f"dual_{q}" for q in DUAL_ROWS]
    passes = (["bake_m", "bake_n"] if uses_lut else []) + (
        ["bake_dual"] if dual_table else []) + list(shadow.passes) + (
        ["head"] if head else []) + (["head_depth"] if head_depth else []) + [
        "hair_oit", "oit_composite", "tonemap"]
    lobe_consts = {f"MW_LOBE_{lobe}": lobe in lobes for lobe in LOBES}
    constants: dict[str, dict[str, bool | int | float]] = {}
    if uses_lut:
        constants["bake_m"] = dict(lobe_consts)
        constants["bake_n"] = {
            **lobe_consts,
            "MW_RGB": rgb,
            "MW_TRT_CAUSTIC": params.trt == "caustic",
            "MW_ABSORPTION_PAPER": params.absorption == "paper",
            "MW_SUPERSAMPLE": int(r.supersample),
            "MW_N_AXIS_PHI": r.n_axis == "phi",
        }
    if dual_table:
        constants["bake_dual"] = {"MW_TRT_CAUSTIC": params.trt == "caustic",
                                  "MW_ABSORPTION_PAPER": params.absorption == "paper",
                                  "MW_DUAL_THETA_R": DUAL_THETA_R, "MW_DUAL_PHI": DUAL_PHI}
    constants["hair"] = {
        "MW_SHADING": SHADING_CODES[shading],
        **lobe_consts,
        "MW_RGB": rgb,
        "MW_DIFFUSE": diffuse,
        "MW_AMBIENT": ambient,
        "MW_LIGHT_COUNT": n_lights,
        "MW_PER_VERTEX": r.shading_rate == "vertex",
        "MW_N_AXIS_PHI": uses_lut and r.n_axis == "phi",
        "MW_TRT_CAUSTIC": params.trt == "caustic",
        "MW_ABSORPTION_PAPER": params.absorption == "paper",
        "MW_ECCENTRIC": eccentric,
        **shadow.hair_constants,
        # Only when on: the WGSL default is false, and a "none" plan stays as before.
        **({"MW_MULTIPLE_SCATTERING": True} if ms.enabled else {}),
    }
    constants.update(shadow.pass_constants)
    constants["hair_oit"] = dict(constants["hair"])
    return EffectPlan(
        lobes=tuple(lobes), requested_lobes=tuple(fx.lobes), rgb=rgb, trt_mode=params.trt,
        absorption=params.absorption, diffuse=diffuse, ambient=ambient, head_pass=head,
        msaa=r.msaa, shading=shading, shading_rate=r.shading_rate, lut_size=r.lut_size,
        lut_format=r.lut_format, lut_filter=r.lut_filter, n_axis=r.n_axis,
        supersample=r.supersample, shadows=shadow.mode, light_count=n_lights,
        passes=tuple(passes), luts=tuple(luts), constants=constants, culled=tuple(culled),
        decisions=tuple(decisions), params=params, primitive=prim.primitive,
        strand_width_px=prim.width_px,
    )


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
