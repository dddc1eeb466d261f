"""What accuracy costs in time, against a converged path tracer
(``marschner-wgpu bench accuracy [--quick] -o DIR``; method: ``docs/accuracy.md``).

Per scene (:data:`~.accuracy_grid.SCENES`) Mitsuba renders a converged reference
(:mod:`.accuracy_reference`: two seeds, cached on disk, the FLIP between them its noise
floor). Two families of rows are held against it:

- ``ours``: every variant of :func:`~.accuracy_grid.variants` (one knob at a time around the
  defaults, plus combinations). Cost: ``frame_ms``, the median of warm frames timed in
  interleaved rounds (one frame of every variant per round, one process) to a blocking LDR
  readback; ``bake_ms``, the median of uncached bakes of the variant's LUTs (0 when it
  samples none).
- ``mitsuba``: full path tracing at :attr:`Mode.spp` samples, and single scattering
  (``max_depth`` 2). Cost: the seconds Mitsuba renders (``reference_render``'s
  ``timings["render"]``, the worker's own, without process start or scene load), in this run.

Error columns (:func:`image_errors`): ``flip_ldr``, mean LDR FLIP of the images tone-mapped
at the scene's exposure + :data:`EV_OFFSET`; ``flip_hdr`` (with ``--hdr-flip``: HDR-FLIP of
the linear images, slow on a CPU); ``ratio_r/g/b``, the image means (all pixels) ours /
reference; ``worst_tile``, :func:`marschner_wgpu.pathtrace.tiles.worst_tile_ratio` of the 4×4
tiles. Fronts are per scene and family over (cost_ms, flip_ldr), with the knee
(:mod:`.accuracy_front`); the equal-error speed-up is Mitsuba's time to reach our default's
``flip_ldr``, interpolated in log spp, over our default frame (and over the whole
``marschner-wgpu render`` command, timed as a subprocess).

Timings on lavapipe (a CPU adapter, 2 shared cores) vary from run to run: compare within one
run.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from marschner_wgpu.bench.accuracy_front import equal_error_seconds, knee, pareto_front
from marschner_wgpu.bench.accuracy_grid import (
    FORCED,
    FULL,
    MITSUBA_BOUNCES,
    QUICK,
    SCENES,
    Mode,
    SceneCase,
    Variant,
    variants,
)
from marschner_wgpu.bench.common import frame_renderer

__all__ = ["COLUMNS", "EV_OFFSET", "AccuracyRun", "bench_accuracy", "equal_error_seconds",
           "format_markdown", "image_errors", "knee", "mark_fronts", "new_row", "pareto_front",
           "plot_pareto", "readme_section", "run_bench_accuracy", "scene_for", "speedups",
           "write_csv"]

#: ``results.csv`` columns, in order.
COLUMNS = ("family", "scene", "name", "knob", "status", "cost_ms", "frame_ms", "bake_ms",
           "spp", "bounces", "flip_ldr", "flip_hdr", "ratio_r", "ratio_g", "ratio_b",
           "worst_tile", "front", "overrides")
#: EV added to the scene's exposure for the LDR FLIP (hair on black is dark at +0).
EV_OFFSET = 2.0


# --- the error of one image --------------------------------------------------------------


def _display(hdr: np.ndarray, exposure: float) -> np.ndarray:
    from marschner_wgpu.model.strand_image import srgb_encode

    lin = np.asarray(hdr, dtype=np.float64)[..., :3] * 2.0**exposure
    return np.ascontiguousarray(srgb_encode(lin), dtype=np.float32)


def image_errors(test: np.ndarray, ref: np.ndarray, exposure: float, *,
                 hdr_flip: bool = False) -> dict[str, float]:
    """``flip_ldr`` (mean LDR FLIP at ``exposure`` EV), ``flip_hdr`` (NaN unless
    ``hdr_flip``), ``ratio_r/g/b`` (image means test / ref) and ``worst_tile`` of two
    (H, W, 3 or 4) linear images."""
    from marschner_wgpu.extras import require
    from marschner_wgpu.pathtrace.tiles import tile_ratios, worst_tile_ratio

    flip = require("flip_evaluator", "marschner-wgpu bench accuracy (FLIP)")
    t = np.asarray(test, dtype=np.float64)[..., :3]
    r = np.asarray(ref, dtype=np.float64)[..., :3]
    _, ldr, _ = flip.evaluate(_display(r, exposure), _display(t, exposure), "LDR",
                              applyMagma=False)
    out = {"flip_ldr": float(ldr), "flip_hdr": math.nan}
    if hdr_flip:
        _, hdr, _ = flip.evaluate(np.ascontiguousarray(r, dtype=np.float32),
                                  np.ascontiguousarray(t, dtype=np.float32), "HDR",
                                  applyMagma=False)
        out["flip_hdr"] = float(hdr)
    mt, mr = t.reshape(-1, 3).mean(axis=0), r.reshape(-1, 3).mean(axis=0)
    for c, a, b in zip("rgb", mt, mr, strict=True):
        out[f"ratio_{c}"] = float(a / b) if b else math.nan
    out["worst_tile"] = worst_tile_ratio(tile_ratios(t, r))
    return out


# --- scenes --------------------------------------------------------------------------------


def _first_line(e: BaseException) -> str:
    return (str(e).strip().splitlines() or [type(e).__name__])[0]


def _scene_path(case: SceneCase) -> Path:
    from marschner_wgpu.scene import assets_dir

    return assets_dir() / "scenes" / f"{case.source}.toml"


def _base_overrides(case: SceneCase, mode: Mode) -> list[str]:
    return [*FORCED, *case.overrides, f"render.width={mode.size}", f"render.height={mode.size}",
            *([f"hair.strands={mode.strands}"] if mode.strands is not None else [])]


def scene_for(case: SceneCase, mode: Mode, variant: Variant | None = None
              ) -> tuple[Any, str | None]:
    """(the scene of ``case`` at ``mode``'s size, with ``variant``, None) or (None,
    "n/a: <why>") when the scene format refuses the variant's overrides."""
    from marschner_wgpu.errors import SceneError
    from marschner_wgpu.scene import load_scene

    scene = load_scene(_scene_path(case), overrides=_base_overrides(case, mode))
    if variant is None:
        return scene, None
    extra = list(variant.overrides)
    if variant.strands is not None:
        n = scene.hair.strands or 0
        extra.append(f"hair.strands={max(1, round(n * variant.strands))}")
    if variant.drawn is not None:
        n = min(scene.hair.strands or 0, scene.hair.lod_budget)
        extra.append(f"hair.lod_budget={max(1, round(n * variant.drawn))}")
    try:
        return load_scene(scene, overrides=extra), None
    except SceneError as e:
        why = _first_line(e)
        if ': override "' in why:  # "<file>: override "k=v": k: unknown key; expected ..."
            why = why.split(': override "', 1)[1].split('": ', 1)[-1]
        return None, f"n/a: {why.split('; expected')[0]}"


