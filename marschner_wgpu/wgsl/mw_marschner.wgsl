// requires: mw_constants.wgsl, mw_math.wgsl
//
// mw_marschner.wgsl — the Marschner hair scattering terms: longitudinal M_p and azimuthal N_p.
//
// References
//   [M03] Marschner, Jensen, Cammarano, Worley, Hanrahan, "Light Scattering from Human Hair
//         Fibers", SIGGRAPH 2003: §4.1 (M_p), §4.2 (N_p, eq. 8–10), §4.3 (TRT caustic),
//         §5.2.3 (eccentricity), Table 1 (tied α, β).
//   [Z07] Zinke, erratum on the absorption path length (chord 2 cos γ_t).
//   [D11] d'Eon, Francois, Hill, Letteri, Aubry, "An Energy-Conserving Hair Reflectance
//         Model", EGSR 2011: the energy-conserving longitudinal term.
//   [AS]  Abramowitz & Stegun, Handbook of Mathematical Functions, 9.8.1–9.8.2 (I₀).
//   [SPEC] shared/MODEL-SPEC.md §3–8 (the project's conventions and choices).
//
// Definitions
//   p = 0, 1, 2: R, TT, TRT (number of internal path segments).
//   θ_h = (θ_i + θ_r)/2, θ_d = (θ_r − θ_i)/2, φ = φ_r − φ_i (φ = 0 back-scatter).
//   h ∈ [−1, 1] offset across the unit cross section; γ_i = asin h, γ_t = asin(h/η').
//   η' = √(η² − sin²θ_d)/cos θ_d, η'' = η²/η' (Bravais indices at θ_d).
//   c = asin(1/η');  φ̂(p, γ) = (6pc/π − 2)γ − (8pc/π³)γ³ + pπ  (cubic exit azimuth).
//   σ_a per unit fibre radius, RGB (vec3f; single-channel callers pass three equal values).
//   M_p: the longitudinal factor of S = Σ M_p N_p / cos²θ_d (what lut_m stores), by
//   MwHairParams.longitudinal: MW_LONGITUDINAL_PAPER, g(β_p; θ_h − α_p) per radian of θ_h
//   [M03]; MW_LONGITUDINAL_ENERGY_CONSERVING, [D11]'s M(θ_i′, θ_r; v_p) · cos θ_d, θ_i′ = θ_i
//   − 2α_p, v_p = (2β_p)², so that S = Σ M^D11 N / cos θ_d (docs/model.md).
//   N_p per radian of φ. Angles in radians everywhere.
//
// Modes are function arguments so that every function works standalone; entry files pass
// `override` constants, which folds the dead branch:
//   absorption: MW_ABSORB_CHORD [Z07] or MW_ABSORB_PAPER [M03] (mw_constants.wgsl);
//   caustic: true = [M03] §4.3 notch + glint TRT, false = plain N_P(2) (Crystal Space).
// The longitudinal mode is a material parameter instead (MwHairParams.longitudinal, from the
// uniform): one uniform branch per M evaluation, and no pipeline constant to keep in step.
//
// Root solving: N_p(−φ) = N_p(φ), so every function evaluates at |φ| ∈ [0, π]; of the 2πk
// shifts of the target only k = ⌊p/2⌋ can land in range (see reference.py's module docstring).
//
// Twins in marschner_wgpu/reference.py, one to one (WGSL mw_<name> for <name>): gaussian,
// i0_scaled, tilt_inclination, longitudinal_deon, longitudinal, bravais_indices, fresnel (+ _fresnel_component), transmittance, sigma_a_prime,
// attenuation, phi_hat, dphi_hat, solve_depressed_cubic, gamma_roots, azimuthal_lobe,
// trt_caustic, azimuthal_trt, eccentric_eta, and azimuthal (as mw_azimuthal, round fibre).
// mw_hair_params (MwMarschnerParams → MwHairParams) has no twin: it only unpacks the uniform.

