"""``bench frame``: its rows (issue 21's table plus every evaluation choice), name checks and
the table (no GPU)."""

from __future__ import annotations

import pytest

from marschner_wgpu.bench import frame
from marschner_wgpu.scene import default_scene_path, load_scene


def test_rows_start_with_flat_and_hold_issue_21s_table():
    names = [v.name for v in frame.VARIANTS]
    assert names[0] == "flat"
    for want in ("single (no shadows)", "single + deep (fragment)", "dual + deep (fragment)",
                 "dual + deep (vertex smooth)"):
        assert want in names
    assert len(set(names)) == len(names) and not any("," in n for n in names)  # --variants


@pytest.mark.parametrize("variant", frame.VARIANTS, ids=lambda v: v.name)
def test_every_row_is_a_valid_scene(variant):
    load_scene(default_scene_path(), overrides=list(variant.overrides))


def test_unknown_variant_names_the_known_ones():
    with pytest.raises(ValueError, match=r"unknown frame variant.*'flat'"):
        frame._variants_named(["nope"])
    assert [v.name for v in frame._variants_named(["all per vertex"])] == ["flat",
                                                                         "all per vertex"]


def test_table_shows_ratio_and_passes():
    rows = [{"variant": "flat", "note": "n", "frame_ms": 100.0, "frame_ratio": 1.0,
             "pass_ms": {"hair_oit": 80.0, "oit_composite": 1.0, "tonemap": 2.0}},
            {"variant": "x", "note": "m", "frame_ms": 250.0, "frame_ratio": 2.5,
             "pass_ms": {"shadow_depth+shadow_opacity": 90.0, "eye_splat+eye_resolve": 40.0}}]
    t = frame.format_table(rows)
    assert "| flat | 100 | 1.00 | hair_oit 80, composite 1, tonemap 2 |" in t
    assert "| x | 250 | 2.50 | shadow 90, eye splat 40 |" in t
