"""Host layouts generated from the WGSL (marschner_wgpu.wgsl.layout, marschner_wgpu.gpu.structs).

The WGSL struct is the source of truth; ``struct_dtype`` turns it into the NumPy dtype the
host fills. Three levels of check:

- the parser itself on small structs, against layouts worked out by hand from the WGSL rules
  (WGSL §14.4: align/size f32 4/4, vec2 8/8, vec3 16/12, vec4 16/16, mat4x4f 16/64; a member's
  offset is rounded up to its alignment; a struct's size to its largest alignment; the uniform
  address space wants array strides and struct/array member offsets in multiples of 16);
- the package's uniforms against literal offsets (regression: a change to a WGSL struct must
  show up here, reviewed);
- a GPU round trip: NumPy writes the buffer through the generated dtype, a compute shader reads
  every member in WGSL and echoes its bits.
"""

from __future__ import annotations

import doctest
import re

import numpy as np
import pytest

from marschner_wgpu import wgsl
from marschner_wgpu.gpu import structs
from marschner_wgpu.wgsl import layout
from marschner_wgpu.wgsl.layout import (
    WgslLayoutError,
    const_value,
    parse_const_value,
    parse_struct_dtype,
    struct_dtype,
)

F, U, V3, V4, M4 = "<f4", "<u4", ("<f4", (3,)), ("<f4", (4,)), ("<f4", (16,))


def _layout(dt: np.dtype) -> list[tuple[str, np.dtype, int]]:
    return [(n, dt.fields[n][0], dt.fields[n][1]) for n in dt.names]


def _expect(names, formats, offsets, itemsize) -> np.dtype:
    return np.dtype({"names": names, "formats": formats, "offsets": offsets,
                     "itemsize": itemsize})


def assert_same_layout(got: np.dtype, want: np.dtype) -> None:
    """Names, formats, offsets and itemsize equal, field by field (nested structs included)."""
    assert got.names == want.names, f"names {got.names} != {want.names}"
    for (n, gdt, goff), (_, wdt, woff) in zip(_layout(got), _layout(want), strict=True):
        assert goff == woff, f"{n}: offset {goff}, expected {woff}"
        assert gdt == wdt, f"{n}: format {gdt}, expected {wdt}"
    assert got.itemsize == want.itemsize, f"itemsize {got.itemsize}, expected {want.itemsize}"


# --- the parser ------------------------------------------------------------------------------

def test_vec3_then_f32_packs_into_one_row():
    dt = parse_struct_dtype("struct S { a: vec3f, b: f32, c: f32, d: vec3<f32>, }", "S")
    assert_same_layout(dt, _expect(["a", "b", "c", "d"], [V3, F, F, V3], [0, 12, 16, 32], 48))


def test_f32_before_vec3_leaves_a_gap():
    dt = parse_struct_dtype("struct S { a: f32, b: vec3f, c: f32 }", "S")
    assert_same_layout(dt, _expect(["a", "b", "c"], [F, V3, F], [0, 16, 28], 32))


def test_vec2_and_integer_types():
    dt = parse_struct_dtype("struct S { a: u32, b: vec2f, c: i32, d: vec4u }", "S")
    assert_same_layout(dt, _expect(["a", "b", "c", "d"], [U, ("<f4", (2,)), "<i4", ("<u4", (4,))],
                                   [0, 8, 16, 32], 48))


def test_mat4x4f_is_16_floats_aligned_to_16():
    dt = parse_struct_dtype("struct S { k: f32, m: mat4x4f, n: mat4x4<f32>, t: f32 }", "S")
    assert_same_layout(dt, _expect(["k", "m", "n", "t"], [F, M4, M4, F], [0, 16, 80, 144], 160))


