"""pytest plugin (loaded automatically through the ``pytest11`` entry point).

- ``--regenerate-goldens``: the ``golden`` fixture writes images as new goldens instead of
  comparing; the terminal summary lists every file written, to be reviewed before committing.
- ``golden``: ``golden(name, image, max_abs=..., max_flip=...)`` compares ``image`` with
  ``<rootdir>/tests/goldens/<name>.png``, writing expected/actual/diff PNGs to
  ``<rootdir>/tests/golden-failures/`` on a mismatch. Comparisons run on lavapipe only: on
  another adapter the test is skipped with the adapter named, and it fails instead when
  lavapipe is expected (``CI=true`` or ``MARSCHNER_EXPECT_LAVAPIPE=1``).
- ``lavapipe``: a fixture that does the same check for tests that compare images themselves.

Importing this module is cheap: wgpu is imported only when a fixture needs the adapter.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from marschner_wgpu.testing import (
    DEFAULT_MAX_ABS,
    DEFAULT_MAX_FLIP,
    ImageComparison,
    assert_image_matches_golden,
    expect_lavapipe,
)

_REGENERATED = pytest.StashKey[list[Path]]()


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("marschner-wgpu")
    group.addoption("--regenerate-goldens", action="store_true", default=False,
                    help="write images as new golden PNGs (tests/goldens/) instead of "
                         "comparing; review them before committing")


def pytest_configure(config: pytest.Config) -> None:
    config.stash[_REGENERATED] = []


def _require_lavapipe() -> None:
    from marschner_wgpu import gpu

    if not expect_lavapipe():
        try:
            found = gpu.adapter_info()["name"]
        except Exception as e:  # DeviceError: no adapter at all
            found = f"no adapter ({e})"
        pytest.skip(f"golden images are compared on lavapipe only; this adapter is {found} "
                    "(set MARSCHNER_EXPECT_LAVAPIPE=1 to make this a failure)")


@pytest.fixture
def lavapipe() -> None:
    """Skip unless the adapter is lavapipe; fail when lavapipe is expected and missing."""
    _require_lavapipe()


@pytest.fixture
def golden(request: pytest.FixtureRequest) -> Callable[..., ImageComparison | None]:
    """``golden(name, image, *, max_abs, max_flip, require_lavapipe=True)``."""
    config = request.config
    root = Path(config.rootpath)
    regenerate = bool(config.getoption("--regenerate-goldens"))

    def check(name: str, image: np.ndarray, *, max_abs: float = DEFAULT_MAX_ABS,
              max_flip: float = DEFAULT_MAX_FLIP,
              require_lavapipe: bool = True) -> ImageComparison | None:
        if require_lavapipe:
            _require_lavapipe()
        path = root / "tests" / "goldens" / f"{name}.png"
        result = assert_image_matches_golden(
            image, path, max_abs=max_abs, max_flip=max_flip,
            failure_dir=root / "tests" / "golden-failures", regenerate=regenerate)
        if regenerate:
            config.stash[_REGENERATED].append(path)
        return result

    return check


def pytest_terminal_summary(terminalreporter: Any, exitstatus: int,
                            config: pytest.Config) -> None:
    written = config.stash.get(_REGENERATED, [])
    if written:
        terminalreporter.write_sep("=", f"{len(written)} golden image(s) regenerated")
        for path in written:
            terminalreporter.write_line(f"  {path}")
        terminalreporter.write_line("Look at each one before committing it.")
