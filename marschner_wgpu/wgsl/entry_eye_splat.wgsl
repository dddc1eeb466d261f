// requires: mw_hair_shading.wgsl, mw_coverage.wgsl, mw_visibility.wgsl, mw_splat.wgsl
//
// entry_eye_splat.wgsl — entry file of the eye planes' splat (plan pass "eye_splat",
// effects.eye_raster = "compute"): the visibility planes of mw_visibility.wgsl built by a
// compute shader from the hair's line strips instead of the rasterised eye_depth and
// eye_opacity passes. One invocation per strip index; each segment is projected as the line
// pass's vertex stage projects it (frame.model, frame.view_proj, mw_clip_to_px, snapped to the
// rasteriser's sub-pixel grid by mw_snap_px) and takes one sample per pixel column of its major
// axis (mw_splat.wgsl), at the point over the column centre, where the screen position, ℓ, the
// projected width, the tangent's screen direction and α are interpolated (linearly in the
// screen, as the line pass's @interpolate(linear) coverage varyings are; for ℓ this differs
// from the perspective-correct value by (w₁ − w₀)²/(2(w₀ + w₁)) at a segment's middle: at most
// 1.6·10⁻⁴ of the depth range on the default scene, 3 % of an eye plane's spacing).
//   cs_eye_splat_front   atomicMax of mw_shadow_front_bits(ℓ) (the bits of 1 − ℓ) per pixel:
//                        ℓ₀, the first hair depth (0 where no hair, never for a sample: the
//                        frame's near/far margin keeps ℓ below MW_SHADOW_FRONT_Z_MAX)
//   cs_eye_splat_slices  after it: slice mw_shadow_slice(ℓ − ℓ₀) of the sample's pixel gets
//                        mw_shadow_slice_units(τ), τ = mw_eye_optical_depth(α·c) and c =
//                        mw_line_coverage of the interpolated width and unit direction: the
//                        coverage mw_line_fragment_coverage gives the fragment nearest the
//                        centreline (the one the sample lands in); none past the last plane
// entry_eye_resolve.wgsl then writes ℓ₀ (as the window depth d₀) and the planes' running sums
// into the same textures the rasterised passes fill, so eye_cut and hair_oit are unchanged.
// A segment with an end on or behind the camera plane (clip w ≤ MW_COVERAGE_CLIP_W_MIN) is
// skipped; samples off the target are skipped.
//
// Bindings
//   @group(0) @binding(0) frame          uniform MwFrame (mw_hair_shading.wgsl)
//   @group(0) @binding(1) strand_raster  uniform MwStrandRaster (mw_coverage.wgsl)
//   @group(0) @binding(2) eye_visibility uniform MwEyeVisibility (mw_visibility.wgsl)
//   @group(0) @binding(3) splat_points   storage array<f32>: 13 floats per point, the vertex
//                                        layout of gpu.geometry (position 0–2, tangent 3–5,
//                                        radius 12), object space
//   @group(0) @binding(4) splat_indices  storage array<u32>: the line-strip index buffer
//                                        (0xFFFFFFFF between strands)
//   @group(0) @binding(5) splat_alpha    storage array<f32>: strand-point α
//   @group(0) @binding(6) splat_front    storage array<atomic<u32>>: width × height pixels,
//                                        row-major
//   @group(0) @binding(7) splat_slices   storage array<atomic<u32>>: pixels × K slices, pixel
//                                        (x, y) at (y·width + x)·K (cs_eye_splat_slices)
//
// Override constants (marschner_wgpu.plan, key "eye_splat"):
//   MW_EYE_LAYERS  K, the eye planes (4, 8, 12 or 16)

override MW_EYE_LAYERS: u32 = 8u;

@group(0) @binding(0) var<uniform> frame: MwFrame;
@group(0) @binding(1) var<uniform> strand_raster: MwStrandRaster;
@group(0) @binding(2) var<uniform> eye_visibility: MwEyeVisibility;
@group(0) @binding(3) var<storage, read> splat_points: array<f32>;
@group(0) @binding(4) var<storage, read> splat_indices: array<u32>;
@group(0) @binding(5) var<storage, read> splat_alpha: array<f32>;
@group(0) @binding(6) var<storage, read_write> splat_front: array<atomic<u32>>;
@group(0) @binding(7) var<storage, read_write> splat_slices: array<atomic<u32>>;

struct MwEyeSplatPoint {
    px: vec2f,      // framebuffer position (pixels, y down), on the sub-pixel grid
    depth: f32,     // ℓ, normalised view depth (mw_eye_depth)
    dir_px: vec2f,  // the tangent's screen direction (mw_clip_dir_to_px)
    width_px: f32,  // projected width (mw_strand_width_px)
    alpha: f32,     // strand-point α
    front: bool,    // in front of the camera plane
}

