// requires: mw_constants.wgsl, mw_math.wgsl, mw_marschner.wgsl, mw_lut.wgsl
//
// mw_dual.wgsl — dual scattering [Z08]: multiple scattering in hair from per-inclination
// tables of the single-fibre model. Library file (functions only).
//
// References: [Z08] Zinke, Yuksel, Weber, Keyser, "Dual Scattering Approximation for Fast
//             Multiple Scattering in Hair", SIGGRAPH 2008; [S10] Sadeghi et al. (Disney, 2010);
//             [SPEC] shared/MODEL-SPEC.md §13; docs/model.md "Multiple scattering" (the
//             derivation of every factor in the project's convention L_o = S·E·cos θ_i).
// Reference twin: marschner_wgpu/model/dual.py (mw_dual_<name> ↔ dual.dual_<name>).
//
// Symbols (per colour channel, vec3f; θ in radians, shifts and widths in θ_h units)
//   ā_f, ā_b    S integrated over the front / back hemisphere, measure cos²θ_r dθ_r dφ
//   ᾱ_f, β̄_f    lobe-weighted shift and width of the forward lobes (weights: a_f of each lobe)
//   ᾱ_b, β̄_b    the same for the backward lobes
//   Ā_b, Δ̄_b, σ̄_b  local backscatter energy, shift, width ([Z08] eqs. 14–17)
//   N_p^G(θ_d)  N_p averaged over φ ∈ [π/2, π]
//   n           expected strand crossings toward the light (shadow maps; 0 unshadowed)
//
// lut_dual (texture_2d<f32>, rgba): column i ↔ θ = π(i/(W − 1) − ½) (mw_texel_center_theta),
// row r (of MW_DUAL_ROWS) one quantity, rgb = channels, a = 0:
//   0 ā_f  1 ā_b  2 Ā_b  3 Δ̄_b  4 σ̄_b  5 β̄_f  (read at θ = θ_i)
//   6 N_R^G  7 N_TT^G  8 N_TRT^G                 (read at θ = θ_d)

// Rows of lut_dual.
const MW_DUAL_ROWS: u32 = 9u;
// Guards (dual.GUARDS; the reason for each value is written there).
const MW_DUAL_ONE_MINUS_AF2_MIN: f32 = 0.05;
const MW_DUAL_ATTENUATION_MIN: f32 = 1.0e-8;
const MW_DUAL_STRANDS_MIN: f32 = 1.0e-4;
// Density factors d_f, d_b [Z08] (dual.DENSITY_FORWARD, dual.DENSITY_BACK).
const MW_DUAL_DENSITY_FORWARD: f32 = 0.3;
const MW_DUAL_DENSITY_BACK: f32 = 0.7;
// The n axis of lut_dual_response (dual.RESPONSE_N_HALF): slice fraction u = n/(n + N_HALF),
// slice k at u = k/(K − 1) (mw_texel_center_fraction); the last slice is n = ∞.
const MW_DUAL_RESPONSE_N_HALF: f32 = 4.0;

// The local backscatter [Z08] eqs. 14–17.
struct MwDualBack {
    a: vec3f,       // Ā_b
    delta: vec3f,   // Δ̄_b
    sigma: vec3f,   // σ̄_b
}

// The light reaching a point behind n expected strand crossings.
struct MwDualSpread {
    direct: vec3f,     // e^(−n)
    scattered: vec3f,  // d_f (e^(−n(1 − ā_f)) − e^(−n))
    sigma_f2: vec3f,   // σ̄_f² = k β̄_f², k = x/(1 − e^(−x)), x = n ā_f
}

// The rows of lut_dual at one shading point.
struct MwDualTexel {
    a_f: vec3f,
    a_b_sum: vec3f,  // Ā_b
    delta_b: vec3f,
    sigma_b: vec3f,
    beta_f: vec3f,
    ng_r: vec3f,
    ng_tt: vec3f,
    ng_trt: vec3f,
}

// One lobe of the project's longitudinal function per channel: shift `alpha`, width `beta`
// per channel, in the mode `paper` or not (mw_longitudinal evaluates its three "lobes",
// here the three channels). With (α_p, β_p) it is M_p.
fn mw_dual_longitudinal(theta_i: f32, theta_r: f32, alpha: vec3f, beta: vec3f,
                        paper: bool) -> vec3f {
    var hp: MwHairParams;
    hp.alpha = alpha;
    hp.beta = beta;
    hp.longitudinal = select(MW_LONGITUDINAL_ENERGY_CONSERVING, MW_LONGITUDINAL_PAPER, paper);
    return mw_longitudinal(theta_i, theta_r, hp);
}