// Per-material parameters of the model (function-scope struct; never host-shared).
struct MwHairParams {
    eta: f32,               // index of refraction η
    sigma_a: vec3f,         // absorption per unit radius (RGB)
    alpha: vec3f,           // (α_R, α_TT, α_TRT), radians
    beta: vec3f,            // (β_R, β_TT, β_TRT), radians
    glint_scale: f32,       // k_G
    caustic_width: f32,     // w_c, radians
    caustic_fade: f32,      // Δη'
    caustic_limit: f32,     // Δh_M
    longitudinal: u32,      // MW_LONGITUDINAL_ENERGY_CONSERVING or MW_LONGITUDINAL_PAPER
}

// The model's parameters as a host-shared uniform, the one layout of both uses (16-byte rows,
// named padding): the LUT bake's `mw_bake_params` (bind_bake.wgsl), which ignores
// `eccentricity` (the LUTs are of a round fibre), and the hair passes' `hair_material`
// (bind_hair.wgsl), read by the analytic path. Host layout: marschner_wgpu.gpu.structs
// .MARSCHNER_PARAMS_DTYPE, generated from this struct by marschner_wgpu.wgsl.layout.
struct MwMarschnerParams {
    sigma_a: vec3f,         // σ_a per unit radius, RGB (three equal values when single)
    eta: f32,               // η
    alpha: vec3f,           // (α_R, α_TT, α_TRT), radians [M03 Table 1]
    glint_scale: f32,       // k_G
    beta: vec3f,            // (β_R, β_TT, β_TRT), radians [M03 Table 1]
    caustic_width: f32,     // w_c, radians
    caustic_fade: f32,      // Δη'
    caustic_limit: f32,     // Δh_M
    eccentricity: f32,      // a, minor/major axis ratio of the cross section (1: round)
    longitudinal: u32,      // MW_LONGITUDINAL_ENERGY_CONSERVING (0) or MW_LONGITUDINAL_PAPER (1)
}

// Roots of the depressed cubic x³ + Px + Q = 0: `count` (1 or 3) leading slots are used,
// unused slots hold 0.
struct MwCubicRoots {
    roots: vec3f,
    count: u32,
}

// γ ∈ [−π/2, π/2] with φ̂(p, γ) ≡ |φ| (mod 2π): slot k is a root where valid[k].
struct MwGammaRoots {
    gammas: vec3f,
    valid: vec3<bool>,
}

// Caustic quantities of TRT [M03 §4.3].
struct MwCaustic {
    h_c: f32,      // offset of the caustic ray
    phi_c: f32,    // azimuth of the caustic, [0, π]
    delta_h: f32,  // width Δh of the glint
    t: f32,        // caustic weight (fades from 1 to 0 over η' ∈ [2, 2 + Δη'])
}

// N_p for all three lobes (n_r is colourless).
struct MwAzimuthal {
    n_r: f32,
    n_tt: vec3f,
    n_trt: vec3f,
}

// The uniform as the functions' parameter struct (eccentricity is not in it: callers that
// model it pass it to mw_eccentric_eta themselves).
fn mw_hair_params(u: MwMarschnerParams) -> MwHairParams {
    return MwHairParams(u.eta, u.sigma_a, u.alpha, u.beta, u.glint_scale, u.caustic_width,
                        u.caustic_fade, u.caustic_limit, u.longitudinal);
}

// ---- longitudinal term [M03 §4.1], [SPEC] §3 -------------------------------------------------

// Unit-area Gaussian g(β; x) = exp(−x²/(2β²)) / (β√(2π)), β and x in radians.
fn mw_gaussian(beta: f32, x: f32) -> f32 {
    return exp(-(x * x) / (2.0 * beta * beta)) * (MW_INV_SQRT_TAU / beta);
}

