"""WGSL library functions (wgsl/mw_*.wgsl) against their float64 twins in reference.py.

Each test runs a small probe compute shader that evaluates one WGSL function over a grid that
includes the edges (θ = ±π/2, φ = 0 and ±π, cos θ_d = 0 and 1, η' near 2, the caustic, the
TT support edge) and compares it with the NumPy function evaluated at the same float32
inputs. Every tolerance is named and its reason is written beside it. Points where f32 cannot
decide a discrete branch the same way as f64 (a root count on the double-root boundary, a
validity flip at |γ| = π/2) are excluded only where a test says so, and counted.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from support.probe import F32_EPS, assert_close, cols, f64, probe
from support.probe import hair_params_wgsl as _hair_params_wgsl

from marschner_wgpu import MarschnerParams, wgsl
from marschner_wgpu import reference as ref

pytestmark = pytest.mark.gpu

#: mw_safe_asin/acos use their own atan (lavapipe's is 2e-5 relative near 0): ≈ 2 ulp of
#: the result, and at most 1 ulp(π) = 2.4e-7 absolute.
ASIN_ATOL = 3e-7
ASIN_RTOL = 3e-7

# --- constants -------------------------------------------------------------------------------

def test_every_guard_is_in_mw_constants_with_the_python_value():
    text = wgsl.read("mw_constants.wgsl")
    found = {m.group(1): m.group(2) for m in
             re.finditer(r"^const MW_(\w+)\s*:\s*f32\s*=\s*([-+0-9.eE]+)\s*;", text, re.M)}
    missing = sorted(set(ref.GUARDS) - set(found))
    assert not missing, f"mw_constants.wgsl lacks const MW_<NAME>: f32 for {missing}"
    for name, value in ref.GUARDS.items():
        assert float(found[name]) == value, f"MW_{name} = {found[name]}, reference {value!r}"


def test_guards_arrive_in_the_shader_as_their_f32_values():
    names = sorted(ref.GUARDS)
    body = "\n".join(f"o[{i // 4}][{i % 4}] = MW_{n};" for i, n in enumerate(names))
    out = probe(body, cols([0.0]), k=-(-len(names) // 4), requires="mw_constants.wgsl")
    got = out.reshape(-1)[:len(names)]
    want = np.array([ref.GUARDS[n] for n in names], dtype=np.float32)
    assert np.array_equal(got.astype(np.float32), want)


# --- mw_math.wgsl ----------------------------------------------------------------------------

X_UNIT = np.concatenate([np.linspace(-1.0, 1.0, 401), [-1.0000001, 1.0000001, -1.5, 1.5,
                                                       0.9999999, -0.9999999, 1e-8]])


def test_safe_sqrt_asin_acos():
    x = f64(X_UNIT)
    out = probe("o[0] = vec4f(mw_safe_sqrt(a.x), mw_safe_asin(a.x), mw_safe_acos(a.x), 0.0);",
                cols(x), requires="mw_math.wgsl")[:, 0]
    assert_close("safe_sqrt", out[:, 0], ref.safe_sqrt(x), 0.0, 2 * F32_EPS)  # one rounding
    assert_close("safe_asin", out[:, 1], ref.safe_asin(x), ASIN_ATOL, ASIN_RTOL)
    assert_close("safe_acos", out[:, 2], ref.safe_acos(x), ASIN_ATOL, ASIN_RTOL)


def test_wrap_angle_and_smoothstep():
    x = f64(np.concatenate([np.linspace(-20, 20, 801), [0.0, math.pi, -math.pi, 3 * math.pi]]))
    out = probe("o[0] = vec4f(mw_wrap_angle(a.x), mw_smoothstep(2.0, 2.3, a.x), 0.0, 0.0);",
                cols(x), requires="mw_math.wgsl")[:, 0]
    w = ref.wrap_angle(x)
    # ±π are the same angle: f32 π rounds up, so x/2π lands on the other side of ½. Compare
    # modulo 2π; f32 rounding of x and 2π·round(x/2π) gives ≈ 4 ulp(20).
    d = ref.wrap_angle(out[:, 0] - w)
    assert_close("wrap_angle (mod 2π)", d, 0.0, 1e-5)
    assert np.all(np.abs(out[:, 0]) <= math.pi + 1e-6)
    assert_close("smoothstep", out[:, 1], ref.smoothstep(2.0, 2.3, x), 1e-6)  # f32 rounding


def test_fused_hyperbolic_helpers_match_numpy():
    mag = np.concatenate([[0.0], np.logspace(-10, 15, 251)])
    x = f64(np.concatenate([mag, -mag]))
    xc = f64(np.concatenate([[0.5, 1.0, 1.0000001], 1.0 + np.logspace(-7, 15, 221)]))
    n = max(x.size, xc.size)
    xa = np.resize(x, n)
    xb = np.resize(xc, n)
    out = probe("o[0] = vec4f(mw_sinh_third_asinh(a.x), mw_cosh_third_acosh(a.y), 0.0, 0.0);",
                cols(xa, xb), requires="mw_math.wgsl")[:, 0]
    want_s = np.sinh(np.arcsinh(xa) / 3.0)
    want_c = np.cosh(np.arccosh(np.maximum(xb, 1.0)) / 3.0)
    # log2/exp2 in f32 (≈ 2 ulp each) amplified by ⅓·|s|·ulp(log2 s); the Newton step makes
    # sinh's error relative everywhere, down to 0.
    assert_close("sinh(asinh(x)/3)", out[:, 0], want_s, 1e-30, 1e-5)
    assert_close("cosh(acosh(x)/3)", out[:, 1], want_c, 0.0, 1e-5)


# --- mw_angles.wgsl --------------------------------------------------------------------------

def test_cos_theta_d_from_sines():
    s = np.concatenate([np.linspace(-1, 1, 41), [-0.9999, 0.9999]])
    si, sr = (f64(v.ravel()) for v in np.meshgrid(s, s))
    out = probe("o[0] = vec4f(mw_cos_theta_d_from_sines(a.x, a.y));", cols(si, sr),
                requires="mw_angles.wgsl")[:, 0, 0]
    want = ref.cos_theta_d_from_sines(si, sr)
    # 1 + cos cos + sin sin cancels to ≈ 0 at θ_d → 90°; its f32 rounding (≤ 4e-7 absolute)
    # goes through √: |Δ| ≤ √(c² + 4e-7) − c, plus 2e-6 for the rest of the roundings.
    tol = np.sqrt(want**2 + 4e-7) - want + 2e-6
    assert_close("cos_theta_d_from_sines", out, want, tol)


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def test_hair_angles_generic_and_degenerate():
    rng = np.random.default_rng(20030801)
    L, V, T = (_unit(rng.normal(size=(400, 3))) for _ in range(3))
    # degenerate: T ∥ L, T ∥ V, T antiparallel, L = V, L = −V (spec §12 case 2)
    t = _unit(np.array([[0.3, -0.5, 0.8]]))
    o = _unit(np.array([[0.6, 0.7, -0.1]]))
    dL = np.concatenate([t, o, -t, o, o])
    dV = np.concatenate([o, t, o, o, -o])
    dT = np.repeat(t, 5, axis=0)
    for name, (l_, v_, t_), atol in (
            # generic: f32 dot products and one inverseSqrt, ≈ 8 roundings
            ("generic", (L, V, T), 5e-6),
            # degenerate: |L⊥| is f32 cancellation noise (≈ 1e-7) and cos φ ≈ noise/√ε ≈ 1e-3
            ("degenerate", (dL, dV, dT), 3e-3)):
        l_, v_, t_ = f64(l_), f64(v_), f64(t_)
        pad = np.zeros((l_.shape[0], 1))
        out = probe("o[0] = mw_hair_angles(a.xyz, b.xyz, c.xyz);", np.hstack([l_, pad]),
                    np.hstack([v_, pad]), np.hstack([t_, pad]), requires="mw_angles.wgsl")
        assert_close(f"hair_angles {name}", out[:, 0], ref.hair_angles(l_, v_, t_), atol)


# --- mw_marschner.wgsl: longitudinal ---------------------------------------------------------

def _exp_rtol(u):
    """Relative error of exp(−u) in f32: the argument u carries ≈ 4 roundings (each ≤ ε·u)
    plus the input's, and exp(−u) turns an absolute error δu into a relative one."""
    return 1e-6 * (4.0 + 4.0 * np.abs(u))


