// requires: bind_oit.wgsl
//
// entry_hair_oit.wgsl — entry points of the hair drawn as line strips (topology line-strip,
// uint32 indices, primitive restart 0xFFFFFFFF between strands), single-sampled, each
// fragment weighted by the coverage of its pixel (mw_coverage.wgsl:
// mw_line_fragment_coverage, α = min(1, w/f) for the fragment nearest the centreline in its
// major-axis column) times the strand-point alpha, accumulated by weighted blended
// order-independent transparency [MB13] (mw_oit.wgsl) into two targets, each fragment
// weighted by its visibility from the eye (the eye_depth and eye_opacity passes of
// bind_oit.wgsl: the vertex stage alone, then fs_hair_oit_eye_opacity), depth-tested against
// a single-sample depth of the opaque head (no depth write); entry_oit_composite.wgsl then
// blends the result over the opaque image. Widths above f are capped at one pixel
// (docs/coverage.md): wider strands are drawn as ribbons (entry_hair_ribbon.wgsl).
//
// References: [MB13] (mw_oit.wgsl); [M03], [GG2], [CS], [SPEC] — see mw_hair_shading.wgsl.
//
// Bindings: bind_hair.wgsl (groups 0–3) and bind_oit.wgsl (group 3, bindings 4–6). Vertex buffers: buffer 0 as in bind_hair.wgsl;
// buffer 1 stride 4, @location(7) α float32 (strand-point alpha, shadows.strand_alpha).

struct HairOitVertexOut {
    @builtin(position) clip: vec4f,
    @location(0) world: vec3f,
    @location(1) tangent: vec3f,
    @location(2) color: vec3f,
    @location(3) axis: vec3f,
    @location(4) @interpolate(linear) screen_px: vec2f,
    @location(5) @interpolate(linear) dir_px: vec2f,
    @location(6) @interpolate(linear) width_px: f32,
    @location(7) smooth_rad: vec3f,  // bind_hair.wgsl HairVertexOut
    @location(8) direct: vec4f,
    @location(9) alpha: f32,       // strand-point alpha ∈ [0, 1]
}

@vertex
fn vs_hair_oit(v: HairVertexIn, @location(7) alpha: f32) -> HairOitVertexOut {
    let h = hair_raster(hair_vertex(v), v.radius);
    // The vertex on the sub-pixel grid, where the rasteriser puts it (mw_snap_px).
    let px = mw_snap_px(h.screen_px);
    let clip = mw_px_to_clip(px, h.clip, strand_raster.viewport);
    return HairOitVertexOut(clip, h.world, h.tangent, h.color, h.axis, px, h.dir_px,
                            h.width_px, h.smooth_rad, h.direct, clamp(alpha, 0.0, 1.0));
}

// α of a line fragment: its coverage of the pixel times the strand-point alpha.
fn hair_oit_alpha(f: HairOitVertexOut) -> f32 {
    let d = mw_line_distance(f.clip.xy, f.screen_px, f.dir_px);
    return f.alpha * mw_line_fragment_coverage(f.width_px, f.dir_px, d);
}

@fragment
fn fs_hair_oit(f: HairOitVertexOut) -> MwOitOut {
    let h = HairVertexOut(f.clip, f.world, f.tangent, f.color, f.axis, f.screen_px, f.dir_px,
                          f.width_px, f.smooth_rad, f.direct);
    let alpha = hair_oit_alpha(f);
    let w = oit_weight(f.world, f.clip.xy, f.clip.z);
    if (oit_hidden(alpha, w)) {
        discard;
    }
    return mw_oit_output_weighted(hair_fragment_radiance(h), alpha, w);
}

// eye_opacity: the fragment's τ into the eye planes (bind_oit.wgsl).
@fragment
fn fs_hair_oit_eye_opacity(f: HairOitVertexOut) -> EyePlanes {
    return oit_eye_planes(f.world, f.clip.xy, hair_oit_alpha(f));
}
