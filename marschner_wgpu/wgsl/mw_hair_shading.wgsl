// requires: mw_constants.wgsl, mw_math.wgsl, mw_angles.wgsl, mw_marschner.wgsl, mw_lut.wgsl
//
// mw_hair_shading.wgsl — radiance of a hair fibre lit by directional and point lights:
// the Marschner specular from the LUTs or evaluated analytically per fragment, the Kajiya–Kay
// diffuse filler and the ambient filler.
//
// References: [M03] Marschner et al., "Light Scattering from Human Hair Fibers", SIGGRAPH 2003;
//             [GG2] Nguyen & Donnelly, GPU Gems 2 ch. 23 (LUT shading, angles from dots);
//             [CS]  Crystal Space GSoC 2010 hair shader (diffuse √(1 − sin²θ_i), ambient);
//             [SPEC] shared/MODEL-SPEC.md §1–2, §8, §11.
//
// Symbols
//   T   unit tangent, root → tip (world space);  L, V  unit vectors toward light and eye.
//   sin θ_i = L·T, sin θ_r = V·T, cos θ_i = √(1 − sin²θ_i); cos φ, cos θ_d as mw_hair_angles.
//   E   irradiance of a light on a surface perpendicular to L, times the light's colour
//       (directional: intensity·colour; point: I·colour/d², d the distance to the light).
//   c   the hair colour: the strand's per-point colour (HAIR files; white by default).
//
// Radiance of one light (the project's convention, [SPEC] §2: L_o = S·E·cos θ_i):
//   L_spec    = S·E·cos θ_i,
//     S       = min(Σ_p w_p M_p(sin θ_i, sin θ_r) N_p(cos φ, cos θ_d)
//                   / max(cos²θ_d, MW_COS2_THETA_D_MIN), MW_S_MAX),  w_p ∈ {0, 1} per lobe,
//               M_p = mw_longitudinal (lut_m holds the same): "paper" [M03]'s Gaussian over
//               θ_h; "energy_conserving" (default) [D11]'s M·cos θ_d, i.e. S = Σ M^D11 N /
//               cos θ_d — the normalisation lives in M, the combination is one for both
//               modes (docs/model.md);
//   L_diffuse = k_d·cos θ_i·diffuse_color·c·E                     ([CS] Kajiya–Kay diffuse);
//   L_ambient = ambient_color·c (once, not per light)               ([CS]).
// cos θ_d is the exact value from the angles (mw_hair_angles), not the M LUT's filtered
// fourth channel, so the specular agrees with reference.scattering up to the LUT filtering.
//
// Two paths to the same S, sharing the angles and the combination (mw_scattering_from_lobes,
// the one place holding the sum, the cos²θ_d floor and the S clamp):
//   LUT       M_p from lut_m at (sin θ_i, sin θ_r), N_p from lut_n at (cos φ, cos θ_d)
//             (mw_lut_scattering) or at (φ, cos θ_d) (mw_lut_scattering_phi, φ-axis LUTs);
//             the fibre is round (eccentricity needs φ_h, which the LUT has no axis for).
//   analytic  M_p and N_p evaluated per fragment by the functions the bake uses
//             (mw_longitudinal, mw_azimuthal_lobe, mw_azimuthal_trt of mw_marschner.wgsl), with
//             eccentricity: η*(φ_h) in place of η for TRT only ([M03 §5.2.3], [SPEC] §8), φ_h
//             from mw_half_azimuth in the strand's cross-section frame; the material is the
//             MwMarschnerParams uniform of mw_marschner.wgsl (the bake's layout), unpacked by
//             mw_hair_params.
//
// How colour enters
//   RGB σ_a (two-layer N LUT): N_TT and N_TRT are RGB, so absorption colours the specular;
//   N_R is colourless (surface reflection is white). The hair colour c does not multiply the
//   specular: the physical colour is σ_a's.
//   Single-channel σ_a (one-layer N LUT, the [CS] layout): N_TT and N_TRT are scalars and the
//   specular is grey (times the light colour). The hair's colour then comes from the filler
//   terms only: diffuse_color·c in L_diffuse and c in L_ambient — set diffuse_color to the
//   hair colour.
//
// Precision: LUT values are filtered by the sampler (lavapipe filters at full float precision;
// real GPUs use ≈8-bit sub-texel weights, ≈4e-3 relative); rgba16float LUTs hold ≈3 decimal
// digits. Every function here is finite for any finite input: angles are clamped in
// mw_hair_angles and zero-length vectors give sin θ = 0, cos φ = 0.

// Largest value written to the rgba16float HDR target (f16's largest finite value): keeps a
// huge point-light irradiance from becoming inf in the target.
const MW_HDR_MAX: f32 = 65504.0;
// Floor on d² (scene units²) in a point light's E = I/d² and L = d/|d|.
const MW_POINT_LIGHT_D2_MIN: f32 = 1.0e-8;
// MwLight.kind values.
const MW_LIGHT_DIRECTIONAL: u32 = 0u;
const MW_LIGHT_POINT: u32 = 1u;

