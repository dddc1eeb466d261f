// requires:
//
// mw_coverage.wgsl — coverage of 1-px hardware lines that stand for strands narrower than a
// pixel (or a shadow-map texel): the fraction of each fragment's pixel the strand covers, so
// that the fragments of a strand sum to its projected area.
//
// Definitions
//   w      the strand's projected width in pixels (texels): 2r/s for radius r and pixel size s.
//   d      the unit screen (texel-space) direction of the strand; one fragment per pixel along
//          the major axis, so fragments lie 1/f apart along the strand, f = max(|d.x|, |d.y|).
//   c      = min(1, w/f): a strand of screen length L (pixels) draws L·f fragments, and
//          Σ fragments × c = w·L, its projected area in pixels (while w ≤ f).

// Floor of f = max(|d.x|, |d.y|): a unit 2D vector has f ≥ 1/√2, so the floor acts only on a
// zero (or not unit) d — a strand seen end-on, whose lines are degenerate — where it keeps c
// finite: c = √2·w, capped at 1.
const MW_COVERAGE_DIR_MIN: f32 = 0.70710678;

// Fraction of a pixel (texel) that a line fragment of a strand covers: the strand's
// projected width w (pixels) over the fragment spacing along the minor axis, f =
// max(|d.x|, |d.y|) for the unit screen direction d of the strand (one fragment per
// major-axis pixel), capped at 1: Σ fragments × coverage = w·L for a strand of length L.
fn mw_line_coverage(width_px: f32, dir_px: vec2f) -> f32 {
    let f = max(max(abs(dir_px.x), abs(dir_px.y)), MW_COVERAGE_DIR_MIN);
    return clamp(width_px / f, 0.0, 1.0);
}
