"""MODEL-SPEC §12 hard cases, each checked at every level where it can occur.

Level 1, the float64 reference: each case asserts finite, non-negative, bounded output, and
continuity where the physics is continuous.
Level 2, the WGSL functions (probe shaders, ``tests/probe.py``): ``mw_hair_angles`` on the
case's (L, V, T) triples exactly as given (including the vectors a rounding step longer than
1), then ``mw_longitudinal`` and ``mw_azimuthal`` on the angles the GPU found; compared with
the reference evaluated at the same float32 angles, checked finite on the host, non-negative
and bounded; continuity on the GPU too.
Level 3, the baked LUTs (``bake_luts``, 16², both formats) of each case's parameters: finite,
non-negative, ≤ ``LUT_VALUE_MAX``; and the LUT edges (``LUT_EDGES``, issue 15): the LUT read
as the shader reads it (``lut.sampling``) against the float64 analytic path at 256² — M at
grazing, back-lit R, TT at small θ_d and near its cut-off, TRT near its caustic — each within
its stated bound (docs/lut-format.md), for the NumPy bake and the GPU bake.
Level 4, the render paths: one straight strand along T, one directional light along L, a far
narrow camera along V (so every fragment sees the case's directions to within ≈ 0.5°); HDR
finite, non-negative, ≤ S_MAX·E + diffuse + ambient, on the LUT and the analytic path.
§12.10 (degenerate strands) and §12.11 (tangent sign along a folding strand) are geometry
cases: they are checked on ``HairModel`` and in the render.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from support.hair_models import LINE_WIDE
from support.hard_cases import CASES, LUT_EDGE_SIZE, LUT_EDGES, m_peak, n_bound
from support.probe import assert_close, azimuthal_gpu, f64, marschner_chain

from marschner_wgpu import MarschnerParams
from marschner_wgpu import reference as ref
from marschner_wgpu.errors import HairFileError
from marschner_wgpu.hair import HairModel, decode_hair, encode_hair
from marschner_wgpu.model import dual
from marschner_wgpu.wgsl.layout import const_value

CASE_IDS = [c.name for c in CASES]
CONT_CASES = [c for c in CASES if c.continuity]
CONT_IDS = [c.name for c in CONT_CASES]


def reference_radiance(case):
    """S·cos θ_i from the vectors, per triple and colour, as the render computes it."""
    L, V, T = case.arrays()
    a = ref.hair_angles(L, V, T)
    sin_i, sin_r, cos_phi = a[..., 0], a[..., 1], a[..., 2]
    th_i, th_r = ref.safe_asin(sin_i), ref.safe_asin(sin_r)
    s = ref.scattering(th_i, th_r, ref.safe_acos(cos_phi), case.params)
    return a, s * ref.safe_sqrt(1 - sin_i**2)[..., None]


# --- level 1: the float64 reference -----------------------------------------------------------


@pytest.mark.parametrize("case", CASES, ids=CASE_IDS)
def test_reference_angles_finite_and_in_range(case):
    a, _ = reference_radiance(case)
    assert np.isfinite(a).all()
    assert (np.abs(a[..., :3]) <= 1).all() and (a[..., 3] >= 0).all() and (a[..., 3] <= 1).all()


@pytest.mark.parametrize("case", CASES, ids=CASE_IDS)
def test_reference_radiance_finite_nonnegative_bounded(case):
    _, s = reference_radiance(case)
    assert np.isfinite(s).all() and (s >= 0).all() and (s <= ref.S_MAX).all(), case.spec_item


@pytest.mark.parametrize("case", CASES, ids=CASE_IDS)
def test_reference_lobes_finite_nonnegative(case):
    L, V, T = case.arrays()
    a = ref.hair_angles(L, V, T)
    th_d = 0.5 * (ref.safe_asin(a[..., 1]) - ref.safe_asin(a[..., 0]))
    n = ref.azimuthal(ref.safe_acos(a[..., 2]), th_d, case.params, phi_h=0.3)
    m = ref.longitudinal(ref.safe_asin(a[..., 0]), ref.safe_asin(a[..., 1]), case.params)
    for x in (n, m):
        assert np.isfinite(x).all() and (x >= 0).all()
    assert (n <= 3 / (2 * ref.DPHI_MIN) + 1e3).all()


@pytest.mark.parametrize("case", CONT_CASES, ids=CONT_IDS)
def test_reference_continuity(case):
    for td_a, phi_a, td_b, phi_b in case.continuity:
        a = ref.azimuthal(phi_a, td_a, case.params)
        b = ref.azimuthal(phi_b, td_b, case.params)
        np.testing.assert_allclose(a, b, atol=2e-4, err_msg=case.name)


def test_plain_trt_at_the_caustic_is_capped_not_infinite():
    """The cap of DPHI_MIN is the documented bound of plain N_TRT per root."""
    case = {c.name: c for c in CASES}["trt_caustic_plain"]
    _, phi_c, _, _ = ref.trt_caustic(np.array(case.params.eta), case.params)
    phi = float(phi_c) + np.linspace(-1e-9, 1e-9, 201)
    n = ref.azimuthal(phi, 0.0, case.params)[:, 2, 0]
    assert np.isfinite(n).all() and n.max() <= 3 / (2 * ref.DPHI_MIN)


def test_tangent_sign_flip_moves_the_r_highlight():
    """§12.11: flipping T mirrors θ (sin θ → −sin θ); R is shifted by α_R toward the tip, so
    the sign matters and a flipped strip would move its highlight to the other side."""
    p = CASES[0].params
    th = np.linspace(-0.6, 0.6, 2001)
    m_r = ref.longitudinal(th, th, p)[:, 0]
    m_r_flipped = ref.longitudinal(-th, -th, p)[:, 0]
    assert th[np.argmax(m_r)] == pytest.approx(p.alphas_rad[0], abs=1e-3)
    assert th[np.argmax(m_r_flipped)] == pytest.approx(-p.alphas_rad[0], abs=1e-3)


# --- level 2: the WGSL functions --------------------------------------------------------------

#: mw_hair_angles in f32: dot products and one inverseSqrt, ≈ 8 roundings (as
#: test_wgsl_functions' generic tolerance).
ANGLES_ATOL = 5e-6
#: cos φ where |L⊥|²|V⊥|² < 1e-6 (L or V within ≈ 1.8° of ±T): |L⊥| is f32 cancellation
#: noise (≈ 1e-7) and cos φ ≈ noise/√(|L⊥|²|V⊥|² + ε); physically cos φ is undefined there.
COS_PHI_DEGENERATE_ATOL = 3e-3
#: N_p in f32 against f64 at the same inputs (test_wgsl_functions._lobe_tolerance).
N_ATOL, N_RTOL = 1e-7, 3e-5
#: Points within this of the plain-TRT caustic φ_c are not compared (the lobe is singular,
#: f32 cannot follow f64; test_wgsl_functions._near_caustic) — only checked bounded.
CAUSTIC_EXCLUDE = 2e-3


@pytest.fixture(scope="module")
def gpu_chain(device):
    """Every case's triples through the GPU chain in one dispatch; results by case name."""
    arrays = [c.arrays() for c in CASES]
    L, V, T = (np.concatenate([a[k] for a in arrays]) for k in range(3))
    params = [c.params for c, a in zip(CASES, arrays, strict=True) for _ in range(len(a[0]))]
    out = marschner_chain(L, V, T, params)
    res, lo = {}, 0
    for c, a in zip(CASES, arrays, strict=True):
        hi = lo + len(a[0])
        res[c.name] = {k: v[lo:hi] for k, v in out.items()}
        lo = hi
    return res


