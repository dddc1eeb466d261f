"""``marschner-wgpu reference``: path-trace a scene with Mitsuba 3 (the optional extra
``[reference]``) into a PNG and, optionally, its linear HDR image.

::

    marschner-wgpu reference [SCENE.toml] -o ref.png [--hdr ref.npy] [--spp N] [--bounces N]
                             [--set section.key=value ...] [--width W] [--height H]
                             [--radius R] [--no-shadows] [--seed S] [--keep-scene DIR]

No scene: the bundled default scene. ``--bounces 2`` is single scattering (direct light at
the first hit, with shadows; add ``--no-shadows`` for none, as our renderer without shadow
maps); the default 32 is full multiple scattering. ``--hdr`` is linear radiance before
exposure over the background, like ``render --hdr``, except that its alpha is the film's
coverage. Exposure is applied to the PNG only. Mitsuba runs in a subprocess per render
(``marschner_wgpu.pathtrace``); a missing Mitsuba is reported in one line before any work.
Cheap to import: nothing heavy is imported before ``run``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from marschner_wgpu.cli import positive_float, positive_int

__all__ = ["configure", "run"]


def configure(parser: argparse.ArgumentParser) -> Any:
    """Add the ``reference`` arguments; return :func:`run`."""
    parser.add_argument("scene", nargs="?", type=Path, default=None, metavar="SCENE.toml",
                        help="scene file (default: the bundled default scene)")
    parser.add_argument("-o", "--output", type=Path, default=Path("ref.png"),
                        help="output PNG (default ref.png), after exposure")
    parser.add_argument("--hdr", type=Path, default=None, metavar="OUT.npy",
                        help="also write the linear HDR image (H, W, 4) float32 before "
                             "exposure as .npy (alpha: the film's coverage)")
    parser.add_argument("--spp", type=positive_int, default=64,
                        help="samples per pixel (default 64)")
    parser.add_argument("--bounces", type=positive_int, default=32,
                        help="Mitsuba path max_depth: 2 = single scattering, default 32 = "
                             "full multiple scattering")
    parser.add_argument("--no-shadows", action="store_true",
                        help="with --bounces 2: no shadow rays (a Python integrator: slower)")
    parser.add_argument("--set", metavar="SECTION.KEY=VALUE", action="append", default=[],
                        dest="set_items", help="override one scene key (repeatable)")
    parser.add_argument("--width", type=positive_int, default=None,
                        help="film width (default render.width)")
    parser.add_argument("--height", type=positive_int, default=None,
                        help="film height (default render.height)")
    parser.add_argument("--radius", type=positive_float, default=None,
                        help="strand radius in scene units (default: the HAIR file's "
                             "thickness/2, else 3.5e-4: 70 µm on a 10 cm head)")
    parser.add_argument("--seed", type=int, default=0, help="sampler seed (default 0)")
    parser.add_argument("--keep-scene", type=Path, default=None, metavar="DIR",
                        help="write the Mitsuba scene.xml and hair.txt there and keep them")
    return run


def run(args: argparse.Namespace) -> int:
    from marschner_wgpu.pathtrace.render import require_mitsuba

    require_mitsuba()  # before any work: one line naming the extra when Mitsuba is missing

    from marschner_wgpu.cli import UsageError, parse_set
    from marschner_wgpu.pathtrace import reference_render, unmapped_differences
    from marschner_wgpu.scene import default_scene_path, load_scene

    if args.no_shadows and args.bounces != 2:
        raise UsageError(f"--no-shadows is single scattering only (--bounces 2), got "
                         f"--bounces {args.bounces}")
    for item in args.set_items:
        parse_set(item)  # "--set expects key=value" before anything else
    # the strings in order, as `render` passes them: "hair={...}" replaces the whole table
    source = args.scene if args.scene is not None else default_scene_path()
    scene = load_scene(source, overrides=args.set_items or None, overrides_label="--set")
    out: Path = args.output
    for label, path in (("output", out), ("--hdr", args.hdr)):
        if path is not None and not path.parent.is_dir():
            raise UsageError(f"{label} folder {str(path.parent)!r} does not exist")
    for note in unmapped_differences(scene.material.params):
        print(f"note: not in the reference: {note}", file=sys.stderr)
    result = reference_render(scene, spp=args.spp, bounces=args.bounces,
                              shadows=not args.no_shadows, width=args.width,
                              height=args.height, radius=args.radius, seed=args.seed,
                              keep_dir=args.keep_scene)
    result.save(out)
    h, w = result.hdr.shape[:2]
    kind = "single scattering" if args.bounces == 2 else f"max_depth {args.bounces}"
    print(f"wrote {out} ({w}×{h}, {args.spp} spp, {kind}, "
          f"{result.timings['total']:.1f} s)")
    if args.hdr is not None:
        result.save_hdr(args.hdr)
        print(f"wrote {args.hdr}")
    if args.keep_scene is not None:
        print(f"wrote {args.keep_scene / 'scene.xml'}")
    return 0
