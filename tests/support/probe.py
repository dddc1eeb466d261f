"""Probes of the GPU against the float64 reference, shared by the test modules (which import
nothing from each other):

- probe shaders: evaluate WGSL library functions on the GPU, one row of inputs per invocation
  (``test_wgsl_functions.py``: function-by-function parity with ``reference.py``;
  ``test_hard_cases.py`` / ``test_properties.py``: the MODEL-SPEC §12 hard cases and property
  tests; ``test_render_analytic.py``);
- baked LUTs channel by channel: :data:`PARAM_SETS`, :func:`channels`, :func:`check_channel`
  (``test_bake.py``, ``test_render_analytic.py``);
- the physics strand, a one-strand render whose every pixel's angles are known:
  :func:`physics_setup`, :func:`physics_pixels`, and :data:`HARD_STRANDS`
  (``test_render.py``, ``test_render_analytic.py``).

A probe is a compute shader made of the WGSL library files a test names plus a small
entry point whose body reads ``m`` vec4f inputs per row (``a``, ``b``, ``c``, … ``h``)
and writes ``k`` vec4f outputs ``o[0..k)``. The result comes back as float64 and is checked on
the host with ``np.isfinite`` (WGPU-NOTES: ``x != x`` is no NaN test on lavapipe).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from marschner_wgpu import MarschnerParams, gpu, lut, wgsl
from marschner_wgpu.hair import HairModel
from marschner_wgpu.vocabulary import LONGITUDINAL_MODES
from support.hair_models import LINE_WIDE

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


#: The texture a probe with ``maps`` reads (``probe_rows``).
_MAPS_DECL = "@group(0) @binding(2) var probe_maps: texture_2d_array<f32>;\n"


def probe_rows(body: str, *inputs, k: int = 1,
               requires: str | Sequence[str] = "mw_marschner.wgsl",
               check_finite: bool = True, maps: np.ndarray | None = None) -> np.ndarray:
    """Run ``body`` once per row of the (n, 4) arrays ``inputs`` (1 to 8 of them, visible as
    vec4f ``a``, ``b``, … ``h``); returns the outputs as (n, k, 4) float64.

    ``check_finite`` asserts on the host that every output is finite (callers that want to
    name the failing case check themselves and pass False). ``maps`` (L, 4): the body also
    sees ``probe_maps``, a 1×1 rgba32float array texture of L layers, one row each.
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
    if maps is not None:
        src = src.replace("@group(0) @binding(0)", _MAPS_DECL + "@group(0) @binding(0)", 1)
    device = gpu.get_device()
    label = requires if isinstance(requires, str) else "+".join(requires)
    pipe = gpu.compute_pipeline(src, "probe_main", label=f"probe {label}")
    inp = np.stack(arrs, axis=1).reshape(-1, 4)
    buf_in = device.create_buffer_with_data(data=inp.tobytes(), usage=wgpu.BufferUsage.STORAGE)
    buf_out = device.create_buffer(size=n * k * 16,
                                   usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC)
    entries = [{"binding": 0, "resource": {"buffer": buf_in}},
               {"binding": 1, "resource": {"buffer": buf_out}}]
    if maps is not None:
        layers = np.ascontiguousarray(maps, dtype=np.float32).reshape(-1, 4)
        tex = device.create_texture(
            size=(1, 1, len(layers)), format="rgba32float",
            usage=wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_DST)
        device.queue.write_texture({"texture": tex}, layers.tobytes(),
                                   {"bytes_per_row": 16, "rows_per_image": 1},
                                   (1, 1, len(layers)))
        entries.append({"binding": 2, "resource": tex.create_view(dimension="2d-array")})
    bg = device.create_bind_group(layout=pipe.get_bind_group_layout(0), entries=entries)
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
    mode = LONGITUDINAL_MODES.index(p.longitudinal)
    return (f"MwHairParams({p.eta!r}, vec3f({s[0]!r}, {s[1]!r}, {s[2]!r}), "
            f"vec3f({a[0]!r}, {a[1]!r}, {a[2]!r}), vec3f({b[0]!r}, {b[1]!r}, {b[2]!r}), "
            f"{p.glint_scale!r}, {p.caustic_width_rad!r}, {p.caustic_fade!r}, "
            f"{p.caustic_limit!r}, {mode}u)")