// One light, host-shared (uniform; host layout gpu.structs.LIGHT_DTYPE, generated from this
// struct by marschner_wgpu.wgsl.layout).
struct MwLight {
    vector: vec3f,      // directional: unit vector toward the light; point: world position
    kind: u32,          // MW_LIGHT_DIRECTIONAL or MW_LIGHT_POINT
    radiance: vec3f,    // colour × intensity (E for directional, I for point)
    _pad0: f32,         // padding to a 16-byte row
}

// Every light of the scene (uniform); entries at and above the light count are unused.
struct MwLights {
    lights: array<MwLight, MW_MAX_LIGHTS>,  // MW_MAX_LIGHTS of mw_constants.wgsl
}

// The renderer's per-frame values, host-shared (uniform; host layout gpu.structs.FRAME_DTYPE,
// generated from this struct). Matrices are column-major (scene.Camera.view_proj_for_wgsl).
struct MwFrame {
    view_proj: mat4x4f,     // world → clip (WebGPU depth [0, 1])
    model: mat4x4f,         // object → world: points with w = 1, tangents and normals w = 0
    eye: vec3f,             // world-space eye position (V = normalize(eye − p))
    light_count: u32,       // lights in use (head pass; the hair pass uses MW_LIGHT_COUNT)
    diffuse_color: vec3f,   // Kajiya–Kay diffuse colour (linear RGB)
    diffuse_strength: f32,  // k_d
    ambient_color: vec3f,   // ambient radiance per unit albedo (linear RGB)
    head_ambient: f32,      // 1: the head pass adds ambient_color·albedo, 0: it does not
    head_color: vec3f,      // head albedo (linear RGB)
    _pad0: f32,             // padding to a 16-byte row
}

// Direction toward a light and its irradiance at a point.
struct MwLightSample {
    dir: vec3f,         // unit L (0 when a point light sits on the point)
    irradiance: vec3f,  // E·colour
}

// v / |v|, or 0 for a zero vector (never NaN).
fn mw_safe_normalize(v: vec3f) -> vec3f {
    let d2 = dot(v, v);
    return select(vec3f(0.0), v * inverseSqrt(max(d2, 1.0e-30)), d2 > 0.0);
}

// L and E of `light` at world point p: directional E = radiance; point E = radiance/d²,
// L = (position − p)/d, d² floored at MW_POINT_LIGHT_D2_MIN.
// Branch-free on purpose: an `if` on a uniform value lets Mesa lavapipe 22.x inline the value
// and re-compile the shader at the first draw after every pipeline bind, never freeing the
// old copy (0.15–0.5 MB per render pass; docs/memory.md). `select` is not control flow.
fn mw_light_at(light: MwLight, p: vec3f) -> MwLightSample {
    let point = light.kind == MW_LIGHT_POINT;
    let d = light.vector - p;
    let d2 = max(dot(d, d), MW_POINT_LIGHT_D2_MIN);
    return MwLightSample(select(light.vector, mw_safe_normalize(d), point),
                         select(light.radiance, light.radiance / d2, point));
}

// Kajiya–Kay diffuse factor [CS]: cos θ_i = √(1 − sin²θ_i) (sin θ_i clamped to [−1, 1]).
fn mw_kajiya_kay(sin_theta_i: f32) -> f32 {
    let s = clamp(sin_theta_i, -1.0, 1.0);
    return mw_safe_sqrt((1.0 - s) * (1.0 + s));
}

// S = min(max(Σ_p w_p M_p N_p, 0) / max(cos²θ_d, MW_COS2_THETA_D_MIN), MW_S_MAX) from the
// lobes, `m` = (M_R, M_TT, M_TRT), `lobes` = (w_R, w_TT, w_TRT). Both shading paths end here.
fn mw_scattering_from_lobes(m: vec3f, n_r: f32, n_tt: vec3f, n_trt: vec3f,
                            cos_theta_d: f32, lobes: vec3f) -> vec3f {
    let sum = lobes.x * m.x * vec3f(n_r) + lobes.y * m.y * n_tt + lobes.z * m.z * n_trt;
    let cos2 = max(cos_theta_d * cos_theta_d, MW_COS2_THETA_D_MIN);
    return min(max(sum, vec3f(0.0)) / cos2, vec3f(MW_S_MAX));
}

// S from the LUTs (cos φ-axis N LUT),
// `angles` = mw_hair_angles(L, V, T) = (sin θ_i, sin θ_r, cos φ, cos θ_d);
// `lobes` = (w_R, w_TT, w_TRT); `rgb`: the N LUT was baked from an RGB σ_a.
fn mw_lut_scattering(lut_m: texture_2d<f32>, lut_n: texture_2d_array<f32>, s: sampler,
                     angles: vec4f, lobes: vec3f, rgb: bool) -> vec3f {
    let m = mw_sample_m(lut_m, s, angles.x, angles.y);
    let n = mw_sample_n(lut_n, s, angles.z, angles.w, rgb);
    return mw_scattering_from_lobes(m.xyz, n.n_r, n.n_tt, n.n_trt, angles.w, lobes);
}

