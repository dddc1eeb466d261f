"""The bake caches: ``bake_luts`` returns the cached :class:`Luts` of an identical request, from
this process's memory, else from the persistent disk cache (``bake.stored``: the stored texel
bytes uploaded, no bake pipeline compiled or run), else bakes and stores the result."""

from __future__ import annotations

import collections
import threading
from collections.abc import Iterable
from typing import Any

from marschner_wgpu import gpu, lut, vocabulary
from marschner_wgpu.bake.gpu_bake import LOBES, bake_uncached, check_args
from marschner_wgpu.bake.luts import Luts
from marschner_wgpu.bake.stored import load_stored, store_bake, stored_key
from marschner_wgpu.errors import ArgumentError
from marschner_wgpu.model import dual as dual_model
from marschner_wgpu.model.params import MarschnerParams

__all__ = ["CACHE_SIZE", "bake_luts", "clear_cache"]

#: Number of bakes the result cache keeps (least recently used dropped first).
CACHE_SIZE = 16

_cache: collections.OrderedDict[tuple, Luts] = collections.OrderedDict()
#: Guards ``_cache`` and is held across a cache miss's bake, so that threads asking for the
#: same LUTs at once bake them once (a bake only records and submits: it does not wait).
_cache_lock = threading.RLock()


def clear_cache() -> None:
    """Forget every cached bake (textures are released once no one else holds them)."""
    with _cache_lock:
        _cache.clear()



def bake_luts(params: MarschnerParams, m_size: int = vocabulary.DEFAULT_LUT_SIZE,
              n_size: int = vocabulary.DEFAULT_LUT_SIZE,
              format: str = vocabulary.DEFAULT_LUT_FORMAT, supersample: int = 1,
              device: Any = None, lobes: Iterable[str] = LOBES, *, cache: bool = True,
              n_axis: str = vocabulary.DEFAULT_N_AXIS, dual: bool = False,
              mn: bool = True) -> Luts:
    """Bake (or fetch from the cache) the M and N LUTs of ``params`` on the GPU, and with
    ``dual`` the dual-scattering table ``lut_dual``.

    Parameters
    ----------
    params : MarschnerParams
    m_size, n_size : int
        Texels per axis of ``lut_m`` (W_m = H_m) and ``lut_n`` (W_n = H_n), 16 … 2048.
    format : {"rgba16float", "rgba32float"}
        Texture format of both LUTs. Values are clamped to 65504 (``LUT_VALUE_MAX``) in both.
    supersample : int
        k = 1 … 8: N_TT and N_TRT averaged over k×k sub-texel samples (as
        :func:`lut.bake_n_numpy`); N_R and M are always point-sampled.
    device : GPUDevice, optional
        Must be ``gpu.get_device()`` when given (the package keeps one device per process).
    lobes : iterable of {"R", "TT", "TRT"}
        Lobes to bake; the channels of the others hold 0, and with RGB σ_a and no TRT the N
        texture has one layer.
    cache : bool
        False bakes again even when an identical bake is cached in memory or on disk
        (benchmarks); the result still replaces the in-memory entry and is not stored.
    n_axis : {"phi", "cos_phi"}
        First axis of ``lut_n``: φ/π (texel centres φ_i = π·i/(W_n − 1); the default, as for
        scenes' ``render.n_axis``) or cos φ, as :func:`lut.bake_n_numpy`; part of the cache
        key.
    dual : bool
        Also bake ``lut_dual`` (``dual.DUAL_SIZE`` θ texels, ``entry_bake_dual.wgsl``; the
        plan's ``bake_dual`` pass); part of the cache key.
    mn : bool
        False (with ``dual``) bakes ``lut_dual`` alone: no M or N dispatch, ``m_texture`` and
        ``n_texture`` ``LUT_SIZE_MIN``² placeholders of zeros, sizes, supersample and lobes
        ignored (the analytic path with multiple scattering, which samples no M/N LUT).

    Returns
    -------
    Luts
        GPU textures and views; :meth:`Luts.to_numpy` reads them back.

    Raises
    ------
    ArgumentError
        A size, format, supersample, lobe name or N axis out of range, ``mn=False`` without
        ``dual``, or a foreign device (``ArgumentError`` is a ``MarschnerError`` and a
        ``ValueError``).
    """
    m, n, fmt, k, lob = check_args(params, m_size, n_size, format, supersample, lobes)
    axis = lut.check_n_axis(n_axis)
    if device is not None and device is not gpu.get_device():
        raise ArgumentError("device must be marschner_wgpu.gpu.get_device() (one device per "
                         "process; pipelines and textures live on it), got another device")
    dual_size = dual_model.DUAL_SIZE if dual else 0
    if not mn:
        if not dual:
            raise ArgumentError("bake_luts(mn=False) bakes the dual table alone: expected "
                                "dual=True with it (mn=False, dual=False would bake nothing)")
        m = n = vocabulary.LUT_SIZE_MIN  # placeholders, never sampled
        k, lob = 1, ()
    which = "MN" if mn else ""
    # a dual-only bake's sizes are keyed as 0: no M/N bake of any size is the same entry
    key = (params.content_hash, m if mn else 0, n if mn else 0, fmt, k, lob, axis, dual_size)
    with _cache_lock:
        if cache and key in _cache:
            _cache.move_to_end(key)
            return _cache[key]
        skey = stored_key(params, key) if cache else None
        result = load_stored(skey, params=params, key=key, m_size=m, n_size=n, fmt=fmt,
                             supersample=k, lobes=lob, n_axis=axis, dual_size=dual_size,
                             mn=mn)
        if result is None:
            result = bake_uncached(params, m, n, fmt, k, lob, key, n_axis=axis,
                                   dual_size=dual_size, which=which)
            store_bake(result, skey)
        _cache[key] = result
        _cache.move_to_end(key)
        while len(_cache) > CACHE_SIZE:
            _cache.popitem(last=False)
        return result