# --- the shading chain: angles from vectors, then M and N ------------------------------------

#: Outputs of :func:`marschner_chain`, one vec4f each.
CHAIN_BODY = """
let flags = u32(e.w);
let hp = MwHairParams(a.w, d.xyz, vec3f(b.w, -0.5 * b.w, -1.5 * b.w),
                      vec3f(c.w, 0.5 * c.w, 2.0 * c.w), d.w, e.x, e.y, e.z,
                      select(MW_LONGITUDINAL_ENERGY_CONSERVING, MW_LONGITUDINAL_PAPER,
                             (flags & 4u) != 0u));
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
    of a, b, c; d = (σ_a rgb, k_G); e = (w_c, Δη', Δh_M, flags); f = (a, 0, 0, 0). flags:
    1 caustic TRT, 2 paper absorption, 4 paper longitudinal."""
    ps = [params] * n if isinstance(params, MarschnerParams) else list(params)
    if len(ps) != n:
        raise ValueError(f"params_rows: {len(ps)} parameter sets for {n} rows")
    eta = np.array([p.eta for p in ps])
    alpha = np.array([p.alphas_rad[0] for p in ps])
    beta = np.array([p.betas_rad[0] for p in ps])
    d = np.array([(*p.sigma_a_rgb, p.glint_scale) for p in ps])
    flags = [(1 if p.trt == "caustic" else 0) + (2 if p.absorption == "paper" else 0)
             + (4 if p.longitudinal == "paper" else 0) for p in ps]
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


# --- baked LUTs, channel by channel ------------------------------------------------------------

#: Parameter sets across and at both ends of [M03] Table 1, every mode.
PARAM_SETS = {
    "default-rgb-caustic-chord": MarschnerParams(),
    "single-plain-paper": MarschnerParams(sigma_a=0.2, trt="plain", absorption="paper"),
    "single-caustic-sigma0": MarschnerParams(sigma_a=0.0),
    "rgb-plain-chord-black": MarschnerParams.from_melanin(8.0, trt="plain"),
    "single-huge-sigma": MarschnerParams(sigma_a=1e4, absorption="paper"),
    "beta5-alpha-10-rgb-paper": MarschnerParams(beta_r_deg=5.0, alpha_r_deg=-10.0,
                                                absorption="paper"),
    "beta10-alpha-5-single": MarschnerParams(sigma_a=0.9, beta_r_deg=10.0, alpha_r_deg=-5.0),
    "beta-floor-0.5": MarschnerParams(beta_r_deg=0.5),
    "caustic-table1-ends": MarschnerParams(glint_scale=5.0, caustic_width_deg=10.0,
                                           caustic_fade=0.2, caustic_limit=0.2),
}


def channels(arrays: dict, params: MarschnerParams) -> dict[str, np.ndarray]:
    """Every stored channel by name: M_R, M_TT, M_TRT, cos_theta_d, N_R, N_TT[.r/g/b], ..."""
    out = {name: arrays["M"][..., i] for i, name in enumerate(lut.M_CHANNELS)}
    out["N_R"] = arrays["N_R"]
    for k in ("N_TT", "N_TRT"):
        for c in range(params.channels):
            out[f"{k}.{'rgb'[c]}" if params.rgb else k] = arrays[k][..., c]
    return out


def check_channel(name, got, want, fmt):
    """rgba32float: relative 1e-3 where the value exceeds 1e-3 × the channel's max, absolute
    1e-3 × max below (f32 evaluation of the same formulas; tests/test_wgsl_functions.py shows
    the functions agree to ≈ 3e-5). rgba16float additionally rounds each value to 11 bits:
    2^-11 relative, plus half of f16's smallest subnormal (2^-25) absolute."""
    want = want.astype(np.float64)
    top = float(np.max(np.abs(want)))
    big = np.abs(want) > 1e-3 * top
    with np.errstate(under="ignore"):  # products of underflowed tails are 0, as intended
        tol = np.where(big, 1e-3 * np.abs(want), 1e-3 * top)
        if fmt == "rgba16float":
            tol = tol + 2.0**-11 * np.abs(want) + 2.0**-25
    err = np.abs(got.astype(np.float64) - want)
    bad = err > tol
    if bad.any():
        j, i = np.unravel_index(int(np.argmax(err - tol)), err.shape)
        raise AssertionError(f"{name} ({fmt}): {int(bad.sum())} of {bad.size} texels out of "
                             f"tolerance; worst texel (x={i}, y={j}): GPU {got[j, i]!r}, "
                             f"NumPy {want[j, i]!r}, tol {tol[j, i]:.3g}")
    return float(np.max(np.where(big, err / np.maximum(np.abs(want), 1e-30), 0.0)))


