"""Render passes: one class per GPU pass, each owning its pipelines, private layouts and
per-frame objects, each with one entry, ``encode(encoder, frame)``.

=====================  ==============================  ==========================================
plan pass name(s)      class                           what it records
=====================  ==============================  ==========================================
``bake_m``, ``bake_n`` :class:`.lut_bake.LutBakePass`  the M and N LUT bake (compute; run by
                                                       ``bake_luts``, cached, before the frame)
``shadow_depth``,      :class:`.shadow_maps.ShadowMapPass`  per light: deep-map depth pre-passes,
``shadow_cut``,                                        the depth cut of the hair that adds to
``shadow_opacity``                                     no plane, then the opacity planes
``head``,              :class:`.head.HeadPass`         the opaque head (Lambert, shadowed, + sky);
``head_depth``                                         its depth alone, single-sampled (MSAA)
``hair``               :class:`.hair.HairPass`         opaque unweighted 1-px line strips (the
                                                       benchmark's pre-coverage baseline only)
``eye_depth``,         :class:`.oit.OitPass`           the hair's visibility from the eye (first
``eye_opacity``,                                       depth, optical-depth planes: rasterised,
``eye_splat``,                                         or splatted in compute by
``eye_resolve``,                                       :class:`.eye_splat.EyeSplat`; the depth
``eye_cut``,                                           cut of what it hides), the hair,
``hair_oit``,                                          coverage-weighted lines or ribbons, by
``oit_composite``                                      weighted blended OIT, and its composite
                                                       over the opaque image
``tonemap``            :class:`.tonemap.TonemapPass`   HDR → sRGB rgba8unorm
=====================  ==============================  ==========================================

:class:`.frame.Frame` carries one frame's inputs (scene, plan, geometry, LUTs) and its
per-frame GPU objects (targets, uniform buffers), which come from a pool so that frames
rendered at the same time never share a buffer that is written between submits.
"""

from marschner_wgpu.passes.frame import Frame, FrameResources
from marschner_wgpu.passes.hair import HairPass
from marschner_wgpu.passes.head import HeadPass
from marschner_wgpu.passes.lut_bake import LutBakePass
from marschner_wgpu.passes.oit import OitPass
from marschner_wgpu.passes.shadow_maps import ShadowMapPass
from marschner_wgpu.passes.tonemap import TonemapPass

__all__ = ["PASS_CLASSES", "Frame", "FrameResources", "HairPass", "HeadPass", "LutBakePass",
           "OitPass", "ShadowMapPass", "TonemapPass"]

#: Plan pass name → the class that records it (a class may record several names).
PASS_CLASSES = {
    "bake_m": LutBakePass, "bake_n": LutBakePass, "bake_dual": LutBakePass,
    "bake_dual_response": LutBakePass,
    "shadow_depth": ShadowMapPass, "shadow_cut": ShadowMapPass, "shadow_opacity": ShadowMapPass,
    "shadow_splat": ShadowMapPass, "shadow_resolve": ShadowMapPass,
    "head": HeadPass, "head_depth": HeadPass, "hair": HairPass,
    "eye_depth": OitPass, "eye_opacity": OitPass, "eye_splat": OitPass, "eye_resolve": OitPass,
    "eye_cut": OitPass, "hair_oit": OitPass,
    "oit_composite": OitPass,
    "tonemap": TonemapPass,
}
