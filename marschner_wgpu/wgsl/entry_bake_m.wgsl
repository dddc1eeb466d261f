// requires: mw_constants.wgsl, mw_math.wgsl, mw_angles.wgsl, mw_marschner.wgsl, mw_lut.wgsl, bind_bake.wgsl
//
// entry_bake_m.wgsl — compute entry point that bakes the longitudinal LUT lut_m.
//
// References: [M03] §4.1 (M_p), [D11] (the energy-conserving M_p), [GG2] (the M texture),
//             docs/lut-format.md, docs/model.md ("where the normalisation lives").
//
// Axes (texel centres, end points included): x = i ↔ θ_i = π(i/(W_m − 1) − ½),
// y = j ↔ θ_r = π(j/(H_m − 1) − ½) (mw_texel_center_theta).
// Texel: (M_R, M_TT, M_TRT, cos θ_d), M_p = mw_longitudinal(θ_i, θ_r): the longitudinal
// factor of S = Σ M_p N_p / max(cos²θ_d, ε) in the material's mode (the uniform's
// `longitudinal`): "paper", g(β_p; (θ_i + θ_r)/2 − α_p) per radian [M03]; "energy_conserving",
// [D11]'s M(θ_i − 2α_p, θ_r; (2β_p)²)·√max(cos²θ_d, ε) — the cos θ_d folded in, so that the
// shader's one division by cos²θ_d gives S = Σ M^D11 N / cos θ_d and the LUT holds all of
// S's (θ_i, θ_r) dependence. cos θ_d = mw_cos_theta_d_from_sines(sin θ_i, sin θ_r).
// Disabled lobes hold 0.
// Bindings and pipeline constants: bind_bake.wgsl. Entry point: mw_bake_m, one invocation
// per texel; dispatch ⌈W_m/MW_WG_X⌉ × ⌈H_m/MW_WG_Y⌉.

@compute @workgroup_size(MW_WG_X, MW_WG_Y)
fn mw_bake_m(@builtin(global_invocation_id) gid: vec3u) {
    if (gid.x >= MW_LUT_WIDTH || gid.y >= MW_LUT_HEIGHT) {
        return;
    }
    let theta_i = mw_texel_center_theta(gid.x, MW_LUT_WIDTH);
    let theta_r = mw_texel_center_theta(gid.y, MW_LUT_HEIGHT);
    let sin_i = sin(theta_i);
    let sin_r = sin(theta_r);
    let hp = mw_hair_params(mw_bake_params);
    let m = mw_longitudinal(theta_i, theta_r, hp);
    let on = vec3<bool>(MW_LOBE_R, MW_LOBE_TT, MW_LOBE_TRT);
    let cos_d = mw_cos_theta_d_from_sines(sin_i, sin_r);
    mw_bake_store(gid.x, gid.y, 0u, vec4f(select(vec3f(0.0), m, on), cos_d));
}
