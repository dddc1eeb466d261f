// requires: mw_constants.wgsl
//
// mw_lut.wgsl — axis maps of the Marschner LUTs and the functions that read them in a shader.
//
// References: [GG2] Nguyen & Donnelly, GPU Gems 2 ch. 23 (M and N lookup textures);
//             [SPEC] shared/MODEL-SPEC.md §11; docs/lut-format.md (the layout, exactly).
//
// Axes: every texel holds the value at its centre.
//   lut_m  texture_2d<f32>, W_m × H_m, texel (x = i, y = j):
//          sin θ_i = −1 + (2i + 1)/W_m, sin θ_r = −1 + (2j + 1)/H_m
//          → (M_R, M_TT, M_TRT, cos θ_d).
//   lut_n  texture_2d_array<f32>, W_n × H_n, texel (x = i, y = j):
//          cos φ = −1 + (2i + 1)/W_n (n_axis "cos_phi", the default) or
//          φ = π(i + ½)/W_n (n_axis "phi"), and cos θ_d = (j + ½)/H_n;
//          single-channel σ_a: one layer (N_R, N_TT, N_TRT, 0);
//          RGB σ_a: layer 0 (N_R, N_TT.r, N_TT.g, N_TT.b), layer 1 (N_TRT.r, N_TRT.g,
//          N_TRT.b, 0); layer 1 is absent when the bake disabled TRT (N_TRT then reads 0).
// Maps, in pairs (twins of lut.signed_to_u … in marschner_wgpu/lut.py): a value at a texel
// centre maps to u = (i + ½)/W, which a sampler reads as texel i exactly.
//   signed s ∈ [−1, 1] (sines, cos φ):  u = (s + 1)/2,  s = 2u − 1
//   unsigned c ∈ [0, 1] (cos θ_d):      u = c,          c = u
//   azimuth φ ∈ [0, π] (n_axis "phi"):  u = φ/π,        φ = πu
// The φ axis spends its texels evenly in φ (the cos φ axis has Δφ ≈ √(2Δcos φ) near φ = 0
// and π, where the TT lobe peaks) at the price of one acos per lookup; the N LUT does not
// record its axis, so the caller picks mw_sample_n or mw_sample_n_phi to match the bake
// (Luts.n_axis, the npz key n_axis).
// Samplers: clamp-to-edge on both axes (neither axis is periodic); linear filtering of an
// rgba32float LUT needs the `float32-filterable` feature, rgba16float is filterable in core.
// mw_unpack_n is the one place that knows the channel swizzles of lut_n.

// The three N lobes read from lut_n (n_r colourless).
struct MwNSample {
    n_r: f32,
    n_tt: vec3f,
    n_trt: vec3f,
}

// Texel centre of texel i of an n-texel signed axis: −1 + (2i + 1)/n.
fn mw_texel_center_signed(i: u32, n: u32) -> f32 {
    return -1.0 + f32(2u * i + 1u) / f32(n);
}

// Texel centre of texel j of an n-texel unsigned axis: (j + ½)/n.
fn mw_texel_center_unsigned(j: u32, n: u32) -> f32 {
    return (f32(j) + 0.5) / f32(n);
}

// u = (s + 1)/2
fn mw_signed_to_u(s: f32) -> f32 {
    return (s + 1.0) * 0.5;
}

// s = 2u − 1
fn mw_u_to_signed(u: f32) -> f32 {
    return u * 2.0 - 1.0;
}

// u = c
fn mw_unsigned_to_u(c: f32) -> f32 {
    return c;
}

// c = u
fn mw_u_to_unsigned(u: f32) -> f32 {
    return u;
}

// Texel centre of texel i of an n-texel φ axis: π(i + ½)/n.
fn mw_texel_center_phi(i: u32, n: u32) -> f32 {
    return MW_PI * mw_texel_center_unsigned(i, n);
}

// u = φ/π
fn mw_phi_to_u(phi: f32) -> f32 {
    return phi * (1.0 / MW_PI);
}

// φ = πu
fn mw_u_to_phi(u: f32) -> f32 {
    return u * MW_PI;
}

// The N lobes from the texels of layer 0 and layer 1 (layer 1 ignored unless rgb and
// has_layer1): single (N_R, N_TT, N_TRT, 0); RGB (N_R, N_TT.rgb) + (N_TRT.rgb, 0).
fn mw_unpack_n(layer0: vec4f, layer1: vec4f, rgb: bool, has_layer1: bool) -> MwNSample {
    if (rgb) {
        let trt = select(vec3f(0.0), layer1.xyz, has_layer1);
        return MwNSample(layer0.x, layer0.yzw, trt);
    }
    return MwNSample(layer0.x, vec3f(layer0.y), vec3f(layer0.z));
}

