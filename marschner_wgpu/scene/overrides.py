"""Scene overrides (``--set``): ``"section.key=value"`` strings or a dict, applied to the
TOML-shaped tables of a scene before they are validated.

A string's value is parsed as a TOML value, falling back to the plain string (so
``hair.file=x.hair`` needs no quotes); ``"lights[0].key=value"`` sets one light's key and
``"section=value"`` replaces a whole table. A dict holds the same dotted keys (or section →
sub-dict) with Python values. Relative paths given in overrides resolve against the working
directory. The hair source follows the last override: ``hair.file=…`` drops the generator
keys, and a generator key drops ``hair.file``; ``hair.generator=…`` drops ``hair.style`` (and
its controls), ``hair.style=…`` drops ``hair.generator``. See ``docs/scene-format.md`` (Overrides).

Errors name the override they come from: ``<file>: override 'render.widht=256': render.widht:
unknown key; …`` (the CLI calls overrides ``--set``: ``<file>: --set 'render.widht=256': …``),
both when the override itself is malformed and when the value it set fails validation later
(:func:`blame_overrides`).
"""

from __future__ import annotations

import contextlib
import copy
import re
import tomllib
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from marschner_wgpu.errors import SceneError
from marschner_wgpu.scene.assets import resolve_path
from marschner_wgpu.scene.build import expect_table
from marschner_wgpu.scene.sections import (
    HAIR_FILE_KEYS,
    HAIR_GENERATOR_KEYS,
    HAIR_STYLE_KEYS,
    default_lights,
)
from marschner_wgpu.scene.tables import PATH_KEYS, SECTION_ORDER, SECTIONS, as_table

__all__ = ["apply_overrides", "blame_overrides"]


_LIGHT_KEY = re.compile(r"^lights\[(\d+)\]\.(.+)$")


def _set_override(raw: dict[str, Any], key: str, value: Any, label: str, text: str,
                  name: str = "override") -> None:
    where = f"{label}: {name} {text!r}"
    m = _LIGHT_KEY.match(key)
    if m:
        lights = raw.get("lights")
        if lights is None:
            lights = raw["lights"] = [as_table(x) for x in default_lights()]
        if not isinstance(lights, list):
            raise SceneError(f"{where}: lights is not an array of tables")
        i = int(m.group(1))
        if i >= len(lights):
            raise SceneError(f"{where}: expected a light index below {len(lights)}, found {i}")
        expect_table(lights[i], label, f"lights[{i}]")[m.group(2)] = value
        return
    section, dot, sub = key.partition(".")
    if section not in SECTION_ORDER:
        raise SceneError(
            f"{where}: {section}: unknown table; expected one of {', '.join(SECTION_ORDER)}"
        )
    if not dot:
        if isinstance(value, dict):  # a whole table: its paths are the command line's too
            value = {k: _cwd_path(section, k, v) for k, v in value.items()}
        raw[section] = value
        return
    if not sub:
        raise SceneError(f"{where}: expected section.key=value, found an empty key")
    if section == "lights":
        raise SceneError(f"{where}: expected lights[N].key=value, found {key!r}")
    table = expect_table(raw.setdefault(section, {}), label, section)
    if section == "hair":
        # The hair source follows the last override: a file replaces the generator keys,
        # and a generator key replaces a file.
        for other in (
            HAIR_GENERATOR_KEYS
            if sub == "file"
            else HAIR_FILE_KEYS
            if sub in HAIR_GENERATOR_KEYS
            else ()
        ):
            table.pop(other, None)
        # Likewise between the two growers: hair.generator replaces a style and its own
        # controls, hair.style replaces the generator.
        for other in (("style", "lod", "lod_budget", *HAIR_STYLE_KEYS) if sub == "generator"
                      else ("generator",) if sub == "style" else ()):
            table.pop(other, None)
    table[sub] = _cwd_path(section, sub, value)


def _cwd_path(section: str, key: str, value: Any) -> Any:
    """Relative override paths resolve against the working directory."""
    if (section, key) in PATH_KEYS and isinstance(value, str) and value:
        return str(resolve_path(value, Path.cwd()))
    return value


def _parse_value(text: str) -> Any:
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def _items(overrides: Mapping[str, Any] | Sequence[str]
           ) -> Iterator[tuple[str | None, Any, Any]]:
    """(dotted key, value, text shown in errors) of each override, in order; a string that
    is not ``key=value`` gives the key ``None``."""
    if isinstance(overrides, Mapping):
        for key, value in overrides.items():
            if isinstance(value, Mapping) and "." not in key and "[" not in key and key in SECTIONS:
                for sub, v in value.items():
                    yield f"{key}.{sub}", v, f"{key}.{sub}"
            else:
                yield key, value, key
        return
    if isinstance(overrides, str):
        overrides = [overrides]
    for text in overrides:
        if not isinstance(text, str) or "=" not in text:
            yield None, None, text
            continue
        key, _, value = text.partition("=")
        yield key.strip(), _parse_value(value.strip()), text


def apply_overrides(
    raw: dict[str, Any], overrides: Mapping[str, Any] | Sequence[str], label: str,
    name: str = "override",
) -> dict[str, Any]:
    """A copy of TOML-shaped ``raw`` with ``overrides`` applied (not yet validated: the
    result goes through ``section_kwargs`` like a file's tables). ``name`` is what errors
    call an override (``"--set"`` for the CLI)."""
    raw = copy.deepcopy(raw)
    for key, value, text in _items(overrides):
        if key is None:
            raise SceneError(f"{label}: {name} {text!r}: expected section.key=value")
        _set_override(raw, key, value, label, text, name)
    return raw


@contextlib.contextmanager
def blame_overrides(overrides: Mapping[str, Any] | Sequence[str] | None, label: str,
                    name: str = "override") -> Iterator[None]:
    """Around the validation of overridden tables: a ``SceneError`` about a key that an
    override set (``<label>: render.widht: …``) is raised again naming that override
    (``<label>: --set 'render.widht=256': render.widht: …``); other errors pass unchanged."""
    try:
        yield
    except SceneError as e:
        msg, prefix = str(e), f"{label}: "
        if not overrides or not msg.startswith(prefix):
            raise
        rest = msg[len(prefix):]
        texts = {key: text for key, _, text in _items(overrides) if key is not None}
        for key in sorted(texts, key=len, reverse=True):  # lights[0].x before lights
            if rest.startswith(key) and rest[len(key):len(key) + 1] in (":", ".", "["):
                raise SceneError(f"{label}: {name} {texts[key]!r}: {rest}") from None
        raise