def full_count(scene: Any) -> Any:
    """``scene`` with every strand drawn (``hair.lod = "full"``) where its hair is a style
    (only styles have levels of detail); otherwise ``scene`` itself."""
    from marschner_wgpu.scene import load_scene

    if not scene.hair.styled or scene.hair.lod == "full":
        return scene
    return load_scene(scene, overrides=["hair.lod='full'"])


# --- the sweep -----------------------------------------------------------------------------


@dataclasses.dataclass
class AccuracyRun:
    """What :func:`bench_accuracy` measured: ``rows`` (one dict per CSV row), ``scenes``
    (per scene: reference, noise floor, equal-error speed-ups, command time), ``settings``,
    ``files`` written."""

    rows: list[dict[str, Any]]
    scenes: dict[str, dict[str, Any]]
    settings: dict[str, Any]
    files: dict[str, Path]


def new_row(family: str, case: SceneCase, name: str, **kw: Any) -> dict[str, Any]:
    """A row of ``family`` for scene ``case``: every column of :data:`COLUMNS` ("" unless
    given in ``kw``), status "ok"."""
    row: dict[str, Any] = {c: "" for c in COLUMNS}
    row.update(family=family, scene=case.name, name=name, status="ok", front="")
    row.update(kw)
    return row


class _Sweep:
    def __init__(self, mode: Mode, hdr_flip: bool, log: Callable[[str], None]) -> None:
        self.mode, self.hdr_flip, self.log = mode, hdr_flip, log
        self.renderer = frame_renderer()
        self._models: dict[str, Any] = {}
        self._bakes: dict[tuple, float] = {}

    def model(self, scene: Any) -> Any:
        import json

        d = scene.to_dict()
        key = json.dumps([d["hair"], str(scene.head.mesh)], sort_keys=True, default=str)
        if key not in self._models:
            self._models[key] = self.renderer.load_hair(scene)
        return self._models[key]

    def bake_ms(self, plan: Any) -> float:
        """Median ms of uncached bakes of ``plan``'s LUTs (0 when it samples none)."""
        from marschner_wgpu import bake

        passes = set(plan.passes)
        if not passes & {"bake_m", "bake_n", "bake_dual"}:
            return 0.0
        kw = dict(m_size=plan.lut_size, n_size=plan.lut_size, format=plan.lut_format,
                  supersample=plan.supersample, lobes=tuple(plan.bake_lobes),
                  n_axis=plan.n_axis, dual="bake_dual" in passes, mn="bake_m" in passes)
        key = (plan.params.content_hash, *sorted(kw.items()))
        if key not in self._bakes:
            def once() -> None:
                bake.wait_until_baked(bake.bake_luts(plan.params, cache=False, **kw))

            once()
            times = []
            for _ in range(max(2, self.mode.repeats - 1)):
                t0 = time.perf_counter()
                once()
                times.append((time.perf_counter() - t0) * 1e3)
            self._bakes[key] = statistics.median(times)
        return self._bakes[key]

    def ours(self, case: SceneCase, ref_hdr: np.ndarray, exposure: float
             ) -> list[dict[str, Any]]:
        from marschner_wgpu.errors import MarschnerError

        rows, jobs = [], []
        for v in variants(self.mode.name == "quick"):
            scene, why = scene_for(case, self.mode, v)
            base = dict(knob=v.knob, overrides=" ".join(v.overrides) + (
                f" hair.strands×{v.strands:g}" if v.strands is not None else "") + (
                f" drawn strands×{v.drawn:g}" if v.drawn is not None else ""))
            if scene is None:
                rows.append(new_row("ours", case, v.name, status=why, **base))
                self.log(f"  {case.name:8s} {v.name:28s} {why}")
                continue
            model = self.model(scene)
            t0 = time.perf_counter()
            try:
                res = self.renderer.render_hair(model, scene, hdr=True)  # warm-up + metric
            except MarschnerError as e:
                rows.append(new_row("ours", case, v.name, status=f"error: {_first_line(e)}",
                                 **base))
                self.log(f"  {case.name:8s} {v.name:28s} error: {_first_line(e)}")
                continue
            row = new_row("ours", case, v.name, bake_ms=self.bake_ms(res.plan), **base,
                       **image_errors(res.hdr, ref_hdr, exposure, hdr_flip=self.hdr_flip))
            rows.append(row)
            jobs.append((row, scene, model))
            self.log(f"  {case.name:8s} {v.name:28s} FLIP {row['flip_ldr']:.4f}  "
                     f"({time.perf_counter() - t0:.1f} s)")
        self._time_frames(jobs)
        return rows

    def _time_frames(self, jobs: list[tuple[dict[str, Any], Any, Any]]) -> None:
        """``frame_ms`` of every job: :attr:`Mode.repeats` rounds of one frame of each job in
        turn, then the median per job (a load change on the shared CPU falls on all)."""
        times: list[list[float]] = [[] for _ in jobs]
        for _ in range(self.mode.repeats):
            for t, (_, scene, model) in zip(times, jobs, strict=True):
                t0 = time.perf_counter()
                self.renderer.render_hair(model, scene, hdr=False)
                t.append((time.perf_counter() - t0) * 1e3)
        for t, (row, _, _) in zip(times, jobs, strict=True):
            row["frame_ms"] = statistics.median(t)
            row["cost_ms"] = row["frame_ms"]

    def mitsuba(self, case: SceneCase, scene: Any, model: Any, ref_hdr: np.ndarray,
                exposure: float) -> list[dict[str, Any]]:
        from marschner_wgpu.bench.accuracy_reference import SWEEP_SEED
        from marschner_wgpu.pathtrace import reference_render

        full, single = MITSUBA_BOUNCES
        rows = []
        for spp, bounces in [*((s, full) for s in self.mode.spp),
                             (self.mode.bounces_spp, single)]:
            r = reference_render(scene, model=model, spp=spp, bounces=bounces, seed=SWEEP_SEED)
            seconds = float(r.timings["render"])
            row = new_row("mitsuba", case, f"{spp} spp, {bounces} bounces",
                       knob="spp" if bounces == full else "bounces", spp=spp, bounces=bounces,
                       cost_ms=seconds * 1e3,
                       **image_errors(r.hdr, ref_hdr, exposure, hdr_flip=self.hdr_flip))
            rows.append(row)
            self.log(f"  {case.name:8s} mitsuba {row['name']:20s} {seconds:6.1f} s  "
                     f"FLIP {row['flip_ldr']:.4f}")
        return rows


