"""The render benchmark (``marschner-wgpu bench render``): frame time per shading mode.

Method: straight strands of 32 vertices (``generate_hair(n, "straight", scalp="sphere",
segments=31)``, no head, one directional light) rendered by one warm :class:`Renderer` at
each size and MSAA setting, for the variants of ``hair_lines.wgsl`` selected by the plan's
override constants: flat colour (``MW_SHADING`` 0), Kajiya–Kay diffuse + ambient (1), LUT
Marschner + diffuse + ambient (2) at fragment rate and at vertex rate (``MW_PER_VERTEX``:
shaded once per strand vertex, interpolated by the raster), and the analytic path (3, no LUT)
at both rates. A frame is wall clock from ``Renderer.render`` (uniform
writes, recording, submit) to the end of the blocking uint8 readback (no HDR readback); each
figure is the median of ``repeats`` frames after two warm-up frames (pipeline creation and
lavapipe's first-use compile; the LUTs are baked in the warm-up). ``ratio`` is the frame time
over the flat-colour frame time of the same row. On a shared CPU adapter timings vary ±40 %
between runs: compare ratios within one run.

``--primitives`` (:func:`bench_primitives`, issue 17): the same strands with LUT shading at
one size and MSAA, drawn three ways: ``unweighted`` — the opaque 1-px line strips of before
coverage (plan pass ``hair``, multisampled with the scene's MSAA, depth-written), ``line`` —
coverage-weighted single-sampled line strips through weighted blended OIT, ``ribbon`` —
camera-facing quads by vertex pulling through the same OIT; ratios are over ``unweighted``.
"""

from __future__ import annotations

import argparse
from typing import Any

from marschner_wgpu.bench.common import emit, frame_renderer, int_list, median_ms

__all__ = ["PRIMITIVE_ROWS", "SHADINGS", "bench_primitives", "bench_render", "format_table",
           "format_primitives_table", "run_bench_render"]

#: (column name, plan shading, render.shading_rate)
SHADINGS = (
    ("flat", "flat", "fragment"),
    ("kajiya-kay", "kajiya-kay", "fragment"),
    ("lut", "lut", "fragment"),
    ("lut-vertex", "lut", "vertex"),
    ("analytic", "analytic", "fragment"),
    ("analytic-vertex", "analytic", "vertex"),
)


def bench_render(strands: tuple[int, ...] = (10_000, 50_000), sizes: tuple[int, ...] = (512, 1024),
                 msaas: tuple[int, ...] = (1, 4), repeats: int = 5) -> list[dict[str, Any]]:
    """One dict per (strands, size, msaa): ``strands, vertices, size, msaa`` and, per shading
    s, ``<s>_ms`` and ``<s>_ratio`` (to flat)."""
    from marschner_wgpu.hair import generate_hair
    from marschner_wgpu.plan import build_plan
    from marschner_wgpu.scene import load_scene

    if repeats < 1:
        raise ValueError(f"repeats = {repeats!r}: expected ≥ 1")
    renderer = frame_renderer()
    rows = []
    for n in strands:
        model = generate_hair(n, "straight", scalp="sphere", seed=0, segments=31)
        for size in sizes:
            for msaa in msaas:
                base = {
                    "camera": {"eye": [0.0, 0.0, 4.0], "target": [0.0, 0.2, 0.0]},
                    "lights": [{"direction": [-1.0, 1.0, 1.5], "intensity": 3.0}],
                    "head": {"enabled": False},
                    "render": {"width": size, "height": size, "msaa": msaa},
                    "effects": {"auto_cull": False},
                }
                row: dict[str, Any] = {"strands": n, "vertices": model.n_points, "size": size,
                                       "msaa": msaa}
                for name, shading, rate in SHADINGS:
                    scene = load_scene({**base, "render": {**base["render"],
                                                           "shading_rate": rate}})
                    plan = build_plan(scene, shading=shading)

                    def frame(scene: Any = scene, plan: Any = plan, model: Any = model) -> None:
                        renderer.render_hair(model, scene, hdr=False, plan=plan)

                    for _ in range(2):
                        frame()
                    row[f"{name}_ms"] = median_ms(frame, repeats)
                for name, _, _ in SHADINGS:
                    row[f"{name}_ratio"] = row[f"{name}_ms"] / row["flat_ms"]
                rows.append(row)
    return rows


#: Columns of :func:`bench_primitives`: name and what is drawn.
PRIMITIVE_ROWS = (("unweighted", "opaque 1-px lines, MSAA (before issue 17)"),
                  ("line", "coverage-weighted lines, OIT"),
                  ("ribbon", "coverage-weighted ribbons, OIT"))


def unweighted_plan(plan: Any) -> Any:
    """``plan`` with the hair drawn as before coverage: the opaque ``hair`` pass in place of
    ``head_depth``, ``hair_oit`` and ``oit_composite``."""
    import dataclasses

    drop = ("head_depth", "hair_oit", "oit_composite")
    passes = [p for p in plan.passes if p not in drop]
    passes.insert(passes.index("tonemap"), "hair")
    return dataclasses.replace(plan, passes=tuple(passes))