def test_gaussian():
    beta = f64(np.radians([0.25, 0.5, 2.5, 5.0, 10.0, 45.0]))
    x = f64(np.linspace(-math.pi, math.pi, 121))
    bb, xx = (v.ravel() for v in np.meshgrid(beta, x))
    out = probe("o[0] = vec4f(mw_gaussian(a.x, a.y));", cols(bb, xx))[:, 0, 0]
    want = ref.gaussian(bb, xx)
    assert_close("gaussian", out, want, 1e-37, _exp_rtol(xx * xx / (2 * bb * bb)))


#: mw_i0_scaled: a Horner polynomial in f32 (≤ 8 roundings) times exp(−x) or over √x (≤ 2
#: ulp each); measured 2.8e-7 against the float64 twin.
I0_RTOL = 1e-6
#: Values of [D11]'s M that f32 cannot hold: exp(−2 sin²/v) flushes to 0 below ≈ 1.2e-38,
#: times the prefactor 1/(v(1 − e^(−2/v))) ≤ 1/DEON_V_MIN = 1e5.
DEON_ATOL = 1e-32


def _deon_rtol(u, v):
    """Relative error of mw_longitudinal_deon: exp(−u), u = 2 sin²((θ_i + θ_r)/2)/v, as
    ``_exp_rtol``, plus the f32 rounding of the angles themselves (≈ 2.4e-7 rad, the tilt's
    θ − 2α included), which moves u by |∂u/∂θ|·δθ ≤ √(2u/v)·δθ; and the I₀ factor (I0_RTOL)."""
    return _exp_rtol(u) + 2.4e-7 * np.sqrt(2.0 * np.abs(u) / v) + I0_RTOL