def command_ms(case: SceneCase, mode: Mode) -> float:
    """Wall ms of ``marschner-wgpu render`` of the scene as a subprocess (process start-up,
    scene and hair, bake or disk-cache hit, one frame, PNG)."""
    with tempfile.TemporaryDirectory(prefix="mw-accuracy-") as tmp:
        cmd = [sys.executable, "-m", "marschner_wgpu", "render",
               str(_scene_path(case)), "-o", str(Path(tmp) / "out.png"), "-q"]
        for o in _base_overrides(case, mode):
            cmd += ["--set", o]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False,
                              env={**os.environ})
        ms = (time.perf_counter() - t0) * 1e3
    if proc.returncode != 0:
        tail = " | ".join(proc.stderr.strip().splitlines()[-2:])
        raise RuntimeError(f"marschner-wgpu render failed ({proc.returncode}): {tail}")
    return ms


def mark_fronts(rows: list[dict[str, Any]]) -> dict[tuple[str, str], dict[str, Any] | None]:
    """Set each ok row's ``front`` ("front", "knee" or "") per (scene, family) over
    (cost_ms, flip_ldr); return the knee row per (scene, family)."""
    knees: dict[tuple[str, str], dict[str, Any] | None] = {}
    groups = dict.fromkeys((r["scene"], r["family"]) for r in rows)
    for scene, family in groups:
        cand = [r for r in rows if r["scene"] == scene and r["family"] == family
                and r["status"] == "ok"]
        pts = [(float(r["cost_ms"]), float(r["flip_ldr"])) for r in cand]
        front = pareto_front(pts)
        for i in front:
            cand[i]["front"] = "front"
        k = knee(pts, front)
        if k is not None:
            cand[k]["front"] = "knee"
        knees[(scene, family)] = None if k is None else cand[k]
    return knees


