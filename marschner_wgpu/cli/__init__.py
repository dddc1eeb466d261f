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
import os
import sys
import warnings
from collections.abc import Callable, Sequence
from typing import Any

from marschner_wgpu.cli.args import (
    add_params_arguments,
    params_from_args,
    parse_set,
    positive_float,
    positive_int,
)
from marschner_wgpu.errors import MarschnerError, MarschnerWarning, UsageError

__all__ = ["SUBCOMMANDS", "UsageError", "add_params_arguments", "build_parser", "main",
           "params_from_args", "parse_set", "positive_float", "positive_int"]

PROG = "marschner-wgpu"

#: (name, one-line help, "module:configure"). ``configure(parser)`` returns ``run(args)``.
SUBCOMMANDS: list[tuple[str, str, str]] = [
    ("info", "print the wgpu adapter, features and limits in use",
     "marschner_wgpu.cli.info:configure"),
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
    ("cache", "report on (info) or empty (clear) the persistent cache of bakes and bounds",
     "marschner_wgpu.cli.cache:configure"),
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

