"""Render the README's images: docs/default.png (the default scene), docs/backlit_deep.png
(the back-lit scene) and docs/vs_pathtracer.png (the default scene: ours | Mitsuba 3's full path
tracing, same camera, lights, strands and radii).

    .venv/bin/python scripts/make_readme_images.py [--size 256] [--spp 64]

Needs the [reference] extra (mitsuba) for the side-by-side image. Every image is rendered
from the bundled scenes as they are; look at each before committing it.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import imageio.v3 as iio
import numpy as np

from marschner_wgpu import Renderer
from marschner_wgpu.pathtrace import reference_render
from marschner_wgpu.pathtrace.mitsuba_scene import drawn_model
from marschner_wgpu.scene import load_scene

DOCS = Path(__file__).resolve().parent.parent / "docs"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", type=int, default=256, help="side of the side-by-side images")
    ap.add_argument("--spp", type=int, default=64, help="Mitsuba samples per pixel")
    args = ap.parse_args()
    r = Renderer()
    r.render("bundled:scenes/default.toml").save(DOCS / "default.png")
    r.render("bundled:scenes/backlit.toml").save(DOCS / "backlit_deep.png")
    size = [f"render.width={args.size}", f"render.height={args.size}"]
    scene = load_scene("bundled:scenes/default.toml", overrides=size)
    model = drawn_model(scene)  # the level of detail's strands, in both renderers
    ours = r.render_hair(model, scene).image[..., :3]
    ref = reference_render(scene, model=model, spp=args.spp).image[..., :3]
    gap = np.full((args.size, 4, 3), 255, dtype=np.uint8)
    iio.imwrite(DOCS / "vs_pathtracer.png", np.concatenate([ours, gap, ref], axis=1))


if __name__ == "__main__":
    main()