def _assert_finite(name, **arrays):
    for key, a in arrays.items():
        bad = ~np.isfinite(a)
        assert not bad.any(), f"{name}: {key} has {int(bad.sum())} NaN/inf values: {a}"


@pytest.mark.parametrize("case", CASES, ids=CASE_IDS)
def test_gpu_hair_angles_match_reference(gpu_chain, case):
    got = gpu_chain[case.name]["angles"]
    _assert_finite(case.name, angles=got)
    assert (np.abs(got[:, :3]) <= 1).all() and (got[:, 3] >= 0).all() and (got[:, 3] <= 1).all()
    L, V, T = (f64(x) for x in case.arrays())
    want = ref.hair_angles(L, V, T)
    lp = L - want[:, :1] * T
    vp = V - want[:, 1:2] * T
    den2 = np.sum(lp * lp, -1) * np.sum(vp * vp, -1)
    tol = np.full(got.shape, ANGLES_ATOL)
    tol[den2 < 1e-6, 2] = COS_PHI_DEGENERATE_ATOL
    assert_close(f"{case.name}: mw_hair_angles", got, want, tol)


@pytest.mark.parametrize("case", CASES, ids=CASE_IDS)
def test_gpu_lobes_match_reference_and_are_bounded(gpu_chain, case):
    r = gpu_chain[case.name]
    p = case.params
    theta, ang, m, n = r["theta"], r["angles"], r["M"], r["N"]
    _assert_finite(case.name, theta=theta, M=m, N=n)
    assert (m >= 0).all() and (n >= 0).all(), f"{case.name}: negative lobe"
    assert (m <= m_peak(p) * (1 + 1e-5)).all(), f"{case.name}: M above its peak: {m}"
    assert (n <= n_bound(p)).all(), f"{case.name}: N above its bound: {n.max()}"
    # M: the reference at the GPU's f32 θ_i, θ_r; exp(−u) turns the ≈ 4 roundings of u into
    # a relative error (test_wgsl_functions._exp_rtol).
    want_m = ref.longitudinal(theta[:, 0], theta[:, 1], p)
    th_h = 0.5 * (theta[:, 0] + theta[:, 1])[:, None]
    u = (th_h - np.array(p.alphas_rad)) ** 2 / (2 * np.array(p.betas_rad) ** 2)
    assert_close(f"{case.name}: mw_longitudinal", m, want_m, 1e-37, 1e-6 * (4 + 4 * u))
    # N: the reference at the GPU's f32 φ and cos θ_d.
    want_n = ref.azimuthal_cos(theta[:, 2], ang[:, 3], p)
    ep = ref.bravais_indices(p.eta, ang[:, 3])[:, 0]
    _, phi_c, _, _ = ref.trt_caustic(ep, p)
    near = (ep < 2.0) & (np.abs(theta[:, 2] - phi_c) < CAUSTIC_EXCLUDE)
    keep = ~near if p.trt == "plain" else np.ones(len(near), bool)
    # (trt_caustic_plain sits entirely on the caustic: only the bounds above apply there)
    assert_close(f"{case.name}: mw_azimuthal", n[keep], want_n[keep],
                 N_ATOL + N_RTOL * np.abs(want_n[keep]))


