// requires: mw_constants.wgsl, mw_math.wgsl
//
// mw_lut.wgsl — axis maps of the Marschner LUTs and the functions that read them in a shader.
//
// References: [GG2] Nguyen & Donnelly, GPU Gems 2 ch. 23 (M and N lookup textures);
//             [SPEC] shared/MODEL-SPEC.md §11; docs/lut-format.md (the layout, exactly:
//             LUT format version 2).
//
// Axes: every texel holds the value at its centre, and the centres include both end points
// of each axis (no value in range is clamped to a centre it does not belong to). An axis of n
// texels over [a, b] has centres x_i = a + (b − a)·t_i, t_i = i/(n − 1).
//   lut_m  texture_2d<f32>, W_m × H_m, texel (x = i, y = j):
//          θ_i = π(i/(W_m − 1) − ½), θ_r = π(j/(H_m − 1) − ½)  (uniform in θ: as many texels
//          near ±90° as near 0°, where sin θ axes have few) → (M_R, M_TT, M_TRT, cos θ_d).
//   lut_n  texture_2d_array<f32>, W_n × H_n, texel (x = i, y = j):
//          φ = π·i/(W_n − 1) (n_axis "phi", the default) or cos φ = −1 + 2i/(W_n − 1)
//          (n_axis "cos_phi"), and cos θ_d = j/(H_n − 1);
//          single-channel σ_a: one layer (N_R, N_TT, N_TRT, 0);
//          RGB σ_a: layer 0 (N_R, N_TT.r, N_TT.g, N_TT.b), layer 1 (N_TRT.r, N_TRT.g,
//          N_TRT.b, 0); layer 1 is absent when the bake disabled TRT (N_TRT then reads 0).
// Maps, in pairs (twins of lut.fraction_to_u … in marschner_wgpu/lut/__init__.py), on an
// n-texel axis; the centre t_i maps to u = (i + ½)/n, which a sampler reads as texel i exactly:
//   fraction t ∈ [0, 1]:                  u = (t(n − 1) + ½)/n,  t = (u·n − ½)/(n − 1)
//   θ ∈ [−π/2, π/2] (lut_m, both axes):   t = θ/π + ½
//   cos φ ∈ [−1, 1] (n_axis "cos_phi"):   t = (s + 1)/2
//   cos θ_d ∈ [0, 1] (lut_n rows):        t = c
//   φ ∈ [0, π] (n_axis "phi"):            t = φ/π
// The φ axis spends its texels evenly in φ (the cos φ axis has Δφ ≈ √(2Δcos φ) near φ = 0
// and π, where the TT lobe peaks) at the price of one acos per lookup; the N LUT does not
// record its axis, so the caller picks mw_sample_n or mw_sample_n_phi to match the bake
// (Luts.n_axis, the npz key n_axis). mw_sample_m takes sines (what mw_hair_angles gives) and
// pays one asin per axis; mw_sample_m_theta takes the angles.
// Samplers: clamp-to-edge on both axes (neither axis is periodic; in-range values never reach
// the clamp); linear filtering of an rgba32float LUT needs the `float32-filterable` feature,
// rgba16float is filterable in core. The readers take each axis' n from textureDimensions.
// mw_unpack_n is the one place that knows the channel swizzles of lut_n.

// The three N lobes read from lut_n (n_r colourless).
struct MwNSample {
    n_r: f32,
    n_tt: vec3f,
    n_trt: vec3f,
}

// Axis fraction of texel centre i of an n-texel axis (n ≥ 2): t_i = i/(n − 1).
fn mw_texel_center_fraction(i: u32, n: u32) -> f32 {
    return f32(i) / f32(n - 1u);
}

// Axis fraction between neighbouring texel centres: 1/(n − 1).
fn mw_texel_step(n: u32) -> f32 {
    return 1.0 / f32(n - 1u);
}

// u = (t(n − 1) + ½)/n
fn mw_fraction_to_u(t: f32, n: u32) -> f32 {
    return (t * f32(n - 1u) + 0.5) / f32(n);
}

// t = (u·n − ½)/(n − 1)
fn mw_u_to_fraction(u: f32, n: u32) -> f32 {
    return (u * f32(n) - 0.5) / f32(n - 1u);
}

// Texel centre i of an n-texel θ axis (lut_m): θ_i = π(i/(n − 1) − ½); exactly ±π/2 at the ends.
fn mw_texel_center_theta(i: u32, n: u32) -> f32 {
    return MW_PI * (mw_texel_center_fraction(i, n) - 0.5);
}

// u of θ: t = θ/π + ½
fn mw_theta_to_u(theta: f32, n: u32) -> f32 {
    return mw_fraction_to_u(theta * (1.0 / MW_PI) + 0.5, n);
}

// θ = π(t − ½)
fn mw_u_to_theta(u: f32, n: u32) -> f32 {
    return MW_PI * (mw_u_to_fraction(u, n) - 0.5);
}

// Texel centre i of an n-texel signed axis (cos φ): −1 + 2i/(n − 1).
fn mw_texel_center_signed(i: u32, n: u32) -> f32 {
    return 2.0 * mw_texel_center_fraction(i, n) - 1.0;
}

