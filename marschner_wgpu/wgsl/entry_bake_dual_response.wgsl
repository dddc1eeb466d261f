// requires: mw_constants.wgsl, mw_math.wgsl, mw_marschner.wgsl, mw_lut.wgsl, mw_dual.wgsl, bind_bake.wgsl
//
// entry_bake_dual_response.wgsl — compute entry point that bakes lut_dual_response, the
// multiple-scattering response mw_dual_response(…, S = 0) over (θ_i, θ_r, n), from lut_dual.
//
// References: mw_dual.wgsl (mw_dual_response, mw_dual_response_table: the layout),
//             docs/shadows.md "Where the terms are evaluated".
// Reference twin: marschner_wgpu.model.dual.dual_response_table (float64).
//
// One invocation per texel (x θ_i, y θ_r, layer k the n slice): θ_i, θ_r at the lut_dual
// texel centres (mw_texel_center_theta of MW_LUT_WIDTH = MW_LUT_HEIGHT = lut_dual's width),
// n = N_HALF·u/(1 − u) at u = k/(K − 1) (K = MW_DUAL_RESPONSE_SLICES; the last slice, n = ∞,
// holds 0). The lut_dual rows are read at θ_i and θ_d = (θ_r − θ_i)/2 linearly between
// column centres by textureLoad (as the hair pass's linear sampler reads them; no sampler
// here, so any LUT format works). Dispatch ⌈W/MW_WG_X⌉ × ⌈W/MW_WG_Y⌉ × K.
//
// Bindings: bind_bake.wgsl's 0 (MwMarschnerParams: α, β, longitudinal mode) and 1 (staging),
// and 2 lut_dual (texture_2d<f32>, rows of mw_dual.wgsl).

override MW_DUAL_RESPONSE_SLICES: u32 = 32u;

@group(0) @binding(2) var mw_bake_dual_in: texture_2d<f32>;

// Row `row` of lut_dual at θ, linear between column centres, clamped at the end columns.
fn mw_bake_dual_row(theta: f32, row: u32) -> vec3f {
    let w = textureDimensions(mw_bake_dual_in).x;
    let x = clamp((theta / MW_PI + 0.5) * f32(w - 1u), 0.0, f32(w - 1u));
    let i0 = min(u32(floor(x)), w - 2u);
    let f = x - f32(i0);
    let a = textureLoad(mw_bake_dual_in, vec2u(i0, row), 0).rgb;
    let b = textureLoad(mw_bake_dual_in, vec2u(i0 + 1u, row), 0).rgb;
    return mix(a, b, f);
}

@compute @workgroup_size(MW_WG_X, MW_WG_Y, 1)
fn mw_bake_dual_response(@builtin(global_invocation_id) gid: vec3u) {
    if (gid.x >= MW_LUT_WIDTH || gid.y >= MW_LUT_HEIGHT || gid.z >= MW_DUAL_RESPONSE_SLICES) {
        return;
    }
    let u = mw_texel_center_fraction(gid.z, MW_DUAL_RESPONSE_SLICES);
    if (gid.z + 1u == MW_DUAL_RESPONSE_SLICES) {
        mw_bake_store(gid.x, gid.y, gid.z, vec4f(0.0));
        return;
    }
    let n_strands = MW_DUAL_RESPONSE_N_HALF * u / (1.0 - u);
    let hp = mw_hair_params(mw_bake_params);
    let theta_i = mw_texel_center_theta(gid.x, MW_LUT_WIDTH);
    let theta_r = mw_texel_center_theta(gid.y, MW_LUT_HEIGHT);
    let theta_d = 0.5 * (theta_r - theta_i);
    let d = MwDualTexel(mw_bake_dual_row(theta_i, 0u), mw_bake_dual_row(theta_i, 2u),
                        mw_bake_dual_row(theta_i, 3u), mw_bake_dual_row(theta_i, 4u),
                        mw_bake_dual_row(theta_i, 5u), mw_bake_dual_row(theta_d, 6u),
                        mw_bake_dual_row(theta_d, 7u), mw_bake_dual_row(theta_d, 8u));
    let f = mw_dual_response(sin(theta_i), sin(theta_r), cos(theta_d), n_strands, vec3f(0.0), d,
                             hp.alpha, hp.beta, hp.longitudinal == MW_LONGITUDINAL_PAPER);
    mw_bake_store(gid.x, gid.y, gid.z, vec4f(f, 0.0));
}
