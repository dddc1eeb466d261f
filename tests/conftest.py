"""Shared fixtures: one wgpu device per session, and the ``gpu`` marker.

A test marked ``gpu`` (or using ``device``) is skipped with the reason when no adapter exists,
except where lavapipe is expected (``CI=true`` or ``MARSCHNER_EXPECT_LAVAPIPE=1``): there the
missing adapter is a failure, so CI cannot pass by skipping every GPU test.
"""

from __future__ import annotations

import numpy as np
import pytest

# Floating-point trouble in test code and in the reference is an error, not a warning.
np.seterr(all="raise")


@pytest.fixture(scope="session")
def device():
    """The process's wgpu device (``marschner_wgpu.gpu.get_device()``)."""
    from marschner_wgpu import gpu
    from marschner_wgpu.errors import DeviceError
    from marschner_wgpu.testing import lavapipe_expected

    try:
        return gpu.get_device()
    except DeviceError as e:
        if lavapipe_expected():
            pytest.fail(f"lavapipe is expected but no device could be created: {e}")
        pytest.skip(f"no wgpu adapter: {e}")


@pytest.fixture(autouse=True)
def _gpu_marker(request):
    """Tests marked ``gpu`` get the device (and so skip or fail as above)."""
    if request.node.get_closest_marker("gpu") is not None:
        request.getfixturevalue("device")


def pytest_collection_modifyitems(items):
    """Tests that use the ``device`` fixture are ``gpu`` tests (``-m "not gpu"`` drops them)."""
    for item in items:
        if "device" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.gpu)


@pytest.fixture(scope="module")
def renderer(device):
    """A fresh ``Renderer`` per test module (its pipeline, LUT and hair caches warm within a
    module, as an application's would)."""
    from marschner_wgpu.render import Renderer

    return Renderer()
