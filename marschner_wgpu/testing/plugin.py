"""pytest plugin (loaded automatically through the ``pytest11`` entry point once
``marschner-wgpu[testing]`` is installed).

Fixtures
--------
``renderer``
    A session-wide :class:`marschner_wgpu.Renderer` (so fixtures of any scope can use it).
    With no usable adapter it skips the test with the reason and the fix; it fails instead
    when an adapter is expected (``CI=true`` or ``MARSCHNER_EXPECT_LAVAPIPE=1``).
``golden``
    ``golden(name, image, max_abs=..., max_flip=...)`` compares ``image`` with
    ``<goldens>/<name>.png`` and writes expected/actual/diff PNGs to
    ``<goldens>/../golden-failures/`` on a mismatch. Comparisons run on lavapipe only: on
    another adapter the test is skipped with the adapter named, and it fails instead when
    lavapipe is expected.
``lavapipe``
    The same lavapipe check, for tests that compare images themselves.

Where goldens live (first that applies)
---------------------------------------
1. ``--goldens-dir DIR`` on the command line (relative to the current folder);
2. the ini option ``marschner_goldens = DIR`` (relative to the ini file's folder);
3. ``goldens/`` next to the test file that asks.

``--regenerate-goldens`` writes images as new goldens instead of comparing; the terminal
summary lists every file written, to be reviewed before committing. A missing golden fails.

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
    lavapipe_expected,
)

_REGENERATED = pytest.StashKey[list[Path]]()


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("marschner-wgpu")
    group.addoption("--regenerate-goldens", action="store_true", default=False,
                    help="write images as new golden PNGs instead of comparing; review them "
                         "before committing")
    group.addoption("--goldens-dir", default=None, metavar="DIR",
                    help="folder of the golden PNGs (default: ini marschner_goldens, else "
                         "goldens/ next to each test file)")
    parser.addini("marschner_goldens", "folder of the golden PNGs, relative to the ini file "
                  "(default: goldens/ next to each test file)", default="")


def pytest_configure(config: pytest.Config) -> None:
    config.stash[_REGENERATED] = []


def goldens_dir(config: pytest.Config, test_path: Path) -> Path:
    """The golden folder for a test in ``test_path`` (see the module docstring)."""
    cli = config.getoption("--goldens-dir")
    if cli:
        return Path(cli).resolve()
    ini = str(config.getini("marschner_goldens") or "")
    if ini:
        base = Path(config.inipath).parent if config.inipath else Path(config.rootpath)
        return (base / ini).resolve()
    return test_path.resolve().parent / "goldens"


def _require_lavapipe() -> None:
    from marschner_wgpu import gpu

    if not expect_lavapipe():
        try:
            found = gpu.adapter_info()["name"]
        except Exception as e:  # DeviceError: no adapter at all
            found = f"no adapter ({e})"
        pytest.skip(f"golden images are compared on lavapipe only; this adapter is {found} "
                    "(set MARSCHNER_EXPECT_LAVAPIPE=1 to make this a failure)")


@pytest.fixture(scope="session")
def renderer() -> Any:
    """A shared ``Renderer``; skips (or fails where an adapter is expected) without one."""
    from marschner_wgpu.errors import DeviceError
    from marschner_wgpu.render import Renderer

    try:
        return Renderer()
    except DeviceError as e:
        if lavapipe_expected():
            pytest.fail(f"a wgpu adapter is expected (CI=true or MARSCHNER_EXPECT_LAVAPIPE=1) "
                        f"but none can render: {e}", pytrace=False)
        pytest.skip(f"no usable wgpu adapter, so nothing can be rendered: {e}")


@pytest.fixture
def lavapipe() -> None:
    """Skip unless the adapter is lavapipe; fail when lavapipe is expected and missing."""
    _require_lavapipe()


@pytest.fixture
def golden(request: pytest.FixtureRequest) -> Callable[..., ImageComparison | None]:
    """``golden(name, image, *, max_abs, max_flip, require_lavapipe=True)``."""
    config = request.config
    folder = goldens_dir(config, Path(str(request.path)))
    regenerate = bool(config.getoption("--regenerate-goldens"))

    def check(name: str, image: np.ndarray, *, max_abs: float = DEFAULT_MAX_ABS,
              max_flip: float = DEFAULT_MAX_FLIP,
              require_lavapipe: bool = True) -> ImageComparison | None:
        if require_lavapipe:
            _require_lavapipe()
        path = folder / f"{name}.png"
        result = assert_image_matches_golden(
            image, path, max_abs=max_abs, max_flip=max_flip,
            failure_dir=folder.parent / "golden-failures", regenerate=regenerate)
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
