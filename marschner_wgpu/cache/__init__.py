"""The persistent on-disk cache (``store``: where it lives, keys, atomic entries, size bound)."""

from marschner_wgpu.cache.store import (
    CACHE_ENV,
    DEFAULT_MAX_MB,
    FORMAT,
    MAX_MB_ENV,
    CacheWarning,
    cache_info,
    cache_root,
    clear_cache,
    code_fingerprint,
    discard,
    entry_key,
    load_arrays,
    load_json,
    max_bytes,
    store_arrays,
    store_json,
)

__all__ = [
    "CACHE_ENV",
    "DEFAULT_MAX_MB",
    "FORMAT",
    "MAX_MB_ENV",
    "CacheWarning",
    "cache_info",
    "cache_root",
    "clear_cache",
    "code_fingerprint",
    "discard",
    "entry_key",
    "load_arrays",
    "load_json",
    "max_bytes",
    "store_arrays",
    "store_json",
]
