"""Tests of marschner_wgpu.hair: the strand model, the HAIR format, generators and assets."""

from __future__ import annotations

import os
import struct
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
import trimesh

from marschner_wgpu import hair as H
from marschner_wgpu.errors import HairFileError, MarschnerError
from marschner_wgpu.hair import (
    HAIR_FLAG_COLORS,
    HAIR_FLAG_POINTS,
    HAIR_FLAG_SEGMENTS,
    HAIR_FLAG_THICKNESS,
    HAIR_FLAG_TRANSPARENCY,
    PRIMITIVE_RESTART,
    HairModel,
    decode_hair,
    encode_hair,
    generate_hair,
    grow_strands,
    read_hair,
    sample_scalp,
    write_hair,
)

R = PRIMITIVE_RESTART


@pytest.fixture(autouse=True)
def _fp_raise():
    with np.errstate(all="raise"):
        yield


def _model(counts, *, seed=0, thickness=False, transparency=False, colors=False) -> HairModel:
    rng = np.random.default_rng(seed)
    n = int(np.sum(counts))
    return HairModel(
        points=rng.normal(size=(n, 3)),
        counts=counts,
        thickness=rng.uniform(0.1, 2.0, n) if thickness else None,
        transparency=rng.uniform(0.0, 1.0, n) if transparency else None,
        colors=rng.uniform(0.0, 1.0, (n, 3)) if colors else None,
        default_thickness=0.25,
        default_transparency=0.125,
        default_color=(0.5, 0.25, 0.75),
        info="test model",
    )


def _header(strands, points, flags, dseg=0, dthick=1.0, dtrans=0.0, color=(1, 1, 1)) -> bytes:
    return struct.pack(
        "<4sIIIIff3f88s", b"HAIR", strands, points, flags, dseg, dthick, dtrans, *color, b""
    )


def _assert_same(a: HairModel, b: HairModel) -> None:
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.counts, b.counts)
    np.testing.assert_array_equal(a.point_thickness(), b.point_thickness())
    np.testing.assert_array_equal(a.point_transparency(), b.point_transparency())
    np.testing.assert_array_equal(a.point_colors(), b.point_colors())


def _assert_valid(m: HairModel) -> None:
    assert m.n_strands >= 1
    assert int(m.counts.sum()) == m.n_points == len(m.points)
    assert (m.counts >= 1).all()
    assert np.isfinite(m.points).all()
    for a in (m.thickness, m.transparency, m.colors):
        assert a is None or (len(a) == m.n_points and np.isfinite(a).all())
    t = m.tangents()
    assert np.isfinite(t).all()


# --------------------------------------------------------------------------------------------
# HAIR round trips
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("flags", range(32))
def test_round_trip_every_flag_combination(flags, tmp_path):
    counts = [3, 5, 1, 4] if flags & HAIR_FLAG_SEGMENTS else [4, 4, 4]
    model = _model(
        counts,
        seed=flags,
        thickness=bool(flags & HAIR_FLAG_THICKNESS),
        transparency=bool(flags & HAIR_FLAG_TRANSPARENCY),
        colors=bool(flags & HAIR_FLAG_COLORS),
    )
    path = tmp_path / "m.hair"
    if not flags & HAIR_FLAG_POINTS:
        with pytest.raises(ValueError, match="HAIR_FLAG_POINTS"):
            write_hair(path, model, flags=flags)
        assert not path.exists()
        with pytest.raises(HairFileError, match="no points array.*offset 12"):
            decode_hair(_header(3, 12, flags, dseg=3) + bytes(1000))
        return
    assert write_hair(path, model, flags=flags) == flags
    data = path.read_bytes()
    assert struct.unpack_from("<I", data, 12)[0] == flags
    back = read_hair(path)
    _assert_same(model, back)
    assert back.info == "test model"
    # Arrays not in the file come back as None with the header default.
    assert (back.thickness is None) == (not flags & HAIR_FLAG_THICKNESS)
    assert (back.colors is None) == (not flags & HAIR_FLAG_COLORS)
    assert read_hair(data).points.tobytes() == back.points.tobytes()


