"""``load_scene``: read a scene from a TOML file, a dict or a ``Scene``, apply overrides, and
validate it (``docs/scene-format.md``)."""

from __future__ import annotations

import copy
import os
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from marschner_wgpu.errors import SceneError
from marschner_wgpu.scene.assets import resolve_path
from marschner_wgpu.scene.fields import show
from marschner_wgpu.scene.overrides import apply_overrides, blame_overrides
from marschner_wgpu.scene.scene import Scene, scene_from_tables

__all__ = ["load_scene"]


def load_scene(
    source: str | os.PathLike[str] | Mapping[str, Any] | Scene,
    *,
    overrides: Mapping[str, Any] | Sequence[str] | None = None,
    overrides_label: str = "override",
) -> Scene:
    """Read and validate a scene.

    Parameters
    ----------
    source : str, path, dict or Scene
        A TOML file path (a ``str`` is always a path, never TOML text; ``bundled:REL`` names a
        file under the package's ``assets/``, e.g. ``bundled:scenes/backlit.toml``), a dict of
        the same shape (labelled ``<dict>`` in errors, relative paths against the working
        directory), or a ``Scene`` (returned with the overrides applied and its files re-checked).
    overrides : dict or list of str, optional
        ``"section.key=value"`` strings or a dict; see ``marschner_wgpu.scene.overrides``.
    overrides_label : str
        What errors call an override: ``<file>: override 'render.widht=1': render.widht:
        unknown key; …`` (the CLI passes ``"--set"``).

    A file may start with a UTF-8 byte-order mark (as Windows editors write): it is skipped.

    Raises
    ------
    SceneError
        Unreadable or invalid TOML, unknown keys, wrong types or values, missing files; the
        message starts with the file and the dotted key.
    """
    if isinstance(source, Scene):
        label = str(source.source) if source.source is not None else "<dict>"
        with blame_overrides(overrides, label, overrides_label):
            scene = source.with_overrides(overrides) if overrides else source
            scene.check_files()
        return scene
    if isinstance(source, Mapping):
        raw, label, base, path = copy.deepcopy(dict(source)), "<dict>", Path.cwd(), None
    elif isinstance(source, (str, os.PathLike)):
        path = resolve_path(source, Path.cwd())  # ``bundled:scenes/x.toml`` too
        label, base = str(path), path.parent
        try:
            text = path.read_bytes().decode("utf-8")
            raw = tomllib.loads(text.removeprefix("\ufeff"))  # a BOM is no TOML
        except FileNotFoundError:
            raise SceneError(f"{label}: scene file not found") from None
        except OSError as e:
            raise SceneError(f"{label}: cannot read scene file: {e.strerror}") from None
        except tomllib.TOMLDecodeError as e:
            raise SceneError(f"{label}: invalid TOML: {e}") from None
        except UnicodeDecodeError as e:
            raise SceneError(f"{label}: invalid TOML: not UTF-8 ({e.reason})") from None
    else:
        raise SceneError(f"load_scene: expected a path, dict or Scene, found {show(source)}")
    if overrides:
        raw = apply_overrides(raw, overrides, label, overrides_label)
    with blame_overrides(overrides, label, overrides_label):
        return scene_from_tables(raw, label, base, path)
