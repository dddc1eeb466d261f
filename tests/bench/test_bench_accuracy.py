"""The accuracy benchmark (``marschner_wgpu.bench.accuracy*``, ``pathtrace.tiles``): its pieces
on tiny inputs. The quick grid's coverage, the CSV's columns and family, the fronts and knee
and the equal-error interpolation on points whose answer is known, the reference cache (a
second call renders nothing: the Mitsuba worker's subprocess is counted), the tile metric on
synthetic images. The real ``--quick`` sweep (Mitsuba and our renderer, minutes) is ``slow``.
"""

from __future__ import annotations

import csv
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from support.expect import require_module

from marschner_wgpu.bench import accuracy as ba
from marschner_wgpu.bench import accuracy_grid as grid
from marschner_wgpu.bench import accuracy_reference as aref
from marschner_wgpu.errors import ArgumentError
from marschner_wgpu.pathtrace import tiles

# --- the grid ------------------------------------------------------------------------------


def test_quick_grid_covers_the_knobs_the_issue_names():
    quick = grid.variants(quick=True)
    assert len(quick) >= 10
    knobs = {v.knob for v in quick}
    assert {"shadows", "multiple_scattering", "shading_rate", "strands", "lod",
            "visibility"} <= knobs
    assert quick[0].name == "default" and not quick[0].overrides
    assert len({v.name for v in grid.variants(quick=False)}) == len(grid.variants(quick=False))
    assert len(grid.QUICK.spp) >= 3 and grid.QUICK.spp == tuple(sorted(grid.QUICK.spp))
    assert grid.FULL.size == 256 and grid.FULL.reference_spp >= 512
    assert set(grid.FULL.spp) == {1, 4, 16, 64, 256}


def test_scene_for_applies_variants_and_names_unknown_keys():
    case = grid.SCENES[0]
    mode = grid.QUICK
    scene, why = ba.scene_for(case, mode)
    assert why is None and scene.render.width == mode.size
    assert scene.hair.strands == mode.strands and not scene.effects.ambient
    half, _ = ba.scene_for(case, mode, grid.Variant("half", strands=0.5))
    assert half.hair.strands == mode.strands // 2
    none, why = ba.scene_for(case, mode, grid.Variant("x", ("effects.no_such_knob=1",)))
    assert none is None and why.startswith("n/a: ") and "no_such_knob" in why
    # drawn: a share of the strands the level of detail draws, min(strands, budget)
    fewer, _ = ba.scene_for(case, mode, grid.Variant("d", drawn=0.5))
    assert fewer.hair.strands == mode.strands and fewer.hair.lod_budget == mode.strands // 2
    full, _ = ba.scene_for(case, grid.FULL, grid.Variant("d", drawn=0.25))
    assert full.hair.lod_budget == min(full.hair.strands, scene.hair.lod_budget) // 4


def test_every_scene_and_variant_of_the_full_grid_loads():
    """A scene case or variant the scene format refuses would be an n/a row of a run that
    takes an hour: each one loads here."""
    for case in grid.SCENES:
        for v in [None, *grid.variants(quick=False)]:
            scene, why = ba.scene_for(case, grid.FULL, v)
            assert why is None, (case.name, v and v.name, why)


def test_the_reference_renders_every_strand():
    """The path tracer gets the real count: our level of detail is one of the measured
    approximations (``bench_accuracy``'s reference scene)."""
    scene, _ = ba.scene_for(grid.SCENES[0], grid.FULL)
    assert scene.hair.styled and scene.hair.lod == "auto"
    assert ba.full_count(scene).hair.lod == "full"
    full = ba.full_count(scene)
    assert ba.full_count(full) is full


# --- fronts and the equal-error interpolation ------------------------------------------------


def test_pareto_front_and_knee_on_known_points():
    pts = [(1.0, 1.0), (2.0, 0.5), (3.0, 0.6), (10.0, 0.1), (100.0, 0.09), (5.0, math.nan)]
    front = ba.pareto_front(pts)
    assert front == [0, 1, 3, 4]  # (3, 0.6) is dominated by (2, 0.5); NaN is left out
    # in log-log the chord from (1, 1) to (100, 0.09) lies farthest below (10, 0.1)
    assert ba.knee(pts, front) == 3
    assert ba.knee(pts, [0, 1]) == 1 and ba.knee(pts, []) is None


