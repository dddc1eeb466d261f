"""What the benchmarks share: the timing primitive, the output of rows, an argument parser.

Timings are wall clock (``time.perf_counter``) and medians; each benchmark warms up before it
measures (pipeline creation, lavapipe's first-use compile).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections.abc import Callable, Sequence
from typing import Any

__all__ = ["emit", "frame_renderer", "int_list", "median_ms"]


def frame_renderer() -> Any:
    """A ``Renderer`` that draws every pass of every frame: ``reuse_shadow_maps`` off, so a
    block of identical frames times the shadow maps each time (what a frame costs), not
    once."""
    from marschner_wgpu.render import Renderer

    renderer = Renderer()
    renderer.reuse_shadow_maps = False
    return renderer


def emit(rows: Sequence[dict[str, Any]], as_json: bool,
         table: Callable[[Any, str], str], note: str = "") -> int:
    """Print a benchmark's rows: JSON, or ``table(rows, title)`` whose title names the adapter
    (and ``note``). Returns the exit status 0."""
    if as_json:
        print(json.dumps(list(rows), indent=2))
        return 0
    from marschner_wgpu import gpu

    print(table(rows, f" ({gpu.adapter_info()['name']}{note})"))
    return 0


def median_ms(fn: Callable[[], Any], repeats: int) -> float:
    """Median wall-clock time of ``repeats`` calls of ``fn``, in ms (warm up before)."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e3


def int_list(text: str) -> tuple[int, ...]:
    """argparse type: comma-separated integers (``"64,128"`` → ``(64, 128)``)."""
    try:
        return tuple(int(s) for s in text.split(",") if s.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated integers, got {text!r}"
                                         ) from None
