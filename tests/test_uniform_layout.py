"""The WGSL struct MwMarschnerParams (wgsl/mw_marschner.wgsl) is the source of truth for the
Marschner uniform (the bake's and the hair passes'); marschner_wgpu.bake.MARSCHNER_PARAMS_DTYPE
must match it member by member.

The parser applies the WGSL layout rules (WGSL spec §"Alignment and Size", uniform address
space): align/size f32 4/4, vec2 8/8, vec3 16/12, vec4 16/16; a member's offset is rounded up
to its alignment; the struct's size is rounded up to its largest alignment, and a uniform
struct's to 16."""

from __future__ import annotations

import re

import numpy as np
import pytest

from marschner_wgpu import bake, wgsl

# type → (align, size, numpy format)
WGSL_TYPES = {
    "f32": (4, 4, "<f4"), "u32": (4, 4, "<u4"), "i32": (4, 4, "<i4"),
    "vec2f": (8, 8, ("<f4", (2,))), "vec3f": (16, 12, ("<f4", (3,))),
    "vec4f": (16, 16, ("<f4", (4,))), "vec2u": (8, 8, ("<u4", (2,))),
    "vec3u": (16, 12, ("<u4", (3,))), "vec4u": (16, 16, ("<u4", (4,))),
}


def parse_struct(text: str, name: str) -> tuple[list[tuple[str, str, int]], int]:
    """[(member, type, offset)], size of ``struct name`` in ``text``."""
    m = re.search(r"struct\s+" + name + r"\s*\{(.*?)\}", re.sub(r"//[^\n]*", "", text), re.S)
    assert m, f"struct {name} not found"
    members = re.findall(r"(\w+)\s*:\s*([\w<>]+)\s*,", m.group(1) + ",")
    offset, align_max, out = 0, 1, []
    for member, typ in members:
        assert typ in WGSL_TYPES, f"{name}.{member}: type {typ} not handled by this parser"
        align, size, _ = WGSL_TYPES[typ]
        offset = -(-offset // align) * align
        out.append((member, typ, offset))
        offset += size
        align_max = max(align_max, align)
    size = -(-offset // max(align_max, 16)) * max(align_max, 16)
    return out, size


def test_parser_applies_vec3_alignment():
    members, size = parse_struct("struct S { a: f32, b: vec3f, c: f32, }", "S")
    assert members == [("a", "f32", 0), ("b", "vec3f", 16), ("c", "f32", 28)] and size == 32


def test_marschner_params_dtype_matches_wgsl_struct():
    members, size = parse_struct(wgsl.read("mw_marschner.wgsl"), "MwMarschnerParams")
    dt = bake.MARSCHNER_PARAMS_DTYPE
    assert list(dt.names) == [m for m, _, _ in members], "member names or order differ"
    for member, typ, offset in members:
        field_dtype, field_offset = dt.fields[member][:2]
        assert field_offset == offset, f"{member}: dtype offset {field_offset}, WGSL {offset}"
        assert field_dtype == np.dtype(WGSL_TYPES[typ][2]), f"{member}: {field_dtype} vs {typ}"
    assert dt.itemsize == size


def test_rows_are_16_bytes_with_named_padding():
    members, size = parse_struct(wgsl.read("mw_marschner.wgsl"), "MwMarschnerParams")
    assert size % 16 == 0
    for member, typ, offset in members:
        end = offset + WGSL_TYPES[typ][1]
        assert offset // 16 == (end - 1) // 16, f"{member} straddles a 16-byte row"
    covered = sum(WGSL_TYPES[t][1] for _, t, _ in members)
    assert covered == size, "implicit padding: add named _pad fields"


@pytest.mark.gpu
def test_wgsl_reads_what_numpy_wrote(device):
    """Round trip through the GPU: a shader copies the uniform's members into a buffer."""
    import wgpu

    from marschner_wgpu import MarschnerParams, gpu

    src = wgsl.source("bake_common.wgsl") + """
@group(0) @binding(2) var<storage, read_write> echo: array<vec4f, 4>;
@compute @workgroup_size(1)
fn echo_params() {
    let b = mw_bake_params;
    mw_bake_out[0] = 0u;
    echo[0] = vec4f(b.sigma_a, b.eta);
    echo[1] = vec4f(b.alpha, b.glint_scale);
    echo[2] = vec4f(b.beta, b.caustic_width);
    echo[3] = vec4f(b.caustic_fade, b.caustic_limit, b.eccentricity, b._pad0);
}
"""
    p = MarschnerParams(eta=1.6, sigma_a=(0.1, 0.2, 0.3), glint_scale=2.5, caustic_fade=0.25,
                        caustic_limit=0.35, eccentricity=0.9)
    arr = bake.marschner_params_array(p)
    d = gpu.get_device()
    pipe = gpu.compute_pipeline(src, "echo_params", label="uniform echo")
    ub = d.create_buffer_with_data(data=arr.tobytes(), usage=wgpu.BufferUsage.UNIFORM)
    sb = d.create_buffer(size=16, usage=wgpu.BufferUsage.STORAGE)
    eb = d.create_buffer(size=64, usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC)
    bg = d.create_bind_group(layout=pipe.get_bind_group_layout(0), entries=[
        {"binding": 0, "resource": {"buffer": ub}}, {"binding": 1, "resource": {"buffer": sb}},
        {"binding": 2, "resource": {"buffer": eb}}])
    enc = d.create_command_encoder()
    cp = enc.begin_compute_pass()
    cp.set_pipeline(pipe)
    cp.set_bind_group(0, bg)
    gpu.dispatch(cp, 1)
    cp.end()
    gpu.submit(enc.finish())
    got = gpu.read_buffer(eb, np.float32)
    want = np.frombuffer(arr.tobytes(), np.float32)
    assert np.array_equal(got, want)
