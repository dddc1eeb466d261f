"""The effects benchmark (``marschner-wgpu bench effects``): frame and bake time per effect plan.

Method: each bundled scene (``assets/scenes/*.toml``) is rendered under a list of
**variants**, each a set of ``load_scene`` overrides applied on top of the scene; the plan of
each is built with :func:`marschner_wgpu.render.plan_for` (what ``Renderer.render_hair``
would build) and handed to one warm :class:`~marschner_wgpu.render.Renderer`.

- *frame*: wall clock of ``Renderer.render_hair(model, scene, hdr=False, plan=plan)`` —
  uniform writes, command recording, submit, and the blocking uint8 readback — with the LUTs
  already baked (a cache hit), median of ``repeats`` frames after two warm-up frames
  (pipeline creation and lavapipe's first-use compile).
- *bake*: wall clock of ``bake_luts(..., lobes=plan.bake_lobes, cache=False)`` to the end of
  a blocking one-texel readback (``bake.wait_until_baked``, as ``bench bake``), median of
  ``repeats`` after one warm-up bake; "—" when the plan bakes nothing.
- *× full*: the frame (bake) time over the ``full`` variant's of the same scene. ``full``
  is the scene with every effect forced on (all lobes, diffuse, ambient, ``auto_cull =
  false``); the scene's own head, lights and shading stay as they are.

Every variant's overrides are data (:data:`VARIANTS`): a later effect (issue 9's shadow
modes) adds rows with :func:`add_variant` or by appending to the list, and nothing else
changes. On a shared CPU adapter timings vary ±40 % between runs: compare ratios within one
run, never absolute times across machines.
"""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from marschner_wgpu.bench.common import emit, frame_renderer, median_ms

__all__ = ["FULL", "QUICK", "VARIANTS", "Variant", "add_variant", "bench_effects",
           "format_table", "run_bench_effects"]


@dataclasses.dataclass(frozen=True)
class Variant:
    """One row per scene: ``overrides`` applied on top of the scene and of :data:`FULL`."""

    name: str
    overrides: tuple[str, ...] = ()
    note: str = ""


#: Forces every effect on; the baseline of every ratio and the start of every variant.
FULL = ("effects.lobes=['R', 'TT', 'TRT']", "effects.diffuse=true", "effects.ambient=true",
        "effects.auto_cull=false")

#: The rows of the table, in order; the first must be ``full`` (the baseline).
VARIANTS: list[Variant] = [
    Variant("full", (), "every lobe, diffuse, ambient; no culling"),
    Variant("R only", ("effects.lobes=['R']",), "no TT/TRT code, no N_TRT layer"),
    Variant("R+TT", ("effects.lobes=['R', 'TT']",), "no TRT: one N layer"),
    Variant("no head", ("head.enabled=false",), "head pass dropped"),
    Variant("no diffuse/ambient", ("effects.diffuse=false", "effects.ambient=false"),
            "filler terms compiled out"),
    Variant("dark hair, culled", ("material.sigma_a=[20.0, 30.0, 40.0]",
                                  "effects.auto_cull=true"), "TT, TRT auto-culled"),
    Variant("kajiya-kay", ("render.shading='kajiya-kay'",), "no bake, no lobes"),
    Variant("opacity shadows", ("effects.shadows='opacity'",),
            "16 opacity-map slices per light (issue 9)"),
    Variant("deep shadows", ("effects.shadows='deep'",),
            "depth pass + 16 deep opacity planes per light (issues 9, 16)"),
    Variant("transparent", ("material.opacity=0.5",), "weighted blended OIT (issue 9)"),
    Variant("single", ("effects.multiple_scattering='none'", "effects.shadows='none'"),
            "single scattering, unshadowed (issue 16's baseline)"),
    Variant("dual", ("effects.multiple_scattering='dual'", "effects.shadows='none'"),
            "dual scattering [Z08], n = 0: + lut_dual bake, local backscatter"),
    Variant("single + shadows", ("effects.multiple_scattering='none'",
                                 "effects.shadows='deep'"), "single scattering, deep maps"),
    Variant("dual + shadows", ("effects.multiple_scattering='dual'", "effects.shadows='deep'"),
            "dual scattering with the deep maps' strand count (the default)"),
]

#: ``--quick``: two scenes, small frames, LUTs and shadow maps, so the whole run takes seconds.
QUICK = {"scenes": ("default", "backlit"),
         "overrides": ("render.width=96", "render.height=96", "render.lut_size=64",
                       "hair.strands=500", "effects.shadow_resolution=128"),
         "repeats": 3}

def add_variant(variant: Variant) -> None:
    """Append a row (e.g. a shadow mode); a name already present is an error."""
    if any(v.name == variant.name for v in VARIANTS):
        raise ValueError(f"variant {variant.name!r} already exists: expected a new name")
    VARIANTS.append(variant)


def bundled_scenes() -> list[str]:
    """Names of ``assets/scenes/*.toml``, sorted."""
    from marschner_wgpu.scene import assets_dir

    return sorted(p.stem for p in (assets_dir() / "scenes").glob("*.toml"))


