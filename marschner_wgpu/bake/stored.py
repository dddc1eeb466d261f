"""Bakes kept on disk (the persistent cache, :mod:`marschner_wgpu.cache`, kind ``lut-bake``).

A fresh bake's texel bytes are read back once and stored; a later process asking for the same
bake uploads those bytes into textures instead of compiling and running the bake pipelines, so
it records no dispatch, creates no pipeline, and holds byte for byte what the bake would have
written (``tests/bake/test_bake_stored.py``). The key is the bake's own key (parameters, sizes,
format, supersample, lobes, N axis, dual table) plus the full parameter JSON and the adapter
(name, backend, driver: another driver may round differently), hashed with the package's code
fingerprint, so any change of a formula in Python or WGSL misses.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from marschner_wgpu import cache, gpu, vocabulary
from marschner_wgpu.bake.luts import Luts
from marschner_wgpu.errors import DeviceError
from marschner_wgpu.gpu.upload import texture_bytes, texture_from_bytes
from marschner_wgpu.model import dual as dual_model
from marschner_wgpu.model.params import MarschnerParams
from marschner_wgpu.passes.lut_bake import n_layers

__all__ = ["KIND", "load_stored", "store_bake", "stored_key"]

#: The cache kind of stored bakes (``marschner-wgpu cache info`` lists it).
KIND = "lut-bake"


def stored_key(params: MarschnerParams, key: tuple) -> str | None:
    """The cache key of bake ``key`` (``bake_luts``' in-process key) on this adapter, or None
    when the cache is off."""
    if cache.cache_root() is None:
        return None
    info = gpu.get_adapter().info
    adapter = [str(info.get(k, "")) for k in ("device", "backend_type", "adapter_type",
                                               "description", "vendor")]
    return cache.entry_key(KIND, {"bake": list(key), "params": params.to_json(),
                                  "adapter": adapter})


def _shapes(luts_like: dict[str, Any]) -> dict[str, tuple[int, int, int]]:
    """(width, height, layers) of each texture a bake writes."""
    out = {}
    if luts_like["mn"]:
        out["m"] = (luts_like["m_size"], luts_like["m_size"], 1)
        out["n"] = (luts_like["n_size"], luts_like["n_size"],
                    n_layers(luts_like["params"].rgb, luts_like["lobes"]))
    if luts_like["dual_size"]:
        out["dual"] = (luts_like["dual_size"], len(dual_model.DUAL_ROWS), 1)
    return out


def store_bake(luts: Luts, skey: str | None) -> None:
    """Read ``luts``' textures back (waits for the bake) and store their bytes under ``skey``."""
    if skey is None:
        return
    arrays = {}
    tex = {"m": luts.m_texture, "n": luts.n_texture, "dual": luts.dual_texture}
    for name, size in _shapes(vars(luts)).items():
        arrays[name] = texture_bytes(tex[name], size, luts.format)
    cache.store_arrays(KIND, skey, arrays)


def load_stored(skey: str | None, *, params: MarschnerParams, key: tuple, m_size: int,
                n_size: int, fmt: str, supersample: int, lobes: tuple[str, ...],
                n_axis: str, dual_size: int, mn: bool) -> Luts | None:
    """The stored bake under ``skey`` uploaded to textures, or None (a miss, the cache off, or
    an entry of the wrong size, which is discarded with one warning)."""
    if skey is None:
        return None
    arrays = cache.load_arrays(KIND, skey)
    if arrays is None:
        return None
    fields = dict(params=params, m_size=m_size, n_size=n_size, lobes=lobes,
                  dual_size=dual_size, mn=mn)
    shapes = _shapes(fields)
    try:
        if sorted(arrays) != sorted(shapes):
            raise DeviceError(f"holds {sorted(arrays)}, expected {sorted(shapes)}")
        tex = {name: texture_from_bytes(f"lut_{name} (stored bake)", size, fmt,
                                        np.asarray(arrays[name], dtype=np.uint8))
               for name, size in shapes.items()}
    except DeviceError as e:
        cache.discard(KIND, skey, str(e))
        return None
    if not mn:  # placeholders, never sampled (as the bake's own)
        lo = vocabulary.LUT_SIZE_MIN
        tex["m"] = texture_from_bytes("lut_m (placeholder)", (lo, lo, 1), fmt, None)
        tex["n"] = texture_from_bytes("lut_n (placeholder)", (lo, lo, 1), fmt, None)
    dual_tex = tex.get("dual")
    return Luts(params=params, key=key, format=fmt, m_size=m_size, n_size=n_size,
                supersample=supersample, lobes=lobes, m_texture=tex["m"],
                n_texture=tex["n"], m_view=tex["m"].create_view(dimension="2d"),
                n_view=tex["n"].create_view(dimension="2d-array"), n_axis=n_axis,
                dual_texture=dual_tex, dual_size=dual_size,
                dual_view=None if dual_tex is None else dual_tex.create_view(dimension="2d"),
                mn=mn)
