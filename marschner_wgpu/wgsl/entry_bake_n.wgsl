// requires: mw_constants.wgsl, mw_math.wgsl, mw_marschner.wgsl, mw_lut.wgsl, bind_bake.wgsl
//
// entry_bake_n.wgsl — compute entry point that bakes the azimuthal LUT lut_n.
//
// References: [M03] §4.2–4.3 (N_p, the TRT caustic), [CS] (the (cos φ, cos θ_d) layout),
//             docs/lut-format.md.
//
// Axes (texel centres, end points included): x = i ↔ cos φ = −1 + 2i/(W_n − 1),
// φ = acos(cos φ) via atan2 (MW_N_AXIS_PHI = false), or x = i ↔ φ = π·i/(W_n − 1)
// (MW_N_AXIS_PHI = true); y = j ↔ cos θ_d = j/(H_n − 1).
// Layers: MW_RGB = false: layer 0 = (N_R, N_TT, N_TRT, 0).
//         MW_RGB = true:  layer 0 = (N_R, N_TT.rgb), layer 1 = (N_TRT.rgb, 0), written only
//                         when MW_LOBE_TRT (the texture then has one layer).
// Disabled lobes hold 0. N_R is point-sampled at the texel centre; N_TT and N_TRT are averaged
// over MW_SUPERSAMPLE² sub-texel samples at offsets (a + ½)/k − ½ texels on both axes (a
// texel is 2/(W_n − 1) in cos φ, π/(W_n − 1) in φ, 1/(H_n − 1) in cos θ_d: mw_texel_step),
// coordinates clamped to the axis range
// (lut.bake_n_numpy does exactly the same).
// Bindings and shared pipeline constants: bind_bake.wgsl. Entry point: mw_bake_n, one
// invocation per texel (all layers); dispatch ⌈W_n/MW_WG_X⌉ × ⌈H_n/MW_WG_Y⌉.
//
// Pipeline constants (override) of this file:
//   MW_RGB                σ_a is RGB (two layers) rather than single-channel (one layer)
//   MW_TRT_CAUSTIC        true: [M03] §4.3 caustic TRT, false: plain N_P(2)
//   MW_ABSORPTION_PAPER   true: path 4cos²γ_t [M03], false: chord 2cos γ_t [Z07]
//   MW_SUPERSAMPLE        k ∈ 1 … 8: k×k samples per texel for N_TT and N_TRT
//   MW_N_AXIS_PHI         true: the first axis is φ/π ∈ [0, 1] (render.n_axis "phi"),
//                         false: cos φ ∈ [−1, 1]

override MW_RGB: bool = true;
override MW_TRT_CAUSTIC: bool = true;
override MW_ABSORPTION_PAPER: bool = false;
override MW_SUPERSAMPLE: u32 = 1u;
override MW_N_AXIS_PHI: bool = false;

// φ of column x offset by `ox` texels, clamped to the axis: cos φ axis
// φ = acos(clamp(cos φ_x + 2·ox/(W − 1), −1, 1)); φ axis φ = clamp(φ_x + π·ox/(W − 1), 0, π).
fn mw_bake_column_phi(x: u32, ox: f32) -> f32 {
    if (MW_N_AXIS_PHI) {
        return clamp(mw_texel_center_phi(x, MW_LUT_WIDTH)
                     + ox * MW_PI * mw_texel_step(MW_LUT_WIDTH), 0.0, MW_PI);
    }
    let cos_phi = mw_texel_center_signed(x, MW_LUT_WIDTH);
    return mw_safe_acos(clamp(cos_phi + ox * 2.0 * mw_texel_step(MW_LUT_WIDTH), -1.0, 1.0));
}

// (N_TT, N_TRT) at one (φ, cos θ_d) sample; disabled lobes give 0.
struct MwBakeTtTrt {
    n_tt: vec3f,
    n_trt: vec3f,
}

fn mw_bake_tt_trt(phi: f32, cos_theta_d: f32, hp: MwHairParams, absorption: u32)
        -> MwBakeTtTrt {
    var out = MwBakeTtTrt(vec3f(0.0), vec3f(0.0));
    let bi = mw_bravais_indices(hp.eta, cos_theta_d);
    let sap = mw_sigma_a_prime(hp.sigma_a, hp.eta, cos_theta_d);
    if (MW_LOBE_TT) {
        out.n_tt = mw_azimuthal_lobe(1u, phi, bi.x, bi.y, sap, absorption);
    }
    if (MW_LOBE_TRT) {
        out.n_trt = mw_azimuthal_trt(phi, bi.x, bi.y, sap, hp, absorption, MW_TRT_CAUSTIC);
    }
    return out;
}

@compute @workgroup_size(MW_WG_X, MW_WG_Y)
fn mw_bake_n(@builtin(global_invocation_id) gid: vec3u) {
    if (gid.x >= MW_LUT_WIDTH || gid.y >= MW_LUT_HEIGHT) {
        return;
    }
    let hp = mw_hair_params(mw_bake_params);
    let absorption = select(MW_ABSORB_CHORD, MW_ABSORB_PAPER, MW_ABSORPTION_PAPER);
    let phi = mw_bake_column_phi(gid.x, 0.0);
    let cos_d = mw_texel_center_unsigned(gid.y, MW_LUT_HEIGHT);

    var n_r = 0.0;
    if (MW_LOBE_R) {
        let bi = mw_bravais_indices(hp.eta, cos_d);
        n_r = mw_azimuthal_lobe(0u, phi, bi.x, bi.y, vec3f(0.0), absorption).x;
    }
    var s = MwBakeTtTrt(vec3f(0.0), vec3f(0.0));
    if (MW_SUPERSAMPLE <= 1u) {
        s = mw_bake_tt_trt(phi, cos_d, hp, absorption);
    } else {
        let k = f32(MW_SUPERSAMPLE);
        for (var a = 0u; a < MW_SUPERSAMPLE; a += 1u) {
            let ox = (f32(a) + 0.5) / k - 0.5;
            let ph = mw_bake_column_phi(gid.x, ox);
            for (var b = 0u; b < MW_SUPERSAMPLE; b += 1u) {
                let oy = (f32(b) + 0.5) / k - 0.5;
                let cd = clamp(cos_d + oy * mw_texel_step(MW_LUT_HEIGHT), 0.0, 1.0);
                let t = mw_bake_tt_trt(ph, cd, hp, absorption);
                s.n_tt += t.n_tt;
                s.n_trt += t.n_trt;
            }
        }
        s.n_tt /= k * k;
        s.n_trt /= k * k;
    }

    if (MW_RGB) {
        mw_bake_store(gid.x, gid.y, 0u, vec4f(n_r, s.n_tt));
        if (MW_LOBE_TRT) {
            mw_bake_store(gid.x, gid.y, 1u, vec4f(s.n_trt, 0.0));
        }
    } else {
        mw_bake_store(gid.x, gid.y, 0u, vec4f(n_r, s.n_tt.x, s.n_trt.x, 0.0));
    }
}
