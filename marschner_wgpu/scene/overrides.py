"""Scene overrides (``--set``): ``"section.key=value"`` strings or a dict, applied to the
TOML-shaped tables of a scene before they are validated.

A string's value is parsed as a TOML value, falling back to the plain string (so
``hair.file=x.hair`` needs no quotes); ``"lights[0].key=value"`` sets one light's key and
``"section=value"`` replaces a whole table. A dict holds the same dotted keys (or section →
sub-dict) with Python values. Relative paths given in overrides resolve against the working
directory. The hair source follows the last override: ``hair.file=…`` drops the generator
keys, and a generator key drops ``hair.file``. See ``docs/scene-format.md`` (Overrides).
"""

from __future__ import annotations

import copy
import re
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from marschner_wgpu.errors import SceneError
from marschner_wgpu.scene.assets import resolve_path
from marschner_wgpu.scene.build import expect_table
from marschner_wgpu.scene.sections import HAIR_GENERATOR_KEYS, default_lights
from marschner_wgpu.scene.tables import PATH_KEYS, SECTION_ORDER, SECTIONS, as_table

__all__ = ["apply_overrides"]


_LIGHT_KEY = re.compile(r"^lights\[(\d+)\]\.(.+)$")


def _set_override(raw: dict[str, Any], key: str, value: Any, label: str, text: str) -> None:
    where = f"{label}: override {text!r}"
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
            else ("file",)
            if sub in HAIR_GENERATOR_KEYS
            else ()
        ):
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


def apply_overrides(
    raw: dict[str, Any], overrides: Mapping[str, Any] | Sequence[str], label: str
) -> dict[str, Any]:
    """A copy of TOML-shaped ``raw`` with ``overrides`` applied (not yet validated: the
    result goes through ``section_kwargs`` like a file's tables)."""
    raw = copy.deepcopy(raw)
    if isinstance(overrides, Mapping):
        for key, value in overrides.items():
            if isinstance(value, Mapping) and "." not in key and "[" not in key and key in SECTIONS:
                for sub, v in value.items():
                    _set_override(raw, f"{key}.{sub}", v, label, f"{key}.{sub}")
            else:
                _set_override(raw, key, value, label, key)
        return raw
    if isinstance(overrides, str):
        overrides = [overrides]
    for text in overrides:
        if not isinstance(text, str) or "=" not in text:
            raise SceneError(f"{label}: override {text!r}: expected section.key=value")
        key, _, value = text.partition("=")
        _set_override(raw, key.strip(), _parse_value(value.strip()), label, text)
    return raw
