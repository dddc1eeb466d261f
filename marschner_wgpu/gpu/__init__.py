"""The GPU layer: the only part of the package, with :mod:`marschner_wgpu.passes`, that
imports wgpu.

- :mod:`.device` — one device per process, adapter choice, pipeline cache, work counters
  (``gpu.stats``) and blocking readbacks.

Everything in :mod:`.device` is re-exported here, so ``from marschner_wgpu import gpu`` then
``gpu.get_device()`` is the usual spelling.
"""

from marschner_wgpu.errors import DeviceError  # noqa: E402,F401  (the error this layer raises)
from marschner_wgpu.gpu.device import *  # noqa: F403
from marschner_wgpu.gpu.device import __all__  # noqa: F401
