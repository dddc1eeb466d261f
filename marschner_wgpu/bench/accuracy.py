"""The accuracy benchmark (``marschner-wgpu bench accuracy [--quick] -o DIR``): what each LUT
and shading knob costs and what it buys, as image error against frame time.

For a few fixed scenes the sweep renders one row per configuration of the knobs below and
writes ``results.csv``, ``results.md`` and ``pareto.png`` into DIR.

Knobs: LUT size, ``lut_format`` (rgba16float, rgba32float), ``lut_filter`` (linear, nearest),
TRT mode (``material.trt``: caustic, plain), ``n_axis`` (cos_phi, phi), bake ``supersample``
(1, 2, 4), ``shading`` (lut, analytic) and ``shading_rate`` (fragment, vertex). The grid is
not the cartesian product (2 × 2 × 2 × 2 × 3 × 5 × 4 ≈ 1000 renders, mostly redundant): each
knob is varied alone around the scene defaults (:data:`BASE`), plus a few combined corners
(:func:`full_grid`); ``docs/accuracy.md`` gives the reasons.

Scenes
------
``default``  the bundled default scene (``assets/scenes/default.toml``) at 256² (4× MSAA).
``backlit``  ``assets/scenes/backlit.toml`` at 256²: TT and TRT dominate, the lobes whose
             N LUT has the sharp features (the TT cut-off, the TRT caustic).
``strand``   a sheet of straight horizontal strands, one per pixel row, on the camera of
             ``physics_strand.toml`` (no head, 1× MSAA, diffuse and ambient on), so that
             every covered pixel's world point and tangent are known exactly and a float64
             CPU shading of the same fragments
             (:func:`marschner_wgpu.model.strand_image.cpu_strand_image`) is the reference.

Columns (``results.csv``)
-------------------------
``scene, lut_size, format, filter, trt, n_axis, supersample, shading, shading_rate``
    The configuration (LUT columns are empty for ``shading = analytic``).
``bake_ms``
    Median wall clock of ``bake_luts(..., cache=False)`` to the end of a blocking one-texel
    readback (``bake.wait_until_baked``, as ``bench bake``), after a warm-up bake of the same
    configuration. 0 for analytic rows (nothing is baked).
``frame_ms``
    Median wall clock of ``Renderer.render_hair(model, scene, hdr=False)`` with the LUTs
    already baked (a bake-cache hit), after warm-up frames, in the same process, as
    ``bench render``; the configurations of one scene are timed interleaved (round robin,
    one frame each per round), so CPU load from other processes falls on all of them alike.
``lut_max_rel_err``, ``lut_rms_rel_err``
    The GPU LUT (``Luts.to_numpy()``, i.e. the stored rgba16float/rgba32float texels) against
    the float64 reference LUT ``lut.bake_numpy(params, N, N, supersample=k)`` of the same size
    N and supersampling k, at the same texel centres. Per channel c (M_R, M_TT, M_TRT,
    cos θ_d, N_R, N_TT r/g/b, N_TRT r/g/b; channels of lobes the plan does not bake are left
    out) over the texels T_c = {t : |ref_c(t)| > 1e-3 · max_t |ref_c(t)|}:
    e_c(t) = |gpu_c(t) − ref_c(t)| / |ref_c(t)|. Then ``lut_max_rel_err = max_c max_{T_c}
    e_c`` and ``lut_rms_rel_err = max_c sqrt(mean_{T_c} e_c²)``; ``lut_worst_channel`` names
    the channel of the max. This is the error of the bake and the storage format only: it
    does not see resolution.
``lut_interp_max_rel_err``, ``lut_interp_rms_rel_err``
    The same summary, but of the LUT *as the shader reads it*: the stored texels
    reconstructed with the row's filter (:func:`marschner_wgpu.lut.sampling.sample`, the host
    emulation of a clamp-to-edge sampler: nearest, or bilinear at full precision as lavapipe
    filters) at the texel centres of a fixed probe
    grid of P × P points (P = the largest LUT size of the grid), against the float64 point
    values ``lut.bake_numpy(params, P, P)`` there. This one includes resolution, filtering
    and supersampling blur; at N = P and k = 1 it equals the first.
``image_flip``, ``image_psnr``
    Mean FLIP (``flip_evaluator.evaluate(ref, test, "LDR")`` on float sRGB images in [0, 1])
    and PSNR (dB, RGB, MSE floored at 1e-10 so an identical image reads 100 dB) of the 8-bit
    output against the row's ``reference``: the analytic path's image of the same scene and
    TRT mode; for the ``strand`` scene the float64 CPU shading. ``is_reference`` marks the
    row that *is* its scene's reference image.
``pt_ratio``, ``pt_flip``
    Against a path-traced reference (Mitsuba 3, extra ``[reference]``): one single-scattering
    render per scene (``reference_render(..., bounces=2)``, same size, :data:`PT_SPP` spp),
    compared with one more frame of each row rendered with :data:`PT_OVERRIDES` (no diffuse
    or ambient filler, black background, no head) in both. ``pt_ratio``: luminance of our
    mean over hair pixels / Mitsuba's per covered area
    (``pathtrace.compare.compare_renders(...).luminance_ratio``); ``pt_flip``: mean FLIP over
    hair pixels of the tone-mapped images (``flip_hair``). "—" when Mitsuba is missing or
    with ``--no-pathtrace``.

On a device without the ``float32-filterable`` feature, rgba32float rows with linear
filtering cannot render (the renderer raises ``DeviceError``): they are left out, and
``results.md`` says so.

Timings on lavapipe (a CPU adapter, 2 cores) vary ±40 % run to run: compare within one run.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from marschner_wgpu.bench.common import median_ms
from marschner_wgpu.extras import install_hint, require
from marschner_wgpu.hair.model import DEFAULT_RADIUS
from marschner_wgpu.lut import sampling
from marschner_wgpu.model.strand_image import STRAND_E, STRAND_L, cpu_strand_image, strand_sheet

__all__ = [
    "QUICK_STRANDS",
    "BASE",
    "COLUMNS",
    "NOT_MEASURED",
    "PT_OVERRIDES",
    "REFERENCE_LUT",
    "AccuracyRun",
    "Config",
    "bench_accuracy",
    "full_grid",
    "lut_errors",
    "pareto_front",
    "quick_grid",
    "run_bench_accuracy",
]

#: Required CSV columns, in order; more follow them.
COLUMNS = ("scene", "lut_size", "format", "filter", "trt", "n_axis", "supersample", "shading",
           "shading_rate", "bake_ms", "frame_ms", "lut_max_rel_err", "lut_rms_rel_err",
           "image_flip", "image_psnr")
EXTRA_COLUMNS = ("lut_worst_channel", "lut_interp_max_rel_err", "lut_interp_rms_rel_err",
                 "reference", "is_reference", "pareto", "repeats", "label", "pt_ratio",
                 "pt_flip")

#: What the path-traced columns hold when they are not measured.
NOT_MEASURED = "—"
#: Scene overrides of both sides of the path-traced comparison: single scattering of the hair
#: alone (our filler terms off, which Mitsuba does not have; the head left out, so that the
#: hair pixels are hair).
PT_OVERRIDES = ("effects.diffuse=false", "effects.ambient=false",
                "render.background=[0.0, 0.0, 0.0]", "head.enabled=false")
#: Strands of the default and back-lit scenes under ``--quick`` (64² images).
QUICK_STRANDS = 3000
#: Samples per pixel of the path-traced reference: (--quick, full).
PT_SPP = (16, 64)

#: Texels below this fraction of their channel's maximum are left out of relative errors.
REL_ERR_FLOOR = 1e-3
#: PSNR's MSE floor: an identical image reads 10·log10(1/1e-10) = 100 dB.
PSNR_MSE_FLOOR = 1e-10


@dataclasses.dataclass(frozen=True)
class Config:
    """One configuration of the knobs (LUT fields are ignored when ``shading = analytic``)."""

    lut_size: int = 256
    format: str = "rgba16float"
    filter: str = "linear"
    trt: str = "caustic"
    n_axis: str = "cos_phi"
    supersample: int = 1
    shading: str = "lut"
    shading_rate: str = "fragment"

    @property
    def uses_lut(self) -> bool:
        return self.shading == "lut"

    def overrides(self) -> list[str]:
        """Scene overrides that select this configuration."""
        out = [f"render.shading={self.shading}", f"render.shading_rate={self.shading_rate}",
               f"material.trt={self.trt}"]
        if self.uses_lut:
            out += [f"render.lut_size={self.lut_size}", f"render.lut_format={self.format}",
                    f"render.lut_filter={self.filter}", f"render.n_axis={self.n_axis}",
                    f"render.supersample={self.supersample}"]
        return out

    def label(self) -> str:
        """Short text naming what differs from :data:`BASE` (``"base"`` when nothing)."""
        if not self.uses_lut:
            return "analytic" + ("" if self.shading_rate == "fragment" else " vertex") + (
                "" if self.trt == BASE.trt else f" trt={self.trt}")
        parts = []
        for f in dataclasses.fields(self):
            if f.name == "shading":
                continue
            v = getattr(self, f.name)
            if v != getattr(BASE, f.name):
                parts.append({"lut_size": f"{v}²", "supersample": f"ss{v}",
                              "format": "f32" if v == "rgba32float" else "f16"}.get(
                    f.name, f"{v}" if f.name in ("filter", "shading_rate") else
                    f"{f.name}={v}"))
        return " ".join(parts) if parts else "base"

    def row_fields(self) -> dict[str, Any]:
        d: dict[str, Any] = dataclasses.asdict(self)
        if not self.uses_lut:
            for k in ("lut_size", "format", "filter", "n_axis", "supersample"):
                d[k] = ""
        return d


#: The defaults of ``scene.RenderSettings`` and ``MarschnerParams`` (what every row varies).
BASE = Config()
#: The most accurate LUT configuration of the full grid.
REFERENCE_LUT = Config(lut_size=512, format="rgba32float", filter="linear", supersample=4)
#: The most accurate LUT configuration of ``--quick`` (a 512² supersample-4 float64 bake alone
#: takes ~20 s here).
QUICK_REFERENCE_LUT = Config(lut_size=128, format="rgba32float", filter="linear",
                             supersample=2)


def _r(c: Config, **kw: Any) -> Config:
    return dataclasses.replace(c, **kw)


def _one_at_a_time(base: Config, sizes: Sequence[int], supersamples: Sequence[int]
                   ) -> list[Config]:
    g = [base]
    g += [_r(base, lut_size=s) for s in sizes if s != base.lut_size]
    g.append(_r(base, format="rgba32float" if base.format == "rgba16float" else "rgba16float"))
    g.append(_r(base, filter="nearest" if base.filter == "linear" else "linear"))
    g.append(_r(base, trt="plain" if base.trt == "caustic" else "caustic"))
    g.append(_r(base, n_axis="phi"))
    g += [_r(base, supersample=k) for k in supersamples if k != base.supersample]
    g.append(_r(base, shading_rate="vertex"))
    g.append(Config(shading="analytic"))
    g.append(Config(shading="analytic", shading_rate="vertex"))
    return g


def _dedupe(configs: Sequence[Config]) -> list[Config]:
    seen: set[Config] = set()
    out = []
    for c in configs:
        if not c.uses_lut:  # LUT fields do not matter: normalise them
            c = Config(trt=c.trt, shading=c.shading, shading_rate=c.shading_rate)
        if c not in seen:
            seen.add(c)
            out.append(c)
    return out


def full_grid() -> dict[str, list[Config]]:
    """Scene → configurations of the full sweep (see ``docs/accuracy.md`` for the reasons)."""
    main = _one_at_a_time(BASE, (32, 64, 128, 256, 512), (2, 4))
    main += [
        REFERENCE_LUT,                                                    # the LUT reference
        Config(lut_size=64, filter="nearest"),                            # cheapest LUT corner
        Config(lut_size=128, supersample=2),                              # small, blurred
        Config(lut_size=128, format="rgba32float"),                       # small, precise
        Config(lut_size=64, n_axis="phi"),                                # φ axis series
        Config(lut_size=128, n_axis="phi"),
        Config(lut_size=512, n_axis="phi"),
        Config(lut_size=512, supersample=4),                              # large, f16
        Config(lut_size=128, shading_rate="vertex"),                      # cheapest shading
        _r(REFERENCE_LUT, trt="plain"),                                   # plain TRT reference
    ]
    strand = [BASE, Config(lut_size=32), Config(lut_size=64), Config(lut_size=128),
              Config(lut_size=512), Config(format="rgba32float"), Config(filter="nearest"),
              Config(supersample=4), Config(n_axis="phi"), Config(lut_size=128, n_axis="phi"),
              Config(shading_rate="vertex"),
              REFERENCE_LUT, Config(shading="analytic"),
              Config(shading="analytic", shading_rate="vertex")]
    return {"default": _dedupe(main), "backlit": _dedupe(main), "strand": _dedupe(strand)}


def quick_grid() -> dict[str, list[Config]]:
    """Scene → configurations of ``--quick`` (CI: small images, LUTs ≤ 128²)."""
    base = Config(lut_size=64)
    main = [base, _r(base, lut_size=32), _r(base, lut_size=128),
            _r(base, format="rgba32float"), _r(base, filter="nearest"),
            _r(base, supersample=2), _r(base, n_axis="phi"),
            _r(base, shading_rate="vertex"), QUICK_REFERENCE_LUT,
            Config(shading="analytic")]
    strand = [base, _r(base, lut_size=32), _r(base, lut_size=128),
              Config(shading="analytic")]
    return {"default": _dedupe(main), "strand": _dedupe(strand)}


# --------------------------------------------------------------------------------------------
# Scenes


@dataclasses.dataclass(frozen=True)
class _SceneSpec:
    name: str
    file: str
    overrides: tuple[str, ...]
    strand: bool = False


def _scene_specs(quick: bool) -> dict[str, _SceneSpec]:
    size = 64 if quick else 256
    strand = 48 if quick else 128
    wh = (f"render.width={size}", f"render.height={size}")
    if quick:  # CI: 64² images need no 30k-strand head (nor does Mitsuba's reference of it)
        wh = (*wh, f"hair.strands={QUICK_STRANDS}")
    return {
        "default": _SceneSpec("default", "default.toml", wh),
        "backlit": _SceneSpec("backlit", "backlit.toml", wh),
        "strand": _SceneSpec("strand", "physics_strand.toml", (
            f"render.width={strand}", f"render.height={strand}", "render.msaa=1",
            "effects.diffuse=true", "effects.ambient=true", "effects.auto_cull=false",
            f"lights[0].direction=[{STRAND_L[0]}, {STRAND_L[1]}, {STRAND_L[2]}]",
            f"lights[0].intensity={STRAND_E}"), strand=True),
    }


# --------------------------------------------------------------------------------------------
# Metrics


def _channels(arrays: dict[str, np.ndarray], lobes: Sequence[str]) -> dict[str, np.ndarray]:
    """Named (H, W) float64 channels of an npz-contract LUT set, lobes in ``lobes`` only."""
    out: dict[str, np.ndarray] = {}
    m = np.asarray(arrays["M"], dtype=np.float64)
    for i, lobe in enumerate(("R", "TT", "TRT")):
        if lobe in lobes:
            out[f"M_{lobe}"] = m[..., i]
    out["cos_theta_d"] = m[..., 3]
    if "R" in lobes:
        out["N_R"] = np.asarray(arrays["N_R"], dtype=np.float64)
    for lobe in ("TT", "TRT"):
        if lobe in lobes:
            a = np.asarray(arrays[f"N_{lobe}"], dtype=np.float64)
            for c in range(a.shape[-1]):
                out[f"N_{lobe}[{'rgb'[c] if a.shape[-1] == 3 else 0}]"] = a[..., c]
    return out


def _summarise(test: dict[str, np.ndarray], want: dict[str, np.ndarray]
               ) -> tuple[float, float, str]:
    worst_max, worst_rms, worst = 0.0, 0.0, ""
    for name, ref_c in want.items():
        a = np.abs(ref_c)
        top = float(a.max())
        if top <= 0.0:
            continue
        sel = a > REL_ERR_FLOOR * top
        e = np.abs(test[name][sel] - ref_c[sel]) / a[sel]
        mx, rms = float(e.max()), float(np.sqrt(np.mean(e * e)))
        if mx > worst_max or not worst:
            worst_max, worst = mx, name
        worst_rms = max(worst_rms, rms)
    return worst_max, worst_rms, worst


def lut_errors(gpu_arrays: dict[str, np.ndarray], ref_arrays: dict[str, np.ndarray],
               lobes: Sequence[str], probe_arrays: dict[str, np.ndarray] | None = None,
               filt: str = "linear", n_axis: str = "cos_phi") -> dict[str, Any]:
    """Relative LUT errors as defined in the module docstring.

    ``ref_arrays``: ``lut.bake_numpy`` at the GPU LUT's size and supersampling (texel
    errors); ``probe_arrays``: ``lut.bake_numpy`` at the probe size, supersample 1, on the
    cos φ axis (reconstruction errors, skipped when None). The probe points are the probe
    grid's texel centres, the axis fractions t_i = i/(P − 1) on both axes of both tables,
    read at u = ``lut.fraction_to_u(t_i, N)`` of the GPU table's size N; a GPU N table on
    the φ axis (``n_axis = "phi"``) is read where the shader reads it,
    u = ``lut.phi_to_u(acos(2t_i − 1), N)``.
    """
    g = _channels(gpu_arrays, lobes)
    mx, rms, worst = _summarise(g, _channels(ref_arrays, lobes))
    out: dict[str, Any] = {"lut_max_rel_err": mx, "lut_rms_rel_err": rms,
                           "lut_worst_channel": worst}
    if probe_arrays is not None:
        from marschner_wgpu import lut
        from marschner_wgpu.model import reference as ref

        p = _channels(probe_arrays, lobes)
        t = lut.texel_centers_fraction(next(iter(p.values())).shape[0])

        def read(v: np.ndarray, n_col: bool) -> np.ndarray:
            h, w = v.shape
            u = lut.fraction_to_u(t, w)
            if n_col and n_axis != "cos_phi":  # the probe's cos φ = 2t − 1, read at φ
                u = lut.phi_to_u(ref.safe_acos(2.0 * t - 1.0), w)
            # Probe centres on both axes: u along the columns, v down the rows.
            return sampling.sample(v, u[None, :], lut.fraction_to_u(t, h)[:, None], filt)

        recon = {k: read(v, k.startswith("N_")) for k, v in g.items()}
        imx, irms, _ = _summarise(recon, p)
        out["lut_interp_max_rel_err"] = imx
        out["lut_interp_rms_rel_err"] = irms
    return out


def image_metrics(ref_img: np.ndarray, test_img: np.ndarray) -> tuple[float, float]:
    """(mean FLIP, PSNR dB) of two float sRGB images in [0, 1], (H, W, 3)."""
    import flip_evaluator

    a = np.ascontiguousarray(ref_img[..., :3], dtype=np.float32)
    b = np.ascontiguousarray(test_img[..., :3], dtype=np.float32)
    _, mean_flip, _ = flip_evaluator.evaluate(a, b, "LDR", applyMagma=False)
    d = a.astype(np.float64) - b.astype(np.float64)
    mse = max(float(np.mean(d * d)), PSNR_MSE_FLOOR)
    return float(mean_flip), 10.0 * math.log10(1.0 / mse)


def _to_float(image: np.ndarray) -> np.ndarray:
    return np.asarray(image[..., :3], dtype=np.float64) / 255.0


# --------------------------------------------------------------------------------------------
# Pareto front


def pareto_front(points: Sequence[tuple[float, float]]) -> list[int]:
    """Indices of the points (cost, error) that no other point dominates (≤ in both, < in
    one), sorted by cost."""
    idx = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front: list[int] = []
    best = math.inf
    for i in idx:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def knee(points: Sequence[tuple[float, float]], front: Sequence[int]) -> int | None:
    """The knee of a front (indices sorted by cost): the front point farthest from the chord
    joining its two ends, with cost scaled to [0, 1] and error as log10 scaled to [0, 1]
    (errors span decades). With fewer than three points, the lowest-error one."""
    if not front:
        return None
    if len(front) < 3:
        return min(front, key=lambda i: points[i][1])
    c = np.array([points[i][0] for i in front], dtype=np.float64)
    e = np.log10(np.maximum([points[i][1] for i in front], 1e-12))
    cs = (c - c.min()) / max(c.max() - c.min(), 1e-12)
    es = (e - e.min()) / max(e.max() - e.min(), 1e-12)
    a = np.array([cs[0], es[0]])
    b = np.array([cs[-1], es[-1]])
    d = b - a
    nrm = max(float(np.hypot(*d)), 1e-12)
    dist = np.abs(d[0] * (es - a[1]) - d[1] * (cs - a[0])) / nrm
    return front[int(np.argmax(dist))]


# --------------------------------------------------------------------------------------------
# The sweep


@dataclasses.dataclass
class AccuracyRun:
    """What :func:`bench_accuracy` measured and wrote."""

    rows: list[dict[str, Any]]
    planned: dict[str, list[Config]]
    skipped: list[tuple[str, Config, str]]
    notes: list[str]
    files: dict[str, Path]
    knees: dict[str, dict[str, Any] | None]


class _Sweep:
    def __init__(self, quick: bool, repeats: int, log: Callable[[str], None],
                 pathtrace: bool = True) -> None:
        from marschner_wgpu import bake, gpu, lut
        from marschner_wgpu.render import Renderer

        self.quick = quick
        self.repeats = repeats
        self.log = log
        self.bake = bake
        self.lut = lut
        self.renderer = Renderer()
        self.specs = _scene_specs(quick)
        self.grid = quick_grid() if quick else full_grid()
        sizes = [c.lut_size for cs in self.grid.values() for c in cs if c.uses_lut]
        self.probe_size = max(sizes + [256])
        self._np_cache: dict[tuple, dict[str, np.ndarray]] = {}
        self._ref_cache: dict[tuple, tuple[np.ndarray, str]] = {}
        self._err_cache: dict[tuple, dict[str, Any]] = {}
        self.float32_filterable = "float32-filterable" in gpu.features()
        self.skipped: list[tuple[str, Config, str]] = []
        self.frame_jobs: list[tuple[Any, Any]] = []
        self.pathtrace = pathtrace
        #: Why the path-traced columns are empty (None: measured).
        self.pt_missing: str | None = None if pathtrace else "skipped (--no-pathtrace)"
        self._pt_cache: dict[str, Any] = {}
        self.pt_seconds = 0.0

    # -- scenes and renders ------------------------------------------------------------

    def scene(self, name: str, cfg: Config, extra: Sequence[str] = ()) -> tuple[Any, Any]:
        from marschner_wgpu.scene import assets_dir, load_scene

        spec = self.specs[name]
        sc = load_scene(assets_dir() / "scenes" / spec.file,
                        overrides=list(spec.overrides) + cfg.overrides() + list(extra))
        if spec.strand:
            model, _ = strand_sheet(sc)
        else:
            model = self.renderer.load_hair(sc)
        return sc, model

    def render(self, name: str, cfg: Config) -> Any:
        sc, model = self.scene(name, cfg)
        return self.renderer.render_hair(model, sc, hdr=True)

    def reference(self, name: str, trt: str) -> tuple[np.ndarray, str]:
        """(float sRGB reference image, its description) of scene ``name`` and TRT mode."""
        key = (name, trt)
        if key in self._ref_cache:
            return self._ref_cache[key]
        if self.specs[name].strand:
            res = self.render(name, Config(trt=trt))
            covered = res.hdr[..., :3].max(axis=2) > 0
            sc, _ = self.scene(name, Config(trt=trt))
            out = (cpu_strand_image(sc, covered), "float64 CPU shading")
        else:
            out = (_to_float(self.render(name, Config(shading="analytic", trt=trt)).image),
                   "analytic")
        self._ref_cache[key] = out
        return out

    def pt_reference(self, name: str) -> Any:
        """Scene ``name``'s Mitsuba reference (``ReferenceResult``), or None (then
        :attr:`pt_missing` says why)."""
        if self.pt_missing is not None:
            return None
        if name not in self._pt_cache:
            from marschner_wgpu.extras import MissingDependencyError
            from marschner_wgpu.pathtrace import reference_render, require_mitsuba

            try:
                require_mitsuba()
            except MissingDependencyError as e:
                self.pt_missing = str(e)
                return None
            t0 = time.perf_counter()
            sc, model = self.scene(name, Config(), PT_OVERRIDES)
            spp = PT_SPP[0] if self.quick else PT_SPP[1]
            # The strand sheet's strands are drawn as 1-px lines of radius STRAND_RADIUS
            # (15 px: neighbours overlap and shadow each other in a path tracer, which
            # traces the radius): the reference traces them as fibres of the physical
            # default radius, far apart; both sides' means are per covered area.
            radius = DEFAULT_RADIUS if self.specs[name].strand else None
            self._pt_cache[name] = reference_render(sc, model=model, spp=spp, bounces=2,
                                                    radius=radius)
            dt = time.perf_counter() - t0
            self.pt_seconds += dt
            self.log(f"    Mitsuba reference {name} ({spp} spp): {dt:.1f} s")
        return self._pt_cache[name]

    def pt_columns(self, name: str, cfg: Config) -> dict[str, Any]:
        """``pt_ratio`` and ``pt_flip`` of ``cfg`` (one more frame, with :data:`PT_OVERRIDES`)."""
        ref = self.pt_reference(name)
        if ref is None:
            return {"pt_ratio": NOT_MEASURED, "pt_flip": NOT_MEASURED}
        from marschner_wgpu.pathtrace.compare import compare_renders

        t0 = time.perf_counter()
        sc, model = self.scene(name, cfg, PT_OVERRIDES)
        ours = self.renderer.render_hair(model, sc, hdr=True).hdr
        c = compare_renders(np.asarray(ours, dtype=np.float32), ref.hdr,
                            exposure=sc.render.exposure)
        self.pt_seconds += time.perf_counter() - t0
        return {"pt_ratio": c.luminance_ratio, "pt_flip": c.flip_hair}

    def unavailable(self, cfg: Config) -> str | None:
        """Why this device cannot render ``cfg``, or None: linear filtering of an rgba32float
        LUT needs the ``float32-filterable`` feature (WGPU-NOTES)."""
        if (cfg.uses_lut and cfg.format == "rgba32float" and cfg.filter == "linear"
                and not self.float32_filterable):
            return ("rgba32float with linear filtering needs the device feature "
                    "float32-filterable, which this adapter lacks")
        return None

    # -- LUT side ----------------------------------------------------------------------

    def numpy_luts(self, params: Any, size: int, k: int, n_axis: str) -> dict[str, np.ndarray]:
        key = (params.content_hash, size, k, n_axis)
        if key not in self._np_cache:
            t0 = time.perf_counter()
            self._np_cache[key] = self.lut.bake_numpy(params, size, size, supersample=k,
                                                      n_axis=n_axis)
            self.log(f"    numpy bake {size}² ss{k} {n_axis}: "
                     f"{time.perf_counter() - t0:.1f} s")
        return self._np_cache[key]

    def lut_side(self, sc: Any, plan: Any, cfg: Config) -> dict[str, Any]:
        """bake_ms and the LUT errors of ``cfg`` (cached by parameters and LUT fields)."""
        params = sc.material.params
        lobes = tuple(plan.bake_lobes)
        key = (params.content_hash, cfg.lut_size, cfg.format, cfg.filter, cfg.n_axis,
               cfg.supersample, lobes)
        if key in self._err_cache:
            return self._err_cache[key]
        bake = self.bake

        def once() -> Any:
            luts = bake.bake_luts(params, cfg.lut_size, cfg.lut_size, cfg.format,
                                  cfg.supersample, lobes=lobes, cache=False,
                                  n_axis=cfg.n_axis)
            bake.wait_until_baked(luts)
            return luts

        once()  # warm-up: pipeline creation and lavapipe's first-use compile
        bake_ms = median_ms(once, self.repeats)
        gpu_arrays = bake.bake_luts(params, cfg.lut_size, cfg.lut_size, cfg.format,
                                    cfg.supersample, lobes=lobes,
                                    n_axis=cfg.n_axis).to_numpy()
        ref = self.numpy_luts(params, cfg.lut_size, cfg.supersample, cfg.n_axis)
        probe = self.numpy_luts(params, self.probe_size, 1, "cos_phi")
        errs = lut_errors(gpu_arrays, ref, lobes, probe, cfg.filter, cfg.n_axis)
        errs["bake_ms"] = bake_ms
        self._err_cache[key] = errs
        return errs

    # -- one row -----------------------------------------------------------------------

    def row(self, name: str, cfg: Config) -> dict[str, Any]:
        sc, model = self.scene(name, cfg)
        for _ in range(2):  # warm-up: bake (cache), pipelines, first-use compile
            res = self.renderer.render_hair(model, sc, hdr=True)
        plan = res.plan
        self.frame_jobs.append((sc, model))
        row: dict[str, Any] = {"scene": name, **cfg.row_fields(), "frame_ms": math.nan}
        if cfg.uses_lut:
            row.update(self.lut_side(sc, plan, cfg))
        else:
            row.update(bake_ms=0.0, lut_max_rel_err="", lut_rms_rel_err="",
                       lut_worst_channel="", lut_interp_max_rel_err="",
                       lut_interp_rms_rel_err="")
        ref_img, ref_desc = self.reference(name, cfg.trt)
        flip, psnr = image_metrics(ref_img, _to_float(res.image))
        is_ref = ref_desc == "analytic" and cfg == Config(shading="analytic", trt=cfg.trt)
        row.update(image_flip=flip, image_psnr=psnr, reference=ref_desc,
                   is_reference=bool(is_ref) and not self.specs[name].strand,
                   repeats=self.repeats, label=cfg.label())
        row.update(self.pt_columns(name, cfg))
        row.setdefault("lut_interp_max_rel_err", "")
        row.setdefault("lut_interp_rms_rel_err", "")
        return row

    def time_frames(self, rows: Sequence[dict[str, Any]]) -> None:
        """Set ``frame_ms`` of ``rows`` (one scene, in :attr:`frame_jobs` order), interleaved:
        ``repeats`` rounds, each timing one frame of every configuration in turn, then the
        median per configuration. A load change on the shared CPU then slows every
        configuration alike instead of the few measured during it. Each timed frame is a
        bake-cache hit (``bench_accuracy`` keeps every configuration's LUTs cached)."""
        jobs = self.frame_jobs
        if len(jobs) != len(rows):
            raise RuntimeError(f"{len(jobs)} frame jobs for {len(rows)} rows")
        r = self.renderer

        def frame(sc: Any, model: Any) -> Callable[[], Any]:
            return lambda: r.render_hair(model, sc, hdr=False)

        fns = [frame(sc, model) for sc, model in jobs]
        for fn in fns:  # warm-up: the caches may have moved since the row was measured
            fn()
        times: list[list[float]] = [[] for _ in fns]
        for _ in range(self.repeats):
            for t, fn in zip(times, fns, strict=True):
                t.append(median_ms(fn, 1))
        for row, t in zip(rows, times, strict=True):
            row["frame_ms"] = statistics.median(t)
        self.frame_jobs = []


def bench_accuracy(out_dir: str | Path, *, quick: bool = False, repeats: int | None = None,
                   log: Callable[[str], None] | None = None,
                   pathtrace: bool = True) -> AccuracyRun:
    """Run the sweep and write ``results.csv``, ``results.md`` and ``pareto.png`` (when
    matplotlib is importable) into ``out_dir``.

    ``repeats`` (frames and bakes per median): default 7, or 3 with ``quick``; at least 3.
    ``pathtrace``: measure ``pt_ratio``/``pt_flip`` against Mitsuba (when installed).
    """
    from marschner_wgpu import gpu

    repeats = (3 if quick else 7) if repeats is None else int(repeats)
    if repeats < 3:
        raise ValueError(f"repeats = {repeats}: expected ≥ 3 (a median of fewer says little)")
    log = log or (lambda s: None)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    sw = _Sweep(quick, repeats, log, pathtrace)
    t_start = time.perf_counter()
    rows: list[dict[str, Any]] = []
    # Every configuration's LUTs stay cached through its scene's interleaved frame timing (a
    # timed frame must be a cache hit); the module's limit is restored afterwards.
    cache_size = sw.bake.CACHE_SIZE
    sw.bake.CACHE_SIZE = max(cache_size, 4 * max(len(c) for c in sw.grid.values()))
    try:
        for name, configs in sw.grid.items():
            scene_rows = []
            for cfg in configs:
                why = sw.unavailable(cfg)
                if why is not None:
                    sw.skipped.append((name, cfg, why))
                    log(f"  {name:8s} {cfg.label():28s} left out: {why}")
                    continue
                t0 = time.perf_counter()
                row = sw.row(name, cfg)
                scene_rows.append(row)
                log(f"  {name:8s} {row['label']:28s} bake {row['bake_ms']:7.1f} ms  "
                    f"FLIP {row['image_flip']:.5f}  ({time.perf_counter() - t0:.1f} s)")
            t0 = time.perf_counter()
            sw.time_frames(scene_rows)
            log(f"  {name}: frames timed ({time.perf_counter() - t0:.1f} s): " + ", ".join(
                f"{r['label']} {r['frame_ms']:.1f}" for r in scene_rows))
            rows += scene_rows
    finally:
        sw.bake.CACHE_SIZE = cache_size
    knees = _mark_pareto(rows)
    notes = _notes(sw, rows, quick, repeats, time.perf_counter() - t_start, gpu)
    files = {"csv": out / "results.csv", "md": out / "results.md"}
    _write_csv(files["csv"], rows)
    png = out / "pareto.png"
    plotted = plot_pareto(rows, png)
    if plotted:
        files["png"] = png
    else:
        notes.append("matplotlib is not installed: pareto.png was not written "
                     f"({install_hint('matplotlib')}).")
    files["md"].write_text(format_markdown(rows, notes, knees), encoding="utf-8")
    return AccuracyRun(rows=rows, planned=sw.grid, skipped=sw.skipped, notes=notes, files=files,
                       knees=knees)


def _front_candidates(rows: Sequence[dict[str, Any]], scene: str) -> list[int]:
    """Rows of ``scene`` that compete on its front: the scene's default TRT mode (plain TRT
    is another model, not an approximation) and not the reference image itself."""
    return [i for i, r in enumerate(rows) if r["scene"] == scene and r["trt"] == BASE.trt
            and not r["is_reference"]]


def _mark_pareto(rows: list[dict[str, Any]]) -> dict[str, dict[str, Any] | None]:
    knees: dict[str, dict[str, Any] | None] = {}
    for r in rows:
        r["pareto"] = ""
    for scene in dict.fromkeys(r["scene"] for r in rows):
        cand = _front_candidates(rows, scene)
        pts = [(rows[i]["frame_ms"], rows[i]["image_flip"]) for i in cand]
        front = pareto_front(pts)
        for j in front:
            rows[cand[j]]["pareto"] = "front"
        k = knee(pts, front)
        if k is not None:
            rows[cand[k]]["pareto"] = "knee"
            knees[scene] = rows[cand[k]]
        else:
            knees[scene] = None
    return knees


def _notes(sw: _Sweep, rows: Sequence[dict[str, Any]], quick: bool, repeats: int,
           seconds: float, gpu: Any) -> list[str]:
    info = gpu.adapter_info()
    notes = [
        f"Device: {info['name']} ({info['description']}, {info['backend_type']}); "
        f"sweep took {seconds:.0f} s.",
        f"Mode: {'--quick' if quick else 'full'}; every bake_ms and frame_ms is the median "
        f"of {repeats} runs (warm, same process).",
        f"LUT reconstruction errors (lut_interp_*) use a {sw.probe_size}² probe grid.",
    ]
    if sw.pt_missing is None:
        notes.append(
            f"vs path-traced (pt_ratio, pt_flip): one Mitsuba single-scattering render per "
            f"scene ({PT_SPP[0] if quick else PT_SPP[1]} spp) and one more frame per row "
            f"with the fillers, background and head off ({sw.pt_seconds:.0f} s in all); "
            f"Mitsuba has shadows, we do not.")
    else:
        notes.append(f"vs path-traced columns not measured: {sw.pt_missing}.")
    for scene, cfg, why in sw.skipped:
        notes.append(f"Left out: scene `{scene}`, `{cfg.label()}`: {why}.")
    refs = sorted({(r["scene"], r["reference"]) for r in rows})
    for scene, desc in refs:
        notes.append(f"Reference image of scene `{scene}`: {desc}.")
    return notes


def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        return "yes" if v else ""
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def _write_csv(path: Path, rows: Sequence[dict[str, Any]]) -> None:
    cols = list(COLUMNS) + list(EXTRA_COLUMNS)
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: _fmt(r.get(k, "")) for k in cols})


