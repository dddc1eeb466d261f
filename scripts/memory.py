"""Host memory of the renderer: growth over repeated renders, and the peak of one render.

``growth``: one ``Renderer``, ``--warmup`` renders, then ``--renders`` more of the same scene,
with the resident set size (``/proc/self/statm``) after every ``--every`` renders; for each
``--variant`` (a small scene: 64², 200 strands × 9 points, LUTs 32², 128² shadow maps, plus the
variant's keys),
one after another in this process. ``peak``: one render of a scene (the bundled default scene
plus ``--set`` overrides): the peak resident set size during it (``VmHWM``, reset before the
render) and the resident set before it (after a 10-strand render of the same settings:
device, LUTs and pipelines ready).

Usage::

    python scripts/memory.py growth [--renders 400] [--warmup 20] [--every 50]
                                    [--variant NAME ...] [--json]
    python scripts/memory.py peak --set hair.strands=300000 [--set ...] [--json]

The figures of ``docs/memory.md`` come from these two commands; ``tests/render/test_memory.py``
runs them in a subprocess, so that no other test disturbs the measurement.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import time
from typing import Any

#: The small scene of ``growth`` (each variant's keys are merged into it).
BASE_SCENE: dict[str, Any] = {
    "render": {"width": 64, "height": 64, "msaa": 1, "lut_size": 32},
    "hair": {"strands": 200, "segments": 8},
    # 128² shadow maps, not the default 1024²: what the growth test renders is every
    # pipeline once per frame, not a map's texels (clearing two lights' 1024² planes was
    # half of each small frame's time).
    "effects": {"shadow_resolution": 128},
}
#: Scene variants of ``growth``: together they use every hair pipeline (each shading path,
#: lights of both kinds, shadows, transparency, MSAA), so that a pipeline whose shader
#: lavapipe re-compiles at every draw shows up as growth.
VARIANTS: dict[str, dict[str, Any]] = {
    "default": {},
    "analytic": {"render": {"shading": "analytic"}, "material": {"eccentricity": 0.85}},
    "kajiya-kay": {"render": {"shading": "kajiya-kay"}},
    "per-vertex": {"render": {"shading_rate": "vertex"}},
    "point-light": {"lights": [
        {"type": "directional", "direction": [-1.0, 1.0, 1.5], "intensity": 2.0},
        {"type": "point", "position": [0.0, 1.0, 3.0], "intensity": 3.0}]},
    "shadows-deep": {"effects": {"shadows": "deep", "shadow_resolution": 64}},
    "shadows-opacity": {"effects": {"shadows": "opacity", "shadow_resolution": 64}},
    "transparent": {"material": {"opacity": 0.5}},
    "msaa4": {"render": {"msaa": 4}},
}


def rss_mb() -> float:
    """Resident set size of this process, MB (``/proc/self/statm``)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def peak_mb() -> float:
    """Peak resident set size of this process, MB: ``VmHWM`` of ``/proc/self/status`` (since
    :func:`reset_peak`). Not ``ru_maxrss``: that survives ``execve``, so a subprocess started
    by a large parent (a pytest session) reports the parent's size."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # pragma: no cover


def reset_peak() -> None:
    """Start :func:`peak_mb` again from the current resident set (Linux ≥ 4.0)."""
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")


def _merge(base: dict[str, Any], extra: dict[str, Any]) -> dict[str, Any]:
    out = {k: dict(v) if isinstance(v, dict) else v for k, v in base.items()}
    for k, v in extra.items():
        out[k] = {**out.get(k, {}), **v} if isinstance(v, dict) else v
    return out


def growth(variants: list[str], renders: int, warmup: int, every: int) -> list[dict[str, Any]]:
    """Per variant: ``{"variant", "passes", "curve": [(renders, MB above the warm RSS)]}``."""
    from marschner_wgpu.render import Renderer
    from marschner_wgpu.scene import load_scene

    renderer = Renderer()
    scenes = {name: load_scene(_merge(BASE_SCENE, VARIANTS[name])) for name in variants}
    for scene in scenes.values():  # every pipeline exists before any measurement
        renderer.render(scene, hdr=False)
    rows = []
    for name, scene in scenes.items():
        for _ in range(warmup):
            result = renderer.render(scene, hdr=False)
        base = rss_mb()
        curve = [(0, 0.0)]
        for i in range(1, renders + 1):
            renderer.render(scene, hdr=False)
            if i % every == 0 or i == renders:
                curve.append((i, round(rss_mb() - base, 3)))
        rows.append({"variant": name, "passes": list(result.plan.passes), "curve": curve})
    return rows


def peak(overrides: list[str]) -> dict[str, Any]:
    """One render of the default scene with ``overrides``: peak RSS and timings."""
    from marschner_wgpu.render import Renderer
    from marschner_wgpu.scene import default_scene_path, load_scene

    renderer = Renderer()
    scene = load_scene(default_scene_path(), overrides=overrides)
    # The device, LUTs and pipelines first (a 10-strand render of the same settings): the
    # base is the process ready to render, so that the peak above it is the model's cost.
    renderer.render(scene.with_overrides(["hair.strands=10"]))
    reset_peak()
    base = rss_mb()
    t0 = time.perf_counter()
    result = renderer.render(scene)
    return {"overrides": overrides, "base_mb": round(base, 1), "peak_mb": round(peak_mb(), 1),
            "points": renderer.load_hair(scene).n_points,
            "seconds": round(time.perf_counter() - t0, 1),
            "timings_ms": {k: round(v) for k, v in result.timings.items()}}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    g = sub.add_parser("growth", help="RSS over repeated renders of one scene")
    g.add_argument("--renders", type=int, default=400)
    g.add_argument("--warmup", type=int, default=20)
    g.add_argument("--every", type=int, default=50)
    g.add_argument("--variant", action="append", choices=sorted(VARIANTS))
    g.add_argument("--json", action="store_true")
    p = sub.add_parser("peak", help="peak RSS of one render of the default scene")
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE")
    p.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if args.cmd == "growth":
        rows = growth(args.variant or ["default"], args.renders, args.warmup, args.every)
        if args.json:
            print(json.dumps(rows))
        else:
            for row in rows:
                print(f"{row['variant']} ({' + '.join(row['passes'])}):")
                print("  renders  MB above the warm RSS")
                for n, mb in row["curve"]:
                    print(f"  {n:7d}  {mb:8.2f}")
    else:
        row = peak(args.set)
        print(json.dumps(row) if args.json else
              f"peak RSS {row['peak_mb']:.0f} MB (process before the render "
              f"{row['base_mb']:.0f} MB), {row['seconds']} s, {row['timings_ms']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
