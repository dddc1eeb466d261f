"""Tests of marschner_wgpu.hair.model: validation, tangents, index buffers and derived models."""

from __future__ import annotations

import numpy as np
import pytest
from support.hair_models import random_model

from marschner_wgpu.hair import FALLBACK_TANGENT, PRIMITIVE_RESTART, HairModel

R = PRIMITIVE_RESTART


@pytest.fixture(autouse=True)
def _fp_raise():
    with np.errstate(all="raise"):
        yield


# --------------------------------------------------------------------------------------------
# The model
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"points": np.zeros((4, 3)), "counts": [2, 3]}, "counts sums to 5.*points has 4"),
        ({"points": np.zeros((4, 2)), "counts": [4]}, r"points must have shape \(N, 3\)"),
        ({"points": [[0, 0, np.nan]], "counts": [1]}, r"points\[0\] is not finite"),
        ({"points": [[0, 0, 1e39]], "counts": [1]}, "points has values beyond the float32"),
        ({"points": np.zeros((2, 3)), "counts": [2, 0]}, r"counts\[1\] = 0"),
        ({"points": np.zeros((2, 3)), "counts": [1.5, 0.5]}, "counts must hold whole"),
        ({"points": np.zeros((2, 3)), "counts": [2], "thickness": [1, -1]}, "thickness.*negative"),
        ({"points": np.zeros((2, 3)), "counts": [2], "colors": np.zeros((3, 3))}, "colors has 3"),
        ({"points": np.zeros((2, 3)), "counts": [2], "default_color": (1, 1)}, "default_color"),
        ({"points": np.zeros((2, 3)), "counts": [2], "transparency": [0, np.inf]}, "transp"),
    ],
)
def test_model_validation(kwargs, message):
    with pytest.raises(ValueError, match=message):
        HairModel(**kwargs)


def test_model_is_read_only_and_copies():
    pts = np.zeros((2, 3), dtype=np.float32)
    m = HairModel(points=pts, counts=[2])
    pts[0, 0] = 5.0
    assert m.points[0, 0] == 0.0
    with pytest.raises(ValueError):
        m.points[0, 0] = 1.0


def test_sizes_offsets_bounds():
    m = random_model([3, 1, 2])
    assert (m.n_strands, m.n_points) == (3, 6)
    assert m.offsets.tolist() == [0, 3, 4, 6]
    assert m.strand_ids().tolist() == [0, 0, 0, 1, 2, 2]
    np.testing.assert_array_equal(m.strand(-1), m.points[4:6])
    lo, hi = m.bounds()
    np.testing.assert_array_equal(lo, m.points.min(axis=0))
    np.testing.assert_array_equal(hi, m.points.max(axis=0))
    with pytest.raises(ValueError, match="no points"):
        HairModel(points=np.zeros((0, 3)), counts=[]).bounds()


def _strands(*strands) -> HairModel:
    return HairModel(points=np.concatenate(strands), counts=[len(s) for s in strands])


def test_tangents_unit_and_root_to_tip():
    rng = np.random.default_rng(7)
    m = random_model(rng.integers(1, 12, 300), seed=7)
    t = m.tangents()
    assert t.dtype == np.float32 and t.shape == (m.n_points, 3)
    np.testing.assert_allclose(np.linalg.norm(t, axis=1), 1.0, atol=1e-6)
    seg = np.diff(m.points.astype(np.float64), axis=0)
    inside = np.ones(m.n_points - 1, dtype=bool)
    inside[m.offsets[1:-1] - 1] = False  # no segment joins two strands
    # Random polylines fold sharply; the tangent still never points back along a neighbour.
    assert (np.einsum("ij,ij->i", t[:-1], seg)[inside] >= 0).all()  # outgoing segment
    assert (np.einsum("ij,ij->i", t[1:], seg)[inside] >= 0).all()  # incoming segment


def test_tangents_degenerate_strands():
    x = np.array([1.0, 0.0, 0.0])
    m = _strands(
        np.array([[0, 0, 0], [0, 0, 0], [1, 0, 0], [1, 0, 0], [2, 0, 0], [2, 0, 0]]),  # repeats
        np.array([[5, 5, 5]] * 4),  # all identical
        np.array([[3, 3, 3]]),  # a single point
        np.array([[0, 0, 0], [1, 0, 0], [0, 0, 0]]),  # exact hairpin
    )
    t = m.tangents()
    assert np.isfinite(t).all()
    np.testing.assert_allclose(t[:6], np.tile(x, (6, 1)))
    np.testing.assert_array_equal(t[6:11], np.tile(FALLBACK_TANGENT, (5, 1)))
    np.testing.assert_allclose(t[11:], [x, -x, -x])  # the hairpin's apex takes the way out


