"""Fixtures of the path-traced reference tests: ``mitsuba`` (skip, or fail on CI, without
Mitsuba 3) and ``cli_main`` (the command line with ``reference`` and ``compare`` registered)."""

from __future__ import annotations

import importlib.util
import os

import pytest

MISSING = "Mitsuba 3 is not installed: pip install 'marschner-wgpu[reference]'"


def mitsuba_expected() -> bool:
    """CI (``CI=true``) must run the reference tests: there a missing Mitsuba fails them."""
    return (os.environ.get("CI", "").lower() == "true"
            or os.environ.get("MARSCHNER_EXPECT_MITSUBA") == "1")


@pytest.fixture(scope="session")
def mitsuba():
    """Nothing when Mitsuba 3 is importable; else skip, or fail where it is expected."""
    if importlib.util.find_spec("mitsuba") is None:
        if mitsuba_expected():
            pytest.fail(f"{MISSING} (CI=true: the reference and parity tests must run)")
        pytest.skip(MISSING)


@pytest.fixture
def cli_main(monkeypatch):
    """``marschner_wgpu.cli.main`` with ``reference`` and ``compare`` registered (until
    ``cli.SUBCOMMANDS`` lists them itself)."""
    from marschner_wgpu import cli

    subs = list(cli.SUBCOMMANDS)
    for name, target in (("reference", "marschner_wgpu.cli.reference:configure"),
                         ("compare", "marschner_wgpu.cli.compare:configure")):
        if name not in [s[0] for s in subs]:
            subs.append((name, f"{name} (test registration)", target))
    monkeypatch.setattr(cli, "SUBCOMMANDS", subs)
    return cli.main