#: Continuity on the GPU: the two sides are 2e-6 (or 2e-7) apart in θ_d or φ, but the f32
#: inputs and c = asin(1/η') (3.4e-6) move the TT support edge by a few 1e-6 rad, where N_TT
#: rises from 0 like √δφ: 2e-4 (as the reference test) covers it.
GPU_CONTINUITY_ATOL = 2e-4


@pytest.mark.parametrize("case", CONT_CASES, ids=CONT_IDS)
def test_gpu_continuity(device, case):
    c = np.array(case.continuity)
    phi = np.concatenate([c[:, 1], c[:, 3]])
    cos_d = np.cos(np.concatenate([c[:, 0], c[:, 2]]))
    n = azimuthal_gpu(phi, cos_d, case.params)
    k = len(c)
    assert_close(f"{case.name}: mw_azimuthal continuity", n[:k], n[k:], GPU_CONTINUITY_ATOL)
    # and both sides agree with the reference at their f32 inputs
    want = ref.azimuthal_cos(f64(phi), f64(cos_d), case.params)
    assert_close(f"{case.name}: mw_azimuthal vs reference", n, want, 1e-6, 1e-4)


# --- level 3: the baked LUTs --------------------------------------------------------------


def _unique_params():
    seen = {}
    for c in CASES:
        seen.setdefault(c.params.content_hash, (c.name, c.params))
    return list(seen.values())


@pytest.mark.parametrize("fmt", ["rgba16float", "rgba32float"])
@pytest.mark.parametrize(("name", "params"), _unique_params(), ids=[n for n, _ in _unique_params()])
def test_baked_luts_finite_nonnegative_bounded(device, name, params, fmt):
    from marschner_wgpu.bake import bake_luts

    arrays = bake_luts(params, m_size=16, n_size=16, format=fmt).to_numpy()
    for key in ("M", "N_R", "N_TT", "N_TRT"):
        a = arrays[key].astype(np.float64)
        assert np.isfinite(a).all(), f"{name} {fmt}: {key} has NaN/inf"
        assert (a >= 0).all(), f"{name} {fmt}: {key} negative (min {a.min()})"
        assert (a <= ref.LUT_VALUE_MAX).all(), f"{name} {fmt}: {key} above LUT_VALUE_MAX"
    assert (arrays["M"][..., 3] <= 1.0).all()  # cos θ_d
    assert (arrays["M"][..., :3] <= m_peak(params) * (1 + 1e-3)).all()  # f16 rounds ±5e-4


# --- level 3: the LUT edges, LUT read against the analytic path (issue 15) ------------------

EDGE_IDS = [e.name for e in LUT_EDGES]
_edge_bakes: dict[tuple, dict] = {}


