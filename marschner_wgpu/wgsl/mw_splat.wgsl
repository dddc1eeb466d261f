// requires: mw_constants.wgsl
//
// mw_splat.wgsl — the segment walk shared by the compute splats (entry_shadow_splat.wgsl: the
// deep maps from each light; entry_eye_splat.wgsl: the eye planes from the camera): the hair's
// line strips walked in a compute shader, one invocation per strip index, instead of
// rasterised. Library file (functions only); each entry projects the two ends of its segment
// into its own texel space and calls these.
//
// The rule: segment a → b (texel space, x right, y down) takes one sample per texel column of
// its major axis, at the centre c + ½ of each column c it crosses, [min, max) along the major
// axis: the diamond-exit rule of line rasterisers (a shared end is sampled by one of its two
// segments only), for which mw_line_coverage (one fragment per major-axis column) is exact.
// The sample's texel is the one holding the segment's point over the column centre: the pixel
// whose centre is nearest the line in that column, the fragment mw_line_fragment_coverage
// keeps. The rasterised passes they replace are their reference: tests/render/test_shadows.py
// and tests/render/test_eye_visibility.py hold each splat to its lines.

// Invocations per workgroup: one strip index each (passes.shadow_maps.SPLAT_WORKGROUP, the
// host's dispatch divisor for both splats).
const MW_SPLAT_WORKGROUP: u32 = 64u;

// The texel columns a segment samples.
struct MwSplatColumns {
    c0: i32,       // first texel column of the major axis sampled (clamped to the map)
    c1: i32,       // one past the last
    am: f32,       // the ends' coordinates along the major axis
    bm: f32,
}

// The columns of segment a → b (texel space) on a map of `size` texels: c ∈ [c0, c1) with
// c + ½ ∈ [min(am, bm), max(am, bm)), clamped to the map along the major axis (x when
// |Δx| ≥ |Δy|).
fn mw_splat_columns(a: vec2f, b: vec2f, size: vec2u) -> MwSplatColumns {
    let d = b - a;
    let x_major = abs(d.x) >= abs(d.y);
    var s: MwSplatColumns;
    s.am = select(a.y, a.x, x_major);
    s.bm = select(b.y, b.x, x_major);
    let n = i32(select(size.y, size.x, x_major));
    s.c0 = clamp(i32(ceil(min(s.am, s.bm) - 0.5)), 0, n);
    s.c1 = clamp(i32(ceil(max(s.am, s.bm) - 0.5)), 0, n);
    return s;
}

// Where along the segment column c's sample lies (c0 ≤ c < c1 implies am ≠ bm).
fn mw_splat_t(s: MwSplatColumns, c: i32) -> f32 {
    return (f32(c) + 0.5 - s.am) / (s.bm - s.am);
}

// The row-major index of the texel holding p (texel space) on a map of `size`, −1 off it.
fn mw_splat_texel_index(p: vec2f, size: vec2u) -> i32 {
    let t = vec2i(floor(p));
    let n = vec2i(size);
    let on = all(t >= vec2i(0)) && all(t < n);
    return select(-1, t.y * n.x + t.x, on);
}

// The invocation's strip index: rows of num_workgroups.x workgroups.
fn mw_splat_index(id: vec3u, groups: vec3u) -> u32 {
    return id.y * groups.x * MW_SPLAT_WORKGROUP + id.x;
}

// True when segment j (strip indices j, j + 1, which hold points i0 and i1) of an index buffer
// of `count` indices has two ends: j + 1 is inside the buffer and neither is a restart.
fn mw_splat_ends(i0: u32, i1: u32, j: u32, count: u32) -> bool {
    return j + 1u < count && i0 != MW_PRIMITIVE_RESTART && i1 != MW_PRIMITIVE_RESTART;
}