// e^(−x) I₀(x), x clamped to ≥ 0 (I₀ scaled so that it never overflows; 1 at 0):
//   x ≤ MW_I0_SERIES_MAX: e^(−x) Σ_k c_k (x/3.75)^(2k)          [AS] 9.8.1, |ε| < 1.6e-7;
//   x > MW_I0_SERIES_MAX: Σ_k d_k (3.75/x)^k / √x                [AS] 9.8.2, ≤ 4.8e-7 rel.
// Branch-free (both polynomials, one select); the two agree to 2e-8 at 3.75.
fn mw_i0_scaled(x: f32) -> f32 {
    let xc = max(x, 0.0);
    let xs = min(xc, MW_I0_SERIES_MAX);
    let t = xs / MW_I0_SERIES_MAX;
    let t2 = t * t;
    let series = (1.0 + t2 * (3.5156229 + t2 * (3.0899424 + t2 * (1.2067492 + t2 * (0.2659732
                 + t2 * (0.0360768 + t2 * 0.0045813)))))) * exp(-xs);
    let xl = max(xc, MW_I0_SERIES_MAX);
    let u = MW_I0_SERIES_MAX / xl;
    let asymptotic = (0.39894228 + u * (0.01328592 + u * (0.00225319 + u * (-0.00157565
                     + u * (0.00916281 + u * (-0.02057706 + u * (0.02635537
                     + u * (-0.01647633 + u * 0.00392377)))))))) / sqrt(xl);
    return select(asymptotic, series, xc <= MW_I0_SERIES_MAX);
}

// θ − shift reflected into [−π/2, π/2] (pbrt-v4's |cos θ_o′| after the scale-tilt rotation:
// a rotation past the pole comes back down the other side).
fn mw_tilt_inclination(theta: f32, shift: f32) -> f32 {
    let t = theta - shift;
    return select(select(t, -MW_PI - t, t < -0.5 * MW_PI), MW_PI - t, t > 0.5 * MW_PI);
}

// [D11] energy-conserving longitudinal term of variance v, θ in [−π/2, π/2]:
//   M = csch(1/v)/(2v) · exp(−sin θ_i sin θ_r / v) · I₀(cos θ_i cos θ_r / v)
//     = [e^(−a) I₀(a)] · exp(−2 sin²((θ_i + θ_r)/2)/v) / (v (1 − e^(−2/v))),
//   a = cos θ_i cos θ_r / v (the stable form of [SPEC] §3: −1/v − sin sin/v + a cancels
//   exactly into the sin² term, so no factor overflows f32 at any v); v floored at
//   MW_DEON_V_MIN, cos θ clamped to ≥ 0. ∫ M cos θ_r dθ_r = 1 for every θ_i.
fn mw_longitudinal_deon(theta_i: f32, theta_r: f32, v: f32) -> f32 {
    let vv = max(v, MW_DEON_V_MIN);
    let a = max(cos(theta_i), 0.0) * max(cos(theta_r), 0.0) / vv;
    let s = sin(0.5 * (theta_i + theta_r));
    return mw_i0_scaled(a) * exp(-2.0 * s * s / vv) / (vv * (1.0 - exp(-2.0 / vv)));
}

