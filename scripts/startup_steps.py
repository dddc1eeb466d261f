"""Per-process start-up cost, step by step (issue 22): prints a table.

    .venv/bin/python scripts/startup_steps.py [tiny|default]

``tiny``: 16×16, 10 straight strands (issue 22's tiny render); ``default``: the README scene.

Each step runs once, in order, in this one process; cffi's C type parser is timed by wrapping
``cffi.cparser.Parser.parse_type_and_quals`` (calls and seconds). Run it more than once on a
loaded machine and compare ratios.
"""

from __future__ import annotations

import sys
import time

T0 = time.perf_counter()
rows: list[tuple[str, float, int, float]] = []
parse = {"n": 0, "s": 0.0}


def _wrap_parser() -> None:
    import cffi.cparser as cp

    orig = cp.Parser.parse_type_and_quals

    def timed(self, *a, **k):
        t = time.perf_counter()
        try:
            return orig(self, *a, **k)
        finally:
            parse["n"] += 1
            parse["s"] += time.perf_counter() - t

    cp.Parser.parse_type_and_quals = timed


def step(name: str, fn):
    n0, s0 = parse["n"], parse["s"]
    t = time.perf_counter()
    out = fn()
    rows.append((name, time.perf_counter() - t, parse["n"] - n0, parse["s"] - s0))
    return out


def main(which: str) -> None:
    _wrap_parser()

    def imports():
        import marschner_wgpu.render  # noqa: F401
        from marschner_wgpu import gpu

        gpu.import_wgpu()

    step("import wgpu + marschner_wgpu.render", imports)
    from marschner_wgpu import gpu
    from marschner_wgpu.bake import bake_luts
    from marschner_wgpu.plan.drawn import plan_for
    from marschner_wgpu.render import Renderer
    from marschner_wgpu.scene import load_scene

    step("get_adapter()", gpu.get_adapter)
    step("get_device() after it", gpu.get_device)
    over = (["render.width=16", "render.height=16", "hair.generator=straight",
             "hair.strands=10"] if which == "tiny" else [])
    scene = step("load_scene", lambda: load_scene({}, overrides=over))
    r = Renderer()
    model = step("load_hair (groom, or the groom cache)", lambda: r.load_hair(scene))
    plan = step("plan_for", lambda: plan_for(scene, model))
    step("first bake_luts", lambda: bake_luts(
        plan.params, m_size=plan.lut_size, n_size=plan.lut_size, format=plan.lut_format,
        supersample=plan.supersample, lobes=plan.bake_lobes, n_axis=plan.n_axis,
        dual="bake_dual" in plan.passes, mn="bake_m" in plan.passes) if plan.luts else None)
    step("first render", lambda: r.render(scene))
    step("second render (warm)", lambda: r.render(scene))
    print(f"scene: {which}; gpu stats {gpu.stats.snapshot()}")
    print("| step | s | cffi parses | cffi s |\n|---|---:|---:|---:|")
    for name, s, n, ps in rows:
        print(f"| {name} | {s:.3f} | {n} | {ps:.3f} |")
    print(f"| whole process so far | {time.perf_counter() - T0:.3f} | {parse['n']} | "
          f"{parse['s']:.3f} |")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "tiny")
