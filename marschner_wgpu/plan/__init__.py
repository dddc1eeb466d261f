"""The effect plan: what a scene needs, decided once, before any GPU work.

``build_plan(scene)`` turns a ``Scene`` into an ``EffectPlan`` that alone decides which lobes,
LUT channels, passes and pipeline-overridable constants exist. The bake and the renderer read
the plan and decide nothing again: a lobe the plan drops is neither baked (its LUT channels
are not written, an RGB N_TRT layer is not allocated), nor compiled (its code is removed with
WGSL ``override`` constants), nor run.

The modules: ``effect_plan`` (``EffectPlan``, ``Decision``, ``Culled``), ``bounds`` (the cull
bounds; their derivation is ``docs/culling.md``), ``build`` (``build_plan``, composed from the
per-effect planners ``lobes``, ``shadows``, ``primitive``, ``multiple``), ``drawn`` (the plan
of a hair model as drawn).
"""

from marschner_wgpu.plan.bounds import (
    CULL_THRESHOLD_8BIT,
    CULLED_MAX_8BIT_DIFF,
    F16_SUBNORMAL_STEP,
    GEOMETRIC_BOUND_INTERVALS,
    LOBES,
    LUT_ANGLE_SLACK,
    LUT_BOUND_ABS_SLACK,
    LUT_BOUND_REL_SLACK,
    LUT_BOUND_TRY_BELOW_8BIT,
    SRGB_MAX_SLOPE,
    irradiance_bound,
    lobe_radiance_bound,
    lut_lobe_bound,
    output_bound_8bit,
    tt_geometric_bound,
    tt_geometric_radiance,
)
from marschner_wgpu.plan.build import SHADING_CODES, build_plan
from marschner_wgpu.plan.effect_plan import Culled, Decision, EffectPlan

__all__ = [
    "CULL_THRESHOLD_8BIT",
    "CULLED_MAX_8BIT_DIFF",
    "F16_SUBNORMAL_STEP",
    "GEOMETRIC_BOUND_INTERVALS",
    "LOBES",
    "LUT_ANGLE_SLACK",
    "LUT_BOUND_ABS_SLACK",
    "LUT_BOUND_REL_SLACK",
    "LUT_BOUND_TRY_BELOW_8BIT",
    "SHADING_CODES",
    "SRGB_MAX_SLOPE",
    "Culled",
    "Decision",
    "EffectPlan",
    "build_plan",
    "irradiance_bound",
    "lobe_radiance_bound",
    "lut_lobe_bound",
    "output_bound_8bit",
    "tt_geometric_bound",
    "tt_geometric_radiance",
]
