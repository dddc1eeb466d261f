"""The float64 coverage functions (marschner_wgpu.model.coverage): the invariants the GPU
coverage is built on, checked on the functions themselves (no GPU)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from marschner_wgpu.model import coverage as cov


@pytest.mark.parametrize("angle_deg", [0.0, 10.0, 30.0, 45.0, 60.0, 89.0, 135.0, 200.0])
@pytest.mark.parametrize("width", [0.0, 0.25, 0.7, 1.0, 3.0, 7.5])
@pytest.mark.parametrize("offset", [0.0, 0.13, 0.5, 0.77])
def test_ribbon_coverage_of_one_column_sums_to_w_over_f(angle_deg, width, offset):
    # The pixel centres of one major-axis column lie f apart along the normal; their
    # footprints tile the normal axis, so the coverages sum to w/f (w·L over f·L columns).
    a = math.radians(angle_deg)
    u = np.array([math.cos(a), math.sin(a)])
    f = max(abs(u[0]), abs(u[1]))
    d = offset * f + f * np.arange(-20, 21)
    got = cov.ribbon_coverage(width, u, d).sum()
    assert got == pytest.approx(width / f, abs=1e-12)


@pytest.mark.parametrize("angle_deg", [0.0, 20.0, 44.9, 45.0, 70.0, 90.0, 180.0, 270.0, 315.0])
@pytest.mark.parametrize("offset", [0.001, 0.25, 0.5, 0.999])
def test_exactly_one_line_fragment_per_column_is_the_nearest(angle_deg, offset):
    a = math.radians(angle_deg)
    u = np.array([math.cos(a), math.sin(a)])
    f = max(abs(u[0]), abs(u[1]))
    # Centres of one column at distances (k + offset − ½)·f: a minor-axis step of 1 each.
    d = (np.arange(-5, 6) + offset - 0.5) * f * np.sign(np.where(abs(u[0]) >= abs(u[1]),
                                                                 u[0], -u[1]))
    w = 0.3
    c = cov.line_fragment_coverage(w, u, d)
    assert np.count_nonzero(c) == 1
    assert c.sum() == pytest.approx(min(1.0, w / f), abs=1e-12)


def test_a_strand_along_pixel_edges_keeps_the_top_left_fragment():
    # Horizontal: centres at d = ±½ (y down, d = y − y_line): the top one (d = −½) is kept.
    assert cov.line_fragment_coverage(0.25, [1.0, 0.0], [-0.5, 0.5]).tolist() == [0.25, 0.0]
    # Vertical, pointing down: d = −(x − x_line); the left one (x − x_line = −½) is kept.
    assert cov.line_fragment_coverage(0.25, [0.0, 1.0], [0.5, -0.5]).tolist() == [0.25, 0.0]


def test_line_coverage_caps_at_one_pixel_and_floors_f():
    assert cov.line_coverage(3.0, [1.0, 0.0]) == 1.0
    s = math.sqrt(0.5)
    assert cov.line_coverage(0.5, [s, s]) == pytest.approx(0.5 / s)
    # A zero direction (strand pointing at the camera) uses f = COVERAGE_DIR_MIN, not 0.
    assert cov.line_coverage(0.5, [0.0, 0.0]) == pytest.approx(0.5 / cov.COVERAGE_DIR_MIN)
    assert cov.coverage_spacing([0.0, 0.0]) == cov.COVERAGE_DIR_MIN
    assert cov.line_fragment_coverage(0.5, [0.0, 0.0], 0.0) > 0  # d itself is tested


def test_ribbon_coverage_edges():
    # Fully inside a wide band, fully outside, half way at the band's edge.
    assert cov.ribbon_coverage(3.0, [1.0, 0.0], 0.9) == 1.0
    assert cov.ribbon_coverage(0.5, [1.0, 0.0], 0.75) == 0.0
    assert cov.ribbon_coverage(1.0, [1.0, 0.0], 1.0) == pytest.approx(0.0)
    assert cov.ribbon_coverage(2.0, [1.0, 0.0], 1.0) == pytest.approx(0.5)
    assert cov.ribbon_coverage(-1.0, [1.0, 0.0], 0.0) == 0.0  # a negative width is none


def test_line_distance_is_the_normal_distance():
    assert cov.line_distance([3.0, 5.0], [3.0, 2.0], [2.0, 0.0]) == pytest.approx(3.0)
    assert cov.line_distance([3.0, 5.0], [3.0, 2.0], [0.0, 0.0]) == 0.0
