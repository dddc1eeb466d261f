"""TOML-shaped tables to section dataclasses: unknown keys refused, file paths resolved, and
every error re-raised with the file (or ``<dict>``) and the dotted key
(``docs/scene-format.md``, Rules)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from marschner_wgpu.errors import ParamsError, SceneError
from marschner_wgpu.model.params import MarschnerParams
from marschner_wgpu.scene.assets import resolve_path
from marschner_wgpu.scene.fields import FieldError, is_real, show
from marschner_wgpu.scene.sections import Light, Material
from marschner_wgpu.scene.tables import PATH_KEYS, SECTION_ORDER, SECTIONS

__all__ = ["build_material", "build_section", "expect_table", "section_kwargs"]


#: MarschnerParams fields by name: the keys of ``[material]`` besides the look terms.
_PARAM_FIELDS = {f.name: f for f in dataclasses.fields(MarschnerParams)}


def expect_table(value: Any, label: str, key: str) -> dict[str, Any]:
    """``value`` if it is a table, else the ``SceneError`` naming ``key``."""
    if not isinstance(value, dict):
        raise SceneError(f"{label}: {key}: expected a table, found {show(value)}")
    return value


def _unknown(label: str, key: str, allowed: Sequence[str]) -> SceneError:
    return SceneError(f"{label}: {key}: unknown key; expected one of {', '.join(allowed)}")


def build_section(
    cls: type,
    table: Mapping[str, Any],
    label: str,
    prefix: str,
    base: Path,
    allowed: Sequence[str] | None = None,
    section: str | None = None,
) -> Any:
    """Build section dataclass ``cls`` from ``table``; errors name ``label`` and
    ``prefix.key``."""
    names = [f.name for f in dataclasses.fields(cls)]
    allowed = list(allowed if allowed is not None else names)
    kw: dict[str, Any] = {}
    for key, value in table.items():
        if key not in allowed:
            raise _unknown(label, f"{prefix}.{key}", allowed)
        if (section, key) in PATH_KEYS and isinstance(value, str) and value:
            value = resolve_path(value, base)
        kw[key] = value
    try:
        return cls(**kw)
    except FieldError as e:
        raise SceneError(f"{label}: {prefix}.{e.key}: {e.detail}") from None


def _param_type_check(name: str, value: Any) -> str | None:
    """Expected-type text if ``value`` cannot be a MarschnerParams ``name`` (ranges are the
    dataclass's job), else None."""
    default = _PARAM_FIELDS[name].default
    if isinstance(default, str):
        return None if isinstance(value, str) else "a string"
    if name == "sigma_a":
        if is_real(value):
            return None
        ok = isinstance(value, (list, tuple)) and len(value) == 3 and all(is_real(x) for x in value)
        return None if ok else "a number or an array of 3 numbers"
    return None if is_real(value) else "a number"


def build_material(table: Mapping[str, Any], label: str, base: Path) -> Material:
    """Build ``Material`` from ``[material]``: ``MarschnerParams`` fields and look terms side by
    side, a ``ParamsError`` re-raised as ``SceneError`` naming ``material.<field>``."""
    extra = [f.name for f in dataclasses.fields(Material) if f.name != "params"]
    allowed = list(_PARAM_FIELDS) + extra
    pkw: dict[str, Any] = {}
    mkw: dict[str, Any] = {}
    for key, value in table.items():
        if key not in allowed:
            raise _unknown(label, f"material.{key}", allowed)
        if key in _PARAM_FIELDS:
            expected = _param_type_check(key, value)
            if expected is not None:
                raise SceneError(
                    f"{label}: material.{key}: expected {expected}, found {show(value)}"
                )
            pkw[key] = tuple(value) if isinstance(value, list) else value
        else:
            mkw[key] = value
    try:
        params = MarschnerParams(**pkw)
    except ParamsError as e:
        # Name the field: retry each given field alone (MarschnerParams checks fields
        # independently); a failure only in combination names the whole table.
        culprit = "material"
        for key in pkw:
            try:
                MarschnerParams(**{key: pkw[key]})
            except ParamsError:
                culprit = f"material.{key}"
                break
        raise SceneError(f"{label}: {culprit}: {e}") from None
    return build_section(
        Material, {**mkw, "params": params}, label, "material", base, allowed=[*extra, "params"]
    )


def section_kwargs(raw: Mapping[str, Any], label: str, base: Path) -> dict[str, Any]:
    """Keyword arguments of ``Scene`` built from TOML-shaped ``raw``: each table checked for
    unknown keys and built into its section (file paths resolved against ``base``), so an
    error names ``label`` and the dotted key."""
    raw = expect_table(raw, label, "scene")
    for key in raw:
        if key not in SECTION_ORDER:
            raise SceneError(
                f"{label}: {key}: unknown table; expected one of {', '.join(SECTION_ORDER)}"
            )
    kw: dict[str, Any] = {}
    for name, cls in SECTIONS.items():
        if name not in raw:
            continue
        table = expect_table(raw[name], label, name)
        if name == "material":
            kw[name] = build_material(table, label, base)
        else:
            kw[name] = build_section(cls, table, label, name, base, section=name)
    if "lights" in raw:
        lights = raw["lights"]
        if not isinstance(lights, list):
            raise SceneError(
                f"{label}: lights: expected an array of tables ([[lights]]), found {show(lights)}"
            )
        kw["lights"] = tuple(
            build_section(
                Light, expect_table(t, label, f"lights[{i}]"), label, f"lights[{i}]", base
            )
            for i, t in enumerate(lights)
        )
    return kw