def test_forcing_arrays_on_writes_defaults():
    model = _model([2, 2])
    back = decode_hair(encode_hair(model, flags=31))
    assert back.thickness is not None and back.colors is not None
    _assert_same(model, back)


def test_minimal_flags():
    uniform = _model([4, 4, 4])
    assert struct.unpack_from("<I", encode_hair(uniform), 12)[0] == HAIR_FLAG_POINTS
    varied = _model([4, 2], thickness=True)
    assert struct.unpack_from("<I", encode_hair(varied), 12)[0] == (
        HAIR_FLAG_POINTS | HAIR_FLAG_SEGMENTS | HAIR_FLAG_THICKNESS
    )
    # A uniform per-point array goes into the header default instead.
    same = HairModel(points=np.zeros((3, 3)), counts=[3], thickness=[0.5, 0.5, 0.5])
    data = encode_hair(same)
    assert struct.unpack_from("<I", data, 12)[0] == HAIR_FLAG_POINTS
    back = decode_hair(data)
    assert back.thickness is None and back.default_thickness == 0.5


def test_writer_refuses_what_the_flags_cannot_hold():
    with pytest.raises(ValueError, match="HAIR_FLAG_SEGMENTS"):
        encode_hair(_model([2, 3]), flags=HAIR_FLAG_POINTS)
    with pytest.raises(ValueError, match="thickness varies"):
        encode_hair(_model([2, 2], thickness=True), flags=HAIR_FLAG_POINTS)
    with pytest.raises(ValueError, match="unknown flag"):
        encode_hair(_model([2]), flags=HAIR_FLAG_POINTS | 32)
    with pytest.raises(ValueError, match="info is 89 bytes"):
        encode_hair(_model([2]), info="x" * 89)
    with pytest.raises(ValueError, match="at least one strand"):
        encode_hair(HairModel(points=np.zeros((0, 3)), counts=[]))
    with pytest.raises(ValueError, match="65536"):
        encode_hair(HairModel(points=np.zeros((65537, 3)), counts=[65537]))


