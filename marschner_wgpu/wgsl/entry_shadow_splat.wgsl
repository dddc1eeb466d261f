// requires: mw_shadow.wgsl, mw_splat.wgsl
//
// entry_shadow_splat.wgsl — entry file of the light-space splat of the deep opacity maps
// (plan pass "shadow_splat", effects.shadow_raster = "compute"): the hair's line strips are
// walked in a compute shader, one invocation per segment, instead of rasterised. Each
// segment takes one sample per texel column of its major axis (texel-space, the column centres
// it crosses: the diamond-exit rule of mw_line_coverage, line_rule 0; mw_splat.wgsl), at the
// point of the segment over the column centre, its depth and α·c·k interpolated there.
//   cs_shadow_splat_front   atomicMax of mw_shadow_front_bits(z) (the bits of 1 − z) per
//                           texel: z₀, the first hair depth (0 where no hair, never for a
//                           sample; 1 − z > 0, so the u32 order is the f32 order)
//   cs_shadow_splat_slices  after it: slice mw_shadow_slice(z − z₀) of the sample's texel gets
//                           mw_shadow_slice_units(α·c·k), c = mw_shadow_strand_coverage (line
//                           rule 0), k = MwShadowLight.strand_weight, evaluated at the
//                           segment's ends and interpolated (as vs_shadow_hair's varying);
//                           none past the last plane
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

// One segment of the strip: its two ends and the texel columns it samples; `ok` is false at
// a restart or past the end of the index buffer.
struct MwSplatSegment {
    a: MwSplatPoint,
    b: MwSplatPoint,
    cols: MwSplatColumns,
    ok: bool,
}

// Segment j (strip indices j, j + 1).
fn mw_splat_segment(j: u32) -> MwSplatSegment {
    var s: MwSplatSegment;
    let n = arrayLength(&splat_indices);
    let i0 = splat_indices[min(j, n - 1u)];
    let i1 = splat_indices[min(j + 1u, n - 1u)];
    s.ok = mw_splat_ends(i0, i1, j, n);
    if (!s.ok) {
        return s;
    }
    s.a = mw_splat_point(i0);
    s.b = mw_splat_point(i1);
    s.cols = mw_splat_columns(s.a.texel.xy, s.b.texel.xy, vec2u(MW_SHADOW_SIZE));
    return s;
}

@compute @workgroup_size(MW_SPLAT_WORKGROUP)
fn cs_shadow_splat_front(@builtin(global_invocation_id) id: vec3u,
                         @builtin(num_workgroups) groups: vec3u) {
    let s = mw_splat_segment(mw_splat_index(id, groups));
    if (!s.ok) {
        return;
    }
    for (var c = s.cols.c0; c < s.cols.c1; c++) {
        let p = mix(s.a.texel, s.b.texel, mw_splat_t(s.cols, c));
        let k = mw_splat_texel_index(p.xy, vec2u(MW_SHADOW_SIZE));
        if (k >= 0) {
            atomicMax(&splat_front[k], mw_shadow_front_bits(p.z));
        }
    }
}

@compute @workgroup_size(MW_SPLAT_WORKGROUP)
fn cs_shadow_splat_slices(@builtin(global_invocation_id) id: vec3u,
                          @builtin(num_workgroups) groups: vec3u) {
    let s = mw_splat_segment(mw_splat_index(id, groups));
    if (!s.ok) {
        return;
    }
    var rule0 = shadow_light;
    rule0.line_rule = 0u;  // one sample per major-axis column
    // α·c·k at the two ends, interpolated along the segment as the rasterised pass's vertex
    // stage has it (vs_shadow_hair): one coverage per end, not per sample
    let w = max(shadow_light.strand_weight, MW_SHADOW_STRAND_WEIGHT_MIN);
    let xa = clamp(s.a.alpha, 0.0, 1.0) * mw_shadow_strand_coverage(rule0, s.a.radius,
                                                                    s.a.tangent) * w;
    let xb = clamp(s.b.alpha, 0.0, 1.0) * mw_shadow_strand_coverage(rule0, s.b.radius,
                                                                    s.b.tangent) * w;
    for (var c = s.cols.c0; c < s.cols.c1; c++) {
        let t = mw_splat_t(s.cols, c);
        let p = mix(s.a.texel, s.b.texel, t);
        let k = mw_splat_texel_index(p.xy, vec2u(MW_SHADOW_SIZE));
        if (k >= 0) {
            let z0 = mw_shadow_front_depth(atomicLoad(&splat_front[k]));
            let x = mw_shadow_plane_coord(p.z - z0, shadow_light.layer_depth,
                                          shadow_light.layer_growth);
            let slice = mw_shadow_slice(x, MW_SHADOW_LAYERS);
            if (slice < MW_SHADOW_LAYERS) {
                atomicAdd(&splat_slices[u32(k) * MW_SHADOW_LAYERS + slice],
                          mw_shadow_slice_units(mix(xa, xb, t)));
            }
        }
    }
}
