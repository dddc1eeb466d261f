"""Uniform records of one frame, filled from the scene and the plan (host side of the WGSL
structs in :mod:`marschner_wgpu.gpu.structs`): what the passes upload with
``queue.write_buffer``. Pure NumPy; the layouts come from the WGSL."""

from __future__ import annotations

from typing import Any

import numpy as np

from marschner_wgpu import vocabulary
from marschner_wgpu.gpu.structs import (
    FRAME_DTYPE,
    LIGHT_DTYPE,
    MARSCHNER_PARAMS_DTYPE,
    MAX_LIGHTS,
    TONEMAP_DTYPE,
)
from marschner_wgpu.model.params import MarschnerParams

__all__ = ["frame_record", "light_records", "marschner_params_array", "tonemap_record"]


def marschner_params_array(params: MarschnerParams) -> np.ndarray:
    """The ``MwMarschnerParams`` uniform of ``params`` (shape (1,),
    ``MARSCHNER_PARAMS_DTYPE``): the bake's and the hair passes' uniform. ``longitudinal`` is
    the mode's index in ``vocabulary.LONGITUDINAL_MODES`` (``MW_LONGITUDINAL_*``)."""
    a = np.zeros(1, dtype=MARSCHNER_PARAMS_DTYPE)
    a["sigma_a"] = params.sigma_a_rgb
    a["eta"] = params.eta
    a["alpha"] = params.alphas_rad
    a["glint_scale"] = params.glint_scale
    a["beta"] = params.betas_rad
    a["caustic_width"] = params.caustic_width_rad
    a["caustic_fade"] = params.caustic_fade
    a["caustic_limit"] = params.caustic_limit
    a["eccentricity"] = params.eccentricity
    a["longitudinal"] = vocabulary.LONGITUDINAL_MODES.index(params.longitudinal)
    return a


def frame_record(scene: Any, plan: Any, planes: dict[str, Any]) -> np.ndarray:
    """``MwFrame`` of ``scene`` under ``plan``; ``planes`` are the near/far bounds of
    ``Camera.view_proj_for_wgsl``."""
    r = scene.render
    frame = np.zeros(1, dtype=FRAME_DTYPE)
    frame["view_proj"] = scene.camera.view_proj_for_wgsl(r.width, r.height, **planes).reshape(16)
    frame["model"] = np.eye(4, dtype=np.float32).reshape(16)
    frame["eye"] = scene.camera.eye
    frame["light_count"] = len(scene.lights)
    m = scene.material
    frame["diffuse_color"] = m.diffuse_color
    frame["diffuse_strength"] = m.diffuse_strength
    frame["ambient_color"] = m.ambient_color
    frame["head_ambient"] = 1.0 if plan.ambient else 0.0
    frame["head_color"] = scene.head.color
    return frame


def light_records(scene: Any) -> np.ndarray:
    """``MwLights``: ``MAX_LIGHTS`` ``MwLight`` records (unused ones zero)."""
    lights = np.zeros(MAX_LIGHTS, dtype=LIGHT_DTYPE)
    for i, light in enumerate(scene.lights):
        if light.type == "directional":
            lights[i]["vector"] = light.to_light()
            lights[i]["kind"] = 0
        else:
            lights[i]["vector"] = light.position
            lights[i]["kind"] = 1
        lights[i]["radiance"] = np.asarray(light.color) * light.intensity
    return lights


def tonemap_record(scene: Any) -> np.ndarray:
    """``MwTonemap``: the exposure scale 2**EV."""
    tone = np.zeros(1, dtype=TONEMAP_DTYPE)
    tone["exposure_scale"] = scene.render.exposure_scale
    return tone