def speedups(rows: Sequence[dict[str, Any]], scene: str,
             command: float | None = None) -> dict[str, Any]:
    """The equal-error speed-up of ``scene``: Mitsuba's seconds to reach our default's
    ``flip_ldr`` (:func:`equal_error_seconds` over its full-bounce rows), over our default
    ``frame_ms`` and over ``command`` ms."""
    ours = next((r for r in rows if r["scene"] == scene and r["family"] == "ours"
                 and r["name"] == "default" and r["status"] == "ok"), None)
    pts = [(r["spp"], r["flip_ldr"], r["cost_ms"] / 1e3) for r in rows
           if r["scene"] == scene and r["family"] == "mitsuba" and r["status"] == "ok"
           and r["bounces"] == MITSUBA_BOUNCES[0]]
    if ours is None:
        return {}
    seconds, rel, spp = equal_error_seconds(pts, ours["flip_ldr"])
    out = {"flip": ours["flip_ldr"], "frame_ms": ours["frame_ms"], "seconds": seconds,
           "relation": rel, "spp": spp, "frame": seconds * 1e3 / ours["frame_ms"]
           if ours["frame_ms"] else math.nan}
    if command:
        out["command_ms"] = command
        out["command"] = seconds * 1e3 / command
    return out


def bench_accuracy(out_dir: str | os.PathLike[str], *, quick: bool = False,
                   scenes: Sequence[str] | None = None, repeats: int | None = None,
                   hdr_flip: bool = False, command: bool = True,
                   log: Callable[[str], None] | None = None) -> AccuracyRun:
    """Run the sweep; write ``results.csv``, ``results.md``, ``readme-section.md`` and
    ``pareto.png`` (when matplotlib is installed) into ``out_dir``.

    ``scenes``: names from :data:`SCENES` (default: the mode's). ``repeats``: timed frames
    per median (default the mode's). ``command``: time ``marschner-wgpu render`` too.
    """
    from marschner_wgpu.bench.accuracy_reference import converged_reference
    from marschner_wgpu.errors import ArgumentError
    from marschner_wgpu.pathtrace import require_mitsuba

    require_mitsuba()
    mode = QUICK if quick else FULL
    if repeats is not None:
        if repeats < 1:
            raise ArgumentError(f"repeats must be ≥ 1, got {repeats}")
        mode = dataclasses.replace(mode, repeats=int(repeats))
    known = {c.name: c for c in SCENES}
    names = [c.name for c in SCENES if c.quick or not quick] if scenes is None else list(scenes)
    bad = [n for n in names if n not in known]
    if bad:
        raise ArgumentError(f"unknown scene(s) {bad}: expected names from {sorted(known)}")
    log = log or (lambda s: None)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    sweep = _Sweep(mode, hdr_flip, log)
    from marschner_wgpu import bake

    rows: list[dict[str, Any]] = []
    info: dict[str, dict[str, Any]] = {}
    cache_size = bake.CACHE_SIZE
    bake.CACHE_SIZE = max(cache_size, 64)  # every variant's LUTs stay cached while timed
    try:
        for name in names:
            case = known[name]
            scene, _ = scene_for(case, mode)
            drawn = sweep.model(scene)
            # The path tracer renders every strand (a real head's count): our level of detail
            # is one of the approximations the error measures.
            scene = full_count(scene)
            model = sweep.model(scene)
            exposure = scene.render.exposure + EV_OFFSET
            t0 = time.perf_counter()
            ref = converged_reference(scene, model, mode.reference_spp, log=log)
            h0, h1 = ref["halves"]
            floor = image_errors(h0, h1, exposure, hdr_flip=hdr_flip)
            log(f"  {name}: reference {ref['spp']} spp {'(cached)' if ref['cached'] else ''}"
                f" noise floor FLIP {floor['flip_ldr']:.4f} ({time.perf_counter() - t0:.0f} s)")
            scene_rows = sweep.ours(case, ref["hdr"], exposure)
            scene_rows += sweep.mitsuba(case, scene, model, ref["hdr"], exposure)
            rows += scene_rows
            cmd = None
            if command:
                try:
                    cmd = command_ms(case, mode)
                except RuntimeError as e:
                    log(f"  {name}: whole-command time not measured: {e}")
            info[name] = {"note": case.note, "reference_spp": ref["spp"],
                          "reference_seconds": ref["seconds"], "cached": ref["cached"],
                          "noise_floor": floor["flip_ldr"],
                          "noise_floor_hdr": floor["flip_hdr"],
                          "strands": int(model.n_strands),
                          "drawn_strands": int(drawn.n_strands), "exposure": exposure,
                          "command_ms": cmd}
            if name != names[-1]:  # the finished scenes, in case the run is stopped
                _write_results(out, rows, info, mode, hdr_flip, time.perf_counter() - t_start)
    finally:
        bake.CACHE_SIZE = cache_size
    return _write_results(out, rows, info, mode, hdr_flip, time.perf_counter() - t_start)