def _edge_arrays(edge, source: str) -> dict:
    """The edge's LUTs at 256², default format and N axis, as float64 arrays (cached)."""
    key = (edge.params.content_hash, edge.supersample, source)
    if key not in _edge_bakes:
        if source == "gpu":
            from marschner_wgpu.bake import bake_luts

            a = bake_luts(edge.params, LUT_EDGE_SIZE, LUT_EDGE_SIZE,
                          supersample=edge.supersample).to_numpy()
        else:
            from marschner_wgpu import lut

            a = lut.bake_numpy(edge.params, LUT_EDGE_SIZE, LUT_EDGE_SIZE,
                               supersample=edge.supersample)
        _edge_bakes[key] = {k: v.astype(np.float64) if v.dtype.kind == "f" else v
                            for k, v in a.items()}
    return _edge_bakes[key]


def _check_edge(edge, source: str) -> None:
    got = edge.measure(_edge_arrays(edge, source), edge.params)
    assert got <= edge.bound, (
        f"LUT edge {edge.name} ({edge.what}), {source} bake at {LUT_EDGE_SIZE}²: measured "
        f"{got:.4g} > stated bound {edge.bound} (measured {edge.measured} when the bound was "
        f"set; docs/lut-format.md)")


@pytest.mark.parametrize("edge", [e for e in LUT_EDGES if e.supersample == 1],
                         ids=[e.name for e in LUT_EDGES if e.supersample == 1])
def test_lut_edge_within_its_bound_numpy_bake(edge):
    """The float64 reference bake (stored as float32). Supersampled edges only on the GPU
    (a 256² NumPy bake at k = 4 takes ≈ 10 s; the GPU bake matches it, tests/bake)."""
    _check_edge(edge, "numpy")


@pytest.mark.parametrize("edge", LUT_EDGES, ids=EDGE_IDS)
def test_lut_edge_within_its_bound_gpu_bake(device, edge):
    """The GPU bake in the default rgba16float (what a default render samples)."""
    _check_edge(edge, "gpu")


def test_m_grazing_is_read_at_the_end_point_texels():
    """No reachable angle is clamped to a centre it does not belong to: θ = ±90° are texel
    centres of both M axes, so the grazing corner reads its own texel, and between the last
    two centres the read interpolates (format 1 held the 84.93° texel for every θ above)."""
    from marschner_wgpu import lut
    from marschner_wgpu.lut import sampling

    a = _edge_arrays(LUT_EDGES[0], "numpy")
    th = lut.texel_centers_theta(LUT_EDGE_SIZE)
    assert (th[0], th[-1]) == (-math.pi / 2, math.pi / 2)
    corner = sampling.sample_m_theta(a, -math.pi / 2, math.pi / 2)
    np.testing.assert_array_equal(corner, a["M"][-1, 0])
    mid = sampling.sample_m_theta(a, -math.pi / 2, 0.5 * (th[-1] + th[-2]))
    np.testing.assert_allclose(mid, 0.5 * (a["M"][-1, 0] + a["M"][-2, 0]), rtol=1e-12)


def test_lut_edges_are_documented_with_their_bounds():
    """docs/lut-format.md lists every LUT edge by name with its stated bound."""
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[2] / "docs" / "lut-format.md").read_text("utf-8")
    rows = {line.split("|")[1].strip(): line for line in doc.splitlines()
            if line.startswith("| `")}
    for e in LUT_EDGES:
        row = rows.get(f"`{e.name}`")
        assert row is not None, f"docs/lut-format.md has no row for the LUT edge {e.name}"
        assert f"≤ {e.bound:g}" in row, f"{e.name}: the row does not state ≤ {e.bound:g}: {row}"


# --- level 4: the render paths ------------------------------------------------------------

SHADINGS = ["lut", "analytic"]
RENDER_E = 2.0
K_D = 0.3
AMBIENT = (0.02, 0.03, 0.04)
DIFFUSE = (0.25, 0.15, 0.08)
#: The far camera: D along V, 1.5° field of view, a strand 3 long; every fragment's V is
#: within atan(1.5/D) ≈ 0.43° of the case's V.
CAM_D = 200.0
CAM_FOV = 1.5
STRAND_HALF = 1.5


def _vec(v) -> str:
    return "[" + ", ".join(repr(float(x)) for x in v) + "]"