// (M_R, M_TT, M_TRT, cos θ_d), filtered by the sampler (use clamp-to-edge).
fn mw_sample_m(t: texture_2d<f32>, s: sampler, sin_theta_i: f32, sin_theta_r: f32) -> vec4f {
    let uv = vec2f(mw_signed_to_u(sin_theta_i), mw_signed_to_u(sin_theta_r));
    return textureSampleLevel(t, s, uv, 0.0);
}

// N_R, N_TT, N_TRT at texture coordinate uv, filtered by the sampler (use clamp-to-edge).
// rgb: the LUT was baked from an RGB σ_a (two layers, or one when TRT was disabled: the
// layer count is read with textureNumLayers, so N_TRT is 0 then, never N_TT).
fn mw_sample_n_uv(t: texture_2d_array<f32>, s: sampler, uv: vec2f, rgb: bool) -> MwNSample {
    let l0 = textureSampleLevel(t, s, uv, 0, 0.0);
    let has_layer1 = textureNumLayers(t) > 1u;
    var l1 = vec4f(0.0);
    if (rgb && has_layer1) {
        l1 = textureSampleLevel(t, s, uv, 1, 0.0);
    }
    return mw_unpack_n(l0, l1, rgb, has_layer1);
}

// N_R, N_TT, N_TRT at (cos φ, cos θ_d) of a cos φ-axis LUT (see mw_sample_n_uv).
fn mw_sample_n(t: texture_2d_array<f32>, s: sampler, cos_phi: f32, cos_theta_d: f32,
               rgb: bool) -> MwNSample {
    let uv = vec2f(mw_signed_to_u(cos_phi), mw_unsigned_to_u(cos_theta_d));
    return mw_sample_n_uv(t, s, uv, rgb);
}

// N_R, N_TT, N_TRT at (φ, cos θ_d), φ ∈ [0, π], of a φ-axis LUT (see mw_sample_n_uv).
fn mw_sample_n_phi(t: texture_2d_array<f32>, s: sampler, phi: f32, cos_theta_d: f32,
                   rgb: bool) -> MwNSample {
    let uv = vec2f(mw_phi_to_u(phi), mw_unsigned_to_u(cos_theta_d));
    return mw_sample_n_uv(t, s, uv, rgb);
}

// Index of the texel whose cell holds u ∈ [0, 1] on an n-texel axis: clamp(⌊u·n⌋, 0, n − 1).
fn mw_u_to_texel(u: f32, n: u32) -> i32 {
    return clamp(i32(floor(u * f32(n))), 0, i32(n) - 1);
}

// Nearest-texel variant of mw_sample_m (textureLoad, no sampler, any float format).
fn mw_load_m(t: texture_2d<f32>, sin_theta_i: f32, sin_theta_r: f32) -> vec4f {
    let size = textureDimensions(t);
    let xy = vec2i(mw_u_to_texel(mw_signed_to_u(sin_theta_i), size.x),
                   mw_u_to_texel(mw_signed_to_u(sin_theta_r), size.y));
    return textureLoad(t, xy, 0);
}

// Nearest-texel variant of mw_sample_n_uv.
fn mw_load_n_uv(t: texture_2d_array<f32>, uv: vec2f, rgb: bool) -> MwNSample {
    let size = textureDimensions(t);
    let xy = vec2i(mw_u_to_texel(uv.x, size.x), mw_u_to_texel(uv.y, size.y));
    let l0 = textureLoad(t, xy, 0, 0);
    let has_layer1 = textureNumLayers(t) > 1u;
    var l1 = vec4f(0.0);
    if (rgb && has_layer1) {
        l1 = textureLoad(t, xy, 1, 0);
    }
    return mw_unpack_n(l0, l1, rgb, has_layer1);
}

// Nearest-texel variant of mw_sample_n.
fn mw_load_n(t: texture_2d_array<f32>, cos_phi: f32, cos_theta_d: f32, rgb: bool) -> MwNSample {
    return mw_load_n_uv(t, vec2f(mw_signed_to_u(cos_phi), mw_unsigned_to_u(cos_theta_d)), rgb);
}

// Nearest-texel variant of mw_sample_n_phi.
fn mw_load_n_phi(t: texture_2d_array<f32>, phi: f32, cos_theta_d: f32, rgb: bool) -> MwNSample {
    return mw_load_n_uv(t, vec2f(mw_phi_to_u(phi), mw_unsigned_to_u(cos_theta_d)), rgb);
}
