"""The package's WGSL files, and their composition by concatenation.

Every file under ``wgsl/`` is plain WGSL that a WebGPU app can paste in. Its first line says
what must precede it, ``// requires: mw_constants.wgsl, mw_math.wgsl`` (possibly empty); this
module follows those headers: :func:`source` returns a file with everything it needs in front,
each required file once, dependencies before dependents, in the order the headers list them.

Three kinds of file, told apart by the name (:func:`kind`):

- ``mw_*.wgsl`` — **library**: types, ``const``s and functions only; no bindings, entry points
  or ``override``s. Requires only library files.
- ``bind_*.wgsl`` — **bindings**: the ``@group``/``@binding`` declarations, ``override``s and
  helpers shared by several entry files. Requires library and bind files.
- ``entry_*.wgsl`` — **entry**: the ``@vertex``/``@fragment``/``@compute`` entry points of
  one pipeline (with any bindings of its own). Requires library and bind files, never another
  entry file.

Files renamed when the kinds got their prefixes are listed in :data:`RENAMED`; every function
here accepts an old name as its new one, silently (no warning), so scripts that name
``hair_lines.wgsl`` keep working. New code should use the new names.

The files live in this package folder (``marschner_wgpu/wgsl/``, package data of the wheel)
and are read with :mod:`importlib.resources`, the same in a checkout and an installed wheel.

Examples
--------
>>> requirements("mw_math.wgsl")
['mw_constants.wgsl']
>>> source("mw_math.wgsl").startswith("// ---- mw_constants.wgsl")
True
>>> kind("entry_hair_lines.wgsl"), kind("bind_hair.wgsl"), kind("mw_lut.wgsl")
('entry', 'bindings', 'library')
>>> canonical_name("hair_lines.wgsl")
'entry_hair_lines.wgsl'
"""

from __future__ import annotations

import functools
import importlib.resources
import re
from importlib.resources.abc import Traversable
from typing import Literal

__all__ = ["KINDS", "RENAMED", "canonical_name", "direct_requirements", "kind", "list_files",
           "read", "requirements", "source"]

_REQUIRES = re.compile(r"^//\s*requires:(.*)$")

#: Old file name → new name (issue 12: the file kinds got name prefixes). Accepted by every
#: function of this module, without a warning.
RENAMED: dict[str, str] = {
    "bake_common.wgsl": "bind_bake.wgsl",
    "bake_m.wgsl": "entry_bake_m.wgsl",
    "bake_n.wgsl": "entry_bake_n.wgsl",
    "hair_lines.wgsl": "entry_hair_lines.wgsl",
    "hair_oit.wgsl": "entry_hair_oit.wgsl",
    "head_mesh.wgsl": "entry_head_mesh.wgsl",
    "oit_composite.wgsl": "entry_oit_composite.wgsl",
    "shadow_deep.wgsl": "entry_shadow_deep.wgsl",
    "shadow_opacity.wgsl": "entry_shadow_opacity.wgsl",
    "tonemap.wgsl": "entry_tonemap.wgsl",
}

Kind = Literal["library", "bindings", "entry"]
#: File-name prefix → kind, lowest kind first (a file may require only its own kind or lower
#: ones; an entry file requires no other entry file).
KINDS: dict[str, Kind] = {"mw_": "library", "bind_": "bindings", "entry_": "entry"}


def canonical_name(name: str) -> str:
    """``name``, or its new name when it is an old one (:data:`RENAMED`)."""
    return RENAMED.get(name, name)


def kind(name: str) -> Kind:
    """``"library"``, ``"bindings"`` or ``"entry"``, from the file name's prefix (``mw_``,
    ``bind_``, ``entry_``; an old name of :data:`RENAMED` is first mapped to its new one).

    Raises ``ValueError`` for a name with none of the prefixes."""
    new = canonical_name(name)
    for prefix, k in KINDS.items():
        if new.startswith(prefix):
            return k
    raise ValueError(f"{name!r}: a WGSL file name starts with one of {', '.join(KINDS)} "
                     f"(library, bindings, entry)")


def _root() -> Traversable:
    """The package folder that holds the ``.wgsl`` files (this folder; one lookup root)."""
    return importlib.resources.files(__name__)


def list_files() -> list[str]:
    """Names of every ``.wgsl`` file, sorted."""
    return sorted(p.name for p in _root().iterdir() if p.name.endswith(".wgsl"))


@functools.cache
def read(name: str) -> str:
    """The text of one file, exactly as stored (no requirements)."""
    name = canonical_name(name)
    path = _root() / name
    if not name.endswith(".wgsl") or "/" in name or not path.is_file():
        raise FileNotFoundError(f"no WGSL file {name!r}: expected one of {list_files()}")
    return path.read_text(encoding="utf-8")


def direct_requirements(name: str) -> list[str]:
    """The files named on ``name``'s ``// requires:`` line (its first line), in order."""
    name = canonical_name(name)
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
    name = canonical_name(name)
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
    ``// ---- <file> ----`` banner line), ready for ``create_shader_module``.

    Assembled once per name (the files are read once, :func:`read`): every pass looks its
    pipeline up by this text at every frame."""
    return _assembled(canonical_name(name), with_requirements)


@functools.cache
def _assembled(name: str, with_requirements: bool) -> str:
    names = [*requirements(name), name] if with_requirements else [name]
    return "\n".join(f"// ---- {n} ----\n{read(n)}" for n in names)
