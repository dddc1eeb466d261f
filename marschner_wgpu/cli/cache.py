"""``marschner-wgpu cache info|clear``: the persistent cache (:mod:`marschner_wgpu.cache`).

``info`` prints where the cache lives (``MARSCHNER_WGPU_CACHE`` or the user cache folder), its
entries and bytes per kind (``lut-bake``: baked LUT textures; ``plan-dual-bound``: the plan's
multiple-scattering bound; others' kinds alike) and the size bound
(``MARSCHNER_WGPU_CACHE_MAX_MB``); ``--json`` prints the same as one object. ``clear`` deletes
every entry and says how many and how much.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable

__all__ = ["configure", "run"]


def configure(parser: argparse.ArgumentParser) -> Callable[[argparse.Namespace], int]:
    sub = parser.add_subparsers(dest="cache_command", metavar="ACTION", required=True)
    info = sub.add_parser("info", help="where the cache is, entries and bytes per kind, bound",
                          description="where the cache is, entries and bytes per kind, bound")
    info.add_argument("--json", action="store_true", help="print one JSON object")
    sub.add_parser("clear", help="delete every cache entry", description="delete every cache "
                   "entry (the next runs fill it again)")
    return run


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
    if args.json:
        print(json.dumps(info, indent=2, sort_keys=True))
        return 0
    if not info["enabled"]:
        print(f"cache: off ({cache.CACHE_ENV}=off)")
        return 0
    print(f"root:    {info['root']}")
    print(f"bound:   {_mib(info['max_bytes'])} ({cache.MAX_MB_ENV}; least recently used "
          "entries go first)")
    print(f"entries: {info['entries']} ({_mib(info['bytes'])})")
    for kind, k in sorted(info["kinds"].items()):
        print(f"  {kind:24s} {k['entries']:6d} entries {_mib(k['bytes']):>12s}")
    return 0
