"""Shared fixtures: one wgpu device and one ``Renderer`` per session, and the ``gpu`` marker.

A test marked ``gpu`` (or using ``device``) is skipped with the reason when no adapter exists,
except where lavapipe is expected (``CI=true`` or ``MARSCHNER_EXPECT_LAVAPIPE=1``): there the
missing adapter is a failure, so CI cannot pass by skipping every GPU test.

Workers: ``pyproject.toml`` runs the suite in ``-n auto`` pytest-xdist workers, one file per
worker at a time (``--dist loadfile``, so a module's fixtures are built once); "session"
fixtures are then per worker (each worker process has its own device, as any process does).
The files that take longest are handed out first (:data:`LONGEST_FIRST`), so that no worker
is left with one of them at the end. ``-n 0`` runs everything in one process;
``--regenerate-goldens`` does so too, so that the summary lists every golden written.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

# The persistent on-disk cache (marschner_wgpu.cache) is off for the suite and its subprocesses:
# tests must not fill the user's cache folder, and tests that count a fresh bake's dispatches
# must not be served a stored bake. Tests of the cache itself set their own tmp folders.
os.environ["MARSCHNER_WGPU_CACHE"] = "off"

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


@pytest.fixture(scope="session")
def child_cache(tmp_path_factory):
    """A persistent-cache folder (``MARSCHNER_WGPU_CACHE``) for the child processes of this
    worker's tests, as a user's processes share theirs: what one child computes (plan bounds,
    bakes, grooms, wgpu.h's parse) the next one reads. Never the user's folder; the test
    processes themselves keep the cache off (above)."""
    return tmp_path_factory.mktemp("child-cache")


@pytest.fixture(autouse=True)
def _gpu_marker(request):
    """Tests marked ``gpu`` get the device (and so skip or fail as above)."""
    if request.node.get_closest_marker("gpu") is not None:
        request.getfixturevalue("device")


#: Test files that take longest, longest first: each file's setup, call and teardown times
#: summed (``--durations=0``, the whole suite in 2 workers on 2 cores, lavapipe, 2026-12-22).
#: An xdist worker starts on them while the other takes the many short files, and the short
#: ones fill the end. pyproject.toml passes ``--no-loadscope-reorder``: without it xdist
#: orders the files by their number of tests, which put the slow few-test files (the memory
#: subprocesses, the fresh virtual environment) last, as a tail of one busy worker.
LONGEST_FIRST = (
    "tests/plan/test_effects.py",              # 49 s: renders of the default scene per plan
    "tests/render/test_shadows.py",            # 42 s
    "tests/render/test_memory.py",             # 40 s: ≈ 1 050 renders in subprocesses
    "tests/render/test_coverage.py",           # 31 s: the close-up golden, 120 000 strands
    "tests/bench/test_bench_pathtrace.py",     # 29 s: two Mitsuba references
    "tests/render/test_render.py",             # 27 s
    "tests/package/test_hard_cases.py",        # 26 s
    "tests/testing/test_consumer_example.py",  # 19 s: a fresh virtual environment
    "tests/plan/test_plan.py",                 # 19 s
    "tests/testing/test_testing.py",           # 18 s: pytest in subprocesses
    "tests/bench/test_bench_effects.py",       # 16 s
    "tests/render/test_renderer_luts.py",      # 11 s
    "tests/model/test_furnace.py",             # 11 s
    "tests/render/test_render_analytic.py",    # 10 s
    "tests/cli/test_hair_cli.py",              # 10 s
    "tests/cache/test_two_processes.py",       # 8 s
)


@pytest.hookimpl(tryfirst=True)
def pytest_cmdline_main(config):
    """``--regenerate-goldens`` runs in one process (before xdist reads ``-n``): the files
    written are listed by the process that wrote them."""
    if (config.getoption("--regenerate-goldens", False) and not hasattr(config, "workerinput")
            and config.pluginmanager.hasplugin("xdist")):
        config.option.numprocesses = 0
        config.option.dist = "no"


def pytest_collection_modifyitems(config, items):
    """Tests that use the ``device`` fixture are ``gpu`` tests (``-m "not gpu"`` drops them).
    Under xdist, the files of :data:`LONGEST_FIRST` come first (the same order in every
    worker, as xdist requires)."""
    for item in items:
        if "device" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.gpu)
    if hasattr(config, "workerinput"):
        rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
        items.sort(key=lambda item: rank.get(item.nodeid.split("::")[0], len(rank)))


@pytest.fixture(scope="session")
def renderer(device):
    """One ``Renderer`` for the session (per worker): its hair models, GPU buffers and passes
    stay warm from module to module, as an application's would (its caches are bounded). No
    test changes its state; a test that needs a fresh one makes its own ``Renderer()``."""
    from marschner_wgpu.render import Renderer

    return Renderer()
