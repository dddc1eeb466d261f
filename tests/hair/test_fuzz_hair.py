"""Fuzzing the HAIR reader: damaged files are refused with ``HairFileError`` or read as a valid
model — never another exception, never a hang, never memory beyond the file's size.

Valid files are written with every flag combination (the points array always; segments,
thickness, transparency and colours each on or off). Each case applies one deterministic
mutation (seeded ``numpy.random.default_rng``): a truncation, byte flips, a header field
rewritten with an extreme value (a count of 2^32 − 1 points included), a NaN/inf/negative
float dropped into an array, or junk appended. A few hundred cases run normally; the ``slow``
test runs ≥ 10 000 (``pytest -m slow tests/test_fuzz_hair.py``). No per-case timer: the whole
run finishing (in seconds) is the hang check.
"""

from __future__ import annotations

import itertools
import struct
import tracemalloc

import numpy as np
import pytest

from marschner_wgpu.errors import HairFileError
from marschner_wgpu.hair import (
    HAIR_FLAG_COLORS,
    HAIR_FLAG_POINTS,
    HAIR_FLAG_SEGMENTS,
    HAIR_FLAG_THICKNESS,
    HAIR_FLAG_TRANSPARENCY,
    HAIR_HEADER_SIZE,
    HairModel,
    decode_hair,
    encode_hair,
    read_hair,
)

OPTIONAL_FLAGS = (HAIR_FLAG_SEGMENTS, HAIR_FLAG_THICKNESS, HAIR_FLAG_TRANSPARENCY,
                  HAIR_FLAG_COLORS)
ALL_FLAGS = [HAIR_FLAG_POINTS | sum(c) for r in range(5)
             for c in itertools.combinations(OPTIONAL_FLAGS, r)]
#: Header fields as (byte offset, struct format): strand count, point count, flags, default
#: segments, default thickness, default transparency, default colour r, g, b.
HEADER_FIELDS = ((4, "<I"), (8, "<I"), (12, "<I"), (16, "<I"), (20, "<f"), (24, "<f"),
                 (28, "<f"), (32, "<f"), (36, "<f"))
EXTREME_U32 = (0, 1, 2, 3, 0xFFFF, 0x10000, 2**31 - 1, 2**31, 2**32 - 2, 2**32 - 1)
EXTREME_F32 = (np.nan, np.inf, -np.inf, -1.0, -0.0, 0.0, 3.4e38, 1e-45)
#: Peak memory a decode may take: a few copies of the file (the points copy, bool masks of
#: the finiteness check, int64 counts from uint16 segments = 4× their bytes) plus 64 KiB.
MEMORY_FACTOR = 8
MEMORY_SLACK = 64 * 1024


def valid_file(flags: int, rng: np.random.Generator) -> bytes:
    """A valid HAIR file with exactly ``flags``: strands of different lengths when the
    segments array is present, else equal ones; per-point arrays only where flagged."""
    counts = rng.integers(1, 7, size=int(rng.integers(1, 6))) if flags & HAIR_FLAG_SEGMENTS \
        else np.full(int(rng.integers(1, 6)), int(rng.integers(1, 7)))
    n = int(counts.sum())
    model = HairModel(
        points=rng.normal(size=(n, 3)),
        counts=counts,
        thickness=rng.uniform(0, 2, n) if flags & HAIR_FLAG_THICKNESS else None,
        transparency=rng.uniform(0, 1, n) if flags & HAIR_FLAG_TRANSPARENCY else None,
        colors=rng.uniform(0, 1, (n, 3)) if flags & HAIR_FLAG_COLORS else None,
        default_thickness=0.5, default_transparency=0.25, default_color=(0.3, 0.2, 0.1),
        info="fuzz ✓",
    )
    return encode_hair(model, flags=flags)


