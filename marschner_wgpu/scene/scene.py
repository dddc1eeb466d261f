"""The whole scene: ``Scene`` holds one of each section, writes itself back as TOML, checks
the files it needs, and names the hair model it draws (``Scene.hair_model``).

The file format is ``docs/scene-format.md``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from marschner_wgpu.errors import SceneError
from marschner_wgpu.hair.generate import generate_hair
from marschner_wgpu.hair.groom import groom_hair
from marschner_wgpu.hair.model import HairModel
from marschner_wgpu.hair.usd import split_prim_path
from marschner_wgpu.scene.build import section_kwargs
from marschner_wgpu.scene.camera import Camera
from marschner_wgpu.scene.fields import FieldError, fail, show
from marschner_wgpu.scene.overrides import apply_overrides
from marschner_wgpu.scene.sections import (
    Effects,
    HairSpec,
    HeadSpec,
    Light,
    Material,
    RenderSettings,
    default_lights,
)
from marschner_wgpu.scene.tables import SECTION_ORDER, SECTIONS, as_table, toml_value
from marschner_wgpu.wgsl.layout import const_value

__all__ = ["MAX_LIGHTS", "Scene", "scene_from_tables", "scene_hair_model"]

#: Lights a scene may have: ``MW_MAX_LIGHTS`` of ``mw_constants.wgsl`` (the WGSL is the one
#: source of the fact; the light arrays of the shaders have this length).
MAX_LIGHTS: int = int(const_value("MW_MAX_LIGHTS", "mw_constants.wgsl"))


@dataclasses.dataclass(frozen=True)
class Scene:
    """A validated scene. Build it with ``load_scene``; ``source`` is the file it came from."""

    camera: Camera = dataclasses.field(default_factory=Camera)
    lights: tuple[Light, ...] = dataclasses.field(default_factory=default_lights)
    hair: HairSpec = dataclasses.field(default_factory=HairSpec)
    head: HeadSpec = dataclasses.field(default_factory=HeadSpec)
    material: Material = dataclasses.field(default_factory=Material)
    render: RenderSettings = dataclasses.field(default_factory=RenderSettings)
    effects: Effects = dataclasses.field(default_factory=Effects)
    source: Path | None = None

    def __post_init__(self) -> None:
        for name, cls in SECTIONS.items():
            if not isinstance(getattr(self, name), cls):
                raise fail(self, name, f"a {cls.__name__}", show(getattr(self, name)))
        lights = self.lights
        if isinstance(lights, list):
            lights = tuple(lights)
            object.__setattr__(self, "lights", lights)
        if not isinstance(lights, tuple) or not all(isinstance(x, Light) for x in lights):
            raise fail(self, "lights", "a tuple of Light", show(lights))
        if len(lights) > MAX_LIGHTS:
            raise fail(self, "lights", f"at most {MAX_LIGHTS} lights", f"{len(lights)}")
        if self.source is not None:
            object.__setattr__(self, "source", Path(self.source))

    def replace(self, **changes: Any) -> Scene:
        """A copy with some sections (or ``source``) replaced, validated again."""
        return dataclasses.replace(self, **changes)

    def with_overrides(self, overrides: Mapping[str, Any] | Sequence[str]) -> Scene:
        """A copy with ``section.key=value`` overrides applied (``overrides.apply_overrides``)."""
        label = str(self.source) if self.source is not None else "<dict>"
        raw = apply_overrides(self.to_dict(), overrides, label)
        base = self.source.parent if self.source is not None else Path.cwd()
        return scene_from_tables(raw, label, base, self.source)

    def to_dict(self) -> dict[str, Any]:
        """Plain TOML-shaped data (paths absolute); ``load_scene(s.to_dict())`` equals ``s``
        up to ``source``."""
        out: dict[str, Any] = {
            "camera": as_table(self.camera),
            "lights": [as_table(x) for x in self.lights],
            "hair": as_table(self.hair),
            "head": as_table(self.head),
            "material": {
                **self.material.params.to_dict(),
                **as_table(self.material, skip=("params",)),
            },
            "render": as_table(self.render),
            "effects": as_table(self.effects),
        }
        return out

    def to_toml(self) -> str:
        """``to_dict`` written as TOML text (``tomllib.loads`` gives ``to_dict`` back)."""
        d = self.to_dict()
        # top-level keys must come before the first table
        lines: list[str] = [] if d["lights"] else ["lights = []", ""]
        for section in SECTION_ORDER:
            if section == "lights":
                for light in d["lights"]:
                    lines.append("[[lights]]")
                    lines += [f"{k} = {toml_value(v)}" for k, v in light.items()]
                    lines.append("")
                continue
            lines.append(f"[{section}]")
            lines += [f"{k} = {toml_value(v)}" for k, v in d[section].items()]
            lines.append("")
        return "\n".join(lines)

    def check_files(self) -> None:
        """Raise ``SceneError`` naming the key and resolved path of a file the scene needs
        and that does not exist."""
        label = str(self.source) if self.source is not None else "<dict>"
        needed: list[tuple[str, Path]] = []
        if self.hair.file is not None:
            needed.append(("hair.file", self.hair.file))
        if self.head.enabled or (self.hair.file is None and self.hair.scalp == "head"):
            needed.append(("head.mesh", self.head.mesh))
        for key, path in needed:
            if not split_prim_path(path)[0].is_file():  # "groom.usda#/head": the stage
                raise SceneError(
                    f"{label}: {key}: expected an existing file, found no file at {path}"
                )

    def hair_model(self, level: int = 1) -> HairModel:
        """The hair model this scene draws: ``HairModel.load(hair.file)`` (HAIR or USD, with
        ``hair.prim`` and ``hair.time``) when the hair comes from a file,
        ``groom_hair(**hair.style_kwargs(head, level))`` for a ``hair.style``, else
        ``generate_hair(**hair.generator_kwargs(head))``; each with ``hair.radius`` and
        ``hair.taper`` (a file's per-point thickness still wins per point, its header's
        default thickness does not: ``docs/hair.md``, Radius).

        ``level`` is a level of detail (``plan.lod.plan_lod``; styled hair only): the first
        ``strands / level`` strands of the full count, ``level`` times as wide. The default 1
        is the full count.

        Read or generated on every call (uncached) and without a device; the renderer draws
        exactly this model (``Renderer.load_hair`` caches it, then drops undrawable strands).

        Raises
        ------
        HairFileError
            The hair file is missing or malformed.
        """
        if self.hair.from_file:
            return HairModel.load(self.hair.file, prim=self.hair.prim, time=self.hair.time
                                  ).with_radius(self.hair.radius, self.hair.taper)
        if self.hair.styled:
            return groom_hair(**self.hair.style_kwargs(self.head, level))
        return generate_hair(**self.hair.generator_kwargs(self.head))


def scene_hair_model(scene: Scene, level: int = 1) -> HairModel:
    """The hair model of ``scene``, read or generated, uncached and without a device: the same
    as ``scene.hair_model(level)``."""
    return scene.hair_model(level)


def scene_from_tables(raw: Mapping[str, Any], label: str, base: Path, source: Path | None) -> Scene:
    """The ``Scene`` of TOML-shaped ``raw`` (a file's tables, a dict, or either with overrides
    applied), validated, its files checked; errors name ``label`` and the dotted key."""
    kw = section_kwargs(raw, label, base)
    try:
        scene = Scene(**kw, source=source)
    except FieldError as e:
        raise SceneError(f"{label}: {e.key}: {e.detail}") from None
    scene.check_files()
    return scene