def _write_results(out: Path, rows: list[dict[str, Any]], info: dict[str, dict[str, Any]],
                   mode: Mode, hdr_flip: bool, seconds: float) -> AccuracyRun:
    """Mark the fronts, compute the speed-ups and write every output file for the scenes in
    ``info`` (also after each scene of a long run, so that a stopped run keeps its finished
    scenes)."""
    from marschner_wgpu import gpu
    from marschner_wgpu.bench.accuracy_reference import mitsuba_version

    mark_fronts(rows)
    for name in info:
        info[name]["speedup"] = speedups(rows, name, info[name]["command_ms"])
    adapter = gpu.adapter_info()
    settings = {"mode": mode, "adapter": f"{adapter['name']} ({adapter['backend_type']})",
                "mitsuba": mitsuba_version(), "hdr_flip": hdr_flip, "ev": EV_OFFSET,
                "seconds": seconds}
    files = {"csv": out / "results.csv", "md": out / "results.md",
             "readme": out / "readme-section.md"}
    write_csv(files["csv"], rows)
    png = out / "pareto.png"
    if plot_pareto(rows, info, png):
        files["png"] = png
    files["md"].write_text(format_markdown(rows, info, settings), encoding="utf-8")
    files["readme"].write_text(readme_section(rows, info, settings), encoding="utf-8")
    return AccuracyRun(rows=rows, scenes=info, settings=settings, files=files)