def test_failed_write_keeps_existing_file(tmp_path, monkeypatch):
    path = tmp_path / "keep.hair"
    write_hair(path, _model([3]))
    before = path.read_bytes()
    with pytest.raises(ValueError):
        write_hair(path, _model([2, 3]), flags=HAIR_FLAG_POINTS)

    def broken_replace(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(H.os, "replace", broken_replace)
    with pytest.raises(OSError, match="disk full"):
        write_hair(path, _model([5, 5]))
    assert path.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["keep.hair"]  # no temp file left


def test_trailing_bytes_are_ignored():
    model = _model([3, 3])
    _assert_same(model, decode_hair(encode_hair(model) + b"extra"))


# --------------------------------------------------------------------------------------------
# Malformed files
# --------------------------------------------------------------------------------------------


def _full_file() -> tuple[bytes, HairModel]:
    model = _model([3, 2, 4], thickness=True, transparency=True, colors=True)
    return encode_hair(model, flags=31), model


def test_bad_signature():
    data, _ = _full_file()
    with pytest.raises(HairFileError, match=r"bad signature b'HAIX' at byte offset 0"):
        decode_hair(b"HAIX" + data[4:])


@pytest.mark.parametrize("length", [0, 3, 64, 127])
def test_truncated_header(length):
    data, _ = _full_file()
    with pytest.raises(HairFileError, match=f"truncated header.*offset {length}"):
        decode_hair(data[:length])


def test_truncated_each_array():
    data, model = _full_file()
    s, n = model.n_strands, model.n_points
    layout = [("segments", 2 * s), ("points", 12 * n), ("thickness", 4 * n)]
    layout += [("transparency", 4 * n), ("colors", 12 * n)]
    start = 128
    for name, nbytes in layout:
        for cut in (start, start + nbytes - 1):
            with pytest.raises(HairFileError, match=f"truncated {name} array") as e:
                decode_hair(data[:cut])
            assert f"byte offset {start}" in str(e.value)
            assert f"file ends at byte offset {cut}" in str(e.value)
        start += nbytes
    assert start == len(data)
    decode_hair(data)  # the untruncated file is fine


def test_counts_disagree_with_segments_array():
    data, _ = _full_file()
    bad = bytearray(data)
    struct.pack_into("<H", bad, 128, 7)  # first strand claims 8 points instead of 3
    with pytest.raises(HairFileError, match="counts disagree.*offset 128.*14 points.*says 9"):
        decode_hair(bytes(bad))


def test_counts_disagree_without_segments_array():
    data = _header(3, 10, HAIR_FLAG_POINTS, dseg=2) + bytes(120)
    with pytest.raises(HairFileError, match=r"counts disagree: 3 strands.*= 9 points.*says 10"):
        decode_hair(data)


@pytest.mark.parametrize(("value", "word"), [(np.nan, "NaN"), (np.inf, "infinite")])
def test_non_finite_point(value, word):
    model = _model([3, 3])
    data = bytearray(encode_hair(model))
    assert struct.unpack_from("<I", data, 12)[0] == HAIR_FLAG_POINTS
    offset = 128 + 12 * 4 + 4  # point 4, y coordinate
    struct.pack_into("<f", data, offset, value)
    with pytest.raises(HairFileError, match=f"point 4 is {word}.*byte offset {128 + 48}"):
        decode_hair(bytes(data))


def test_non_finite_and_negative_attributes():
    data, model = _full_file()
    s, n = model.n_strands, model.n_points
    thick = 128 + 2 * s + 12 * n
    bad = bytearray(data)
    struct.pack_into("<f", bad, thick + 8, np.nan)
    with pytest.raises(HairFileError, match=f"thickness of point 2 is NaN.*offset {thick + 8}"):
        decode_hair(bytes(bad))
    bad = bytearray(data)
    struct.pack_into("<f", bad, thick + 4, -1.0)
    with pytest.raises(HairFileError, match=f"point 1 is negative.*offset {thick + 4}"):
        decode_hair(bytes(bad))
    colors = thick + 8 * n
    bad = bytearray(data)
    struct.pack_into("<f", bad, colors + 12 + 8, -np.inf)
    with pytest.raises(HairFileError, match=f"colors of point 1 is infinite.*{colors + 12}"):
        decode_hair(bytes(bad))


def test_zero_strands():
    with pytest.raises(HairFileError, match="no strands.*offset 4"):
        decode_hair(_header(0, 0, HAIR_FLAG_POINTS))


def test_unknown_flag_bits():
    data, _ = _full_file()
    bad = bytearray(data)
    struct.pack_into("<I", bad, 12, 31 | 64)
    with pytest.raises(HairFileError, match="unknown flag bits 0x40.*offset 12"):
        decode_hair(bytes(bad))


def test_header_default_used_without_array_must_be_valid():
    data = _header(1, 2, HAIR_FLAG_POINTS, dseg=1, dthick=np.nan) + bytes(24)
    with pytest.raises(HairFileError, match="default thickness nan at byte offset 20"):
        decode_hair(data)
    # Unused (its array is present): replaced by the cyHairFile default.
    data = _header(1, 2, HAIR_FLAG_POINTS | HAIR_FLAG_THICKNESS, dseg=1, dthick=np.nan)
    m = decode_hair(data + bytes(24 + 8))
    assert m.default_thickness == 1.0


@pytest.mark.parametrize(
    ("header", "tail"),
    [
        # 2^32 − 1 points, no segments array: one strand of default segments 2^32 − 2.
        (_header(1, 0xFFFFFFFF, HAIR_FLAG_POINTS | 28, dseg=0xFFFFFFFE), 64),
        # 2^32 − 1 strands with a segments array.
        (_header(0xFFFFFFFF, 0xFFFFFFFF, HAIR_FLAG_POINTS | HAIR_FLAG_SEGMENTS), 64),
        # A small segments array but a huge point count claim.
        (_header(2, 0xFFFFFFFF, 31), 4),
    ],
)
def test_huge_claimed_counts_do_not_allocate(header, tail):
    data = header + bytes(tail)
    tracemalloc.start()
    try:
        with pytest.raises(HairFileError, match="truncated|counts disagree"):
            decode_hair(data)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 1 << 20, f"decoding a {len(data)}-byte file allocated {peak} bytes"


def test_read_hair_paths(tmp_path):
    with pytest.raises(HairFileError, match="cannot read HAIR file"):
        read_hair(tmp_path / "missing.hair")
    bad = tmp_path / "bad.hair"
    bad.write_bytes(b"HAIR")
    with pytest.raises(HairFileError, match="bad.hair: truncated header") as e:
        read_hair(bad)
    assert isinstance(e.value, MarschnerError)
    good = tmp_path / "good.hair"
    write_hair(str(good), _model([2, 2]))
    assert read_hair(str(good)).n_strands == 2


def test_fuzz_truncation_and_byte_flips():
    """Every mutated file either raises HairFileError or decodes to a valid model."""
    rng = np.random.default_rng(20240611)
    base_files = [
        _full_file()[0],
        encode_hair(_model([4, 4, 4])),
        encode_hair(_model([2, 6], colors=True)),
    ]
    outcomes = {"error": 0, "ok": 0}
    for case in range(200):
        data = bytearray(base_files[case % len(base_files)])
        kind = rng.integers(3)
        if kind in (0, 2):  # flip 1–4 bytes, half of the time inside the header
            for _ in range(rng.integers(1, 5)):
                hi = 128 if rng.random() < 0.5 else len(data)
                data[rng.integers(hi)] ^= int(rng.integers(1, 256))
        if kind in (1, 2):
            data = data[: rng.integers(len(data) + 1)]
        try:
            model = decode_hair(bytes(data))
        except HairFileError:
            outcomes["error"] += 1
        else:
            outcomes["ok"] += 1
            _assert_valid(model)
            model.drawable()
            model.line_strip_indices()
    assert outcomes["error"] > 20 and outcomes["ok"] > 20, outcomes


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
    m = _model([3, 1, 2])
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
    m = _model(rng.integers(1, 12, 300), seed=7)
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
    np.testing.assert_array_equal(t[6:11], np.tile(H.FALLBACK_TANGENT, (5, 1)))
    np.testing.assert_allclose(t[11:], [x, -x, -x])  # the hairpin's apex takes the way out


def test_tangents_bisect_uneven_spacing():
    # A right angle with unequal arms: the bisector, not the length-weighted difference.
    m = _strands(np.array([[0, 0, 0], [10, 0, 0], [10, 1, 0]]))
    np.testing.assert_allclose(m.tangents()[1], [np.sqrt(0.5), np.sqrt(0.5), 0], rtol=1e-6)


def test_tangents_vectorised_scale():
    m = _model(np.full(20000, 8), seed=1)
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
    m = _model([3, 1, 2, 4])
    idx = m.line_strip_indices()
    assert idx.dtype == np.uint32
    assert idx.tolist() == [0, 1, 2, R, 4, 5, R, 6, 7, 8, 9]
    assert _model([1, 3, 1]).line_strip_indices().tolist() == [1, 2, 3]
    assert _model([1, 1]).line_strip_indices().size == 0


def test_subset_and_concat():
    m = _model([3, 1, 2], thickness=True)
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
    m = _model([3, 2], thickness=True)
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


# --------------------------------------------------------------------------------------------
# Generators
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("style", ["straight", "wavy", "curly"])
def test_generator_deterministic(style):
    a = encode_hair(generate_hair(300, style, seed=5))
    b = encode_hair(generate_hair(300, style, seed=5))
    c = encode_hair(generate_hair(300, style, seed=6))
    assert a == b
    assert a != c


def test_sphere_scalp_samples():
    roots, normals = sample_scalp(2000, seed=1, cap_angle_deg=40.0)
    np.testing.assert_allclose(np.linalg.norm(roots, axis=1), 1.0, rtol=1e-12)
    np.testing.assert_allclose(roots, normals)
    assert normals[:, 1].min() >= np.cos(np.radians(40.0)) - 1e-12
    # Uniform on the cap: the mean height of a spherical cap is (1 + cos θ)/2.
    assert normals[:, 1].mean() == pytest.approx((1 + np.cos(np.radians(40.0))) / 2, abs=0.01)


def test_strands_start_on_the_scalp():
    model = generate_hair(500, "curly", seed=2)
    roots = model.points[model.offsets[:-1]]
    np.testing.assert_allclose(np.linalg.norm(roots, axis=1), 1.0, rtol=1e-6)
    # Collision keeps every other point outside the unit sphere.
    assert np.linalg.norm(model.points, axis=1).min() >= 1.0 - 1e-6
    _assert_valid(model)


def test_mesh_scalp_restricted_to_cone():
    box = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    roots, normals = sample_scalp(1000, mesh=box, seed=3, cap_angle_deg=45.0)
    np.testing.assert_allclose(roots[:, 1], 0.5)  # only the top face faces up
    assert np.abs(roots[:, [0, 2]]).max() <= 0.5 + 1e-12
    assert (normals[:, 1] > 0).all()
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0)
    with pytest.raises(ValueError, match="no mesh face"):
        sample_scalp(10, mesh=box, seed=3, cap_angle_deg=45.0, axis=(1, 1, 1))


