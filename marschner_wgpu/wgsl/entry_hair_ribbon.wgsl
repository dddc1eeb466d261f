// requires: bind_oit.wgsl
//
// entry_hair_ribbon.wgsl — entry points of the hair drawn as camera-facing ribbons: a quad per
// strand segment built in the vertex shader by vertex pulling (no vertex buffer; the points
// and the line-strip indices of the line passes are read from storage buffers, nothing is
// duplicated on the host), single-sampled, each fragment weighted by its analytic coverage
// (mw_coverage.wgsl: mw_ribbon_coverage) times the strand-point alpha and accumulated by
// weighted blended OIT (mw_oit.wgsl) with each fragment's visibility from the eye
// (bind_oit.wgsl: the eye_depth and eye_opacity passes draw the same quads), depth-tested
// against the head, no depth write.
//
// Draw: non-indexed triangle list, 6 vertices per segment s of the index buffer: vertex
// 6·s + c is corner c of the quad of the segment from point indices[s] to indices[s + 1]
// (a segment that touches the restart index 0xFFFFFFFF is collapsed to nothing); a draw of
// indices [first, first + count) is vertices [6·first, 6·(first + count − 1)).
//
// Quad: at each end the centreline point is moved along the screen miter normal by
// ±h / max(n_m·n_s, MW_RIBBON_MITER_COS_MIN) (n_m·n_s = |u_1 + u_2|/2), h = w/2 + 1/2 + MW_RIBBON_MARGIN_PX pixels
// (w the projected width at that end; 1/2 ≥ f/2 so that every pixel whose footprint meets the
// band gets a fragment), n_s the segment's unit screen normal, n_m that of the miter
// direction (the mean of the unit screen directions of the two segments that meet there).
// Both segments compute the same offset from the same three points, so consecutive quads
// share their end vertices: no overlap, no gap. Depth, world position and shading are the
// centreline point's. The signed distance d of a fragment from its segment's line is affine
// in screen space, so it is written exactly at the corners and interpolated screen-linearly.
//
// References: [MB13] (mw_oit.wgsl); [M03], [GG2], [CS], [SPEC] — see mw_hair_shading.wgsl.
//
// Bindings: bind_hair.wgsl (groups 0–3), bind_oit.wgsl (group 3, bindings 4–6) and
//   @group(3) @binding(1) ribbon_points  storage array<f32>: 13 floats per point, the vertex
//                         buffer 0 layout of bind_hair.wgsl (MW_RIBBON_POINT_FLOATS)
//   @group(3) @binding(2) ribbon_indices storage array<u32>: the line-strip index buffer
//   @group(3) @binding(3) ribbon_alpha   storage array<f32>: strand-point alpha

// Floats per point in ribbon_points (bind_hair.wgsl's vertex buffer 0: 52 bytes).
const MW_RIBBON_POINT_FLOATS: u32 = 13u;
// Extra half-width (pixels) beyond w/2 + 1/2: room for f32 rounding at the band's edge.
const MW_RIBBON_MARGIN_PX: f32 = 0.05;
// Floor on the cosine between the miter normal and a segment's normal: a join sharper than
// ≈ 2·acos(0.25) = 151° gets a miter at most 4 half-widths long (a small overlap there).
const MW_RIBBON_MITER_COS_MIN: f32 = 0.25;
// |u_1 + u_2| below which two unit directions count as a hairpin (a turn of ≈ 179.9°).
const MW_RIBBON_HAIRPIN_LEN: f32 = 1.0e-3;

@group(3) @binding(1) var<storage, read> ribbon_points: array<f32>;
@group(3) @binding(2) var<storage, read> ribbon_indices: array<u32>;
@group(3) @binding(3) var<storage, read> ribbon_alpha: array<f32>;

struct HairRibbonVertexOut {
    @builtin(position) clip: vec4f,
    @location(0) world: vec3f,
    @location(1) tangent: vec3f,
    @location(2) color: vec3f,
    @location(3) axis: vec3f,
    @location(4) @interpolate(linear) screen_px: vec2f,
    @location(5) @interpolate(linear) dir_px: vec2f,  // the segment's screen direction
    @location(6) @interpolate(linear) width_px: f32,
    @location(7) smooth_rad: vec3f,                  // bind_hair.wgsl HairVertexOut
    @location(8) direct: vec4f,
    @location(9) alpha: f32,                         // strand-point alpha ∈ [0, 1]
    @location(10) @interpolate(linear) d_px: f32,    // signed distance from the segment line
}

fn ribbon_vec3(p: u32, k: u32) -> vec3f {
    let i = p * MW_RIBBON_POINT_FLOATS + k;
    return vec3f(ribbon_points[i], ribbon_points[i + 1u], ribbon_points[i + 2u]);
}

// Point p of the chunk as vertex buffer 0 would deliver it.
fn ribbon_point(p: u32) -> HairVertexIn {
    return HairVertexIn(ribbon_vec3(p, 0u), ribbon_vec3(p, 3u), ribbon_vec3(p, 6u),
                        ribbon_vec3(p, 9u), ribbon_points[p * MW_RIBBON_POINT_FLOATS + 12u]);
}

