"""The package's WGSL files, and their composition by concatenation.

Every file under ``wgsl/`` is plain WGSL that a WebGPU app can paste in. Its first line says
what must precede it, ``// requires: mw_constants.wgsl, mw_math.wgsl`` (possibly empty); this
module follows those headers: :func:`source` returns a file with everything it needs in front,
each required file once, dependencies before dependents, in the order the headers list them.

The files live in this package folder (``marschner_wgpu/wgsl/``, package data of the wheel)
and are read with :mod:`importlib.resources`, the same in a checkout and an installed wheel.

Examples
--------
>>> requirements("mw_math.wgsl")
['mw_constants.wgsl']
>>> source("mw_math.wgsl").startswith("// ---- mw_constants.wgsl")
True
"""

from __future__ import annotations

import functools
import importlib.resources
import re
from importlib.resources.abc import Traversable

__all__ = ["direct_requirements", "list_files", "read", "requirements", "source"]

_REQUIRES = re.compile(r"^//\s*requires:(.*)$")


def _root() -> Traversable:
    """The package folder that holds the ``.wgsl`` files (this folder; one lookup root)."""
    return importlib.resources.files(__name__)


def list_files() -> list[str]:
    """Names of every ``.wgsl`` file, sorted."""
    return sorted(p.name for p in _root().iterdir() if p.name.endswith(".wgsl"))


@functools.cache
def read(name: str) -> str:
    """The text of one file, exactly as stored (no requirements)."""
    path = _root() / name
    if not name.endswith(".wgsl") or "/" in name or not path.is_file():
        raise FileNotFoundError(f"no WGSL file {name!r}: expected one of {list_files()}")
    return path.read_text(encoding="utf-8")


def direct_requirements(name: str) -> list[str]:
    """The files named on ``name``'s ``// requires:`` line (its first line), in order."""
    first = read(name).split("\n", 1)[0]
    m = _REQUIRES.match(first.strip())
    if m is None:
        raise ValueError(f"{name}: the first line must be '// requires: a.wgsl, ...' (may be "
                         f"empty), found {first!r}")
    return [r.strip() for r in m.group(1).split(",") if r.strip()]


def requirements(name: str) -> list[str]:
    """Every file that must precede ``name``, recursively, each once, dependencies first.

    Raises ``ValueError`` on a cycle and ``FileNotFoundError`` on a missing file.
    """
    order: list[str] = []

    def visit(n: str, stack: tuple[str, ...]) -> None:
        if n in stack:
            raise ValueError(f"WGSL requirement cycle: {' -> '.join(stack + (n,))}")
        if n in order:
            return
        for r in direct_requirements(n):
            visit(r, stack + (n,))
        order.append(n)

    visit(name, ())
    return order[:-1]


def source(name: str, with_requirements: bool = True) -> str:
    """WGSL source of ``name``, by default preceded by all its requirements (each with a
    ``// ---- <file> ----`` banner line), ready for ``create_shader_module``."""
    names = [*requirements(name), name] if with_requirements else [name]
    return "\n".join(f"// ---- {n} ----\n{read(n)}" for n in names)