# --- output --------------------------------------------------------------------------------


def _fmt(v: Any, spec: str = ".4g") -> str:
    if isinstance(v, float):
        return "" if not math.isfinite(v) else format(v, spec)
    return str(v)


def write_csv(path: Path, rows: Sequence[dict[str, Any]]) -> None:
    """``results.csv``: :data:`COLUMNS`, one line per row."""
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(COLUMNS), extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: _fmt(r.get(k, ""), ".6g") for k in COLUMNS})


def _speedup_line(scene: str, s: dict[str, Any]) -> str:
    if not s:
        return f"`{scene}`: no equal-error speed-up (our default row did not render)."
    rel = {"=": "", "<": "< ", ">": "> "}[s["relation"]]
    spp = {"=": f"≈ {s['spp']:.0f} spp", "<": f"fewer than {s['spp']:.0f} spp",
           ">": f"more than {s['spp']:.0f} spp"}[s["relation"]]
    line = (f"`{scene}`: **equal-error speed-up {rel}{s['frame']:.2g}×** — Mitsuba reaches "
            f"our default's FLIP {s['flip']:.4f} in {rel}{s['seconds']:.2f} s ({spp}); our "
            f"default frame takes {s['frame_ms'] / 1e3:.2f} s")
    if "command" in s:
        line += (f"; over our whole `marschner-wgpu render` command "
                 f"({s['command_ms'] / 1e3:.1f} s) {rel}{s['command']:.2g}×")
    return line + "."