def mutate(data: bytes, rng: np.random.Generator) -> tuple[str, bytes]:
    """One random mutation of ``data``; returns (description, mutated bytes)."""
    b = bytearray(data)
    kind = int(rng.integers(0, 6))
    if (kind == 2 and len(b) < HAIR_HEADER_SIZE) or (kind in (0, 1) and not b):
        kind = 4  # nothing left to rewrite: append instead
    if kind == 0:
        cut = int(rng.integers(0, len(b)))
        return f"truncate to {cut}", bytes(b[:cut])
    if kind == 1:
        pos = rng.integers(0, len(b), size=int(rng.integers(1, 9)))
        for p in pos:
            b[p] ^= int(rng.integers(1, 256))
        return f"flip bytes {sorted(pos.tolist())}", bytes(b)
    if kind == 2:
        off, fmt = HEADER_FIELDS[int(rng.integers(0, len(HEADER_FIELDS)))]
        if fmt == "<I":
            v = EXTREME_U32[int(rng.integers(0, len(EXTREME_U32)))] if rng.random() < 0.7 \
                else int(rng.integers(0, 2**32))
        else:
            v = float(EXTREME_F32[int(rng.integers(0, len(EXTREME_F32)))])
        struct.pack_into(fmt, b, off, v)
        return f"header[{off}] = {v!r}", bytes(b)
    if kind == 3 and len(b) > HAIR_HEADER_SIZE + 4:
        off = HAIR_HEADER_SIZE + 4 * int(rng.integers(0, (len(b) - HAIR_HEADER_SIZE) // 4))
        v = float(EXTREME_F32[int(rng.integers(0, len(EXTREME_F32)))])
        struct.pack_into("<f", b, off, v)
        return f"float at {off} = {v!r}", bytes(b)
    if kind == 4:
        junk = rng.integers(0, 256, size=int(rng.integers(1, 64)), dtype=np.uint8).tobytes()
        return f"append {len(junk)} bytes", bytes(b) + junk
    # several mutations at once
    desc = []
    out = bytes(b)
    for _ in range(int(rng.integers(2, 5))):
        d, out = mutate(out, rng)
        desc.append(d)
    return " + ".join(desc), out


def check_outcome(data: bytes, label: str) -> str:
    """Decode ``data``: HairFileError, or a model that is valid and usable. Returns which."""
    try:
        model = decode_hair(data)
    except HairFileError as e:
        assert str(e).strip(), f"{label}: HairFileError without a message"
        return "refused"
    except Exception as e:  # noqa: BLE001 - any other exception is the failure under test
        raise AssertionError(f"{label}: {type(e).__name__}: {e}") from e
    assert isinstance(model, HairModel), label
    assert model.n_strands >= 1 and int(model.counts.sum()) == model.n_points, label
    assert model.n_points * 12 + HAIR_HEADER_SIZE <= len(data), label
    for arr in (model.points, model.point_thickness(), model.point_transparency(),
                model.point_colors()):
        assert np.isfinite(arr).all(), label
    assert (model.point_thickness() >= 0).all(), label
    t = model.tangents()
    assert np.isfinite(t).all(), label
    model.drawable()
    again = decode_hair(encode_hair(model, info=""))
    assert np.array_equal(again.points, model.points), label
    return "read"


def run_cases(n_cases: int, seed: int) -> dict[str, int]:
    rng = np.random.default_rng(seed)
    outcomes = {"refused": 0, "read": 0}
    for i in range(n_cases):
        flags = ALL_FLAGS[i % len(ALL_FLAGS)]
        base = valid_file(flags, rng)
        desc, data = mutate(base, rng)
        outcomes[check_outcome(data, f"case {i} (seed {seed}, flags {flags:#x}): {desc}")] += 1
    return outcomes


@pytest.mark.parametrize("flags", ALL_FLAGS, ids=[f"flags{f:#04x}" for f in ALL_FLAGS])
def test_valid_files_of_every_flag_combination_read_back(flags):
    rng = np.random.default_rng(flags)
    data = valid_file(flags, rng)
    assert struct.unpack_from("<I", data, 12)[0] == flags
    assert check_outcome(data, f"flags {flags:#x}") == "read"
    for cut in range(len(data)):  # every truncation of a valid file is refused
        assert check_outcome(data[:cut], f"flags {flags:#x} cut {cut}") == "refused"


def test_fuzz_a_few_hundred_cases():
    outcomes = run_cases(400, seed=20030801)
    # both outcomes occur, so the fuzzer reaches past the header checks
    assert outcomes["refused"] > 50 and outcomes["read"] > 20, outcomes


@pytest.mark.slow
def test_fuzz_ten_thousand_cases():
    outcomes = run_cases(12_000, seed=12)
    assert sum(outcomes.values()) == 12_000
    assert outcomes["refused"] > 1000 and outcomes["read"] > 500, outcomes


def _peak_bytes(fn) -> int:
    tracemalloc.start()
    try:
        tracemalloc.reset_peak()
        fn()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def _refuse(data: bytes) -> None:
    with pytest.raises(HairFileError):
        decode_hair(data)


@pytest.mark.parametrize("segments", [False, True])
@pytest.mark.parametrize("field", ["points", "strands"])
def test_header_claiming_2_32_points_does_not_allocate(field, segments):
    """A small file whose header claims 2^32 − 1 points (or strands) is refused before any
    array is allocated: tracemalloc's peak stays within a few copies of the file."""
    flags = HAIR_FLAG_POINTS | (HAIR_FLAG_SEGMENTS if segments else 0)
    data = bytearray(valid_file(flags, np.random.default_rng(1)))
    big = 2**32 - 1
    # strands × (default segments + 1) = points, so only the sizes can refuse the file
    strands, segs = (1, big - 1) if field == "points" else (big, 0)
    struct.pack_into("<II", data, 4, strands, big)
    struct.pack_into("<I", data, 16, segs)
    peak = _peak_bytes(lambda: _refuse(bytes(data)))
    assert peak <= MEMORY_FACTOR * len(data) + MEMORY_SLACK, f"peak {peak} bytes"


def test_fuzz_memory_is_bounded_by_the_file_size():
    rng = np.random.default_rng(7)
    worst = 0.0
    for i in range(120):
        flags = ALL_FLAGS[i % len(ALL_FLAGS)]
        desc, data = mutate(valid_file(flags, rng), rng)

        def decode(data=data):
            try:
                decode_hair(data)
            except HairFileError:
                pass

        peak = _peak_bytes(decode)
        assert peak <= MEMORY_FACTOR * len(data) + MEMORY_SLACK, (desc, peak, len(data))
        worst = max(worst, peak / max(len(data), 1))
    assert worst > 0


def test_damaged_files_on_disk_are_hair_file_errors_naming_the_path(tmp_path):
    rng = np.random.default_rng(3)
    data = valid_file(ALL_FLAGS[-1], rng)
    path = tmp_path / "damaged.hair"
    path.write_bytes(data[: len(data) - 5])
    with pytest.raises(HairFileError, match="damaged.hair.*truncated"):
        read_hair(path)
    with pytest.raises(HairFileError, match="cannot read HAIR file"):
        read_hair(tmp_path / "missing.hair")
    with pytest.raises(HairFileError, match="cannot read HAIR file"):
        read_hair(tmp_path)  # a folder
