"""The GPU bake itself: arguments checked, :class:`LutBakePass` recorded and submitted; the
warm-up and the wait for a bake to finish."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from marschner_wgpu import gpu, lut, vocabulary
from marschner_wgpu.bake.luts import Luts
from marschner_wgpu.errors import ArgumentError
from marschner_wgpu.model.params import MarschnerParams
from marschner_wgpu.passes.lut_bake import (
    BYTES_PER_TEXEL,
    WORKGROUP_SIZE,
    BakeRequest,
    LutBakePass,
)

__all__ = ["FORMATS", "LOBES", "SUPERSAMPLE_MAX", "bake_uncached", "check_args", "wait_until_baked",
           "warm_up"]

#: LUT texture formats (``vocabulary.LUT_FORMATS``). rgba16float is filterable in core
#: WebGPU; rgba32float needs the ``float32-filterable`` feature for linear filtering.
FORMATS = vocabulary.LUT_FORMATS
#: Lobe names, in channel order (``vocabulary.LOBES``).
LOBES = vocabulary.LOBES
#: Largest supersampling factor k (``vocabulary.SUPERSAMPLE_MAX``).
SUPERSAMPLE_MAX = vocabulary.SUPERSAMPLE_MAX

_check_lobes = vocabulary.check_lobes  # distinct names from LOBES, in canonical order


def check_args(params: Any, m_size: Any, n_size: Any, format: Any, supersample: Any,
                lobes: Any) -> tuple[int, int, str, int, tuple[str, ...]]:
    """The bake's arguments, validated and normalised; ``ArgumentError`` names a bad one."""
    if not isinstance(params, MarschnerParams):
        raise ArgumentError(f"params must be a MarschnerParams, got {type(params).__name__}")
    m = vocabulary.check_lut_size("m_size", m_size)
    n = vocabulary.check_lut_size("n_size", n_size)
    fmt = vocabulary.check_lut_format(format)
    k = vocabulary.check_supersample(supersample)
    return m, n, fmt, k, _check_lobes(lobes)


def bake_uncached(params: MarschnerParams, m_size: int, n_size: int, fmt: str,
                  supersample: int, lobes: tuple[str, ...], key: tuple,
                  workgroup: tuple[int, int] = WORKGROUP_SIZE,
                  which: str = "MN", n_axis: str = vocabulary.DEFAULT_N_AXIS,
                  dual_size: int = 0) -> Luts:
    """Record the bake with :class:`LutBakePass` and submit it, bypassing the cache; arguments
    already checked by :func:`check_args` (benchmarks: ``which`` = "M" or "N" bakes one LUT,
    leaving the other texture uninitialised; "" bakes neither, a dual-only bake)."""
    req = BakeRequest(params, m_size, n_size, fmt, supersample, lobes, n_axis, workgroup, which,
                      dual_size)
    encoder = gpu.get_device().create_command_encoder(label="lut bake")
    rec = LutBakePass().encode(encoder, req)
    gpu.submit(encoder.finish())
    # The staging and uniform buffers (rec.buffers) are released when garbage-collected; wgpu
    # keeps them alive until the submitted work has finished (only destroy() is unsafe).
    m_tex, n_tex = rec.m_texture, rec.n_texture
    return Luts(params=params, key=key, format=fmt, m_size=m_size, n_size=n_size,
                supersample=supersample, lobes=lobes, m_texture=m_tex, n_texture=n_tex,
                m_view=m_tex.create_view(dimension="2d"),
                n_view=n_tex.create_view(dimension="2d-array"), n_axis=n_axis,
                dual_texture=rec.dual_texture, dual_size=dual_size,
                dual_view=(rec.dual_texture.create_view(dimension="2d")
                           if rec.dual_texture is not None else None), mn=bool(which))


def warm_up(params: MarschnerParams | None = None,
            m_size: int = vocabulary.DEFAULT_LUT_SIZE,
            n_size: int = vocabulary.DEFAULT_LUT_SIZE,
            format: str = vocabulary.DEFAULT_LUT_FORMAT, supersample: int = 1,
            lobes: Iterable[str] = LOBES, n_axis: str = vocabulary.DEFAULT_N_AXIS) -> None:
    """Create the pipelines of this configuration and run one bake to completion, so that
    lavapipe's first-use shader compile is not part of a later timing. The result is not
    cached."""
    params = params if params is not None else MarschnerParams()
    m, n, fmt, k, lob = check_args(params, m_size, n_size, format, supersample, lobes)
    axis = lut.check_n_axis(n_axis)
    luts = bake_uncached(params, m, n, fmt, k, lob, key=("warm-up",), n_axis=axis)
    wait_until_baked(luts)


def wait_until_baked(luts: Luts) -> None:
    """Block until the GPU has finished ``luts``: a one-texel readback of ``n_texture``.
    Both copies were recorded in one command buffer, and a readback completes only after
    every earlier submission, so one texel of either texture is enough."""
    gpu.get_device().queue.read_texture(
        {"texture": luts.n_texture, "mip_level": 0, "origin": (0, 0, 0)},
        {"offset": 0, "bytes_per_row": BYTES_PER_TEXEL[luts.format], "rows_per_image": 1},
        (1, 1, 1))