// (M_R, M_TT, M_TRT), the longitudinal factors of S = Σ M_p N_p / max(cos²θ_d, ε):
//   MW_LONGITUDINAL_PAPER [M03]: M_p = g(β_p; θ_h − α_p) per radian, θ_h = (θ_i + θ_r)/2;
//   MW_LONGITUDINAL_ENERGY_CONSERVING [D11]: M_p = M^D11(θ_i′, θ_r; v_p)·√max(cos²θ_d, ε),
//     θ_i′ = mw_tilt_inclination(θ_i, 2α_p), v_p = (2β_p)², ε = MW_COS2_THETA_D_MIN,
//     so that S = Σ M^D11 N / max(cos θ_d, √ε) (docs/model.md).
// Both forms are evaluated and one is selected, branch-free on purpose: an `if` on a uniform
// makes Mesa lavapipe 22.x re-compile the shader with the value inlined at every draw and
// never free the old copy (docs/memory.md); the paper's Gaussians cost three exp.
fn mw_longitudinal(theta_i: f32, theta_r: f32, hp: MwHairParams) -> vec3f {
    let theta_h = 0.5 * (theta_i + theta_r);
    let paper = vec3f(mw_gaussian(hp.beta.x, theta_h - hp.alpha.x),
                      mw_gaussian(hp.beta.y, theta_h - hp.alpha.y),
                      mw_gaussian(hp.beta.z, theta_h - hp.alpha.z));
    let v = 4.0 * hp.beta * hp.beta;
    let cos_d = cos(0.5 * (theta_r - theta_i));
    let fold = sqrt(max(cos_d * cos_d, MW_COS2_THETA_D_MIN));
    let m = vec3f(
        mw_longitudinal_deon(mw_tilt_inclination(theta_i, 2.0 * hp.alpha.x), theta_r, v.x),
        mw_longitudinal_deon(mw_tilt_inclination(theta_i, 2.0 * hp.alpha.y), theta_r, v.y),
        mw_longitudinal_deon(mw_tilt_inclination(theta_i, 2.0 * hp.alpha.z), theta_r, v.z));
    return select(m * fold, paper, hp.longitudinal == MW_LONGITUDINAL_PAPER);
}

// ---- Bravais indices, Fresnel, absorption [M03 §4.2], [SPEC] §4, §6 --------------------------

// (η', η'') at θ_d: η' = √(η² − sin²θ_d)/cos θ_d, η'' = η²/η';
// cos θ_d clamped to [MW_COS_THETA_D_MIN, 1].
fn mw_bravais_indices(eta: f32, cos_theta_d: f32) -> vec2f {
    let c = clamp(cos_theta_d, MW_COS_THETA_D_MIN, 1.0);
    let sin2 = (1.0 - c) * (1.0 + c);
    let eta_perp = sqrt(eta * eta - sin2) / c;
    return vec2f(eta_perp, eta * eta / eta_perp);
}

// One polarisation of the Fresnel reflectance at incidence angle γ (cos γ ≥ 0), index n:
// sin γ' = sin γ / n; F_s = ((cos γ − n cos γ')/(cos γ + n cos γ'))²,
// F_p = ((n cos γ − cos γ')/(n cos γ + cos γ'))²; 1 under total internal reflection
// (|sin γ'| ≥ 1) or when |denominator| < MW_FRESNEL_DEN_MIN.
fn mw_fresnel_component(n: f32, cos_g: f32, sin_g: f32, parallel: bool) -> f32 {
    let sin_t = sin_g / n;
    let cos_t = mw_safe_sqrt((1.0 - sin_t) * (1.0 + sin_t));
    var num: f32;
    var den: f32;
    if (parallel) {
        num = n * cos_g - cos_t;
        den = n * cos_g + cos_t;
    } else {
        num = cos_g - n * cos_t;
        den = cos_g + n * cos_t;
    }
    if (abs(sin_t) >= 1.0 || abs(den) < MW_FRESNEL_DEN_MIN) {
        return 1.0;
    }
    let r = num / den;
    return r * r;
}

// Unpolarised Fresnel with split indices: F(η', η'', γ) = ½[F_s(η', γ) + F_p(η'', γ)].
fn mw_fresnel(eta_perp: f32, eta_par: f32, gamma: f32) -> f32 {
    return mw_fresnel_cs(eta_perp, eta_par, max(cos(gamma), 0.0), sin(gamma));
}

// mw_fresnel from cos γ (≥ 0) and sin γ instead of γ: callers that know h = sin γ avoid
// asin, cos and sin (the bake's hot path).
fn mw_fresnel_cs(eta_perp: f32, eta_par: f32, cos_g: f32, sin_g: f32) -> f32 {
    return 0.5 * (mw_fresnel_component(eta_perp, cos_g, sin_g, false)
                + mw_fresnel_component(eta_par, cos_g, sin_g, true));
}

