// requires:
//
// mw_coverage.wgsl — sub-pixel coverage of a strand of finite width drawn as a line or as a
// camera-facing ribbon: the fraction of a pixel (or shadow-map texel) that the strand covers,
// so that the coverages of a strand's fragments sum to its projected area w·L (pixels²)
// whatever its width, orientation and sub-pixel position. Float64 twins:
// marschner_wgpu.model.coverage (same names without the mw_ prefix, same guards).
//
// References: none published for WGSL; the ribbon's analytic edge is the box-filter overlap
// used by strand renderers that expand camera-facing quads (TressFX, Frostbite) — see
// docs/coverage.md for the derivation and the measured rasteriser behaviour.
//
// Definitions (all in pixels, framebuffer coordinates: x right, y down, pixel centres at
// k + 1/2):
//   w       the strand's projected width, 2r·focal_px / depth
//   d       a fragment's signed distance from the strand's centreline (along the unit normal)
//   dir     the strand's screen direction (any length), n = its unit normal
//   f       = max(|dir.x|, |dir.y|)/|dir| = max(|n.x|, |n.y|) ∈ [1/√2, 1]: the spacing, along
//           the normal, of the pixel centres of one major-axis column; a straight strand
//           crosses f columns per pixel of length.

// Floor on f: a strand whose screen direction is zero (it points at the camera) counts as a
// diagonal one (f = 1/√2, the smallest f of a unit vector), so its coverage stays finite.
const MW_COVERAGE_DIR_MIN: f32 = 0.70710678;

// Fraction of a pixel (texel) that a line fragment of a strand covers: the strand's
// projected width w (pixels) over the fragment spacing along the minor axis, f =
// max(|d.x|, |d.y|) for the unit screen direction d of the strand (one fragment per
// major-axis pixel), capped at 1: Σ fragments × coverage = w·L for a strand of length L.
fn mw_line_coverage(width_px: f32, dir_px: vec2f) -> f32 {
    let f = max(max(abs(dir_px.x), abs(dir_px.y)), MW_COVERAGE_DIR_MIN);
    return clamp(width_px / f, 0.0, 1.0);
}

// The unit vector of dir (0 for a zero dir).
fn mw_coverage_unit(dir_px: vec2f) -> vec2f {
    let len2 = dot(dir_px, dir_px);
    return select(vec2f(0.0), dir_px * inverseSqrt(max(len2, 1.0e-30)), len2 > 0.0);
}

// f = max(|u.x|, |u.y|) of the unit vector u of dir, floored at MW_COVERAGE_DIR_MIN.
fn mw_coverage_spacing(dir_px: vec2f) -> f32 {
    let u = mw_coverage_unit(dir_px);
    return max(max(abs(u.x), abs(u.y)), MW_COVERAGE_DIR_MIN);
}

// Signed distance (pixels) of the pixel centre `frag_px` from the line through `line_px`
// with direction `dir_px`: cross(u, frag − line) for the unit u of dir (0 for a zero dir).
// With `line_px` a screen position interpolated along the strand, this is the exact normal
// distance whether the rasteriser interpolates by the projection of the pixel centre onto the
// line (then frag − line ⊥ u) or along the major axis (then frag − line is a minor-axis step
// and the cross product scales it by f).
fn mw_line_distance(frag_px: vec2f, line_px: vec2f, dir_px: vec2f) -> f32 {
    let u = mw_coverage_unit(dir_px);
    let e = frag_px - line_px;
    return u.x * e.y - u.y * e.x;
}

// Coverage of a line fragment at signed distance d from the centreline: mw_line_coverage for
// the one fragment of each major-axis column (row, for a y-major strand) whose pixel centre
// is nearest the line, 0 for the others. Nearest: the centre's minor-axis offset from the
// line, d/u_x (x-major) or −d/u_y (y-major), lies in [−1/2, 1/2): half-open toward the top
// (smaller y) and left (smaller x), the tie rule of the rasterisers' top-left convention, so
// a strand running exactly along pixel edges keeps the fragment the rasteriser lit. The
// rasteriser's own line rule then does not matter: a rectangular line (Vulkan strictLines;
// lavapipe) lights every centre with |d| < 1/2, one or two per column, a Bresenham
// (parallelogram) line exactly the nearest one; both light the nearest one, which alone keeps
// its coverage.
fn mw_line_fragment_coverage(width_px: f32, dir_px: vec2f, d_px: f32) -> f32 {
    let u = mw_coverage_unit(dir_px);
    let x_major = abs(u.x) >= abs(u.y);
    let major = select(-u.y, u.x, x_major);
    let minor = d_px / select(major, 1.0, major == 0.0);  // zero dir: d itself
    let nearest = (minor >= -0.5) && (minor < 0.5);
    return select(0.0, mw_line_coverage(width_px, u), nearest);
}

