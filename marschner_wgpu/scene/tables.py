"""The TOML shape of a scene: its section names and order, which keys hold file paths, and
the conversion of a section dataclass to a TOML table and of a value to TOML text."""

from __future__ import annotations

import dataclasses
import json
from typing import Any

from marschner_wgpu.scene.camera import Camera
from marschner_wgpu.scene.fields import plain_value
from marschner_wgpu.scene.sections import Effects, HairSpec, HeadSpec, Material, RenderSettings

__all__ = ["PATH_KEYS", "SECTIONS", "SECTION_ORDER", "as_table", "toml_value"]

#: Table name → section dataclass (every table but the ``[[lights]]`` array).
SECTIONS: dict[str, type] = {
    "camera": Camera,
    "hair": HairSpec,
    "head": HeadSpec,
    "material": Material,
    "render": RenderSettings,
    "effects": Effects,
}
#: Every top-level key, in the order ``Scene.to_toml`` writes them.
SECTION_ORDER = ("camera", "lights", "hair", "head", "material", "render", "effects")
#: (table, key) of the keys that hold a file path.
PATH_KEYS = {("hair", "file"), ("head", "mesh")}


def as_table(obj: Any, skip: tuple[str, ...] = ()) -> dict[str, Any]:
    """The fields of a section dataclass (but ``skip``) as a TOML table; ``None`` left out."""
    return {
        f.name: plain_value(getattr(obj, f.name))
        for f in dataclasses.fields(obj)
        if f.name not in skip and getattr(obj, f.name) is not None
    }


def toml_value(v: Any) -> str:
    """``v`` (a boolean, number, string or list of them) written as TOML."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    raise TypeError(f"no TOML form for {v!r}")  # unreachable for validated scenes