// 1 − F(η', η'', γ) from cos γ (≥ 0) and sin γ, without the cancellation of 1 − F near
// grazing incidence (F → 1, where f32 would keep no digits of (1 − F)²):
// 1 − F_s = 4n cos γ cos γ'/(cos γ + n cos γ')², 1 − F_p = 4n cos γ cos γ'/(n cos γ + cos γ')²
// (= 1 − r² = (1 − r)(1 + r)); 0 where mw_fresnel_component gives 1.
fn mw_fresnel_transmission_cs(eta_perp: f32, eta_par: f32, cos_g: f32, sin_g: f32) -> f32 {
    var sum = 0.0;
    for (var k = 0u; k < 2u; k += 1u) {
        let n = select(eta_perp, eta_par, k == 1u);
        let sin_t = sin_g / n;
        let cos_t = mw_safe_sqrt((1.0 - sin_t) * (1.0 + sin_t));
        let den = select(cos_g + n * cos_t, n * cos_g + cos_t, k == 1u);
        if (abs(sin_t) < 1.0 && abs(den) >= MW_FRESNEL_DEN_MIN) {
            sum += 4.0 * n * cos_g * cos_t / (den * den);
        }
    }
    return 0.5 * sum;
}

// Absorption along one internal segment:
//   chord [Z07]: T = exp(−2σ_a′ cos γ_t);  paper [M03]: T = exp(−2σ_a′(1 + cos 2γ_t))
//   (2(1 + cos 2γ) = 4cos²γ).
fn mw_transmittance(sigma_a_prime: vec3f, cos_gamma_t: f32, absorption: u32) -> vec3f {
    var path = 2.0 * cos_gamma_t;
    if (absorption == MW_ABSORB_PAPER) {
        path = 4.0 * cos_gamma_t * cos_gamma_t;
    }
    return exp(-sigma_a_prime * path);
}

// σ_a′ = σ_a / cos θ_t, cos θ_t = √(1 − sin²θ_d/η²); cos θ_d clamped to
// [MW_COS_THETA_D_MIN, 1] (at θ_d = 90° and η = 1 in f32, cos θ_t would be 0: σ_a/0).
fn mw_sigma_a_prime(sigma_a: vec3f, eta: f32, cos_theta_d: f32) -> vec3f {
    let c = clamp(cos_theta_d, MW_COS_THETA_D_MIN, 1.0);
    let sin2 = (1.0 - c) * (1.0 + c);
    return sigma_a / sqrt(1.0 - sin2 / (eta * eta));
}

// A(p, h) [M03 eq. 8], h clamped to [−1, 1], γ_i = asin h, γ_t = asin(h/η'):
//   A(0, h) = F(η', η'', γ_i);
//   A(p, h) = (1 − F(η', η'', γ_i))² F(1/η', 1/η'', γ_t)^(p−1) T(h)^p.
// Evaluated without inverse trigonometry: sin γ_i = h, cos γ_i = √(1 − h²),
// sin γ_t = h/η', cos γ_t = √(1 − h²/η'²) (the same values reference.attenuation reaches
// through asin, cos and sin); 1 − F by mw_fresnel_transmission_cs (no cancellation at
// grazing h).
fn mw_attenuation(p: u32, h: f32, eta_perp: f32, eta_par: f32, sigma_ap: vec3f,
                  absorption: u32) -> vec3f {
    let hc = clamp(h, -1.0, 1.0);
    let cos_gi = mw_safe_sqrt((1.0 - hc) * (1.0 + hc));
    let f_out = mw_fresnel_cs(eta_perp, eta_par, cos_gi, hc);
    if (p == 0u) {
        return vec3f(f_out);
    }
    let sin_gt = clamp(hc / eta_perp, -1.0, 1.0);
    let cos_gt = mw_safe_sqrt((1.0 - sin_gt) * (1.0 + sin_gt));
    let t = mw_transmittance(sigma_ap, cos_gt, absorption);
    let t_out = mw_fresnel_transmission_cs(eta_perp, eta_par, cos_gi, hc);  // 1 − f_out
    var a = t_out * t_out * t;
    if (p >= 2u) {
        let f_in = mw_fresnel_cs(1.0 / eta_perp, 1.0 / eta_par, cos_gt, sin_gt);
        for (var k = 1u; k < p; k += 1u) {
            a *= f_in * t;
        }
    }
    return a;
}

