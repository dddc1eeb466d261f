"""Ours against Mitsuba's path tracer, melanin × channel (``marschner-wgpu bench pathtrace``).

Issue 16 asks that, on the default scene at melanin 0.3 / 1.3 / 8 (head off, black background,
ambient off), the mean hair radiance per channel of ours lie within ±20 % of Mitsuba's full
path tracing and its chromaticity (r/g, b/g) within 10 %. This module measures that.

Method
------
For each eumelanin concentration, σ_a = ``MarschnerParams.from_melanin(c).sigma_a`` is set as
``material.sigma_a`` (the same σ_a reaches Mitsuba through :mod:`marschner_wgpu.pathtrace
.material`), on top of the scene, ``--set`` overrides and :data:`FORCED` (head off, black
background, no ambient or diffuse filler). Then

- Mitsuba renders the :data:`REFERENCES` (``full``: 32 bounces; ``single_shadowed``: 2 bounces;
  ``single``: 2 bounces without shadow rays), each cached on disk (:func:`reference_key`);
- ours renders each of :data:`ROWS` (data, like ``bench effects``' variants), and each row is
  held against its reference (single ↔ single, single_shadowed ↔ single_shadowed, dual* ↔
  full).

Metric: the **image mean** of linear radiance per channel, Σ over all pixels / pixel count.
With a black background it includes each renderer's coverage, so it is the fair measure once
our strands have physical width; today they are one pixel wide and it overstates ours by the
coverage ratio. For reference the **hair mean** is printed too: ours over the pixels it lights,
Mitsuba's per covered area (``pathtrace.compare.coverage_mean``). **Where the light goes** (issue 23): the subject's bounding box (pixels lit in either image)
cut into 4×4 tiles (:func:`tile_ratios`, the metric of :mod:`marschner_wgpu.pathtrace.tiles`);
each tile holding ≥ 2 % of Mitsuba's light (Rec. 709 luminance) gets the ratio of luminance
ours / Mitsuba, and a row's tiles are *inside* when every such ratio is in [0.75, 1.33]
(:data:`TILE_BAND`). Mitsuba gets our per-point radii, tip taper included
(``strand_radii``; a constant radius would leave its tips untapered). ``--head`` is the
head-on case: the scene's head kept (ambient still off), in Mitsuba the same mesh as a
diffuse ``obj`` of the same albedo. Chromaticity is r/g and b/g
of the image mean (black background: the same as of the hair), its error the relative
difference of ours from Mitsuba's. A row is *inside* when every channel's image-mean ratio is
within ±:data:`RADIANCE_BAND` and both chromaticities within :data:`CHROMA_BAND`.

Rows whose scene keys this tree does not know yet (``effects.multiple_scattering`` before dual
scattering lands) are printed as ``n/a: <the SceneError's first line>``, never dropped. A row's
``defaults`` are overrides that say what the renderer already does without the key (``none``
multiple scattering): they are dropped when the scene has no such key, applied when it has.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import math
import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from marschner_wgpu.bench.common import frame_renderer
from marschner_wgpu.pathtrace import tiles as _tiles

__all__ = ["CHROMA_BAND", "FORCED", "MELANINS", "RADIANCE_BAND", "REFERENCES", "ROWS",
           "REFERENCE_NOTES_FULL_OVER_SINGLE", "Reference", "Row", "TILES", "TILE_BAND",
           "TILE_MIN_SHARE", "bench_pathtrace", "forced", "format_tiles", "tile_ratios",
           "chromaticity", "compare_metrics", "default_cache_dir", "format_table",
           "image_metrics", "melanin_override", "reference_inputs", "reference_key",
           "resolve_row", "run_bench_pathtrace", "scene_source"]

#: ``--melanin`` default: blond, brown, black (eumelanin concentration [C16]).
MELANINS = (0.3, 1.3, 8.0)
#: Issue 16's bands: per-channel image-mean ratio within ±20 %, chromaticity within 10 %.
RADIANCE_BAND = 0.20
CHROMA_BAND = 0.10

#: Applied to every render, ours and Mitsuba's, after the scene and ``--set``.
FORCED = ("head.enabled=false", "render.background=[0.0, 0.0, 0.0]", "effects.ambient=false",
          "effects.diffuse=false")

#: Mitsuba's full / single_shadowed on the default head (/work/shared/REFERENCE-NOTES.md,
#: MODEL-SPEC §13), per melanin: (r, g, b).
REFERENCE_NOTES_FULL_OVER_SINGLE = {0.3: (2.37, 1.96, 1.50), 1.3: (1.35, 1.17, 1.06),
                                    8.0: (1.04, 1.04, 1.04)}


@dataclasses.dataclass(frozen=True)
class Reference:
    """One Mitsuba render per melanin: ``reference_render(..., bounces, shadows)``."""

    name: str
    bounces: int
    shadows: bool
    note: str = ""


#: The Mitsuba renders, by name.
REFERENCES: dict[str, Reference] = {r.name: r for r in (
    Reference("full", 32, True, "path, max_depth 32: multiple scattering"),
    Reference("single_shadowed", 2, True, "path, max_depth 2: direct light, shadow rays"),
    Reference("single", 2, False, "mw_single_unshadowed: direct light, no shadow rays"),
)}


@dataclasses.dataclass(frozen=True)
class Row:
    """One of our renders per melanin, held against the Mitsuba render ``reference``.

    ``overrides`` are applied on top of the melanin's scene; an unknown key makes the row
    "n/a". ``defaults`` are applied when the scene knows their key and dropped when it does
    not (they state what the renderer does without the key)."""

    name: str
    reference: str
    overrides: tuple[str, ...] = ()
    defaults: tuple[str, ...] = ()
    note: str = ""


_NO_MS = ("effects.multiple_scattering='none'",)

#: Our rows, in order (append to add one; ``reference`` must name one of :data:`REFERENCES`).
ROWS: list[Row] = [
    Row("single", "single", ("effects.shadows='none'",), _NO_MS, "single scattering"),
    Row("single_shadowed", "single_shadowed", ("effects.shadows='deep'",), _NO_MS,
        "single scattering, deep opacity shadows"),
    Row("dual", "full", ("effects.multiple_scattering='dual'", "effects.shadows='none'"), (),
        "dual scattering, no shadows"),
    Row("dual_shadowed", "full", ("effects.multiple_scattering='dual'",
                                  "effects.shadows='deep'"), (),
        "dual scattering, deep opacity shadows"),
]


# --- the metric ------------------------------------------------------------------------


def chromaticity(m: Sequence[float]) -> tuple[float, float]:
    """(r/g, b/g) of a mean; NaN where g is 0."""
    return (m[0] / m[1], m[2] / m[1]) if m[1] else (math.nan, math.nan)


def image_metrics(hdr: np.ndarray) -> dict[str, Any]:
    """What one render measures, from its (H, W, 3 or 4) linear HDR over a black background.

    ``image_mean``: Σ rgb over all pixels / pixel count. ``hair_mean``: per covered area
    (``pathtrace.compare.coverage_mean``: an alpha below 1 somewhere is coverage, Mitsuba's
    film; else the plain mean over the pixels that are not black). ``chroma``: (r/g, b/g) of
    ``image_mean``. ``coverage``: Σ alpha / pixel count where there is coverage, else the
    fraction of non-black pixels.
    """
    from marschner_wgpu.pathtrace.compare import coverage_mean, hair_mask, load_render

    hdr = np.asarray(hdr)
    black = (0.0, 0.0, 0.0)
    image_mean = tuple(float(x) for x in
                       hdr[..., :3].astype(np.float64).reshape(-1, 3).mean(axis=0))
    loaded = load_render(hdr)
    mask = hair_mask(loaded, black)
    hair_mean = coverage_mean(loaded, mask, black)
    coverage = (float(loaded.alpha.mean()) if loaded.alpha is not None else float(mask.mean()))
    return {"image_mean": image_mean, "hair_mean": tuple(hair_mean),
            "chroma": chromaticity(image_mean), "coverage": coverage}


#: The tile grid, the share of the reference's light a tile must hold to be reported, and
#: issue 23's band on every such tile's ratio ours / Mitsuba: :mod:`~marschner_wgpu.pathtrace
#: .tiles`' (the one tile metric, issue 23/24), re-exported.
TILES = _tiles.TILES
TILE_MIN_SHARE = _tiles.MIN_SHARE
TILE_BAND = _tiles.BAND


def tile_ratios(ours: np.ndarray, ref: np.ndarray, tiles: int = TILES,
                min_share: float = TILE_MIN_SHARE) -> dict[str, Any]:
    """Where the light goes (:func:`marschner_wgpu.pathtrace.tiles.tile_grid`, black
    background) as the JSON-ready dict of a result row: ``ratio`` and ``share`` ((tiles,
    tiles) arrays, rows top to bottom), ``box``, ``min`` / ``max`` over the measured tiles
    (NaN when none is) and ``inside`` (:func:`~marschner_wgpu.pathtrace.tiles.tiles_inside`
    :data:`TILE_BAND`)."""
    g = _tiles.tile_grid(ours, ref, tiles, min_share, background=(0.0, 0.0, 0.0))
    return {"ratio": g.ratio, "share": g.share, "box": g.box, "min": g.min, "max": g.max,
            "inside": _tiles.tiles_inside(g.ratio, TILE_BAND)}


def _ratio(a: Sequence[float], b: Sequence[float]) -> tuple[float, ...]:
    return tuple(x / y if y else math.nan for x, y in zip(a, b, strict=True))


def compare_metrics(ours: dict[str, Any], ref: dict[str, Any],
                    radiance_band: float = RADIANCE_BAND,
                    chroma_band: float = CHROMA_BAND) -> dict[str, Any]:
    """``ratio`` (image means ours / Mitsuba per channel), ``hair_ratio``, ``chroma_error``
    (ours / Mitsuba − 1 of r/g and b/g) and whether they lie inside the bands
    (``radiance_inside``, ``chroma_inside``; NaN is outside)."""
    ratio = _ratio(ours["image_mean"], ref["image_mean"])
    chroma_error = tuple(r - 1.0 for r in _ratio(ours["chroma"], ref["chroma"]))
    return {"ratio": ratio, "hair_ratio": _ratio(ours["hair_mean"], ref["hair_mean"]),
            "chroma_error": chroma_error,
            "radiance_inside": all(abs(r - 1.0) <= radiance_band for r in ratio),
            "chroma_inside": all(abs(e) <= chroma_band for e in chroma_error)}


# --- the reference cache ---------------------------------------------------------------

#: ``render`` keys that reach the Mitsuba render (the rest are our renderer's).
_REFERENCE_RENDER_KEYS = ("width", "height", "background")
#: ``material`` keys that are look terms of ours (no counterpart in the reference).
_LOOK_KEYS = ("diffuse_color", "diffuse_strength", "ambient_color", "opacity")
#: The modules that turn a scene into Mitsuba's image: a change to them invalidates the cache.
_REFERENCE_CODE = ("material.py", "mitsuba_scene.py", "render.py", "worker.py")


def default_cache_dir() -> Path:
    """``$XDG_CACHE_HOME/marschner_wgpu/pathtrace`` (default ``~/.cache/…``)."""
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "marschner_wgpu" / "pathtrace"


def _reference_scene_dict(scene: Any) -> dict[str, Any]:
    d = scene.to_dict()
    d.pop("effects", None)
    d["render"] = {k: d["render"][k] for k in _REFERENCE_RENDER_KEYS}
    d["material"] = {k: v for k, v in d["material"].items() if k not in _LOOK_KEYS}
    return d


def _digest(*arrays: np.ndarray | None) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(b"-" if a is None else np.ascontiguousarray(a).tobytes())
        h.update(b"|")
    return h.hexdigest()


def _code_digest() -> str:
    import marschner_wgpu.pathtrace as pt

    folder = Path(pt.__file__).parent
    h = hashlib.sha256()
    for name in _REFERENCE_CODE:
        h.update((folder / name).read_bytes())
    return h.hexdigest()


def _mitsuba_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("mitsuba")
    except PackageNotFoundError:
        return "not installed"


def reference_inputs(scene: Any, model: Any, ref: Reference, spp: int,
                     radius: float | None, *, mitsuba_version: str | None = None,
                     code: str | None = None) -> dict[str, Any]:
    """Everything that determines one Mitsuba render, as JSON-able data: the scene (without
    ``effects``, our render settings and look terms), the hair (a hash of points, counts and
    per-point radii), spp, bounces, shadows, size, radius, Mitsuba's version and a hash of the
    code that writes and renders the Mitsuba scene."""
    from marschner_wgpu.pathtrace.mitsuba_scene import drawn_model, strand_radii

    radii = strand_radii(model, radius) if model.n_points else np.zeros(0)
    return {
        "scene": _reference_scene_dict(scene),
        "hair": _digest(model.points, model.counts, radii),
        "spp": int(spp), "bounces": int(ref.bounces), "shadows": bool(ref.shadows),
        "size": [int(scene.render.width), int(scene.render.height)],
        "radius": None if radius is None else float(radius),
        "mitsuba": _mitsuba_version() if mitsuba_version is None else mitsuba_version,
        "code": _code_digest() if code is None else code,
    }


def reference_key(inputs: dict[str, Any]) -> str:
    """The cache key of :func:`reference_inputs`: sha256 of its canonical JSON."""
    text = json.dumps(inputs, sort_keys=True, default=str, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _cached_reference(scene: Any, model: Any, ref: Reference, spp: int, radius: float | None,
                      cache_dir: Path | None) -> tuple[np.ndarray, float, bool]:
    """(hdr, seconds Mitsuba took, whether it came from the cache)."""
    from marschner_wgpu.files import atomic_write
    from marschner_wgpu.pathtrace import reference_render

    inputs = reference_inputs(scene, model, ref, spp, radius)
    key = reference_key(inputs)
    npy = json_path = None
    if cache_dir is not None:
        npy, json_path = cache_dir / f"{key}.npy", cache_dir / f"{key}.json"
        if npy.is_file() and json_path.is_file():
            meta = json.loads(json_path.read_text(encoding="utf-8"))
            return np.load(npy, allow_pickle=False), float(meta["seconds"]), True
    result = reference_render(scene, model=model, spp=spp, bounces=ref.bounces,
                              shadows=ref.shadows, radius=radius)
    seconds = float(result.timings["total"])
    if npy is not None and json_path is not None:
        npy.parent.mkdir(parents=True, exist_ok=True)
        with atomic_write(npy) as tmp, open(tmp, "wb") as fh:
            np.save(fh, result.hdr)
        with atomic_write(json_path) as tmp:
            Path(tmp).write_text(json.dumps({"seconds": seconds, "inputs": inputs},
                                            indent=1, default=str), encoding="utf-8")
    return result.hdr, seconds, False


# --- rows ------------------------------------------------------------------------------


def _key_known(scene_dict: dict[str, Any], override: str) -> bool:
    dotted = override.partition("=")[0].strip()
    section, _, key = dotted.partition(".")
    table = scene_dict.get(section)
    return isinstance(table, dict) and key in table


def resolve_row(scene: Any, row: Row) -> tuple[Any, str | None]:
    """(our scene for ``row``, None), or (None, "n/a: <the SceneError's first line>") when
    the scene does not accept its overrides. ``row.defaults`` whose key ``scene`` lacks are
    dropped first."""
    from marschner_wgpu.errors import SceneError
    from marschner_wgpu.scene import load_scene

    d = scene.to_dict()
    overrides = [*(o for o in row.defaults if _key_known(d, o)), *row.overrides]
    try:
        return load_scene(scene, overrides=overrides), None
    except SceneError as e:
        return None, f"n/a: {_first_line(e)}"


def _first_line(e: Exception) -> str:
    return (str(e).strip().splitlines() or [type(e).__name__])[0]


def melanin_override(melanin: float) -> str:
    """``material.sigma_a=[…]``: σ_a of ``MarschnerParams.from_melanin(melanin)``."""
    from marschner_wgpu.model.params import MarschnerParams

    sigma = MarschnerParams.from_melanin(melanin).sigma_a
    return f"material.sigma_a=[{', '.join(repr(float(s)) for s in sigma)}]"


def scene_source(source: Any) -> Any:
    """``bundled:NAME`` (no folder, no suffix) names ``bundled:scenes/NAME.toml``; anything
    else is passed to ``load_scene`` as it is."""
    if isinstance(source, str) and source.startswith("bundled:") and "/" not in source \
            and not source.endswith(".toml"):
        return f"{source}.toml".replace("bundled:", "bundled:scenes/", 1)
    return source


def forced(head: bool) -> tuple[str, ...]:
    """:data:`FORCED`, without ``head.enabled=false`` for the head-on case (``head``: the
    scene's own head, the same mesh and albedo in Mitsuba as a diffuse obj)."""
    return tuple(f for f in FORCED if not (head and f.startswith("head.")))


def bench_pathtrace(source: Any = None, *, melanins: Sequence[float] = MELANINS,
                    size: int = 256, spp: int = 64, strands: int | None = None,
                    overrides: Sequence[str] = (), rows: Sequence[Row] | None = None,
                    cache_dir: Path | None = None, renderer: Any = None,
                    head: bool = False, own_ratios: bool = True,
                    model: Any = None) -> dict[str, Any]:
    """Measure ``rows`` (default :data:`ROWS`) against Mitsuba at each melanin.

    ``source``: a scene path, ``bundled:`` name, dict or Scene (default the bundled default
    scene). ``cache_dir``: where reference images are kept (None: no cache). Returns
    ``{"settings", "references", "rows"}``: one reference dict per (melanin, reference) with
    its metrics, seconds and whether it was cached; one row dict per (melanin, row) with
    ``status`` "ok" (ours' metrics, the comparison of :func:`compare_metrics`, ``tiles``
    (:func:`tile_ratios`: where the light goes), ``ms``), the
    "n/a: …" line of :func:`resolve_row`, or "error: <first line>" when our renderer refused
    the row's scene (a ``MarschnerError``: the other rows still run).

    ``head``: the head-on case (the scene's head kept, ambient still off). ``own_ratios``:
    also render Mitsuba's full and single_shadowed (for its own ratio lines) when no row
    needs them. ``model``: the hair to draw (default: the scene's, generated once).
    """
    from marschner_wgpu.errors import MarschnerError
    from marschner_wgpu.pathtrace import require_mitsuba
    from marschner_wgpu.pathtrace.mitsuba_scene import drawn_model, strand_radii
    from marschner_wgpu.scene import default_scene_path, load_scene

    require_mitsuba()  # before any work: one line naming the extra
    rows = list(ROWS if rows is None else rows)
    for r in rows:
        if r.reference not in REFERENCES:
            raise ValueError(f"row {r.name!r}: reference {r.reference!r} is not one of "
                             f"{sorted(REFERENCES)}")
    # full and single_shadowed always: Mitsuba's own full / single_shadowed ratio
    own = {"full", "single_shadowed"} if own_ratios else set()
    wanted = [n for n in REFERENCES if n in {r.reference for r in rows} | own]
    base = [f"render.width={int(size)}", f"render.height={int(size)}",
            *([f"hair.strands={int(strands)}"] if strands is not None else []),
            *overrides, *forced(head)]
    src = default_scene_path() if source is None else scene_source(source)
    if renderer is None:
        renderer = frame_renderer()
    refs: list[dict[str, Any]] = []
    out_rows: list[dict[str, Any]] = []
    hair_seen: Any = None if model is None else "given"
    for melanin in melanins:
        scene = load_scene(src, overrides=[*base, melanin_override(melanin)])
        hair_table = scene.to_dict()["hair"], scene.to_dict()["head"]
        if hair_seen != "given" and (model is None or hair_table != hair_seen):
            model, hair_seen = drawn_model(scene), hair_table  # the level of detail's
        radius = None  # Mitsuba gets our per-point radii, taper included (strand_radii)
        radius_used = float(strand_radii(model, radius).mean()) if model.n_points else 0.0
        ref_metrics: dict[str, dict[str, Any]] = {}
        ref_hdrs: dict[str, np.ndarray] = {}
        for name in wanted:
            hdr, seconds, cached = _cached_reference(scene, model, REFERENCES[name], spp,
                                                     radius, cache_dir)
            m = image_metrics(hdr)
            ref_metrics[name], ref_hdrs[name] = m, hdr
            refs.append({"melanin": melanin, "reference": name, **m, "seconds": seconds,
                         "cached": cached, "radius": radius_used,
                         "note": REFERENCES[name].note})
        for r in rows:
            ours_scene, why = resolve_row(scene, r)
            entry: dict[str, Any] = {"melanin": melanin, "row": r.name,
                                     "reference": r.reference, "note": r.note}
            if ours_scene is None:
                out_rows.append({**entry, "status": why})
                continue
            try:
                renderer.render_hair(model, ours_scene)  # warm: pipelines, LUT bake
                t0 = time.perf_counter()
                hdr = renderer.render_hair(model, ours_scene).hdr
                ms = (time.perf_counter() - t0) * 1e3
            except MarschnerError as e:  # e.g. a plan that refuses the combination
                out_rows.append({**entry, "status": f"error: {_first_line(e)}"})
                continue
            ours = image_metrics(hdr)
            tiles = tile_ratios(hdr, ref_hdrs[r.reference])
            out_rows.append({**entry, "status": "ok", "ours": ours,
                             "mitsuba": ref_metrics[r.reference],
                             **compare_metrics(ours, ref_metrics[r.reference]),
                             "tiles": tiles, "tiles_inside": tiles["inside"], "ms": ms})
    label = str(src) if isinstance(src, (str, os.PathLike)) else f"<{type(src).__name__}>"
    settings = {"scene": label, "melanins": list(melanins), "size": int(size),
                "spp": int(spp), "strands": strands, "overrides": list(overrides),
                "forced": list(forced(head)), "head": bool(head), "n_strands": int(model.n_strands) if model else 0,
                "radius": radius_used if melanins else None,
                "cache": None if cache_dir is None else str(cache_dir),
                "mitsuba": _mitsuba_version()}
    return {"settings": settings, "references": refs, "rows": out_rows}


# --- output ----------------------------------------------------------------------------


def _f(xs: Sequence[float], fmt: str = ".4g") -> str:
    return "/".join("nan" if not math.isfinite(x) else format(x, fmt) for x in xs)


def format_table(result: dict[str, Any]) -> str:
    """The plain-text table of :func:`bench_pathtrace`'s result."""
    s = result["settings"]
    radius = "" if s.get("radius") is None else f" (Mitsuba's mean radius {s['radius']:.3g})"
    lines = [f"ours vs Mitsuba, {s['scene']}, {s['size']}², {s['spp']} spp, "
             f"{s['n_strands']} strands{radius}, Mitsuba {s['mitsuba']}; "
             f"forced {' '.join(s['forced'])}"
             + (f"; --set {' '.join(s['overrides'])}" if s["overrides"] else ""),
             "image mean = Σ linear rgb / pixel count (black background: includes coverage); "
             "hair mean = per covered area (reference only)",
             f"inside: every channel's image-mean ratio within ±{RADIANCE_BAND:.0%} and r/g, "
             f"b/g within {CHROMA_BAND:.0%}", ""]
    head = (f"{'melanin':>7s}  {'row':16s}{'vs':16s}{'ours image mean r/g/b':>31s}"
            f"{'Mitsuba image mean r/g/b':>31s}{'ours/Mitsuba':>20s}{'r/g err':>9s}"
            f"{'b/g err':>9s}{'inside':>9s}{'hair-mean ratio':>20s}{'tiles min..max':>16s}")
    lines += [head, "-" * len(head)]
    for r in result["rows"]:
        lead = f"{r['melanin']:>7g}  {r['row']:16s}{r['reference']:16s}"
        if r["status"] != "ok":
            lines.append(f"{lead}{r['status']}")
            continue
        ce = r["chroma_error"]
        inside = ("yes" if r["radiance_inside"] and r["chroma_inside"] else
                  "chroma" if r["chroma_inside"] else "radiance" if r["radiance_inside"]
                  else "no")
        lines.append(f"{lead}{_f(r['ours']['image_mean']):>31s}"
                     f"{_f(r['mitsuba']['image_mean']):>31s}{_f(r['ratio'], '.3f'):>20s}"
                     f"{ce[0]:>+9.1%}{ce[1]:>+9.1%}{inside:>9s}"
                     f"{_f(r['hair_ratio'], '.3f'):>20s}"
                     f"{_tile_span(r):>16s}")
    lines += ["", "Mitsuba's own (image means; coverage, seconds, cached):"]
    by = {(x["melanin"], x["reference"]): x for x in result["references"]}
    for m in s["melanins"]:
        for name in REFERENCES:
            x = by.get((m, name))
            if x is not None:
                lines.append(f"{m:>7g}  {name:16s}{_f(x['image_mean']):>31s}  "
                             f"r/g {x['chroma'][0]:.3f} b/g {x['chroma'][1]:.3f}  "
                             f"coverage {x['coverage']:.4f}  "
                             f"{x['seconds']:.1f} s{' (cached)' if x['cached'] else ''}")
        full, ss, single = by.get((m, "full")), by.get((m, "single_shadowed")), \
            by.get((m, "single"))
        notes = REFERENCE_NOTES_FULL_OVER_SINGLE.get(float(m))
        if full and ss:
            fs = _ratio(full["image_mean"], ss["image_mean"])
            lines.append(f"{'':9s}full / single_shadowed {_f(fs, '.3f')}"
                         + (f"  (REFERENCE-NOTES: {_f(notes, '.2f')})" if notes else ""))
        if full and single:
            lines.append(f"{'':9s}full / single          "
                         f"{_f(_ratio(full['image_mean'], single['image_mean']), '.3f')}")
        if ss and single:
            lines.append(f"{'':9s}single_shadowed / single "
                         f"{_f(_ratio(ss['image_mean'], single['image_mean']), '.3f')}")
    ok = [f"{r['row']}@{r['melanin']:g}" for r in result["rows"]
          if r["status"] == "ok" and r["radiance_inside"] and r["chroma_inside"]]
    lines += ["", f"inside ±{RADIANCE_BAND:.0%} / {CHROMA_BAND:.0%}: "
              f"{', '.join(ok) if ok else 'none'}", "", format_tiles(result)]
    return "\n".join(lines)


def _tile_span(row: dict[str, Any]) -> str:
    t = row.get("tiles")
    if t is None or not math.isfinite(t["min"]):
        return "n/a"
    return f"{t['min']:.2f}..{t['max']:.2f}{'' if row.get('tiles_inside') else '*'}"


def format_tiles(result: dict[str, Any]) -> str:
    """Each row's 4×4 tile ratios (rows top to bottom; ``.`` a tile below
    :data:`TILE_MIN_SHARE` of the light)."""
    lines = [f"tile ratios ours / Mitsuba, luminance per tile of a {TILES}×{TILES} grid over the "
             f"subject's bounding box; tiles holding ≥ {TILE_MIN_SHARE:.0%} of Mitsuba's light "
             f"(band {TILE_BAND[0]}–{TILE_BAND[1]}, * outside):"]
    for r in result["rows"]:
        t = r.get("tiles")
        if r["status"] != "ok" or t is None:
            continue
        lines.append(f"  {r['row']} @ melanin {r['melanin']:g}:")
        for row in np.asarray(t["ratio"]):
            lines.append("    " + " ".join("   ." if not math.isfinite(x) else
                                          f"{x:4.2f}" for x in row))
    return "\n".join(lines)


def _float_list(text: str) -> tuple[float, ...]:
    try:
        out = tuple(float(s) for s in text.split(",") if s.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}"
                                         ) from None
    if not out or any(not (math.isfinite(x) and x >= 0) for x in out):
        raise argparse.ArgumentTypeError(f"expected non-negative melanin concentrations, "
                                         f"got {text!r}")
    return out


