"""The shadow benchmark (to be folded into ``marschner-wgpu bench effects``): frame time of each
``effects.shadows`` mode as a ratio to no shadows.

Method: the bundled default scene (wavy hair on the head, LUT Marschner, one directional
light, 4× MSAA) at each (strands, image size, shadow resolution), rendered by one warm
:class:`Renderer` with ``effects.shadows`` = "none", "opacity" (16 planes) and "deep"
(4 layers). A frame is wall clock from ``Renderer.render_hair`` (uniforms, recording, submit)
to the end of the blocking uint8 readback (no HDR readback); each figure is the median of
``repeats`` frames after two warm-up frames (pipeline creation, first-use compile, LUT bake).
``ratio`` is the frame time over the "none" frame time of the same row. On a shared CPU
adapter timings vary ±40 % between runs: compare ratios within one run.
"""

from __future__ import annotations

import argparse
from typing import Any

from marschner_wgpu.bench.common import emit, frame_renderer, median_ms

__all__ = ["MODES", "format_table", "run_bench_shadows", "shadow_rows"]

MODES = ("none", "opacity", "deep")


def shadow_rows(quick: bool = False, repeats: int = 5) -> list[dict[str, Any]]:
    """One dict per (strands, size, shadow_resolution): ``strands, vertices, size,
    shadow_resolution`` and, per mode m, ``<m>_ms`` and ``<m>_ratio`` (to "none").

    ``quick``: 2000 strands at 256² with 256² maps, and 512² with 512² maps, 3 frames each;
    otherwise 2000 and 10 000 strands at 512² with 512² maps (the defaults), 5 frames.
    """
    from marschner_wgpu.scene import default_scene_path, load_scene

    if repeats < 1:
        raise ValueError(f"repeats = {repeats!r}: expected ≥ 1")
    if quick:
        configs, repeats = [(2000, 256, 256), (2000, 512, 512)], min(repeats, 3)
    else:
        configs = [(2000, 512, 512), (10_000, 512, 512)]
    renderer = frame_renderer()
    rows = []
    for strands, size, res in configs:
        base = load_scene(default_scene_path(), overrides=[
            f"hair.strands={strands}", f"render.width={size}", f"render.height={size}",
            f"effects.shadow_resolution={res}"])
        model = renderer.load_hair(base)
        row: dict[str, Any] = {"strands": strands, "vertices": model.n_points, "size": size,
                               "shadow_resolution": res}
        for mode in MODES:
            scene = base.with_overrides([f"effects.shadows={mode}"])

            def frame(scene: Any = scene, model: Any = model) -> None:
                renderer.render_hair(model, scene, hdr=False)

            for _ in range(2):
                frame()
            row[f"{mode}_ms"] = median_ms(frame, repeats)
        for mode in MODES:
            row[f"{mode}_ratio"] = row[f"{mode}_ms"] / row["none_ms"]
        rows.append(row)
    return rows


def format_table(rows: list[dict[str, Any]], device: str = "") -> str:
    """A Markdown table of :func:`shadow_rows` rows."""
    lines = [f"Shadow cost, frame time median, wall clock to blocking readback{device}", "",
             "| strands | vertices | image | shadow map | none ms | opacity (16) ms (×none) "
             "| deep (4) ms (×none) |", "|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['strands']} | {r['vertices']} | {r['size']}² | "
                     f"{r['shadow_resolution']}² | {r['none_ms']:.1f} | "
                     f"{r['opacity_ms']:.1f} ({r['opacity_ratio']:.2f}) | "
                     f"{r['deep_ms']:.1f} ({r['deep_ratio']:.2f}) |")
    return "\n".join(lines)


def run_bench_shadows(argv: list[str]) -> int:
    """``bench shadows [--quick] [--repeats N] [--json]``: prints a Markdown table."""
    p = argparse.ArgumentParser(prog="marschner-wgpu bench shadows",
                                description="frame time of opacity and deep opacity shadow "
                                            "maps relative to no shadows")
    p.add_argument("--quick", action="store_true",
                   help="2000 strands, 256² and 512², 3 frames each")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--json", action="store_true", help="print the rows as JSON")
    a = p.parse_args(argv)
    rows = shadow_rows(a.quick, a.repeats)
    return emit(rows, a.json, format_table)
