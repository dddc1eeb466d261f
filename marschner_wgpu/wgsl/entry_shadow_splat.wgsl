// requires: mw_shadow.wgsl
//
// entry_shadow_splat.wgsl — entry file of the light-space splat of the deep opacity maps
// (plan pass "shadow_splat", effects.shadow_raster = "compute"): the hair's line strips are
// walked in a compute shader, one invocation per segment, instead of rasterised. Each
// segment takes one sample per texel column of its major axis (texel-space, the column centres
// it crosses: the diamond-exit rule of mw_line_coverage, line_rule 0), at the point of the
// segment over the column centre, its radius, tangent and α interpolated there.
//   cs_shadow_splat_front   atomicMax of the bits of 1 − z per texel: z₀, the first hair depth
//                           (0 where no hair; 1 − z ≥ 0, so the u32 order is the f32 order)
//   cs_shadow_splat_slices  after it: slice mw_shadow_slice(z − z₀) of the sample's texel gets
//                           mw_shadow_slice_units(α·c·k), c = mw_shadow_strand_coverage (line
//                           rule 0), k = MwShadowLight.strand_weight; none past the last plane
// Lavapipe runs compute on every core, while its line rasteriser shades and bins on one
// (docs/shadows.md). Points off the map are skipped (the light frame encloses the bounds).
//
// Bindings
//   @group(0) @binding(0) shadow_light   uniform MwShadowLight (this pass's light)
//   @group(0) @binding(1) splat_points   storage array<f32>: 13 floats per point, the vertex
//                                        layout of gpu.geometry (position 0–2, tangent 3–5,
//                                        radius 12)
//   @group(0) @binding(2) splat_indices  storage array<u32>: the line-strip index buffer
//                                        (0xFFFFFFFF between strands)
//   @group(0) @binding(3) splat_alpha    storage array<f32>: strand-point α
//   @group(0) @binding(4) splat_front    storage array<atomic<u32>>: size² texels, row-major
//   @group(0) @binding(5) splat_slices   storage array<atomic<u32>>: size² × K slices, texel
//                                        (x, y) at (y·size + x)·K (cs_shadow_splat_slices)
//
// Override constants (marschner_wgpu.plan, key "shadow_splat"):
//   MW_SHADOW_LAYERS  K, the number of planes (4, 8, 12 or 16)
//   MW_SHADOW_SIZE    the maps' side, texels (effects.shadow_resolution)

override MW_SHADOW_LAYERS: u32 = 16u;
override MW_SHADOW_SIZE: u32 = 1024u;

@group(0) @binding(0) var<uniform> shadow_light: MwShadowLight;
@group(0) @binding(1) var<storage, read> splat_points: array<f32>;
@group(0) @binding(2) var<storage, read> splat_indices: array<u32>;
@group(0) @binding(3) var<storage, read> splat_alpha: array<f32>;
@group(0) @binding(4) var<storage, read_write> splat_front: array<atomic<u32>>;
@group(0) @binding(5) var<storage, read_write> splat_slices: array<atomic<u32>>;

// The line-strip restart index (gpu.geometry.RESTART_INDEX).
const MW_SPLAT_RESTART: u32 = 0xFFFFFFFFu;

struct MwSplatPoint {
    texel: vec3f,   // texel-space x, y (v down, as the maps) and light clip z
    tangent: vec3f, // world unit tangent
    radius: f32,
    alpha: f32,
}

fn mw_splat_point(i: u32) -> MwSplatPoint {
    let b = 13u * i;
    let p = vec3f(splat_points[b], splat_points[b + 1u], splat_points[b + 2u]);
    let c = mw_shadow_coords(shadow_light, p);
    var out: MwSplatPoint;
    out.texel = vec3f(c.xy * f32(MW_SHADOW_SIZE), c.z);
    out.tangent = vec3f(splat_points[b + 3u], splat_points[b + 4u], splat_points[b + 5u]);
    out.radius = splat_points[b + 12u];
    out.alpha = splat_alpha[i];
    return out;
}

// Segment j of the strip (indices j, j + 1), or false at a restart or past the end.
fn mw_splat_segment(j: u32) -> vec2u {
    let n = arrayLength(&splat_indices);
    if (j + 1u >= n) {
        return vec2u(MW_SPLAT_RESTART);
    }
    return vec2u(splat_indices[j], splat_indices[j + 1u]);
}

