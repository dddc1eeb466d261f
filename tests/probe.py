"""Probe shaders: evaluate WGSL library functions on the GPU, one row of inputs per invocation.

Shared by ``test_wgsl_functions.py`` (function-by-function parity with ``reference.py``) and
``test_hard_cases.py`` / ``test_properties.py`` (the MODEL-SPEC §12 hard cases and property
tests). A probe is a compute shader made of the WGSL library files a test names plus a small
entry point whose body reads ``m`` vec4f inputs per row (``a``, ``b``, ``c``, … ``h``)
and writes ``k`` vec4f outputs ``o[0..k)``. The result comes back as float64 and is checked on
the host with ``np.isfinite`` (WGPU-NOTES: ``x != x`` is no NaN test on lavapipe).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from marschner_wgpu import MarschnerParams, gpu, wgsl

F32_EPS = float(np.finfo(np.float32).eps)  # 1.19e-7

_NAMES = "abcdefgh"

PROBE = """
@group(0) @binding(0) var<storage, read> probe_in: array<vec4f>;
@group(0) @binding(1) var<storage, read_write> probe_out: array<vec4f>;
@compute @workgroup_size(64)
fn probe_main(@builtin(global_invocation_id) gid: vec3u) {{
    let i = gid.x;
    if (i >= arrayLength(&probe_in) / {m}u) {{ return; }}
    {loads}
    var o: array<vec4f, {k}>;
    {body}
    for (var k = 0u; k < {k}u; k += 1u) {{ probe_out[{k}u * i + k] = o[k]; }}
}}
"""


def probe_source(body: str, k: int = 1, requires: str | Sequence[str] = "mw_marschner.wgsl",
                 m: int = 3) -> str:
    """The probe's WGSL: the named library files (each with its requirements, each file once,
    dependencies first) and the entry point ``probe_main``."""
    names = [requires] if isinstance(requires, str) else list(requires)
    order: list[str] = []
    for n in names:
        for r in [*wgsl.requirements(n), n]:
            if r not in order:
                order.append(r)
    lib = "\n".join(f"// ---- {n} ----\n{wgsl.read(n)}" for n in order)
    loads = "\n    ".join(f"let {_NAMES[j]} = probe_in[{m}u * i + {j}u];" for j in range(m))
    return lib + PROBE.format(k=k, m=m, loads=loads, body=body)


def probe_rows(body: str, *inputs, k: int = 1,
               requires: str | Sequence[str] = "mw_marschner.wgsl",
               check_finite: bool = True) -> np.ndarray:
    """Run ``body`` once per row of the (n, 4) arrays ``inputs`` (1 to 8 of them, visible as
    vec4f ``a``, ``b``, … ``h``); returns the outputs as (n, k, 4) float64.

    ``check_finite`` asserts on the host that every output is finite (callers that want to
    name the failing case check themselves and pass False).
    """
    import wgpu

    if not 1 <= len(inputs) <= len(_NAMES):
        raise ValueError(f"probe_rows: expected 1 to {len(_NAMES)} input arrays")
    with np.errstate(under="ignore"):  # a tiny f64 input is 0 (or subnormal) in f32, as on GPU
        arrs = [np.asarray(x, dtype=np.float32).reshape(-1, 4) for x in inputs]
    n = arrs[0].shape[0]
    if any(x.shape[0] != n for x in arrs):
        raise ValueError("probe_rows: every input needs the same number of rows")
    m = len(arrs)
    src = probe_source(body, k=k, requires=requires, m=m)
    device = gpu.get_device()
    label = requires if isinstance(requires, str) else "+".join(requires)
    pipe = gpu.compute_pipeline(src, "probe_main", label=f"probe {label}")
    inp = np.stack(arrs, axis=1).reshape(-1, 4)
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
    if check_finite:
        assert np.isfinite(out).all(), "probe returned NaN or inf"
    return out


def probe(body: str, a, b=None, c=None, k: int = 1,
          requires: str | Sequence[str] = "mw_marschner.wgsl") -> np.ndarray:
    """Run ``body`` (WGSL statements reading vec4f ``a``, ``b``, ``c``, writing ``o[0..k)``)
    once per row of the (n, 4) arrays ``a``, ``b``, ``c``; returns (n, k, 4) float64."""
    a = np.asarray(a, dtype=np.float32).reshape(-1, 4)
    b = np.zeros_like(a) if b is None else np.asarray(b, np.float32).reshape(-1, 4)
    c = np.zeros_like(a) if c is None else np.asarray(c, np.float32).reshape(-1, 4)
    return probe_rows(body, a, b, c, k=k, requires=requires)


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
    """|got − want| ≤ atol + rtol·|want| everywhere; the message names the worst point."""
    got, want = np.asarray(got, np.float64), np.asarray(want, np.float64)
    with np.errstate(under="ignore"):  # rtol·|want| of an underflowed tail is 0, as intended
        tol = atol + rtol * np.abs(want)
    err = np.abs(got - want)
    bad = err > tol
    if bad.any():
        i = int(np.argmax(err - tol))
        raise AssertionError(f"{name}: {int(bad.sum())} of {bad.size} points out of tolerance; "
                             f"worst at flat index {i}: got {got.ravel()[i]!r}, want "
                             f"{want.ravel()[i]!r}, |err| {err.ravel()[i]:.3g} > "
                             f"tol {np.broadcast_to(tol, err.shape).ravel()[i]:.3g}")


def hair_params_wgsl(p: MarschnerParams) -> str:
    """A WGSL ``MwHairParams(...)`` constructor expression holding ``p``."""
    s = p.sigma_a_rgb
    a, b = p.alphas_rad, p.betas_rad
    return (f"MwHairParams({p.eta!r}, vec3f({s[0]!r}, {s[1]!r}, {s[2]!r}), "
            f"vec3f({a[0]!r}, {a[1]!r}, {a[2]!r}), vec3f({b[0]!r}, {b[1]!r}, {b[2]!r}), "
            f"{p.glint_scale!r}, {p.caustic_width_rad!r}, {p.caustic_fade!r}, "
            f"{p.caustic_limit!r})")


# --- the shading chain: angles from vectors, then M and N ------------------------------------

#: Outputs of :func:`marschner_chain`, one vec4f each.
CHAIN_BODY = """
let hp = MwHairParams(a.w, d.xyz, vec3f(b.w, -0.5 * b.w, -1.5 * b.w),
                      vec3f(c.w, 0.5 * c.w, 2.0 * c.w), d.w, e.x, e.y, e.z);
