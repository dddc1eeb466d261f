// requires: mw_shadow.wgsl
//
// mw_visibility.wgsl — each hair fragment's visibility from the eye, for the order-independent
// composite of coverage-weighted strands: a deep opacity map [YK08] built from the camera
// instead of a light. Library file (functions only).
//
// References: [YK08] Yuksel & Keyser, "Deep Opacity Maps", Eurographics 2008 (planes that
//             start at each texel's first depth); [MB13] McGuire & Bavoil, "Weighted Blended
//             Order-Independent Transparency", JCGT 2(2), 2013 (the composite this weights);
//             docs/coverage.md "Visibility from the eye".
// Reference twin: marschner_wgpu/model/visibility.py (mw_eye_<name> ↔ visibility.eye_<name>).
//
// Why: a pixel of sub-pixel strands is the front-to-back composite
//   C = Σ_i C_i α_i Π_{j in front of i} (1 − α_j),
// α_i the fragment's coverage of the pixel times its strand alpha. Weighted blended OIT
// replaces Π(1 − α_j) by a weight of window depth alone, so a pixel of dense hair averages
// every layer, the shadowed inner ones as much as the lit surface (on the default head, hair
// only, key light: the shadowed image 0.42× Mitsuba's where the front-most fragments alone
// give 1.08×). Here the weight is the visibility itself:
//   V_i = exp(−τ(ℓ_i − ρΔ)),  τ(ℓ) = Σ_{j: ℓ_j < ℓ} τ_j,  τ_j = −ln(1 − α_j),
// so exp(−τ) = Π(1 − α_j) exactly for the fragments in front; τ is stored in K planes per
// pixel, starting at the pixel's first hair depth ℓ₀ (a depth pre-pass), spaced Δ, and read
// piecewise-linearly (mw_shadow_plane_weights) half a plane toward the eye (ρ =
// MW_SHADOW_RECEIVER_OFFSET: a fragment counts half of the hair in its own plane, the expected
// share in front of it when the order inside a plane is unknown).
//
// Definitions
//   ℓ     normalised eye distance: (|p − eye| − near)/range ∈ [0, 1] (MwEyeVisibility; the
//         frame's bounds give near and range), the same in every pass from the same
//         interpolated world position.
//   Δ     plane spacing in ℓ (MwEyeVisibility.layer_depth = depth/K/range).
//   τ_k   Σ τ_j over the fragments of the pixel with ℓ_j − ℓ₀ < kΔ, k = 1..K; fragments past
//         the last plane add nothing (they see τ_K, at least the first K·Δ of hair).
//   The composite keeps [MB13]'s normalisation: out = Σ C α V / Σ α V · (1 − Π(1 − α)), so
//   the planes' discretisation changes how the pixel's colour is shared among its
//   fragments, never its coverage.
//   A fragment with V < MW_EYE_VISIBLE_MIN is discarded before it is shaded: everything behind
//   the point where the transmittance falls below V_min adds at most V_min of the pixel's
//   brightest radiance (Σ_{i ≥ m} α_i Π_{j<i}(1 − α_j) = Π_{j<m}(1 − α_j)).

// Largest α whose optical depth is stored: τ ≤ −ln(1 − 0.999) = 6.9 per fragment (a fully
// covering fragment hides what is behind it to 1e-3; f16 planes keep the sums finite).
const MW_EYE_ALPHA_MAX: f32 = 0.999;
// Visibility below which a fragment is discarded unshaded (see the header: the dropped rest of
// the pixel adds at most this fraction of its brightest radiance; 2^-10 < half an 8-bit step
// of a white pixel).
const MW_EYE_VISIBLE_MIN: f32 = 0.0009765625;

// The eye-distance frame of the visibility planes (uniform; host layout
// passes.oit.EYE_DTYPE, generated from this struct).
struct MwEyeVisibility {
    eye: vec3f,          // world-space eye position
    near: f32,           // smallest eye distance of the frame's bounds
    inv_range: f32,      // 1/(far − near)
    layer_depth: f32,    // Δ in ℓ
    layers: u32,         // K
    _pad0: f32,          // padding to a 16-byte row
}

// ℓ of world point p, clamped to [0, 1].
fn mw_eye_depth(v: MwEyeVisibility, p: vec3f) -> f32 {
    return clamp((length(p - v.eye) - v.near) * v.inv_range, 0.0, 1.0);
}

// τ = −ln(1 − min(α, MW_EYE_ALPHA_MAX)) of a fragment of alpha α (α < 0 counts as 0).
fn mw_eye_optical_depth(alpha: f32) -> f32 {
    return -log(1.0 - clamp(alpha, 0.0, MW_EYE_ALPHA_MAX));
}

// V = exp(−τ(ℓ − ρΔ)) of a fragment at ℓ = `depth` in pixel `texel`, the pixel's first hair
// depth `first` (ℓ₀) and its planes in `planes` (array layers 0 … K/4 − 1, four planes each).
fn mw_eye_visibility(planes: texture_2d_array<f32>, texel: vec2i, first: f32, depth: f32,
                     v: MwEyeVisibility) -> f32 {
    let t = (depth - first) / max(v.layer_depth, 1.0e-12) - MW_SHADOW_RECEIVER_OFFSET;
    return exp(-mw_shadow_opacity_texel(planes, texel, 0u, v.layers, t));
}