def _json_default(x: Any) -> Any:
    return x.tolist() if isinstance(x, np.ndarray) else str(x)


def run_bench_pathtrace(argv: list[str]) -> int:
    """``marschner-wgpu bench pathtrace [SCENE] [--melanin 0.3,1.3,8] [--size N] [--spp N]
    [--strands N] [--set ..] [--cache DIR | --no-cache] [--json FILE]``."""
    from marschner_wgpu.cli import positive_int

    p = argparse.ArgumentParser(prog="marschner-wgpu bench pathtrace",
                                description="ours (single, single shadowed, dual, dual "
                                            "shadowed) against Mitsuba's path tracer, per "
                                            "melanin and channel")
    p.add_argument("scene", nargs="?", default=None,
                   help="scene file or bundled:scenes/NAME.toml (default: the bundled "
                        "default scene)")
    p.add_argument("--melanin", type=_float_list, default=MELANINS,
                   help="comma-separated eumelanin concentrations (default 0.3,1.3,8)")
    p.add_argument("--size", type=positive_int, default=256, help="image size (default 256)")
    p.add_argument("--spp", type=positive_int, default=64,
                   help="Mitsuba samples per pixel (default 64)")
    p.add_argument("--strands", type=positive_int, default=None, help="override hair.strands")
    p.add_argument("--set", metavar="SECTION.KEY=VALUE", action="append", default=[],
                   dest="set_items", help="override one scene key (repeatable)")
    p.add_argument("--cache", type=Path, default=None, metavar="DIR",
                   help=f"reference image cache (default {default_cache_dir()})")
    p.add_argument("--no-cache", action="store_true", help="render every reference again "
                                                           "and keep nothing")
    p.add_argument("--head", action="store_true",
                   help="the head-on case: keep the scene's head (Mitsuba: the same mesh, "
                        "diffuse, the same albedo); ambient stays off")
    p.add_argument("--json", type=Path, default=None, metavar="FILE",
                   help="also write the result as JSON")
    a = p.parse_args(argv)
    for item in a.set_items:
        if "=" not in item:
            p.error(f"--set expects section.key=value, got {item!r}")
    if a.no_cache and a.cache is not None:
        p.error("--cache and --no-cache exclude each other")
    from marschner_wgpu.pathtrace import require_mitsuba

    require_mitsuba()
    cache = None if a.no_cache else (a.cache or default_cache_dir())
    t0 = time.perf_counter()
    result = bench_pathtrace(a.scene, melanins=a.melanin, size=a.size, spp=a.spp,
                             strands=a.strands, overrides=a.set_items, cache_dir=cache,
                             head=a.head)
    result["settings"]["seconds"] = time.perf_counter() - t0
    print(format_table(result))
    print(f"wall time {result['settings']['seconds']:.1f} s")
    if a.json is not None:
        from marschner_wgpu.files import atomic_write

        with atomic_write(a.json) as tmp:
            Path(tmp).write_text(json.dumps(result, indent=1, default=_json_default),
                                 encoding="utf-8")
        print(f"wrote {a.json}")
    return 0