def _front_rows(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """The front rows, ours first, each family by cost."""
    order = {"ours": 0, "mitsuba": 1}
    return sorted((r for r in rows if r["front"]),
                  key=lambda r: (order.get(r["family"], 2), float(r["cost_ms"])))


def _table(rows: Sequence[dict[str, Any]], hdr_flip: bool) -> list[str]:
    head = ("| family | row | cost ms | frame ms | bake ms | FLIP (LDR) |"
            + (" HDR-FLIP |" if hdr_flip else "")
            + " mean ratio r/g/b | worst tile | front |")
    out = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        if r["status"] != "ok":
            out.append(f"| {r['family']} | {r['name']} | {r['status']} |" + " |" * (
                head.count("|") - 4))
            continue
        ratio = "/".join(_fmt(r[f"ratio_{c}"], ".3f") for c in "rgb")
        mark = {"knee": "**knee**", "front": "front"}.get(r["front"], "")
        out.append(f"| {r['family']} | {r['name']} | {_fmt(r['cost_ms'], '.0f')} "
                   f"| {_fmt(r['frame_ms'], '.0f')} | {_fmt(r['bake_ms'], '.0f')} "
                   f"| {r['flip_ldr']:.4f} |"
                   + (f" {_fmt(r['flip_hdr'], '.4f')} |" if hdr_flip else "")
                   + f" {ratio} | {_fmt(r['worst_tile'], '.3f')} | {mark} |")
    return out


def _header(info: dict[str, dict[str, Any]], settings: dict[str, Any]) -> list[str]:
    m: Mode = settings["mode"]
    return [f"Mode `{m.name}`: {m.size}², strands "
            f"{'the scenes’ own' if m.strands is None else m.strands}; device "
            f"{settings['adapter']}; Mitsuba {settings['mitsuba']} (`scalar_rgb`); our frame "
            f"times are medians of {m.repeats} warm frames in interleaved rounds; FLIP is "
            f"LDR at the scene's exposure + {settings['ev']:g} EV; the sweep took "
            f"{settings['seconds'] / 60:.1f} min."]


def format_markdown(rows: Sequence[dict[str, Any]], info: dict[str, dict[str, Any]],
                    settings: dict[str, Any]) -> str:
    """``results.md``: per scene the reference, its noise floor, the equal-error speed-up,
    the fronts (knee marked) and every row."""
    lines = ["# What accuracy costs: ours and Mitsuba against a converged reference", "",
             *_header(info, settings), ""]
    for scene, s in info.items():
        sr = [r for r in rows if r["scene"] == scene]
        lines += [f"## `{scene}`: {s['note']}", "",
                  f"Reference: Mitsuba full path tracing (32 bounces), {s['reference_spp']} spp "
                  f"(two seeds of {s['reference_spp'] // 2}), {s['strands']} strands "
                  f"(every strand; our default draws {s.get('drawn_strands', s['strands'])}), "
                  f"{s['reference_seconds']:.0f} s{' (from the cache)' if s['cached'] else ''}; "
                  f"noise floor (FLIP between the two seeds) {s['noise_floor']:.4f}"
                  + (f" (HDR {s['noise_floor_hdr']:.4f})"
                     if math.isfinite(s["noise_floor_hdr"]) else "") + ".", "",
                  _speedup_line(scene, s["speedup"]), "", "### Fronts", "",
                  *_table(_front_rows(sr), settings["hdr_flip"]), "",
                  "### Every row", "", *_table(sr, settings["hdr_flip"]), ""]
    return "\n".join(lines)


def readme_section(rows: Sequence[dict[str, Any]], info: dict[str, dict[str, Any]],
                   settings: dict[str, Any]) -> str:
    """The README's "What accuracy costs" section: the speed-up lines, the fronts of the
    first scene, the plot."""
    lines = ["## What accuracy costs", "",
             "Measured by `marschner-wgpu bench accuracy -o DIR` (method: "
             "[docs/accuracy.md](docs/accuracy.md)): our knobs one at a time and Mitsuba's "
             "samples per pixel, each image held against a converged Mitsuba reference of "
             "the same scene.", "", *_header(info, settings), ""]
    lines += [f"- {_speedup_line(scene, s['speedup'])}" for scene, s in info.items()]
    first = next(iter(info), None)
    if first is not None:
        lines += ["", f"Fronts of `{first}` ({info[first]['note']}; reference noise floor "
                  f"{info[first]['noise_floor']:.4f}):", "",
                  *_table(_front_rows([r for r in rows if r["scene"] == first]),
                          settings["hdr_flip"]),
                  "", "![error against time, both families](docs/pareto.png)", ""]
    return "\n".join(lines)


def plot_pareto(rows: Sequence[dict[str, Any]], info: dict[str, dict[str, Any]],
                path: Path) -> bool:
    """FLIP against cost (log), both families, one panel per scene, fronts joined, knees
    starred, our default ringed, the reference's noise floor dashed; False when matplotlib is missing."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import matplotlib.ticker
    except ImportError:
        return False
    scenes = list(info) or list(dict.fromkeys(r["scene"] for r in rows))
    fig, axes = plt.subplots(1, len(scenes), figsize=(6.0 * len(scenes), 4.8), squeeze=False)
    styles = {"ours": ("o", "C0"), "mitsuba": ("s", "C3")}
    for ax, scene in zip(axes[0], scenes, strict=True):
        for family, (marker, color) in styles.items():
            fr = [r for r in rows if r["scene"] == scene and r["family"] == family
                  and r["status"] == "ok"]
            if not fr:
                continue
            ax.scatter([r["cost_ms"] for r in fr], [r["flip_ldr"] for r in fr],
                       marker=marker, color=color, alpha=0.35, s=22)
            front = sorted((r for r in fr if r["front"]), key=lambda r: r["cost_ms"])
            ax.plot([r["cost_ms"] for r in front], [r["flip_ldr"] for r in front], "-",
                    marker=marker, color=color, lw=1.2, label=f"{family} front")
            for r in front:
                ax.annotate(r["name"], (r["cost_ms"], r["flip_ldr"]), fontsize=7,
                            xytext=(4, 3), textcoords="offset points", color=color)
            for r in fr:
                if r["front"] == "knee":
                    ax.scatter([r["cost_ms"]], [r["flip_ldr"]], marker="*", s=160,
                               color=color, zorder=4)
                if family == "ours" and r["name"] == "default":
                    ax.scatter([r["cost_ms"]], [r["flip_ldr"]], marker="D", s=50,
                               facecolors="none", edgecolors="k", zorder=5,
                               label="our default")
        floor = info.get(scene, {}).get("noise_floor")
        if floor is not None and math.isfinite(floor):
            ax.axhline(floor, ls="--", color="0.5", lw=1, label="reference noise floor")
        ax.set_xscale("log")
        lo, hi = ax.get_xlim()
        subs = (1.0, 2.0, 5.0) if hi < 100 * lo else (1.0,)  # 1-2-5 ticks over ≤ 2 decades
        ax.xaxis.set_major_locator(matplotlib.ticker.LogLocator(base=10, subs=subs))
        ax.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda x, _: f"{x:g}"))
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel("cost, ms (ours: warm frame; Mitsuba: render time)")
        ax.set_ylabel("mean FLIP (LDR) vs converged reference")
        ax.set_title(f"{scene}")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def run_bench_accuracy(argv: list[str]) -> int:
    """``marschner-wgpu bench accuracy [--quick] [--scenes a,b] [--repeats N] [--hdr-flip]
    [--no-command] -o DIR``."""
    p = argparse.ArgumentParser(
        prog="marschner-wgpu bench accuracy",
        description="error against a converged Mitsuba reference, against time, for every "
                    "knob of ours and for Mitsuba's samples per pixel (docs/accuracy.md)")
    p.add_argument("-o", "--output", required=True, type=Path, help="output folder")
    p.add_argument("--quick", action="store_true",
                   help=f"{QUICK.size}², {QUICK.strands} strands, the 'hair' scene, a "
                        f"{QUICK.reference_spp}-spp reference, fewer rows")
    p.add_argument("--scenes", default=None,
                   help=f"comma-separated scene names from {[c.name for c in SCENES]}")
    p.add_argument("--repeats", type=int, default=None, help="timed frames per median")
    p.add_argument("--hdr-flip", action="store_true",
                   help="also HDR-FLIP (several seconds per image on a CPU)")
    p.add_argument("--no-command", action="store_true",
                   help="do not time the whole `marschner-wgpu render` command")
    a = p.parse_args(argv)
    from marschner_wgpu.extras import require
    from marschner_wgpu.pathtrace import require_mitsuba

    require("flip_evaluator", "marschner-wgpu bench accuracy")  # before any work
    require_mitsuba()
    scenes = None if a.scenes is None else [s.strip() for s in a.scenes.split(",") if s.strip()]
    run = bench_accuracy(a.output, quick=a.quick, scenes=scenes, repeats=a.repeats,
                         hdr_flip=a.hdr_flip, command=not a.no_command,
                         log=lambda s: print(s, file=sys.stderr, flush=True))
    print(f"{len(run.rows)} rows → {', '.join(str(f) for f in run.files.values())}")
    for scene, s in run.scenes.items():
        print(_speedup_line(scene, s["speedup"]))
    return 0
