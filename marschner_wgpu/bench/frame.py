"""The frame benchmark (``marschner-wgpu bench frame``): what each evaluation choice costs
against a flat-shaded frame of the same strands, with each pass's time.

Method: the bundled default scene (or ``--set`` overrides of it), its hair loaded once, one
warm :class:`~marschner_wgpu.render.Renderer`. Each variant (:data:`VARIANTS`, a set of
``load_scene`` overrides) is timed in **its own block** of frames: two warm-up frames
(pipeline creation, lavapipe's first-use compile, the LUT bakes), then ``repeats`` frames,
median. Interleaving pipelines frame by frame slows every variant on lavapipe
(``shared/PERF-NOTES.md``: a flat frame 436 ms in its own block, 1258 ms interleaved), so the
blocks never mix. ``--rounds N`` runs the whole list N times (alternating blocks) and reports
the median over rounds, so a drift of the shared machine hits every row alike.

- *frame*: wall clock of ``Renderer.render_hair(model, scene, hdr=False)`` (uniforms,
  recording, one submit, the blocking uint8 readback).
- *× flat*: frame over the ``flat`` row's frame (the first row) of the same round.
- *per pass*: one more frame after the block with ``pass_timings=True``: each pass object
  (and each part of the OIT pass: eye planes, eye cut, hair, composite) recorded into its
  own command buffer, submitted alone and waited for (wall clock; the measured fallback for
  GPU timestamps, ``Renderer.render_hair``). Their sum is a little more than the frame (one
  wait per part).

Timings on a shared CPU adapter vary ±40 % between runs: compare ratios within one run.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import statistics
from collections.abc import Sequence
from typing import Any

from marschner_wgpu.bench.common import emit, frame_renderer, median_ms
from marschner_wgpu.scene.camera import turntable_eyes

__all__ = ["VARIANTS", "FrameVariant", "bench_frame", "format_table", "run_bench_frame"]


@dataclasses.dataclass(frozen=True)
class FrameVariant:
    """One row: ``overrides`` applied on top of the scene."""

    name: str
    overrides: tuple[str, ...] = ()
    note: str = ""
    #: Frames of a turntable: each frame's camera 90° on from the last, all drawn with the
    #: first view's plan as ``render --turntable`` draws them, the renderer keeping the shadow
    #: maps (``Renderer.reuse_shadow_maps``; every other row draws them each frame).
    turntable: bool = False


#: Today's evaluation (every term per fragment), for the rows that compare against it.
FRAGMENT = ("effects.smooth_rate='fragment'", "effects.dual_response='analytic'")

#: The rows, in order; the first is the baseline of × flat.
VARIANTS: list[FrameVariant] = [
    FrameVariant("flat", ("render.shading='kajiya-kay'", "effects.shadows='none'",
                          "effects.ambient=false", "effects.diffuse=false",
                          "effects.visibility='weighted'"),
                 "Kajiya–Kay colour, no shadows, no ambient, the same coverage lines (one "
                 "hair pass: [MB13]'s weight, no eye visibility passes)"),
    FrameVariant("single (no shadows)", ("effects.multiple_scattering='none'",
                                        "effects.shadows='none'"),
                 "single scattering from the LUTs"),
    FrameVariant("single + deep (fragment)", ("effects.multiple_scattering='none'",
                                              "effects.shadows='deep'", *FRAGMENT),
                 "n per fragment (16 deep planes)"),
    FrameVariant("dual + deep (fragment)", ("effects.multiple_scattering='dual'",
                                            "effects.shadows='deep'", *FRAGMENT),
                 "today's default: n, widened lobes, dual table per fragment"),
    FrameVariant("single + deep (vertex n)", ("effects.multiple_scattering='none'",
                                              "effects.shadows='deep'",
                                              "effects.smooth_rate='vertex'"),
                 "n per vertex, interpolated"),
    FrameVariant("dual + deep (vertex smooth)", ("effects.multiple_scattering='dual'",
                                                 "effects.shadows='deep'",
                                                 "effects.smooth_rate='vertex'"),
                 "n, multiple scattering (response table), environment, diffuse per "
                 "vertex; R/TT/TRT per fragment (the default)"),
    FrameVariant("dual + deep (vertex smooth) weighted OIT",
                 ("effects.multiple_scattering='dual'", "effects.shadows='deep'",
                  "effects.smooth_rate='vertex'", "effects.visibility='weighted'"),
                 "as the default without the eye visibility passes ([MB13]'s depth weight)"),
    FrameVariant("dual + deep (vertex smooth) analytic response",
                 ("effects.multiple_scattering='dual'", "effects.shadows='deep'",
                  "effects.smooth_rate='vertex'", "effects.dual_response='analytic'"),
                 "as the default with the widened lobes evaluated per vertex instead of "
                 "the response table"),
    FrameVariant("dual + deep 8 planes (vertex smooth)",
                 ("effects.multiple_scattering='dual'", "effects.shadows='deep'",
                  "effects.smooth_rate='vertex'", "effects.shadow_layers=8"),
                 "as the default with 8 deep planes (2 array layers) instead of 16"),
    FrameVariant("dual + deep 4 planes (vertex smooth)",
                 ("effects.multiple_scattering='dual'", "effects.shadows='deep'",
                  "effects.smooth_rate='vertex'", "effects.shadow_layers=4"),
                 "as the default with 4 deep planes (one array layer) instead of 16"),
    FrameVariant("dual + deep 256² maps (vertex smooth)",
                 ("effects.multiple_scattering='dual'", "effects.shadows='deep'",
                  "effects.smooth_rate='vertex'", "effects.shadow_resolution=256"),
                 "as the default with 256² shadow maps instead of 1024²"),
    FrameVariant("deep maps as lines", ("effects.shadow_raster='lines'",),
                 "as the default with the deep maps' hair rasterised as line strips and "
                 "blended (before the compute splat)"),
    FrameVariant("eye planes as lines", ("effects.eye_raster='lines'",),
                 "as the default with the eye visibility planes rasterised (passes eye_depth, "
                 "eye_opacity; before the compute splat)"),
    FrameVariant("shadow strands every 2nd", ("effects.shadow_strand_step=2",),
                 "as the default, the shadow maps drawing every 2nd strand twice as dense"),
    FrameVariant("shadow strands every 4th", ("effects.shadow_strand_step=4",),
                 "as the default, the shadow maps drawing every 4th strand 4× as dense"),
    FrameVariant("the default as a turntable (shadow maps reused)", (),
                 "as the default, each frame's camera 90° on about the target: the shadow "
                 "maps are drawn once (Renderer.reuse_shadow_maps)", turntable=True),
    FrameVariant("all per vertex", ("render.shading_rate='vertex'",),
                 "render.shading_rate = 'vertex': every term per vertex"),
    FrameVariant("all per vertex 8 planes", ("render.shading_rate='vertex'",
                                             "effects.shadow_layers=8"),
                 "every term per vertex, 8 deep planes"),
]


def _variants_named(names: Sequence[str] | None) -> list[FrameVariant]:
    if names is None:
        return list(VARIANTS)
    known = {v.name: v for v in VARIANTS}
    bad = [n for n in names if n not in known]
    if bad:
        raise ValueError(f"unknown frame variant(s) {bad}: expected names from {list(known)}")
    return [VARIANTS[0], *(known[n] for n in names if n != VARIANTS[0].name)]


def bench_frame(variants: Sequence[FrameVariant] | None = None, overrides: Sequence[str] = (),
                repeats: int = 3, rounds: int = 1) -> list[dict[str, Any]]:
    """One dict per variant: ``variant, note, passes, frame_ms`` (median over rounds of each
    block's median), ``frame_ratio`` (to the first row, per round, then the median),
    ``rounds`` (each round's ms) and ``pass_ms`` ({pass: ms} of the last round's timed
    frame)."""
    from marschner_wgpu.render import plan_for
    from marschner_wgpu.scene import default_scene_path, load_scene

    if repeats < 1 or rounds < 1:
        raise ValueError(f"repeats = {repeats!r}, rounds = {rounds!r}: expected ≥ 1 each")
    variants = list(VARIANTS if variants is None else variants)
    renderer = frame_renderer()
    base = load_scene(default_scene_path(), overrides=list(overrides))
    model = renderer.load_hair(base)
    rows: dict[str, dict[str, Any]] = {}
    for _ in range(rounds):
        first = None
        for v in variants:
            scene = base.with_overrides(list(v.overrides))
            views = [scene.with_overrides([f"camera.eye={list(eye)}"]) for eye in
                     turntable_eyes(scene.camera.eye, scene.camera.target, scene.camera.up,
                                    4)] if v.turntable else [scene]
            # a turntable draws every view with the first view's plan (render --turntable)
            plan = plan_for(views[0], model)
            turn = itertools.count()

            def frame() -> None:
                view = views[next(turn) % len(views)]
                renderer.render_hair(model, view, hdr=False, plan=plan)

            renderer.reuse_shadow_maps = v.turntable
            try:
                for _ in range(2):
                    frame()
                ms = median_ms(frame, repeats)
                timed = renderer.render_hair(model, views[next(turn) % len(views)], hdr=False,
                                             plan=plan, pass_timings=True)
            finally:
                renderer.reuse_shadow_maps = False
            first = ms if first is None else first
            row = rows.setdefault(v.name, {"variant": v.name, "note": v.note,
                                           "passes": list(plan.passes), "rounds": [],
                                           "ratios": []})
            row["rounds"].append(ms)
            row["ratios"].append(ms / first)
            row["pass_ms"] = {k.removeprefix("pass:"): t for k, t in timed.timings.items()
                              if k.startswith("pass:")}
    out = []
    for row in rows.values():
        row["frame_ms"] = statistics.median(row["rounds"])
        row["frame_ratio"] = statistics.median(row.pop("ratios"))
        out.append(row)
    return out


def _short(name: str) -> str:
    return {"shadow_depth+shadow_cut+shadow_opacity": "shadow",
            "shadow_depth+shadow_splat+shadow_resolve": "shadow",
            "shadow_depth+shadow_opacity": "shadow", "shadow_opacity": "shadow",
            "head+head_depth": "head", "eye_splat+eye_resolve": "eye splat",
            "eye_depth+eye_opacity": "eye lines", "oit_composite": "composite"
            }.get(name, name)


def format_table(rows: list[dict[str, Any]], title: str = "") -> str:
    """A Markdown table of :func:`bench_frame` rows, per-pass times in the last column."""
    lines = [f"Frame time per evaluation choice, median of a block of warm frames, wall clock "
             f"to blocking readback{title}", "",
             "| variant | frame ms | × flat | per pass ms (alone, waited) | note |",
             "|---|---:|---:|---|---|"]
    for r in rows:
        per = ", ".join(f"{_short(k)} {v:.0f}" for k, v in r["pass_ms"].items())
        lines.append(f"| {r['variant']} | {r['frame_ms']:.0f} | {r['frame_ratio']:.2f} | "
                     f"{per} | {r['note']} |")
    return "\n".join(lines)


def run_bench_frame(argv: list[str]) -> int:
    """``marschner-wgpu bench frame [--quick] [--variants a,b] [--set ..] [--repeats N]
    [--rounds N] [--json]``."""
    p = argparse.ArgumentParser(prog="marschner-wgpu bench frame",
                                description="frame time of each evaluation choice against a "
                                            "flat-shaded frame of the same strands, with "
                                            "per-pass times")
    p.add_argument("--quick", action="store_true",
                   help="2000 strands at 128² (seconds, for a smoke test)")
    p.add_argument("--variants", default=None,
                   help=f"comma-separated row names ({VARIANTS[0].name!r} always runs first)")
    p.add_argument("--set", metavar="SECTION.KEY=VALUE", action="append", default=[],
                   dest="set_items", help="override one key of the default scene (repeatable)")
    p.add_argument("--repeats", type=int, default=3, help="frames per block (median)")
    p.add_argument("--rounds", type=int, default=1,
                   help="run every block this many times, alternating (median over rounds)")
    p.add_argument("--json", action="store_true", help="print the rows as JSON")
    a = p.parse_args(argv)
    for item in a.set_items:
        if "=" not in item:
            p.error(f"--set expects section.key=value, got {item!r}")
    overrides = list(a.set_items)
    if a.quick:
        overrides = ["hair.strands=2000", "render.width=128", "render.height=128", *overrides]
    try:
        variants = _variants_named(a.variants.split(",") if a.variants else None)
    except ValueError as e:
        p.error(str(e))
    rows = bench_frame(variants, overrides, a.repeats, a.rounds)
    extra = f"; overrides {' '.join(overrides)}" if overrides else ""
    return emit(rows, a.json, format_table, extra)
