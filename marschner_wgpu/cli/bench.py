"""``marschner-wgpu bench KIND [options]``: benchmarks that print Markdown tables.

Each kind lives in its own module and takes its own options (``bench KIND --help``):
``bake`` (GPU vs NumPy LUT bake), ``render`` (frame time per shading mode and rate),
``effects`` (frame and bake time per effect plan, shadow and transparency modes included),
``frame`` (each evaluation choice against a flat frame, with per-pass times),
``shadows`` (shadow modes against none, by strand count), ``accuracy`` (error against
time of our knobs and of Mitsuba's samples, against a converged path-traced reference,
``docs/accuracy.md``), ``pathtrace`` (ours against Mitsuba per melanin and channel,
``docs/reference.md``). Timings are wall clock to a blocking readback, warm,
medians; compare ratios within one run, never absolute times across machines.
"""

from __future__ import annotations

import argparse
import importlib

#: kind → "module:function(argv) -> int"
BENCHES = {
    "bake": "marschner_wgpu.bench.bake:run_bench_bake",
    "render": "marschner_wgpu.bench.render:run_bench_render",
    "effects": "marschner_wgpu.bench.effects:run_bench_effects",
    "frame": "marschner_wgpu.bench.frame:run_bench_frame",
    "accuracy": "marschner_wgpu.bench.accuracy:run_bench_accuracy",
    "furnace": "marschner_wgpu.bench.furnace:run_bench_furnace",
    "shadows": "marschner_wgpu.bench.shadows:run_bench_shadows",
    "pathtrace": "marschner_wgpu.bench.pathtrace:run_bench_pathtrace",
}


def configure(parser: argparse.ArgumentParser):
    parser.add_argument("kind", choices=sorted(BENCHES), help="which benchmark to run")
    parser.add_argument("options", nargs=argparse.REMAINDER,
                        help="options of that benchmark (see bench KIND --help)")

    def run(args: argparse.Namespace) -> int:
        module, func = BENCHES[args.kind].split(":")
        fn = getattr(importlib.import_module(module), func)
        return int(fn(list(args.options)) or 0)

    return run