def _unit(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def _least_aligned_axis(v):
    return np.eye(3)[int(np.argmin(np.abs(v)))]


def _base_scene(shading: str, *extra: str, size: int = 32):
    from marschner_wgpu.scene import assets_dir, load_scene

    return load_scene(assets_dir() / "scenes" / "physics_strand.toml", overrides=[
        f"render.width={size}", f"render.height={size}", "render.msaa=1",
        "render.lut_size=32", f"render.shading={shading}", "effects.auto_cull=false",
        "effects.diffuse=true", "effects.ambient=true", f"material.diffuse_strength={K_D}",
        f"material.diffuse_color={_vec(DIFFUSE)}", f"material.ambient_color={_vec(AMBIENT)}",
        *extra])


def render_path(renderer, model, scene):
    """``render_hair`` on the scene's own shading path."""
    result = renderer.render_hair(model, scene)
    assert result.plan.shading == scene.render.shading  # no silent fallback to another path
    return result


def triple_scene(L, V, T, params, shading, intensity=RENDER_E):
    """A scene and a one-strand model whose fragments see (L, V, T): strand along T through
    the origin, light toward L, eye at CAM_D·V looking at the origin. T ∥ V would be seen
    end-on (no fragments): T is then tilted by 0.02 rad across V. A strand at a small angle
    to V is made longer (up to CAM_D), so that its projection spans ≈ 2·STRAND_HALF and
    covers the image while every fragment's V stays within ≈ 0.5° of V."""
    import dataclasses

    L, V, T = _unit(L), _unit(V), _unit(T)
    if np.linalg.norm(np.cross(T, V)) < 0.015:
        w = np.cross(V, _least_aligned_axis(V))
        T = _unit(T + 0.02 * _unit(w))
    half = min(STRAND_HALF / float(np.linalg.norm(np.cross(T, V))), 0.5 * CAM_D)
    s = np.linspace(-half, half, 7)
    model = HairModel(points=s[:, None] * T[None, :], counts=[len(s)], **LINE_WIDE)
    scene = _base_scene(shading, f"lights[0].direction={_vec(L)}",
                        f"lights[0].intensity={intensity}", f"camera.eye={_vec(CAM_D * V)}",
                        "camera.target=[0.0, 0.0, 0.0]", f"camera.fov_deg={CAM_FOV}",
                        f"camera.up={_vec(_least_aligned_axis(V))}")
    scene = scene.replace(material=dataclasses.replace(scene.material, params=params))
    return model, scene


_dual_tables: dict[str, dict] = {}


def _dual_table(params):
    """The float64 dual table (``model.dual``) of these parameters (cached: ≈ 3 s each)."""
    if params.content_hash not in _dual_tables:
        _dual_tables[params.content_hash] = dual.dual_table(params)
    return _dual_tables[params.content_hash]


def environment(params, theta_r) -> np.ndarray:
    """The environment term (``effects.ambient`` under Marschner shading, docs/model.md
    "Environment light") of a fibre seen at θ_r under the uniform sky AMBIENT, unshadowed
    (n = 0), from the float64 dual table: (..., 3)."""
    theta_r = np.asarray(theta_r, dtype=np.float64)
    rows = dual.dual_rows_at(_dual_table(params), theta_r, ("a_f", "a_b", "A_b"))
    return dual.dual_environment(AMBIENT, rows["a_f"], rows["a_b"], rows["A_b"],
                                 np.zeros(theta_r.shape))


def hdr_bound(intensity: float, params) -> np.ndarray:
    """Per channel: S_MAX·E·cos θ_i + k_d·cos θ_i·diffuse·E + the environment term at its
    largest over θ_r (white hair, cos ≤ 1), capped at the HDR target's MW_HDR_MAX = 65504;
    2e-3 relative for f16 storage. The environment term AMBIENT·(ā_f + ā_b + d_b Ā_b) can
    exceed AMBIENT by the local backscatter d_b Ā_b."""
    env = environment(params, dual.dual_texel_centers()).max(axis=0)
    b = ref.S_MAX * intensity + K_D * np.array(DIFFUSE) * intensity + env
    return np.minimum(b * (1 + 2e-3), 65504.0)


#: A drawn pixel holds at least this fraction of the environment term at the case's θ_r: the
#: fragments see θ_r to within ≈ 0.5° (CAM_D), the dual rows are interpolated on a 64-texel
#: axis, the HDR target is f16.
ENV_DRAWN_FRACTION = 0.9


@pytest.mark.parametrize("shading", SHADINGS)
@pytest.mark.parametrize("case", CASES, ids=CASE_IDS)
def test_render_case_directions_finite_nonnegative_bounded(renderer, case, shading):
    L, V, T = case.arrays()
    theta_r = ref.safe_asin(ref.hair_angles(f64(L), f64(V), f64(T))[:, 1])
    bound = hdr_bound(RENDER_E, case.params)
    for i in range(len(L)):
        model, scene = triple_scene(L[i], V[i], T[i], case.params, shading)
        result = render_path(renderer, model, scene)
        # unshadowed (n = 0) and on lines, as environment() and the floor below assume
        assert result.plan.ambient and result.plan.shadows == "none"
        assert result.plan.primitive == "line"
        hdr = result.hdr[..., :3].astype(np.float64)
        where = f"{case.name} triple {i} ({shading})"
        assert np.isfinite(hdr).all(), f"{where}: non-finite HDR"
        assert (hdr >= 0).all(), f"{where}: negative HDR {hdr.min()}"
        assert (hdr <= bound).all(), f"{where}: HDR {hdr.max()} above bound {bound}"
        # The environment term alone (unshadowed: physics_strand.toml) puts every hair pixel
        # (coverage 1: LINE_WIDE, lines) near its value at the case's θ_r: the strand was drawn.
        floor = ENV_DRAWN_FRACTION * environment(case.params, theta_r[i]).min()
        assert floor > 0, f"{where}: no environment term to detect the strand by"
        assert (hdr.max(axis=-1) >= floor).sum() >= 3, f"{where}: nothing drawn (< {floor:.3g})"


@pytest.mark.parametrize("shading", SHADINGS)
def test_render_huge_irradiance_clamps_in_the_f16_target(renderer, shading):
    """§12.9 at the render: S·E far above 65504 is clamped (MW_HDR_MAX, and MW_OIT_RADIANCE_MAX
    for the OIT-blended hair), never inf. The plain
    TRT caustic (S·cos θ_i ≈ 4.9 in the reference) under the largest accepted irradiance."""
    case = {c.name: c for c in CASES}["trt_caustic_plain"]
    L, V, T = case.arrays()
    model, scene = triple_scene(L[1], V[1], T[1], case.params, shading, intensity=1e6)
    assert reference_radiance(case)[1][1].max() * 1e6 > 10 * 65504.0
    result = render_path(renderer, model, scene)
    hdr = result.hdr[..., :3].astype(np.float64)
    assert np.isfinite(hdr).all() and (hdr >= 0).all() and (hdr <= 65504.0).all()
    # The hair is blended by weighted blended OIT since issue 17 (coverage), which clamps a
    # fragment's radiance at MW_OIT_RADIANCE_MAX so that its f16 sums stay finite.
    assert hdr.max() == const_value("MW_OIT_RADIANCE_MAX", "mw_oit.wgsl")
    assert result.image[..., :3].max() == 255


# --- §12.10: degenerate strands -------------------------------------------------------------

DEGENERATE_STRANDS = {
    "zero_length_segment": [[0.2, -0.6, 0.0], [0.2, -0.2, 0.0], [0.2, -0.2, 0.0],
                            [0.2, 0.2, 0.0], [0.2, 0.6, 0.0]],
    "repeated_points": [[-0.2, -0.6, 0.0]] * 3 + [[-0.2, 0.0, 0.0]] * 4 + [[-0.2, 0.6, 0.0]] * 3,
    "one_point": [[0.5, 0.0, 0.0]],
    "all_identical": [[-0.5, 0.1, 0.0]] * 4,
    "float32_ulp_apart": [[0.0, 0.5, 0.0], [0.0, float(np.nextafter(np.float32(0.5),
                                                                    np.float32(1))), 0.0],
                          [0.4, 0.5, 0.0]],
    "exact_hairpin": [[0.6, -0.5, 0.0], [0.6, 0.0, 0.0], [0.6, -0.5, 0.0]],
}


def _degenerate_model():
    strands = [np.array(v, dtype=np.float64) for v in DEGENERATE_STRANDS.values()]
    return HairModel(points=np.concatenate(strands), counts=[len(s) for s in strands],
                     **LINE_WIDE)


def test_degenerate_strand_tangents_are_unit_and_root_to_tip():
    model = _degenerate_model()
    t = model.tangents().astype(np.float64)
    assert np.isfinite(t).all()
    np.testing.assert_allclose(np.linalg.norm(t, axis=1), 1.0, atol=1e-6)
    off = model.offsets
    names = list(DEGENERATE_STRANDS)
    for k in (names.index("zero_length_segment"), names.index("repeated_points")):
        # every point of a straight strand, repeated points included, points root → tip (+y)
        np.testing.assert_allclose(t[off[k]:off[k + 1]], [[0, 1, 0]] * (off[k + 1] - off[k]),
                                   atol=1e-6)
    kept, skipped = model.drawable()
    assert skipped == 2  # the one-point strand and the all-identical strand
    assert kept.n_strands == model.n_strands - 2
    assert np.isfinite(kept.tangents()).all()


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_coordinates_are_a_clear_error(bad):
    pts = np.array([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 2.0, 0.0]])
    pts[1, 2] = bad
    with pytest.raises(ValueError, match=r"HairModel\.points\[1\] is not finite"):
        HairModel(points=pts, counts=[3])
    # the same point in a HAIR file: HairFileError naming the point and its byte offset
    data = bytearray(encode_hair(HairModel(points=np.nan_to_num(pts, posinf=0, neginf=0),
                                           counts=[3])))
    off = 128 + 12 * 1 + 8  # header, point 0, then z of point 1
    data[off:off + 4] = np.float32(bad).tobytes()
    kind = "NaN" if np.isnan(bad) else "infinite"
    with pytest.raises(HairFileError, match=f"point 1 is {kind}.*byte offset {128 + 12}"):
        decode_hair(bytes(data))