def test_i0_scaled_including_its_branch_point():
    e = ref.I0_SERIES_MAX
    x = f64(np.concatenate([[0.0, 1e-8, 1e-3, 0.5, np.nextafter(np.float32(e), 0), e,
                             np.nextafter(np.float32(e), 9), 1e5, 1e6, 1e30, -1.0],
                            np.logspace(-4, 6, 301)]))
    out = probe("o[0] = vec4f(mw_i0_scaled(a.x));", cols(x))[:, 0, 0]
    assert_close("i0_scaled", out, ref.i0_scaled(x), 0.0, I0_RTOL)
    # the guard's edge: the two sides of MW_I0_SERIES_MAX agree to f32 rounding (no step)
    i = int(np.flatnonzero(x == e)[0])
    assert abs(out[i - 1] / out[i + 1] - 1.0) < 4 * F32_EPS


def test_tilt_inclination_reflects_at_the_poles():
    th = f64(np.concatenate([np.linspace(-math.pi / 2, math.pi / 2, 61), [0.0]]))
    sh = f64(np.radians([-60.0, -22.5, -15.0, 0.0, 7.5, 22.5, 60.0]))
    tt, ss = (v.ravel() for v in np.meshgrid(th, sh))
    out = probe("o[0] = vec4f(mw_tilt_inclination(a.x, a.y));", cols(tt, ss))[:, 0, 0]
    # one subtraction and at most one π − t: ≤ 2 ulp(π)
    assert_close("tilt_inclination", out, ref.tilt_inclination(tt, ss), 5e-7)


@pytest.mark.parametrize("beta_deg", [0.25, 0.5, 2.5, 7.5, 15.0, 90.0])
def test_longitudinal_deon(beta_deg):
    th = f64(np.concatenate([np.linspace(-math.pi / 2, math.pi / 2, 61), [0.0, 1.5, -1.55]]))
    ti, tr = (v.ravel() for v in np.meshgrid(th, th))
    v = float(f64((2 * math.radians(beta_deg)) ** 2))
    out = probe("o[0] = vec4f(mw_longitudinal_deon(a.x, a.y, a.z));",
                cols(ti, tr, v))[:, 0, 0]
    want = ref.longitudinal_deon(ti, tr, v)
    u = 2.0 * np.sin(0.5 * (ti + tr)) ** 2 / v
    assert_close(f"longitudinal_deon β={beta_deg}°", out, want, DEON_ATOL, _deon_rtol(u, v))
    # the peak 1/(v(1 − e^(−2/v))) at grazing: ≤ 1.3e4 for β_TT = 0.25°, inside f16's range
    assert out.max() <= 1.0 / (v * -math.expm1(-2.0 / v)) * (1 + 1e-5) < 65504


def test_longitudinal_deon_v_floor_at_its_edge():
    """MW_DEON_V_MIN: below it the function is its value at the floor, finite; above it the
    formula's own (the same guard as reference.DEON_V_MIN)."""
    th = f64(np.radians([0.0, 45.0, 89.9, 90.0, -30.0]))
    vmin = ref.DEON_V_MIN
    vs = f64([0.0, 1e-30, 0.5 * vmin, vmin, 2 * vmin])
    tt, vv = (x.ravel() for x in np.meshgrid(th, vs))
    out = probe("o[0] = vec4f(mw_longitudinal_deon(a.x, -a.x, a.y));",
                cols(tt, vv))[:, 0, 0].reshape(vs.size, th.size)
    assert np.isfinite(out).all() and out.max() <= 1.0 / vmin * (1 + 1e-5)
    for k in range(3):
        np.testing.assert_array_equal(out[k], out[3])
    want = ref.longitudinal_deon(th, -th, vs[:, None])
    assert_close("longitudinal_deon at the v floor", out, want, DEON_ATOL, 4e-6)