// Pixel position of point p (centreline).
fn ribbon_px(p: u32) -> vec2f {
    let world = (frame.model * vec4f(ribbon_vec3(p, 0u), 1.0)).xyz;
    return mw_clip_to_px(frame.view_proj * vec4f(world, 1.0), strand_raster.viewport);
}

fn ribbon_unit(v: vec2f) -> vec2f {
    return mw_coverage_unit(v);
}

// Unit screen normal (y down: the direction rotated by +90°).
fn ribbon_normal(u: vec2f) -> vec2f {
    return vec2f(-u.y, u.x);
}

@vertex
fn vs_hair_ribbon(@builtin(vertex_index) vid: u32) -> HairRibbonVertexOut {
    let s = vid / 6u;
    let c = vid % 6u;
    let n_idx = arrayLength(&ribbon_indices);
    let ia = ribbon_indices[min(s, n_idx - 1u)];
    let ib = ribbon_indices[min(s + 1u, n_idx - 1u)];
    let dead = ia == MW_PRIMITIVE_RESTART || ib == MW_PRIMITIVE_RESTART || s + 1u >= n_idx;
    // Neighbours for the miters: the previous and next points of the strand, or the ends.
    let ip_raw = ribbon_indices[select(s - 1u, s, s == 0u)];
    let in_raw = ribbon_indices[min(s + 2u, n_idx - 1u)];
    let a = select(ia, 0u, dead);
    let b = select(ib, 0u, dead);
    let ip = select(ip_raw, a, s == 0u || ip_raw == MW_PRIMITIVE_RESTART);
    let inext = select(in_raw, b, s + 2u >= n_idx || in_raw == MW_PRIMITIVE_RESTART);
    // Corner c: (end, side) = (0, −), (0, +), (1, −), (0, +), (1, +), (1, −).
    let at_b = c == 2u || c == 4u || c == 5u;
    let side = select(-1.0, 1.0, c == 1u || c == 3u || c == 4u);

    let pa = ribbon_px(a);
    let pb = ribbon_px(b);
    let u_s = ribbon_unit(pb - pa);
    let n_s = ribbon_normal(u_s);
    // Miter at this end: the mean of this segment's direction and the neighbour segment's.
    let u_nb = select(ribbon_unit(pa - ribbon_px(ip)), ribbon_unit(ribbon_px(inext) - pb), at_b);
    let u_nb_ok = select(u_s, u_nb, dot(u_nb, u_nb) > 0.5);
    // n_m·n_s = cos(half the turn) = |u_s + u_nb|/2, symmetric in the two segments, so both
    // compute the same offset; a hairpin (u_nb ≈ −u_s) keeps the segment's own normal.
    let sum = u_s + u_nb_ok;
    let len = length(sum);
    let bend = len > MW_RIBBON_HAIRPIN_LEN;
    let n_m = ribbon_normal(select(u_s, sum / max(len, MW_RIBBON_HAIRPIN_LEN), bend));
    let cos_m = select(1.0, max(0.5 * len, MW_RIBBON_MITER_COS_MIN), bend);

    let p = select(a, b, at_b);
    let v = ribbon_point(p);
    var h = hair_raster(hair_vertex(v), v.radius);
    let half = 0.5 * h.width_px + 0.5 + MW_RIBBON_MARGIN_PX;
    let offset = n_m * (side * half / cos_m);
    // Move the clip position by `offset` pixels (x right, y down) at the same depth.
    let ndc_offset = vec2f(offset.x, -offset.y) * 2.0 / strand_raster.viewport;
    let clip = h.clip + vec4f(ndc_offset * h.clip.w, 0.0, 0.0);
    var out: HairRibbonVertexOut;
    out.clip = select(clip, vec4f(2.0, 2.0, 2.0, 1.0), dead);  // outside the clip volume
    out.world = h.world;
    out.tangent = h.tangent;
    out.color = h.color;
    out.axis = h.axis;
    out.screen_px = h.screen_px;
    out.dir_px = u_s;
    out.width_px = h.width_px;
    out.smooth_rad = h.smooth_rad;
    out.direct = h.direct;
    out.alpha = clamp(ribbon_alpha[p], 0.0, 1.0);
    out.d_px = dot(n_s, offset);
    return out;
}

@fragment
fn fs_hair_ribbon(f: HairRibbonVertexOut) -> MwOitOut {
    let h = HairVertexOut(f.clip, f.world, f.tangent, f.color, f.axis, f.screen_px, f.dir_px,
                          f.width_px, f.smooth_rad, f.direct);
    let alpha = f.alpha * mw_ribbon_coverage(f.width_px, f.dir_px, f.d_px);
    let w = oit_weight(f.world, f.clip.xy, f.clip.z);
    if (oit_hidden(alpha, w)) {
        discard;
    }
    return mw_oit_output_weighted(hair_fragment_radiance(h), alpha, w);
}

// eye_opacity: the fragment's τ into the eye planes (bind_oit.wgsl).
@fragment
fn fs_hair_ribbon_eye_opacity(f: HairRibbonVertexOut) -> EyePlanes {
    return oit_eye_planes(f.world, f.clip.xy,
                          f.alpha * mw_ribbon_coverage(f.width_px, f.dir_px, f.d_px));
}
