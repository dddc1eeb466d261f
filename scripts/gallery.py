"""Render the hairstyle gallery: one picture per named style (``hair.styles.STYLES``) on the
default scene (its camera, lights and material), at the default level of detail, to
``docs/styles/<name>.png``; and a front/side sheet of every style for checking the groom
(``--side``: the camera moved to the head's left).

    .venv/bin/python scripts/gallery.py [--size 320] [--side] [--out docs/styles]

Look at every picture before committing it (docs/hair.md shows them).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from marschner_wgpu import Renderer
from marschner_wgpu.hair.styles import STYLE_NAMES

DOCS = Path(__file__).resolve().parent.parent / "docs"
#: The side view: the default eye rotated 90° about +y to the head's left (+x).
SIDE_EYE = "camera.eye=[4.5, 0.3, 0.0]"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", type=int, default=320, help="image side, pixels")
    ap.add_argument("--side", action="store_true", help="also render each style from the side")
    ap.add_argument("--out", type=Path, default=DOCS / "styles", help="output folder")
    ap.add_argument("--styles", nargs="*", default=list(STYLE_NAMES), help="styles to render")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    r = Renderer()
    size = [f"render.width={args.size}", f"render.height={args.size}"]
    for name in args.styles:
        views = [("", [])] + ([("_side", [SIDE_EYE])] if args.side else [])
        for suffix, extra in views:
            res = r.render("bundled:scenes/default.toml",
                           overrides=[*size, f"hair.style={name!r}", *extra])
            path = args.out / f"{name}{suffix}.png"
            res.save(path)
            print(f"{path}: {res.timings['total']:.0f} ms")


if __name__ == "__main__":
    main()