def format_markdown(rows: Sequence[dict[str, Any]], notes: Sequence[str],
                    knees: dict[str, dict[str, Any] | None]) -> str:
    """``results.md``: one table per scene, the knees, then the notes."""
    lines = ["# Accuracy sweep", ""]
    head = ("| config | size | format | filter | TRT | N axis | ss | shading | rate | bake ms "
            "| frame ms | LUT max rel | LUT rms rel | interp rms rel | FLIP | PSNR dB | PT ratio "
            "| PT FLIP | front |")
    for scene in dict.fromkeys(r["scene"] for r in rows):
        lines += [f"## Scene `{scene}`", "", head, "|" + "---|" * 9 + "---:|" * 9 + "---|"]
        for r in rows:
            if r["scene"] != scene:
                continue
            mark = "**knee**" if r["pareto"] == "knee" else (
                "front" if r["pareto"] == "front" else ("reference" if r["is_reference"]
                                                        else ""))

            def num(k: str, f: str, r: dict[str, Any] = r) -> str:
                v = r.get(k, "")
                return "–" if v == "" else v if isinstance(v, str) else format(v, f)

            lines.append(
                f"| {r['label']} | {r['lut_size'] or '–'} | {r['format'] or '–'} "
                f"| {r['filter'] or '–'} | {r['trt']} | {r['n_axis'] or '–'} "
                f"| {r['supersample'] or '–'} | {r['shading']} | {r['shading_rate']} "
                f"| {r['bake_ms']:.1f} | {r['frame_ms']:.1f} | {num('lut_max_rel_err', '.2e')} "
                f"| {num('lut_rms_rel_err', '.2e')} | {num('lut_interp_rms_rel_err', '.2e')} "
                f"| {r['image_flip']:.5f} | {r['image_psnr']:.1f} | {num('pt_ratio', '.3f')} "
                f"| {num('pt_flip', '.4f')} | {mark} |")
        k = knees.get(scene)
        lines += ["", f"Knee of the measured front: **{k['label']}**." if k else
                  "No front (no candidate rows).", ""]
    lines += ["## Notes", ""] + [f"- {n}" for n in notes] + [""]
    return "\n".join(lines)


