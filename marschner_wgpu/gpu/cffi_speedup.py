"""Parse wgpu-py's C type strings in one pass instead of one pycparser run each.

Why
---
wgpu-py drives wgpu-native through cffi in ABI mode. Every C type string it hands to
``ffi.new``/``ffi.cast``/``ffi.callback`` (``"WGPUTextureDescriptor *"``, ``"WGPUAdapter[]"``,
about 80 in a tiny render) is parsed by cffi the first time the process sees it, and each
parse runs pycparser over a preamble that re-declares every typedef of ``wgpu.h`` (≈ 430):
about 28 ms a string on an idle 2-core machine, 2.2 s of a 5.2 s tiny render (issue 22).
cffi caches the result per string (``FFI._parsed_types``), so the cost is once per string per
process — which is every string, every process, for a command-line tool.

What
----
:func:`install` collects the type strings wgpu-py's wgpu-native backend passes to cffi (the
string literals of its ``new_struct_p``/``new_struct``/``new_array``/``ffi.new``/``ffi.cast``/
``ffi.callback``/``ffi.from_buffer`` calls, read from its installed sources) and parses them
all as the parameters of one dummy function declaration: one pycparser run instead of ≈ 110.
Each parameter's type then goes through the same two steps cffi's ``FFI._typeof_locked`` takes
for a single string (``Parser._get_type_and_quals``, function types as function pointers,
``FFI._get_cached_btype``) and is stored in cffi's own cache under the same string. A later
``ffi.new(s)`` finds it there; a string not primed takes cffi's normal path. The result is the
same ctype object cffi would build (``tests/gpu/test_cffi_speedup.py`` re-parses every primed
string the normal way and checks identity).

The syntax trees of the two big parses of a process (``wgpu.h`` itself, in wgpu-py's
``ffi.cdef``, ≈ 0.2 s; and the batch above) are kept in the persistent cache
(``marschner_wgpu.cache``, kind :data:`AST_CACHE_KIND`, pickled): pycparser's tree is a pure
function of the text it parses, so the key is a hash of that text and the cffi and pycparser
versions (and, as every key, the package's fingerprint). :func:`install` sets this up before
it imports wgpu-py's backend; an unreadable entry is parsed again, with one warning.

It uses cffi internals (``FFI._parser``, ``_parsed_types``, ``_lock``, ``_get_cached_btype``,
``Parser._parse``, ``_get_type_and_quals``, ``cparser._get_parser``), so it runs only on the versions it was checked
with (:data:`TESTED_CFFI`, :data:`TESTED_WGPU`; pinned in ``pyproject.toml``). On any other
version, or if anything unexpected happens, it does nothing but record why
(:func:`status`, shown by ``marschner-wgpu info``): everything still works, only slower.
"""

from __future__ import annotations

import os
import re
import threading
import time
from pathlib import Path
from typing import Any

__all__ = ["AST_CACHE_KIND", "ENV", "TESTED_CFFI", "TESTED_WGPU", "install", "status", "wgpu_type_strings"]

#: cffi versions whose internals this was checked against: [low, high).
TESTED_CFFI = ((1, 17), (2, 2))
#: wgpu-py versions (major, minor) whose backend sources were scanned and tested.
TESTED_WGPU = ((0, 32),)

#: A call that hands a C type string literal to cffi (``new_struct`` appends ``" *"``).
_CALL = re.compile(r'\b(new_struct_p|new_struct|new_array|ffi\.new|ffi\.cast|ffi\.callback|'
                   r'ffi\.typeof|ffi\.sizeof|ffi\.from_buffer)\(\s*"([^"\\]+)"')

#: Persistent-cache kind of pickled pycparser syntax trees (``_CachedParser``).
AST_CACHE_KIND = "cffi-ast"
#: Texts shorter than this are parsed as usual (cffi's own small parses: not worth an entry).
_AST_MIN_CHARS = 20_000

#: Set to ``0`` to leave cffi alone (A/B timings; the speed-up is then off, with that reason).
ENV = "MARSCHNER_WGPU_CFFI_SPEEDUP"

_state: dict[str, Any] = {"installed": False, "active": False, "reason": "not installed yet",
                          "primed": 0, "seconds": 0.0}
_lock = threading.Lock()


def _version(text: str) -> tuple[int, ...]:
    parts = []
    for p in text.split("."):
        digits = "".join(c for c in p if c.isdigit())
        if not digits:
            break
        parts.append(int(digits))
    return tuple(parts)


def _versions_supported(wgpu_version: str, cffi_version: str) -> str | None:
    """None when both versions were tested, else the reason the speed-up stays off."""
    if _version(wgpu_version)[:2] not in TESTED_WGPU:
        return (f"wgpu {wgpu_version} is not a tested version "
                f"({', '.join('.'.join(map(str, v)) for v in TESTED_WGPU)}.x)")
    lo, hi = TESTED_CFFI
    if not lo <= _version(cffi_version)[:2] < hi:
        return (f"cffi {cffi_version} is outside the tested range "
                f"[{'.'.join(map(str, lo))}, {'.'.join(map(str, hi))})")
    return None


