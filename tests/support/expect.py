"""What a test needs beyond the core package (an optional extra, Mesa's GL libraries), and
what happens when it is missing: a skip with the reason on a developer's machine, a failure
where the environment says everything must run (``CI=true`` or
``MARSCHNER_EXPECT_LAVAPIPE=1``, as ``marschner_wgpu.testing.lavapipe_expected``), so CI
cannot pass by skipping."""

from __future__ import annotations

import importlib.util

import pytest

from marschner_wgpu.testing import lavapipe_expected


def skip_unless(available: bool, reason: str) -> None:
    """Return when ``available``; else skip with ``reason``, or fail where CI expects it."""
    if available:
        return
    if lavapipe_expected():
        pytest.fail(f"{reason} (CI=true / MARSCHNER_EXPECT_LAVAPIPE=1: this test must run, "
                    "not skip)", pytrace=False)
    pytest.skip(reason)


def require_module(module: str, install: str) -> None:
    """:func:`skip_unless` the optional ``module`` is importable (``install`` says how)."""
    skip_unless(importlib.util.find_spec(module) is not None,
                f"{module} is not installed: {install}")
