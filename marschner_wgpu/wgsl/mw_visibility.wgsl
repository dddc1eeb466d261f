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
// Reference twin: marschner_wgpu/model/visibility.py (mw_eye_optical_depth, mw_eye_visibility,
// mw_eye_cut ↔ eye_optical_depth, eye_visibility, eye_cut); the depth mapping's A, B, near
// and range come from passes.oit.eye_record.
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
// MW_EYE_RECEIVER_OFFSET: a fragment counts half of the hair in its own plane, the expected
// share in front of it when the order inside a plane is unknown).
//
// Definitions
//   w     a point's view depth, dot(p − eye, forward) (linear in world space); d = A/w + B its
//         window depth (the camera's projection: A = near·far/(near − far), B = far/(far −
//         near), near/far the frame's planes).
//   ℓ     normalised view depth: (w − near)/(far − near) (MwEyeVisibility), computed from each
//         fragment's interpolated world position; the first hair depth of a pixel is stored
//         as the window depth d₀ that the depth test keeps (eye_depth: a depth-only pass of
//         the strands' own clip positions), and ℓ₀ = ℓ(A/(d₀ − B)).
//   Δ     plane spacing in ℓ (MwEyeVisibility.layer_depth = depth/K/(far − near)).
//   τ_k   Σ τ_j over the fragments of the pixel with ℓ_j − ℓ₀ < kΔ, k = 1..K; fragments past
//         the last plane add nothing (they see τ_K, at least the first K·Δ of hair).
//   The composite keeps [MB13]'s normalisation: out = Σ C α V / Σ α V · (1 − Π(1 − α)), so
//   the planes' discretisation changes how the pixel's colour is shared among its
//   fragments, never its coverage.
//   A fragment with V < MW_EYE_VISIBLE_MIN is not shaded: everything behind the point where
//   the transmittance falls below V_min adds at most V_min of the pixel's brightest radiance
//   (Σ_{i ≥ m} α_i Π_{j<i}(1 − α_j) = Π_{j<m}(1 − α_j)). The cut pass (entry_eye_cut.wgsl)
//   writes the window depth of ℓ₀ + (k + ρ)Δ, k the first plane with τ_k ≥ τ_cut =
//   −ln V_min, into the hair pass's depth target, so the depth test rejects every fragment
//   past it (whose V ≤ exp(−τ_k) ≤ V_min) before it is shaded; between it and the
//   fragments in front, the hair pass discards those with V < V_min itself.

// Largest α whose optical depth is stored: τ ≤ −ln(1 − 0.999) = 6.9 per fragment (a fully
// covering fragment hides what is behind it to 1e-3; f16 planes keep the sums finite).
const MW_EYE_ALPHA_MAX: f32 = 0.999;
// Visibility below which a fragment is discarded unshaded (see the header: the dropped rest of
// the pixel adds at most this fraction of its brightest radiance; 2^-10 < half an 8-bit step
// of a white pixel).
const MW_EYE_VISIBLE_MIN: f32 = 0.0009765625;

// −ln MW_EYE_VISIBLE_MIN: the optical depth in front of the cut (entry_eye_cut.wgsl).
const MW_EYE_CUT_DEPTH: f32 = 6.931471805599453;
// Receiver offset ρ toward the eye, in plane spacings Δ: a fragment counts half of the hair
// in its own plane (model.visibility.RECEIVER_OFFSET). The eye planes are evenly spaced; the
// shadow maps' ρ (MW_SHADOW_RECEIVER_OFFSET) is their own.
const MW_EYE_RECEIVER_OFFSET: f32 = 0.5;

// The view-depth frame of the visibility planes (uniform; host layout passes.oit.EYE_DTYPE,
// generated from this struct).
struct MwEyeVisibility {
    eye: vec3f,          // world-space eye position
    near: f32,           // the frame's near plane (view depth)
    forward: vec3f,      // unit view direction
    inv_range: f32,      // 1/(far − near)
    layer_depth: f32,    // Δ in ℓ
    layers: u32,         // K
    depth_a: f32,        // A = near·far/(near − far): window depth d = A/w + B
    depth_b: f32,        // B = far/(far − near)
}

// ℓ of world point p (not clamped: the frame's bounds hold every hair point in [0, 1]).
fn mw_eye_depth(v: MwEyeVisibility, p: vec3f) -> f32 {
    return (dot(p - v.eye, v.forward) - v.near) * v.inv_range;
}

// ℓ of window depth d (d < B: every point in front of the far plane at infinity).
fn mw_eye_depth_of_window(v: MwEyeVisibility, d: f32) -> f32 {
    let w = v.depth_a / min(d - v.depth_b, -1.0e-12);
    return (w - v.near) * v.inv_range;
}

// The window depth of ℓ.
fn mw_eye_window_of_depth(v: MwEyeVisibility, l: f32) -> f32 {
    let w = max(v.near + l / v.inv_range, 1.0e-12);
    return v.depth_a / w + v.depth_b;
}

// τ = −ln(1 − min(α, MW_EYE_ALPHA_MAX)) of a fragment of alpha α (α < 0 counts as 0).
// The plane coordinate of ℓ − ℓ₀ = dl: dl/Δ (even planes; mw_shadow_plane_mask and
// mw_shadow_slice compare it with k).
fn mw_eye_plane_coord(dl: f32, v: MwEyeVisibility) -> f32 {
    return dl / max(v.layer_depth, 1.0e-12);
}

fn mw_eye_optical_depth(alpha: f32) -> f32 {
    return -log(1.0 - clamp(alpha, 0.0, MW_EYE_ALPHA_MAX));
}

// V = exp(−τ(ℓ − ρΔ)) of a fragment at ℓ = `depth` in pixel `texel`, the pixel's first hair
// depth ℓ₀ = `first` and its planes in `planes` (array layers 0 … K/4 − 1, four planes each).
fn mw_eye_visibility(planes: texture_2d_array<f32>, texel: vec2i, first: f32, depth: f32,
                     v: MwEyeVisibility) -> f32 {
    let t = mw_eye_plane_coord(depth - first, v) - MW_EYE_RECEIVER_OFFSET;
    return exp(-mw_shadow_opacity_texel(planes, texel, 0u, v.layers, t));
}

// The cut of pixel `texel`: ℓ₀ + (k + ρ)Δ for the first plane k with τ_k ≥ MW_EYE_CUT_DEPTH,
// or a negative value when no plane reaches it (nothing is cut).
fn mw_eye_cut(planes: texture_2d_array<f32>, texel: vec2i, first: f32,
              v: MwEyeVisibility) -> f32 {
    var k_cut = 0u;
    for (var j = 0u; j < (v.layers + 3u) / 4u; j++) {
        let o = textureLoad(planes, texel, i32(j), 0);
        for (var c = 0u; c < 4u; c++) {
            let k = 4u * j + c + 1u;
            let hit = k <= v.layers && k_cut == 0u && o[c] >= MW_EYE_CUT_DEPTH;
            k_cut = select(k_cut, k, hit);
        }
    }
    let cut = first + (f32(k_cut) + MW_EYE_RECEIVER_OFFSET) * v.layer_depth;
    return select(-1.0, cut, k_cut > 0u);
}
