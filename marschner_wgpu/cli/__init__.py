"""The ``marschner-wgpu`` command line.

Subcommands are listed in :data:`SUBCOMMANDS` as ``(name, help, "module:function")``. The
function is called with the subcommand's ``argparse.ArgumentParser``, adds its arguments, and
returns the callable that runs the command: ``run(args) -> int | None``. Adding a subcommand
is one line here plus a module of its own; that module must be cheap to import (import wgpu,
NumPy-heavy code and the like inside ``run``), because every registration is configured on
every invocation.

Every :class:`~marschner_wgpu.errors.MarschnerError` (bad input: parameters, scenes, files,
the command line; no usable device) and ``OSError`` (an output that cannot be written: a folder
in its place, no permission, a full disk) is printed as one line
``marschner-wgpu: error: <message>`` on stderr with exit status 2 and no traceback. Nothing
else is caught: any other exception is a bug and keeps its traceback. Set
``MARSCHNER_WGPU_TRACEBACK=1`` to get the traceback of a user error too. A closed standard
output (``marschner-wgpu wgsl --list | head -1``) ends the command with status 141 and no
message, as a C tool killed by SIGPIPE would.

Outputs are checked before any work (:func:`marschner_wgpu.files.check_output`): folder,
format from the suffix, writer installed. ``-`` is standard output where the output has a
stream form (``render -o -``: PNG bytes; ``--plan-json -``; ``wgsl -o -``) and refused in one
line where it has none (``bake -o -``, a turntable, ``--hdr -``).
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
import sys
import tomllib
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from marschner_wgpu.errors import MarschnerError, MarschnerWarning, ParamsError, UsageError

__all__ = ["SUBCOMMANDS", "UsageError", "build_parser", "main", "params_from_args",
           "parse_set", "positive_float", "positive_int"]

PROG = "marschner-wgpu"

#: (name, one-line help, "module:configure"). ``configure(parser)`` returns ``run(args)``.
SUBCOMMANDS: list[tuple[str, str, str]] = [
    ("info", "print the wgpu adapter, features and limits in use", "marschner_wgpu.cli:_info"),
    ("bake", "bake the M and N lookup textures to a .npz (+ preview PNGs)",
     "marschner_wgpu.cli.bake:configure"),
    ("render", "render a scene to a PNG (or a turntable GIF)",
     "marschner_wgpu.cli.render:configure"),
    ("bench", "run a benchmark and print its table (bake, render, effects, shadows, accuracy, "
     "furnace)",
     "marschner_wgpu.cli.bench:configure"),
    ("reference", "path-trace a scene with Mitsuba 3 (a reference; needs [reference])",
     "marschner_wgpu.cli.reference:configure"),
    ("compare", "compare two renders (PNG, .npy, .exr): means, ratios, FLIP",
     "marschner_wgpu.cli.compare:configure"),
    ("wgsl", "print a composed, ready-to-paste WGSL module",
     "marschner_wgpu.cli.wgsl:configure"),
    ("hair", "convert hair files between HAIR and USD, or print what one holds",
     "marschner_wgpu.cli.hair:configure"),
]

Runner = Callable[[argparse.Namespace], "int | None"]


def _resolve(target: str) -> Callable[[argparse.ArgumentParser], Runner]:
    module_name, _, func = target.partition(":")
    return getattr(importlib.import_module(module_name), func)


def build_parser() -> argparse.ArgumentParser:
    """The full parser, every registered subcommand configured."""
    from marschner_wgpu import __version__

    parser = argparse.ArgumentParser(
        prog=PROG, description="Marschner (2003) hair shading on WebGPU (wgpu-py).")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, help_text, target in SUBCOMMANDS:
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.set_defaults(_run=_resolve(target)(p))
    return parser


def _one_line(err: BaseException) -> str:
    if isinstance(err, OSError) and err.strerror:  # "path: Permission denied", no "[Errno 13]"
        where = f"{err.filename}: " if err.filename is not None else ""
        return " ".join(f"{where}{err.strerror}".split())
    return " ".join(str(err).split()) or type(err).__name__


#: Exit status when standard output is closed early (``marschner-wgpu wgsl --list | head -1``):
#: 128 + SIGPIPE, what a C tool killed by the signal reports, so ``set -o pipefail`` sees it.
EXIT_BROKEN_PIPE = 141


def _silence_stdout() -> None:
    """Point standard output at /dev/null so that the interpreter's final flush cannot fail
    again (the recipe of the Python docs, "Note on SIGPIPE")."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):  # no real descriptor (pytest's capture)
        pass


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; return the exit status (0 ok, 2 user error, 130 interrupted, 141 standard
    output closed early).

    Only user errors (``MarschnerError``, ``OSError``) become the one-line message; any other
    exception propagates with its traceback. A reader that stops reading (``| head -1``) ends
    the command quietly: no message, status :data:`EXIT_BROKEN_PIPE`.
    """
    args = build_parser().parse_args(argv)
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            status = args._run(args)
        sys.stdout.flush()  # a closed pipe shows here, not in the interpreter's exit
    except BrokenPipeError:
        _silence_stdout()
        return EXIT_BROKEN_PIPE
    except (MarschnerError, OSError) as e:
        if os.environ.get("MARSCHNER_WGPU_TRACEBACK") == "1":
            raise
        print(f"{PROG}: error: {_one_line(e)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    return int(status or 0)


def _show_warning(message: Warning | str, category: type[Warning], filename: str, lineno: int,
                  file: Any = None, line: str | None = None) -> None:
    """A ``MarschnerWarning`` as one ``marschner-wgpu: warning: ...`` line on stderr; other
    warnings as Python prints them."""
    if issubclass(category, MarschnerWarning):
        print(f"{PROG}: warning: {' '.join(str(message).split())}", file=sys.stderr)
    else:
        sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))


# --- shared argument handling ---------------------------------------------------------------


def parse_set(item: str) -> tuple[str, Any]:
    """Parse one ``--set key=value``: the value is a TOML value, else a plain string.

    Examples
    --------
    >>> parse_set("eta=1.6")
    ('eta', 1.6)
    >>> parse_set("sigma_a=[0.1, 0.2, 0.3]")
    ('sigma_a', [0.1, 0.2, 0.3])
    >>> parse_set("trt=plain")
    ('trt', 'plain')
    """
    key, sep, raw = item.partition("=")
    key = key.strip()
    if not sep or not key:
        raise UsageError(f"--set expects key=value, got {item!r}")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key, value


def add_params_arguments(parser: argparse.ArgumentParser) -> None:
    """``--params FILE.json`` and repeated ``--set key=value`` (for every subcommand that
    takes Marschner parameters)."""
    parser.add_argument("--params", metavar="FILE.json", type=Path,
                        help="MarschnerParams as JSON (default: the [M03] defaults)")
    parser.add_argument("--set", metavar="KEY=VALUE", action="append", default=[],
                        dest="set_items",
                        help="override one parameter; VALUE is a TOML value "
                             "(1.6, [0.2, 0.3, 0.5], \"plain\") or a bare string")


def params_from_args(args: argparse.Namespace) -> Any:
    """The MarschnerParams from ``--params`` then ``--set`` (later ``--set`` wins)."""
    from marschner_wgpu.model.params import MarschnerParams

    base = MarschnerParams()
    if args.params is not None:
        try:
            text = Path(args.params).read_text(encoding="utf-8-sig")  # a BOM is no JSON
        except OSError as e:
            raise ParamsError(f"cannot read --params {args.params}: {e.strerror}") from None
        base = MarschnerParams.from_json(text)
    if not args.set_items:
        return base
    fields = base.to_dict()
    for item in args.set_items:
        key, value = parse_set(item)
        fields[key] = value
    return MarschnerParams.from_dict(fields)


def positive_int(text: str) -> int:
    """argparse type: an integer > 0."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0 (``nan``, ``inf``, 0 and negatives refused)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return value


# --- info -----------------------------------------------------------------------------------


def _info(parser: argparse.ArgumentParser) -> Runner:
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    return _run_info


def _run_info(args: argparse.Namespace) -> int:
    from marschner_wgpu import gpu

    info = gpu.adapter_info()
    if args.json:
        print(json.dumps(info, indent=2, sort_keys=True))
        return 0
    print(f"adapter:    {info['name']}")
    print(f"type:       {info['adapter_type']}")
    print(f"backend:    {info['backend_type']}")
    print(f"driver:     {info['description']}")
    print(f"lavapipe:   {'yes' if info['lavapipe'] else 'no'}")
    print(f"fallback:   {_fallback_text(info)}")
    print(f"wgpu:       {info['wgpu_version']} (wgpu-native {info['wgpu_native_version']})")
    print(f"features:   {', '.join(info['features']) or '(none)'}")
    print("limits used:")
    for key, value in info["limits"].items():
        print(f"  {key:40s} {value}")
    return 0


def _fallback_text(info: dict[str, Any]) -> str:
    if not info.get("fallback"):
        return "no"
    if info.get("lavapipe"):
        return "yes (software rasteriser: slow, but the golden images are made on it)"
    return "yes (software rasteriser: slow)"