// Ā_b = ā_b ā_f²/(1 − ā_f²) + ā_b³ ā_f²/(1 − ā_f²)³;
// Δ̄_b = ᾱ_b (1 − 2ā_b²/(1 − ā_f²)²) + ᾱ_f (2(1 − ā_f²)² + 4ā_f²ā_b²)/(1 − ā_f²)³;
// σ̄_b = (1 + d_b ā_f²)(ā_b √(2β̄_f² + β̄_b²) + ā_b³ √(2β̄_f² + 3β̄_b²)) / (ā_b + ā_b³);
// 1 − ā_f² ≥ MW_DUAL_ONE_MINUS_AF2_MIN, ā_b + ā_b³ ≥ MW_DUAL_ATTENUATION_MIN.
fn mw_dual_backscatter(a_f: vec3f, a_b: vec3f, alpha_f: vec3f, alpha_b: vec3f, beta_f: vec3f,
                       beta_b: vec3f, d_b: f32) -> MwDualBack {
    let af2 = a_f * a_f;
    let ab2 = a_b * a_b;
    let ab3 = ab2 * a_b;
    let one = max(vec3f(1.0) - af2, vec3f(MW_DUAL_ONE_MINUS_AF2_MIN));
    let one2 = one * one;
    let one3 = one2 * one;
    let big_a = a_b * af2 / one + ab3 * af2 / one3;
    let delta = alpha_b * (vec3f(1.0) - 2.0 * ab2 / one2) +
        alpha_f * (2.0 * one2 + 4.0 * af2 * ab2) / one3;
    let bf2 = beta_f * beta_f;
    let bb2 = beta_b * beta_b;
    let sigma = (vec3f(1.0) + d_b * af2) *
        (a_b * sqrt(2.0 * bf2 + bb2) + ab3 * sqrt(2.0 * bf2 + 3.0 * bb2)) /
        max(a_b + ab3, vec3f(MW_DUAL_ATTENUATION_MIN));
    return MwDualBack(big_a, delta, sigma);
}

// direct = e^(−n); scattered = d_f·max(e^(−n(1 − ā_f)) − e^(−n), 0);
// σ̄_f² = x/(1 − e^(−x))·β̄_f², x = max(n ā_f, MW_DUAL_STRANDS_MIN).
fn mw_dual_forward_spread(n_strands: f32, a_f: vec3f, beta_f: vec3f, d_f: f32) -> MwDualSpread {
    let n = max(n_strands, 0.0);
    let direct = vec3f(exp(-n));
    let total = exp(-n * (vec3f(1.0) - a_f));
    let scattered = d_f * max(total - direct, vec3f(0.0));
    let x = max(n * a_f, vec3f(MW_DUAL_STRANDS_MIN));
    let k = x / (vec3f(1.0) - exp(-x));
    return MwDualSpread(direct, scattered, k * beta_f * beta_f);
}

// Row `row` of lut_dual at θ (linear in θ between column centres, row centre exactly).
fn mw_dual_row(t: texture_2d<f32>, s: sampler, theta: f32, row: u32) -> vec3f {
    let w = textureDimensions(t).x;
    let uv = vec2f(mw_theta_to_u(theta, w), (f32(row) + 0.5) / f32(MW_DUAL_ROWS));
    return textureSampleLevel(t, s, uv, 0.0).rgb;
}

// The rows at the shading point: rows 0, 2–5 at θ_i, rows 6–8 at θ_d = (θ_r − θ_i)/2.
fn mw_dual_sample(t: texture_2d<f32>, s: sampler, theta_i: f32, theta_d: f32) -> MwDualTexel {
    return MwDualTexel(mw_dual_row(t, s, theta_i, 0u), mw_dual_row(t, s, theta_i, 2u),
                       mw_dual_row(t, s, theta_i, 3u), mw_dual_row(t, s, theta_i, 4u),
                       mw_dual_row(t, s, theta_i, 5u), mw_dual_row(t, s, theta_d, 6u),
                       mw_dual_row(t, s, theta_d, 7u), mw_dual_row(t, s, theta_d, 8u));
}