@pytest.mark.parametrize("primitive", ["line", "ribbon"])
@pytest.mark.parametrize("shading", SHADINGS)
def test_degenerate_strands_render_finite(renderer, shading, primitive):
    """Lines, and the camera-facing ribbons of issue 17 (each quad is built from its
    segment's screen direction and the miter with its neighbours: a zero-length segment or
    an exact hairpin has no direction of its own)."""
    from marschner_wgpu.render import RenderError

    model = _degenerate_model()
    scene = _base_scene(shading, "lights[0].direction=[0.0, 1.0, 0.3]",
                        f"lights[0].intensity={RENDER_E}", f"render.primitive={primitive}",
                        size=64)
    result = render_path(renderer, model, scene)
    assert result.plan.primitive == primitive
    hdr = result.hdr[..., :3].astype(np.float64)
    bound = hdr_bound(RENDER_E, scene.material.params)
    assert np.isfinite(hdr).all() and (hdr >= 0).all() and (hdr <= bound).all()
    assert (hdr.max(axis=-1) > 0).sum() > 20
    # A corrupt model (a HairModel validates, so simulate one) is refused, not drawn as NaN.
    corrupt = HairModel(points=[[0, 0, 0], [0, 1, 0]], counts=[2])
    object.__setattr__(corrupt, "points", np.array([[0, 0, 0], [np.nan, 1, 0]], np.float32))
    with pytest.raises(RenderError, match=r"points\[1\].*not finite"):
        renderer.render_hair(corrupt, scene)


