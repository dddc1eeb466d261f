"""The strand radius: ``HairModel.point_radius`` (sources, the tip taper), ``with_radius``,
and the radius through transforms, subsets, concatenation, drawable and HAIR round trips
(docs/hair.md, Radius). Expected values are written out from the documented profile, not
computed by the code under test."""

from __future__ import annotations

import numpy as np
import pytest

import marschner_wgpu.hair.model as M
from marschner_wgpu.hair import HairModel, decode_hair, encode_hair, generate_hair
from marschner_wgpu.hair.model import (
    DEFAULT_RADIUS,
    DEFAULT_TAPER,
    DEFAULT_THICKNESS,
    TAPER_TIP_FRACTION,
)


def _line(n_points: int, length: float = 1.0, **kw) -> HairModel:
    """One straight strand of evenly spaced points along +y, root at the origin."""
    y = np.linspace(0.0, length, n_points)
    return HairModel(points=np.column_stack([0 * y, y, 0 * y]), counts=[n_points], **kw)


def test_constants_are_the_documented_physical_sizes():
    assert DEFAULT_RADIUS == 3.5e-4  # 70 µm diameter on a 10 cm head of radius ≈ 1 unit
    assert DEFAULT_TAPER == 0.15 and TAPER_TIP_FRACTION == 0.1
    assert DEFAULT_THICKNESS == 1.0  # cyHairFile's placeholder


def test_taper_profile_root_mid_tip():
    # 21 points at arc length t = 0, 0.05, ..., 1; taper 0.2: full up to t = 0.8, then
    # linear to 0.1 × at t = 1 (t = 0.9 is half way: 1 − 0.9·0.5 = 0.55).
    m = _line(21, length=3.0).with_radius(0.01, taper=0.2)
    r = m.point_radius()
    assert r.dtype == np.float32 and r.shape == (21,)
    np.testing.assert_allclose(r[:17], 0.01, rtol=1e-6)  # root … t = 0.8: full
    np.testing.assert_allclose(r[18], 0.01 * 0.55, rtol=1e-5)  # t = 0.9
    np.testing.assert_allclose(r[19], 0.01 * (1 - 0.9 * 0.75), rtol=1e-5)  # t = 0.95
    np.testing.assert_allclose(r[20], 0.01 * 0.1, rtol=1e-5)  # tip
    assert (np.diff(r) <= 0).all()


def test_taper_follows_arc_length_not_point_index():
    # Unevenly spaced points: the taper zone is the last 15 % of *length*.
    y = np.array([0.0, 0.5, 0.8, 0.85, 0.9, 0.95, 1.0])
    m = HairModel(points=np.column_stack([0 * y, y, 0 * y]), counts=[7])
    want = 3.5e-4 * np.array([1, 1, 1, 1, 1 - 0.9 / 3, 1 - 0.9 * 2 / 3, 0.1])
    np.testing.assert_allclose(m.point_radius(), want, rtol=1e-5)


def test_taper_edges_zero_one_and_degenerate_strands():
    np.testing.assert_allclose(_line(5, taper=0.0).point_radius(), DEFAULT_RADIUS)
    whole = _line(5, taper=1.0).point_radius()  # t = 0, .25, .5, .75, 1
    np.testing.assert_allclose(whole / DEFAULT_RADIUS, [1, 0.775, 0.55, 0.325, 0.1], rtol=1e-5)
    # A strand of zero length, a one-point strand: full radius (no 0/0).
    m = HairModel(points=[[1, 1, 1], [1, 1, 1], [2, 2, 2], [0, 0, 0], [0, 1, 0]],
                  counts=[2, 1, 2])
    np.testing.assert_allclose(m.point_radius(), DEFAULT_RADIUS * np.array([1, 1, 1, 1, 0.1]),
                               rtol=1e-6)
    for bad in (-0.1, 1.5, np.nan):
        with pytest.raises(ValueError, match="taper"):
            _line(3, taper=bad)


def test_taper_is_per_strand_across_blocks():
    # Strands of different lengths side by side, over several blocks: each is tapered by
    # its own length (root full, tip 0.1 ×), and the result equals strand-by-strand.
    m = generate_hair(300, "wavy", seed=3)
    r = m.point_radius()
    off = m.offsets
    np.testing.assert_allclose(r[off[:-1]], DEFAULT_RADIUS, rtol=1e-6)
    np.testing.assert_allclose(r[off[1:] - 1], DEFAULT_RADIUS * 0.1, rtol=1e-5)
    one = np.concatenate([m.subset([s]).point_radius() for s in range(0, 300, 37)])
    small = HairModel.concat([m.subset([s]) for s in range(0, 300, 37)])
    np.testing.assert_array_equal(small.point_radius(), one)
    old = M.BLOCK_POINTS
    try:
        M.BLOCK_POINTS = 100  # ≈ 3 strands per block
        np.testing.assert_allclose(m.subset(np.arange(300)).point_radius(), r, rtol=1e-6)
    finally:
        M.BLOCK_POINTS = old


