"""Field validation of the scene dataclasses: each field carries a checker in its metadata
(``check_with(real(0, 1))``), and ``validate`` runs them all in ``__post_init__``.

A checker returns the normalised value or raises ``Invalid`` saying what it expected; the
dataclass turns that into a ``FieldError`` (a ``SceneError``) naming ``Class.field``, which
``load_scene`` re-raises with the file and dotted key. The message rules are in
``docs/scene-format.md`` (Rules).
"""

from __future__ import annotations

import dataclasses
import json
import math
import numbers
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from marschner_wgpu.errors import SceneError
from marschner_wgpu.scene.assets import resolve_path

__all__ = [
    "COORD_MAX",
    "FieldError",
    "Invalid",
    "boolean",
    "check_with",
    "choice",
    "fail",
    "file_path",
    "integer",
    "is_real",
    "optional",
    "plain_value",
    "real",
    "show",
    "validate",
    "vec3",
]

#: Largest accepted |coordinate| of any scene vector, and largest light intensity: the GPU
#: works in f32, and bounded inputs keep every host-side product finite.
COORD_MAX = 1.0e6


class Invalid(Exception):
    """Raised by a checker: ``expected`` says what would have been accepted."""

    def __init__(self, expected: str, found: str | None = None) -> None:
        super().__init__(expected)
        self.expected = expected
        self.found = found


class FieldError(SceneError):
    """A field of a scene dataclass is invalid. ``load_scene`` re-raises it with the file."""

    def __init__(self, owner: str, key: str, detail: str) -> None:
        super().__init__(f"{owner}.{key}: {detail}")
        self.key = key
        self.detail = detail


_TOML_TYPE = {
    dict: "table",
    list: "array",
    tuple: "array",
    str: "string",
    bool: "boolean",
    int: "integer",
    float: "float",
}


def show(value: Any) -> str:
    """``value`` as an error message shows it: its repr (cut at 80 characters) and TOML type."""
    text = repr(value) if not isinstance(value, Path) else repr(str(value))
    if len(text) > 80:
        text = text[:77] + "..."
    return f"{text} ({_TOML_TYPE.get(type(value), type(value).__name__)})"


def plain_value(v: Any) -> Any:
    """``v`` in TOML shape: tuples as lists (recursively), paths as strings."""
    if isinstance(v, tuple):
        return [plain_value(x) for x in v]
    if isinstance(v, Path):
        return str(v)
    return v


def _detail(value: Any, err: Invalid) -> str:
    return f"expected {err.expected}, found {err.found or show(value)}"


def is_real(v: Any) -> bool:
    """True for a real number that is not a boolean."""
    return isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))


def _rng(lo: float | None, hi: float | None, lo_open: bool, hi_open: bool) -> str:
    lo_s = "-inf" if lo is None else f"{lo:g}"
    hi_s = "inf" if hi is None else f"{hi:g}"
    left = "(" if lo_open or lo is None else "["
    right = ")" if hi_open or hi is None else "]"
    return f"{left}{lo_s}, {hi_s}{right}"


def real(
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
) -> Callable[[Any], float]:
    """Checker: a finite number, optionally in a range; stored as ``float``."""
    expected = (
        f"a finite number in {_rng(lo, hi, lo_open, hi_open)}"
        if lo is not None or hi is not None
        else "a finite number"
    )

    def check(v: Any) -> float:
        if not is_real(v):
            raise Invalid(expected)
        x = float(v)
        if not math.isfinite(x):
            raise Invalid(expected)
        if lo is not None and (x <= lo if lo_open else x < lo):
            raise Invalid(expected)
        if hi is not None and (x >= hi if hi_open else x > hi):
            raise Invalid(expected)
        return x

    return check


def integer(lo: int, hi: int) -> Callable[[Any], int]:
    """Checker: an integer (not a boolean) in ``[lo, hi]``."""
    expected = f"an integer in [{lo}, {hi}]"

    def check(v: Any) -> int:
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Integral):
            raise Invalid(expected)
        if not lo <= int(v) <= hi:
            raise Invalid(expected)
        return int(v)

    return check


def boolean(v: Any) -> bool:
    """Checker: ``true`` or ``false``."""
    if not isinstance(v, (bool, np.bool_)):
        raise Invalid("true or false")
    return bool(v)


def choice(*options: Any) -> Callable[[Any], Any]:
    """Checker: one of ``options``, of the same type (``True`` is not ``1``)."""
    expected = "one of " + ", ".join(json.dumps(o) for o in options)

    def check(v: Any) -> Any:
        # type() equality: True == 1 must not pass for the integer choice msaa = 1 | 4
        if not any(type(v) is type(o) and v == o for o in options):
            raise Invalid(expected)
        return v

    return check


def vec3(
    *, lo: float = -COORD_MAX, hi: float = COORD_MAX, nonzero: bool = False
) -> Callable[[Any], tuple[float, float, float]]:
    """Checker: exactly 3 finite numbers in ``[lo, hi]``; stored as a float tuple."""
    what = f"an array of 3 finite numbers in [{lo:g}, {hi:g}]"
    if nonzero:
        what += ", not all 0"
    elem = real(lo, hi)

    def check(v: Any) -> tuple[float, float, float]:
        if isinstance(v, np.ndarray):
            v = v.tolist()
        if isinstance(v, (str, bytes)) or not isinstance(v, Sequence) or len(v) != 3:
            raise Invalid(what)
        try:
            out = (elem(v[0]), elem(v[1]), elem(v[2]))
        except Invalid:
            raise Invalid(what) from None
        if nonzero and not any(out):
            raise Invalid(what)
        return out

    return check


def optional(inner: Callable[[Any], Any]) -> Callable[[Any], Any]:
    """Checker: ``None``, or what ``inner`` accepts."""

    def check(v: Any) -> Any:
        return None if v is None else inner(v)

    return check


def file_path(v: Any) -> Path:
    """Checker: a non-empty path, resolved with ``resolve_path`` against the working
    directory (``load_scene`` resolves file paths against the scene's folder first)."""
    if not isinstance(v, (str, os.PathLike)) or not os.fspath(v):
        raise Invalid("a non-empty path string")
    return resolve_path(v, Path.cwd())


def check_with(checker: Callable[[Any], Any]) -> dict[str, Any]:
    """Field metadata naming the checker ``validate`` runs on that field."""
    return {"check": checker}


def validate(obj: Any) -> None:
    """Run every field's checker and store the normalised value (frozen-safe)."""
    owner = type(obj).__name__
    for f in dataclasses.fields(obj):
        checker = f.metadata.get("check")
        if checker is None:
            continue
        value = getattr(obj, f.name)
        try:
            object.__setattr__(obj, f.name, checker(value))
        except Invalid as e:
            raise FieldError(owner, f.name, _detail(value, e)) from None


def fail(obj: Any, key: str, expected: str, found: str) -> FieldError:
    """The ``FieldError`` for a cross-field rule of ``obj`` that ``key`` breaks."""
    return FieldError(type(obj).__name__, key, f"expected {expected}, found {found}")
