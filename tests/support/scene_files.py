"""Scene sources shared by the scene tests (``test_scene*.py``)."""

from __future__ import annotations

from pathlib import Path

import pytest

from marschner_wgpu.errors import SceneError
from marschner_wgpu.scene import load_scene

# A scene that needs no files at all.
NO_FILES = {"head": {"enabled": False}, "hair": {"scalp": "sphere"}}


def write(tmp_path: Path, text: str, name: str = "scene.toml") -> Path:
    """Write scene text ``text`` to ``tmp_path / name`` (folders made) and return the path."""
    path = tmp_path / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def error_of(source, **kw) -> str:
    """The message of the ``SceneError`` that ``load_scene(source, **kw)`` must raise."""
    with pytest.raises(SceneError) as info:
        load_scene(source, **kw)
    return str(info.value)