def wgpu_type_strings(backend_dir: Path) -> list[str]:
    """The C type strings the wgpu-native backend's sources pass to cffi, in order, unique."""
    out: dict[str, None] = {}
    for path in sorted(backend_dir.glob("*.py")):
        for call, cdecl in _CALL.findall(path.read_text(encoding="utf-8")):
            out[cdecl + " *" if call == "new_struct" else cdecl] = None
    return list(out)


def install() -> dict[str, Any]:
    """Prime cffi's type cache for wgpu-py's C type strings (once per process); returns
    :func:`status`. Never raises: on an untested version or any failure it does nothing."""
    with _lock:
        if _state["installed"]:
            return status()
        _state["installed"] = True
        try:
            _state["reason"] = (f"off ({ENV}=0)" if os.environ.get(ENV, "").strip() == "0"
                                else _install())
        except Exception as e:  # noqa: BLE001 - a speed-up must never break the device
            _state["reason"] = f"failed ({type(e).__name__}: {e}); cffi parses as usual"
        _state["active"] = _state["reason"] is None
        return status()


def _install() -> str | None:
    import cffi
    import wgpu

    why = _versions_supported(wgpu.__version__, cffi.__version__)
    if why:
        return why
    _cache_syntax_trees()
    from wgpu.backends.wgpu_native import _ffi

    t0 = time.perf_counter()
    ffi = _ffi.ffi
    strings = wgpu_type_strings(Path(_ffi.__file__).parent)
    todo = [s for s in strings if s not in ffi._parsed_types]
    if not todo:
        _state["primed"] = 0
        return None
    parser = ffi._parser
    with ffi._lock:
        ast, macros = parser._parse("void __dummy(\n" + ",\n".join(todo) + "\n);")[:2]
        params = ast.ext[-1].type.args.params
        if macros or len(params) != len(todo):
            return (f"the batched declaration parsed into {len(params)} parameters for "
                    f"{len(todo)} type strings; cffi parses as usual")
        import pycparser

        primed = {}
        for cdecl, node in zip(todo, params, strict=True):
            if isinstance(node, pycparser.c_ast.ID):  # not a type: leave it to cffi
                continue
            tp, _quals = parser._get_type_and_quals(node.type)
            is_function = tp.is_raw_function
            if is_function:
                tp = tp.as_function_pointer()
            primed[cdecl] = (ffi._get_cached_btype(tp), is_function)
        ffi._parsed_types.update(primed)
    _state["primed"] = len(primed)
    _state["seconds"] = time.perf_counter() - t0
    return None


class _CachedParser:
    """A pycparser ``CParser`` whose big parses go through the persistent cache."""

    def __init__(self, parser: Any) -> None:
        self._parser = parser

    def parse(self, text: str, *args: Any, **kw: Any) -> Any:
        from marschner_wgpu import cache

        if args or kw or len(text) < _AST_MIN_CHARS or cache.cache_root() is None:
            return self._parser.parse(text, *args, **kw)
        import hashlib
        import pickle

        import cffi
        import numpy as np
        import pycparser

        key = cache.entry_key(AST_CACHE_KIND, {
            "text": hashlib.sha256(text.encode()).hexdigest(), "cffi": cffi.__version__,
            "pycparser": pycparser.__version__})
        stored = cache.load_arrays(AST_CACHE_KIND, key)
        if stored is not None:
            try:
                return pickle.loads(stored["pickle"].tobytes())
            except Exception as e:  # noqa: BLE001 - a bad entry is parsed again
                cache.discard(AST_CACHE_KIND, key, f"{type(e).__name__}: {e}")
        ast = self._parser.parse(text)
        data = pickle.dumps(ast, protocol=pickle.HIGHEST_PROTOCOL)
        cache.store_arrays(AST_CACHE_KIND, key, {"pickle": np.frombuffer(data, np.uint8)})
        return ast


def _cache_syntax_trees() -> None:
    """Route cffi's pycparser runs through :class:`_CachedParser` (once per process)."""
    import cffi.cparser as cp

    if getattr(cp._get_parser, "_marschner_cached", False):
        return
    plain = cp._get_parser

    def get_parser() -> Any:
        return _CachedParser(plain())

    get_parser._marschner_cached = True  # type: ignore[attr-defined]
    cp._get_parser = get_parser


def status() -> dict[str, Any]:
    """``active`` (bool), ``reason`` (why not, or None), ``primed`` (type strings),
    ``seconds`` (the priming's own cost, not counting wgpu-native's import)."""
    return {k: v for k, v in _state.items() if k != "installed"}
