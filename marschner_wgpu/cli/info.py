"""``marschner-wgpu info``: the wgpu adapter, features and limits in use."""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from typing import Any

__all__ = ["configure", "run"]


def configure(parser: argparse.ArgumentParser) -> Callable[[argparse.Namespace], int]:
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    return run


def run(args: argparse.Namespace) -> int:
    from marschner_wgpu import gpu

    info = gpu.adapter_info()
    if args.json:
        print(json.dumps(info, indent=2, sort_keys=True))
        return 0
    print(f"adapter:    {info['name']}")
    print(f"type:       {info['adapter_type']}")
    print(f"backend:    {info['backend_type']}")
    print(f"driver:     {info['description']}")
    print(f"lavapipe:   {'yes' if info['lavapipe'] else 'no'}")
    print(f"fallback:   {_fallback_text(info)}")
    print(f"wgpu:       {info['wgpu_version']} (wgpu-native {info['wgpu_native_version']})")
    print(f"features:   {', '.join(info['features']) or '(none)'}")
    if "cffi_speedup" in info:
        print(f"cffi:       {_speedup_text(info['cffi_speedup'])}")
    print("limits used:")
    for key, value in info["limits"].items():
        print(f"  {key:40s} {value}")
    return 0


def _fallback_text(info: dict[str, Any]) -> str:
    if not info.get("fallback"):
        return "no"
    if info.get("lavapipe"):
        return "yes (software rasteriser: slow, but the golden images are made on it)"
    return "yes (software rasteriser: slow)"


def _speedup_text(status: dict[str, Any]) -> str:
    """The cffi speed-up (``gpu.cffi_speedup``): active, or a warning saying why not."""
    if status.get("active"):
        return (f"type parsing batched ({status['primed']} C types primed in "
                f"{status['seconds'] * 1e3:.0f} ms)")
    return (f"warning: type parsing not batched, {status.get('reason')}: every process pays "
            "about 2 s more start-up")