// ---- azimuthal geometry [M03 eq. 10], [SPEC] §5 ----------------------------------------------

// φ̂(p, γ) = (6pc/π − 2)γ − (8pc/π³)γ³ + pπ.
fn mw_phi_hat(p: u32, c: f32, gamma: f32) -> f32 {
    let pf = f32(p);
    return (6.0 * pf * c / MW_PI - 2.0) * gamma
         - (8.0 * pf * c / (MW_PI * MW_PI * MW_PI)) * gamma * gamma * gamma + pf * MW_PI;
}

// dφ̂/dγ = (6pc/π − 2) − (24pc/π³)γ².
fn mw_dphi_hat(p: u32, c: f32, gamma: f32) -> f32 {
    let pf = f32(p);
    return (6.0 * pf * c / MW_PI - 2.0)
         - (24.0 * pf * c / (MW_PI * MW_PI * MW_PI)) * gamma * gamma;
}

// Real roots of x³ + Px + Q = 0.
//   P ≥ 0: one root, x = −2√(P/3) sinh(⅓ asinh(3Q/(2P)·√(3/P))), P floored at CUBIC_P_MIN.
//   P < 0, r = 3Q/(2P)·√(−3/P), |P| floored at CUBIC_P_MIN:
//     |r| ≤ 1: three roots x_k = 2√(−P/3) cos(⅓ acos r − 2πk/3), k = 0, 1, 2;
//     else one root x = −sgn(Q)·2√(−P/3) cosh(⅓ acosh |r|).
fn mw_solve_depressed_cubic(P: f32, Q: f32) -> MwCubicRoots {
    var out = MwCubicRoots(vec3f(0.0), 1u);
    if (P >= 0.0) {
        let pp = max(P, MW_CUBIC_P_MIN);
        let sp = sqrt(pp / 3.0);
        out.roots.x = -2.0 * sp * mw_sinh_third_asinh(1.5 * Q / pp / sp);
        return out;
    }
    let pn = min(P, -MW_CUBIC_P_MIN);
    let sn = sqrt(-pn / 3.0);
    let r = 1.5 * Q / pn / sn;
    if (abs(r) <= 1.0) {
        let th = mw_safe_acos(r) / 3.0;
        out.roots = 2.0 * sn * cos(vec3f(th, th - MW_TAU / 3.0, th - 2.0 * MW_TAU / 3.0));
        out.count = 3u;
        return out;
    }
    out.roots.x = -sign(Q) * 2.0 * sn * mw_cosh_third_acosh(abs(r));
    return out;
}

