"""The curve file's vectorised writer against the per-strand definition (a loop over strands,
``np.savetxt`` with ``%.9g``): byte for byte, on strands with duplicate points, one-point and
all-duplicate (undrawable) strands and per-point radii."""

from __future__ import annotations

import io

import numpy as np

from marschner_wgpu.hair import HairModel
from marschner_wgpu.pathtrace import mitsuba_scene as ms


def _by_definition(model: HairModel, radii: np.ndarray) -> tuple[list[np.ndarray], str]:
    strands = []
    for s in range(model.n_strands):
        p = model.points[model.offsets[s]:model.offsets[s + 1]].astype(np.float64)
        r = radii[model.offsets[s]:model.offsets[s + 1]]
        if len(p) >= 2:
            keep = np.concatenate([[True], np.any(p[1:] != p[:-1], axis=1)])
            p, r = p[keep], r[keep]
        if len(p) < 2:
            continue
        p = np.concatenate([[2 * p[0] - p[1]], p, [2 * p[-1] - p[-2]]])
        strands.append(np.column_stack([p, np.concatenate([[r[0]], r, [r[-1]]])]))
    blocks = []
    for cp in strands:
        text = io.StringIO()
        np.savetxt(text, cp, fmt="%.9g")
        blocks.append(text.getvalue())
    return strands, "\n".join(blocks)


def _model(seed: int = 3) -> HairModel:
    rng = np.random.default_rng(seed)
    counts = rng.integers(1, 9, size=300)
    counts[:4] = (1, 1, 2, 5)
    pts = rng.normal(size=(int(counts.sum()), 3)).astype(np.float32)
    dup = rng.random(len(pts)) < 0.25  # about one point in four repeats the one before
    dup[0] = False
    for i in np.nonzero(dup)[0]:
        pts[i] = pts[i - 1]
    pts[4:7] = pts[4]  # strand 3 (five points): its first three equal
    return HairModel(points=pts, counts=counts, thickness=rng.uniform(1e-4, 1e-3, len(pts)))


def test_control_points_and_file_are_the_per_strand_definition(tmp_path):
    model = _model()
    radii = ms.strand_radii(model)
    want_cp, want_text = _by_definition(model, radii)
    got_cp = ms.curve_control_points(model, radii)
    assert len(got_cp) == len(want_cp) < model.n_strands  # some strands are undrawable
    for got, want in zip(got_cp, want_cp, strict=True):
        np.testing.assert_array_equal(got, want)
    assert ms.write_curves(model, tmp_path / "c.txt") == len(want_cp)
    assert (tmp_path / "c.txt").read_text(encoding="ascii") == want_text


def test_no_drawable_strand_writes_an_empty_file(tmp_path):
    model = HairModel(points=[[0, 0, 0], [1, 1, 1], [1, 1, 1]], counts=[1, 2])
    assert ms.curve_control_points(model, ms.strand_radii(model)) == []
    assert ms.write_curves(model, tmp_path / "c.txt") == 0
    assert (tmp_path / "c.txt").read_text() == ""