def test_straight_strand_geometry():
    roots = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    model = grow_strands(
        roots, roots, segments=8, length=0.5, jitter=0.0, gravity=0.0, lift_deg=90.0
    )
    for s in range(2):
        p = model.strand(s)
        np.testing.assert_allclose(p[0], roots[s])
        np.testing.assert_allclose(p[-1], roots[s] * 1.5, atol=1e-6)
    # With gravity the tips hang lower than the roots.
    hung = grow_strands(roots, roots, jitter=0.0, gravity=3.0)
    assert (hung.points[hung.offsets[1:] - 1, 1] < roots[:, 1] - 0.2).all()


def test_curly_is_a_helix_and_wavy_is_planar():
    root = np.array([[0.0, 1.0, 0.0]])
    kw = {"segments": 200, "length": 1.0, "jitter": 0.0, "gravity": 0.0, "lift_deg": 90.0}
    curly = grow_strands(root, root, style="curly", curl_radius=0.05, **kw).points
    axis_dist = np.hypot(curly[:, 0], curly[:, 2])
    np.testing.assert_allclose(axis_dist[40:], 0.05, rtol=1e-4)  # past the 15 % ramp
    wavy = grow_strands(root, root, style="wavy", curl_radius=0.05, **kw).points
    offsets = wavy[:, [0, 2]].astype(np.float64)
    assert np.linalg.matrix_rank(offsets, tol=1e-6) == 1  # one direction only
    assert np.linalg.norm(offsets, axis=1).max() == pytest.approx(0.05, rel=1e-3)