# --- the physics strand -----------------------------------------------------------------------


def bundled_scene(name: str, *overrides: str):
    """The bundled scene ``assets/scenes/<name>.toml`` with ``overrides``."""
    from marschner_wgpu.scene import assets_dir, load_scene

    return load_scene(assets_dir() / "scenes" / f"{name}.toml", overrides=list(overrides))


PHYS_W = PHYS_H = 128
PHYS_FOV = 30.0
PHYS_EYE = 3.0
PHYS_L = np.array([0.3, 1.0, -0.5]) / math.sqrt(0.09 + 1.0 + 0.25)
PHYS_E = 2.0
PHYS_ROW = 64


def physics_setup(lut_size: int = 256, diffuse: bool = True):
    """The physics strand: (model, scene, y0, f) — one straight strand along +x through the
    centre of row PHYS_ROW (world y0), the physics_strand scene at PHYS_W × PHYS_H with the
    light PHYS_L, PHYS_E, LUT shading; f = 1/tan(fov/2). ``diffuse`` turns both fillers on."""
    f = 1.0 / math.tan(math.radians(PHYS_FOV) / 2)
    ndc_y = 1.0 - 2.0 * (PHYS_ROW + 0.5) / PHYS_H
    y0 = ndc_y * PHYS_EYE / f  # world y whose projection is row PHYS_ROW's centre
    x = np.linspace(-0.7, 0.7, 29)
    pts = np.stack([x, np.full_like(x, y0), np.zeros_like(x)], axis=1)
    model = HairModel(points=pts, counts=[len(x)], **LINE_WIDE)
    fill = "true" if diffuse else "false"
    scene = bundled_scene(
        "physics_strand", f"render.width={PHYS_W}", f"render.height={PHYS_H}",
        "render.shading=lut", f"render.lut_size={lut_size}", "effects.auto_cull=false",
        f"effects.diffuse={fill}", f"effects.ambient={fill}", "material.diffuse_strength=0.3",
        "material.ambient_color=[0.02, 0.03, 0.04]",
        f"lights[0].direction=[{PHYS_L[0]}, {PHYS_L[1]}, {PHYS_L[2]}]",
        f"lights[0].intensity={PHYS_E}")
    return model, scene, y0, f


def physics_pixels(result, y0, f):
    """Columns covered by the strand in row PHYS_ROW, and the world point at each centre."""
    row = result.hdr[PHYS_ROW, :, :3]
    cols = np.flatnonzero(row.max(axis=1) > 0)
    ndc_x = 2.0 * (cols + 0.5) / PHYS_W - 1.0
    xw = ndc_x * PHYS_EYE / f  # aspect 1
    p = np.stack([xw, np.full_like(xw, y0), np.zeros_like(xw)], axis=1)
    return cols, row[cols], p


#: Hard geometry (test_render, test_render_analytic): seen from +z, light along +y.
HARD_STRANDS = [
    np.array([[0.0, 0.0, -0.5], [0.0, 0.0, 0.0], [0.0, 0.0, 0.5]]),  # along the view
    np.array([[0.2, 0.2, 0.0], [0.2, 0.2, 0.0], [0.2, 0.2, 0.0], [0.4, 0.4, 0.0]]),
    np.array([[0.3, -0.3, 0.0]]),  # one point
    np.array([[-0.3, 0.3, 0.0], [-0.3, 0.3, 0.0]]),  # all identical
    np.array([[-0.5, -0.5, 0.0], [-0.5, 0.0, 0.0], [-0.5, -0.5, 0.0]]),  # hairpin
    np.array([[0.5, -0.2, 0.0], [0.5, 0.0, 0.0], [0.5, 0.2, 0.0]]),  # ∥ light (+y)
    np.array([[-0.2, -0.6, 0.0], [-0.2, -0.4, 0.0], [0.0, -0.4, 0.0]]),  # 90° turn
]
