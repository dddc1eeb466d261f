"""``marschner-wgpu bench effects``: the quick run prints a table with every expected row and
finite numbers. Timings are not asserted (a shared CPU adapter varies ±40 %)."""

from __future__ import annotations

import math

import pytest

from marschner_wgpu.bench import effects as be


def _table_rows(text: str) -> list[list[str]]:
    lines = [ln for ln in text.splitlines() if ln.startswith("| ")]
    header, body = lines[0], lines[1:]
    assert header.startswith("| scene | variant |")
    return [[c.strip() for c in ln.strip("|").split("|")] for ln in body]


def _number(cell: str) -> float | None:
    return None if cell == "—" else float(cell)


def test_quick_bench_has_every_row_with_finite_numbers(device, capsys):
    assert be.run_bench_effects(["--quick"]) == 0
    rows = _table_rows(capsys.readouterr().out)
    want = [(s, v.name) for s in be.QUICK["scenes"] for v in be.VARIANTS]
    assert [(r[0], r[1]) for r in rows] == want
    for r in rows:
        frame_ms, frame_x, bake_ms, bake_x = (_number(c) for c in r[4:8])
        assert frame_ms is not None and math.isfinite(frame_ms) and frame_ms > 0, r
        assert frame_x is not None and math.isfinite(frame_x) and frame_x > 0, r
        if "bake_m" in r[3]:  # the plan bakes: both bake figures are numbers
            assert bake_ms is not None and math.isfinite(bake_ms) and bake_ms > 0, r
            assert bake_x is not None and math.isfinite(bake_x) and bake_x > 0, r
        else:
            assert bake_ms is None and bake_x is None, r
        if r[1] == "full":
            assert frame_x == 1.0 and bake_x == 1.0
    kk = [r for r in rows if r[1] == "kajiya-kay"]
    assert kk and all(r[2] == "—" and "bake_m" not in r[3] for r in kk)
    dark = [r for r in rows if r[1] == "dark hair, culled"]
    assert dark and all("culled TT, TRT" in r[2] for r in dark)


def test_variants_are_data(device, monkeypatch):
    """A new variant (issue 9's shadow modes will add some) is one entry; it becomes a row."""
    monkeypatch.setattr(be, "VARIANTS", list(be.VARIANTS))
    be.add_variant(be.Variant("no ambient", ("effects.ambient=false",), "test row"))
    with pytest.raises(ValueError, match="already exists"):
        be.add_variant(be.Variant("full"))
    rows = be.bench_effects(["default"], [be.VARIANTS[0], be.VARIANTS[-1]],
                            be.QUICK["overrides"], repeats=5)
    assert [r["variant"] for r in rows] == ["full", "no ambient"]
    assert rows[0]["frame_ratio"] == 1.0 and math.isfinite(rows[1]["frame_ratio"])


@pytest.mark.parametrize("argv", [["--variants", "nope"], ["--scenes", "nope"]])
def test_bad_names_are_usage_errors(device, argv, capsys):
    with pytest.raises(SystemExit) as e:
        be.run_bench_effects(["--quick", *argv])
    assert e.value.code == 2
    assert "expected names from" in capsys.readouterr().err


def test_bench_cli_dispatches_effects():
    from marschner_wgpu.cli.bench import BENCHES

    assert BENCHES["effects"] == "marschner_wgpu.bench.effects:run_bench_effects"
