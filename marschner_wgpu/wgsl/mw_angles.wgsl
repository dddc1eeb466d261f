// requires: mw_constants.wgsl, mw_math.wgsl
//
// mw_angles.wgsl — the Marschner angles from unit vectors, without inverse trigonometry.
//
// References: [GG2] Nguyen & Donnelly, GPU Gems 2 ch. 23 (angles from dot products);
//             [SPEC] shared/MODEL-SPEC.md §1.
//
// Definitions
//   T  unit tangent, root → tip;  L, V  unit vectors toward the light and the eye.
//   sin θ_i = L·T, sin θ_r = V·T (θ ∈ [−π/2, π/2], inclination from the normal plane).
//   φ = φ_r − φ_i, the azimuth in the normal plane: φ = 0 back-scatter, φ = π forward.
//   θ_d = (θ_r − θ_i)/2; only cos θ_d is needed.
//   φ_h = (φ_i + φ_r)/2, the half azimuth in the fibre's cross-section frame (eccentricity,
//   [M03 §5.2.3]); the frame's major axis comes from the caller (marschner_wgpu.hair.cross_section).
// Twins in marschner_wgpu/reference.py: hair_angles, cos_theta_d_from_sines, half_azimuth.

// cos θ_d = cos((θ_r − θ_i)/2) = √((1 + cos θ_i cos θ_r + sin θ_i sin θ_r)/2),
// cos θ = √(1 − sin²θ); sines clamped to [−1, 1].
fn mw_cos_theta_d_from_sines(sin_theta_i: f32, sin_theta_r: f32) -> f32 {
    let si = clamp(sin_theta_i, -1.0, 1.0);
    let sr = clamp(sin_theta_r, -1.0, 1.0);
    let ci = mw_safe_sqrt((1.0 - si) * (1.0 + si));
    let cr = mw_safe_sqrt((1.0 - sr) * (1.0 + sr));
    return mw_safe_sqrt(0.5 * (1.0 + ci * cr + si * sr));
}

// (sin θ_i, sin θ_r, cos φ, cos θ_d) from unit L, V, T:
//   L⊥ = L − (L·T)T, V⊥ = V − (V·T)T,
//   cos φ = clamp((L⊥·V⊥) / √(|L⊥|²|V⊥|² + MW_EPS_COS_PHI), −1, 1)
// (T ∥ L or T ∥ V gives cos φ = 0, not 0/0).
fn mw_hair_angles(light: vec3f, view: vec3f, tangent: vec3f) -> vec4f {
    let sin_i = clamp(dot(light, tangent), -1.0, 1.0);
    let sin_r = clamp(dot(view, tangent), -1.0, 1.0);
    let lp = light - sin_i * tangent;
    let vp = view - sin_r * tangent;
    let den2 = dot(lp, lp) * dot(vp, vp);
    let cos_phi = clamp(dot(lp, vp) * inverseSqrt(den2 + MW_EPS_COS_PHI), -1.0, 1.0);
    return vec4f(sin_i, sin_r, cos_phi, mw_cos_theta_d_from_sines(sin_i, sin_r));
}

// φ_h = (φ_i + φ_r)/2 (mod π) in the cross-section frame of major axis `axis` [M03 §5.2.3]:
//   â = axis − (axis·T)T normalised, b̂ = T × â, (x, y) = (L·â, L·b̂) for L, likewise for V,
//   φ_i = atan2(y_L, x_L), φ_r = atan2(y_V, x_V);
//   φ_i + φ_r ≡ atan2(y_L x_V + x_L y_V, x_L x_V − y_L y_V) (mod 2π), so φ_h = ½ atan2(…)
//   ∈ [−π/2, π/2] is (φ_i + φ_r)/2 up to a multiple of π, which η*(φ_h) cannot see (it
//   depends on cos 2φ_h only); one atan2 and no wrap-around ambiguity. The sum of squares of the two atan2
//   arguments is |L⊥|²|V⊥|²|â|⁴; where it is ≤ MW_EPS_COS_PHI (T ∥ L, T ∥ V, or axis ∥ T)
//   the azimuths are undefined and φ_h = 0.
fn mw_half_azimuth(light: vec3f, view: vec3f, tangent: vec3f, axis: vec3f) -> f32 {
    let a = axis - dot(axis, tangent) * tangent;
    let ahat = a * inverseSqrt(max(dot(a, a), 1.0e-30));
    let bhat = cross(tangent, ahat);
    let xl = dot(light, ahat);
    let yl = dot(light, bhat);
    let xv = dot(view, ahat);
    let yv = dot(view, bhat);
    let s = yl * xv + xl * yv;
    let c = xl * xv - yl * yv;
    return select(0.0, 0.5 * atan2(s, c), s * s + c * c > MW_EPS_COS_PHI);
}
