"""Host layouts of the uniforms the passes bind, generated from the WGSL structs.

Each dtype here is :func:`marschner_wgpu.wgsl.layout.struct_dtype` of the struct that the
shaders declare, so the WGSL stays the one source of truth and a field added there appears
here (names, order, offsets and size as WGSL lays them out, padding fields included). Fill a
buffer with ``a = np.zeros(1, DTYPE)``, set fields by name, upload ``a.tobytes()``.

========================== ======================== ======================= ==========
dtype                      WGSL struct              file                    bytes
========================== ======================== ======================= ==========
MARSCHNER_PARAMS_DTYPE     ``MwMarschnerParams``    ``mw_marschner.wgsl``   64
FRAME_DTYPE                ``MwFrame``              ``mw_hair_shading.wgsl`` 192
LIGHT_DTYPE                ``MwLight``              ``mw_hair_shading.wgsl`` 32
LIGHTS_DTYPE               ``MwLights``             ``mw_hair_shading.wgsl`` 32·MAX_LIGHTS
TONEMAP_DTYPE              ``MwTonemap``            ``entry_tonemap.wgsl``  16
SHADOW_LIGHT_DTYPE         ``MwShadowLight``        ``mw_shadow.wgsl``      96
SHADOWS_DTYPE              ``MwShadows``            ``mw_shadow.wgsl``      96·MAX_LIGHTS
========================== ======================== ======================= ==========

``MAX_LIGHTS`` is ``MW_MAX_LIGHTS`` of ``mw_constants.wgsl``, the size of both light arrays.
The transparency passes (``entry_hair_oit.wgsl``, ``entry_oit_composite.wgsl``) have no
uniform of their own. No wgpu import: this module is NumPy only.
"""

from __future__ import annotations

from marschner_wgpu.wgsl.layout import const_value, struct_dtype

__all__ = [
    "FRAME_DTYPE",
    "LIGHTS_DTYPE",
    "LIGHT_DTYPE",
    "MARSCHNER_PARAMS_DTYPE",
    "MAX_LIGHTS",
    "SHADOWS_DTYPE",
    "SHADOW_LIGHT_DTYPE",
    "TONEMAP_DTYPE",
]

#: Lights a scene may have: the length of ``MwLights.lights`` and ``MwShadows.lights``.
MAX_LIGHTS: int = int(const_value("MW_MAX_LIGHTS", "mw_constants.wgsl"))

#: ``struct MwMarschnerParams``: the model's parameters, the bake's uniform
#: (``bind_bake.wgsl`` binding (0, 0)) and the hair passes' material (``bind_hair.wgsl`` (0, 2)).
MARSCHNER_PARAMS_DTYPE = struct_dtype("MwMarschnerParams", "mw_marschner.wgsl")
#: ``struct MwFrame``: per-frame camera, model matrix and filler colours (binding (0, 0) of the
#: hair and head passes). Matrices are 16 floats, column-major.
FRAME_DTYPE = struct_dtype("MwFrame", "mw_hair_shading.wgsl")
#: ``struct MwLight``: one light.
LIGHT_DTYPE = struct_dtype("MwLight", "mw_hair_shading.wgsl")
#: ``struct MwLights``: every light (binding (0, 1)); field ``lights`` of MAX_LIGHTS entries.
LIGHTS_DTYPE = struct_dtype("MwLights", "mw_hair_shading.wgsl")
#: ``struct MwTonemap``: the tone-mapping pass's uniform.
TONEMAP_DTYPE = struct_dtype("MwTonemap", "entry_tonemap.wgsl")
#: ``struct MwShadowLight``: one light's shadow frame (binding (0, 0) of the shadow passes).
SHADOW_LIGHT_DTYPE = struct_dtype("MwShadowLight", "mw_shadow.wgsl")
#: ``struct MwShadows``: every light's shadow frame (the hair passes' binding (2, 0)).
SHADOWS_DTYPE = struct_dtype("MwShadows", "mw_shadow.wgsl")
