"""Argument handling shared by the subcommands: ``--set key=value``, ``--params``, positive
numbers."""

from __future__ import annotations

import argparse
import math
import tomllib
from pathlib import Path
from typing import Any

from marschner_wgpu.errors import ParamsError, UsageError

__all__ = ["add_params_arguments", "params_from_args", "parse_set", "positive_float",
           "positive_int"]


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