// The texel columns [c0, c1) of the major axis whose centres the segment a → b crosses,
// clamped to the map, and the major axis (0: x, 1: y).
fn mw_splat_columns(a: vec2f, b: vec2f) -> vec3i {
    let d = b - a;
    let major = select(1, 0, abs(d.x) >= abs(d.y));
    let am = select(a.y, a.x, major == 0);
    let bm = select(b.y, b.x, major == 0);
    let lo = min(am, bm);
    let hi = max(am, bm);
    let size = i32(MW_SHADOW_SIZE);
    let c0 = clamp(i32(ceil(lo - 0.5)), 0, size);
    let c1 = clamp(i32(ceil(hi - 0.5)), 0, size);
    return vec3i(c0, c1, major);
}

fn mw_splat_texel_index(p: vec2f) -> i32 {
    let t = vec2i(floor(p));
    let size = i32(MW_SHADOW_SIZE);
    let on = all(t >= vec2i(0)) && all(t < vec2i(size));
    return select(-1, t.y * size + t.x, on);
}

@compute @workgroup_size(64)
fn cs_shadow_splat_front(@builtin(global_invocation_id) id: vec3u,
        @builtin(num_workgroups) groups: vec3u) {
    let seg = mw_splat_segment(id.y * groups.x * 64u + id.x);
    if (seg.x == MW_SPLAT_RESTART || seg.y == MW_SPLAT_RESTART) {
        return;
    }
    let a = mw_splat_point(seg.x);
    let b = mw_splat_point(seg.y);
    let cols = mw_splat_columns(a.texel.xy, b.texel.xy);
    let am = select(a.texel.y, a.texel.x, cols.z == 0);
    let bm = select(b.texel.y, b.texel.x, cols.z == 0);
    for (var c = cols.x; c < cols.y; c++) {
        let t = (f32(c) + 0.5 - am) / (bm - am);
        let p = mix(a.texel, b.texel, t);
        let k = mw_splat_texel_index(p.xy);
        if (k >= 0) {
            atomicMax(&splat_front[k], bitcast<u32>(1.0 - clamp(p.z, 0.0, 1.0)));
        }
    }
}

@compute @workgroup_size(64)
fn cs_shadow_splat_slices(@builtin(global_invocation_id) id: vec3u,
        @builtin(num_workgroups) groups: vec3u) {
    let seg = mw_splat_segment(id.y * groups.x * 64u + id.x);
    if (seg.x == MW_SPLAT_RESTART || seg.y == MW_SPLAT_RESTART) {
        return;
    }
    let a = mw_splat_point(seg.x);
    let b = mw_splat_point(seg.y);
    let cols = mw_splat_columns(a.texel.xy, b.texel.xy);
    let am = select(a.texel.y, a.texel.x, cols.z == 0);
    let bm = select(b.texel.y, b.texel.x, cols.z == 0);
    var rule0 = shadow_light;
    rule0.line_rule = 0u;  // one sample per major-axis column
    let w = max(shadow_light.strand_weight, MW_SHADOW_STRAND_WEIGHT_MIN);
    for (var c = cols.x; c < cols.y; c++) {
        let t = (f32(c) + 0.5 - am) / (bm - am);
        let p = mix(a.texel, b.texel, t);
        let k = mw_splat_texel_index(p.xy);
        if (k >= 0) {
            let z0 = 1.0 - bitcast<f32>(atomicLoad(&splat_front[k]));
            let s = mw_shadow_slice(p.z - z0, shadow_light.layer_depth, MW_SHADOW_LAYERS);
            if (s < MW_SHADOW_LAYERS) {
                let tangent = mix(a.tangent, b.tangent, t);
                let cov = mw_shadow_strand_coverage(rule0, mix(a.radius, b.radius, t), tangent);
                let x = clamp(mix(a.alpha, b.alpha, t), 0.0, 1.0) * cov * w;
                atomicAdd(&splat_slices[u32(k) * MW_SHADOW_LAYERS + s],
                          mw_shadow_slice_units(x));
            }
        }
    }
}
