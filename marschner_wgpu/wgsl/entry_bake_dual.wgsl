// requires: mw_constants.wgsl, mw_math.wgsl, mw_marschner.wgsl, mw_lut.wgsl, mw_dual.wgsl, bind_bake.wgsl
//
// entry_bake_dual.wgsl — compute entry point that bakes the dual-scattering table lut_dual.
//
// References: [Z08] (the quantities), docs/model.md "Multiple scattering", docs/lut-format.md
//             (the layout: mw_dual.wgsl's header).
// Reference twin: marschner_wgpu.model.dual.dual_table (the same quadrature, float64).
//
// One invocation per θ texel i (θ = mw_texel_center_theta(i, W)): S_p(θ, θ_r, φ) =
// M_p(θ, θ_r) N_p(φ, cos θ_d) / max(cos²θ_d, ε) evaluated analytically (mw_longitudinal,
// mw_azimuthal — the functions the M and N bakes use; all three lobes, whatever lobes the
// single scattering draws) at MW_DUAL_THETA_R midpoints in θ_r ∈ [−π/2, π/2] and MW_DUAL_PHI
// midpoints in φ ∈ [0, π], weights cos²θ_r Δθ_r 2Δφ; the first half of the φ midpoints is the
// back hemisphere, the second the front. S = min(Σ_p S_p, MW_S_MAX) gives ā_b, ā_f; the lobe
// sums give the weights of ᾱ, β̄. N_p^G at θ_d = θ: the mean over the front φ midpoints.
// Writes the 9 rows (mw_dual.wgsl) of column i.
// Bindings and shared constants: bind_bake.wgsl (MW_LUT_WIDTH = W, MW_LUT_HEIGHT =
// MW_DUAL_ROWS; MW_WG_Y = 1). Dispatch ⌈W/MW_WG_X⌉ × 1.
//
// Pipeline constants (override) of this file:
//   MW_TRT_CAUSTIC, MW_ABSORPTION_PAPER  as entry_bake_n.wgsl
//   MW_DUAL_THETA_R, MW_DUAL_PHI         the quadrature (dual.DUAL_THETA_R, dual.DUAL_PHI;
//                                        MW_DUAL_PHI even)
//   MW_DUAL_D_B                          d_b in σ̄_b (dual.DENSITY_BACK)

override MW_TRT_CAUSTIC: bool = true;
override MW_ABSORPTION_PAPER: bool = false;
override MW_DUAL_THETA_R: u32 = 96u;
override MW_DUAL_PHI: u32 = 48u;
override MW_DUAL_D_B: f32 = 0.7;

@compute @workgroup_size(MW_WG_X, MW_WG_Y)
fn mw_bake_dual(@builtin(global_invocation_id) gid: vec3u) {
    if (gid.x >= MW_LUT_WIDTH || gid.y > 0u) {
        return;
    }
    let hp = mw_hair_params(mw_bake_params);
    let absorption = select(MW_ABSORB_CHORD, MW_ABSORB_PAPER, MW_ABSORPTION_PAPER);
    let theta = mw_texel_center_theta(gid.x, MW_LUT_WIDTH);
    let half = MW_DUAL_PHI / 2u;
    let d_theta = MW_PI / f32(MW_DUAL_THETA_R);
    let d_phi = MW_PI / f32(MW_DUAL_PHI);
    var a_f = vec3f(0.0);
    var a_b = vec3f(0.0);
    var af_p = mat3x3f();  // column p: the forward energy of lobe p, per channel
    var ab_p = mat3x3f();
    for (var j = 0u; j < MW_DUAL_THETA_R; j++) {
        let theta_r = (f32(j) + 0.5) * d_theta - 0.5 * MW_PI;
        let m = mw_longitudinal(theta, theta_r, hp);
        let cos_d = cos(0.5 * (theta_r - theta));
        let inv_c2 = 1.0 / max(cos_d * cos_d, MW_COS2_THETA_D_MIN);
        let cr = cos(theta_r);
        let w = cr * cr * d_theta * 2.0 * d_phi;
        for (var k = 0u; k < MW_DUAL_PHI; k++) {
            let phi = (f32(k) + 0.5) * d_phi;
            let n = mw_azimuthal(phi, cos_d, hp, absorption, MW_TRT_CAUSTIC);
            let s_r = m.x * vec3f(n.n_r) * inv_c2;
            let s_tt = m.y * n.n_tt * inv_c2;
            let s_trt = m.z * n.n_trt * inv_c2;
            let s = min(s_r + s_tt + s_trt, vec3f(MW_S_MAX)) * w;
            let lobes = mat3x3f(s_r * w, s_tt * w, s_trt * w);
            if (k < half) {
                a_b += s;
                ab_p += lobes;
            } else {
                a_f += s;
                af_p += lobes;
            }
        }
    }
    let wf = max(af_p[0] + af_p[1] + af_p[2], vec3f(MW_DUAL_ATTENUATION_MIN));
    let wb = max(ab_p[0] + ab_p[1] + ab_p[2], vec3f(MW_DUAL_ATTENUATION_MIN));
    let alpha_f = (hp.alpha.x * af_p[0] + hp.alpha.y * af_p[1] + hp.alpha.z * af_p[2]) / wf;
    let alpha_b = (hp.alpha.x * ab_p[0] + hp.alpha.y * ab_p[1] + hp.alpha.z * ab_p[2]) / wb;
    let beta_f = (hp.beta.x * af_p[0] + hp.beta.y * af_p[1] + hp.beta.z * af_p[2]) / wf;
    let beta_b = (hp.beta.x * ab_p[0] + hp.beta.y * ab_p[1] + hp.beta.z * ab_p[2]) / wb;
    let back = mw_dual_backscatter(a_f, a_b, alpha_f, alpha_b, beta_f, beta_b, MW_DUAL_D_B);
    var ng_r = 0.0;
    var ng_tt = vec3f(0.0);
    var ng_trt = vec3f(0.0);
    let cos_t = cos(theta);
    for (var k = half; k < MW_DUAL_PHI; k++) {
        let n = mw_azimuthal((f32(k) + 0.5) * d_phi, cos_t, hp, absorption, MW_TRT_CAUSTIC);
        ng_r += n.n_r;
        ng_tt += n.n_tt;
        ng_trt += n.n_trt;
    }
    let inv = 1.0 / f32(MW_DUAL_PHI - half);
    mw_bake_store(gid.x, 0u, 0u, vec4f(a_f, 0.0));
    mw_bake_store(gid.x, 1u, 0u, vec4f(a_b, 0.0));
    mw_bake_store(gid.x, 2u, 0u, vec4f(back.a, 0.0));
    mw_bake_store(gid.x, 3u, 0u, vec4f(back.delta, 0.0));
    mw_bake_store(gid.x, 4u, 0u, vec4f(back.sigma, 0.0));
    mw_bake_store(gid.x, 5u, 0u, vec4f(beta_f, 0.0));
    mw_bake_store(gid.x, 6u, 0u, vec4f(vec3f(ng_r * inv), 0.0));
    mw_bake_store(gid.x, 7u, 0u, vec4f(ng_tt * inv, 0.0));
    mw_bake_store(gid.x, 8u, 0u, vec4f(ng_trt * inv, 0.0));
}
