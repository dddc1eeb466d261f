"""One Mitsuba render in its own process: ``python -m marschner_wgpu.pathtrace.worker
SCENE.xml OUT.npy [--variant scalar_rgb]``.

Loads the XML (:mod:`.mitsuba_scene`), renders it, writes the film as (H, W, 4) float32
(linear RGB and alpha, not yet composited over a background) with ``np.save``, and writes
``{"load_s": …, "render_s": …, "variant": …}`` to ``OUT.npy.json`` (stdout carries Mitsuba's own
log lines). One render per process:
``scalar_rgb`` has segfaulted rendering several large curve scenes in a row in one process
(``../shared/REFERENCE-NOTES.md``); a crash here is reported by the parent, not fatal to it.

The integrator ``mw_single_unshadowed`` is registered here: single scattering without shadow
rays (the first hit of the camera ray, lit by every emitter's direct light, occluders
ignored), what our renderer computes with ``effects.shadows = "none"``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

import numpy as np

UNSHADOWED = "mw_single_unshadowed"


def _register_unshadowed(mi: Any) -> None:
    class SingleUnshadowed(mi.SamplingIntegrator):
        def __init__(self, props: Any) -> None:
            super().__init__(props)

        def sample(self, scene: Any, sampler: Any, ray: Any, medium: Any = None,
                   active: Any = True) -> Any:
            si = scene.ray_intersect(ray)
            if not si.is_valid():
                return mi.Color3f(0.0), False, []
            bsdf = si.bsdf(ray)
            ctx = mi.BSDFContext()
            total = mi.Color3f(0.0)
            for emitter in scene.emitters():
                ds, weight = emitter.sample_direction(si, sampler.next_2d(), True)
                if ds.pdf == 0:
                    continue
                value = bsdf.eval(ctx, si, si.to_local(ds.d), True)
                total += value * weight
            return total, True, []

        def aov_names(self) -> list[str]:
            return []

        def to_string(self) -> str:
            return "SingleUnshadowed[]"

    mi.register_integrator(UNSHADOWED, lambda props: SingleUnshadowed(props))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m marschner_wgpu.pathtrace.worker")
    parser.add_argument("scene_xml")
    parser.add_argument("output_npy")
    parser.add_argument("--variant", default="scalar_rgb")
    args = parser.parse_args(argv)

    import mitsuba as mi

    mi.set_variant(args.variant)
    _register_unshadowed(mi)
    t0 = time.perf_counter()
    scene = mi.load_file(args.scene_xml)
    t1 = time.perf_counter()
    image = np.array(mi.render(scene), dtype=np.float32)
    t2 = time.perf_counter()
    if image.ndim != 3 or image.shape[2] != 4:
        print(f"worker: expected an RGBA film, got shape {image.shape}", file=sys.stderr)
        return 3
    with open(args.output_npy, "wb") as fh:
        np.save(fh, image)
    with open(args.output_npy + ".json", "w", encoding="utf-8") as fh:
        json.dump({"load_s": t1 - t0, "render_s": t2 - t1, "variant": args.variant}, fh)
    return 0


if __name__ == "__main__":
    sys.exit(main())
