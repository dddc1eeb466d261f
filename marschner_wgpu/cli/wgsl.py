"""``marschner-wgpu wgsl NAME``: print a composed, ready-to-paste WGSL module.

The module is ``NAME`` preceded by everything its ``// requires:`` header names, recursively,
each file once, dependencies first (``marschner_wgpu.wgsl.source``). ``--list`` prints the
files with their requirements.
"""

from __future__ import annotations

import argparse
import sys

from marschner_wgpu import wgsl
from marschner_wgpu.errors import UsageError


def configure(parser: argparse.ArgumentParser):
    parser.add_argument("name", nargs="?", help="a file of wgsl/, e.g. mw_marschner.wgsl")
    parser.add_argument("--no-requirements", action="store_true",
                        help="print the file alone, without what it requires")
    parser.add_argument("--list", action="store_true", help="list the files and their needs")
    parser.add_argument("-o", "--output",
                        help="write to this file instead of stdout ('-': stdout)")

    def run(args: argparse.Namespace) -> int:
        from marschner_wgpu.files import check_output

        out = None if args.output is None else check_output(args.output, "text", what="-o",
                                                            stdout=True)

        if args.list:
            for name in wgsl.list_files():
                reqs = wgsl.requirements(name)
                print(f"{name}: {', '.join(reqs) if reqs else '(none)'}")
            return 0
        if not args.name:
            raise UsageError("wgsl: give a file name (see `marschner-wgpu wgsl --list`)")
        name = args.name if args.name.endswith(".wgsl") else args.name + ".wgsl"
        name = wgsl.canonical_name(name)  # a file's name before the entry_/bind_ renames
        if name not in wgsl.list_files():
            raise UsageError(f"wgsl: no file {name!r}: expected one of "
                             f"{', '.join(wgsl.list_files())}")
        text = wgsl.source(name, with_requirements=not args.no_requirements)
        if out is None or out.is_stdout:
            sys.stdout.write(text)
        else:
            out.write(text)
            print(f"wrote {out.name}", file=sys.stderr)
        return 0

    return run