@pytest.mark.parametrize("mode", ["energy_conserving", "paper"])
@pytest.mark.parametrize("beta_r", [0.5, 5.0, 10.0])
def test_longitudinal(beta_r, mode):
    p = MarschnerParams(beta_r_deg=beta_r, alpha_r_deg=-10.0 if beta_r < 10 else -5.0,
                        longitudinal=mode)
    th = f64(np.concatenate([np.linspace(-math.pi / 2, math.pi / 2, 61), [0.0]]))
    ti, tr = (v.ravel() for v in np.meshgrid(th, th))
    out = probe(f"let hp = {_hair_params_wgsl(p)};\n"
                "o[0] = vec4f(mw_longitudinal(a.x, a.y, hp), 0.0);", cols(ti, tr))[:, 0, :3]
    want = ref.longitudinal(ti, tr, p)
    if mode == "paper":
        th_h = 0.5 * (ti + tr)[:, None]
        u = (th_h - np.array(p.alphas_rad)) ** 2 / (2 * np.array(p.betas_rad) ** 2)
        assert_close("longitudinal paper", out, want, 1e-37, _exp_rtol(u))
        return
    v = np.array(p.variances)
    tilted = ref.tilt_inclination(ti[:, None], 2 * np.array(p.alphas_rad))
    u = 2.0 * np.sin(0.5 * (tilted + tr[:, None])) ** 2 / v
    # + the cos θ_d fold: cos and √ in f32 (≈ 3 ulp)
    assert_close("longitudinal energy_conserving", out, want, DEON_ATOL,
                 _deon_rtol(u, v) + 4 * F32_EPS)


# --- Bravais, Fresnel, absorption ------------------------------------------------------------

COS_D = f64([0.0, 1e-4, 1e-3, 0.01, 0.05, 0.3, 0.5, 0.5432, 0.6838, 0.7, 0.9, 0.999, 1.0])


def test_bravais_indices_and_sigma_a_prime():
    eta = f64([1.05, 1.55, 3.0])
    ee, cc = (v.ravel() for v in np.meshgrid(eta, COS_D))
    out = probe("o[0] = vec4f(mw_bravais_indices(a.x, a.y), "
                "mw_sigma_a_prime(vec3f(0.2, 1.37, 1e4), a.x, a.y).xy);", cols(ee, cc))[:, 0]
    bi = ref.bravais_indices(ee, cc)
    sap = ref.sigma_a_prime(np.array([0.2, 1.37]), ee[:, None], cc[:, None])
    # a handful of roundings in √(η² − sin²θ_d)/cos θ_d and in cos θ_t
    assert_close("bravais eta_perp", out[:, 0], bi[..., 0], 0.0, 4e-6)
    assert_close("bravais eta_par", out[:, 1], bi[..., 1], 0.0, 4e-6)
    assert_close("sigma_a_prime", out[:, 2:4], sap, 0.0, 4e-6)


def test_fresnel_including_total_internal_reflection():
    cos_d = f64([1.0, 0.6838, 0.5432, 0.2, 1e-3])
    bi = ref.bravais_indices(1.55, cos_d)
    pairs = np.concatenate([bi, 1.0 / bi, [[1.0, 1.0]]])  # η'' < 1 above 57.2°, and n = 1
    gam = f64(np.concatenate([np.linspace(-math.pi / 2, math.pi / 2, 181), [0.0]]))
    pp, gg = np.meshgrid(np.arange(len(pairs)), gam)
    ep, epp = f64(pairs[pp.ravel(), 0]), f64(pairs[pp.ravel(), 1])
    gg = gg.ravel()
    out = probe("o[0] = vec4f(mw_fresnel(a.x, a.y, a.z));", cols(ep, epp, gg))[:, 0, 0]
    want = ref.fresnel(ep, epp, gg)
    # Away from the critical angle a few roundings (3e-6). At the critical angle F has a
    # √-shaped edge (cos γ' = √(1 − sin²γ/n²) → 0), so f32's ε in sin γ/n becomes ≈ √ε there.
    sin_t = np.maximum(np.abs(np.sin(gg) / ep), np.abs(np.sin(gg) / epp))
    near_critical = np.abs(sin_t - 1.0) < 1e-3
    assert near_critical.sum() < 0.02 * near_critical.size
    assert_close("fresnel", out, want, np.where(near_critical, 1e-3, 3e-6))