// Analytic coverage of a ribbon fragment: the overlap of the strand's band [d − w/2, d + w/2]
// with the pixel footprint [−f/2, f/2] along the normal, over f. The footprints of one
// column's pixel centres (spaced f along the normal) tile the normal axis, so a column sums
// to w/f, and with f columns per pixel of length a straight strand sums to w·L exactly, at
// any offset and angle, for any width (a pixel wholly inside the band gets 1).
fn mw_ribbon_coverage(width_px: f32, dir_px: vec2f, d_px: f32) -> f32 {
    let f = mw_coverage_spacing(dir_px);
    let h = 0.5 * max(width_px, 0.0);
    let overlap = min(d_px + h, 0.5 * f) - max(d_px - h, -0.5 * f);
    return clamp(overlap / f, 0.0, 1.0);
}

// What the hair passes need to turn clip coordinates into pixels and radii into widths
// (uniform @group(3) @binding(0) of entry_hair_oit.wgsl and entry_hair_ribbon.wgsl).
struct MwStrandRaster {
    viewport: vec2f,   // target size (width, height), pixels
    focal_px: f32,     // pixels per scene unit at view depth 1: (height/2)/tan(fov/2)
    _pad0: f32,        // padding to a 16-byte row
}

// Floor on clip w in the divisions below (a point on the camera plane).
const MW_COVERAGE_CLIP_W_MIN: f32 = 1.0e-6;

// Framebuffer position (pixels, y down) of clip coordinates `clip`.
fn mw_clip_to_px(clip: vec4f, viewport: vec2f) -> vec2f {
    let ndc = clip.xy / max(clip.w, MW_COVERAGE_CLIP_W_MIN);
    return vec2f(0.5 + 0.5 * ndc.x, 0.5 - 0.5 * ndc.y) * viewport;
}

// Screen direction (pixels per scene unit, y down) of the world direction whose clip-space
// image is `clip_dir` at the point with clip coordinates `clip`: the derivative of
// mw_clip_to_px, (clip_dir.xy·w − clip.xy·clip_dir.w)/w² scaled to pixels.
fn mw_clip_dir_to_px(clip: vec4f, clip_dir: vec4f, viewport: vec2f) -> vec2f {
    let w = max(clip.w, MW_COVERAGE_CLIP_W_MIN);
    let d = (clip_dir.xy * w - clip.xy * clip_dir.w) / (w * w);
    return vec2f(0.5 * d.x, -0.5 * d.y) * viewport;
}

// Sub-pixel grid (steps per pixel) that line vertices are snapped to: 8 bits, the sub-pixel
// precision of lavapipe and of D3D-class GPUs (Vulkan subPixelPrecisionBits), so that the
// rasteriser sees a vertex exactly where the shader does and a strand running exactly along
// pixel edges is split by its tie rule and by mw_line_fragment_coverage's alike. (A coarser
// grid would bend short segments: 1/32 px on a 0.25-px segment is 7°.)
const MW_COVERAGE_SUBPIXEL: f32 = 256.0;

// `px` rounded to the MW_COVERAGE_SUBPIXEL grid (exact in f32 below 2^19 pixels).
fn mw_snap_px(px: vec2f) -> vec2f {
    return round(px * MW_COVERAGE_SUBPIXEL) / MW_COVERAGE_SUBPIXEL;
}

// Clip coordinates with clip's z and w whose framebuffer position is `px` (inverse of
// mw_clip_to_px).
fn mw_px_to_clip(px: vec2f, clip: vec4f, viewport: vec2f) -> vec4f {
    let t = px / viewport;
    let ndc = vec2f(2.0 * t.x - 1.0, 1.0 - 2.0 * t.y);
    return vec4f(ndc * clip.w, clip.z, clip.w);
}

// Projected width (pixels) of a strand of radius r at clip w (the view depth): 2r·focal/w.
fn mw_strand_width_px(radius: f32, clip_w: f32, focal_px: f32) -> f32 {
    return 2.0 * max(radius, 0.0) * focal_px / max(clip_w, MW_COVERAGE_CLIP_W_MIN);
}