def test_nested_struct_takes_its_alignment_and_size():
    code = """
        struct Inner { v: vec3f, w: f32 }       // align 16, size 16
        struct Outer { a: f32, _pad: vec3f, inner: Inner, b: vec4f }
    """
    inner = _expect(["v", "w"], [V3, F], [0, 12], 16)
    dt = parse_struct_dtype(code, "Outer")
    assert_same_layout(dt, _expect(["a", "_pad", "inner", "b"], [F, V3, inner, V4],
                                   [0, 16, 32, 48], 64))
    assert_same_layout(dt.fields["inner"][0], inner)


def test_array_stride_and_const_size():
    code = """
        const N: u32 = 3u;
        struct E { p: vec3f, k: u32, q: vec2f }   // align 16, size 24 → 32
        struct S { a: array<vec4f, 2>, e: array<E, N>, m: array<mat4x4f, 1> }
    """
    e = _expect(["p", "k", "q"], [V3, U, ("<f4", (2,))], [0, 12, 16], 32)
    dt = parse_struct_dtype(code, "S")
    assert_same_layout(dt, _expect(["a", "e", "m"], [(V4[0], (2, 4)), (e, (3,)), ("<f4", (1, 16))],
                                   [0, 32, 128], 192))
    assert dt.fields["e"][0].subdtype[0].itemsize == 32  # the stride


def test_uniform_array_stride_must_be_a_multiple_of_16():
    code = "struct S { a: array<f32, 4>, b: array<vec2f, 2> }"
    with pytest.raises(WgslLayoutError, match=r"member a: array<f32,4> has a stride of 4 bytes"):
        parse_struct_dtype(code, "S")
    # Storage buffers have no such constraint: the natural strides, no padding added.
    dt = parse_struct_dtype(code, "S", address_space="storage")
    assert [dt.fields[n][1] for n in dt.names] == [0, 16] and dt.itemsize == 32


def test_uniform_struct_member_needs_16_byte_alignment_and_span():
    code = "struct P { x: f32, y: f32 }  struct S { a: f32, p: P, b: f32 }"
    with pytest.raises(WgslLayoutError, match=r"member p: a struct-typed member at offset 4"):
        parse_struct_dtype(code, "S")
    dt = parse_struct_dtype(code, "S", address_space="storage")
    assert [dt.fields[n][1] for n in dt.names] == [0, 4, 12] and dt.itemsize == 16
    code = "struct P { x: f32 }  struct S { @align(16) p: P, b: f32 }"
    with pytest.raises(WgslLayoutError, match=r"member b starts 4 bytes after .* needs 16"):
        parse_struct_dtype(code, "S")


def test_align_and_size_attributes():
    dt = parse_struct_dtype("struct S { @size(16) a: f32, @align(32) b: vec2f }", "S")
    assert_same_layout(dt, _expect(["a", "b"], [F, ("<f4", (2,))], [0, 32], 64))


def test_comments_and_io_attributes_are_ignored():
    code = """
        /* struct S { wrong: f32 } */
        struct S {
            @location(0) a: vec3f,   // b: f32, in a comment
            @builtin(position) b: vec4f,
            @location(1) @interpolate(flat, either) c: u32,
        }
    """
    dt = parse_struct_dtype(code, "S", address_space="storage")
    assert dt.names == ("a", "b", "c") and [dt.fields[n][1] for n in dt.names] == [0, 16, 32]


def test_unknown_struct_is_a_clear_error():
    with pytest.raises(WgslLayoutError, match=r"no struct Nope in mw_hair_shading\.wgsl"):
        struct_dtype("Nope", "mw_hair_shading.wgsl")
    with pytest.raises(WgslLayoutError, match="no struct T in <source>"):
        parse_struct_dtype("struct S { a: f32 }", "T")
    with pytest.raises(WgslLayoutError, match="no WGSL file 'nope.wgsl'"):
        struct_dtype("MwLight", "nope.wgsl")
    assert issubclass(WgslLayoutError, ValueError)


