"""The accuracy benchmark (marschner_wgpu.bench.accuracy): the ``--quick`` sweep runs in-process
and writes a complete CSV, and its data have the properties numerics guarantee.

One module-scoped quick sweep (64² images, LUTs ≤ 128², medians of 3) feeds every test.
Only properties are asserted, never measured numbers: timings are noisy on lavapipe, and
the numbers move whenever the shading changes.
"""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
from support.expect import require_module

from marschner_wgpu.bench import accuracy as ba

#: Mean FLIP of the analytic path's image against the float64 CPU shading of the same
#: fragments (strand scene): f32 GPU arithmetic, the f16 HDR target and 8-bit output move a
#: few pixels by one 8-bit step, which is a mean FLIP of order 1e-3; a wrong lobe, angle or
#: colour is an order of magnitude above 0.01.
ANALYTIC_FLIP_MAX = 0.01


@pytest.fixture(scope="module")
def sweep(device, tmp_path_factory):
    out = tmp_path_factory.mktemp("accuracy")
    return ba.bench_accuracy(out, quick=True)


@pytest.fixture(scope="module")
def csv_rows(sweep):
    with open(sweep.files["csv"], newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        header = reader.fieldnames
        rows = list(reader)
    return header, rows


def _rows(sweep, scene, **match):
    return [r for r in sweep.rows if r["scene"] == scene
            and all(r[k] == v for k, v in match.items())]


def test_files_written(sweep):
    assert sweep.files["csv"].is_file()
    md = sweep.files["md"].read_text(encoding="utf-8")
    assert "| config |" in md and "Knee of the measured front" in md
    for scene, cfg, _ in sweep.skipped:  # a row the device cannot render is named in the notes
        assert f"scene `{scene}`, `{cfg.label()}`" in md
    if "png" in sweep.files:
        assert sweep.files["png"].read_bytes().startswith(b"\x89PNG")


def test_csv_has_every_column_and_finite_numbers(csv_rows):
    header, rows = csv_rows
    assert list(header[:len(ba.COLUMNS)]) == list(ba.COLUMNS)
    numeric = ("bake_ms", "frame_ms", "lut_max_rel_err", "lut_rms_rel_err", "image_flip",
               "image_psnr")
    for r in rows:
        for k in numeric:
            if r["shading"] == "analytic" and k.startswith("lut_"):
                assert r[k] == "", "analytic rows have no LUT"  # no LUT: not applicable
                continue
            v = float(r[k])
            assert math.isfinite(v), (k, r)
            assert v >= 0.0, (k, r)
        assert float(r["frame_ms"]) > 0
        assert r["reference"]


def test_one_row_per_quick_combination(sweep, csv_rows):
    """Every combination of the quick grid is either a row or skipped with a reason (only
    rgba32float with linear filtering on a device without float32-filterable); none twice."""
    _, rows = csv_rows
    planned = {(scene, c) for scene, cs in ba.quick_grid().items() for c in cs}
    assert sum(len(cs) for cs in ba.quick_grid().values()) == len(planned)
    skipped = {(s, c) for s, c, _ in sweep.skipped}
    for _, c, why in sweep.skipped:
        assert (c.format, c.filter) == ("rgba32float", "linear") and "float32-filterable" in why
    keys = [(r["scene"], r["label"]) for r in rows]
    assert len(keys) == len(set(keys))
    assert len(rows) + len(skipped) == len(planned)
    assert {(s, c.label()) for s, c in planned - skipped} == set(keys)


def test_lut_error_falls_with_size(sweep):
    """On the quick grid's size series (base configuration otherwise), the largest LUT
    reproduces the float64 function better than the smallest, read as the shader reads it
    (``lut_interp_*``: bilinear reconstruction at a fixed probe grid; the interpolation error
    of a piecewise smooth function falls with the texel spacing). The texel-centre error
    ``lut_*_rel_err`` measures the bake and storage only and need not fall."""
    base = ba.quick_grid()["default"][0]
    series = sorted((r for r in _rows(sweep, "default", format=base.format,
                                      filter=base.filter, trt=base.trt, n_axis=base.n_axis,
                                      supersample=base.supersample, shading="lut",
                                      shading_rate=base.shading_rate)),
                    key=lambda r: r["lut_size"])
    assert len(series) >= 2
    small, large = series[0], series[-1]
    assert large["lut_size"] > small["lut_size"]
    assert large["lut_interp_rms_rel_err"] < small["lut_interp_rms_rel_err"]


def test_rgba32float_not_less_accurate_than_rgba16float(sweep):
    """At the texel centres the two formats hold the same f32 bake; f32 storage rounds to
    2^-24 relative, f16 to 2^-11, so rgba32float's error is never the larger."""
    base = ba.quick_grid()["default"][0]
    pairs = {}
    for r in _rows(sweep, "default", lut_size=base.lut_size, filter=base.filter,
                   trt=base.trt, n_axis=base.n_axis, supersample=base.supersample,
                   shading="lut", shading_rate=base.shading_rate):
        pairs[r["format"]] = r
    f16, f32 = pairs["rgba16float"], pairs["rgba32float"]
    assert f32["lut_max_rel_err"] <= f16["lut_max_rel_err"]
    assert f32["lut_rms_rel_err"] <= f16["lut_rms_rel_err"]


def test_nearest_reconstructs_the_lut_worse_than_linear(sweep):
    """At the same LUT, nearest filtering reconstructs the function worse than bilinear at
    the probe points (a piecewise-constant fit has O(h) error, bilinear O(h²) on the smooth
    parts). Image error is not asserted: on a 64² image with MSAA both can be within noise
    of each other, and nothing guarantees their order there."""
    base = ba.quick_grid()["default"][0]
    by_filter = {r["filter"]: r for r in _rows(
        sweep, "default", lut_size=base.lut_size, format=base.format, trt=base.trt,
        n_axis=base.n_axis, supersample=base.supersample, shading="lut",
        shading_rate=base.shading_rate)}
    assert by_filter["nearest"]["lut_interp_rms_rel_err"] > \
        by_filter["linear"]["lut_interp_rms_rel_err"]


def test_main_scenes_are_measured_against_the_analytic_path(sweep):
    """The reference image of the non-strand scenes is the analytic path of the same TRT mode,
    and its own row is marked as the reference (FLIP 0)."""
    for r in sweep.rows:
        if r["scene"] != "strand":
            assert r["reference"] == "analytic", r["label"]
            assert r["is_reference"] == (r["shading"] == "analytic"
                                         and r["shading_rate"] == "fragment"), r["label"]
    refs = [r for r in sweep.rows if r["is_reference"]]
    assert refs and all(r["image_flip"] == 0.0 for r in refs)


def test_analytic_matches_float64_shading(sweep):
    (row,) = _rows(sweep, "strand", shading="analytic", shading_rate="fragment")
    assert row["reference"] == "float64 CPU shading"
    assert row["image_flip"] < ANALYTIC_FLIP_MAX


def test_lut_strand_close_to_float64_shading(sweep):
    """The base LUT configuration on the strand scene against the float64 CPU shading: the
    check that the CPU reference and the renderer agree on geometry, angles and tonemap
    (a mismatch there is a FLIP of order 0.1)."""
    base = ba.quick_grid()["strand"][0]
    (row,) = [r for r in _rows(sweep, "strand") if r["label"] == base.label()]
    assert row["image_flip"] < 0.05


# --- vs path-traced (Mitsuba) columns -----------------------------------------------------


def test_pathtrace_columns_are_finite(sweep):
    """``--quick`` fills ``pt_ratio`` and ``pt_flip`` of every row with finite numbers (Mitsuba
    is in the test environment; under ``CI=true`` its absence fails instead of skipping)."""
    require_module("mitsuba", "pip install 'marschner-wgpu[reference]'")
    for r in sweep.rows:
        for k in ("pt_ratio", "pt_flip"):
            assert isinstance(r[k], float) and math.isfinite(r[k]), (k, r["label"])
        assert r["pt_ratio"] > 0 and 0.0 <= r["pt_flip"] <= 1.0, r["label"]
    assert any("vs path-traced (pt_ratio, pt_flip)" in n for n in sweep.notes)


@pytest.mark.parametrize("how", ["no-pathtrace", "missing"])
def test_pathtrace_columns_not_measured(device, tmp_path, monkeypatch, how):
    """``--no-pathtrace``, or Mitsuba missing, leaves "—" in both columns and says why in one
    note (missing: which extra to install). One analytic row keeps this cheap."""
    import marschner_wgpu.pathtrace as pt
    from marschner_wgpu.extras import MissingDependencyError

    monkeypatch.setattr(ba, "quick_grid", lambda: {"strand": [ba.Config(shading="analytic")]})
    if how == "missing":
        def missing():
            raise MissingDependencyError("marschner-wgpu reference needs mitsuba, which is not "
                                         "installed: pip install 'marschner-wgpu[reference]'")
        monkeypatch.setattr(pt, "require_mitsuba", missing)
    run = ba.bench_accuracy(tmp_path, quick=True, pathtrace=how != "no-pathtrace")
    (row,) = run.rows
    assert row["pt_ratio"] == row["pt_flip"] == ba.NOT_MEASURED == "—"
    with open(run.files["csv"], newline="", encoding="utf-8") as fh:
        (csv_row,) = list(csv.DictReader(fh))
    assert csv_row["pt_ratio"] == csv_row["pt_flip"] == "—"
    (note,) = [n for n in run.notes if "path-traced" in n]
    assert ("--no-pathtrace" if how == "no-pathtrace" else "[reference]") in note


# --- pure helpers --------------------------------------------------------------------------


def test_pareto_front_and_knee():
    pts = [(1.0, 1.0), (2.0, 0.1), (3.0, 0.09), (2.5, 0.5), (10.0, 0.08), (0.5, 2.0)]
    front = ba.pareto_front(pts)
    assert front == [5, 0, 1, 2, 4]  # (2.5, 0.5) is dominated by (2.0, 0.1)
    assert ba.knee(pts, front) == 1  # the error stops falling fast after (2.0, 0.1)
    assert ba.knee(pts, []) is None


def test_lut_errors_definition():
    """Relative error per channel over texels above 1e-3 of the channel max, max over
    channels; a tiny texel below the floor does not count."""
    def arrays(scale):
        m = np.ones((16, 16, 4))
        n_r = np.ones((16, 16))
        n_r[0, 0] = 1e-6  # below the floor
        return {"M": m, "N_R": n_r * scale, "N_TT": np.ones((16, 16, 3)),
                "N_TRT": np.ones((16, 16, 3))}

    ref = arrays(1.0)
    test = arrays(1.0)
    test["N_R"] = test["N_R"] * 1.01
    test["N_R"][0, 0] = 1.0  # huge relative error, but excluded
    e = ba.lut_errors(test, ref, ("R", "TT", "TRT"))
    assert e["lut_max_rel_err"] == pytest.approx(0.01)
    assert e["lut_worst_channel"] == "N_R"
    assert e["lut_rms_rel_err"] == pytest.approx(0.01)


def test_lut_interp_errors_equal_texel_errors_at_the_probe_size():
    """At N = P and supersample 1 the probe points are the LUT's own texel centres, where
    both filters read the texel itself: the reconstruction errors equal the texel errors."""
    from marschner_wgpu import MarschnerParams, lut

    params = MarschnerParams()
    ref = {k: v.astype(np.float64) if v.dtype.kind == "f" else v
           for k, v in lut.bake_numpy(params, 16, 16).items()}
    test = {k: (v * 1.001 if k in ("M", "N_R", "N_TT", "N_TRT") else v) for k, v in ref.items()}
    for filt in ("linear", "nearest"):
        e = ba.lut_errors(test, ref, ("R", "TT", "TRT"), ref, filt)
        assert e["lut_interp_max_rel_err"] == pytest.approx(e["lut_max_rel_err"], rel=1e-9)
        assert e["lut_interp_rms_rel_err"] == pytest.approx(e["lut_rms_rel_err"], rel=1e-9)


def test_missing_flip_evaluator_is_one_line_before_any_work(monkeypatch, capsys, tmp_path):
    """After a plain install (no [testing]), `bench accuracy` says which extra to install
    instead of dying with ModuleNotFoundError after work."""
    import sys

    from marschner_wgpu.cli import main

    monkeypatch.setitem(sys.modules, "flip_evaluator", None)  # every import of it now fails
    assert main(["bench", "accuracy", "--quick", "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install 'marschner-wgpu[testing]'" in err[0], err
    assert not (tmp_path / "out").exists()
