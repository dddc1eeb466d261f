"""Host layouts read from the WGSL: structs as NumPy structured dtypes, ``const`` values.

The WGSL struct is the source of truth for a uniform's layout (it is what another app pastes);
Python builds its buffers through the dtype this module derives from it, so the two cannot
drift apart. :func:`struct_dtype` reads ``struct NAME`` from one of the package's WGSL files
(or a file it requires) and lays it out by the WGSL rules [WGSL §14.4 "Memory Layout"]:

======================== ======= ======== ======================================
type                     align   size     dtype field
======================== ======= ======== ======================================
``f32``, ``u32``, ``i32`` 4       4        ``'<f4'``, ``'<u4'``, ``'<i4'``
``vec2<T>``              8       8        ``(T, (2,))``
``vec3<T>``              16      12       ``(T, (3,))``
``vec4<T>``              16      16       ``(T, (4,))``
``matCxR<f32>``, R = 2, 4 align(vecR) C·R·4   ``('<f4', (C·R,))``, column-major
``array<E, N>``          align(E) N·stride ``(E, (N,))``, stride = roundUp(align(E), size(E))
struct                   max      roundUp  nested dtype (itemsize = the struct's size)
======================== ======= ======== ======================================

A member's offset is the previous member's end rounded up to the member's alignment
(``@align(n)`` and ``@size(n)`` are honoured); a struct's size is its end rounded up to its
alignment. Offsets are the same in every address space; the *uniform* address space only adds
constraints [WGSL §14.4.4]: an array's stride, and the alignment of a struct- or array-typed
member, must be multiples of 16, and a struct-typed member must be followed by
roundUp(16, size) bytes. A struct that breaks them is rejected here (naga rejects it too, and
a Tint with the ``uniform_buffer_standard_layout`` extension would lay it out *without*
padding, so no padded dtype would be right for both); ``address_space="storage"`` skips them.

Array sizes may name a ``const`` (``array<MwLight, MW_MAX_LIGHTS>``); :func:`const_value`
reads such a constant for Python (``const MW_MAX_LIGHTS: u32 = 8u;`` gives ``8``). Both search
the named file and, recursively, the files its ``// requires:`` header names. Results are
cached (the files are package data and do not change while a process runs).

Not supported, with an error that says so: ``f16`` and ``bool`` (not used in host-shared
structs here), ``matCx3`` and arrays whose elements carry padding (``array<vec3f, N>``: a
NumPy subarray cannot hold the 4 padding bytes per element; use ``vec4f``), runtime-sized
arrays, and ``const`` values that are expressions rather than literals.

Examples
--------
>>> dt = struct_dtype("MwLight", "mw_hair_shading.wgsl")
>>> dt.names
('vector', 'kind', 'radiance', '_pad0')
>>> [dt.fields[n][1] for n in dt.names], dt.itemsize
([0, 12, 16, 28], 32)
>>> const_value("MW_MAX_LIGHTS", "mw_hair_shading.wgsl")
8
>>> dt = parse_struct_dtype("struct S { a: f32, b: vec3f, c: f32 }", "S")
>>> [dt.fields[n][1] for n in dt.names], dt.itemsize     # vec3f aligns to 16
([0, 16, 28], 32)

References
----------
[WGSL] W3C, "WebGPU Shading Language", §14.4 Memory Layout (alignment and size, structure
member layout, address space layout constraints). https://www.w3.org/TR/WGSL/#memory-layouts
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass
from typing import Literal

import numpy as np

from marschner_wgpu.errors import ArgumentError

__all__ = [
    "WgslLayoutError",
    "const_value",
    "parse_const_value",
    "parse_struct_dtype",
    "struct_dtype",
]

AddressSpace = Literal["uniform", "storage"]

_SCALARS = {"f32": "<f4", "u32": "<u4", "i32": "<i4"}
_VEC_SUFFIX = {"f": "f32", "u": "u32", "i": "i32"}
_VEC_ALIGN = {2: 8, 3: 16, 4: 16}
_UNIFORM_ALIGN = 16


class WgslLayoutError(ArgumentError):
    """A struct or constant is missing from the WGSL, or cannot be turned into a NumPy layout
    (the message names the struct or constant, the file and what was found)."""


# ---- parsing ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class _Decl:
    kind: str    # "struct", "const", "override", "alias"
    name: str
    where: str   # file name (or "<source>") for messages
    body: str    # struct: text between the braces; const/override: "type = expr"; alias: type


@dataclass(frozen=True)
class _Layout:
    align: int
    size: int
    dtype: np.dtype
    kind: str    # "scalar", "vector", "matrix", "array", "struct"


#: What ends or starts a comment (``_strip_comments`` scans from one to the next).
_COMMENT_MARK = re.compile(r"//|/\*|\*/")


def _strip_comments(text: str) -> str:
    """``text`` without ``//`` line comments and (nested) ``/* */`` block comments.

    Jumps from one comment mark to the next (a per-character loop took a quarter of a tiny
    render's start-up, issue 22); the same result as reading ``text`` a character at a time
    (``tests/wgsl/test_layout_comments.py``)."""
    out, pos, depth, n = [], 0, 0, len(text)
    while pos < n:
        m = _COMMENT_MARK.search(text, pos)
        if m is None:
            if depth == 0:
                out.append(text[pos:])
            break
        k, mark = m.start(), m.group()
        if depth == 0:
            out.append(text[pos:k])
        if depth == 0 and mark == "//":
            j = text.find("\n", k)
            pos = n if j < 0 else j
        elif mark == "/*":
            depth, pos = depth + 1, k + 2
        elif depth and mark == "*/":
            depth, pos = depth - 1, k + 2
            out.append(" ")
        else:  # "*/" outside a comment is text; "//" inside one is nothing: one character on
            if depth == 0:
                out.append(text[k])
            pos = k + 1
    return "".join(out)


def _brace_depth(text: str) -> np.ndarray:
    """Brace depth after each character of ``text`` (``{`` +1, ``}`` −1), as an array."""
    codes = np.frombuffer(text.encode("utf-32-le"), dtype=np.uint32)
    return np.cumsum((codes == ord("{")).astype(np.int64) - (codes == ord("}")))


_DECL = re.compile(r"\b(struct|const|override|alias)\s+([A-Za-z_]\w*)")


def _declarations(parts: list[tuple[str, str]]) -> dict[str, _Decl]:
    """Module-scope ``struct``/``const``/``override``/``alias`` declarations of the
    concatenated ``(where, text)`` parts, by name."""
    decls: dict[str, _Decl] = {}
    for where, raw in parts:
        text = _strip_comments(raw)
        depth = _brace_depth(text)
        for m in _DECL.finditer(text):
            if m.start() > 0 and depth[m.start() - 1] != 0:
                continue  # inside a function or struct body
            kind, name, rest = m.group(1), m.group(2), m.end()
            if kind == "struct":
                close = text.find("}", rest)
                open_ = text.find("{", rest)
                if open_ < 0 or close < 0:
                    raise WgslLayoutError(f"{where}: struct {name} has no {{ ... }} body")
                body = text[open_ + 1:close]
            else:
                end = text.find(";", rest)
                if end < 0:
                    raise WgslLayoutError(f"{where}: {kind} {name} has no terminating ';'")
                body = text[rest:end].strip()
                if kind == "alias":
                    body = body.lstrip("=").strip()
            if name in decls:
                raise WgslLayoutError(f"{name} is declared twice: in {decls[name].where} and "
                                      f"in {where}")
            decls[name] = _Decl(kind, name, where, body)
    return decls


def _split_top(text: str, sep: str = ",") -> list[str]:
    """``text`` split at ``sep`` outside ``<>`` and ``()``; empty pieces dropped."""
    pieces, depth, start = [], 0, 0
    for i, c in enumerate(text):
        if c in "<(":
            depth += 1
        elif c in ">)":
            depth -= 1
        elif c == sep and depth == 0:
            pieces.append(text[start:i])
            start = i + 1
    pieces.append(text[start:])
    return [p.strip() for p in pieces if p.strip()]


def _template(t: str) -> tuple[str, list[str]]:
    """``'array<vec4f,4>'`` → ``('array', ['vec4f', '4'])``; ``'f32'`` → ``('f32', [])``."""
    m = re.fullmatch(r"(\w+)\s*(?:<(.*)>)?", t.strip(), re.S)
    if m is None:
        raise WgslLayoutError(f"cannot read the type {t!r}")
    return m.group(1), _split_top(m.group(2)) if m.group(2) is not None else []


def _round_up(k: int, n: int) -> int:
    return -(-n // k) * k


# ---- constants -------------------------------------------------------------------------------

_INT = re.compile(r"(-?)\s*(0[xX][0-9a-fA-F]+|0|[1-9][0-9]*)([iu]?)")
_FLOAT = re.compile(r"-?\s*(?:[0-9]+\.[0-9]*|\.[0-9]+|[0-9]+(?=[eE]))(?:[eE][+-]?[0-9]+)?[fh]?"
                    r"|-?\s*[0-9]+[fh]")
_INT_RANGE = {"u32": (0, 2**32 - 1), "i32": (-(2**31), 2**31 - 1)}


def _const(decls: dict[str, _Decl], name: str, where: str, stack: tuple[str, ...] = ()
           ) -> tuple[int | float, str]:
    """(value, type) of the module-scope ``const name``; the type is ``f32``, ``u32``, ``i32``,
    ``abstract-int`` or ``abstract-float`` (an untyped literal, as WGSL keeps it)."""
    d = decls.get(name)
    if d is None or d.kind != "const":
        if d is not None and d.kind == "override":
            raise WgslLayoutError(f"{name} in {d.where} is an `override` (set per pipeline), "
                                  f"not a `const`: it has no fixed value")
        raise WgslLayoutError(f"no module-scope `const {name}` in {where}")
    if name in stack:
        raise WgslLayoutError(f"const {name} ({d.where}) refers to itself: "
                              f"{' -> '.join((*stack, name))}")
    m = re.fullmatch(r"(?::\s*(\w+)\s*)?=\s*(.+)", d.body, re.S)
    if m is None:
        raise WgslLayoutError(f"const {name} in {d.where}: cannot read {d.body!r}")
    declared, expr = m.group(1), m.group(2).strip()
    what = f"const {name} in {d.where}"
    if declared is not None and declared not in _SCALARS:
        raise WgslLayoutError(f"{what}: type {declared} is not supported (expected f32, u32 or "
                              f"i32)")
    if re.fullmatch(r"[A-Za-z_]\w*", expr):  # another constant
        value, concrete = _const(decls, expr, where, (*stack, name))
    elif (im := _INT.fullmatch(expr)) is not None:
        value = int(im.group(2), 0) * (-1 if im.group(1) else 1)
        concrete = {"u": "u32", "i": "i32"}.get(im.group(3), "abstract-int")
    elif _FLOAT.fullmatch(expr) is not None:
        if expr.endswith("h"):
            raise WgslLayoutError(f"{what}: f16 literal {expr!r} is not supported")
        value, concrete = float(expr.rstrip("f").replace(" ", "")), (
            "f32" if expr.endswith("f") else "abstract-float")
    else:
        raise WgslLayoutError(f"{what}: the value {expr!r} is not a literal (expected e.g. 8u, "
                              f"-2i, 1.5 or 1.0e-3f)")
    typ = declared or {"abstract-int": "i32", "abstract-float": "f32"}.get(concrete, concrete)
    ok = (concrete == typ or (concrete == "abstract-int" and typ in _SCALARS)
          or (concrete == "abstract-float" and typ == "f32"))
    if not ok:
        raise WgslLayoutError(f"{what}: the {concrete} value {expr!r} does not convert to {typ}")
    if typ == "f32":
        return float(value), declared or concrete
    lo, hi = _INT_RANGE[typ]
    if not lo <= value <= hi:
        raise WgslLayoutError(f"{what}: {value} is outside the {typ} range [{lo}, {hi}]")
    return int(value), declared or concrete


# ---- layout ----------------------------------------------------------------------------------

class _Context:
    def __init__(self, decls: dict[str, _Decl], where: str, space: str) -> None:
        self.decls, self.where, self.space = decls, where, space
        self.cache: dict[str, _Layout] = {}

    def count(self, text: str, context: str) -> int:
        m = _INT.fullmatch(text)
        if m is not None and not m.group(1):
            n = int(m.group(2), 0)
        elif re.fullmatch(r"[A-Za-z_]\w*", text):
            try:
                value, typ = _const(self.decls, text, self.where)
            except WgslLayoutError as e:
                raise WgslLayoutError(f"{context}: array size {text}: {e}") from None
            if typ in ("f32", "abstract-float"):
                raise WgslLayoutError(f"{context}: array size {text} = {value} is not an integer")
            n = int(value)
        else:
            raise WgslLayoutError(f"{context}: array size {text!r} is not an integer literal or "
                                  f"a const name")
        if n <= 0:
            raise WgslLayoutError(f"{context}: array size {text} = {n} must be positive")
        return n

    def type_layout(self, t: str, context: str, stack: tuple[str, ...]) -> _Layout:
        name, args = _template(t)
        vm = re.fullmatch(r"vec([234])([fuih]?)", name)
        mm = re.fullmatch(r"mat([234])x([234])([fh]?)", name)
        if name in _SCALARS and not args:
            return _Layout(4, 4, np.dtype(_SCALARS[name]), "scalar")
        if name == "atomic" and len(args) == 1 and args[0] in ("u32", "i32"):
            return _Layout(4, 4, np.dtype(_SCALARS[args[0]]), "scalar")
        if vm is not None:
            n = int(vm.group(1))
            elem = _VEC_SUFFIX.get(vm.group(2)) if vm.group(2) else (args[0] if args else None)
            if elem not in _SCALARS or (vm.group(2) and args):
                raise WgslLayoutError(f"{context}: type {t} is not supported (vectors of f32, "
                                      f"u32 or i32 only)")
            return _Layout(_VEC_ALIGN[n], 4 * n, np.dtype((_SCALARS[elem], (n,))), "vector")
        if mm is not None:
            c, r = int(mm.group(1)), int(mm.group(2))
            elem = "f32" if mm.group(3) == "f" else (args[0] if args else None)
            if elem != "f32" or (mm.group(3) and args):
                raise WgslLayoutError(f"{context}: type {t} is not supported (f32 matrices only)")
            if r == 3:
                raise WgslLayoutError(f"{context}: type {t} is not supported: its vec3 columns "
                                      f"carry 4 padding bytes each (use mat{c}x4f)")
            return _Layout(_VEC_ALIGN[r], 4 * c * r, np.dtype(("<f4", (c * r,))), "matrix")
        if name == "array":
            if len(args) != 2:
                raise WgslLayoutError(f"{context}: runtime-sized {t} has no fixed layout "
                                      f"(expected array<T, N>)")
            elem = self.type_layout(args[0], context, stack)
            stride = _round_up(elem.align, elem.size)
            if stride != elem.dtype.itemsize:
                raise WgslLayoutError(f"{context}: type {t} is not supported: each {args[0]} "
                                      f"element carries {stride - elem.size} padding bytes "
                                      f"(use a 16-byte element such as vec4f)")
            if self.space == "uniform" and stride % _UNIFORM_ALIGN:
                raise WgslLayoutError(f"{context}: {t} has a stride of {stride} bytes; in the "
                                      f"uniform address space it must be a multiple of 16 "
                                      f"(use array<vec4f, N> or a 16-byte struct)")
            n = self.count(args[1], context)
            sub = elem.dtype.subdtype  # vector/matrix elements: one (N, k) subarray
            dtype = np.dtype((sub[0], (n, *sub[1])) if sub else (elem.dtype, (n,)))
            return _Layout(elem.align, n * stride, dtype, "array")
        if name in ("f16", "bool") or (vm is not None and vm.group(2) == "h"):
            raise WgslLayoutError(f"{context}: type {t} is not supported in a host-shared layout")
        d = self.decls.get(name)
        if d is not None and d.kind == "alias" and not args:
            return self.type_layout(d.body, context, stack)
        if d is not None and d.kind == "struct" and not args:
            return self.struct_layout(name, stack)
        raise WgslLayoutError(f"{context}: type {t} is not supported (expected f32, u32, i32, "
                              f"vecN, matCxR, array<T, N> or a struct declared in "
                              f"{self.where})")

    def struct_layout(self, name: str, stack: tuple[str, ...] = ()) -> _Layout:
        if name in self.cache:
            return self.cache[name]
        d = self.decls.get(name)
        if d is None or d.kind != "struct":
            raise WgslLayoutError(f"no struct {name} in {self.where}")
        if name in stack:
            raise WgslLayoutError(f"struct {name} contains itself: {' -> '.join((*stack, name))}")
        names, formats, offsets = [], [], []
        end, align_max, last_struct = 0, 1, None  # last_struct: (member, offset, min span)
        for decl in _split_top(d.body):
            attrs = dict(re.findall(r"@(\w+)\s*(?:\(([^)]*)\))?", decl))
            m = re.fullmatch(r"(?:@\w+\s*(?:\([^)]*\))?\s*)*([A-Za-z_]\w*)\s*:\s*(.+)", decl,
                             re.S)
            if m is None:
                raise WgslLayoutError(f"struct {name} ({d.where}): cannot read member {decl!r}")
            member, mtype = m.group(1), re.sub(r"\s+", "", m.group(2))
            context = f"struct {name} ({d.where}), member {member}"
            lay = self.type_layout(mtype, context, (*stack, name))
            align, size = lay.align, lay.size
            if "align" in attrs:
                align = self.count(attrs["align"].strip(), context)
            if "size" in attrs:
                size = self.count(attrs["size"].strip(), context)
                if size < lay.size:
                    raise WgslLayoutError(f"{context}: @size({size}) is smaller than "
                                          f"{mtype}'s {lay.size} bytes")
            offset = _round_up(align, end)
            if self.space == "uniform":
                if last_struct is not None and offset - last_struct[1] < last_struct[2]:
                    raise WgslLayoutError(
                        f"struct {name} ({d.where}): member {member} starts "
                        f"{offset - last_struct[1]} bytes after the struct-typed member "
                        f"{last_struct[0]}; the uniform address space needs "
                        f"{last_struct[2]} (roundUp(16, size)): add padding")
                if lay.kind in ("struct", "array") and offset % _round_up(16, lay.align):
                    raise WgslLayoutError(
                        f"{context}: a {lay.kind}-typed member at offset {offset}; the uniform "
                        f"address space needs a multiple of {_round_up(16, lay.align)}: add "
                        f"padding or @align(16)")
                last_struct = ((member, offset, _round_up(16, lay.size))
                               if lay.kind == "struct" else None)
            names.append(member)
            formats.append(lay.dtype)
            offsets.append(offset)
            end = offset + size
            align_max = max(align_max, align)
        if not names:
            raise WgslLayoutError(f"struct {name} ({d.where}) has no members")
        size = _round_up(align_max, end)
        dtype = np.dtype({"names": names, "formats": formats, "offsets": offsets,
                          "itemsize": size})
        out = _Layout(align_max, size, dtype, "struct")
        self.cache[name] = out
        return out


def _check_space(address_space: str) -> None:
    if address_space not in ("uniform", "storage"):
        raise WgslLayoutError(f"address_space: expected 'uniform' or 'storage', found "
                              f"{address_space!r}")


# ---- public API ------------------------------------------------------------------------------

def parse_struct_dtype(code: str, struct_name: str, *, address_space: AddressSpace = "uniform",
                       where: str = "<source>") -> np.dtype:
    """NumPy structured dtype of ``struct struct_name`` declared in the WGSL text ``code``.

    Parameters
    ----------
    code : str
        WGSL source holding the struct and every struct, alias and ``const`` it uses.
    struct_name : str
        The struct's name.
    address_space : {"uniform", "storage"}
        "uniform" (default) also checks the uniform address space's constraints.
    where : str
        How error messages name ``code``.

    Returns
    -------
    numpy.dtype
        Fields named as the WGSL members (padding members such as ``_pad0`` included), with
        their offsets; ``itemsize`` is the struct's size.

    Raises
    ------
    WgslLayoutError
        The struct is missing, uses an unsupported type, or breaks a uniform constraint.
    """
    _check_space(address_space)
    decls = _declarations([(where, code)])
    return _Context(decls, where, address_space).struct_layout(struct_name).dtype


def parse_const_value(code: str, name: str, *, where: str = "<source>") -> int | float:
    """Value of the module-scope ``const name`` in the WGSL text ``code``: an ``int`` for
    u32/i32 (and untyped integer literals), a ``float`` for f32 (the literal's value as written;
    the shader holds it rounded to f32). The value must be a literal or another const's name."""
    return _const(_declarations([(where, code)]), name, where)[0]


def _files(file_name: str) -> tuple[str, list[tuple[str, str]]]:
    """(description, [(file, text)]) of ``file_name`` and everything it requires."""
    from marschner_wgpu import wgsl

    try:
        names = [*wgsl.requirements(file_name), wgsl.canonical_name(file_name)]
    except FileNotFoundError as e:
        raise WgslLayoutError(str(e)) from None
    where = names[-1] if len(names) == 1 else f"{names[-1]} (or its requirements " \
        f"{', '.join(names[:-1])})"
    return where, [(n, wgsl.read(n)) for n in names]


@functools.cache
def struct_dtype(struct_name: str, file_name: str, *,
                 address_space: AddressSpace = "uniform") -> np.dtype:
    """NumPy structured dtype of ``struct struct_name`` of the package's WGSL ``file_name``.

    The struct may be declared in ``file_name`` or in a file it requires (recursively); nested
    structs, aliases and the ``const`` array sizes are resolved the same way. An old file name
    of :data:`marschner_wgpu.wgsl.RENAMED` is accepted. Cached.

    Parameters
    ----------
    struct_name : str
        The WGSL struct, e.g. ``"MwMarschnerParams"``.
    file_name : str
        A file of ``marschner_wgpu/wgsl/``, e.g. ``"mw_marschner.wgsl"``.
    address_space : {"uniform", "storage"}
        "uniform" (default) also checks the uniform address space's constraints.

    Returns
    -------
    numpy.dtype
        Little-endian fields named and ordered as the WGSL members (padding members included),
        at the WGSL offsets; ``itemsize`` is the struct's size. ``matCxR`` fields are C·R
        floats, column-major.

    Raises
    ------
    WgslLayoutError
        The file or struct is missing, a member's type is unsupported, or the struct breaks a
        uniform constraint; the message names the struct, the member and the file.

    Examples
    --------
    >>> struct_dtype("MwShadowLight", "mw_shadow.wgsl").fields["kappa"]
    (dtype('float32'), 68)
    """
    _check_space(address_space)
    where, parts = _files(file_name)
    return _Context(_declarations(parts), where, address_space).struct_layout(struct_name).dtype


@functools.cache
def const_value(name: str, file_name: str) -> int | float:
    """Value of the module-scope ``const name`` of the package's WGSL ``file_name`` (declared
    there or in a file it requires): ``int`` for u32/i32, ``float`` for f32 (the literal as
    written; the shader holds it rounded to f32). Cached.

    Raises :class:`WgslLayoutError` when the constant is missing, is an ``override``, or its
    value is not a literal (or another const's name).

    Examples
    --------
    >>> const_value("MW_LUT_VALUE_MAX", "mw_constants.wgsl")
    65504.0
    """
    where, parts = _files(file_name)
    return _const(_declarations(parts), name, where)[0]
