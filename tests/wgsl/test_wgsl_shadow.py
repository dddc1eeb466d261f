"""wgsl/mw_coverage.wgsl and the coverage of wgsl/mw_shadow.wgsl against their float64 twins
(marschner_wgpu.plan.shadows.line_coverage, strand_coverage), edges included: the cap at 1,
a zero width, every direction octant, and a strand along the light (no projected direction,
where MW_COVERAGE_DIR_MIN acts)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from support.probe import F32_EPS, probe_rows

from marschner_wgpu import wgsl
from marschner_wgpu.plan.shadows import (
    COVERAGE_DIR_MIN,
    light_frame,
    line_coverage,
    strand_coverage,
)
from marschner_wgpu.wgsl.layout import const_value

pytestmark = pytest.mark.gpu

#: One f32 division and a clamp: 2 ulp relative.
COVERAGE_RTOL = 2 * F32_EPS


def test_coverage_dir_min_is_the_wgsl_constant():
    assert const_value("MW_COVERAGE_DIR_MIN", "mw_coverage.wgsl") == pytest.approx(
        COVERAGE_DIR_MIN, rel=F32_EPS)
    assert COVERAGE_DIR_MIN == pytest.approx(1.0 / math.sqrt(2.0), rel=1e-8)
    assert wgsl.requirements("mw_shadow.wgsl")[-1] == "mw_coverage.wgsl"


def _dirs() -> np.ndarray:
    a = np.linspace(0.0, 2.0 * math.pi, 17)
    unit = np.stack([np.cos(a), np.sin(a)], axis=1)
    return np.concatenate([unit, [[0.0, 0.0], [1e-9, 0.0], [COVERAGE_DIR_MIN, COVERAGE_DIR_MIN]]])


def test_line_coverage_matches_its_twin_at_the_edges():
    widths = np.array([0.0, 0.05, 0.14, 0.5, COVERAGE_DIR_MIN, 1.0, 2.0, -0.1])
    w, d = (x.reshape(-1, x.shape[-1]) for x in np.broadcast_arrays(
        widths[:, None, None], _dirs()[None, :, :]))
    w = w[:, 0]
    rows = np.zeros((len(w), 4))
    rows[:, 0], rows[:, 1:3] = w, d
    got = probe_rows("o[0] = vec4f(mw_line_coverage(a.x, a.yz), 0.0, 0.0, 0.0);", rows,
                     requires="mw_coverage.wgsl")[:, 0, 0]
    want = line_coverage(rows[:, 0].astype(np.float32), rows[:, 1:3].astype(np.float32))
    np.testing.assert_allclose(got, want, rtol=COVERAGE_RTOL, atol=0.0)
    # literal cases: horizontal w, diagonal √2·w, capped at 1, zero direction (a strand
    # along the light) √2·w by the floor, negative width 0
    assert float(line_coverage(0.1, [1.0, 0.0])) == pytest.approx(0.1)
    assert float(line_coverage(0.1, [-0.6, 0.8])) == pytest.approx(0.125)
    assert float(line_coverage(0.1, [math.sqrt(0.5)] * 2)) == pytest.approx(0.1 * math.sqrt(2))
    assert float(line_coverage(0.9, [math.sqrt(0.5)] * 2)) == 1.0
    assert float(line_coverage(0.1, [0.0, 0.0])) == pytest.approx(0.1 / COVERAGE_DIR_MIN)
    assert float(line_coverage(-0.1, [1.0, 0.0])) == 0.0


def _coverage_probe(frame, radius: float, s: float, line_rule: int, tangents) -> np.ndarray:
    m = frame.view_proj.astype(np.float32)
    mat = ", ".join(f"vec4f({m[0, j]:.9g}, {m[1, j]:.9g}, {m[2, j]:.9g}, {m[3, j]:.9g})"
                    for j in range(4))
    body = (f"let light = MwShadowLight(mat4x4f({mat}), 0.25, 1.0, 0u, 0u, "
            f"{s:.9g}, {line_rule}u, 0.0, 0.0);\n"
            f"    o[0] = vec4f(mw_shadow_strand_coverage(light, {radius:.9g}, a.xyz));")
    rows = np.zeros((len(tangents), 4))
    rows[:, :3] = tangents
    return probe_rows(body, rows, requires="mw_shadow.wgsl")[:, 0, 0]


@pytest.mark.parametrize("line_rule", [0, 1])
def test_strand_coverage_matches_its_twin_including_a_strand_along_the_light(line_rule):
    L = np.array([-1.0, 1.0, 1.5]) / np.linalg.norm([-1.0, 1.0, 1.5])
    frame = light_frame(L, np.full(3, -1.0), np.full(3, 1.0))
    s = frame.texel_size(512)
    radius = 0.07 * s  # 2r/s = 0.14, the default head's c
    a = np.linspace(0.0, math.pi, 9)
    tangents = np.concatenate([
        np.outer(np.cos(a), frame.right) + np.outer(np.sin(a), frame.up),  # ⊥ the light
        [(frame.right + frame.forward) / math.sqrt(2.0)]])
    got = _coverage_probe(frame, radius, s, line_rule, tangents)
    want = strand_coverage(frame.view_proj, float(np.float32(radius)), float(np.float32(s)),
                           tangents, line_rule)
    # the tangent's projection in f32 (a few ulp of the matrix product) moves f by as much
    np.testing.assert_allclose(got, want, rtol=1e-5)
    w = 2.0 * radius / s
    np.testing.assert_allclose(want[:9], w if line_rule else
                               w / np.maximum(np.abs(np.cos(a)), np.abs(np.sin(a))), rtol=1e-6)
    # a strand along the light (a light along an axis, so that the tangent's projection is
    # exactly 0 in f32 too; nearly along it, f32 rounding gives the projection some direction
    # and c lies in [w, √2·w]): d = 0, c = w/MW_COVERAGE_DIR_MIN. Its lines are degenerate
    # and draw no fragment (tests/render/test_shadows.py).
    axis = light_frame([0.0, 1.0, 0.0], np.full(3, -1.0), np.full(3, 1.0))
    along = _coverage_probe(axis, radius, s, line_rule, [[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]])
    np.testing.assert_allclose(along, w / COVERAGE_DIR_MIN, rtol=1e-6)
    np.testing.assert_allclose(strand_coverage(axis.view_proj, radius, s, [0.0, 1.0, 0.0],
                                               line_rule), w / COVERAGE_DIR_MIN, rtol=1e-12)


def test_receiver_offset_is_the_same_in_wgsl_and_python():
    """The receiver reads O(z − ρΔ): ρ is named once per language and held equal here."""
    from marschner_wgpu.plan.shadows import RECEIVER_OFFSET
    from marschner_wgpu.wgsl.layout import const_value

    assert const_value("MW_SHADOW_RECEIVER_OFFSET", "mw_shadow.wgsl") == RECEIVER_OFFSET == 0.5


@pytest.mark.parametrize("layers", [4, 8, 16])
def test_plane_pair_reads_the_same_opacity_as_the_plane_weights(layers):
    """mw_shadow_opacity_texel reads O from two planes (mw_shadow_plane_pair) of a real array
    texture, where the sampled path weighs every plane (mw_shadow_plane_weights): both are the
    float64 piecewise-linear O of model.visibility at every edge: t < 0, t = 0, on a plane,
    between two planes of different array layers, between the last two planes, at the last
    plane and past it. The planes start at layer_base 1 behind a decoy layer."""
    from marschner_wgpu.model.visibility import plane_opacity

    rng = np.random.default_rng(3)
    planes = np.cumsum(rng.uniform(0.0, 2.0, layers))  # cumulative O_1..O_K
    t = np.array([-3.0, -1e-6, 0.0, 0.25, 1.0, 1.5, 2.0, layers / 2 + 0.3, 4.5, 7.99, 8.0,
                  12.5, layers - 1.0, layers - 0.5, layers - 1e-4, float(layers),
                  layers + 0.5, layers + 40.0])
    o = np.zeros((4, 4))
    o.reshape(-1)[:layers] = planes
    maps = np.concatenate([np.full((1, 4), 1.0e6), o])  # layer 0: a decoy
    rows = np.zeros((len(t), 4))
    rows[:, 0] = t
    body = (f"let K = {layers}u;\n"
            "    let two = mw_shadow_opacity_texel(probe_maps, vec2i(0), 1u, K, a.x);\n"
            "    var all = 0.0;\n"
            "    for (var j = 0u; j < (K + 3u) / 4u; j++) {\n"
            "        let v = textureLoad(probe_maps, vec2i(0), i32(1u + j), 0);\n"
            "        all += dot(v, mw_shadow_plane_weights(a.x, j, K));\n"
            "    }\n"
            "    let pair = mw_shadow_plane_pair(a.x, K);\n"
            "    o[0] = vec4f(two, all, pair.x, pair.y);")
    got = probe_rows(body, rows, requires="mw_shadow.wgsl", maps=maps)[:, 0]
    want = plane_opacity(planes, t)
    np.testing.assert_allclose(got[:, 0], want, rtol=4 * F32_EPS, atol=1e-6)
    np.testing.assert_allclose(got[:, 1], want, rtol=4 * F32_EPS, atol=1e-6)
    assert (got[:, 2] >= 0).all() and (got[:, 2] <= layers - 1).all()
    assert (got[:, 3] >= 0).all() and (got[:, 3] <= 1).all()


def test_cut_constants_are_the_same_in_wgsl_and_python():
    """The deep maps' depth cut keeps CUT_HEAD_PLANES ≥ 2 − ρ spacings behind the head (what
    a receiver in front of the head can read) and CUT_SLACK ≥ 8 f32 ulps of a depth near 1."""
    from marschner_wgpu.plan.shadows import CUT_HEAD_PLANES, CUT_SLACK, RECEIVER_OFFSET

    assert const_value("MW_SHADOW_CUT_HEAD_PLANES", "mw_shadow.wgsl") == CUT_HEAD_PLANES
    assert const_value("MW_SHADOW_CUT_SLACK", "mw_shadow.wgsl") == pytest.approx(
        CUT_SLACK, rel=F32_EPS)
    assert CUT_HEAD_PLANES >= 2.0 - RECEIVER_OFFSET
    assert CUT_SLACK >= 8 * F32_EPS


def test_cut_depth_matches_its_twin_at_the_edges():
    """mw_shadow_cut_depth against cut_depth: the last plane nearer than the head, the head
    nearer, a texel without hair (z₀ = 1: the clamp at 1), without head (z_head = 1), Δ = 0
    (cut at z₀ + slack), a negative Δ (counted as 0) and K = 4, 16; even planes, and planes
    whose spacing grows (g = 1.35: the last plane and two plane coordinates behind the head)."""
    from marschner_wgpu.plan.shadows import CUT_SLACK, cut_depth, plane_coord, plane_depth

    cases = np.array([
        # z0, z_head, Δ, K
        [0.30, 0.90, 0.01, 16], [0.30, 0.35, 0.01, 16], [1.0, 1.0, 0.01, 16],
        [0.50, 1.0, 0.02, 4], [0.99, 1.0, 0.01, 16], [0.40, 0.41, 0.0, 16],
        [0.40, 0.60, -0.01, 16], [0.0, 0.0, 0.0, 4],
        [0.10, 1.0, 0.002, 16], [0.10, 0.20, 0.002, 16]])
    growth = np.ones((len(cases), 4))
    growth[8:, 0] = 1.35
    got = probe_rows("o[0] = vec4f(mw_shadow_cut_depth(a.x, a.y, a.z, b.x, u32(a.w)), 0.0, "
                     "0.0, 0.0);", cases, growth, requires="mw_shadow.wgsl")[:, 0, 0]
    want = np.array([float(cut_depth(np.float32(z0), np.float32(zh), float(np.float32(d)),
                                     int(k), float(np.float32(g))))
                     for (z0, zh, d, k), g in zip(cases, growth[:, 0])])
    np.testing.assert_allclose(got, want, rtol=0.0, atol=16 * F32_EPS)
    assert want[0] == pytest.approx(0.30 + 0.16 + CUT_SLACK, abs=1e-7)   # the last plane
    assert want[1] == pytest.approx(0.35 + 0.02 + CUT_SLACK, abs=1e-7)   # 2Δ behind the head
    assert want[2] == want[4] == 1.0                                     # clamped at 1
    assert want[5] == want[6] == pytest.approx(0.40 + CUT_SLACK, abs=1e-7)
    assert want[7] == pytest.approx(CUT_SLACK, abs=1e-9)
    # growing planes: the last plane, and two plane coordinates behind the head's
    # (inputs rounded to f32 there: 1e-6)
    assert want[8] == pytest.approx(0.10 + plane_depth(16, 0.002, 1.35) + CUT_SLACK, abs=1e-6)
    x_head = plane_coord(0.10, 0.002, 1.35)
    assert want[9] == pytest.approx(0.10 + plane_depth(x_head + 2, 0.002, 1.35) + CUT_SLACK,
                                    abs=1e-6)


def test_plane_coord_matches_its_twin_at_the_growth_guard():
    """mw_shadow_plane_coord and mw_shadow_plane_depth against plane_coord and plane_depth:
    even planes (g = 1), g − 1 just below GROWTH_MIN (even: dz/Δ exactly) and just above it
    (grown, yet within 1e-3 of even over 16 planes), g = 1.35 and 2; dz ≤ 0 (linear, the
    same slope at 0), on plane 1 and on plane K. plane_depth inverts plane_coord, and the K
    planes of first_spacing(span) end at span."""
    from marschner_wgpu.plan.shadows import GROWTH_MIN, first_spacing, plane_coord, plane_depth

    assert const_value("MW_SHADOW_GROWTH_MIN", "mw_shadow.wgsl") == pytest.approx(
        GROWTH_MIN, rel=F32_EPS)
    d = 1.0 / 256.0
    growths = [1.0, 1.0 + 0.5 * GROWTH_MIN, 1.0 + 2.0 * GROWTH_MIN, 1.35, 2.0]
    rows = []
    for g in growths:
        for dz in (-2 * d, 0.0, d, 5.5 * d, float(plane_depth(16, d, g))):
            rows.append([dz, d, g, 0.0])
    rows = np.array(rows)
    got = probe_rows("let x = mw_shadow_plane_coord(a.x, a.y, a.z);\n"
                     "    o[0] = vec4f(x, mw_shadow_plane_depth(max(x, 0.0), a.y, a.z), 0.0, 0.0);",
                     rows, requires="mw_shadow.wgsl")[:, 0, :2]
    want = np.array([float(plane_coord(dz, dd, g)) for dz, dd, g, _ in rows])
    np.testing.assert_allclose(got[:, 0], want, rtol=2e-5, atol=2e-5)
    back = np.array([float(plane_depth(max(x, 0.0), dd, g)) for x, (_, dd, g, _) in
                     zip(want, rows)])
    np.testing.assert_allclose(got[:, 1], back, rtol=2e-5, atol=1e-7)
    np.testing.assert_allclose(back[rows[:, 0] >= 0], rows[rows[:, 0] >= 0, 0], rtol=1e-9,
                               atol=1e-15)
    even = want[:10].reshape(2, 5)
    np.testing.assert_array_equal(even, rows[:10, 0].reshape(2, 5) / d)   # below the guard
    assert want[12] == pytest.approx(1.0) and want[14] == pytest.approx(16.0)
    assert abs(want[13] - 5.5) < 0.05 and want[13] != 5.5                # just above: grown
    assert want[15] == want[20] == -2.0                                   # dz < 0: dz/Δ
    for g in growths:
        assert float(plane_depth(16, first_spacing(0.7, g, 16), g)) == pytest.approx(0.7)


def test_slice_constants_are_the_same_in_wgsl_and_python():
    """The splat's fixed point: SLICE_SCALE units per strand crossing, at most
    SLICE_SAMPLE_MAX per sample (α·c·k with k ≤ 8, the largest shadow_strand_step), so a u32
    slice holds ≥ 2^17 samples of one texel before it would wrap."""
    from marschner_wgpu.plan.shadows import SLICE_SAMPLE_MAX, SLICE_SCALE

    assert const_value("MW_SHADOW_SLICE_SCALE", "mw_shadow.wgsl") == SLICE_SCALE
    assert const_value("MW_SHADOW_SLICE_SAMPLE_MAX", "mw_shadow.wgsl") == SLICE_SAMPLE_MAX
    steps = _allowed_values("shadow_strand_step")
    assert SLICE_SAMPLE_MAX == max(steps)
    assert 2**32 / (SLICE_SCALE * SLICE_SAMPLE_MAX) >= 2**17


def _allowed_values(name):
    """The values of effects.``name`` (1 … 16) that a scene accepts."""
    from marschner_wgpu.errors import SceneError
    from marschner_wgpu.scene import load_scene

    allowed = []
    for k in (1, 2, 3, 4, 8, 16):
        try:
            load_scene({"effects": {name: k}})
        except SceneError:
            continue
        allowed.append(k)
    return allowed


@pytest.mark.parametrize("layers", [4, 16])
def test_slice_matches_its_twin_at_the_plane_edges(layers):
    """mw_shadow_slice against shadow_slice at plane coordinate x: exactly on a plane (x = k
    belongs to slice k, the plane mask's x < k), just below it, in front of z₀ (x < 0: slice
    0), past the last plane (K: no slice), and a huge x (Δ = 0's dz/Δ: past every plane)."""
    from marschner_wgpu.plan.shadows import shadow_slice

    x = np.array([-0.5, 0.0, 0.5, 1.0, 1.0 - 1e-3, 2.0, layers - 1.0, layers - 0.5, layers,
                  layers + 3.0, 1e12], dtype=np.float64)
    rows = np.zeros((len(x), 4))
    rows[:, 0], rows[:, 2] = x, layers
    got = probe_rows("o[0] = vec4f(f32(mw_shadow_slice(a.x, u32(a.z))), 0.0, 0.0, 0.0);",
                     rows, requires="mw_shadow.wgsl")[:, 0, 0]
    want = np.array([shadow_slice(np.float32(v), layers) for v in x])
    np.testing.assert_array_equal(got, want)
    assert list(want) == [0, 0, 0, 1, 0, 2, layers - 1, layers - 1, layers, layers, layers]


def test_slice_units_match_their_twin_at_the_edges():
    """mw_shadow_slice_units against slice_units: 0, a negative value (clamped to 0), the
    half unit (rounds up), just below it (rounds down), the largest sample SLICE_SAMPLE_MAX,
    above it (clamped: no sample adds more), and a typical α·c."""
    from marschner_wgpu.plan.shadows import SLICE_SAMPLE_MAX, SLICE_SCALE, slice_units

    half = 0.5 / SLICE_SCALE
    x = np.array([0.0, -1.0, half, half * 0.99, SLICE_SAMPLE_MAX, SLICE_SAMPLE_MAX * 4.0, 0.3])
    rows = np.zeros((len(x), 4))
    rows[:, 0] = x
    got = probe_rows("o[0] = vec4f(f32(mw_shadow_slice_units(a.x)), 0.0, 0.0, 0.0);", rows,
                     requires="mw_shadow.wgsl")[:, 0, 0]
    want = slice_units(x.astype(np.float32))
    np.testing.assert_array_equal(got, want)
    assert list(want[:6]) == [0, 0, 1, 0, SLICE_SAMPLE_MAX * SLICE_SCALE,
                              SLICE_SAMPLE_MAX * SLICE_SCALE]
    assert want[6] == round(0.3 * SLICE_SCALE)


def test_splat_constants_are_the_hosts():
    """The splat's WGSL constants and what the host dispatches and writes: the strip restart
    index (one MW_PRIMITIVE_RESTART for the ribbon and the splat, the hair model's and the
    geometry's), and the workgroup sizes the dispatch counts divide by."""
    from marschner_wgpu.gpu.geometry import RESTART_INDEX
    from marschner_wgpu.hair.model import PRIMITIVE_RESTART
    from marschner_wgpu.passes import shadow_maps

    from marschner_wgpu.passes import eye_splat

    for name in ("mw_constants.wgsl", "entry_shadow_splat.wgsl", "entry_eye_splat.wgsl",
                 "entry_hair_ribbon.wgsl"):
        assert const_value("MW_PRIMITIVE_RESTART", name) == PRIMITIVE_RESTART == RESTART_INDEX
    # one walk (mw_splat.wgsl) and one dispatch divisor for both splats
    for name in ("mw_splat.wgsl", "entry_shadow_splat.wgsl", "entry_eye_splat.wgsl"):
        assert const_value("MW_SPLAT_WORKGROUP", name) == shadow_maps.SPLAT_WORKGROUP
    assert const_value("MW_SHADOW_RESOLVE_WORKGROUP", "entry_shadow_resolve.wgsl") == (
        shadow_maps.RESOLVE_WORKGROUP)
    assert const_value("MW_EYE_RESOLVE_WORKGROUP", "entry_eye_resolve.wgsl") == (
        eye_splat.RESOLVE_WORKGROUP)


def test_front_words_match_their_twins_and_are_never_zero_for_a_sample():
    """mw_shadow_front_bits against front_bits: at z = 0, mid-range, FRONT_Z_MAX, the far
    plane z = 1 and beyond it (clamped: a sample's word stays > 0, which the resolve reads as
    "this texel has samples"), and below 0; a nearer sample has the larger word (the atomic
    max keeps the nearest). The light frame's margin keeps hair below the clamp."""
    from marschner_wgpu.plan.shadows import FRAME_MARGIN, FRONT_Z_MAX, front_bits, front_depth

    assert const_value("MW_SHADOW_FRONT_Z_MAX", "mw_shadow.wgsl") == FRONT_Z_MAX
    assert 1.0 - FRONT_Z_MAX < FRAME_MARGIN / 100.0
    z = np.array([0.0, 0.25, 0.5, FRONT_Z_MAX, 1.0, 1.5, -0.5])
    rows = np.zeros((len(z), 4))
    rows[:, 0] = z
    got = probe_rows("o[0] = vec4f(bitcast<f32>(mw_shadow_front_bits(a.x)), 0.0, 0.0, 0.0);",
                     rows, requires="mw_shadow.wgsl")[:, 0, 0]
    want = front_bits(z)
    np.testing.assert_array_equal(got.astype(np.float32).view(np.uint32), want)
    assert (want > 0).all()
    assert want[0] > want[1] > want[2] > want[3] and want[3] == want[4] == want[5]
    assert want[6] == want[0]
    # mw_shadow_front_depth decodes a word back to its clamped depth (0: the far plane, 1)
    words = np.append(want, np.uint32(0))
    rows = np.zeros((len(words), 4))
    rows[:, 0] = words.view(np.float32)  # the words' bits, passed as f32 and cast back
    dec = probe_rows("o[0] = vec4f(mw_shadow_front_depth(bitcast<u32>(a.x)), 0.0, 0.0, 0.0);",
                     rows, requires="mw_shadow.wgsl")[:, 0, 0]
    np.testing.assert_array_equal(dec.astype(np.float32), front_depth(words).astype(np.float32))
    np.testing.assert_allclose(front_depth(want), np.clip(z, 0.0, FRONT_Z_MAX), atol=1e-7)
    assert front_depth(np.uint32(0)) == 1.0