# --- §12.11: the tangent sign along a strand that folds back ----------------------------------

ZZ_W = 128
ZZ_FOV = 30.0
ZZ_EYE = 3.0
#: Fold vertices of the zig-zag in the z = 0 plane; each leg is subdivided into 8 segments,
#: so a leg's middle point (a vertex) has exactly the leg's direction as its tangent.
ZZ_FOLDS = [(-0.6, 0.35), (0.6, 0.25), (-0.6, 0.15), (0.6, 0.05), (-0.6, -0.05), (0.6, -0.15),
            (-0.6, -0.25)]
ZZ_SUB = 8


def _zigzag():
    pts = [np.array([*ZZ_FOLDS[0], 0.0])]
    for (x0, y0), (x1, y1) in zip(ZZ_FOLDS[:-1], ZZ_FOLDS[1:], strict=True):
        for k in range(1, ZZ_SUB + 1):
            f = k / ZZ_SUB
            pts.append(np.array([x0 + f * (x1 - x0), y0 + f * (y1 - y0), 0.0]))
    return np.array(pts)


def test_zigzag_tangents_follow_each_leg_root_to_tip():
    pts = _zigzag()
    t = HairModel(points=pts, counts=[len(pts)]).tangents().astype(np.float64)
    for j in range(len(ZZ_FOLDS) - 1):
        leg = _unit(np.subtract([*ZZ_FOLDS[j + 1], 0], [*ZZ_FOLDS[j], 0]))
        inner = t[j * ZZ_SUB + 1:(j + 1) * ZZ_SUB]  # the leg's points between its folds
        np.testing.assert_allclose(inner @ leg, 1.0, atol=1e-6, err_msg=f"leg {j}")
    for j in range(1, len(ZZ_FOLDS) - 1):  # a fold's tangent points back along neither leg
        i = j * ZZ_SUB
        u_in, u_out = _unit(pts[i] - pts[i - 1]), _unit(pts[i + 1] - pts[i])
        assert t[i] @ u_in >= 0 and t[i] @ u_out >= 0


