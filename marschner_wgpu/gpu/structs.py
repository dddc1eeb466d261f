"""Host layouts of the WGSL structs shared with the GPU (placeholder: replaced by layouts
generated from the WGSL structs in the merge of the layout work)."""

from __future__ import annotations

import numpy as np

__all__ = ["FRAME_DTYPE", "LIGHT_DTYPE", "MARSCHNER_PARAMS_DTYPE", "MAX_LIGHTS",
           "SHADOW_LIGHT_DTYPE", "TONEMAP_DTYPE"]

MAX_LIGHTS = 8

MARSCHNER_PARAMS_DTYPE = np.dtype({
    "names": ["sigma_a", "eta", "alpha", "glint_scale", "beta", "caustic_width",
              "caustic_fade", "caustic_limit", "eccentricity", "_pad0"],
    "formats": [("<f4", (3,)), "<f4", ("<f4", (3,)), "<f4", ("<f4", (3,)), "<f4",
                "<f4", "<f4", "<f4", "<f4"],
    "offsets": [0, 12, 16, 28, 32, 44, 48, 52, 56, 60],
    "itemsize": 64,
})
LIGHT_DTYPE = np.dtype({
    "names": ["vector", "kind", "radiance", "_pad0"],
    "formats": [("<f4", (3,)), "<u4", ("<f4", (3,)), "<f4"],
    "offsets": [0, 12, 16, 28],
    "itemsize": 32,
})
FRAME_DTYPE = np.dtype({
    "names": ["view_proj", "model", "eye", "light_count", "diffuse_color", "diffuse_strength",
              "ambient_color", "head_ambient", "head_color", "_pad0"],
    "formats": [("<f4", (16,)), ("<f4", (16,)), ("<f4", (3,)), "<u4", ("<f4", (3,)), "<f4",
                ("<f4", (3,)), "<f4", ("<f4", (3,)), "<f4"],
    "offsets": [0, 64, 128, 140, 144, 156, 160, 172, 176, 188],
    "itemsize": 192,
})
TONEMAP_DTYPE = np.dtype({
    "names": ["exposure_scale", "_pad0", "_pad1", "_pad2"],
    "formats": ["<f4", "<f4", "<f4", "<f4"],
    "offsets": [0, 4, 8, 12],
    "itemsize": 16,
})
SHADOW_LIGHT_DTYPE = np.dtype({
    "names": ["view_proj", "layer_depth", "kappa", "layer_base", "depth_layer"],
    "formats": [("<f4", (16,)), "<f4", "<f4", "<u4", "<u4"],
    "offsets": [0, 64, 68, 72, 76],
    "itemsize": 80,
})
