"""Textures as raw bytes, both ways: the persistent LUT cache stores a bake's texel bytes and
uploads them again (``bake.stored``), so a cached bake is byte for byte the bake it stands for."""

from __future__ import annotations

from typing import Any

import numpy as np

from marschner_wgpu.errors import DeviceError
from marschner_wgpu.gpu.device import get_device, import_wgpu

__all__ = ["BYTES_PER_TEXEL", "texture_bytes", "texture_from_bytes"]

#: Bytes of one texel of the formats these helpers move.
BYTES_PER_TEXEL = {"rgba16float": 8, "rgba32float": 16}


def _bpt(fmt: str) -> int:
    if fmt not in BYTES_PER_TEXEL:
        raise DeviceError(f"raw texture bytes of format {fmt!r}: expected one of "
                          f"{sorted(BYTES_PER_TEXEL)}")
    return BYTES_PER_TEXEL[fmt]


def texture_bytes(texture: Any, size: tuple[int, int, int], fmt: str) -> np.ndarray:
    """Mip level 0 of ``texture`` (COPY_SRC) as uint8, rows unpadded (blocks until done)."""
    w, h, layers = size
    data = get_device().queue.read_texture(
        {"texture": texture, "mip_level": 0, "origin": (0, 0, 0)},
        {"offset": 0, "bytes_per_row": w * _bpt(fmt), "rows_per_image": h}, (w, h, layers))
    return np.frombuffer(data, dtype=np.uint8, count=w * h * layers * _bpt(fmt)).copy()


def texture_from_bytes(label: str, size: tuple[int, int, int], fmt: str,
                       data: np.ndarray | None) -> Any:
    """A 2D (array) texture with TEXTURE_BINDING | COPY_DST | COPY_SRC, as the LUT bake makes
    it, holding ``data`` (uint8, ``texture_bytes``' layout); zeros when ``data`` is None."""
    wgpu = import_wgpu()
    w, h, layers = size
    device = get_device()
    tex = device.create_texture(label=label, size=(w, h, layers), format=fmt,
                                usage=wgpu.TextureUsage.TEXTURE_BINDING
                                | wgpu.TextureUsage.COPY_DST | wgpu.TextureUsage.COPY_SRC,
                                dimension="2d", mip_level_count=1)
    if data is not None:
        expected = w * h * layers * _bpt(fmt)
        if data.nbytes != expected:
            raise DeviceError(f"{label}: {data.nbytes} bytes for a {w}×{h}×{layers} {fmt} "
                              f"texture, expected {expected}")
        device.queue.write_texture({"texture": tex, "mip_level": 0, "origin": (0, 0, 0)},
                                   np.ascontiguousarray(data).tobytes(),
                                   {"offset": 0, "bytes_per_row": w * _bpt(fmt),
                                    "rows_per_image": h}, (w, h, layers))
    return tex
