"""The bake benchmark (``marschner-wgpu bench bake``): GPU LUT bake vs the NumPy float64
bake :func:`marschner_wgpu.lut.bake_numpy` of the same LUTs.

Method: the GPU figure is wall clock from recording and submitting one bake to the end of a
blocking one-texel readback of each texture (``queue.on_submitted_work_done_sync`` is broken
in wgpu 0.32, see WGPU-NOTES), after a warm-up bake of the same configuration (lavapipe
compiles a pipeline at its first dispatch), median of ``repeats`` runs, the result cache
bypassed. ``M only`` and ``N only`` time the two dispatches alone (each with the same
fixed cost: resource creation, submit, wait); ``+ readback`` adds the full readback into
the npz arrays (``Luts.to_numpy``). The NumPy figure is the median of ``repeats`` calls of
``lut.bake_numpy`` (which returns host arrays). Timings on a shared CPU vary ±40 % run to run:
compare the ratio, which is measured interleaved in one process.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any

from marschner_wgpu.bench.common import emit, int_list, median_ms

__all__ = ["SINGLE_SIGMA_A", "bench_bake", "format_table", "run_bench_bake"]

#: Single-channel σ_a of the benchmark (Table 1's range; medium absorption).
SINGLE_SIGMA_A = 0.9


def _params(colour: str, trt: str) -> Any:
    from marschner_wgpu.model.params import MarschnerParams

    base = MarschnerParams(trt=trt)  # type: ignore[arg-type]
    return base if colour == "rgb" else base.replace(sigma_a=SINGLE_SIGMA_A)


def bench_bake(sizes: Sequence[int] = (64, 128, 256, 512), colours: Sequence[str] = (
        "single", "rgb"), trts: Sequence[str] = ("plain", "caustic"), repeats: int = 5,
        format: str = "rgba16float", supersample: int = 1,
        workgroup: tuple[int, int] | None = None) -> list[dict[str, Any]]:
    """Time GPU and NumPy bakes of square LUTs (m_size = n_size = size).

    Returns one dict per (size, colour, trt): ``size, colour, trt, format, supersample,
    workgroup, gpu_ms, gpu_m_ms, gpu_n_ms, gpu_readback_ms, numpy_ms, speedup``
    (``speedup = numpy_ms / gpu_ms``).
    """
    from marschner_wgpu import bake, lut

    if repeats < 1:
        raise ValueError(f"repeats = {repeats!r} is invalid: expected ≥ 1")
    wg = tuple(workgroup) if workgroup is not None else bake.WORKGROUP_SIZE
    rows = []
    for size in sizes:
        for colour in colours:
            for trt in trts:
                params = _params(colour, trt)
                m, n, fmt, k, lobes = bake.check_args(params, size, size, format,
                                                       supersample, bake.LOBES)

                def run(which: str, readback: bool = False, params: Any = params,
                        m: int = m, n: int = n, fmt: str = fmt, k: int = k,
                        lobes: tuple[str, ...] = lobes) -> None:
                    luts = bake.bake_uncached(params, m, n, fmt, k, lobes, ("bench",), wg, which)
                    if readback:
                        luts.to_numpy()
                    else:
                        bake.wait_until_baked(luts)

                for which in ("MN", "M", "N"):
                    run(which)  # warm-up: pipeline creation and lavapipe's compile
                gpu_ms = median_ms(lambda: run("MN"), repeats)
                gpu_m = median_ms(lambda: run("M"), repeats)
                gpu_n = median_ms(lambda: run("N"), repeats)
                gpu_rb = median_ms(lambda: run("MN", readback=True), repeats)
                np_ms = median_ms(lambda p=params, s=size: lut.bake_numpy(
                    p, s, s, supersample=supersample), repeats)
                rows.append({
                    "size": size, "colour": colour, "trt": trt, "format": fmt,
                    "supersample": k, "workgroup": f"{wg[0]}x{wg[1]}",
                    "gpu_ms": gpu_ms, "gpu_m_ms": gpu_m, "gpu_n_ms": gpu_n,
                    "gpu_readback_ms": gpu_rb, "numpy_ms": np_ms,
                    "speedup": np_ms / gpu_ms,
                })
    return rows


def format_table(rows: Sequence[dict[str, Any]], device: str = "") -> str:
    """A Markdown table of :func:`bench_bake` rows."""
    head = ("| LUT | σ_a | TRT | format | GPU ms | M only | N only | + readback | NumPy ms "
            "| NumPy / GPU |")
    lines = [f"LUT bake time, median, wall clock to blocking readback{device}", "", head,
             "|---|---|---|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(
            f"| {r['size']}² | {r['colour']} | {r['trt']} | {r['format']} "
            f"| {r['gpu_ms']:.2f} | {r['gpu_m_ms']:.2f} | {r['gpu_n_ms']:.2f} "
            f"| {r['gpu_readback_ms']:.2f} | {r['numpy_ms']:.1f} | {r['speedup']:.1f}× |")
    return "\n".join(lines)


def _workgroup(text: str) -> tuple[int, int]:
    try:
        x, y = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WxH such as 8x8, got {text!r}") from None
    return x, y


def run_bench_bake(argv: list[str]) -> int:
    """``marschner-wgpu bench bake [--sizes 64,128,256,512] [--repeats 5] [--format F]
    [--supersample K] [--workgroup 8x8] [--json]``: print the table (or JSON rows)."""
    parser = argparse.ArgumentParser(prog="marschner-wgpu bench bake",
                                     description="GPU LUT bake vs the NumPy reference bake")
    parser.add_argument("--sizes", type=int_list, default=(64, 128, 256, 512),
                        help="comma-separated LUT sizes (default 64,128,256,512)")
    parser.add_argument("--repeats", type=int, default=5, help="runs per figure (median)")
    parser.add_argument("--format", choices=("rgba16float", "rgba32float"),
                        default="rgba16float")
    parser.add_argument("--supersample", type=int, default=1)
    parser.add_argument("--workgroup", type=_workgroup, default=None,
                        help="workgroup size WxH (default: bake.WORKGROUP_SIZE)")
    parser.add_argument("--json", action="store_true", help="print the rows as JSON")
    args = parser.parse_args(argv)
    rows = bench_bake(sizes=args.sizes, repeats=args.repeats, format=args.format,
                      supersample=args.supersample, workgroup=args.workgroup)
    return emit(rows, args.json, format_table)