// S from the LUTs with a φ-axis N LUT: as mw_lut_scattering, φ = acos(cos φ) (mw_safe_acos,
// atan2-based: one inverse trigonometric call per lookup).
fn mw_lut_scattering_phi(lut_m: texture_2d<f32>, lut_n: texture_2d_array<f32>, s: sampler,
                         angles: vec4f, lobes: vec3f, rgb: bool) -> vec3f {
    let m = mw_sample_m(lut_m, s, angles.x, angles.y);
    let n = mw_sample_n_phi(lut_n, s, mw_safe_acos(angles.z), angles.w, rgb);
    return mw_scattering_from_lobes(m.xyz, n.n_r, n.n_tt, n.n_trt, angles.w, lobes);
}

// S evaluated per fragment, no LUT (reference twin: reference.scattering with phi_h):
//   θ_i = asin(sin θ_i), θ_r = asin(sin θ_r), φ = acos(cos φ) (mw_safe_asin / mw_safe_acos);
//   (M_R, M_TT, M_TRT) = mw_longitudinal(θ_i, θ_r);
//   (η', η'') = mw_bravais_indices(η, cos θ_d), σ_a′ = mw_sigma_a_prime(σ_a, η, cos θ_d);
//   N_R = mw_azimuthal_lobe(0, φ), N_TT = mw_azimuthal_lobe(1, φ);
//   N_TRT = mw_azimuthal_trt(φ) with η replaced by η* = mw_eccentric_eta(η, a, φ_h) in the
//   Bravais indices and σ_a′ when `eccentric` ([M03 §5.2.3]: TRT only; reference.azimuthal_cos);
//   S = mw_scattering_from_lobes. A lobe with weight 0 is not evaluated.
// `absorption`: MW_ABSORB_CHORD or MW_ABSORB_PAPER; `caustic`: the [M03] §4.3 TRT.
fn mw_analytic_scattering(angles: vec4f, phi_h: f32, hp: MwHairParams, eccentricity: f32,
                          lobes: vec3f, absorption: u32, caustic: bool, eccentric: bool)
        -> vec3f {
    let m = mw_longitudinal(mw_safe_asin(angles.x), mw_safe_asin(angles.y), hp);
    let phi = mw_safe_acos(angles.z);
    let cos_d = angles.w;
    let bi = mw_bravais_indices(hp.eta, cos_d);
    let sap = mw_sigma_a_prime(hp.sigma_a, hp.eta, cos_d);
    var n_r = 0.0;
    var n_tt = vec3f(0.0);
    var n_trt = vec3f(0.0);
    if (lobes.x != 0.0) {
        n_r = mw_azimuthal_lobe(0u, phi, bi.x, bi.y, vec3f(0.0), absorption).x;
    }
    if (lobes.y != 0.0) {
        n_tt = mw_azimuthal_lobe(1u, phi, bi.x, bi.y, sap, absorption);
    }
    if (lobes.z != 0.0) {
        var bt = bi;
        var st = sap;
        if (eccentric) {
            let eta_s = mw_eccentric_eta(hp.eta, eccentricity, phi_h);
            bt = mw_bravais_indices(eta_s, cos_d);
            st = mw_sigma_a_prime(hp.sigma_a, eta_s, cos_d);
        }
        n_trt = mw_azimuthal_trt(phi, bt.x, bt.y, st, hp, absorption, caustic);
    }
    return mw_scattering_from_lobes(m, n_r, n_tt, n_trt, cos_d, lobes);
}

// Specular radiance of one light from its S: S·E·cos θ_i.
fn mw_specular_radiance(S: vec3f, irradiance: vec3f, sin_theta_i: f32) -> vec3f {
    return S * irradiance * mw_kajiya_kay(sin_theta_i);
}

// LUT Marschner radiance of one light: S·E·cos θ_i (cos φ-axis N LUT).
fn mw_lut_radiance(lut_m: texture_2d<f32>, lut_n: texture_2d_array<f32>, s: sampler,
                   angles: vec4f, irradiance: vec3f, lobes: vec3f, rgb: bool) -> vec3f {
    return mw_specular_radiance(mw_lut_scattering(lut_m, lut_n, s, angles, lobes, rgb),
                                irradiance, angles.x);
}

// Kajiya–Kay diffuse radiance of one light: k_d·cos θ_i·diffuse_color·c·E.
fn mw_diffuse_radiance(sin_theta_i: f32, irradiance: vec3f, diffuse_color: vec3f,
                       diffuse_strength: f32, hair_color: vec3f) -> vec3f {
    return diffuse_strength * mw_kajiya_kay(sin_theta_i) * diffuse_color * hair_color *
        irradiance;
}

// Ambient radiance: ambient_color·c.
fn mw_ambient_radiance(ambient_color: vec3f, hair_color: vec3f) -> vec3f {
    return ambient_color * hair_color;
}
