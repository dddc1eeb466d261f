"""Tests of marschner_wgpu.hair.hairfile: HAIR round trips, the writer's flags, and how the reader
refuses malformed files (see also test_fuzz_hair.py)."""

from __future__ import annotations

import os
import struct
import tracemalloc

import numpy as np
import pytest
from support.hair_models import assert_same, assert_valid, hair_header, random_model

from marschner_wgpu.errors import HairFileError, MarschnerError
from marschner_wgpu.hair import (
    HAIR_FLAG_COLORS,
    HAIR_FLAG_POINTS,
    HAIR_FLAG_SEGMENTS,
    HAIR_FLAG_THICKNESS,
    HAIR_FLAG_TRANSPARENCY,
    HairModel,
    decode_hair,
    encode_hair,
    read_hair,
    write_hair,
)


@pytest.fixture(autouse=True)
def _fp_raise():
    with np.errstate(all="raise"):
        yield


# --------------------------------------------------------------------------------------------
# HAIR round trips
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("flags", range(32))
def test_round_trip_every_flag_combination(flags, tmp_path):
    counts = [3, 5, 1, 4] if flags & HAIR_FLAG_SEGMENTS else [4, 4, 4]
    model = random_model(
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
            decode_hair(hair_header(3, 12, flags, dseg=3) + bytes(1000))
        return
    assert write_hair(path, model, flags=flags) == flags
    data = path.read_bytes()
    assert struct.unpack_from("<I", data, 12)[0] == flags
    back = read_hair(path)
    assert_same(model, back)
    assert back.info == "test model"
    # Arrays not in the file come back as None with the header default.
    assert (back.thickness is None) == (not flags & HAIR_FLAG_THICKNESS)
    assert (back.colors is None) == (not flags & HAIR_FLAG_COLORS)
    assert read_hair(data).points.tobytes() == back.points.tobytes()


def test_forcing_arrays_on_writes_defaults():
    model = random_model([2, 2])
    back = decode_hair(encode_hair(model, flags=31))
    assert back.thickness is not None and back.colors is not None
    assert_same(model, back)


def test_minimal_flags():
    uniform = random_model([4, 4, 4])
    assert struct.unpack_from("<I", encode_hair(uniform), 12)[0] == HAIR_FLAG_POINTS
    varied = random_model([4, 2], thickness=True)
    assert struct.unpack_from("<I", encode_hair(varied), 12)[0] == (
        HAIR_FLAG_POINTS | HAIR_FLAG_SEGMENTS | HAIR_FLAG_THICKNESS
    )
    # A uniform per-point array goes into the header default instead ...
    same = HairModel(points=np.zeros((3, 3)), counts=[3], transparency=[0.5, 0.5, 0.5])
    data = encode_hair(same)
    assert struct.unpack_from("<I", data, 12)[0] == HAIR_FLAG_POINTS
    back = decode_hair(data)
    assert back.transparency is None and back.default_transparency == 0.5
    # ... except thickness: a per-point thickness is not tapered, a header default is.
    line = HairModel(points=[[0, 0, 0], [0, 1, 0], [0, 2, 0]], counts=[3], thickness=[0.5] * 3)
    data = encode_hair(line)
    assert struct.unpack_from("<I", data, 12)[0] == HAIR_FLAG_POINTS | HAIR_FLAG_THICKNESS
    np.testing.assert_array_equal(decode_hair(data).point_radius(), [0.25, 0.25, 0.25])


def test_writer_refuses_what_the_flags_cannot_hold():
    with pytest.raises(ValueError, match="HAIR_FLAG_SEGMENTS"):
        encode_hair(random_model([2, 3]), flags=HAIR_FLAG_POINTS)
    with pytest.raises(ValueError, match="thickness varies"):
        encode_hair(random_model([2, 2], thickness=True), flags=HAIR_FLAG_POINTS)
    with pytest.raises(ValueError, match="unknown flag"):
        encode_hair(random_model([2]), flags=HAIR_FLAG_POINTS | 32)
    with pytest.raises(ValueError, match="info is 89 bytes"):
        encode_hair(random_model([2]), info="x" * 89)
    with pytest.raises(ValueError, match="at least one strand"):
        encode_hair(HairModel(points=np.zeros((0, 3)), counts=[]))
    with pytest.raises(ValueError, match="65536"):
        encode_hair(HairModel(points=np.zeros((65537, 3)), counts=[65537]))


def test_failed_write_keeps_existing_file(tmp_path, monkeypatch):
    path = tmp_path / "keep.hair"
    write_hair(path, random_model([3]))
    before = path.read_bytes()
    with pytest.raises(ValueError):
        write_hair(path, random_model([2, 3]), flags=HAIR_FLAG_POINTS)

    def broken_replace(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(OSError, match="disk full"):
        write_hair(path, random_model([5, 5]))
    assert path.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["keep.hair"]  # no temp file left


def test_trailing_bytes_are_ignored():
    model = random_model([3, 3])
    assert_same(model, decode_hair(encode_hair(model) + b"extra"))


# --------------------------------------------------------------------------------------------
# Malformed files
# --------------------------------------------------------------------------------------------


def _full_file() -> tuple[bytes, HairModel]:
    model = random_model([3, 2, 4], thickness=True, transparency=True, colors=True)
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
    data = hair_header(3, 10, HAIR_FLAG_POINTS, dseg=2) + bytes(120)
    with pytest.raises(HairFileError, match=r"counts disagree: 3 strands.*= 9 points.*says 10"):
        decode_hair(data)


@pytest.mark.parametrize(("value", "word"), [(np.nan, "NaN"), (np.inf, "infinite")])
def test_non_finite_point(value, word):
    model = random_model([3, 3])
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
        decode_hair(hair_header(0, 0, HAIR_FLAG_POINTS))


def test_unknown_flag_bits():
    data, _ = _full_file()
    bad = bytearray(data)
    struct.pack_into("<I", bad, 12, 31 | 64)
    with pytest.raises(HairFileError, match="unknown flag bits 0x40.*offset 12"):
        decode_hair(bytes(bad))


def test_header_default_used_without_array_must_be_valid():
    data = hair_header(1, 2, HAIR_FLAG_POINTS, dseg=1, dthick=np.nan) + bytes(24)
    with pytest.raises(HairFileError, match="default thickness nan at byte offset 20"):
        decode_hair(data)
    # Unused (its array is present): replaced by the cyHairFile default.
    data = hair_header(1, 2, HAIR_FLAG_POINTS | HAIR_FLAG_THICKNESS, dseg=1, dthick=np.nan)
    m = decode_hair(data + bytes(24 + 8))
    assert m.default_thickness == 1.0


@pytest.mark.parametrize(
    ("header", "tail"),
    [
        # 2^32 − 1 points, no segments array: one strand of default segments 2^32 − 2.
        (hair_header(1, 0xFFFFFFFF, HAIR_FLAG_POINTS | 28, dseg=0xFFFFFFFE), 64),
        # 2^32 − 1 strands with a segments array.
        (hair_header(0xFFFFFFFF, 0xFFFFFFFF, HAIR_FLAG_POINTS | HAIR_FLAG_SEGMENTS), 64),
        # A small segments array but a huge point count claim.
        (hair_header(2, 0xFFFFFFFF, 31), 4),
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
    write_hair(str(good), random_model([2, 2]))
    assert read_hair(str(good)).n_strands == 2


def test_fuzz_truncation_and_byte_flips():
    """Every mutated file either raises HairFileError or decodes to a valid model."""
    rng = np.random.default_rng(20240611)
    base_files = [
        _full_file()[0],
        encode_hair(random_model([4, 4, 4])),
        encode_hair(random_model([2, 6], colors=True)),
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
            assert_valid(model)
            model.drawable()
            model.line_strip_indices()
    assert outcomes["error"] > 20 and outcomes["ok"] > 20, outcomes
