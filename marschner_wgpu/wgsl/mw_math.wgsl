// requires: mw_constants.wgsl
//
// mw_math.wgsl — safe elementary functions (f32) shared by every mw_* file.
//
// Purpose: clamp arguments so that rounding just outside a domain is harmless (WGSL gives NaN
// or an indeterminate value there, and `x != x` cannot detect NaN on lavapipe), and replace
// builtins whose f32 precision is not good enough for the bake.
//
// References: [SPEC] shared/MODEL-SPEC.md §12 (numerically hard cases);
//             WGPU-NOTES "Precision": lavapipe's asin is off by 3.9e-4 and acos by 1.6e-4;
//             atan2-based forms are within 3.4e-6 absolute, but lavapipe's atan2 is only
//             2e-5 relative near 0, so asin/acos here use their own atan (mw_atan_unit).
//
// Twins in marschner_wgpu/reference.py: safe_sqrt, safe_asin, safe_acos, wrap_angle,
// smoothstep. mw_sinh_third_asinh and mw_cosh_third_acosh are the two compositions
// np.sinh(np.arcsinh(x)/3) and np.cosh(np.arccosh(x)/3) of reference.solve_depressed_cubic,
// fused: one log2 and one exp2 each instead of four transcendentals, no cancellation
// (WGSL's sinh/asinh builtins are lowered to exp/log forms that lose all relative precision
// near 0 or for negative arguments), and no x² overflow.

// √max(x, 0)
fn mw_safe_sqrt(x: f32) -> f32 {
    return sqrt(max(x, 0.0));
}

// atan t for t ∈ [0, 1]: for t > tan(π/12), atan t = π/6 + atan((t√3 − 1)/(t + √3)); then
// the odd Taylor series to u¹¹ on |u| ≤ tan(π/12) = 0.268 (truncation ≤ u¹³/13 ≈ 2e-9).
// Relative error ≈ 2e-7 everywhere, down to 0. Lavapipe's own atan/atan2 are off by up to
// 2e-5 *relative* near 0 (measured), which at grazing θ_d (c = asin(1/η') ≈ 1e-3) would be a
// 1e-4 relative error in every azimuthal lobe.
fn mw_atan_unit(t: f32) -> f32 {
    let big = t > 0.267949192431123;
    let u = select(t, (t * 1.73205080756888 - 1.0) / (t + 1.73205080756888), big);
    let u2 = u * u;
    let r = u * (1.0 + u2 * (-0.333333333333333 + u2 * (0.2 + u2 * (-0.142857142857143
                + u2 * (0.111111111111111 + u2 * -0.0909090909090909)))));
    return select(r, r + 0.523598775598299, big);
}

// atan2(y, x) for y ≥ 0, x ≥ 0 (not both 0): the first-quadrant angle, from mw_atan_unit of
// min/max (no division by 0 unless both are 0, which gives 0).
fn mw_atan2_quadrant1(y: f32, x: f32) -> f32 {
    let lo = min(y, x);
    let hi = max(y, x);
    let r = mw_atan_unit(select(lo / hi, 0.0, hi <= 0.0));
    return select(r, 0.5 * MW_PI - r, y > x);
}

// asin(clamp(x, −1, 1)) = atan2(x, √((1 − x)(1 + x))), the atan2 evaluated by
// mw_atan2_quadrant1 on |x| (relative error ≈ 2e-7; see mw_atan_unit).
fn mw_safe_asin(x: f32) -> f32 {
    let s = clamp(x, -1.0, 1.0);
    let a = abs(s);
    let r = mw_atan2_quadrant1(a, mw_safe_sqrt((1.0 - a) * (1.0 + a)));
    return select(r, -r, s < 0.0);
}

// acos(clamp(x, −1, 1)) = atan2(√((1 − x)(1 + x)), x); for x < 0, π − acos(−x).
fn mw_safe_acos(x: f32) -> f32 {
    let s = clamp(x, -1.0, 1.0);
    let a = abs(s);
    let r = mw_atan2_quadrant1(mw_safe_sqrt((1.0 - a) * (1.0 + a)), a);
    return select(r, MW_PI - r, s < 0.0);
}

// x wrapped to [−π, π]: x − 2π·round(x / 2π) (round half to even, as NumPy's np.round)
fn mw_wrap_angle(x: f32) -> f32 {
    return x - MW_TAU * round(x / MW_TAU);
}

// Hermite smoothstep: t = clamp((x − e0)/(e1 − e0), 0, 1); t²(3 − 2t)
fn mw_smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = clamp((x - e0) / (e1 - e0), 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}

// sinh(⅓ asinh x), the root of 4f³ + 3f = x (sinh 3y = 3 sinh y + 4 sinh³y):
// for a = |x|, w = (a + √(a² + 1))^(1/3) (= e^(asinh(a)/3); a + √(a² + 1) → 2a above 1e18,
// where a² would overflow), f = (w − 1/w)/2, then one Newton step on 4f³ + 3f − a, which
// removes the cancellation of w − 1/w for small a (f'(f) = 12f² + 3 ≥ 3: well conditioned).
// Branch-free: on a SIMD CPU adapter a per-lane series/log split would run both sides anyway.
fn mw_sinh_third_asinh(x: f32) -> f32 {
    let a = abs(x);
    let s = select(a + sqrt(a * a + 1.0), 2.0 * a, a > 1.0e18);
    let w = exp2(log2(s) / 3.0);
    var f = 0.5 * (w - 1.0 / w);
    f = f - ((4.0 * f * f + 3.0) * f - a) / (12.0 * f * f + 3.0);
    return select(f, -f, x < 0.0);
}

// cosh(⅓ acosh x) for x ≥ 1 (argument floored at 1), the root ≥ 1 of 4f³ − 3f = x:
// w = (x + √((x − 1)(x + 1)))^(1/3) (→ (2x)^(1/3) above 1e18), f = (w + 1/w)/2 (no
// cancellation: both terms positive).
fn mw_cosh_third_acosh(x: f32) -> f32 {
    let a = max(x, 1.0);
    let s = select(a + sqrt((a - 1.0) * (a + 1.0)), 2.0 * a, a > 1.0e18);
    let w = exp2(log2(s) / 3.0);
    return 0.5 * (w + 1.0 / w);
}
