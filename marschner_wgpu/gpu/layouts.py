"""Bind-group layouts shared by several passes, one of each per device.

============================  ======  ============================================================
layout                        group   used by
============================  ======  ============================================================
:func:`frame_layout`          0       head, hair, hair_oit: MwFrame, MwLights, MwMarschnerParams
:func:`lut_layout`            1       hair, hair_oit: lut_m, lut_n, sampler (filterable or not),
                                      lut_dual (binding 3)
:func:`shadow_receiver_layout` 2      hair, hair_oit: MwShadows, opacity planes, depth, sampler
============================  ======  ============================================================

A pass's private layouts (the bake's, the shadow passes', tonemap's) live with the pass.
"""

from __future__ import annotations

import threading
from typing import Any

from marschner_wgpu.gpu.device import get_device, import_wgpu

__all__ = ["frame_layout", "lut_layout", "shadow_receiver_layout"]

_layouts: dict[tuple, Any] = {}
_lock = threading.Lock()


def _cached(key: tuple, make: Any) -> Any:
    device = get_device()
    full = (id(device), *key)
    with _lock:
        layout = _layouts.get(full)
        if layout is None:
            layout = _layouts[full] = make(device, import_wgpu())
    return layout


def frame_layout() -> Any:
    """Group 0 of the camera passes: MwFrame, MwLights, MwMarschnerParams (uniforms)."""
    def make(device: Any, wgpu: Any) -> Any:
        vis = wgpu.ShaderStage.VERTEX | wgpu.ShaderStage.FRAGMENT
        return device.create_bind_group_layout(label="MwFrame + MwLights", entries=[
            {"binding": b, "visibility": vis, "buffer": {"type": "uniform"}} for b in range(3)])
    return _cached(("frame",), make)


def lut_layout(filterable: bool) -> Any:
    """Group 1 of the hair passes: ``lut_m`` (2d), ``lut_n`` (2d-array), a sampler and
    ``lut_dual`` (2d, binding 3; a dummy when the plan has no dual scattering) and
    ``lut_dual_response`` (3d, binding 4; a dummy unless the plan reads it); unfilterable
    (nearest sampling of any float format) when ``filterable`` is False."""
    def make(device: Any, wgpu: Any) -> Any:
        vis = wgpu.ShaderStage.VERTEX | wgpu.ShaderStage.FRAGMENT
        sample = "float" if filterable else "unfilterable-float"
        return device.create_bind_group_layout(label=f"LUTs ({sample})", entries=[
            {"binding": 0, "visibility": vis,
             "texture": {"sample_type": sample, "view_dimension": "2d"}},
            {"binding": 1, "visibility": vis,
             "texture": {"sample_type": sample, "view_dimension": "2d-array"}},
            {"binding": 2, "visibility": vis,
             "sampler": {"type": "filtering" if filterable else "non-filtering"}},
            {"binding": 3, "visibility": vis,
             "texture": {"sample_type": sample, "view_dimension": "2d"}},
            {"binding": 4, "visibility": vis,
             "texture": {"sample_type": sample, "view_dimension": "3d"}},
        ])
    return _cached(("lut", bool(filterable)), make)


def shadow_receiver_layout() -> Any:
    """Group 2 of the hair passes: MwShadows, opacity planes, first-depth map, the planes'
    linear sampler and the depth layers' nearest one."""
    def make(device: Any, wgpu: Any) -> Any:
        vis = wgpu.ShaderStage.VERTEX | wgpu.ShaderStage.FRAGMENT
        return device.create_bind_group_layout(label="shadows (hair pass)", entries=[
            {"binding": 0, "visibility": vis, "buffer": {"type": "uniform"}},
            {"binding": 1, "visibility": vis,
             "texture": {"sample_type": "float", "view_dimension": "2d-array"}},
            {"binding": 2, "visibility": vis,
             "texture": {"sample_type": "depth", "view_dimension": "2d-array"}},
            {"binding": 3, "visibility": vis, "sampler": {"type": "filtering"}},
            # the deep maps' depth layers are gathered: WebGPU pairs depth textures with
            # non-filtering samplers only
            {"binding": 4, "visibility": vis, "sampler": {"type": "non-filtering"}},
        ])
    return _cached(("shadow-receiver",), make)
