"""Scenes: a TOML file (or a dict) read into frozen, validated dataclasses.

A scene describes what to draw — camera, lights, hair, head, material, render settings and
effects — and nothing is loaded from it here: the hair and head files are only resolved and
checked for existence; ``Scene.hair_model()`` (or the renderer) reads them later. Every key
has a default, so an empty file is a valid scene. Every table and key, with its type, default
and range, is in ``docs/scene-format.md``.

Modules
-------
``load``
    ``load_scene``: a TOML file, a dict or a ``Scene``, plus overrides → ``Scene``.
``scene``
    ``Scene`` (``to_dict``, ``to_toml``, ``with_overrides``, ``check_files``,
    ``hair_model``), ``MAX_LIGHTS``, ``scene_hair_model``.
``camera``
    ``Camera``: view and WebGPU projection matrices.
``sections``
    ``Light``, ``HairSpec``, ``HeadSpec``, ``Material``, ``RenderSettings``, ``Effects``.
``fields``
    The field checkers each section runs on itself, and ``FieldError``.
``build``, ``overrides``, ``tables``
    TOML tables → sections; ``--set`` overrides; the TOML shape (section order, path keys,
    TOML text).
``assets``
    ``assets_dir``, ``default_scene_path``, the ``bundled:`` prefix and path resolution.

Every name below is importable from ``marschner_wgpu.scene`` itself.
"""

from __future__ import annotations

from marschner_wgpu.scene.assets import BUNDLED_PREFIX, assets_dir, default_scene_path
from marschner_wgpu.scene.camera import (
    DEFAULT_FAR,
    DEFAULT_NEAR,
    MIN_EYE_TARGET,
    NEAR_FAR_MIN_RATIO,
    Camera,
)
from marschner_wgpu.scene.fields import COORD_MAX
from marschner_wgpu.scene.load import load_scene
from marschner_wgpu.scene.scene import MAX_LIGHTS, Scene, scene_hair_model
from marschner_wgpu.scene.sections import (
    LOBES,
    Effects,
    HairSpec,
    HeadSpec,
    Light,
    Material,
    RenderSettings,
)

__all__ = [
    "BUNDLED_PREFIX",
    "COORD_MAX",
    "DEFAULT_FAR",
    "DEFAULT_NEAR",
    "LOBES",
    "MAX_LIGHTS",
    "MIN_EYE_TARGET",
    "NEAR_FAR_MIN_RATIO",
    "Camera",
    "Effects",
    "HairSpec",
    "HeadSpec",
    "Light",
    "Material",
    "RenderSettings",
    "Scene",
    "assets_dir",
    "default_scene_path",
    "load_scene",
    "scene_hair_model",
]