def _zigzag_render(renderer, pts, params):
    """R only, no filler: light at θ_i = 2α_R for a leg along +x, so +x legs (θ_h = α_R, the
    R peak) are bright and −x legs (θ_h = −α_R, 2β_R off the peak, ≈ e⁻² of it) dim."""
    a2 = 2 * params.alphas_rad[0]
    light = np.array([math.sin(a2), 0.0, math.cos(a2)])
    from marschner_wgpu.scene import assets_dir, load_scene

    scene = load_scene(assets_dir() / "scenes" / "physics_strand.toml", overrides=[
        f"render.width={ZZ_W}", f"render.height={ZZ_W}", "render.msaa=1", "render.lut_size=128",
        "render.shading=lut", "effects.auto_cull=false", "effects.diffuse=false",
        "effects.ambient=false", 'effects.lobes=["R"]', f"lights[0].direction={_vec(light)}",
        "lights[0].intensity=1.0", f"camera.eye=[0.0, 0.0, {ZZ_EYE}]",
        f"camera.fov_deg={ZZ_FOV}"])
    hdr = renderer.render_hair(HairModel(points=pts, counts=[len(pts)], **LINE_WIDE), scene).hdr
    return hdr[..., :3].astype(np.float64), light


def _leg_midpoints_measured_and_expected(hdr, pts, light, params):
    f = 1.0 / math.tan(math.radians(ZZ_FOV) / 2)
    measured, consistent, flipped, mid_y = [], [], [], []
    for j in range(len(ZZ_FOLDS) - 1):
        mid = pts[j * ZZ_SUB + ZZ_SUB // 2]
        mid_y.append(mid[1])
        col = (mid[0] * f / ZZ_EYE + 1) / 2 * ZZ_W - 0.5
        row = (1 - mid[1] * f / ZZ_EYE) / 2 * ZZ_W - 0.5
        r, c = int(round(row)), int(round(col))
        measured.append(hdr[r - 1:r + 2, c - 1:c + 2, 0].max())
        leg = _unit(pts[(j + 1) * ZZ_SUB] - pts[j * ZZ_SUB])
        view = _unit(np.array([0.0, 0.0, ZZ_EYE]) - mid)
        out = []
        for T in (leg, -leg):
            a = ref.hair_angles(light, view, T)
            ti, tr = ref.safe_asin(a[0]), ref.safe_asin(a[1])
            m_r = ref.longitudinal(ti, tr, params)[0]
            n_r = ref.azimuthal(ref.safe_acos(a[2]), 0.5 * (tr - ti), params)[0, 0]
            s = min(m_r * n_r / max(a[3] ** 2, ref.COS2_THETA_D_MIN), ref.S_MAX)
            out.append(s * math.sqrt(1 - a[0] ** 2))
        consistent.append(out[0])
        flipped.append(out[1])
    return np.array(measured), np.array(consistent), np.array(flipped), np.array(mid_y)


@pytest.mark.parametrize("reverse", [False, True], ids=["root_first", "tip_first"])
def test_zigzag_r_highlight_is_on_the_side_of_the_root_to_tip_tangent(renderer, reverse):
    """Every leg's R radiance matches the reference for its root → tip tangent (within 3 %:
    a 128² LUT interpolated, f16 HDR) and not the flipped tangent (≈ 7× apart). Reversing
    the point order (tip first) swaps which legs are bright."""
    params = MarschnerParams()
    pts = _zigzag()[::-1].copy() if reverse else _zigzag()
    hdr, light = _zigzag_render(renderer, pts, params)
    assert np.isfinite(hdr).all()
    got, want, wrong, mid_y = _leg_midpoints_measured_and_expected(hdr, pts, light, params)
    assert (np.abs(want - wrong) > 0.5 * np.maximum(want, wrong)).all()  # distinguishable
    np.testing.assert_allclose(got, want, rtol=0.03, err_msg="R radiance per leg")
    # Bright legs, top to bottom: the top leg runs +x root → tip (bright); written tip first
    # the same leg runs −x, so every position swaps.
    bright = (got > np.sqrt(want * wrong))[np.argsort(-mid_y)]
    expected = np.array([True, False] * 3)
    assert np.array_equal(bright, ~expected if reverse else expected), bright
