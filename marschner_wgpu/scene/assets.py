"""Where scene files find their assets: the bundled folder, the ``bundled:`` prefix, and
relative paths (see ``docs/scene-format.md``, Paths)."""

from __future__ import annotations

import importlib.resources
import os
from pathlib import Path

__all__ = [
    "BUNDLED_PREFIX",
    "assets_dir",
    "bundled_path",
    "default_scene_path",
    "resolve_path",
]

#: Path prefix that resolves against ``assets_dir()``.
BUNDLED_PREFIX = "bundled:"


def assets_dir() -> Path:
    """Folder of the bundled assets (scenes, hair, head): ``marschner_wgpu/assets``."""
    return Path(str(importlib.resources.files("marschner_wgpu") / "assets"))


def default_scene_path() -> Path:
    """Path of the bundled ``scenes/default.toml``."""
    return assets_dir() / "scenes" / "default.toml"


def bundled_path(rel: str) -> Path:
    """``rel`` under ``assets_dir()`` (what ``"bundled:rel"`` names)."""
    return assets_dir() / rel


def resolve_path(value: str | os.PathLike[str], base: Path) -> Path:
    """A scene path made absolute: ``bundled:`` against ``assets_dir()``, ``~`` expanded, a
    relative path against ``base``."""
    text = os.fspath(value)
    if text.startswith(BUNDLED_PREFIX):
        return bundled_path(text[len(BUNDLED_PREFIX) :])
    p = Path(text).expanduser()
    return Path(os.path.normpath(p if p.is_absolute() else base / p))