def test_equal_error_interpolates_in_log_spp():
    rows = [(1, 0.2, 1.0), (4, 0.1, 4.0), (16, 0.05, 16.0)]
    assert ba.equal_error_seconds(rows, 0.1) == pytest.approx((4.0, "=", 4.0))
    s, rel, spp = ba.equal_error_seconds(rows, 0.075)  # half-way from 4 to 16 in log spp
    assert rel == "=" and spp == pytest.approx(8.0) and s == pytest.approx(8.0)
    assert ba.equal_error_seconds(rows, 0.3) == (1.0, "<", 1.0)
    assert ba.equal_error_seconds(rows, 0.01) == (16.0, ">", 16.0)
    assert ba.equal_error_seconds(list(reversed(rows)), 0.075)[0] == pytest.approx(8.0)
    assert math.isnan(ba.equal_error_seconds([], 0.1)[0])


def _rows():
    case = grid.SCENES[0]
    ours = [ba.new_row("ours", case, n, cost_ms=c, frame_ms=c, flip_ldr=e, ratio_r=1.0,
                    ratio_g=1.0, ratio_b=1.0, worst_tile=1.2, bake_ms=5.0)
            for n, c, e in (("default", 1000.0, 0.1), ("cheap", 100.0, 0.3),
                            ("worse", 2000.0, 0.2))]
    ours.append(ba.new_row("ours", case, "new knob", status="n/a: unknown key"))
    mits = [ba.new_row("mitsuba", case, f"{s} spp", spp=s, bounces=32, cost_ms=t * 1e3,
                    flip_ldr=e, ratio_r=1.0, ratio_g=1.0, ratio_b=1.0, worst_tile=1.0)
            for s, e, t in ((1, 0.2, 1.0), (4, 0.1, 4.0), (16, 0.05, 16.0))]
    mits.append(ba.new_row("mitsuba", case, "16 spp, 2 bounces", spp=16, bounces=2,
                        cost_ms=8e3, flip_ldr=0.15))
    return ours + mits


def test_speedup_is_mitsuba_time_at_our_error_over_our_frame():
    rows = _rows()
    s = ba.speedups(rows, "hair", command=8000.0)
    assert s["seconds"] == pytest.approx(4.0) and s["relation"] == "="
    assert s["frame"] == pytest.approx(4.0) and s["command"] == pytest.approx(0.5)


def test_csv_has_the_columns_and_the_family(tmp_path):
    rows = _rows()
    knees = ba.mark_fronts(rows)
    assert knees[("hair", "ours")]["name"] in ("cheap", "default")
    assert [r["name"] for r in rows if r["front"] and r["family"] == "ours"] == \
        ["default", "cheap"]
    path = tmp_path / "results.csv"
    ba.write_csv(path, rows)
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        read = list(reader)
    assert tuple(reader.fieldnames) == ba.COLUMNS
    assert {r["family"] for r in read} == {"ours", "mitsuba"}
    assert read[3]["status"].startswith("n/a") and read[3]["flip_ldr"] == ""
    assert float(read[0]["flip_ldr"]) == 0.1


def test_markdown_states_the_equal_error_speedup(tmp_path):
    rows = _rows()
    ba.mark_fronts(rows)
    info = {"hair": {"note": "n", "reference_spp": 256, "reference_seconds": 30.0,
                     "cached": True, "noise_floor": 0.04, "noise_floor_hdr": math.nan,
                     "strands": 10, "exposure": 2.0, "command_ms": 8000.0}}
    info["hair"]["speedup"] = ba.speedups(rows, "hair", 8000.0)
    settings = {"mode": grid.QUICK, "adapter": "llvmpipe (Vulkan)", "mitsuba": "3.9.1",
                "hdr_flip": False, "ev": 2.0, "seconds": 60.0}
    md = ba.format_markdown(rows, info, settings)
    assert "equal-error speed-up 4×" in md and "noise floor" in md and "**knee**" in md
    assert "n/a: unknown key" in md
    assert "## What accuracy costs" in ba.readme_section(rows, info, settings)