def plot_pareto(rows: Sequence[dict[str, Any]], path: Path) -> bool:
    """image_flip against frame_ms per scene, the front joined and labelled; False when
    matplotlib is missing."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    fig, axes = plt.subplots(1, len(scenes), figsize=(6.0 * len(scenes), 5.0), squeeze=False)
    for ax, scene in zip(axes[0], scenes, strict=True):
        sr = [r for r in rows if r["scene"] == scene and not r["is_reference"]]
        floor = min([r["image_flip"] for r in sr if r["image_flip"] > 0] + [1e-4]) / 2
        for r in sr:
            y = max(r["image_flip"], floor)
            style = {"front": ("o", "C3"), "knee": ("*", "C3")}.get(
                r["pareto"], ("x" if r["trt"] != BASE.trt else ".", "0.5"))
            ax.scatter(r["frame_ms"], y, marker=style[0], color=style[1],
                       s=140 if r["pareto"] == "knee" else 30, zorder=3)
        front = sorted((r for r in sr if r["pareto"]), key=lambda r: r["frame_ms"])
        if front:
            ax.plot([r["frame_ms"] for r in front], [max(r["image_flip"], floor)
                                                     for r in front], "-", color="C3",
                    lw=1, zorder=2, label="Pareto front")
        for r in front:
            ax.annotate(r["label"] + (" (knee)" if r["pareto"] == "knee" else ""),
                        (r["frame_ms"], max(r["image_flip"], floor)), fontsize=7,
                        xytext=(4, 4), textcoords="offset points")
        ax.set_yscale("log")
        ax.set_xlabel("frame ms (median, warm)")
        ax.set_ylabel(f"mean FLIP vs {sr[0]['reference'] if sr else ''}")
        ax.set_title(f"scene {scene}")
        ax.grid(True, which="both", alpha=0.3)
        if front:
            ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def run_bench_accuracy(argv: list[str]) -> int:
    """``marschner-wgpu bench accuracy [--quick] [--repeats N] [--no-pathtrace] -o DIR``."""
    p = argparse.ArgumentParser(prog="marschner-wgpu bench accuracy",
                                description="image and LUT error against bake and frame time "
                                            "for LUT size, format, filter, TRT mode, N axis, "
                                            "supersampling and shading path")
    p.add_argument("-o", "--output", required=True, type=Path, help="output folder")
    p.add_argument("--quick", action="store_true",
                   help="reduced grid for CI (64² images, LUTs ≤ 128², median of 3)")
    p.add_argument("--repeats", type=int, default=None,
                   help="runs per median (default 7, or 3 with --quick; at least 3)")
    p.add_argument("--no-pathtrace", action="store_true",
                   help="skip the vs path-traced columns (Mitsuba reference renders)")
    a = p.parse_args(argv)
    # Before any work: image error is FLIP, whose evaluator is the [testing] extra.
    require("flip_evaluator", "marschner-wgpu bench accuracy")
    run = bench_accuracy(a.output, quick=a.quick, repeats=a.repeats,
                         pathtrace=not a.no_pathtrace,
                         log=lambda s: print(s, file=sys.stderr, flush=True))
    print(f"{len(run.rows)} rows → {', '.join(str(f) for f in run.files.values())}")
    for scene, k in run.knees.items():
        if k:
            print(f"knee ({scene}): {k['label']}  frame {k['frame_ms']:.1f} ms  "
                  f"FLIP {k['image_flip']:.5f}")
    return 0
