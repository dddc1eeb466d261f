"""mw_coverage.wgsl and the ribbon's constants against their float64 twins
(marschner_wgpu.model.coverage) and the host layouts, on a grid that includes the edges:
the half-open nearest-fragment interval, f = 1/√2 at 45°, a zero direction, widths 0 and
above one pixel, the band's edge at the pixel footprint."""

from __future__ import annotations

import re

import numpy as np
import pytest
from support.probe import F32_EPS, assert_close, cols, f64, probe_rows

from marschner_wgpu import wgsl
from marschner_wgpu.gpu import geometry
from marschner_wgpu.model import coverage as cov
from marschner_wgpu.wgsl.layout import const_value

#: f32 rounding of a few operations (normalise, divide, a difference of two sums) on values
#: ≤ a few pixels: ≈ 8 ulp of the result's scale (1).
COVERAGE_ATOL = 8 * F32_EPS


def _const(name: str, file: str) -> float:
    m = re.search(rf"^const {name}\s*:\s*\w+\s*=\s*([-+0-9.eEu]+)\s*;", wgsl.read(file), re.M)
    assert m, f"{file} lacks const {name}"
    return float(m.group(1).rstrip("u"))


def test_guards_and_layout_constants_match_python():
    assert _const("MW_COVERAGE_DIR_MIN", "mw_coverage.wgsl") == cov.COVERAGE_DIR_MIN
    # The ribbon pulls points from vertex buffer 0: its stride in floats must match.
    assert const_value("MW_RIBBON_POINT_FLOATS", "entry_hair_ribbon.wgsl") * 4 == \
        geometry.VERTEX_STRIDE
    assert geometry.RADIUS_OFFSET == geometry.VERTEX_STRIDE - 4
    # Position at 0 and tangent at 12: the light-space passes read those.
    attrs = {a["shader_location"]: a for a in geometry.HAIR_BUFFER["attributes"]}
    assert attrs[0]["offset"] == 0 and attrs[1]["offset"] == 12
    assert attrs[4] == {"format": "float32", "offset": geometry.RADIUS_OFFSET,
                        "shader_location": 4}


def _grid():
    angles = np.deg2rad(np.arange(0.0, 360.0, 7.5))
    dirs = np.stack([np.cos(angles), np.sin(angles)], axis=-1) * 3.0
    dirs = np.concatenate([dirs, [[0.0, 0.0], [1.0, 1.0], [-2.0, 2.0], [0.0, -1.0]]])
    d = np.array([-2.0, -0.75, -0.5, -0.3535534, -0.25, 0.0, 0.1, 0.3535534, 0.5, 0.6, 1.6])
    w = np.array([0.0, 0.25, 0.7, 1.0, 3.0])
    D, X, W = np.meshgrid(np.arange(len(dirs)), d, w, indexing="ij")
    dx, dy = dirs[D.ravel(), 0], dirs[D.ravel(), 1]
    return f64(dx), f64(dy), f64(X.ravel()), f64(W.ravel())


@pytest.mark.gpu
def test_line_and_ribbon_coverage_match_the_twins():
    dx, dy, d, w = _grid()
    out = probe_rows(
        "let dir = a.xy; let d = a.z; let w = a.w;"
        "o[0] = vec4f(mw_line_coverage(w, mw_coverage_unit(dir)),"
        " mw_line_fragment_coverage(w, dir, d), mw_ribbon_coverage(w, dir, d),"
        " mw_coverage_spacing(dir));",
        cols(dx, dy, d, w), requires="mw_coverage.wgsl")[:, 0]
    dirs = np.stack([dx, dy], axis=-1)
    u = cov.coverage_unit(dirs)
    assert_close("line_coverage", out[:, 0], cov.line_coverage(w, u), COVERAGE_ATOL)
    want = cov.line_fragment_coverage(w, dirs, d)
    # The nearest-fragment test is a discrete decision: where |minor| is within f32 rounding
    # of ½ the two sides may decide differently; those points are excluded and counted.
    major = np.where(np.abs(u[:, 0]) >= np.abs(u[:, 1]), u[:, 0], -u[:, 1])
    minor = d / np.where(major == 0.0, 1.0, major)
    edge = np.abs(np.abs(minor) - 0.5) < 1e-5
    assert edge.sum() < 0.1 * edge.size
    assert_close("line_fragment_coverage", out[~edge, 1], want[~edge], COVERAGE_ATOL)
    assert_close("ribbon_coverage", out[:, 2], cov.ribbon_coverage(w, dirs, d), COVERAGE_ATOL)
    assert_close("coverage_spacing", out[:, 3], cov.coverage_spacing(dirs), COVERAGE_ATOL)


@pytest.mark.gpu
def test_line_distance_and_the_projection_helpers():
    rng = np.random.default_rng(3)
    frag = f64(rng.uniform(0, 64, (200, 2)))
    line = f64(rng.uniform(0, 64, (200, 2)))
    dirs = f64(np.concatenate([rng.normal(size=(199, 2)), [[0.0, 0.0]]]))
    out = probe_rows("o[0] = vec4f(mw_line_distance(a.xy, a.zw, b.xy), 0.0, 0.0, 0.0);",
                     cols(frag[:, 0], frag[:, 1], line[:, 0], line[:, 1]),
                     cols(dirs[:, 0], dirs[:, 1]), requires="mw_coverage.wgsl")[:, 0]
    assert_close("line_distance", out[:, 0], cov.line_distance(frag, line, dirs), 2e-5)
    assert out[-1, 0] == 0.0  # a zero direction: distance 0, not NaN
    # Clip → pixels: ndc (−1, 1) is the top-left corner, (1, −1) the bottom-right.
    clip = np.array([[-2.0, 2.0, 0.5, 2.0], [1.0, -1.0, 0.0, 1.0], [0.0, 0.0, 0.3, 4.0]])
    px = probe_rows("o[0] = vec4f(mw_clip_to_px(a, vec2f(64.0, 32.0)),"
                    " mw_strand_width_px(0.5, a.w, 10.0), 0.0);", clip,
                    requires="mw_coverage.wgsl")[:, 0]
    np.testing.assert_allclose(px[:, :2], [[0.0, 0.0], [64.0, 32.0], [32.0, 16.0]], atol=1e-5)
    np.testing.assert_allclose(px[:, 2], 2 * 0.5 * 10.0 / clip[:, 3], rtol=1e-6)