# --- the tile metric -----------------------------------------------------------------------


def _subject(h=32, w=32):
    img = np.zeros((h, w, 3))
    img[8:24, 4:28] = 0.5  # the subject's box: rows 8..23, columns 4..27
    return img


def test_tile_ratios_find_the_wrong_tile():
    ref = _subject()
    ours = ref.copy()
    ours[8:12, 4:10] *= 2.0  # the first of 4 × 4 tiles (4 rows × 6 columns) twice as bright
    r = tiles.tile_ratios(ours, ref)
    assert r.shape == (4, 4)
    assert r[0, 0] == pytest.approx(2.0)
    assert np.allclose(np.delete(r.ravel(), 0), 1.0)
    assert tiles.worst_tile_ratio(r) == pytest.approx(2.0)
    assert tiles.subject_box(ref) == (8, 24, 4, 28)


def test_tile_ratios_skip_dim_tiles_and_subtract_the_background():
    ref = _subject() + 0.1  # a grey background, subtracted from both
    ref[8:24, 4:28] = 0.1
    ref[8:12, 4:10] = 1.1  # all the light in one tile
    ref[20:24, 22:28] = 0.1 + 0.009  # < 2 % of the light: not measured
    ours = ref.copy()
    ours[20:24, 22:28] = 0.1 + 0.09
    r = tiles.tile_ratios(ours, ref)
    assert r[0, 0] == pytest.approx(1.0)
    assert np.isnan(r[3, 3])
    assert tiles.worst_tile_ratio(r) == pytest.approx(1.0)
    assert np.isnan(tiles.tile_ratios(ours, ref, min_share=1.0)).all()


def test_tile_metric_is_symmetric_in_log_and_checks_its_input():
    assert tiles.worst_tile_ratio(np.array([0.5, 1.9, np.nan])) == 0.5
    assert math.isnan(tiles.worst_tile_ratio(np.full(4, np.nan)))
    assert np.isnan(tiles.tile_ratios(np.zeros((8, 8, 3)), np.zeros((8, 8, 3)))).all()
    with pytest.raises(ArgumentError, match="differ in size"):
        tiles.tile_ratios(np.zeros((8, 8, 3)), np.zeros((8, 9, 3)))
    with pytest.raises(ArgumentError, match="tiles must be a positive integer"):
        tiles.tile_ratios(_subject(), _subject(), tiles=0)
    with pytest.raises(ArgumentError, match="float image"):
        tiles.tile_ratios(np.zeros((8, 8, 3), np.uint8), np.zeros((8, 8, 3)))


def test_image_errors_of_known_images():
    require_module("flip_evaluator", "pip install 'marschner-wgpu[testing]'")
    ref = _subject() * 0.2
    same = ba.image_errors(ref, ref, exposure=2.0)
    assert same["flip_ldr"] == 0.0 and math.isnan(same["flip_hdr"])
    assert same["worst_tile"] == 1.0 and same["ratio_g"] == 1.0
    brighter = ref.copy()
    brighter[..., 0] *= 2.0
    e = ba.image_errors(brighter, ref, exposure=2.0)
    assert e["ratio_r"] == pytest.approx(2.0) and e["ratio_b"] == pytest.approx(1.0)
    assert e["flip_ldr"] > 0.01
    # at -8 EV both images are black on screen: the LDR error vanishes, the ratios do not
    dark = ba.image_errors(brighter, ref, exposure=-8.0)
    assert dark["flip_ldr"] < e["flip_ldr"] / 10 and dark["ratio_r"] == e["ratio_r"]


# --- the reference cache -------------------------------------------------------------------


