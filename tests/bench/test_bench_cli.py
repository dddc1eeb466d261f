"""Every ``bench`` kind resolves to a function, and ``--help`` of each runs."""

from __future__ import annotations

import importlib

import pytest

from marschner_wgpu.cli import main
from marschner_wgpu.cli.bench import BENCHES


def test_every_documented_kind_is_registered():
    assert set(BENCHES) == {"bake", "render", "effects", "shadows", "accuracy", "furnace",
                            "pathtrace", "frame"}


@pytest.mark.parametrize("kind", sorted(BENCHES))
def test_each_bench_resolves_and_has_help(kind, capsys):
    module, func = BENCHES[kind].split(":")
    assert callable(getattr(importlib.import_module(module), func))
    with pytest.raises(SystemExit) as e:
        main(["bench", kind, "--help"])
    assert e.value.code == 0
    assert f"bench {kind}" in capsys.readouterr().out
