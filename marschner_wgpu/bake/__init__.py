"""GPU bake of the Marschner lookup textures (WGSL compute, ``entry_bake_m.wgsl`` and
``entry_bake_n.wgsl``, recorded by :class:`marschner_wgpu.passes.lut_bake.LutBakePass`),
matching the float64 NumPy bake :func:`marschner_wgpu.lut.bake_numpy`.

One call of :func:`bake_luts` records two dispatches (M, then N; a third, ``bake_dual``,
with ``dual=True``: the dual-scattering table ``lut_dual``, ``docs/lut-format.md``) into one
compute pass, one buffer-to-texture copy per texture and one submit; nothing waits for the
GPU until a readback (:meth:`Luts.to_numpy`). The shaders write texel bytes of the
requested format (rgba16float via ``pack2x16float`` or rgba32float) into a staging buffer
that is copied into the LUT texture:
a storage texture's format is fixed by its WGSL type, and this keeps one plain WGSL file per
LUT (see ``wgsl/bind_bake.wgsl`` and ``docs/lut-format.md``).

Caches
------
- Results: a bake is cached by (``params.content_hash``, sizes, format, supersample, lobes,
  N axis, dual table size or 0; a dual-only bake, ``mn=False``, keys its sizes as 0);
  a second identical request returns the same :class:`Luts` and records no GPU work
  (``gpu.stats.dispatches`` does not move). The cache holds the last :data:`CACHE_SIZE` bakes.
- Disk: a bake missing from memory is looked up in the persistent cache
  (:mod:`marschner_wgpu.bake.stored`, kind ``lut-bake``, docs/cache.md): a hit uploads the
  stored texel bytes (no pipeline, no dispatch, the same bytes); a miss bakes, reads the
  textures back once and stores them.
- Pipelines: :func:`marschner_wgpu.gpu.compute_pipeline` caches them by (source, entry point,
  constants). Each distinct constant set (size, modes, lobes, supersample, format) pays
  lavapipe's first-use compile (100–300 ms): :func:`warm_up` pays it ahead of time.

Modules: ``luts`` (:class:`Luts`), ``gpu_bake`` (the bake itself, ``warm_up``), ``cache``
(``bake_luts`` and the in-memory cache), ``stored`` (the disk entries).

The GPU texture layout is in ``docs/lut-format.md`` and in ``wgsl/mw_lut.wgsl`` (the shader-side
readers); :meth:`Luts.to_numpy` turns it back into the arrays of the npz contract.
"""

from marschner_wgpu.bake.cache import CACHE_SIZE, bake_luts, clear_cache
from marschner_wgpu.bake.gpu_bake import (
    FORMATS,
    LOBES,
    SUPERSAMPLE_MAX,
    bake_uncached,
    check_args,
    wait_until_baked,
    warm_up,
)
from marschner_wgpu.bake.luts import Luts
from marschner_wgpu.gpu.structs import MARSCHNER_PARAMS_DTYPE
from marschner_wgpu.gpu.uniforms import marschner_params_array
from marschner_wgpu.passes.lut_bake import (
    BYTES_PER_TEXEL,
    WORKGROUP_SIZE,
    BakeRequest,
    LutBakePass,
    n_layers,
)

__all__ = [
    "BYTES_PER_TEXEL",
    "CACHE_SIZE",
    "FORMATS",
    "LOBES",
    "MARSCHNER_PARAMS_DTYPE",
    "SUPERSAMPLE_MAX",
    "WORKGROUP_SIZE",
    "BakeRequest",
    "LutBakePass",
    "Luts",
    "bake_luts",
    "bake_uncached",
    "check_args",
    "clear_cache",
    "marschner_params_array",
    "n_layers",
    "wait_until_baked",
    "warm_up",
]