def bench_effects(scenes: Sequence[str] | None = None, variants: Sequence[Variant] | None = None,
                  overrides: Sequence[str] = (), repeats: int = 5) -> list[dict[str, Any]]:
    """One dict per (scene, variant): ``scene, variant, note, lobes, culled, passes, frame_ms,
    bake_ms`` (None when the plan bakes nothing), ``frame_ratio``, ``bake_ratio`` (to the
    scene's ``full`` row; None where either bake is None).

    ``overrides`` apply to every scene before :data:`FULL` and the variant's own.
    """
    from marschner_wgpu import bake
    from marschner_wgpu.render import plan_for
    from marschner_wgpu.scene import assets_dir, load_scene

    if repeats < 5:
        raise ValueError(f"repeats = {repeats!r}: expected ≥ 5 (medians of at least 5)")
    variants = list(VARIANTS if variants is None else variants)
    if not variants or variants[0].name != "full":
        raise ValueError("the first variant must be 'full' (the baseline of every ratio), got "
                         f"{[v.name for v in variants][:1]}")
    renderer = frame_renderer()
    rows: list[dict[str, Any]] = []
    for name in scenes if scenes is not None else bundled_scenes():
        path = Path(assets_dir() / "scenes" / f"{name}.toml")
        base = None
        for v in variants:
            scene = load_scene(path, overrides=[*overrides, *FULL, *v.overrides])
            model = renderer.load_hair(scene)
            plan = plan_for(scene, model)
            bake_ms = None
            if plan.bake_lobes:
                def run_bake(scene: Any = scene, plan: Any = plan) -> None:
                    r = scene.render
                    luts = bake.bake_luts(plan.params, m_size=r.lut_size, n_size=r.lut_size,
                                          format=r.lut_format, supersample=r.supersample,
                                          lobes=plan.bake_lobes, cache=False)
                    bake.wait_until_baked(luts)

                run_bake()  # warm-up: pipeline creation and compile
                bake_ms = median_ms(run_bake, repeats)

            def frame(model: Any = model, scene: Any = scene, plan: Any = plan) -> None:
                renderer.render_hair(model, scene, hdr=False, plan=plan)

            for _ in range(2):
                frame()
            row: dict[str, Any] = {
                "scene": name, "variant": v.name, "note": v.note, "lobes": list(plan.lobes),
                "culled": [c.effect for c in plan.culled], "passes": list(plan.passes),
                "frame_ms": median_ms(frame, repeats), "bake_ms": bake_ms}
            if base is None:
                base = row
            row["frame_ratio"] = row["frame_ms"] / base["frame_ms"]
            row["bake_ratio"] = (None if bake_ms is None or base["bake_ms"] is None else
                                 bake_ms / base["bake_ms"])
            rows.append(row)
    return rows


def _num(x: float | None, fmt: str) -> str:
    return "—" if x is None else format(x, fmt)


def format_table(rows: list[dict[str, Any]], title: str = "") -> str:
    """A Markdown table of :func:`bench_effects` rows."""
    lines = [f"Frame and bake time per effect plan, median, wall clock to blocking readback"
             f"{title}", "",
             "| scene | variant | lobes | passes | frame ms | × full | bake ms | × full |",
             "|---|---|---|---|---:|---:|---:|---:|"]
    for r in rows:
        lobes = "+".join(r["lobes"]) or "—"
        if r["culled"]:
            lobes += f" (culled {', '.join(c.removeprefix('lobe ') for c in r['culled'])})"
        passes = ", ".join(p for p in r["passes"] if p not in ("hair", "tonemap")) or "—"
        lines.append(f"| {r['scene']} | {r['variant']} | {lobes} | {passes} | "
                     f"{r['frame_ms']:.1f} | {r['frame_ratio']:.2f} | "
                     f"{_num(r['bake_ms'], '.1f')} | {_num(r['bake_ratio'], '.2f')} |")
    return "\n".join(lines)


def run_bench_effects(argv: list[str]) -> int:
    """``marschner-wgpu bench effects [--quick] [--scenes a,b] [--variants x,y] [--set ..]``."""
    p = argparse.ArgumentParser(prog="marschner-wgpu bench effects",
                                description="frame and bake time of each effect plan against "
                                            "the full plan, on the bundled scenes")
    p.add_argument("--quick", action="store_true",
                   help=f"scenes {', '.join(QUICK['scenes'])} with "
                        f"{' '.join(QUICK['overrides'])}")
    p.add_argument("--scenes", default=None,
                   help="comma-separated bundled scene names (default: all)")
    p.add_argument("--variants", default=None,
                   help="comma-separated variant names ('full' is always run first)")
    p.add_argument("--set", metavar="SECTION.KEY=VALUE", action="append", default=[],
                   dest="set_items", help="override one key of every scene (repeatable)")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--json", action="store_true", help="print the rows as JSON")
    a = p.parse_args(argv)
    for item in a.set_items:
        if "=" not in item:
            p.error(f"--set expects section.key=value, got {item!r}")
    overrides = list(a.set_items)  # load_scene parses them (TOML value, else a string)
    scenes = a.scenes.split(",") if a.scenes else None
    if a.quick:
        scenes = scenes or list(QUICK["scenes"])
        overrides = [*QUICK["overrides"], *overrides]
    variants = None
    if a.variants:
        wanted = a.variants.split(",")
        known = {v.name: v for v in VARIANTS}
        bad = [w for w in wanted if w not in known]
        if bad:
            p.error(f"unknown variant(s) {bad}: expected names from {list(known)}")
        variants = [VARIANTS[0], *(known[w] for w in wanted if w != "full")]
    known_scenes = bundled_scenes()
    bad_scenes = [s for s in scenes or () if s not in known_scenes]
    if bad_scenes:
        p.error(f"unknown scene(s) {bad_scenes}: expected names from {known_scenes}")
    rows = bench_effects(scenes, variants, overrides, a.repeats)
    extra = f"; overrides {' '.join(overrides)}" if overrides else ""
    return emit(rows, a.json, format_table, extra)
