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
//             atan2-based forms are within 3.4e-6.
//
// Twins in marschner_wgpu/reference.py: safe_sqrt, safe_asin, safe_acos, wrap_angle,
// smoothstep. The hyperbolic helpers (mw_sinh, mw_asinh, mw_cosh, mw_acosh) stand for NumPy's
// np.sinh / np.arcsinh / np.cosh / np.arccosh inside reference.solve_depressed_cubic: the
// WGSL builtins are lowered to exp/log forms that lose all relative precision near 0 (sinh)
// or cancel for negative arguments (asinh), so each has a short series near 0 and a
// log(2|x|) form where x² would overflow.

// √max(x, 0)
fn mw_safe_sqrt(x: f32) -> f32 {
    return sqrt(max(x, 0.0));
}

// asin(clamp(x, −1, 1)) = atan2(x, √((1 − x)(1 + x)))
fn mw_safe_asin(x: f32) -> f32 {
    let s = clamp(x, -1.0, 1.0);
    return atan2(s, mw_safe_sqrt((1.0 - s) * (1.0 + s)));
}

// acos(clamp(x, −1, 1)) = atan2(√((1 − x)(1 + x)), x)
fn mw_safe_acos(x: f32) -> f32 {
    let s = clamp(x, -1.0, 1.0);
    return atan2(mw_safe_sqrt((1.0 - s) * (1.0 + s)), s);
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

// sinh x: x(1 + x²/6 + x⁴/120 + x⁶/5040) for |x| < 0.1 (truncation < 1e-12 relative),
// else (eˣ − e⁻ˣ)/2; |x| clamped to 80 (eˣ finite in f32).
fn mw_sinh(x: f32) -> f32 {
    let y = clamp(x, -80.0, 80.0);
    if (abs(y) < 0.1) {
        let y2 = y * y;
        return y * (1.0 + y2 / 6.0 * (1.0 + y2 / 20.0 * (1.0 + y2 / 42.0)));
    }
    return 0.5 * (exp(y) - exp(-y));
}

// cosh x = (eˣ + e⁻ˣ)/2, |x| clamped to 80.
fn mw_cosh(x: f32) -> f32 {
    let y = clamp(x, -80.0, 80.0);
    return 0.5 * (exp(y) + exp(-y));
}

// asinh x = sgn(x)·ln(|x| + √(x² + 1)); series x(1 − x²/6 + 3x⁴/40 − 5x⁶/112) for |x| < 0.1;
// sgn(x)·(ln|x| + ln 2) for |x| > 1e18 (x² would overflow).
fn mw_asinh(x: f32) -> f32 {
    let a = abs(x);
    if (a < 0.1) {
        let x2 = x * x;
        return x * (1.0 - x2 / 6.0 * (1.0 - x2 * 0.45 * (1.0 - x2 * (25.0 / 42.0))));
    }
    var r: f32;
    if (a > 1.0e18) {
        r = log(a) + 0.693147180559945;
    } else {
        r = log(a + sqrt(a * a + 1.0));
    }
    return select(r, -r, x < 0.0);
}

// acosh x = ln(x + √((x − 1)(x + 1))) for x ≥ 1 (argument floored at 1);
// ln x + ln 2 for x > 1e18.
fn mw_acosh(x: f32) -> f32 {
    let a = max(x, 1.0);
    if (a > 1.0e18) {
        return log(a) + 0.693147180559945;
    }
    return log(a + sqrt((a - 1.0) * (a + 1.0)));
}