@pytest.mark.parametrize(("member", "message"), [
    ("a: f16", "type f16 is not supported"),
    ("a: bool", "type bool is not supported"),
    ("a: vec3h", "type vec3h is not supported"),
    ("a: mat3x3f", "vec3 columns carry 4 padding bytes"),
    ("a: array<vec3f, 2>", "carries 4 padding bytes"),
    ("a: array<vec4f>", "runtime-sized"),
    ("a: texture_2d<f32>", "type texture_2d<f32> is not supported"),
    ("a: Unknown", "type Unknown is not supported"),
    ("a: array<vec4f, M>", "no module-scope `const M`"),
])
def test_unsupported_type_is_a_clear_error(member, message):
    with pytest.raises(WgslLayoutError, match=rf"struct S \(<source>\), member a: .*{message}"):
        parse_struct_dtype(f"struct S {{ {member} }}", "S")


def test_const_values():
    code = """
        const A: u32 = 8u;   const B: i32 = -2i;   const C: f32 = 1.0e-3;  const D = 7;
        const E: f32 = 2;    const G = 0x10u;      const H: u32 = A;       const K = 2.5f;
        override O: u32 = 3u;
        const X: u32 = 1.5;  const Y: u32 = -1;    const Z: f32 = A * 2.0;
        fn f() { const L: u32 = 9u; }
    """
    got = {n: parse_const_value(code, n) for n in "ABCDEGHK"}
    assert got == {"A": 8, "B": -2, "C": 1.0e-3, "D": 7, "E": 2.0, "G": 16, "H": 8, "K": 2.5}
    assert type(got["A"]) is int and type(got["E"]) is float
    for name, message in [("O", "is an `override`"),
                          ("X", "abstract-float value '1.5' does not convert to u32"),
                          ("Y", "outside the u32 range"), ("Z", "is not a literal"),
                          ("L", "no module-scope `const L`")]:
        with pytest.raises(WgslLayoutError, match=message):
            parse_const_value(code, name)


def test_package_const_values():
    assert const_value("MW_MAX_LIGHTS", "mw_constants.wgsl") == 8
    # Found through the requirements of the file named, old file names included.
    assert const_value("MW_MAX_LIGHTS", "entry_hair_lines.wgsl") == 8
    assert const_value("MW_MAX_LIGHTS", "hair_lines.wgsl") == 8
    assert const_value("MW_PI", "mw_math.wgsl") == 3.14159265358979
    with pytest.raises(WgslLayoutError, match=r"MW_SHADING in bind_hair\.wgsl is an `override`"):
        const_value("MW_SHADING", "entry_hair_lines.wgsl")
    with pytest.raises(WgslLayoutError, match=r"no module-scope `const MW_NOPE` in "
                                              r"mw_math\.wgsl \(or its requirements "
                                              r"mw_constants\.wgsl\)"):
        const_value("MW_NOPE", "mw_math.wgsl")


@pytest.mark.parametrize("module", [layout, wgsl], ids=lambda m: m.__name__)
def test_docstring_examples(module):
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0


# --- the package's uniforms (literal offsets: a change to a WGSL struct shows up here) --------

LIGHT = _expect(["vector", "kind", "radiance", "_pad0"], [V3, U, V3, F], [0, 12, 16, 28], 32)
SHADOW_LIGHT = _expect(["view_proj", "layer_depth", "kappa", "layer_base", "depth_layer",
                        "texel_size", "line_rule", "strand_weight", "layer_growth"],
                       [M4, F, F, U, U, F, U, F, F], [0, 64, 68, 72, 76, 80, 84, 88, 92], 96)
