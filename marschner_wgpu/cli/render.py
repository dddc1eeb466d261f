"""``marschner-wgpu render``: render a scene to a PNG (and optionally its HDR image to .npy),
or a turntable of N frames to a GIF/MP4.

::

    marschner-wgpu render [SCENE.toml] -o out.png [--hdr out.npy|out.exr] [--set KEY=VALUE ...]
                          [--turntable N [--fps F]] [--luts LUTS.npz] [--explain]
                          [--plan-json PLAN.json] [--dry-run] [--quiet]

No scene: the bundled ``assets/scenes/default.toml``. ``--set`` values are TOML values
(``render.width=256``, ``camera.eye=[0, 0.3, 4]``) or bare strings (``render.shading=lut``),
applied as ``scene.load_scene`` overrides (errors name the ``--set``). ``--turntable N`` rotates
the eye about the camera's up axis through the target in N equal steps and writes the frames
with imageio (a GIF, or an MP4 with the ``[video]`` extra). ``--luts FILE`` renders with the
LUTs of a ``bake`` file instead of baking (``Renderer(luts=FILE)``; read and checked before the
GPU is asked for); LUTs baked for other material parameters than the scene's warn once, as the
API does. Cheap to import: wgpu and the renderer are imported inside ``run``.

Order: the scene is read, then every output is checked (``files.check_output``: folder,
format, writer installed; ``-`` is standard output for the image (PNG) and the plan), then the
GPU device is created, and only then is the hair loaded or generated and the frame drawn: a
mistake in a path or a machine without an adapter is one line before any expensive work. A
progress line (``cli.progress``) is drawn on stderr only when it is a terminal, and not with
``--quiet``; when standard output carries the image or the plan, the other messages go to
stderr.

The effect plan (``marschner_wgpu.plan``): ``--explain`` prints it in words and then renders
as usual; ``--plan-json FILE`` writes ``plan.to_json()`` atomically (keys ``lobes``,
``culled`` with effect/reason/bound, ``passes``, ``luts``, ``constants``, …); ``--dry-run``
builds the plan (and does what ``--explain``/``--plan-json`` ask) but renders and writes no
image, and needs no GPU. The plan printed or written is the one the frame is rendered from
(:func:`marschner_wgpu.render.plan_for`: point lights bounded by the hair's box).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

__all__ = ["configure", "run"]


def configure(parser: argparse.ArgumentParser) -> Any:
    """Add the ``render`` arguments; return :func:`run`."""
    from marschner_wgpu.cli import positive_float, positive_int

    parser.add_argument("scene", nargs="?", type=Path, default=None, metavar="SCENE.toml",
                        help="scene file (default: the bundled default scene)")
    parser.add_argument("-o", "--output", default="out.png",
                        help="output image (default out.png): .png, .jpg (no alpha), .bmp, "
                             ".gif, .tif, .webp; '-' writes PNG to standard output; with "
                             "--turntable a .gif or .mp4")
    parser.add_argument("--hdr", default=None, metavar="OUT.npy|OUT.exr",
                        help="also write the linear HDR image (H, W, 4), before exposure: "
                             ".npy (float32) or .exr (OpenEXR half RGBA, needs the [exr] "
                             "extra); not with --turntable")
    parser.add_argument("--set", metavar="SECTION.KEY=VALUE", action="append", default=[],
                        dest="set_items", help="override one scene key (repeatable)")
    parser.add_argument("--turntable", type=positive_int, default=None, metavar="N",
                        help="render N frames around the target and write an animation")
    parser.add_argument("--fps", type=positive_float, default=20.0,
                        help="frames per second of a turntable (default 20)")
    parser.add_argument("--luts", type=Path, default=None, metavar="LUTS.npz",
                        help="render with these LUTs (a `marschner-wgpu bake` file) instead of "
                             "baking; other material parameters than the scene's warn once")
    parser.add_argument("--explain", action="store_true",
                        help="print the effect plan in words (and a USD hair file's units and "
                             "up axis), then render (unless --dry-run)")
    parser.add_argument("--plan-json", default=None, metavar="PLAN.json",
                        help="write the effect plan as JSON (atomically; '-': standard output)")
    parser.add_argument("--dry-run", action="store_true",
                        help="build the effect plan only: no render, no image, no GPU (the "
                             "outputs are still checked)")
    parser.add_argument("-q", "--quiet", action="store_true",
                        help="no progress line and no 'wrote …' lines (errors still print)")
    return run


def _check_outputs(args: argparse.Namespace) -> tuple[Any, Any, Any]:
    """The checked (image, hdr, plan) outputs, or ``None`` each: everything about the paths
    that can fail is found here, before the GPU is asked for (``files.check_output``)."""
    from marschner_wgpu.errors import UsageError
    from marschner_wgpu.files import check_output

    if args.turntable is not None and args.hdr is not None:
        raise UsageError("--hdr is not available with --turntable")
    kind = "image" if args.turntable is None else "animation"
    if kind == "animation" and args.output != "-" and \
            Path(args.output).suffix.lower() not in (".gif", ".mp4"):
        raise UsageError(f"--turntable writes a .gif or .mp4, got {args.output!r}")
    image = check_output(args.output, kind, what="-o", stdout=True)
    hdr = None if args.hdr is None else check_output(args.hdr, "hdr", what="--hdr",
                                                     stdout=True)
    plan = None if args.plan_json is None else check_output(args.plan_json, "text",
                                                            what="--plan-json", stdout=True)
    if image.is_stdout and plan is not None and plan.is_stdout and not args.dry_run:
        raise UsageError("-o - and --plan-json - both name standard output: give one of "
                         "them a file name")
    return image, hdr, plan


def run(args: argparse.Namespace) -> int:
    from marschner_wgpu.cli import parse_set
    from marschner_wgpu.cli.progress import Progress
    from marschner_wgpu.scene import default_scene_path, load_scene

    for item in args.set_items:
        parse_set(item)  # "--set expects key=value" before anything else
    source = args.scene if args.scene is not None else default_scene_path()
    scene = load_scene(source, overrides=args.set_items or None, overrides_label="--set")
    image_out, hdr_out, plan_out = _check_outputs(args)
    luts = None
    if args.luts is not None:  # a missing or malformed file: one line before the GPU
        from marschner_wgpu.lut import load_luts

        luts = load_luts(args.luts)
    # Messages go to stderr when standard output carries an image or the plan.
    to_stdout = (image_out.is_stdout and not args.dry_run) or \
        (plan_out is not None and plan_out.is_stdout)
    info = sys.stderr if to_stdout else sys.stdout

    def say(text: str) -> None:
        if not args.quiet:
            print(text, file=info)

    from marschner_wgpu.render import plan_for

    if args.dry_run:
        from marschner_wgpu.plan.drawn import lod_hair_model

        renderer = None
        model, _ = lod_hair_model(scene, scene.hair_model)  # what the renderer draws
    else:
        from marschner_wgpu import gpu
        from marschner_wgpu.render import Renderer

        gpu.get_device()  # no usable adapter: one line now, before the hair is made
        renderer = Renderer(luts=luts)
        with Progress("render", enabled=not args.quiet) as bar:
            bar.stage("loading hair")
            model = renderer.load_hair(scene)
    plan = plan_for(scene, model)  # camera-independent: one plan for every turntable frame
    if args.explain:
        print(plan.explain(), file=info)
        if scene.hair.from_file:
            from marschner_wgpu.hair.usd import is_usd_path, usd_stage_info

            if is_usd_path(scene.hair.file):
                print(usd_stage_info(scene.hair.file, scene.hair.prim, scene.hair.time)
                      .describe(), file=info)
    if plan_out is not None:
        plan_out.write(plan.to_json() + "\n")
        if not plan_out.is_stdout:
            say(f"wrote {plan_out.name}")
    if renderer is None:
        say("dry run: nothing rendered")
        return 0

    r = scene.render
    if args.turntable is None:
        with Progress("render", enabled=not args.quiet) as bar:
            bar.stage(f"rendering {r.width}×{r.height}")
            result = renderer.render_hair(model, scene, hdr=hdr_out is not None, plan=plan)
            bar.stage(f"writing {image_out.name}")
            image_out.write(result.image)
            if hdr_out is not None:
                bar.stage(f"writing {hdr_out.name}")
                hdr_out.write(result.hdr)
        if not image_out.is_stdout:
            say(f"wrote {image_out.name} ({r.width}×{r.height}, "
                f"{result.timings['total']:.0f} ms)")
        if hdr_out is not None:
            say(f"wrote {hdr_out.name}")
        return 0

    import dataclasses

    from marschner_wgpu.scene.camera import turntable_eyes

    n = args.turntable
    cam = scene.camera
    frames = []
    with Progress("render", total=n, enabled=not args.quiet) as bar:
        for i, eye in enumerate(turntable_eyes(cam.eye, cam.target, cam.up, n)):
            bar.update(i)
            frame_scene = scene.replace(camera=dataclasses.replace(cam, eye=eye))
            frames.append(renderer.render_hair(model, frame_scene, hdr=False, plan=plan)
                          .image[..., :3])
        bar.update(n)
    image_out.write(frames, fps=args.fps)
    say(f"wrote {image_out.name} ({n} frames)")
    return 0