def test_reference_cache_hit_renders_nothing(monkeypatch, tmp_path):
    """Two calls with the same inputs: the Mitsuba worker runs for the first only (once per
    seed); another spp misses."""
    import subprocess

    from marschner_wgpu.pathtrace import render as pt_render
    from marschner_wgpu.scene import load_scene

    calls = []

    def fake_run(cmd, **kw):  # the worker's contract: film.npy and film.npy.json
        calls.append(cmd)
        out = Path(cmd[-1])
        film = np.zeros((16, 16, 4), np.float32)
        film[4:12, 4:12] = (0.2, 0.1, 0.05, 1.0)
        np.save(out, film)
        out.with_name(out.name + ".json").write_text(
            json.dumps({"load_s": 0.1, "render_s": 0.5, "variant": "scalar_rgb"}))
        return subprocess.CompletedProcess(cmd, 0, "", "")

    monkeypatch.setenv("MARSCHNER_WGPU_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(pt_render, "require_mitsuba", lambda: None)
    monkeypatch.setattr(pt_render.subprocess, "run", fake_run)
    scene = load_scene({}, overrides=["render.width=16", "render.height=16",
                                        "hair.strands=8", "hair.scalp='sphere'"])
    model = scene.hair_model()
    first = aref.converged_reference(scene, model, 4)
    assert len(calls) == 2 and not first["cached"] and first["seconds"] == pytest.approx(1.0)
    assert all(c[0] == sys.executable and "marschner_wgpu.pathtrace.worker" in c for c in calls)
    again = aref.converged_reference(scene, model, 4)
    assert len(calls) == 2 and again["cached"]
    np.testing.assert_array_equal(again["hdr"], first["hdr"])
    assert again["key"] == first["key"] and again["seconds"] == first["seconds"]
    aref.converged_reference(scene, model, 8)
    assert len(calls) == 4


def test_reference_key_follows_the_scene_not_our_settings():
    from marschner_wgpu.scene import load_scene

    base = ["render.width=16", "render.height=16", "hair.strands=4", "hair.scalp='sphere'"]
    a = load_scene({}, overrides=base)
    model = a.hair_model()

    def key(scene, **kw):
        args = {"spp": 4, "bounces": 32, "seeds": (1, 2), **kw}
        return aref.reference_key(aref.reference_inputs(scene, model, **args))

    ours_only = load_scene({}, overrides=[*base, "effects.shadows='none'",
                                            "render.lut_size=64", "render.msaa=1"])
    assert key(ours_only) == key(a)
    assert key(load_scene({}, overrides=[*base, "render.width=32"])) != key(a)
    assert key(load_scene({}, overrides=[*base, "material.eta=1.6"])) != key(a)
    assert key(a, bounces=2) != key(a) and key(a, seeds=(3, 4)) != key(a)


# --- the real quick sweep ------------------------------------------------------------------


@pytest.mark.slow
def test_quick_sweep_writes_both_families(device, tmp_path):
    require_module("mitsuba", "pip install 'marschner-wgpu[reference]'")
    require_module("flip_evaluator", "pip install 'marschner-wgpu[testing]'")
    run = ba.bench_accuracy(tmp_path, quick=True, repeats=1, command=False)
    ours = [r for r in run.rows if r["family"] == "ours" and r["status"] == "ok"]
    mits = [r for r in run.rows if r["family"] == "mitsuba" and r["bounces"] == 32]
    assert len(ours) >= 10 and len(mits) >= 3
    flips = [r["flip_ldr"] for r in sorted(mits, key=lambda r: r["spp"])]
    assert flips[0] > flips[-1]  # error falls with samples
    assert "equal-error speed-up" in run.files["md"].read_text(encoding="utf-8")


def test_missing_flip_evaluator_is_one_line_before_any_work(monkeypatch, capsys, tmp_path):
    """Without the [testing] extra, `bench accuracy` names it in one line and writes nothing."""
    from marschner_wgpu.cli import main

    monkeypatch.setitem(sys.modules, "flip_evaluator", None)  # every import of it now fails
    assert main(["bench", "accuracy", "--quick", "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install 'marschner-wgpu[testing]'" in err[0], err
    assert not (tmp_path / "out").exists()
