// requires:
//
// mw_oit.wgsl — the fragment output of weighted blended order-independent transparency
// [MB13], shared by the transparent hair entry files (entry_hair_oit.wgsl: line strips,
// entry_hair_ribbon.wgsl: ribbons); entry_oit_composite.wgsl resolves the two targets.
//
// References: [MB13] McGuire & Bavoil, "Weighted Blended Order-Independent Transparency",
//             JCGT 2(2), 2013 (eqs. 6–10).
//
//   accum  (rgba16float, blend one + one)              Σ (C·α·w, α·w)
//   reveal (r16float, blend zero + (1 − src))          Π (1 − α)
//   w      the fragment's visibility from the eye when the plan builds it (mw_visibility.wgsl,
//          entry files' MW_EYE_VISIBILITY), else [MB13]'s depth weight:
//   w(d) = clamp(MW_OIT_WEIGHT_MAX·(1 − d)³, MW_OIT_WEIGHT_MIN, MW_OIT_WEIGHT_MAX) with d the
//   fragment's window depth ∈ [0, 1] (the camera's near/far are fitted to the scene bounds):
//   [MB13] eq. 10 with its range compressed from [1e-2, 3e3] to [1e-2, 8], so that
//   Σ C·α·w stays inside f16 (65504) for up to 32 fragments of radiance ≤ MW_OIT_RADIANCE_MAX.
// α is the fragment's coverage of its pixel times the strand's opacity (docs/coverage.md).

// Radiance clamp of a transparent fragment (keeps the weighted sums finite in f16).
const MW_OIT_RADIANCE_MAX: f32 = 256.0;
const MW_OIT_WEIGHT_MIN: f32 = 0.01;
const MW_OIT_WEIGHT_MAX: f32 = 8.0;

struct MwOitOut {
    @location(0) accum: vec4f,     // (C·α·w, α·w)
    @location(1) reveal: f32,      // α (the blend multiplies the target by 1 − α)
}

// [MB13] weight, compressed range (see the header).
fn mw_oit_weight(depth: f32) -> f32 {
    let a = clamp(1.0 - depth, 0.0, 1.0);
    return clamp(MW_OIT_WEIGHT_MAX * a * a * a, MW_OIT_WEIGHT_MIN, MW_OIT_WEIGHT_MAX);
}

// The two targets' values of a fragment of radiance `radiance`, alpha `alpha` ∈ [0, 1] and
// weight `weight` ≥ 0 (mw_oit_weight of its depth, or its visibility from the eye:
// mw_visibility.wgsl, weight ≤ 1).
fn mw_oit_output_weighted(radiance: vec3f, alpha: f32, weight: f32) -> MwOitOut {
    let c = min(radiance, vec3f(MW_OIT_RADIANCE_MAX));
    let a = clamp(alpha, 0.0, 1.0);
    let aw = a * max(weight, 0.0);
    return MwOitOut(vec4f(c * aw, aw), a);
}

// The two targets' values of a fragment of radiance `radiance`, alpha `alpha` ∈ [0, 1] and
// window depth `depth`, weighted by [MB13]'s depth weight.
fn mw_oit_output(radiance: vec3f, alpha: f32, depth: f32) -> MwOitOut {
    return mw_oit_output_weighted(radiance, alpha, mw_oit_weight(depth));
}