@pytest.mark.parametrize("absorption", ["chord", "paper"])
def test_transmittance(absorption):
    sig = f64([0.0, 0.2, 1.37, 50.0])
    cg = f64(np.linspace(0.0, 1.0, 51))
    ss, cc = (v.ravel() for v in np.meshgrid(sig, cg))
    mode = 0 if absorption == "chord" else 1
    out = probe(f"o[0] = vec4f(mw_transmittance(vec3f(a.x), a.y, {mode}u), 0.0);",
                cols(ss, cc))[:, 0, 0]
    want = ref.transmittance(ss, cc, absorption)
    path = 2 * cc if absorption == "chord" else 4 * cc * cc
    assert_close("transmittance", out, want, 1e-37, _exp_rtol(ss * path))


@pytest.mark.parametrize("absorption", ["chord", "paper"])
@pytest.mark.parametrize("p", [0, 1, 2])
def test_attenuation(p, absorption):
    cos_d = f64([1.0, 0.6838, 0.3, 1e-3])
    bi = ref.bravais_indices(1.55, cos_d)
    h = f64(np.concatenate([np.linspace(-1, 1, 101), [-0.9999999, 0.9999999]]))
    sig = np.array([0.0, 0.2, 1.37])
    ii, hh = np.meshgrid(np.arange(len(cos_d)), h)
    ii, hh = ii.ravel(), hh.ravel()
    ep, epp = f64(bi[ii, 0]), f64(bi[ii, 1])
    sap = f64(ref.sigma_a_prime(sig, 1.55, cos_d[ii][:, None]))
    mode = 0 if absorption == "chord" else 1
    out = probe(f"o[0] = vec4f(mw_attenuation({p}u, a.x, a.y, a.z, b.xyz, {mode}u), 0.0);",
                cols(hh, ep, epp), np.hstack([sap, np.zeros((sap.shape[0], 1))]))[:, 0, :3]
    want = ref.attenuation(p, hh[:, None], ep[:, None], epp[:, None], sap, absorption)
    # Fresnel ratios and (1 − F)² in f32 (≈ 1e-6 absolute) plus the exp's relative error;
    # WGSL reaches cos γ as √(1 − h²) where the reference uses cos(asin h): same value.
    assert_close(f"attenuation p={p}", out, want, 2e-6, 1e-5)


# --- roots ---------------------------------------------------------------------------------

def test_phi_hat_and_dphi_hat():
    c = f64([8e-4, 0.2, 0.5236, 0.7])
    g = f64(np.linspace(-math.pi / 2, math.pi / 2, 41))
    cc, gg = (v.ravel() for v in np.meshgrid(c, g))
    out = probe("o[0] = vec4f(mw_phi_hat(1u, a.x, a.y), mw_phi_hat(2u, a.x, a.y), "
                "mw_dphi_hat(1u, a.x, a.y), mw_dphi_hat(2u, a.x, a.y));", cols(cc, gg))[:, 0]
    want = np.stack([ref.phi_hat(1, cc, gg), ref.phi_hat(2, cc, gg), ref.dphi_hat(1, cc, gg),
                     ref.dphi_hat(2, cc, gg)], -1)
    assert_close("phi_hat / dphi_hat", out, want, 4e-6)  # ≈ 8 roundings of terms ≤ 2π


def test_solve_depressed_cubic():
    mags = [0.0, 1e-8, 1e-6, 1e-3, 0.1, 1.0, 3.0, 100.0, 1e4]
    P = f64([s * m for m in mags for s in (1, -1)])
    Q = f64([s * m for m in [0.0, 1e-6, 0.01, 1.0, 2.0, 1e3, 1e5] for s in (1, -1)])
    pp, qq = (v.ravel() for v in np.meshgrid(P, Q))
    out = probe("let r = mw_solve_depressed_cubic(a.x, a.y);\n"
                "o[0] = vec4f(r.roots, f32(r.count));", cols(pp, qq))[:, 0]
    roots, count = ref.solve_depressed_cubic(pp, qq)
    # The count flips where f32 and f64 see the discriminant's sign differently: only on the
    # double-root boundary |r| = |3Q/(2P)·√(−3/P)| ≈ 1, excluded here and counted.
    pn = np.minimum(pp, -ref.CUBIC_P_MIN)
    r = np.abs(1.5 * qq / pn / np.sqrt(-pn / 3.0))
    boundary = (pp < 0) & (np.abs(r - 1.0) < 1e-4)
    assert boundary.sum() <= 2
    keep = ~boundary
    assert np.array_equal(out[keep, 3], count[keep])
    # Roots scale with s = max(√|P|, |Q|^(1/3), |x|); f32 closed forms are good to ≈ 1e-5·s
    # (cos/acos in the three-root form, log2/exp2 in the hyperbolic ones).
    scale = np.maximum(np.maximum(np.sqrt(np.abs(pp)), np.cbrt(np.abs(qq))), np.abs(roots).max(-1))
    scale = np.maximum(scale, 1e-3)
    assert_close("depressed cubic roots", out[keep, :3], roots[keep], 1e-5 * scale[keep, None])