# --------------------------------------------------------------------------------------------
# Assets
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "strands", "points"),
    [("straight_2k", 2000, 32), ("wavy_2k", 2000, 32), ("curly_1k", 1000, 64)],
)
def test_bundled_hair(name, strands, points):
    path = H.asset_path(f"hair/{name}.hair")
    assert path.stat().st_size < 1 << 20
    m = read_hair(path)
    assert m.n_strands == strands and (m.counts == points).all()
    _, skipped = m.drawable()
    assert skipped == 0


def test_default_hair_matches_generator():
    # The bundled file is the default scene's procedural hair (tolerance: float32 storage,
    # and libm sin/cos may differ in the last ulp between machines).
    stored = H.load_default_hair()
    fresh = generate_hair(2000, "wavy", scalp="head", seed=0)
    np.testing.assert_array_equal(stored.counts, fresh.counts)
    np.testing.assert_allclose(stored.points, fresh.points, atol=1e-5)


def test_head_mesh():
    head = H.load_head_mesh()
    assert isinstance(head, trimesh.Trimesh)
    assert head.is_watertight and head.volume > 0
    assert len(head.faces) <= 5000
    lo, hi = head.bounds
    assert (np.abs(lo) < 1.4).all() and (np.abs(hi) < 1.4).all()
    assert hi[1] == pytest.approx(1.0, abs=0.05)  # top of the head at y ≈ 1
    nose = head.vertices[np.argmax(head.vertices[:, 2])]
    assert abs(nose[0]) < 0.1 and nose[1] < 0.2  # face toward +z
    assert Path(H.asset_path(H.HEAD_MESH)).name == "head.obj"
