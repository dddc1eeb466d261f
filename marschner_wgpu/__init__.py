"""marschner_wgpu: physically based hair shading (Marschner et al. 2003) on WebGPU.

Data flows one way: scene → effect plan → (cached) LUT bake → render passes → image.
"""

from .errors import (
    DeviceError,
    HairFileError,
    LutFormatError,
    MarschnerError,
    ParamsError,
    SceneError,
)
from .params import MarschnerParams

__version__ = "0.1.0"

__all__ = [
    "DeviceError",
    "HairFileError",
    "LutFormatError",
    "MarschnerError",
    "MarschnerParams",
    "ParamsError",
    "SceneError",
    "__version__",
]