EXPECTED = {
    "MARSCHNER_PARAMS_DTYPE": _expect(
        ["sigma_a", "eta", "alpha", "glint_scale", "beta", "caustic_width", "caustic_fade",
         "caustic_limit", "eccentricity", "longitudinal"],
        [V3, F, V3, F, V3, F, F, F, F, U], [0, 12, 16, 28, 32, 44, 48, 52, 56, 60], 64),
    "FRAME_DTYPE": _expect(
        ["view_proj", "model", "eye", "light_count", "diffuse_color", "diffuse_strength",
         "ambient_color", "head_ambient", "head_color", "_pad0"],
        [M4, M4, V3, U, V3, F, V3, F, V3, F], [0, 64, 128, 140, 144, 156, 160, 172, 176, 188],
        192),
    "LIGHT_DTYPE": LIGHT,
    "LIGHTS_DTYPE": _expect(["lights"], [(LIGHT, (8,))], [0], 256),
    "TONEMAP_DTYPE": _expect(["exposure_scale", "_pad0", "_pad1", "_pad2"], [F, F, F, F],
                             [0, 4, 8, 12], 16),
    "SHADOW_LIGHT_DTYPE": SHADOW_LIGHT,
    "SHADOWS_DTYPE": _expect(["lights"], [(SHADOW_LIGHT, (8,))], [0], 768),
}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_generated_uniform_layouts(name):
    assert_same_layout(getattr(structs, name), EXPECTED[name])


def test_max_lights():
    from marschner_wgpu import scene

    assert structs.MAX_LIGHTS == 8
    assert scene.MAX_LIGHTS == structs.MAX_LIGHTS  # the scene's limit is the shaders' array size
    assert structs.LIGHTS_DTYPE["lights"].shape == (structs.MAX_LIGHTS,)
    assert structs.SHADOWS_DTYPE["lights"].shape == (structs.MAX_LIGHTS,)


FLAT_UNIFORMS = ["MARSCHNER_PARAMS_DTYPE", "FRAME_DTYPE", "LIGHT_DTYPE", "TONEMAP_DTYPE",
                 "SHADOW_LIGHT_DTYPE"]


@pytest.mark.parametrize("name", FLAT_UNIFORMS)
def test_rows_are_16_bytes_with_named_padding(name):
    """STYLE.md: 16-byte rows (vec4f, or vec3f + f32), padding as named fields."""
    dt = getattr(structs, name)
    assert dt.itemsize % 16 == 0
    covered = 0
    for member, fdt, offset in _layout(dt):
        end = offset + fdt.itemsize
        if fdt.itemsize <= 16:
            assert offset // 16 == (end - 1) // 16, f"{member} straddles a 16-byte row"
        else:
            assert offset % 16 == 0, f"{member} ({fdt.itemsize} bytes) does not start a row"
        covered += fdt.itemsize
    assert covered == dt.itemsize, "implicit padding: add named _pad fields"


def _module_scope(kind: str) -> dict[str, list[str]]:
    """Name → the files declaring a module-scope ``kind`` (const, struct) of that name."""
    found: dict[str, list[str]] = {}
    for name in wgsl.list_files():
        text = layout._strip_comments(wgsl.read(name))
        for decl in layout._declarations([(name, text)]).values():
            if decl.kind == kind:
                found.setdefault(decl.name, []).append(name)
    return found


def test_every_const_and_struct_is_declared_in_one_file():
    """One fact, one declaration: the files are composed in many combinations, so a name
    declared in two files would be two copies that can drift (or a redeclaration error)."""
    for kind in ("const", "struct"):
        twice = {n: f for n, f in _module_scope(kind).items() if len(f) > 1}
        assert not twice, f"{kind}s declared in more than one file: {twice}"
    assert _module_scope("const")["MW_MAX_LIGHTS"] == ["mw_constants.wgsl"]
    text = "".join(wgsl.read(f) for f in wgsl.list_files())
    assert not re.search(r"\bMW_SHADOW_MAX_LIGHTS\b", text)
    assert not re.search(r"array<\s*Mw\w+\s*,\s*\d", text), "light arrays must use MW_MAX_LIGHTS"


# --- the GPU reads what NumPy wrote ------------------------------------------------------------

def _leaves(dt: np.dtype, expr: str, base: int = 0):
    """(WGSL expression, byte offset, is_u32) of every scalar of ``dt`` in memory order."""
    for name in dt.names:
        fdt, off = dt.fields[name][:2]
        path, off = f"{expr}.{name}", base + off
        if fdt.subdtype is None:
            yield path, off, fdt == np.dtype("<u4")
            continue
        elem, shape = fdt.subdtype
        if elem.names:  # array of structs
            for i in range(shape[0]):
                yield from _leaves(elem, f"{path}[{i}]", off + i * elem.itemsize)
        else:  # vector (N,) or mat4x4f (16,), column-major
            n = int(np.prod(shape))
            for i in range(n):
                index = f"[{i // 4}][{i % 4}]" if n == 16 else f"[{i}]"
                yield f"{path}{index}", off + 4 * i, elem == np.dtype("<u4")