// All γ ∈ [−π/2, π/2] with φ̂(p, γ) ≡ |φ| (mod 2π): solves a₃γ³ + a₁γ + d = 0 with
// a₁ = 6pc/π − 2, a₃ = −8pc/π³, d = (pπ − 2π⌊p/2⌋) − |φ| (φ wrapped first); the linear root
// −d/a₁ when |a₃| < MW_CUBIC_A3_MIN; one Newton step on each root where |3a₃γ² + a₁| ≥
// MW_DPHI_MIN; valid = used slot and |γ| ≤ π/2.
fn mw_gamma_roots(p: u32, c: f32, phi: f32) -> MwGammaRoots {
    let pf = f32(p);
    let aphi = abs(mw_wrap_angle(phi));
    let a1 = 6.0 * pf * c / MW_PI - 2.0;
    let a3 = -8.0 * pf * c / (MW_PI * MW_PI * MW_PI);
    // pπ − 2π⌊p/2⌋ is exactly 0 or π in f32 (p = 0, 2 or 1).
    let d = (pf * MW_PI - MW_TAU * f32(p / 2u)) - aphi;
    var cub: MwCubicRoots;
    if (abs(a3) < MW_CUBIC_A3_MIN) {
        cub = MwCubicRoots(vec3f(-d / a1, 0.0, 0.0), 1u);
    } else {
        cub = mw_solve_depressed_cubic(a1 / a3, d / a3);
    }
    var g = cub.roots;
    let f = (a3 * g * g + a1) * g + d;
    let df = 3.0 * a3 * g * g + a1;
    let ok = abs(df) >= vec3f(MW_DPHI_MIN);
    g = g - select(vec3f(0.0), f / select(vec3f(1.0), df, ok), ok);
    let used = vec3<bool>(true, cub.count > 1u, cub.count > 1u);
    let in_range = abs(g) <= vec3f(0.5 * MW_PI);
    return MwGammaRoots(g, used & in_range);
}

// Plain N_P(p) [M03 eq. 9] = Σ_roots A(p, h) / |2 dφ/dh| = Σ A(p, sin γ) cos γ / (2|φ̂'(γ)|),
// |φ̂'| floored at MW_DPHI_MIN (never divides by cos γ: R at φ = π gives 0, not 0/0).
fn mw_azimuthal_lobe(p: u32, phi: f32, eta_perp: f32, eta_par: f32, sigma_ap: vec3f,
                     absorption: u32) -> vec3f {
    let c = mw_safe_asin(1.0 / eta_perp);
    let roots = mw_gamma_roots(p, c, phi);
    var sum = vec3f(0.0);
    for (var k = 0u; k < 3u; k += 1u) {
        if (roots.valid[k]) {
            let g = roots.gammas[k];
            let a = mw_attenuation(p, sin(g), eta_perp, eta_par, sigma_ap, absorption);
            let dph = max(abs(mw_dphi_hat(p, c, g)), MW_DPHI_MIN);
            sum += a * (max(cos(g), 0.0) / (2.0 * dph));
        }
    }
    return sum;
}

// ---- TRT caustic and glint [M03 §4.3], [SPEC] §7 --------------------------------------------

// η' < 2: γ_c = √((6pc/π − 2)/(24pc/π³)), p = 2; h_c = sin γ_c; φ_c = |wrap(φ̂(2, γ_c))|;
//         Δh = min(Δh_M, 2√(2w_c / max(|φ̂''(γ_c)|/cos²γ_c, CAUSTIC_CURVATURE_MIN))),
//         φ̂''(γ) = −(48pc/π³)γ; t = 1.
// η' ≥ 2: h_c = 0, φ_c = 0, Δh = Δh_M, t = 1 − smoothstep(2, 2 + Δη', η').
fn mw_trt_caustic(eta_perp: f32, hp: MwHairParams) -> MwCaustic {
    let c = mw_safe_asin(1.0 / eta_perp);
    if (eta_perp >= 2.0) {
        let t = 1.0 - mw_smoothstep(2.0, 2.0 + hp.caustic_fade, eta_perp);
        return MwCaustic(0.0, 0.0, hp.caustic_limit, t);
    }
    let pi3 = MW_PI * MW_PI * MW_PI;
    let a1 = 12.0 * c / MW_PI - 2.0;
    let b3 = 48.0 * c / pi3;
    let gamma_c = mw_safe_sqrt(a1 / b3);
    let cos_c = cos(gamma_c);
    let phi_c = abs(mw_wrap_angle(mw_phi_hat(2u, c, gamma_c)));
    let curv = abs((96.0 * c / pi3) * gamma_c) / (cos_c * cos_c);
    let dh_c = 2.0 * sqrt(2.0 * hp.caustic_width / max(curv, MW_CAUSTIC_CURVATURE_MIN));
    return MwCaustic(sin(gamma_c), phi_c, min(hp.caustic_limit, dh_c), 1.0);
}

