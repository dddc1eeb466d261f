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

from marschner_wgpu import MarschnerParams, gpu, wgsl
from marschner_wgpu import reference as ref

pytestmark = pytest.mark.gpu

F32_EPS = float(np.finfo(np.float32).eps)  # 1.19e-7
#: atan2-based asin/acos in f32 on lavapipe: within 3.4e-6 (WGPU-NOTES "Precision").
ASIN_ATOL = 4e-6

PROBE = """
@group(0) @binding(0) var<storage, read> probe_in: array<vec4f>;
@group(0) @binding(1) var<storage, read_write> probe_out: array<vec4f>;
@compute @workgroup_size(64)
fn probe_main(@builtin(global_invocation_id) gid: vec3u) {{
    let i = gid.x;
    if (i >= arrayLength(&probe_in) / 3u) {{ return; }}
    let a = probe_in[3u * i];
    let b = probe_in[3u * i + 1u];
    let c = probe_in[3u * i + 2u];
    var o: array<vec4f, {k}>;
    {body}
    for (var k = 0u; k < {k}u; k += 1u) {{ probe_out[{k}u * i + k] = o[k]; }}
}}
"""


def probe(body: str, a, b=None, c=None, k: int = 1, requires: str = "mw_marschner.wgsl"):
    """Run ``body`` (WGSL statements reading vec4f ``a``, ``b``, ``c``, writing ``o[0..k)``)
    once per row of the (n, 4) arrays ``a``, ``b``, ``c``; returns (n, k, 4) float64."""
    import wgpu

    a = np.asarray(a, dtype=np.float32).reshape(-1, 4)
    b = np.zeros_like(a) if b is None else np.asarray(b, np.float32).reshape(-1, 4)
    c = np.zeros_like(a) if c is None else np.asarray(c, np.float32).reshape(-1, 4)
    n = a.shape[0]
    src = wgsl.source(requires) + PROBE.format(k=k, body=body)
    device = gpu.get_device()
    pipe = gpu.compute_pipeline(src, "probe_main", label=f"probe {requires}")
    inp = np.stack([a, b, c], axis=1).reshape(-1, 4)
    buf_in = device.create_buffer_with_data(data=inp.tobytes(), usage=wgpu.BufferUsage.STORAGE)
    buf_out = device.create_buffer(size=n * k * 16,
                                   usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC)
    bg = device.create_bind_group(layout=pipe.get_bind_group_layout(0), entries=[
        {"binding": 0, "resource": {"buffer": buf_in}},
        {"binding": 1, "resource": {"buffer": buf_out}}])
    enc = device.create_command_encoder()
    cp = enc.begin_compute_pass()
    cp.set_pipeline(pipe)
    cp.set_bind_group(0, bg)
    gpu.dispatch(cp, -(-n // 64))
    cp.end()
    gpu.submit(enc.finish())
    out = gpu.read_buffer(buf_out, np.float32).reshape(n, k, 4).astype(np.float64)
    assert np.isfinite(out).all(), "probe returned NaN or inf"
    return out


def cols(*columns) -> np.ndarray:
    """Stack up to four equally long columns into (n, 4) float32 (missing columns 0)."""
    cs = [np.asarray(c, dtype=np.float64).ravel() for c in columns]
    n = max(c.size for c in cs)
    cs = [np.broadcast_to(c, (n,)) if c.size == 1 else c for c in cs]
    cs += [np.zeros(n)] * (4 - len(cs))
    return np.stack(cs, axis=-1).astype(np.float32)


def f64(x) -> np.ndarray:
    """The float32 inputs as float64, so both sides see exactly the same numbers."""
    return np.asarray(x, dtype=np.float32).astype(np.float64)


def assert_close(name, got, want, atol, rtol=0.0):
    got, want = np.asarray(got, np.float64), np.asarray(want, np.float64)
    tol = atol + rtol * np.abs(want)
    err = np.abs(got - want)
    bad = err > tol
    if bad.any():
        i = int(np.argmax(err - tol))
        raise AssertionError(f"{name}: {int(bad.sum())} of {bad.size} points out of tolerance; "
                             f"worst at flat index {i}: got {got.ravel()[i]!r}, want "
                             f"{want.ravel()[i]!r}, |err| {err.ravel()[i]:.3g} > "
                             f"tol {np.broadcast_to(tol, err.shape).ravel()[i]:.3g}")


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
    assert_close("safe_asin", out[:, 1], ref.safe_asin(x), ASIN_ATOL)  # atan2-based asin
    assert_close("safe_acos", out[:, 2], ref.safe_acos(x), ASIN_ATOL)  # atan2-based acos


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
