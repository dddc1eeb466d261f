"""marschner_wgpu: physically based hair shading (Marschner et al. 2003) on WebGPU.

Data flows one way: **scene → effect plan → (cached) LUT bake → render passes → image**.

A *scene* (``load_scene``: a TOML file, a dict, or a ``Scene``) says what to draw: camera,
lights, hair (a Cem Yuksel ``.hair`` file or the strand generator), the head mesh, the
material (``MarschnerParams`` plus the diffuse and ambient filler terms), render settings and
the effects wanted. ``build_plan`` turns it into an ``EffectPlan``, the one place that decides
which lobes, LUT channels, passes and pipeline-overridable constants exist, and drops lobes
whose largest possible contribution is below half an 8-bit step. ``bake_luts`` bakes the plan's
M and N lookup textures with WGSL compute shaders (cached by the parameters' content hash; the
float64 oracle is ``marschner_wgpu.reference``). ``Renderer.render`` then draws the head and
the hair line strips into an HDR target (LUT, analytic or Kajiya–Kay shading, optional shadows
and transparency) and tone-maps it to sRGB; ``RenderResult.image`` is a NumPy array.

>>> import marschner_wgpu as mw                                   # doctest: +SKIP
>>> result = mw.Renderer().render(mw.load_scene({"render": {"width": 256, "height": 256}}))
>>> result.save("out.png")                                        # doctest: +SKIP

The heavier entry points (``bake_luts``, ``Renderer``, ...) are imported on first use, so
``import marschner_wgpu`` stays cheap (no wgpu import until a GPU is needed).

Subpackages, from the bottom floor up (each imports only floors below it; wgpu only in
``gpu`` and ``passes``): ``errors``, ``vocabulary``, ``extras``, ``files`` (foundation);
``model`` (parameters, float64 reference, CPU strand image); ``lut`` (LUT file contract, NumPy
bake, host sampling); ``hair`` (HairModel, HAIR files, generators, head mesh); ``scene``
(TOML scenes); ``plan`` (the effect plan: lobes, shadows, transparency); ``wgsl`` (the
shaders and their struct layouts); ``gpu`` (device, layouts, geometry, uniforms); ``passes``
(one class per GPU pass); ``bake`` (``bake_luts`` and its cache); ``render`` (``Renderer``,
``RenderResult``); ``cli``, ``bench``, ``testing`` (the command, benchmarks, pytest plugin).
"""

from __future__ import annotations

import importlib
from typing import Any

from marschner_wgpu.errors import (
    ArgumentError,
    DeviceError,
    HairFileError,
    LutFormatError,
    MarschnerError,
    ParamsError,
    RenderError,
    SceneError,
    UsageError,
)
from marschner_wgpu.model.params import MarschnerParams

__version__ = "0.1.0"

#: Public names imported lazily: name → module.
_LAZY = {
    "bake_luts": "bake",
    "Luts": "bake",
    "load_luts": "lut",
    "save_luts": "lut",
    "load_scene": "scene",
    "Scene": "scene",
    "build_plan": "plan",
    "EffectPlan": "plan",
    "Renderer": "render",
    "RenderResult": "render",
    "render_scene": "render",
    "HairModel": "hair",
    "read_hair": "hair",
    "write_hair": "hair",
    "generate_hair": "hair",
    "scene_hair_model": "scene",
    "luts_from_arrays": "render",
    "reference_render": "pathtrace",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'marschner_wgpu' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "ArgumentError",
    "DeviceError",
    "HairFileError",
    "LutFormatError",
    "MarschnerError",
    "MarschnerParams",
    "ParamsError",
    "RenderError",
    "SceneError",
    "UsageError",
    "__version__",
    *_LAZY,
]