def bench_primitives(strands: tuple[int, ...] = (10_000, 100_000), size: int = 512,
                     msaa: int = 4, repeats: int = 5) -> list[dict[str, Any]]:
    """One dict per strand count: ``strands, vertices, size, msaa, width_px`` (the projected
    width range) and, per :data:`PRIMITIVE_ROWS` name p, ``<p>_ms`` and ``<p>_ratio`` (to
    ``unweighted``)."""
    from marschner_wgpu.hair import generate_hair
    from marschner_wgpu.plan.drawn import plan_for
    from marschner_wgpu.scene import load_scene

    if repeats < 1:
        raise ValueError(f"repeats = {repeats!r}: expected ≥ 1")
    renderer = frame_renderer()
    rows = []
    for n in strands:
        model = generate_hair(n, "straight", scalp="sphere", seed=0, segments=31)
        row: dict[str, Any] = {"strands": n, "vertices": model.n_points, "size": size,
                               "msaa": msaa}
        for name, _ in PRIMITIVE_ROWS:
            scene = load_scene({
                "camera": {"eye": [0.0, 0.0, 4.0], "target": [0.0, 0.2, 0.0]},
                "lights": [{"direction": [-1.0, 1.0, 1.5], "intensity": 3.0}],
                "head": {"enabled": False},
                "render": {"width": size, "height": size, "msaa": msaa,
                           "primitive": "ribbon" if name == "ribbon" else "line"},
                "effects": {"auto_cull": False}})
            plan = plan_for(scene, model)
            row["width_px"] = plan.strand_width_px
            if name == "unweighted":
                plan = unweighted_plan(plan)

            def frame(scene: Any = scene, plan: Any = plan, model: Any = model) -> None:
                renderer.render_hair(model, scene, hdr=False, plan=plan)

            for _ in range(2):
                frame()
            row[f"{name}_ms"] = median_ms(frame, repeats)
        for name, _ in PRIMITIVE_ROWS:
            row[f"{name}_ratio"] = row[f"{name}_ms"] / row["unweighted_ms"]
        rows.append(row)
    return rows


def format_primitives_table(rows: list[dict[str, Any]], device: str = "") -> str:
    """A Markdown table of :func:`bench_primitives` rows."""
    head = ("| strands | vertices | size | MSAA | width px | "
            + " | ".join(f"{name} ms (×unweighted)" for name, _ in PRIMITIVE_ROWS) + " |")
    lines = [f"Hair primitive frame time, LUT shading, median, wall clock to blocking "
             f"readback{device}", "", head, "|" + "---:|" * (5 + len(PRIMITIVE_ROWS))]
    for r in rows:
        w = r.get("width_px")
        width = "?" if w is None else f"{w[0]:.2g}–{w[1]:.2g}"
        cells = " | ".join(f"{r[n + '_ms']:.1f} ({r[n + '_ratio']:.2f})"
                           for n, _ in PRIMITIVE_ROWS)
        lines.append(f"| {r['strands']} | {r['vertices']} | {r['size']}² | {r['msaa']}× | "
                     f"{width} | {cells} |")
    return "\n".join(lines)


def format_table(rows: list[dict[str, Any]], device: str = "") -> str:
    """A Markdown table of :func:`bench_render` rows."""
    cols = [name for name, _, _ in SHADINGS]
    head = ("| strands | vertices | size | MSAA | flat ms | "
            + " | ".join(f"{c} ms (×flat)" for c in cols[1:]) + " |")
    lines = [f"Render frame time, median, wall clock to blocking readback{device}", "", head,
             "|" + "---:|" * (4 + len(cols))]
    for r in rows:
        cells = " | ".join(f"{r[c + '_ms']:.1f} ({r[c + '_ratio']:.2f})" for c in cols[1:])
        lines.append(f"| {r['strands']} | {r['vertices']} | {r['size']}² | {r['msaa']}× | "
                     f"{r['flat_ms']:.1f} | {cells} |")
    return "\n".join(lines)


def run_bench_render(argv: list[str]) -> int:
    """``marschner-wgpu bench render [--quick] [--strands ..] [--sizes ..] [--msaa ..]``."""
    p = argparse.ArgumentParser(prog="marschner-wgpu bench render",
                                description="frame time of flat, Kajiya–Kay, LUT Marschner "
                                            "(fragment and vertex rate) and analytic shading")
    p.add_argument("--quick", action="store_true",
                   help="10k strands at 256² and 512², MSAA 1 and 4, 5 frames each")
    p.add_argument("--strands", type=int_list, default=(10_000, 50_000))
    p.add_argument("--sizes", type=int_list, default=(512, 1024))
    p.add_argument("--msaa", type=int_list, default=(1, 4))
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--json", action="store_true", help="print the rows as JSON")
    p.add_argument("--primitives", action="store_true",
                   help="instead: unweighted lines vs coverage-weighted lines vs ribbons at "
                        "--strands (default 10k and 100k), the first --sizes (512) and the "
                        "last --msaa (4)")
    a = p.parse_args(argv)
    if a.primitives:
        strands = a.strands if a.strands != (10_000, 50_000) else (10_000, 100_000)
        rows = bench_primitives(strands, a.sizes[0], a.msaa[-1], a.repeats)
        return emit(rows, a.json, format_primitives_table)
    if a.quick:
        a.strands, a.sizes = (10_000,), (256, 512)
    rows = bench_render(a.strands, a.sizes, a.msaa, a.repeats)
    return emit(rows, a.json, format_table)