// u of s: t = (s + 1)/2
fn mw_signed_to_u(s: f32, n: u32) -> f32 {
    return mw_fraction_to_u((s + 1.0) * 0.5, n);
}

// s = 2t − 1
fn mw_u_to_signed(u: f32, n: u32) -> f32 {
    return mw_u_to_fraction(u, n) * 2.0 - 1.0;
}

// Texel centre j of an n-texel unsigned axis (cos θ_d): j/(n − 1).
fn mw_texel_center_unsigned(j: u32, n: u32) -> f32 {
    return mw_texel_center_fraction(j, n);
}

// u of c: t = c
fn mw_unsigned_to_u(c: f32, n: u32) -> f32 {
    return mw_fraction_to_u(c, n);
}

// c = t
fn mw_u_to_unsigned(u: f32, n: u32) -> f32 {
    return mw_u_to_fraction(u, n);
}

// Texel centre i of an n-texel φ axis: π·i/(n − 1).
fn mw_texel_center_phi(i: u32, n: u32) -> f32 {
    return MW_PI * mw_texel_center_fraction(i, n);
}

// u of φ: t = φ/π
fn mw_phi_to_u(phi: f32, n: u32) -> f32 {
    return mw_fraction_to_u(phi * (1.0 / MW_PI), n);
}

// φ = πt
fn mw_u_to_phi(u: f32, n: u32) -> f32 {
    return MW_PI * mw_u_to_fraction(u, n);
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

// (M_R, M_TT, M_TRT, cos θ_d) at (θ_i, θ_r), filtered by the sampler (use clamp-to-edge).
fn mw_sample_m_theta(t: texture_2d<f32>, s: sampler, theta_i: f32, theta_r: f32) -> vec4f {
    let size = textureDimensions(t);
    let uv = vec2f(mw_theta_to_u(theta_i, size.x), mw_theta_to_u(theta_r, size.y));
    return textureSampleLevel(t, s, uv, 0.0);
}

// (M_R, M_TT, M_TRT, cos θ_d) at (sin θ_i, sin θ_r): mw_sample_m_theta at θ = asin(sin θ).
fn mw_sample_m(t: texture_2d<f32>, s: sampler, sin_theta_i: f32, sin_theta_r: f32) -> vec4f {
    return mw_sample_m_theta(t, s, mw_safe_asin(sin_theta_i), mw_safe_asin(sin_theta_r));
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
    let size = textureDimensions(t);
    let uv = vec2f(mw_signed_to_u(cos_phi, size.x), mw_unsigned_to_u(cos_theta_d, size.y));
    return mw_sample_n_uv(t, s, uv, rgb);
}

// N_R, N_TT, N_TRT at (φ, cos θ_d), φ ∈ [0, π], of a φ-axis LUT (see mw_sample_n_uv).
fn mw_sample_n_phi(t: texture_2d_array<f32>, s: sampler, phi: f32, cos_theta_d: f32,
                   rgb: bool) -> MwNSample {
    let size = textureDimensions(t);
    let uv = vec2f(mw_phi_to_u(phi, size.x), mw_unsigned_to_u(cos_theta_d, size.y));
    return mw_sample_n_uv(t, s, uv, rgb);
}

// Index of the texel whose cell holds u ∈ [0, 1] on an n-texel axis: clamp(⌊u·n⌋, 0, n − 1)
// (for u of an axis value: the nearest texel centre).
fn mw_u_to_texel(u: f32, n: u32) -> i32 {
    return clamp(i32(floor(u * f32(n))), 0, i32(n) - 1);
}

// Nearest-texel variant of mw_sample_m_theta (textureLoad, no sampler, any float format).
fn mw_load_m_theta(t: texture_2d<f32>, theta_i: f32, theta_r: f32) -> vec4f {
    let size = textureDimensions(t);
    let xy = vec2i(mw_u_to_texel(mw_theta_to_u(theta_i, size.x), size.x),
                   mw_u_to_texel(mw_theta_to_u(theta_r, size.y), size.y));
    return textureLoad(t, xy, 0);
}

// Nearest-texel variant of mw_sample_m.
fn mw_load_m(t: texture_2d<f32>, sin_theta_i: f32, sin_theta_r: f32) -> vec4f {
    return mw_load_m_theta(t, mw_safe_asin(sin_theta_i), mw_safe_asin(sin_theta_r));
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
    let size = textureDimensions(t);
    return mw_load_n_uv(t, vec2f(mw_signed_to_u(cos_phi, size.x),
                                 mw_unsigned_to_u(cos_theta_d, size.y)), rgb);
}

// Nearest-texel variant of mw_sample_n_phi.
fn mw_load_n_phi(t: texture_2d_array<f32>, phi: f32, cos_theta_d: f32, rgb: bool) -> MwNSample {
    let size = textureDimensions(t);
    return mw_load_n_uv(t, vec2f(mw_phi_to_u(phi, size.x),
                                 mw_unsigned_to_u(cos_theta_d, size.y)), rgb);
}
