"""``marschner-wgpu cache info|clear``: the persistent cache (:mod:`marschner_wgpu.cache`).

``info`` prints where the cache lives (``MARSCHNER_WGPU_CACHE`` or the user cache folder), its
entries and bytes per kind (``lut-bake``: baked LUT textures; ``plan-dual-bound``: the plan's
multiple-scattering bound; others' kinds alike) and the size bound
(``MARSCHNER_WGPU_CACHE_MAX_MB``); ``--json`` prints the same as one object. ``clear`` deletes
every entry and says how many and how much. ``info`` also names Mesa's shader cache (lavapipe's
compiled shaders), which ``clear`` leaves alone.
"""

from __future__ import annotations

import argparse
import json
import os
from collections.abc import Callable
from pathlib import Path

__all__ = ["configure", "mesa_shader_cache", "run"]


def configure(parser: argparse.ArgumentParser) -> Callable[[argparse.Namespace], int]:
    sub = parser.add_subparsers(dest="cache_command", metavar="ACTION", required=True)
    info = sub.add_parser("info", help="where the cache is, entries and bytes per kind, bound",
                          description="where the cache is, entries and bytes per kind, bound")
    info.add_argument("--json", action="store_true", help="print one JSON object")
    sub.add_parser("clear", help="delete every cache entry", description="delete every cache "
                   "entry (the next runs fill it again)")
    return run


def mesa_shader_cache() -> dict[str, object]:
    """Mesa's own shader disk cache, which spares lavapipe its compiles (docs/cache.md): the
    folder Mesa uses (``MESA_SHADER_CACHE_DIR``, else ``$XDG_CACHE_HOME``, else ``~/.cache``,
    each + ``mesa_shader_cache``), whether it is on, and its bytes. Reported, never cleared
    here."""
    env = os.environ
    off = env.get("MESA_SHADER_CACHE_DISABLE", "").strip().lower() in ("1", "true", "yes")
    base = env.get("MESA_SHADER_CACHE_DIR") or env.get("XDG_CACHE_HOME") or str(
        Path.home() / ".cache")
    folder = Path(base) / "mesa_shader_cache"
    size = sum(f.stat().st_size for f in folder.rglob("*") if f.is_file()) if (
        folder.is_dir()) else 0
    return {"folder": str(folder), "enabled": not off, "bytes": size}


def _mib(n: int) -> str:
    return f"{n / (1 << 20):.1f} MiB"


def run(args: argparse.Namespace) -> int:
    from marschner_wgpu import cache

    if args.cache_command == "clear":
        root = cache.cache_root()
        if root is None:
            print(f"cache: off ({cache.CACHE_ENV}=off): nothing to clear")
            return 0
        n, freed = cache.clear_cache()
        print(f"cache: cleared {n} entries ({_mib(freed)}) from {root}")
        return 0
    info = cache.cache_info()
    mesa = mesa_shader_cache()
    if args.json:
        info = {**info, "mesa_shader_cache": mesa}
        print(json.dumps(info, indent=2, sort_keys=True))
        return 0
    mesa_line = (f"mesa:    {mesa['folder']} ({_mib(int(mesa['bytes']))}; Mesa's own cache of "
                 "lavapipe's compiled shaders, not cleared here)" if mesa["enabled"] else
                 "mesa:    off (MESA_SHADER_CACHE_DISABLE): lavapipe compiles every shader "
                 "in every process")
    if not info["enabled"]:
        print(f"cache: off ({cache.CACHE_ENV}=off)")
        print(mesa_line)
        return 0
    print(f"root:    {info['root']}")
    print(f"bound:   {_mib(info['max_bytes'])} ({cache.MAX_MB_ENV}; least recently used "
          "entries go first)")
    print(f"entries: {info['entries']} ({_mib(info['bytes'])})")
    for kind, k in sorted(info["kinds"].items()):
        print(f"  {kind:24s} {k['entries']:6d} entries {_mib(k['bytes']):>12s}")
    print(mesa_line)
    return 0
