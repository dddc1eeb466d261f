"""``marschner-wgpu compare A B``: compare two renders (PNG, ``.npy`` HDR or ``.exr``).

::

    marschner-wgpu compare A B [--mask-from A|B|union|both] [--diff diff.png]
                               [--exposure EV] [--background R,G,B] [--no-coverage] [--json]

Prints per-channel means of linear radiance over the hair pixels (pixels that differ from the
background), the ratios A/B, the chromaticity r/g and b/g of each, and the mean FLIP error of
the display images; ``--diff`` writes A | B | FLIP error side by side. An HDR input whose
alpha is below 1 somewhere (a ``reference --hdr`` file: the film's coverage) is averaged per
covered area unless ``--no-coverage``. ``marschner_wgpu.pathtrace.compare`` has the details.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

__all__ = ["configure", "run"]


def _rgb(text: str) -> tuple[float, float, float]:
    parts = [p for p in text.replace(" ", "").split(",") if p]
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"expected three numbers R,G,B, got {text!r}")
    return values  # type: ignore[return-value]


def configure(parser: argparse.ArgumentParser) -> Any:
    """Add the ``compare`` arguments; return :func:`run`."""
    parser.add_argument("a", type=Path, metavar="A", help="a render: .png, .npy or .exr")
    parser.add_argument("b", type=Path, metavar="B",
                        help="the render to compare with (FLIP's reference)")
    parser.add_argument("--mask-from", choices=("A", "B", "union", "both"), default="A",
                        help="whose hair pixels are averaged (default A)")
    parser.add_argument("--diff", type=Path, default=None, metavar="DIFF.png",
                        help="write A | B | FLIP error (magma) as a PNG")
    parser.add_argument("--exposure", type=float, default=0.0, metavar="EV",
                        help="exposure of HDR inputs for FLIP and the diff (default 0)")
    parser.add_argument("--background", type=_rgb, default=None, metavar="R,G,B",
                        help="linear background colour (default: each image's most common)")
    parser.add_argument("--no-coverage", action="store_true",
                        help="plain means even for inputs with a coverage alpha")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    return run


def run(args: argparse.Namespace) -> int:
    from marschner_wgpu.cli import UsageError
    from marschner_wgpu.pathtrace.compare import compare_renders, load_render

    if args.diff is not None and not args.diff.parent.is_dir():
        raise UsageError(f"--diff folder {str(args.diff.parent)!r} does not exist")
    a = load_render(args.a, exposure=args.exposure)
    b = load_render(args.b, exposure=args.exposure)
    result = compare_renders(a, b, mask_from=args.mask_from, background=args.background,
                             coverage=not args.no_coverage, diff=args.diff)
    if args.json:
        print(json.dumps({
            "pixels": result.pixels, "total_pixels": result.total_pixels,
            "mask_from": result.mask_from, "mean_a": result.mean_a, "mean_b": result.mean_b,
            "ratio": result.ratio, "luminance_ratio": result.luminance_ratio,
            "chroma_a": result.chroma_a, "chroma_b": result.chroma_b,
            "flip_mean": result.flip_mean, "flip_hair": result.flip_hair,
            "per_coverage": result.per_coverage}, indent=2))
    else:
        print(f"A: {args.a}\nB: {args.b}")
        print(result.table())
    if args.diff is not None:
        print(f"wrote {args.diff}")
    return 0