let flags = u32(e.w);
let caustic = (flags & 1u) != 0u;
let absorption = select(MW_ABSORB_CHORD, MW_ABSORB_PAPER, (flags & 2u) != 0u);
let ang = mw_hair_angles(a.xyz, b.xyz, c.xyz);
let th_i = mw_safe_asin(ang.x);
let th_r = mw_safe_asin(ang.y);
let phi = mw_safe_acos(ang.z);
let m = mw_longitudinal(th_i, th_r, hp);
let n = mw_azimuthal(phi, ang.w, hp, absorption, caustic);
o[0] = ang;
o[1] = vec4f(th_i, th_r, phi, 0.0);
o[2] = vec4f(m, 0.0);
o[3] = vec4f(n.n_r, n.n_tt);
o[4] = vec4f(n.n_trt, 0.0);
let eta_s = mw_eccentric_eta(hp.eta, f.x, f.y);
let bi_s = mw_bravais_indices(eta_s, ang.w);
let sap_s = mw_sigma_a_prime(hp.sigma_a, eta_s, ang.w);
o[5] = vec4f(mw_azimuthal_trt(phi, bi_s.x, bi_s.y, sap_s, hp, absorption, caustic), eta_s);
"""
CHAIN_REQUIRES = ("mw_angles.wgsl", "mw_marschner.wgsl")


def params_rows(params: MarschnerParams | Sequence[MarschnerParams], n: int
                ) -> tuple[np.ndarray, ...]:
    """Per-row parameter columns of the chain probe: (eta, alpha_R, beta_R) for the w slots
    of a, b, c; d = (σ_a rgb, k_G); e = (w_c, Δη', Δh_M, flags); f = (a, 0, 0, 0)."""
    ps = [params] * n if isinstance(params, MarschnerParams) else list(params)
    if len(ps) != n:
        raise ValueError(f"params_rows: {len(ps)} parameter sets for {n} rows")
    eta = np.array([p.eta for p in ps])
    alpha = np.array([p.alphas_rad[0] for p in ps])
    beta = np.array([p.betas_rad[0] for p in ps])
    d = np.array([(*p.sigma_a_rgb, p.glint_scale) for p in ps])
    flags = [(1 if p.trt == "caustic" else 0) + (2 if p.absorption == "paper" else 0)
             for p in ps]
    e = np.array([(p.caustic_width_rad, p.caustic_fade, p.caustic_limit, f)
                  for p, f in zip(ps, flags, strict=True)])
    f = np.array([(p.eccentricity, 0.0, 0.0, 0.0) for p in ps])
    return eta, alpha, beta, d, e, f


def marschner_chain(L, V, T, params: MarschnerParams | Sequence[MarschnerParams],
                    phi_h=0.0) -> dict[str, np.ndarray]:
    """Evaluate on the GPU, per row of the (n, 3) arrays L, V, T: ``mw_hair_angles``, then
    θ_i, θ_r, φ by ``mw_safe_asin``/``mw_safe_acos``, ``mw_longitudinal`` and ``mw_azimuthal``
    (round fibre), and the eccentric TRT: ``mw_eccentric_eta(η, a, φ_h)`` into
    ``mw_azimuthal_trt``. ``params`` is one set for every row or one per row; ``phi_h`` a
    scalar or one per row. Returns float64 arrays ``angles`` (n, 4), ``theta`` (n, 3: θ_i,
    θ_r, φ), ``M`` (n, 3), ``N`` (n, 3 lobes, 3 colours), ``N_TRT_eccentric`` (n, 3) and
    ``eta_star`` (n,); not checked for finiteness (the caller checks and names its case)."""
    L, V, T = (np.asarray(x, dtype=np.float64).reshape(-1, 3) for x in (L, V, T))
    n = L.shape[0]
    eta, alpha, beta, d, e, f = params_rows(params, n)
    f[:, 1] = np.broadcast_to(np.asarray(phi_h, dtype=np.float64), (n,))
    a = np.hstack([L, eta[:, None]])
    b = np.hstack([V, alpha[:, None]])
    c = np.hstack([T, beta[:, None]])
    out = probe_rows(CHAIN_BODY, a, b, c, d, e, f, k=6, requires=CHAIN_REQUIRES,
                     check_finite=False)
    n_r = out[:, 3, 0]
    N = np.stack([np.repeat(n_r[:, None], 3, axis=1), out[:, 3, 1:4], out[:, 4, 0:3]], axis=1)
    return {"angles": out[:, 0], "theta": out[:, 1, :3], "M": out[:, 2, :3], "N": N,
            "N_TRT_eccentric": out[:, 5, :3], "eta_star": out[:, 5, 3]}


def azimuthal_gpu(phi, cos_theta_d, params: MarschnerParams) -> np.ndarray:
    """``mw_azimuthal(φ, cos θ_d)`` (round fibre) on the GPU: (n, 3 lobes, 3 colours)."""
    phi = np.asarray(phi, dtype=np.float64).ravel()
    cd = np.asarray(cos_theta_d, dtype=np.float64).ravel()
    caustic = "true" if params.trt == "caustic" else "false"
    mode = "MW_ABSORB_PAPER" if params.absorption == "paper" else "MW_ABSORB_CHORD"
    out = probe(f"let hp = {hair_params_wgsl(params)};\n"
                f"let n = mw_azimuthal(a.x, a.y, hp, {mode}, {caustic});\n"
                "o[0] = vec4f(n.n_r, n.n_tt);\no[1] = vec4f(n.n_trt, 0.0);",
                cols(phi, cd), k=2)
    return np.stack([np.repeat(out[:, 0, :1], 3, axis=1), out[:, 0, 1:4], out[:, 1, :3]],
                    axis=1)
