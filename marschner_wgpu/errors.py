"""The one family of errors marschner_wgpu raises on bad input or a missing device.

Every error a user can cause (a bad parameter, scene, file, command line or output path, or a
machine without a usable adapter) is a :class:`MarschnerError`, so an application can catch
that one class and show the one-line message; the CLI catches exactly ``MarschnerError`` and
``OSError`` and nothing else, so a genuine bug keeps its traceback. Classes that describe a
bad *value* also derive from the built-in ``ValueError`` so that existing ``except ValueError``
code keeps working.
"""

from __future__ import annotations

__all__ = [
    "ArgumentError",
    "LargeModelWarning",
    "LutMaterialWarning",
    "MarschnerWarning",
    "DeviceError",
    "HairFileError",
    "LutFormatError",
    "MarschnerError",
    "ParamsError",
    "RenderError",
    "SceneError",
    "UsageError",
]


class MarschnerError(Exception):
    """Base class of every error marschner_wgpu raises on bad input or a missing device."""


class ArgumentError(MarschnerError, ValueError):
    """A function argument is out of range or of the wrong type (the message names it)."""


class ParamsError(ArgumentError):
    """A Marschner parameter is out of range, non-finite or of the wrong type."""


class LutFormatError(MarschnerError):
    """A LUT ``.npz`` file does not follow ``docs/lut-format.md``."""


class HairFileError(MarschnerError):
    """A ``.hair`` file is malformed; the message names the problem and the byte offset."""


class SceneError(MarschnerError):
    """A scene (TOML file or dict) has an unknown key, a wrong type or a bad value."""


class DeviceError(MarschnerError):
    """No usable wgpu adapter, or the scene exceeds the device's limits."""


class RenderError(ArgumentError):
    """The renderer cannot draw this input (non-finite hair points, an unsupported option)."""


class UsageError(MarschnerError):
    """The command line is inconsistent in a way argparse cannot check."""


class MarschnerWarning(UserWarning):
    """Base class of the warnings marschner_wgpu gives (the CLI prints each as one line)."""


class LargeModelWarning(MarschnerWarning):
    """A hair model will need more memory than the machine has, or take very long."""


class LutMaterialWarning(MarschnerWarning):
    """The LUTs given to a ``Renderer`` were baked for other material parameters than the
    scene's (given once per renderer)."""