// N_TRT. caustic = false: plain N_P(2). caustic = true [M03 §4.3]:
//   N_P(2)·(1 − t·g(w_c; φ − φ_c)/g(w_c; 0))·(1 − t·g(w_c; φ + φ_c)/g(w_c; 0))
//   + t·k_G·A(2, h_c)·Δh·[g(w_c; φ − φ_c) + g(w_c; φ + φ_c)],
// φ = |wrap(φ)|, Gaussian arguments wrapped to [−π, π].
fn mw_azimuthal_trt(phi: f32, eta_perp: f32, eta_par: f32, sigma_ap: vec3f, hp: MwHairParams,
                    absorption: u32, caustic: bool) -> vec3f {
    let n_p2 = mw_azimuthal_lobe(2u, phi, eta_perp, eta_par, sigma_ap, absorption);
    if (!caustic) {
        return n_p2;
    }
    let aphi = abs(mw_wrap_angle(phi));
    let cst = mw_trt_caustic(eta_perp, hp);
    let wc = hp.caustic_width;
    let ga = mw_gaussian(wc, mw_wrap_angle(aphi - cst.phi_c));
    let gb = mw_gaussian(wc, mw_wrap_angle(aphi + cst.phi_c));
    let g0 = mw_gaussian(wc, 0.0);
    let notch = (1.0 - cst.t * ga / g0) * (1.0 - cst.t * gb / g0);
    let a_c = mw_attenuation(2u, cst.h_c, eta_perp, eta_par, sigma_ap, absorption);
    return n_p2 * notch + (cst.t * hp.glint_scale * cst.delta_h * (ga + gb)) * a_c;
}

// ---- eccentricity [M03 §5.2.3], [SPEC] §8 ---------------------------------------------------

// η*₁ = 2(η − 1)a² − η + 2, η*₂ = 2(η − 1)/a² − η + 2,
// η*(φ_h) = max(½[(η*₁ + η*₂) + cos 2φ_h (η*₁ − η*₂)], MW_ETA_STAR_MIN).
fn mw_eccentric_eta(eta: f32, eccentricity: f32, phi_h: f32) -> f32 {
    let a2 = eccentricity * eccentricity;
    let e1 = 2.0 * (eta - 1.0) * a2 - eta + 2.0;
    let e2 = 2.0 * (eta - 1.0) / a2 - eta + 2.0;
    return max(0.5 * ((e1 + e2) + cos(2.0 * phi_h) * (e1 - e2)), MW_ETA_STAR_MIN);
}

// ---- all three lobes ------------------------------------------------------------------------

// N_R, N_TT, N_TRT at (φ, cos θ_d) for a round fibre (what a (cos φ, cos θ_d) LUT holds):
//   (η', η'') = mw_bravais_indices(η, cos θ_d), σ_a′ = mw_sigma_a_prime(σ_a, η, cos θ_d);
//   N_R = N_P(0) (no absorption), N_TT = N_P(1), N_TRT = mw_azimuthal_trt.
// Reference twin: reference.azimuthal_cos with phi_h = None.
fn mw_azimuthal(phi: f32, cos_theta_d: f32, hp: MwHairParams, absorption: u32,
                caustic: bool) -> MwAzimuthal {
    let bi = mw_bravais_indices(hp.eta, cos_theta_d);
    let sap = mw_sigma_a_prime(hp.sigma_a, hp.eta, cos_theta_d);
    let n_r = mw_azimuthal_lobe(0u, phi, bi.x, bi.y, vec3f(0.0), absorption).x;
    let n_tt = mw_azimuthal_lobe(1u, phi, bi.x, bi.y, sap, absorption);
    let n_trt = mw_azimuthal_trt(phi, bi.x, bi.y, sap, hp, absorption, caustic);
    return MwAzimuthal(n_r, n_tt, n_trt);
}
