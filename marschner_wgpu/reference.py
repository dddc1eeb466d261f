"""``marschner_wgpu.reference``: the documented import path of the float64 reference.

The module lives in :mod:`marschner_wgpu.model.reference` (the CPU model); importing this
path gives that very module object (not a copy), so ``marschner_wgpu.reference is
marschner_wgpu.model.reference``.
"""

import sys

from marschner_wgpu.model import reference as _reference

sys.modules[__name__] = _reference