fn mw_eye_splat_point(i: u32) -> MwEyeSplatPoint {
    let b = 13u * i;
    let p = vec3f(splat_points[b], splat_points[b + 1u], splat_points[b + 2u]);
    let t = vec3f(splat_points[b + 3u], splat_points[b + 4u], splat_points[b + 5u]);
    let world = (frame.model * vec4f(p, 1.0)).xyz;
    let tangent = mw_safe_normalize((frame.model * vec4f(t, 0.0)).xyz);
    let clip = frame.view_proj * vec4f(world, 1.0);
    let vp = strand_raster.viewport;
    var out: MwEyeSplatPoint;
    out.px = mw_snap_px(mw_clip_to_px(clip, vp));
    out.depth = mw_eye_depth(eye_visibility, world);
    out.dir_px = mw_clip_dir_to_px(clip, frame.view_proj * vec4f(tangent, 0.0), vp);
    out.width_px = mw_strand_width_px(splat_points[b + 12u], clip.w, strand_raster.focal_px);
    out.alpha = splat_alpha[i];
    out.front = clip.w > MW_COVERAGE_CLIP_W_MIN;
    return out;
}

// One segment of the strip: its two ends and the pixel columns it samples; `ok` is false at a
// restart, past the end of the index buffer, or with an end behind the camera plane.
struct MwEyeSplatSegment {
    a: MwEyeSplatPoint,
    b: MwEyeSplatPoint,
    cols: MwSplatColumns,
    ok: bool,
}

// The target's size in pixels.
fn mw_eye_splat_size() -> vec2u {
    return vec2u(strand_raster.viewport);
}

// Segment j (strip indices j, j + 1).
fn mw_eye_splat_segment(j: u32) -> MwEyeSplatSegment {
    var s: MwEyeSplatSegment;
    let n = arrayLength(&splat_indices);
    let i0 = splat_indices[min(j, n - 1u)];
    let i1 = splat_indices[min(j + 1u, n - 1u)];
    s.ok = mw_splat_ends(i0, i1, j, n);
    if (!s.ok) {
        return s;
    }
    s.a = mw_eye_splat_point(i0);
    s.b = mw_eye_splat_point(i1);
    s.ok = s.a.front && s.b.front;
    s.cols = mw_splat_columns(s.a.px, s.b.px, mw_eye_splat_size());
    return s;
}

@compute @workgroup_size(MW_SPLAT_WORKGROUP)
fn cs_eye_splat_front(@builtin(global_invocation_id) id: vec3u,
                      @builtin(num_workgroups) groups: vec3u) {
    let s = mw_eye_splat_segment(mw_splat_index(id, groups));
    if (!s.ok) {
        return;
    }
    for (var c = s.cols.c0; c < s.cols.c1; c++) {
        let t = mw_splat_t(s.cols, c);
        let k = mw_splat_texel_index(mix(s.a.px, s.b.px, t), mw_eye_splat_size());
        if (k >= 0) {
            atomicMax(&splat_front[k], mw_shadow_front_bits(mix(s.a.depth, s.b.depth, t)));
        }
    }
}

@compute @workgroup_size(MW_SPLAT_WORKGROUP)
fn cs_eye_splat_slices(@builtin(global_invocation_id) id: vec3u,
                       @builtin(num_workgroups) groups: vec3u) {
    let s = mw_eye_splat_segment(mw_splat_index(id, groups));
    if (!s.ok) {
        return;
    }
    for (var c = s.cols.c0; c < s.cols.c1; c++) {
        let t = mw_splat_t(s.cols, c);
        let k = mw_splat_texel_index(mix(s.a.px, s.b.px, t), mw_eye_splat_size());
        if (k >= 0) {
            let l0 = mw_shadow_front_depth(atomicLoad(&splat_front[k]));
            let l = clamp(mix(s.a.depth, s.b.depth, t), 0.0, 1.0);
            let slice = mw_shadow_slice(mw_eye_plane_coord(l - l0, eye_visibility),
                                        MW_EYE_LAYERS);
            if (slice < MW_EYE_LAYERS) {
                let u = mw_coverage_unit(mix(s.a.dir_px, s.b.dir_px, t));
                let cov = mw_line_coverage(mix(s.a.width_px, s.b.width_px, t), u);
                let alpha = clamp(mix(s.a.alpha, s.b.alpha, t), 0.0, 1.0) * cov;
                atomicAdd(&splat_slices[u32(k) * MW_EYE_LAYERS + slice],
                          mw_shadow_slice_units(mw_eye_optical_depth(alpha)));
            }
        }
    }
}