# (struct, host dtype, file composed, uniform variable and binding in group 0; None: declare one)
ROUND_TRIPS = [
    ("MwMarschnerParams", "MARSCHNER_PARAMS_DTYPE", "bind_bake.wgsl", ("mw_bake_params", 0)),
    ("MwTonemap", "TONEMAP_DTYPE", "entry_tonemap.wgsl", ("params", 1)),
    ("MwFrame", "FRAME_DTYPE", "mw_hair_shading.wgsl", None),
    ("MwLights", "LIGHTS_DTYPE", "mw_hair_shading.wgsl", None),
    ("MwShadows", "SHADOWS_DTYPE", "mw_shadow.wgsl", None),
]


@pytest.mark.gpu
@pytest.mark.parametrize(("struct", "dtype_name", "file", "binding"), ROUND_TRIPS,
                         ids=[r[0] for r in ROUND_TRIPS])
def test_wgsl_reads_what_numpy_wrote(device, struct, dtype_name, file, binding):
    """NumPy fills the uniform through the generated dtype (a distinct value in every 4-byte
    word, so a member read at a wrong offset shows); a compute shader reads every scalar of
    every member, by name, and writes its bits to a storage buffer in member order."""
    import wgpu

    from marschner_wgpu import gpu

    dt = getattr(structs, dtype_name)
    var, slot = binding or ("probe_in", 0)
    decl = "" if binding else f"@group(0) @binding(0) var<uniform> probe_in: {struct};\n"
    leaves = list(_leaves(dt, var))
    body = "\n".join(f"    probe_out[{k}] = {e if u else f'bitcast<u32>({e})'};"
                     for k, (e, _, u) in enumerate(leaves))
    src = wgsl.source(file) + f"""
{decl}@group(1) @binding(0) var<storage, read_write> probe_out: array<u32, {len(leaves)}>;
@compute @workgroup_size(1)
fn probe_echo() {{
{body}
}}
"""
    words = np.arange(dt.itemsize // 4, dtype=np.float32) + 0.25  # finite, distinct bits
    arr = np.frombuffer(words.tobytes(), dtype=dt, count=1)
    d = gpu.get_device()
    pipe = gpu.compute_pipeline(src, "probe_echo", label=f"{struct} echo")
    ub = d.create_buffer_with_data(data=arr.tobytes(), usage=wgpu.BufferUsage.UNIFORM)
    ob = d.create_buffer(size=4 * len(leaves),
                         usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC)
    bg0 = d.create_bind_group(layout=pipe.get_bind_group_layout(0), entries=[
        {"binding": slot, "resource": {"buffer": ub}}])
    bg1 = d.create_bind_group(layout=pipe.get_bind_group_layout(1), entries=[
        {"binding": 0, "resource": {"buffer": ob}}])
    enc = d.create_command_encoder()
    cp = enc.begin_compute_pass()
    cp.set_pipeline(pipe)
    cp.set_bind_group(0, bg0)
    cp.set_bind_group(1, bg1)
    gpu.dispatch(cp, 1)
    cp.end()
    gpu.submit(enc.finish())
    got = gpu.read_buffer(ob, np.uint32)
    want = words.view(np.uint32)[[off // 4 for _, off, _ in leaves]]
    bad = [(e, int(g), int(w)) for (e, _, _), g, w in zip(leaves, got, want, strict=True) if g != w]
    assert not bad, f"{struct}: WGSL read other bytes than NumPy wrote at {bad[:4]}"
    assert len(leaves) * 4 == dt.itemsize  # every byte of the uniform was a member's