def test_tangents_bisect_uneven_spacing():
    # A right angle with unequal arms: the bisector, not the length-weighted difference.
    m = _strands(np.array([[0, 0, 0], [10, 0, 0], [10, 1, 0]]))
    np.testing.assert_allclose(m.tangents()[1], [np.sqrt(0.5), np.sqrt(0.5), 0], rtol=1e-6)


def test_tangents_vectorised_scale():
    m = random_model(np.full(20000, 8), seed=1)
    t = m.tangents()
    np.testing.assert_allclose(np.linalg.norm(t, axis=1), 1.0, atol=1e-6)


def test_drawable_skips_and_counts():
    good3 = np.array([[0, 0, 0], [0, 1, 0], [0, 2, 0]])
    good2 = np.array([[1, 0, 0], [1, 1, 0]])
    m = _strands(np.array([[9, 9, 9]]), good3, np.array([[4, 4, 4]] * 2), good2)
    d, skipped = m.drawable()
    assert skipped == 2
    assert d.counts.tolist() == [3, 2]
    np.testing.assert_array_equal(d.points, np.concatenate([good3, good2]))
    same, none = d.drawable()
    assert same is d and none == 0


def test_line_strip_indices():
    m = random_model([3, 1, 2, 4])
    idx = m.line_strip_indices()
    assert idx.dtype == np.uint32
    assert idx.tolist() == [0, 1, 2, R, 4, 5, R, 6, 7, 8, 9]
    assert random_model([1, 3, 1]).line_strip_indices().tolist() == [1, 2, 3]
    assert random_model([1, 1]).line_strip_indices().size == 0


def test_subset_and_concat():
    m = random_model([3, 1, 2], thickness=True)
    s = m.subset([2, 0])
    assert s.counts.tolist() == [2, 3]
    np.testing.assert_array_equal(s.points, np.concatenate([m.points[4:6], m.points[0:3]]))
    np.testing.assert_array_equal(s.thickness, np.concatenate([m.thickness[4:6], m.thickness[:3]]))
    np.testing.assert_array_equal(m.subset([False, True, False]).points, m.points[3:4])
    with pytest.raises(IndexError):
        m.subset([3])
    other = HairModel(
        points=np.ones((2, 3)),
        counts=[2],
        default_thickness=0.75,
        default_transparency=m.default_transparency,
        default_color=m.default_color,
    )
    c = HairModel.concat([m, other])
    assert c.counts.tolist() == [3, 1, 2, 2]
    np.testing.assert_array_equal(c.thickness[:6], m.thickness)
    np.testing.assert_array_equal(c.thickness[-2:], [0.75, 0.75])  # other's default
    assert c.colors is None and c.transparency is None  # same defaults: no arrays needed
    # Defaults that differ become a per-point array holding each model's default.
    white = HairModel(points=np.ones((1, 3)), counts=[1], default_color=(1, 1, 1))
    c2 = HairModel.concat([m, white])
    np.testing.assert_array_equal(c2.colors[-1], [1, 1, 1])
    np.testing.assert_array_equal(c2.colors[0], m.default_color)


def test_transformed():
    m = random_model([3, 2], thickness=True)
    mat = np.diag([2.0, 2.0, 2.0, 1.0])
    mat[:3, 3] = [1.0, -2.0, 3.0]
    t = m.transformed(mat)
    np.testing.assert_allclose(t.points, 2.0 * m.points + [1.0, -2.0, 3.0], rtol=1e-6)
    np.testing.assert_allclose(t.thickness, 2.0 * m.thickness, rtol=1e-6)
    assert t.default_thickness == pytest.approx(0.5)
    with pytest.raises(ValueError, match="affine"):
        m.transformed(np.ones((4, 4)))
    with pytest.raises(ValueError, match="float32 range"):
        m.transformed(np.diag([1e39, 1e39, 1e39, 1.0]))
