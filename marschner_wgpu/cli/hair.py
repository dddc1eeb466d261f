"""``marschner-wgpu hair``: hair files between formats, and what a file holds.

::

    marschner-wgpu hair convert IN OUT [--prim /PATH] [--time T]
    marschner-wgpu hair info FILE [--prim /PATH] [--time T]

``convert`` reads ``IN`` (a Cem Yuksel ``.hair`` file or a USD stage ``.usd``/``.usda``/
``.usdc``/``.usdz``) with ``HairModel.load`` and writes ``OUT`` with ``HairModel.save``
(``.hair``, or one linear ``BasisCurves`` prim in ``.usda``/``.usdc``/``.usd``), atomically.
``--prim`` and ``--time`` choose what a USD input gives (``docs/usd.md``). ``info`` prints the
strand and point counts, the bounds, which per-point arrays the file holds and, for a USD
stage, its prims, ``metersPerUnit`` and up axis. The output's suffix and folder, and the
``[usd]`` extra where a USD file is involved, are checked before anything is read. Cheap to
import: the hair package is imported inside the runners.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

__all__ = ["configure"]

#: Suffixes ``convert`` writes (a ``.usdz`` package is read, not written).
WRITTEN = (".hair", ".usda", ".usdc", ".usd")


def configure(parser: argparse.ArgumentParser) -> Any:
    """Add the ``hair convert`` and ``hair info`` subcommands; return the runner."""
    sub = parser.add_subparsers(dest="hair_command", metavar="ACTION", required=True)
    conv = sub.add_parser("convert", help="convert between HAIR and USD",
                          description="convert a hair file between HAIR and USD BasisCurves")
    conv.add_argument("input", type=Path, metavar="IN", help="a .hair, .usd, .usda, .usdc or "
                      ".usdz file")
    conv.add_argument("output", type=Path, metavar="OUT", help="a .hair, .usda, .usdc or .usd "
                      "file (replaced atomically)")
    info = sub.add_parser("info", help="print what a hair file holds",
                          description="print the strands, points, bounds and arrays of a hair "
                                      "file (and a USD stage's units and up axis)")
    info.add_argument("input", type=Path, metavar="FILE", help="a .hair or USD file")
    for p in (conv, info):
        p.add_argument("--prim", default=None, metavar="/PATH",
                       help="USD input: the one BasisCurves prim to read (default: every one)")
        p.add_argument("--time", type=float, default=None, metavar="T",
                       help="USD input: the time code of time-sampled points (default: the "
                            "default value, else the first sample)")
    return run


def _check_output(path: Path) -> None:
    from marschner_wgpu.errors import UsageError

    if str(path) == "-":
        raise UsageError("hair convert: OUT cannot be standard output; give a file name")
    if path.suffix.lower() not in WRITTEN:
        raise UsageError(f"hair convert: OUT {str(path)!r}: expected a "
                         f"{', '.join(WRITTEN)} file")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise UsageError(f"hair convert: OUT {str(path)!r}: the folder {str(folder)!r} does "
                         "not exist")
    if path.is_dir():
        raise UsageError(f"hair convert: OUT {str(path)!r} is a folder; expected a file name")


def _load(args: argparse.Namespace, *paths: Path) -> Any:
    from marschner_wgpu.errors import UsageError
    from marschner_wgpu.extras import require
    from marschner_wgpu.hair import HairModel, is_usd_path

    for p in paths:
        if is_usd_path(p):
            require("pxr", f"the USD file {p}")
    if not is_usd_path(args.input) and (args.prim is not None or args.time is not None):
        raise UsageError("--prim and --time apply to a USD input only")
    return HairModel.load(args.input, prim=args.prim, time=args.time)


def run(args: argparse.Namespace) -> int:
    if args.hair_command == "convert":
        _check_output(args.output)
        model = _load(args, args.input, args.output)
        model.save(args.output)
        print(f"wrote {args.output} ({model.n_strands} strands, {model.n_points} points)")
        return 0
    model = _load(args, args.input)
    lo, hi = model.bounds()
    arrays = [name for name in ("thickness", "transparency", "colors")
              if getattr(model, name) is not None]
    print(f"file:       {args.input}")
    print(f"strands:    {model.n_strands}")
    print(f"points:     {model.n_points}")
    print(f"bounds:     {[round(float(x), 6) for x in lo]} .. {[round(float(x), 6) for x in hi]}")
    print(f"per point:  {', '.join(arrays) or '(none: the defaults apply)'}")
    from marschner_wgpu.hair import is_usd_path, usd_stage_info

    if is_usd_path(args.input):
        st = usd_stage_info(args.input, args.prim, args.time)
        print(f"prims:      {', '.join(st.prims)}")
        print(f"units:      metersPerUnit {st.meters_per_unit:g}, upAxis {st.up_axis} "
              "(reported, not applied)")
    return 0
