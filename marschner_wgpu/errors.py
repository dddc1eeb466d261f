"""Exception types raised by marschner_wgpu.

Every error a user can provoke with bad input is one of these, so an application can catch
``MarschnerError`` and show the one-line message; the CLI does exactly that.
``MarschnerParams`` raises the built-in ``ValueError`` (as the issue contract asks);
``ParamsError`` is a subclass of both, so either ``except`` works.
"""

from __future__ import annotations


class MarschnerError(Exception):
    """Base class of every error marschner_wgpu raises on bad input or a missing device."""


class ParamsError(MarschnerError, ValueError):
    """A Marschner parameter is out of range, non-finite or of the wrong type."""


class LutFormatError(MarschnerError):
    """A LUT ``.npz`` file does not follow ``docs/lut-format.md``."""


class HairFileError(MarschnerError):
    """A ``.hair`` file is malformed; the message names the problem and the byte offset."""


class SceneError(MarschnerError):
    """A scene (TOML file or dict) has an unknown key, a wrong type or a bad value."""


class DeviceError(MarschnerError):
    """No usable wgpu adapter, or the scene exceeds the device's limits."""