def _root_grid():
    cos_d = COS_D
    bi = ref.bravais_indices(1.55, cos_d)
    phi = np.concatenate([np.linspace(0, math.pi, 91), [-math.pi, -1.0, 1e-4]])
    ii, ff = np.meshgrid(np.arange(len(cos_d)), phi)
    ep = f64(bi[ii.ravel(), 0])
    epp = f64(bi[ii.ravel(), 1])
    return ep, epp, f64(ff.ravel())


@pytest.mark.parametrize("p", [0, 1, 2])
def test_gamma_roots(p):
    ep, _, phi = _root_grid()
    c = f64(ref.safe_asin(1.0 / ep))
    out = probe(f"let r = mw_gamma_roots({p}u, a.x, a.y);\n"
                "o[0] = vec4f(r.gammas, 0.0);\n"
                "o[1] = vec4f(select(vec3f(0.0), vec3f(1.0), r.valid), 0.0);",
                cols(c, phi), k=2)
    gam, valid = ref.gamma_roots(p, c, phi)
    got_g, got_v = out[:, 0, :3], out[:, 1, :3] > 0.5
    # Validity may flip only where a root sits on |γ| = π/2 (the TT support edge; for R the
    # grid's φ = ±π rows, 2 of 94) within f32 rounding: excluded and counted.
    edge = (np.abs(np.abs(gam) - math.pi / 2) < 1e-4) & (valid | got_v)
    assert edge.any(-1).sum() <= 0.03 * edge.shape[0]
    assert np.array_equal(got_v[~edge], valid[~edge])
    both = valid & got_v
    # One Newton step leaves ≈ 2 ulp; near a double root (|φ̂'| small: the TRT caustic) the
    # root moves as √(δφ / |φ̂''|), so there the tolerance is √(4e-7) ≈ 6e-4.
    dphi = np.abs(ref.dphi_hat(p, c[:, None], gam))
    tol = np.where(dphi < 0.05, 1e-3, 5e-6)
    assert_close(f"gamma_roots p={p}", np.where(both, got_g, 0), np.where(both, gam, 0), tol)


def _lobe_tolerance(p, phi, ep, want):
    """N_p in f32: ≈ 40 roundings through c = asin(1/η'), the cubic, one Newton step, Fresnel
    and exp — 3e-5 relative away from singular points, plus 1e-7 absolute for lobes that
    vanish. At the plain-TRT caustic (|φ − φ_c| < 2e-3) the lobe is singular and f32 cannot
    follow f64: the caller excludes those points and counts them."""
    return 1e-7 + 3e-5 * np.abs(want)


def _near_caustic(phi, ep):
    h_c, phi_c, _, _ = ref.trt_caustic(ep, MarschnerParams())
    return (ep < 2.0) & (np.abs(np.abs(ref.wrap_angle(phi)) - phi_c) < 2e-3)


