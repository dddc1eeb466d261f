"""Optional dependencies: which extra of ``marschner-wgpu`` provides each, and one clear error
when one is missing.

==================  ================  ========================================================
module              extra             needed by
==================  ================  ========================================================
``flip_evaluator``  ``[testing]``     ``marschner_wgpu.testing`` golden comparisons,
                                      ``bench accuracy``
``matplotlib``      ``[plot]``        ``bench accuracy`` plots
``imageio_ffmpeg``  ``[video]``       ``render --turntable N -o x.mp4``
``OpenEXR``         ``[exr]``         ``render --hdr x.exr``, ``RenderResult.save_hdr("x.exr")``
``mitsuba``         ``[reference]``   ``reference`` (``marschner_wgpu.pathtrace``: Mitsuba 3
                                      path-traced references)
``pxr``             ``[usd]``         USD hair files (``hair.file = "x.usda"``,
                                      ``HairModel.save("x.usda")``, ``hair convert``)
==================  ================  ========================================================
"""

from __future__ import annotations

import importlib
from types import ModuleType

from marschner_wgpu.errors import MarschnerError

__all__ = ["EXTRAS", "MissingDependencyError", "install_hint", "require"]

#: Importable module → (PyPI distribution, extra of marschner-wgpu that installs it).
EXTRAS: dict[str, tuple[str, str]] = {
    "flip_evaluator": ("flip-evaluator", "testing"),
    "matplotlib": ("matplotlib", "plot"),
    "imageio_ffmpeg": ("imageio-ffmpeg", "video"),
    "OpenEXR": ("OpenEXR", "exr"),
    "mitsuba": ("mitsuba", "reference"),
    "pxr": ("usd-core", "usd"),
}


class MissingDependencyError(MarschnerError, ImportError):
    """An optional dependency is not installed; the message names the extra to install."""


def install_hint(module: str) -> str:
    """``pip install 'marschner-wgpu[EXTRA]'`` (or the bare package) for ``module``."""
    dist, extra = EXTRAS[module]
    return f"pip install 'marschner-wgpu[{extra}]' (or: pip install {dist})"


def require(module: str, purpose: str) -> ModuleType:
    """Import optional ``module`` or raise :class:`MissingDependencyError` in one line:
    ``<purpose> needs <dist>: pip install 'marschner-wgpu[<extra>]'``."""
    try:
        return importlib.import_module(module)
    except ImportError as e:
        dist, _ = EXTRAS[module]
        raise MissingDependencyError(f"{purpose} needs {dist}, which is not installed: "
                                     f"{install_hint(module)}") from e
