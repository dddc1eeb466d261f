"""``marschner-wgpu render``: render a scene to a PNG (and optionally its HDR image to .npy),
or a turntable of N frames to a GIF/MP4.

::

    marschner-wgpu render [SCENE.toml] -o out.png [--hdr out.npy] [--set section.key=value ...]
                          [--turntable N] [--explain] [--plan-json PLAN.json] [--dry-run]

No scene: the bundled ``assets/scenes/default.toml``. ``--set`` values are TOML values
(``render.width=256``, ``camera.eye=[0, 0.3, 4]``) or bare strings (``render.shading=lut``),
applied as ``scene.load_scene`` overrides. ``--turntable N`` rotates the eye about the camera's
up axis through the target in N equal steps and writes the frames with imageio (a GIF, or an
MP4 when the output ends in ``.mp4`` and imageio has a video plugin), with a progress bar on
stderr. Cheap to import: wgpu and the renderer are imported inside ``run``.

The effect plan (``marschner_wgpu.plan``): ``--explain`` prints it in words and then renders
as usual; ``--plan-json FILE`` writes ``plan.to_json()`` atomically (keys ``lobes``,
``culled`` with effect/reason/bound, ``passes``, ``luts``, ``constants``, …); ``--dry-run``
builds the plan (and does what ``--explain``/``--plan-json`` ask) but renders and writes no
image, and needs no GPU. The plan printed or written is the one the frame is rendered from
(:func:`marschner_wgpu.render.plan_for`: point lights bounded by the hair's box).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

__all__ = ["configure", "run", "turntable_eyes"]


def configure(parser: argparse.ArgumentParser) -> Any:
    """Add the ``render`` arguments; return :func:`run`."""
    parser.add_argument("scene", nargs="?", type=Path, default=None, metavar="SCENE.toml",
                        help="scene file (default: the bundled default scene)")
    parser.add_argument("-o", "--output", type=Path, default=Path("out.png"),
                        help="output image (default out.png); with --turntable a .gif or .mp4")
    parser.add_argument("--hdr", type=Path, default=None, metavar="OUT.npy",
                        help="also write the linear HDR image (H, W, 4) float32, before "
                             "exposure, as .npy (not with --turntable)")
    parser.add_argument("--set", metavar="SECTION.KEY=VALUE", action="append", default=[],
                        dest="set_items", help="override one scene key (repeatable)")
    parser.add_argument("--turntable", type=int, default=None, metavar="N",
                        help="render N frames around the target and write an animation")
    parser.add_argument("--fps", type=float, default=20.0,
                        help="frames per second of a turntable (default 20)")
    parser.add_argument("--explain", action="store_true",
                        help="print the effect plan in words, then render (unless --dry-run)")
    parser.add_argument("--plan-json", type=Path, default=None, metavar="PLAN.json",
                        help="write the effect plan as JSON (atomically)")
    parser.add_argument("--dry-run", action="store_true",
                        help="build the effect plan only: no render, no image, no GPU")
    return run


def turntable_eyes(eye: Any, target: Any, up: Any, n: int) -> list[tuple[float, float, float]]:
    """N eye positions: ``eye`` rotated about the axis ``up`` through ``target`` by 2πk/N
    (Rodrigues' rotation), k = 0 … N − 1."""
    import numpy as np

    e = np.asarray(eye, dtype=np.float64)
    t = np.asarray(target, dtype=np.float64)
    k = np.asarray(up, dtype=np.float64)
    k = k / np.linalg.norm(k)
    v = e - t
    out = []
    for i in range(n):
        a = 2.0 * math.pi * i / n
        c, s = math.cos(a), math.sin(a)
        with np.errstate(under="ignore"):
            r = v * c + np.cross(k, v) * s + k * float(np.dot(k, v)) * (1.0 - c)
        out.append(tuple(float(x) for x in t + r))
    return out


def _progress(i: int, n: int) -> None:
    width = 30
    done = int(width * i / n)
    sys.stderr.write(f"\rrender [{'#' * done}{'.' * (width - done)}] {i}/{n}")
    if i == n:
        sys.stderr.write("\n")
    sys.stderr.flush()


def run(args: argparse.Namespace) -> int:
    from marschner_wgpu.cli import UsageError, parse_set
    from marschner_wgpu.render import Renderer, plan_for, scene_hair_model
    from marschner_wgpu.scene import default_scene_path, load_scene

    overrides = dict(parse_set(item) for item in args.set_items)
    source = args.scene if args.scene is not None else default_scene_path()
    scene = load_scene(source, overrides=overrides or None)
    out: Path = args.output
    if not out.parent.is_dir():
        raise UsageError(f"output folder {str(out.parent)!r} does not exist")
    if args.plan_json is not None and not args.plan_json.parent.is_dir():
        raise UsageError(f"--plan-json folder {str(args.plan_json.parent)!r} does not exist")
    renderer = None if args.dry_run else Renderer()
    model = scene_hair_model(scene) if renderer is None else renderer.load_hair(scene)
    plan = plan_for(scene, model)  # camera-independent: one plan for every turntable frame
    if args.explain:
        print(plan.explain())
    if args.plan_json is not None:
        from marschner_wgpu.files import write_text_atomic

        write_text_atomic(args.plan_json, plan.to_json() + "\n")
        print(f"wrote {args.plan_json}")
    if renderer is None:
        print("dry run: nothing rendered")
        return 0

    if args.turntable is None:
        result = renderer.render_hair(model, scene, hdr=args.hdr is not None, plan=plan)
        result.save(out)
        print(f"wrote {out} ({scene.render.width}×{scene.render.height}, "
              f"{result.timings['total']:.0f} ms)")
        if args.hdr is not None:
            result.save_hdr(args.hdr)
            print(f"wrote {args.hdr}")
        return 0

    n = args.turntable
    if n < 1:
        raise UsageError(f"--turntable expects a positive number of frames, got {n}")
    if args.hdr is not None:
        raise UsageError("--hdr is not available with --turntable")
    if out.suffix.lower() not in (".gif", ".mp4"):
        raise UsageError(f"--turntable writes a .gif or .mp4, got {str(out)!r}")
    import dataclasses

    import imageio.v3 as iio

    from marschner_wgpu.files import atomic_write

    cam = scene.camera
    frames = []
    for i, eye in enumerate(turntable_eyes(cam.eye, cam.target, cam.up, n)):
        _progress(i, n)
        frame_scene = scene.replace(camera=dataclasses.replace(cam, eye=eye))
        frames.append(renderer.render_hair(model, frame_scene, hdr=False, plan=plan)
                      .image[..., :3])
    _progress(n, n)
    with atomic_write(out) as tmp:
        if out.suffix.lower() == ".gif":
            iio.imwrite(tmp, frames, extension=".gif", duration=1000.0 / args.fps, loop=0)
        else:
            try:
                iio.imwrite(tmp, frames, extension=".mp4", fps=args.fps)
            except Exception as e:  # no ffmpeg/pyav plugin
                raise UsageError(f"cannot write {out}: imageio has no MP4 writer here "
                                 f"({' '.join(str(e).split())}); use a .gif name") from None
    print(f"wrote {out} ({n} frames)")
    return 0