@pytest.mark.parametrize("absorption", ["chord", "paper"])
@pytest.mark.parametrize("p", [0, 1, 2])
def test_azimuthal_lobe(p, absorption):
    ep, epp, phi = _root_grid()
    cos_d = np.repeat(COS_D[None, :], phi.size // COS_D.size, 0).ravel()
    sap = f64(ref.sigma_a_prime(np.array([0.0, 0.2, 1.37]), 1.55, cos_d[:, None]))
    mode = 0 if absorption == "chord" else 1
    out = probe(f"o[0] = vec4f(mw_azimuthal_lobe({p}u, a.x, a.y, a.z, b.xyz, {mode}u), 0.0);",
                cols(phi, ep, epp), np.hstack([sap, np.zeros((sap.shape[0], 1))]))[:, 0, :3]
    want = ref.azimuthal_lobe(p, phi, ep, epp, sap, absorption)
    skip = _near_caustic(phi, ep) if p == 2 else np.zeros(phi.shape, bool)
    assert skip.sum() <= 0.02 * skip.size
    keep = ~skip
    assert_close(f"azimuthal_lobe p={p}", out[keep], want[keep],
                 _lobe_tolerance(p, phi, ep, want)[keep])


def test_trt_caustic():
    p = MarschnerParams()
    ep = f64([1.2, 1.55, 1.7, 1.95, 1.99, 1.999, 2.0, 2.0001, 2.1, 2.15, 2.3, 2.35, 2.5, 10.0,
              1200.0])
    out = probe(f"let hp = {_hair_params_wgsl(p)};\n"
                "let r = mw_trt_caustic(a.x, hp);\n"
                "o[0] = vec4f(r.h_c, r.phi_c, r.delta_h, r.t);", cols(ep))[:, 0]
    want = np.stack(ref.trt_caustic(ep, p), -1)
    # γ_c = √(a₁/b₃) with a₁ = 12c/π − 2 → 0 as η' → 2⁻: δa₁ from the atan2 asin (3.4e-6·12/π)
    # moves γ_c by δa₁/(2√(a₁b₃)); tolerance 2e-5 + that sensitivity.
    c = ref.safe_asin(1.0 / ep)
    a1 = np.maximum(12 * c / math.pi - 2, 1e-12)
    sens = 1.5e-5 / (2 * np.sqrt(a1 * 48 * c / math.pi**3))
    tol = 2e-5 + np.where(ep < 2, np.minimum(sens, 1.0), 0.0)[:, None]
    assert_close("trt_caustic", out, want, tol)


@pytest.mark.parametrize("trt", ["caustic", "plain"])
def test_azimuthal_trt(trt):
    p = MarschnerParams(trt=trt, sigma_a=(0.2, 0.6, 1.37))
    ep, epp, phi = _root_grid()
    cos_d = np.repeat(COS_D[None, :], phi.size // COS_D.size, 0).ravel()
    sap = f64(ref.sigma_a_prime(np.array(p.sigma_a), 1.55, cos_d[:, None]))
    out = probe(f"let hp = {_hair_params_wgsl(p)};\n"
                f"o[0] = vec4f(mw_azimuthal_trt(a.x, a.y, a.z, b.xyz, hp, 0u, "
                f"{'true' if trt == 'caustic' else 'false'}), 0.0);",
                cols(phi, ep, epp), np.hstack([sap, np.zeros((sap.shape[0], 1))]))[:, 0, :3]
    want = ref.azimuthal_trt(phi, ep, epp, sap, p)
    skip = _near_caustic(phi, ep)
    assert skip.sum() <= 0.02 * skip.size
    keep = ~skip
    assert_close(f"azimuthal_trt {trt}", out[keep], want[keep],
                 _lobe_tolerance(2, phi, ep, want)[keep])


def test_azimuthal_all_lobes_against_reference():
    p = MarschnerParams(trt="caustic")
    phi = f64(np.linspace(0, math.pi, 61))
    ff, cc = (v.ravel() for v in np.meshgrid(phi, COS_D))
    out = probe(f"let hp = {_hair_params_wgsl(p)};\n"
                "let n = mw_azimuthal(a.x, a.y, hp, 0u, true);\n"
                "o[0] = vec4f(n.n_r, n.n_tt);\no[1] = vec4f(n.n_trt, 0.0);", cols(ff, cc), k=2)
    want = ref.azimuthal_cos(ff, cc, p)
    ep = ref.bravais_indices(1.55, cc)[..., 0]
    keep = ~_near_caustic(ff, ep)
    got = np.concatenate([out[:, 0, :1], out[:, 0, 1:4], out[:, 1, :3]], -1)
    exp = np.concatenate([want[:, 0, :1], want[:, 1, :], want[:, 2, :]], -1)
    assert_close("azimuthal", got[keep], exp[keep], 1e-7 + 3e-5 * np.abs(exp[keep]))


def test_eccentric_eta():
    a = f64([0.5, 0.85, 1.0])
    ph = f64(np.linspace(-math.pi, math.pi, 37))
    aa, pp = (v.ravel() for v in np.meshgrid(a, ph))
    out = probe("o[0] = vec4f(mw_eccentric_eta(1.55, a.x, a.y));", cols(aa, pp))[:, 0, 0]
    want = np.array([ref.eccentric_eta(1.55, float(x), y) for x, y in zip(aa, pp, strict=True)])
    assert_close("eccentric_eta", out, want, 0.0, 2e-6)  # a few roundings, cos(2φ_h)


# --- mw_lut.wgsl axis maps -------------------------------------------------------------------

#: The mw_lut axes (LUT format 2): name, range [lo, hi] (the texel centres include both).
LUT_AXES = (("fraction", 0.0, 1.0), ("theta", -0.5 * math.pi, 0.5 * math.pi),
            ("signed", -1.0, 1.0), ("unsigned", 0.0, 1.0), ("phi", 0.0, math.pi))


@pytest.mark.parametrize("n", [16, 256, 2048])
def test_lut_axis_maps_round_trip_and_hit_centres(n):
    """mw_texel_center_<axis>, mw_<axis>_to_u and mw_u_to_<axis> against lut.<twins>: the
    centres (end points included), u of a centre = (i + ½)/n (texel coordinate u·n − ½ = i),
    the round trip, and the nearest texel of a centre is its own. Tolerances: a centre is a
    few f32 roundings of a value ≤ π (4 ulp of π); a texel coordinate ≤ n·4ε (u·n of a
    rounded u); a round trip two more roundings."""
    from marschner_wgpu import lut

    i = np.arange(n)
    body = "let ti = u32(a.x);\n"
    for k, (name, _, _) in enumerate(LUT_AXES):
        body += (f"let x{k} = mw_texel_center_{name}(ti, {n}u);\n"
                 f"let u{k} = mw_{name}_to_u(x{k}, {n}u);\n"
                 f"o[{k}] = vec4f(x{k}, u{k} * {n}.0 - 0.5, mw_u_to_{name}(u{k}, {n}u), "
                 f"f32(mw_u_to_texel(u{k}, {n}u)));\n")
    body += f"o[5] = vec4f(mw_texel_step({n}u), 0.0, 0.0, 0.0);\n"
    out = probe(body, cols(i), k=6, requires="mw_lut.wgsl")
    for k, (name, lo, hi) in enumerate(LUT_AXES):
        want = getattr(lut, f"texel_centers_{name}")(n)
        assert_close(f"texel centres {name}", out[:, k, 0], want, 4 * F32_EPS * math.pi)
        assert out[0, k, 0] == np.float32(lo) and out[-1, k, 0] == np.float32(hi), name
        assert_close(f"texel coordinate {name}", out[:, k, 1], i, 4 * n * F32_EPS)
        assert_close(f"u_to_{name}∘{name}_to_u", out[:, k, 2], out[:, k, 0],
                     8 * F32_EPS * math.pi)
        assert np.array_equal(out[:, k, 3], i), f"nearest texel of a {name} centre"
    assert_close("texel step", out[:, 5, 0], lut.texel_step(n), 0.0, F32_EPS)


@pytest.mark.parametrize("n", [16, 256])
def test_lut_axis_maps_between_centres_match_the_host_twins(n):
    """mw_<axis>_to_u / mw_u_to_<axis> at values across each range (not only centres) equal
    lut.<axis>_to_u / u_to_<axis> at the same f32 inputs, and every in-range value maps into
    [½/n, 1 − ½/n] (between the outermost centres: clamp-to-edge never acts in range).
    Tolerance: u within 4ε (a few roundings of a value ≤ 1); the round trip within 8 ulp of π."""
    from marschner_wgpu import lut

    t = np.linspace(0.0, 1.0, 1001)
    body = ""
    for k, (name, lo, hi) in enumerate(LUT_AXES):
        body += (f"let x{k} = {lo!r} + ({hi - lo!r}) * a.x;\n"
                 f"let u{k} = mw_{name}_to_u(x{k}, {n}u);\n"
                 f"o[{k}] = vec4f(x{k}, u{k}, mw_u_to_{name}(u{k}, {n}u), 0.0);\n")
    out = probe(body, cols(t), k=len(LUT_AXES), requires="mw_lut.wgsl")
    for k, (name, _, _) in enumerate(LUT_AXES):
        x = out[:, k, 0]
        want_u = getattr(lut, f"{name}_to_u")(x, n)
        assert_close(f"{name}_to_u", out[:, k, 1], want_u, 4 * F32_EPS)
        assert_close(f"u_to_{name}∘{name}_to_u", out[:, k, 2], x, 8 * F32_EPS * math.pi)
        u = out[:, k, 1]
        assert u.min() >= 0.5 / n - 4 * F32_EPS and u.max() <= 1 - 0.5 / n + 4 * F32_EPS, name