def test_sources_per_point_thickness_wins_header_default_placeholder():
    pts = [[0, 0, 0], [0, 1, 0], [0, 2, 0]]
    # The placeholder 1.0 (and 0) mean "no size": DEFAULT_RADIUS.
    for d in (1.0, 0.0):
        m = HairModel(points=pts, counts=[3], default_thickness=d, taper=0)
        np.testing.assert_allclose(m.point_radius(), DEFAULT_RADIUS)
    # Any other default thickness is a diameter.
    m = HairModel(points=pts, counts=[3], default_thickness=0.004, taper=0)
    np.testing.assert_allclose(m.point_radius(), 0.002)
    # A per-point thickness (diameter) is used as given, untapered; 0 falls back to the
    # uniform radius, tapered (the tip here).
    m = HairModel(points=pts, counts=[3], thickness=[0.02, 0.01, 0.0], default_thickness=0.004)
    np.testing.assert_allclose(m.point_radius(), [0.01, 0.005, 0.002 * 0.1], rtol=1e-6)
    assert m.with_radius(0.5).point_radius()[2] == pytest.approx(0.05)


def test_with_radius_and_its_errors():
    m = _line(3).with_radius(2e-3, taper=0.0)
    np.testing.assert_allclose(m.point_radius(), 2e-3)
    assert m.with_radius(1e-3).taper == 0.0  # taper kept when not given
    # 0.5 → diameter 1.0 would read as the placeholder: stored one ulp up instead.
    half = _line(3, taper=0.0).with_radius(0.5)
    assert half.default_thickness != 1.0
    np.testing.assert_allclose(half.point_radius(), 0.5, rtol=1e-6)
    np.testing.assert_allclose(decode_hair(encode_hair(half)).with_radius(0.5, 0.0)
                               .point_radius(), 0.5, rtol=1e-6)
    for bad in (0.0, -1.0, np.inf, "x"):
        with pytest.raises(ValueError, match="radius"):
            _line(3).with_radius(bad)


def test_point_radius_is_read_only_and_remembered():
    m = _line(4)
    r = m.point_radius()
    assert r is m.point_radius() and not r.flags.writeable


def test_transformed_scales_the_radius():
    mat = np.diag([3.0, 3.0, 3.0, 1.0])
    m = _line(5, default_thickness=0.004)  # radius 0.002
    t = m.transformed(mat)
    np.testing.assert_allclose(t.point_radius(), 3.0 * m.point_radius(), rtol=1e-6)
    # The placeholder's DEFAULT_RADIUS scales too (not the placeholder 1.0 itself).
    p = _line(5).transformed(mat)
    np.testing.assert_allclose(p.point_radius()[0], 3 * DEFAULT_RADIUS, rtol=1e-6)
    # Per-point thickness scales; a non-uniform scale uses the mean linear scale.
    a = _line(3, thickness=[0.02, 0.01, 0.03]).transformed(np.diag([8.0, 1.0, 1.0, 1.0]))
    np.testing.assert_allclose(a.point_radius(), [0.02, 0.01, 0.03], rtol=1e-6)


def test_subset_drawable_concat_keep_the_radii():
    a = generate_hair(20, "curly", seed=1)
    b = generate_hair(10, "straight", seed=2, radius=1e-3, taper=0.3)
    sel = [7, 2, 19]
    sub = a.subset(sel)
    np.testing.assert_array_equal(
        sub.point_radius(), np.concatenate([a.point_radius()[a.offsets[s]:a.offsets[s + 1]]
                                            for s in sel]))
    c = HairModel.concat([a, b])
    np.testing.assert_array_equal(c.point_radius(),
                                  np.concatenate([a.point_radius(), b.point_radius()]))
    assert HairModel.concat([a, a]).thickness is None  # same radius and taper: no array
    # drawable drops the undrawable strand only; the others keep their radii.
    bad = HairModel(points=np.ones((2, 3)), counts=[2])
    d, skipped = HairModel.concat([a, bad]).drawable()
    assert skipped == 1
    np.testing.assert_array_equal(d.point_radius(), a.point_radius())


def test_hair_round_trip_keeps_the_radii():
    gen = generate_hair(50, "wavy", seed=0, radius=7e-4)
    back = decode_hair(encode_hair(gen))
    assert back.thickness is None
    np.testing.assert_array_equal(back.point_radius(), gen.point_radius())
    per_point = _line(4, thickness=[0.004, 0.004, 0.004, 0.004])
    back = decode_hair(encode_hair(per_point))
    np.testing.assert_array_equal(back.point_radius(), np.float32([0.002] * 4))
    # A concatenation of differently tapered parts stores its radii as thickness.
    c = HairModel.concat([gen, generate_hair(5, seed=1, taper=0.0)])
    np.testing.assert_array_equal(decode_hair(encode_hair(c)).point_radius(), c.point_radius())
