"""A persistent on-disk cache of pure, expensive results (baked LUTs, plan bounds, path-traced
references), shared by every process of a user.

Where it lives
--------------
- ``MARSCHNER_WGPU_CACHE=DIR``: that folder; ``MARSCHNER_WGPU_CACHE=off`` (or ``0``, ``none``,
  ``false``): no disk cache at all (every lookup misses, nothing is written).
- Otherwise the platform's user cache folder (``platformdirs.user_cache_dir``; on Linux
  ``$XDG_CACHE_HOME/marschner-wgpu``, else ``~/.cache/marschner-wgpu``).

Keys
----
:func:`entry_key` hashes (SHA-256) the caller's inputs together with :data:`FORMAT` and
:func:`code_fingerprint`, a hash of the package version and of every ``.py`` and ``.wgsl``
source file of the installed package. A change to any formula (Python or WGSL) therefore
changes every key: a stale entry is never served, at the price of re-filling the cache after
an upgrade or an edit.

Entries
-------
One file per entry, ``<root>/<kind>/<key>.npz`` (NumPy arrays, ``allow_pickle=False``) or
``.json``. Writes go to a temporary file in the same folder and are renamed into place
(``os.replace``), so two processes writing the same entry both succeed and a reader sees either
no file or a whole one. An entry that cannot be read (truncated, corrupt, wrong contents) is
deleted and reported with one :class:`CacheWarning` line; the caller recomputes it.

Size bound
----------
After each write the cache is trimmed to :func:`max_bytes` (``MARSCHNER_WGPU_CACHE_MAX_MB``,
default :data:`DEFAULT_MAX_MB` MiB), least recently used first (a hit refreshes the entry's
modification time).
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import os
import secrets
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from marschner_wgpu.errors import ArgumentError, MarschnerWarning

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

#: Environment variable: a folder for the cache, or ``off`` to disable it.
CACHE_ENV = "MARSCHNER_WGPU_CACHE"
#: Environment variable: the size bound in MiB.
MAX_MB_ENV = "MARSCHNER_WGPU_CACHE_MAX_MB"
#: Default size bound, MiB (a default bake is ≈ 1.5 MiB; a 256² reference ≈ 1 MiB).
DEFAULT_MAX_MB = 512
#: Layout version of the entries; part of every key.
FORMAT = 1
_OFF = ("off", "0", "none", "false", "no")
_SUFFIXES = (".npz", ".json")


class CacheWarning(MarschnerWarning):
    """A cache entry could not be read (it is rebuilt) or the cache could not be written."""


def cache_root() -> Path | None:
    """The cache folder in force now, or ``None`` when the cache is off."""
    env = os.environ.get(CACHE_ENV, "").strip()
    if env.lower() in _OFF:
        return None
    if env:
        return Path(env).expanduser()
    import platformdirs

    return Path(platformdirs.user_cache_dir("marschner-wgpu", appauthor=False))


def max_bytes() -> int:
    """The size bound in bytes (``MARSCHNER_WGPU_CACHE_MAX_MB``, default 512 MiB)."""
    raw = os.environ.get(MAX_MB_ENV, "").strip()
    if not raw:
        return DEFAULT_MAX_MB << 20
    try:
        mb = float(raw)
    except ValueError:
        mb = -1.0
    if not mb >= 0:
        raise ArgumentError(f"{MAX_MB_ENV}={raw!r}: expected a size in MiB (a number ≥ 0)")
    return int(mb * (1 << 20))


@functools.cache
def code_fingerprint() -> str:
    """SHA-256 of the package version and of every ``.py``/``.wgsl`` file of the package."""
    import marschner_wgpu

    pkg = Path(marschner_wgpu.__file__).parent
    h = hashlib.sha256(marschner_wgpu.__version__.encode())
    for path in sorted(p for p in pkg.rglob("*") if p.suffix in (".py", ".wgsl")):
        h.update(str(path.relative_to(pkg)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def entry_key(kind: str, inputs: Mapping[str, Any]) -> str:
    """The key of an entry of ``kind`` computed from ``inputs`` (JSON-able values, arrays).

    Arrays are hashed by dtype, shape and bytes; everything else by its JSON form (keys
    sorted), so equal inputs give equal keys in every process.
    """
    _check_kind(kind)
    h = hashlib.sha256(f"{kind}\0{FORMAT}\0{code_fingerprint()}\0".encode())
    for name in sorted(inputs):
        value = inputs[name]
        h.update(name.encode() + b"\0")
        if isinstance(value, np.ndarray):
            a = np.ascontiguousarray(value)
            h.update(f"{a.dtype.str}{a.shape}".encode())
            h.update(a.tobytes())
        else:
            h.update(json.dumps(value, sort_keys=True, default=_json_default).encode())
        h.update(b"\0")
    return h.hexdigest()[:40]


def load_arrays(kind: str, key: str) -> dict[str, np.ndarray] | None:
    """The arrays stored under ``kind``/``key``, or ``None`` (miss, cache off, bad entry)."""
    path = _entry(kind, key, ".npz")
    if path is None or not path.is_file():
        return None
    try:
        with open(path, "rb") as f, np.load(f, allow_pickle=False) as z:
            out = {name: z[name] for name in z.files}
    except Exception as e:  # noqa: BLE001 - any unreadable entry is rebuilt, never a crash
        _drop_bad(path, e)
        return None
    _touch(path)
    return out


def store_arrays(kind: str, key: str, arrays: Mapping[str, np.ndarray]) -> Path | None:
    """Store ``arrays`` atomically under ``kind``/``key``; the path, or ``None`` if off."""
    path = _entry(kind, key, ".npz")
    if path is None:
        return None

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as f:
            np.savez(f, **{k: np.asarray(v) for k, v in arrays.items()})

    return _write(path, write)


def load_json(kind: str, key: str) -> Any | None:
    """The JSON value stored under ``kind``/``key``, or ``None``."""
    path = _entry(kind, key, ".json")
    if path is None or not path.is_file():
        return None
    try:
        value = json.loads(path.read_text(encoding="utf-8"))
    except Exception as e:  # noqa: BLE001
        _drop_bad(path, e)
        return None
    _touch(path)
    return value


def store_json(kind: str, key: str, value: Any) -> Path | None:
    """Store the JSON-able ``value`` atomically under ``kind``/``key``."""
    path = _entry(kind, key, ".json")
    if path is None:
        return None
    text = json.dumps(value, sort_keys=True, default=_json_default)
    return _write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def discard(kind: str, key: str, why: str) -> None:
    """Delete the entry ``kind``/``key`` whose contents the caller found wrong (read, but not
    what it stored), with one :class:`CacheWarning` line; the caller recomputes it."""
    for suffix in _SUFFIXES:
        path = _entry(kind, key, suffix)
        if path is not None and path.is_file():
            _drop_bad(path, ValueError(why))


def cache_info() -> dict[str, Any]:
    """Where the cache is, and its entries and bytes per kind (``marschner-wgpu cache info``)."""
    root = cache_root()
    info: dict[str, Any] = {"root": None if root is None else str(root),
                            "enabled": root is not None, "max_bytes": max_bytes(),
                            "entries": 0, "bytes": 0, "kinds": {}}
    for path in _entries(root):
        kind = path.parent.name
        k = info["kinds"].setdefault(kind, {"entries": 0, "bytes": 0})
        size = _size(path)
        k["entries"] += 1
        k["bytes"] += size
        info["entries"] += 1
        info["bytes"] += size
    return info


def clear_cache() -> tuple[int, int]:
    """Delete every entry; return (entries, bytes) removed."""
    n = freed = 0
    root = cache_root()
    for path in _entries(root):
        size = _size(path)
        with contextlib.suppress(FileNotFoundError):
            path.unlink()
            n += 1
            freed += size
    if root is not None and root.is_dir():
        for sub in root.iterdir():
            with contextlib.suppress(OSError):
                if sub.is_dir():
                    for tmp in sub.glob(".*.tmp*"):
                        tmp.unlink()
                    sub.rmdir()
    return n, freed


# --- internals ---------------------------------------------------------------------------------

def _check_kind(kind: str) -> None:
    if not kind or not kind.replace("-", "").replace("_", "").isalnum():
        raise ArgumentError(f"cache kind {kind!r}: expected letters, digits, '-' or '_'")


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (tuple, set, frozenset)):
        return list(value)
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cache key input of type {type(value).__name__} is not JSON-able")


def _entry(kind: str, key: str, suffix: str) -> Path | None:
    _check_kind(kind)
    if not key or not key.isalnum():
        raise ArgumentError(f"cache key {key!r}: expected letters and digits (entry_key)")
    root = cache_root()
    return None if root is None else root / kind / f"{key}{suffix}"


def _write(path: Path, write: Any) -> Path | None:
    tmp = path.with_name(f".{path.stem}.{secrets.token_hex(4)}.tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write(tmp)
        os.replace(tmp, path)
    except OSError as e:
        warnings.warn(f"marschner-wgpu cache: could not write {path} ({e}); continuing "
                      "without caching it", CacheWarning, stacklevel=3)
        return None
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
    _trim(path.parent.parent)
    return path


def _drop_bad(path: Path, err: BaseException) -> None:
    warnings.warn(f"marschner-wgpu cache: unreadable entry {path} "
                  f"({type(err).__name__}: {err}); rebuilding it", CacheWarning, stacklevel=3)
    with contextlib.suppress(OSError):
        path.unlink()


def _touch(path: Path) -> None:
    with contextlib.suppress(OSError):
        os.utime(path)


def _size(path: Path) -> int:
    try:
        return path.stat().st_size
    except OSError:
        return 0


def _entries(root: Path | None) -> list[Path]:
    if root is None or not root.is_dir():
        return []
    return [p for p in root.glob("*/*") if p.suffix in _SUFFIXES and not p.name.startswith(".")]


def _trim(root: Path) -> None:
    bound = max_bytes()
    stats = []
    for p in _entries(root):
        with contextlib.suppress(OSError):
            st = p.stat()
            stats.append((st.st_mtime, st.st_size, p))
    total = sum(s for _, s, _ in stats)
    for _, size, p in sorted(stats, key=lambda s: s[0]):
        if total <= bound:
            break
        with contextlib.suppress(FileNotFoundError):
            p.unlink()
        total -= size
