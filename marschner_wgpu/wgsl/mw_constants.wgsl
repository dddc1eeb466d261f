// requires:
//
// mw_constants.wgsl — the constants and numerical guards of the Marschner hair model.
//
// Purpose: one place for every `const` the mw_* library uses. The guards are the values of
// `marschner_wgpu.reference.GUARDS`, one `MW_<NAME>` each, with the same meaning and the same
// use as in the float64 reference; `tests/test_wgsl_functions.py` parses this file and asserts
// that each equals its Python twin and that none is missing.
//
// References: [M03] Marschner et al., "Light Scattering from Human Hair Fibers", SIGGRAPH 2003.
//             [D11] d'Eon et al., "An Energy-Conserving Hair Reflectance Model", EGSR 2011.
//             [AS]  Abramowitz & Stegun, Handbook of Mathematical Functions, 9.8.1–9.8.2.
//             [SPEC] shared/MODEL-SPEC.md (the project's physics contract).
//
// Symbols
//   MW_PI, MW_TAU           π and 2π (f32-rounded)
//   MW_ABSORB_CHORD     absorption mode 0: T = exp(−2σ_a′ cos γ_t)         [Z07]
//   MW_ABSORB_PAPER     absorption mode 1: T = exp(−2σ_a′ (1 + cos 2γ_t))  [M03]
//   MW_LONGITUDINAL_ENERGY_CONSERVING  longitudinal mode 0: [D11]'s M, S ∝ 1/cos θ_d
//   MW_LONGITUDINAL_PAPER              longitudinal mode 1: [M03]'s Gaussian over θ_h,
//                                      S ∝ 1/cos²θ_d (MarschnerParams.longitudinal; the
//                                      codes are the indices of vocabulary.LONGITUDINAL_MODES)
//   MW_<GUARD>              see reference.py for the reason behind each value.
//   MW_PRIMITIVE_RESTART    the hair index buffers' strip restart index (0xFFFFFFFF)
//   MW_MAX_LIGHTS           lights a scene may have: the size of the light arrays of
//                           mw_hair_shading.wgsl (MwLights) and mw_shadow.wgsl (MwShadows)

const MW_PI: f32 = 3.14159265358979;
const MW_TAU: f32 = 6.28318530717959;
// 1/√(2π): normalisation of the unit-area Gaussian g(β; x).
const MW_INV_SQRT_TAU: f32 = 0.398942280401433;

const MW_ABSORB_CHORD: u32 = 0u;
const MW_ABSORB_PAPER: u32 = 1u;

const MW_LONGITUDINAL_ENERGY_CONSERVING: u32 = 0u;
const MW_LONGITUDINAL_PAPER: u32 = 1u;

// Lights a scene may have; the size of MwLights.lights and MwShadows.lights, so the hair pass
// indexes both with one light index. Declared once, here; Python reads it with
// marschner_wgpu.wgsl.layout.const_value("MW_MAX_LIGHTS", ...) (gpu.structs.MAX_LIGHTS).
const MW_MAX_LIGHTS: u32 = 8u;
// The line-strip restart index between strands of the hair index buffers
// (marschner_wgpu.hair.model.PRIMITIVE_RESTART): the passes that pull indices from storage.
const MW_PRIMITIVE_RESTART: u32 = 0xFFFFFFFFu;

// ---- numerical guards (reference.GUARDS) ---------------------------------------------------
// Floor on cos θ_d inside the Bravais indices (η' ≤ ≈1.2e3, c ≥ 8e-4) and σ_a′ (≤ 1e3 σ_a).
const MW_COS_THETA_D_MIN: f32 = 1.0e-3;
// Floor on cos²θ_d in S = Σ M N / cos²θ_d.
const MW_COS2_THETA_D_MIN: f32 = 1.0e-2;
// Clamp on S.
const MW_S_MAX: f32 = 1.0e3;
// ε in cos φ = (L⊥·V⊥) / √(|L⊥|²|V⊥|² + ε).
const MW_EPS_COS_PHI: f32 = 1.0e-10;
// Floor on |dφ̂/dγ| in N_p = Σ A cos γ / (2|dφ̂/dγ|) (bounds a root at 1/(2·1e-4) = 5000);
// also the threshold below which the Newton polish step is skipped.
const MW_DPHI_MIN: f32 = 1.0e-4;
// Smallest |P| in the closed-form depressed-cubic solution.
const MW_CUBIC_P_MIN: f32 = 1.0e-6;
// Below this |a₃| the cubic φ̂ is solved as the linear φ̂.
const MW_CUBIC_A3_MIN: f32 = 1.0e-7;
// Floor on |φ̂''|/cos²γ_c in the caustic width Δh.
const MW_CAUSTIC_CURVATURE_MIN: f32 = 1.0e-6;
// Fresnel denominators below this give reflectance 1.
const MW_FRESNEL_DEN_MIN: f32 = 1.0e-12;
// Floor on the eccentric index η*.
const MW_ETA_STAR_MIN: f32 = 1.05;
// Largest value stored in a LUT texel (f16's largest finite value).
const MW_LUT_VALUE_MAX: f32 = 65504.0;
// Floor on the variance v of [D11]'s M (1/v ≤ 1e5; below every v MarschnerParams allows).
const MW_DEON_V_MIN: f32 = 1.0e-5;
// Branch point of mw_i0_scaled: [AS] 9.8.1 for x ≤ 3.75, 9.8.2 above.
const MW_I0_SERIES_MAX: f32 = 3.75;