// The fibre response with multiple scattering (radiance = F·E·cos θ_i, as for S):
//   f_back(σ²) = Ā_b M(θ_i, θ_r; Δ̄_b, √(σ̄_b² + σ²)) / (2π c²),  c² = max(cos²θ_d, ε);
//   S^G = min(Σ_p M(θ_i, θ_r; α_p, √(β_p² + σ̄_f²)) N_p^G / c², MW_S_MAX);
//   F = direct (S + d_b f_back(0)) + scattered (S^G + d_b f_back(σ̄_f²)).
// `alpha`, `beta`: (α_R, α_TT, α_TRT), (β_R, β_TT, β_TRT); `single`: S.
fn mw_dual_response(sin_theta_i: f32, sin_theta_r: f32, cos_theta_d: f32, n_strands: f32,
                    single: vec3f, d: MwDualTexel, alpha: vec3f, beta: vec3f,
                    paper: bool) -> vec3f {
    let ti = mw_safe_asin(sin_theta_i);
    let tr = mw_safe_asin(sin_theta_r);
    let c2 = max(cos_theta_d * cos_theta_d, MW_COS2_THETA_D_MIN);
    let sp = mw_dual_forward_spread(n_strands, d.a_f, d.beta_f, MW_DUAL_DENSITY_FORWARD);
    let sb2 = d.sigma_b * d.sigma_b;
    let back0 = d.a_b_sum * mw_dual_longitudinal(ti, tr, d.delta_b, sqrt(sb2), paper) /
        (MW_TAU * c2);
    let back_s = d.a_b_sum * mw_dual_longitudinal(ti, tr, d.delta_b, sqrt(sb2 + sp.sigma_f2),
                                                  paper) / (MW_TAU * c2);
    let g = mw_dual_longitudinal(ti, tr, vec3f(alpha.x), sqrt(beta.x * beta.x + sp.sigma_f2),
                                 paper) * d.ng_r +
        mw_dual_longitudinal(ti, tr, vec3f(alpha.y), sqrt(beta.y * beta.y + sp.sigma_f2),
                             paper) * d.ng_tt +
        mw_dual_longitudinal(ti, tr, vec3f(alpha.z), sqrt(beta.z * beta.z + sp.sigma_f2),
                             paper) * d.ng_trt;
    let sg = min(g / c2, vec3f(MW_S_MAX));
    return sp.direct * (single + MW_DUAL_DENSITY_BACK * back0) +
        sp.scattered * (sg + MW_DUAL_DENSITY_BACK * back_s);
}

// The slice fraction of n on lut_dual_response's n axis: u = n/(n + N_HALF) ∈ [0, 1).
fn mw_dual_response_fraction(n_strands: f32) -> f32 {
    let n = max(n_strands, 0.0);
    return n / (n + MW_DUAL_RESPONSE_N_HALF);
}

// mw_dual_response(…, S = 0) read from its baked table lut_dual_response
// (entry_bake_dual_response.wgsl; reference twin dual.dual_response_table): texture_3d, x θ_i,
// y θ_r (both the lut_dual θ axis, mw_theta_to_u), z the n fraction (mw_dual_response_fraction);
// one trilinear sample instead of 8 lut_dual reads and 5 widened lobes × 3 channels.
fn mw_dual_response_table(t: texture_3d<f32>, s: sampler, theta_i: f32, theta_r: f32,
                          n_strands: f32) -> vec3f {
    let size = textureDimensions(t);
    let uvw = vec3f(mw_theta_to_u(theta_i, size.x), mw_theta_to_u(theta_r, size.y),
                    mw_fraction_to_u(mw_dual_response_fraction(n_strands), size.z));
    return textureSampleLevel(t, s, uvw, 0.0).rgb;
}

// Radiance toward the eye from a uniform sky of radiance `sky` (the scene's ambient_color)
// (reference twin: dual.dual_environment), the table rows read at θ = θ_r:
//   L_env = L_sky·(ā_f + ā_b + d_b Ā_b)(θ_r)·e^(−n(1 − ā_f(θ_r))):
// the fibre's albedo toward θ_r by reciprocity (∫ S cos θ_i dω_i = ā_f + ā_b), its local
// backscatter, and the forward transmittance of the n strands in front along the first
// light (0 without shadow maps), a proxy for the point's depth in the hair.
fn mw_dual_environment(t: texture_2d<f32>, s: sampler, sky: vec3f, theta_r: f32,
                       n_strands: f32) -> vec3f {
    let a_f = mw_dual_row(t, s, theta_r, 0u);
    let a_b = mw_dual_row(t, s, theta_r, 1u);
    let a_b_sum = mw_dual_row(t, s, theta_r, 2u);
    let albedo = a_f + a_b + MW_DUAL_DENSITY_BACK * a_b_sum;
    return sky * albedo * exp(-max(n_strands, 0.0) * (vec3f(1.0) - a_f));
}
