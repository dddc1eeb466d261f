"""Shading paths of the hair pass (issue 5): ``render.shading = "analytic"`` (M and N per
fragment, eccentricity in a per-strand frame), ``render.n_axis = "phi"`` (a φ-axis N LUT) and
vertex-rate shading, each against the float64 reference and against each other.

The physics scene is the one of ``tests/test_render.py`` (one straight strand along +x in row
64 of a 128² image, one directional light) with the light moved near the eye (φ ≈ 10°, close to
back-scattering), so that TRT, the lobe eccentricity changes, is a large part of every pixel
(at test_render's light, φ ≈ 117°, where N_TRT is 0). "Relative" errors are
|Δ| / (|want| + FLOOR).
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from support.probe import (
    HARD_STRANDS,
    PARAM_SETS,
    PHYS_EYE,
    PHYS_W,
    bundled_scene,
    channels,
    check_channel,
    physics_pixels,
    physics_setup,
)

from marschner_wgpu import MarschnerParams, bake, gpu, lut, wgsl
from marschner_wgpu import reference as ref
from marschner_wgpu.errors import LutFormatError
from marschner_wgpu.hair import HairModel
from marschner_wgpu.hair import cross_section as analytic
from marschner_wgpu.lut import sampling
from marschner_wgpu.render import Renderer, RenderError, luts_from_arrays

pytestmark = pytest.mark.gpu

T_STRAND = np.array([1.0, 0.0, 0.0])
#: Toward the light: φ = atan(0.18/1.0) ≈ 10° from the view direction's azimuth.
L_TEST = np.array([0.3, 0.18, 1.0]) / np.linalg.norm([0.3, 0.18, 1.0])
#: Irradiance: ten times test_render's, so that the pixels (≈ 0.01–0.6) sit well above FLOOR.
E_TEST = 20.0
#: f16 HDR target: lavapipe rounds f32 → f16 toward zero (test_render's flat test), ≤ 2^-10
#: relative per render; a comparison of two renders carries two of them.
F16_TARGET = 2.0**-10
#: f16 LUT storage: round to nearest, 2^-11 relative per texel (test_bake).
F16_LUT = 2.0**-11


def _directions(p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    V = np.array([0.0, 0.0, PHYS_EYE]) - p
    V /= np.linalg.norm(V, axis=1, keepdims=True)
    return np.broadcast_to(L_TEST, V.shape), V, np.broadcast_to(T_STRAND, V.shape)


def _angles(p):
    return ref.hair_angles(*_directions(p))


def _spec(p, s_fn):
    """S·E·cos θ_i at world points p, S = s_fn(angles, p) (n, 3)."""
    ang = _angles(p)
    return s_fn(ang, p) * E_TEST * np.sqrt(1.0 - ang[:, 0] ** 2)[:, None]


def _exact(params, phi_h_fn=None):
    def s(ang, p):
        ti, tr = np.arcsin(ang[:, 0]), np.arcsin(ang[:, 1])
        phi_h = None if phi_h_fn is None else phi_h_fn(p)
        return ref.scattering(ti, tr, np.arccos(ang[:, 2]), params, phi_h)
    return s


def host_lut_scattering(arrays, n_axis="cos_phi"):
    """S(angles, p) as the LUT path reads host LUT arrays (``lut.sampling``: float64 bilinear,
    clamp to edge), for :func:`_spec`."""
    fn = sampling.lut_scattering_phi if n_axis == "phi" else sampling.lut_scattering
    return lambda ang, p=None: fn(arrays, ang)


def _rel(got, want, floor):
    return np.abs(got - want) / (np.abs(want) + floor)


#: Absolute floor of the relative errors (radiance units; the strand's pixels are 0.05–0.6).
FLOOR = 0.02


def _phys(renderer, *overrides, lut_size=256, model_scene=None):
    model, scene, y0, f = model_scene or physics_setup(lut_size, diffuse=False)
    light = f"lights[0].direction=[{L_TEST[0]}, {L_TEST[1]}, {L_TEST[2]}]"
    scene = scene.with_overrides([light, f"lights[0].intensity={E_TEST}", *overrides])
    result = renderer.render_hair(model, scene)
    cols, got, p = physics_pixels(result, y0, f)
    assert len(cols) > 0.5 * PHYS_W
    return result, cols, got.astype(np.float64), p, model, scene


# --- the material uniform ----------------------------------------------------------------------

def test_hair_material_is_the_bake_uniform():
    """The hair passes and the bake bind one struct (its layout: test_uniform_layout.py), so
    one MarschnerParams fills both; only the analytic path reads the eccentricity."""
    assert re.search(r"var<uniform>\s+hair_material\s*:\s*MwMarschnerParams\s*;",
                     wgsl.read("bind_hair.wgsl"))
    assert re.search(r"var<uniform>\s+mw_bake_params\s*:\s*MwMarschnerParams\s*;",
                     wgsl.read("bind_bake.wgsl"))
    p = MarschnerParams(eccentricity=0.9, sigma_a=(0.1, 0.2, 0.3))
    a = bake.marschner_params_array(p)
    assert a.dtype == bake.MARSCHNER_PARAMS_DTYPE and a["eccentricity"] == np.float32(0.9)
    assert np.allclose(a["sigma_a"], (0.1, 0.2, 0.3))


# --- the cross-section frame -------------------------------------------------------------------

def test_vertex_axes_are_unit_perpendicular_and_transported():
    from marschner_wgpu.hair import generate_hair

    m = generate_hair(200, "curly", seed=3)
    a = analytic.vertex_axes(m)
    t = m.tangents()
    assert np.isfinite(a).all()
    np.testing.assert_allclose(np.linalg.norm(a, axis=1), 1.0, atol=1e-6)
    assert np.abs(np.sum(a * t, axis=1)).max() < 1e-6
    # parallel transport: the axis turns no more than the tangent between two vertices
    same = m.strand_ids()[1:] == m.strand_ids()[:-1]
    turn_a = np.arccos(np.clip(np.sum(a[1:] * a[:-1], 1), -1, 1))[same]
    turn_t = np.arccos(np.clip(np.sum(t[1:] * t[:-1], 1), -1, 1))[same]
    assert (turn_a <= turn_t + 1e-3).all()
    # deterministic, and strands get different orientations (golden-ratio rotation)
    assert np.array_equal(a, analytic.vertex_axes(m))
    psi = analytic.strand_angles(5)
    assert psi[0] == 0.0 and len(set(np.round(psi, 6))) == 5


def test_vertex_axes_of_degenerate_strands_are_finite():
    pts = np.array([[0, 0, 0], [0, 0, 0], [0, 0, 1], [0, 0, 1.0],    # repeated points
                    [1, 0, 0], [1, 1, 0], [1, 0, 0.0],                # hairpin
                    [2, 0, 0.0]])                                     # one point
    m = HairModel(points=pts, counts=[4, 3, 1])
    a = analytic.vertex_axes(m)
    assert np.isfinite(a).all()
    np.testing.assert_allclose(np.linalg.norm(a, axis=1), 1.0, atol=1e-6)


def test_mw_half_azimuth_matches_reference(device):
    """GPU/NumPy parity of mw_half_azimuth on random and edge directions (T ∥ L, T ∥ V, axis ∥
    T, axis not ⊥ T), compared through cos 2φ_h (all that η* uses; φ_h itself is defined
    mod π): atol 4e-5 for atan2 of f32 products (lavapipe's atan2 is 2e-5 relative near 0,
    WGPU-NOTES); the degenerate points must give exactly 0."""
    from support.probe import cols, f64, probe

    rng = np.random.default_rng(5)
    n = 512

    def unit(v):
        return v / np.linalg.norm(v, axis=-1, keepdims=True)

    L, V, T, A = (unit(rng.normal(size=(n, 3))) for _ in range(4))
    T[0], L[0] = [0, 1, 0], [0, 1, 0]          # T ∥ L
    T[1], V[1] = [0, 0, 1], [0, 0, -1]         # T ∥ V
    T[2], A[2] = [1, 0, 0], [1, 0, 0]          # axis ∥ T
    L, V, T, A = (f64(x) for x in (L, V, T, A))
    out = probe("o[0] = vec4f(mw_half_azimuth(a.xyz, b.xyz, c.xyz, vec3f(a.w, b.w, c.w)));",
                cols(*L.T, A[:, 0]), cols(*V.T, A[:, 1]), cols(*T.T, A[:, 2]),
                requires="mw_angles.wgsl")[:, 0, 0]
    want = ref.half_azimuth(L, V, T, A)
    assert out[0] == 0 and out[1] == 0 and out[2] == 0
    np.testing.assert_allclose(np.cos(2 * out), np.cos(2 * want), atol=4e-5)


# --- analytic path vs the float64 reference ----------------------------------------------------

#: Analytic HDR vs reference.scattering: the f16 target (2^-10) plus f32 evaluation of the same
#: formulas (tests/test_wgsl_functions.py: ≈ 3e-5 per function) and f32 directions (the
#: fragment's interpolated position vs the pixel centre here, ≈ 1e-6 rad, times ∂ln M/∂θ ≤ 50
#: for β_TT = 3.75°). Measured on lavapipe: 8.1e-4 (a = 1) and 8.4e-4 (a = 0.85).
ANALYTIC_RTOL = 2.5e-3


@pytest.mark.parametrize("eccentricity", [1.0, 0.85])
def test_analytic_matches_reference(renderer, eccentricity):
    result, cols, got, p, model, scene = _phys(
        renderer, "render.shading=analytic", f"material.eccentricity={eccentricity}")
    assert result.plan.passes[:2] != ("bake_m", "bake_n") and "bake_n" not in result.plan.passes
    assert result.plan.constants["hair"]["MW_SHADING"] == 3
    assert result.plan.constants["hair"]["MW_ECCENTRIC"] is (eccentricity < 1)
    params = scene.material.params
    assert params.eccentricity == eccentricity
    axis = analytic.vertex_axes(model)
    assert np.allclose(axis, axis[0])  # straight strand: one axis (here +y, ψ_0 = 0)

    def phi_h(p):
        L, V, T = _directions(p)
        return ref.half_azimuth(L, V, T, np.broadcast_to(axis[0], V.shape))

    want = _spec(p, _exact(params, phi_h if eccentricity < 1 else None))
    err = _rel(got, want, FLOOR)
    assert err.max() < ANALYTIC_RTOL, f"max relative error {err.max():.2e}"
    if eccentricity < 1:
        # the frame matters: φ_h rotated by π/4 (cos 2φ_h → −sin 2φ_h) is far off
        other = _spec(p, _exact(params, lambda q: phi_h(q) + math.pi / 4))
        assert _rel(other, want, FLOOR).max() > 10 * ANALYTIC_RTOL
        round_ = _spec(p, _exact(params))
        assert _rel(round_, want, FLOOR).max() > 10 * ANALYTIC_RTOL  # eccentricity is visible


def test_analytic_and_lut_agree_within_the_measured_lut_error(renderer):
    """|analytic − LUT| ≤ the LUT's own error on these pixels + f16 slack. The LUT's error is
    measured here: S from a float64 bilinear read of lut.bake_numpy (256², the texels the
    pixels use) against reference.scattering. Measured on lavapipe: LUT error 6.7e-4,
    |analytic − LUT| 1.3e-3 (bound 2.7e-3)."""
    a_res, cols, a_got, p, model, scene = _phys(renderer, "render.shading=analytic")
    l_res, l_cols, l_got, _, _, _ = _phys(renderer)
    assert np.array_equal(cols, l_cols)
    params = scene.material.params
    exact = _spec(p, _exact(params))
    host = host_lut_scattering(lut.bake_numpy(params, 256, 256, n_axis="cos_phi"))
    lut_err = _rel(_spec(p, host), exact, FLOOR).max()
    diff = _rel(a_got, l_got, FLOOR).max()
    bound = lut_err + F16_LUT + 2 * F16_TARGET
    assert diff <= bound, f"|analytic − LUT| {diff:.2e} > LUT error {lut_err:.2e} + slack"
    assert diff > 0  # two different paths, not one


def test_eccentricity_changes_only_trt_and_only_in_analytic_mode(renderer):
    def hdr(*o):
        return _phys(renderer, *o)[2]

    ecc = "material.eccentricity=0.85"
    for lobes in ('["R", "TT"]',):
        base = ("render.shading=analytic", f"effects.lobes={lobes}")
        assert np.array_equal(hdr(*base), hdr(*base, ecc)), "eccentricity changed R or TT"
    trt = ("render.shading=analytic", 'effects.lobes=["TRT"]')
    assert np.abs(hdr(*trt) - hdr(*trt, ecc)).max() > 0.01, "eccentricity did not change TRT"
    assert np.array_equal(hdr(), hdr(ecc)), "the LUT path must ignore eccentricity"
    from marschner_wgpu.plan import build_plan

    plan = build_plan(bundled_scene("physics_strand", ecc, "render.shading=lut"))
    assert plan.constants["hair"]["MW_ECCENTRIC"] is False
    assert any(d.effect == "eccentricity" and not d.enabled for d in plan.decisions)




@pytest.mark.parametrize("rate", ["fragment", "vertex"])
def test_hard_geometry_is_finite_with_analytic_shading(renderer, rate):
    model = HairModel(points=np.concatenate(HARD_STRANDS), counts=[len(s) for s in HARD_STRANDS])
    scene = bundled_scene("physics_strand", "render.width=64", "render.height=64",
                   "render.shading=analytic", "material.eccentricity=0.85",
                   "lights[0].direction=[0, 1, 0]", "camera.eye=[0.0, 0.0, 3.0]",
                   f"render.shading_rate={rate}")
    for msaa in (1, 4):
        result = renderer.render_hair(model, scene.with_overrides([f"render.msaa={msaa}"]))
        assert np.isfinite(result.hdr).all()
        assert result.hdr[..., :3].max() > 0


# --- the φ-axis N LUT ------------------------------------------------------------------------

def test_phi_axis_maps_round_trip():
    u = (np.arange(64) + 0.5) / 64
    np.testing.assert_allclose(lut.phi_to_u(lut.u_to_phi(u, 64), 64), u, rtol=0, atol=1e-15)
    np.testing.assert_allclose(lut.phi_to_u(lut.texel_centers_phi(64), 64), u, atol=1e-15)
    np.testing.assert_allclose(lut.texel_centers_phi(4), np.pi * np.array([0, 1, 2, 3]) / 3)


def test_numpy_phi_bake_holds_the_reference_at_its_centres():
    p = MarschnerParams()
    a = lut.bake_numpy(p, 16, 32, n_axis="phi", supersample=1)
    phi = np.pi * np.arange(32) / 31  # LUT format 2: φ = 0 and π are centres
    assert str(a["n_axis"]) == "phi"
    np.testing.assert_allclose(a["phi"], phi, rtol=1e-7)
    np.testing.assert_allclose(a["cos_phi"], np.cos(phi), atol=1e-7)
    # the float64 centres j/31 (the stored axis is their float32 rounding)
    pb, cb = np.broadcast_arrays(phi[None, :], lut.texel_centers_unsigned(32)[:, None])
    n = ref.azimuthal_cos(pb, cb, p)
    np.testing.assert_allclose(a["N_R"], n[..., 0, 0], rtol=1e-6, atol=1e-30)
    np.testing.assert_allclose(a["N_TT"], n[..., 1, :], rtol=1e-6, atol=1e-30)
    np.testing.assert_allclose(a["N_TRT"], n[..., 2, :], rtol=1e-6, atol=1e-30)
    lut.validate_luts(a)


@pytest.mark.parametrize("fmt", bake.FORMATS)
@pytest.mark.parametrize("pset", ["default-rgb-caustic-chord", "single-plain-paper"])
def test_phi_axis_bake_matches_numpy(device, pset, fmt):
    """Same tolerances as tests/test_bake.py (check_channel), every channel, 64²."""
    params = PARAM_SETS[pset]
    luts = bake.bake_luts(params, 64, 64, format=fmt, n_axis="phi")
    # the key ends (…, N axis, dual table size or 0): this bake has no dual table
    assert luts.n_axis == "phi" and luts.key[-2:] == ("phi", 0)
    got = luts.to_numpy()
    want = lut.bake_numpy(params, 64, 64, n_axis="phi")
    for name, w in channels(want, params).items():
        check_channel(name, channels(got, params)[name], w, fmt)
    assert np.array_equal(got["phi"], want["phi"]) and str(got["n_axis"]) == "phi"
    lut.validate_luts(got)


def test_phi_axis_supersampled_bake_matches_numpy(device):
    params = PARAM_SETS["default-rgb-caustic-chord"]
    got = bake.bake_luts(params, 32, 32, format="rgba32float", supersample=2,
                         n_axis="phi").to_numpy()
    want = lut.bake_numpy(params, 32, 32, supersample=2, n_axis="phi")
    for name, w in channels(want, params).items():
        check_channel(name, channels(got, params)[name], w, "rgba32float")


def test_n_axis_is_part_of_the_cache_key_and_validated(device):
    p = MarschnerParams(eta=1.58)
    a = bake.bake_luts(p, 16, 16, n_axis="cos_phi")
    b = bake.bake_luts(p, 16, 16, n_axis="phi")
    assert a is not b and a.n_axis == "cos_phi" and b.n_axis == "phi"
    assert bake.bake_luts(p, 16, 16, n_axis="phi") is b
    with pytest.raises(ValueError, match="n_axis"):
        bake.bake_luts(p, 16, 16, n_axis="cos")
    with pytest.raises(ValueError, match="n_axis"):
        lut.bake_numpy(p, 16, 16, n_axis="theta")


READER = """
@group(0) @binding(0) var lut_n: texture_2d_array<f32>;
@group(0) @binding(1) var lut_sampler: sampler;
@group(0) @binding(2) var<storage, read_write> out: array<vec4f>;
override NEAREST: bool = false;
@compute @workgroup_size(8, 8)
fn read_n(@builtin(global_invocation_id) gid: vec3u) {
    let w = textureDimensions(lut_n).x;
    let h = textureDimensions(lut_n).y;
    if (gid.x >= w || gid.y >= h) { return; }
    let phi = mw_u_to_phi(mw_phi_to_u(mw_texel_center_phi(gid.x, w), w), w);
    let cd = mw_texel_center_unsigned(gid.y, h);
    var n: MwNSample;
    if (NEAREST) { n = mw_load_n_phi(lut_n, phi, cd, true); }
    else { n = mw_sample_n_phi(lut_n, lut_sampler, phi, cd, true); }
    let i = 2u * (gid.y * w + gid.x);
    out[i] = vec4f(n.n_r, n.n_tt);
    out[i + 1u] = vec4f(n.n_trt, 0.0);
}
"""


@pytest.mark.parametrize("nearest", [False, True])
def test_mw_sample_n_phi_hits_texel_centres(device, nearest):
    import wgpu

    params = PARAM_SETS["default-rgb-caustic-chord"]
    luts = bake.bake_luts(params, 32, 32, n_axis="phi")
    a = luts.to_numpy()
    d = gpu.get_device()
    pipe = gpu.compute_pipeline(wgsl.source("mw_lut.wgsl") + READER, "read_n",
                                {"NEAREST": nearest}, label="mw_sample_n_phi test")
    buf = d.create_buffer(size=32 * 32 * 32,
                          usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC)
    sampler = d.create_sampler(mag_filter="linear", min_filter="linear",
                               address_mode_u="clamp-to-edge", address_mode_v="clamp-to-edge")
    bg = d.create_bind_group(layout=pipe.get_bind_group_layout(0), entries=[
        {"binding": 0, "resource": luts.n_view}, {"binding": 1, "resource": sampler},
        {"binding": 2, "resource": {"buffer": buf}}])
    enc = d.create_command_encoder()
    cp = enc.begin_compute_pass()
    cp.set_pipeline(pipe)
    cp.set_bind_group(0, bg)
    gpu.dispatch(cp, 4, 4)
    cp.end()
    gpu.submit(enc.finish())
    got = gpu.read_buffer(buf, np.float32).reshape(32, 32, 2, 4)
    tol = 0.0 if nearest else 1e-4  # as test_bake's reader test
    for name, g, w in (("N_R", got[..., 0, 0], a["N_R"]), ("N_TT", got[..., 0, 1:], a["N_TT"]),
                       ("N_TRT", got[..., 1, :3], a["N_TRT"])):
        assert np.allclose(g, w, rtol=tol, atol=tol * float(np.abs(w).max())), name


def test_phi_axis_npz_round_trip_and_validation(tmp_path):
    p = MarschnerParams(sigma_a=0.3)
    a = lut.bake_numpy(p, 16, 16, n_axis="phi")
    back = lut.load_luts(lut.save_luts(tmp_path / "phi.npz", a))
    assert str(back["n_axis"]) == "phi" and np.array_equal(back["phi"], a["phi"])
    cos = lut.bake_numpy(p, 16, 16, n_axis="cos_phi")
    assert lut.lut_n_axis(cos) == "cos_phi" and lut.lut_n_axis({}) == "cos_phi"
    bad = [({**a, "n_axis": np.array("theta")}, "n_axis"),
           ({k: v for k, v in a.items() if k != "phi"}, "'phi'"),
           ({**a, "phi": a["phi"] + np.float32(0.01)}, "texel centres"),
           ({**a, "cos_phi": cos["cos_phi"]}, "texel centres"),
           ({**cos, "phi": a["phi"]}, "n_axis is 'cos_phi'")]
    for arrays, match in bad:
        with pytest.raises(LutFormatError, match=match):
            lut.save_luts(tmp_path / "bad.npz", arrays)


def test_phi_and_cos_axis_renders_agree_within_the_lut_errors(renderer):
    """64² LUTs, where the axes' interpolation errors are visible: |phi − cos| ≤ e_cos + e_phi
    + f16 slack, each e measured as in the analytic test (float64 bilinear reads of
    lut.bake_numpy against reference.scattering on these pixels). Measured on lavapipe:
    e_cos 1.04e-2, e_phi 1.05e-2 (at 64² the M table dominates both), |phi − cos| 1.3e-3."""
    c_res, cols, c_got, p, model, scene = _phys(renderer, "render.n_axis=cos_phi", lut_size=64)
    f_res, f_cols, f_got, _, _, _ = _phys(renderer, "render.n_axis=phi", lut_size=64)
    assert np.array_equal(cols, f_cols)
    assert f_res.plan.constants["hair"]["MW_N_AXIS_PHI"] is True
    assert f_res.plan.constants["bake_n"]["MW_N_AXIS_PHI"] is True
    params = scene.material.params
    exact = _spec(p, _exact(params))
    e_cos = _rel(_spec(p, host_lut_scattering(lut.bake_numpy(params, 64, 64, n_axis="cos_phi"))),
                 exact, FLOOR).max()
    e_phi = _rel(_spec(p, host_lut_scattering(lut.bake_numpy(params, 64, 64, n_axis="phi"), "phi")),
                 exact, FLOOR).max()
    diff = _rel(f_got, c_got, FLOOR).max()
    bound = e_cos + e_phi + 2 * F16_LUT + 2 * F16_TARGET
    assert diff <= bound, f"|phi − cos| {diff:.2e} > e_cos {e_cos:.2e} + e_phi {e_phi:.2e}"
    assert diff > 0
    # and the φ-axis render sits within its own LUT error of the reference
    assert _rel(f_got, exact, FLOOR).max() <= e_phi + F16_LUT + F16_TARGET + 1e-3


def test_lut_axis_must_match_the_plan(device):
    model, scene, _, _ = physics_setup(64, diffuse=False)
    host = Renderer(luts=luts_from_arrays(lut.bake_numpy(scene.material.params, 64, 64,
                                                         n_axis="cos_phi"),
                                          format="rgba32float"))
    with pytest.raises(RenderError, match="n_axis"):
        host.render_hair(model, scene.with_overrides(["render.n_axis=phi"]))
    phi = Renderer(luts=luts_from_arrays(lut.bake_numpy(scene.material.params, 64, 64,
                                                        n_axis="phi"), format="rgba32float"))
    assert np.isfinite(phi.render_hair(model, scene.with_overrides(["render.n_axis=phi"]))
                       .hdr).all()


# --- vertex-rate shading ---------------------------------------------------------------------

def _vertex_lerp(p, model, s_fn):
    """What vertex-rate shading computes: the radiance at the strand's vertices, interpolated
    linearly along x (the strand lies at constant depth, so perspective-correct = linear)."""
    xv = np.asarray(model.points, np.float64)
    at_v = _spec(xv, s_fn)
    return np.stack([np.interp(p[:, 0], xv[:, 0], at_v[:, c]) for c in range(3)], axis=1)


@pytest.mark.parametrize("shading", ["lut", "analytic"])
def test_vertex_rate_differs_from_fragment_rate_by_the_interpolation_error(renderer, shading):
    """|vertex − fragment| ≤ B + LUT error + f16 slack, B = max |lerp(vertex radiance) −
    radiance| over the pixels, computed here from the reference (29 vertices 0.05 apart, ≈ 4
    px: B = 1.5e-3). Measured on lavapipe: |vertex − fragment| 2.2e-3 (LUT), 1.8e-3
    (analytic); the vertex-rate image matches the lerp to 8e-4."""
    base = (f"render.shading={shading}",)
    f_res, cols, frag, p, model, scene = _phys(renderer, *base)
    v_res, v_cols, vert, _, _, _ = _phys(renderer, *base, "render.shading_rate=vertex")
    assert v_res.plan.constants["hair"]["MW_PER_VERTEX"] is True
    assert np.array_equal(cols, v_cols) and np.isfinite(v_res.hdr).all()
    params = scene.material.params
    exact = _spec(p, _exact(params))
    interp = _rel(_vertex_lerp(p, model, _exact(params)), exact, FLOOR).max()
    lut_err = 0.0
    if shading == "lut":
        lut_err = _rel(_spec(p, host_lut_scattering(
            lut.bake_numpy(params, 256, 256, n_axis="cos_phi"))), exact, FLOOR).max() + F16_LUT
    diff = _rel(vert, frag, FLOOR).max()
    assert 0 < diff <= interp + 2 * lut_err + 2 * F16_TARGET + 1e-3, (
        f"|vertex − fragment| {diff:.2e}, interpolation bound {interp:.2e}")
    lerp = _vertex_lerp(p, model, _exact(params))
    assert _rel(vert, lerp, FLOOR).max() <= lut_err + F16_TARGET + 1e-3


#: Vertex-rate vs fragment-rate on the default scene (96², no MSAA), LUT shading, measured on
#: lavapipe: 0.54 mean, 32 max (99th percentile 11.5) 8-bit steps — a highlight narrower than
#: a segment is smeared or missed at vertex rate. Bounds: about twice the measurement.
VERTEX_MEAN_8BIT = 1.2
VERTEX_MAX_8BIT = 64


def test_vertex_rate_on_the_default_scene_is_finite_and_bounded(renderer):
    scene = bundled_scene("default", "render.width=96", "render.height=96", "render.msaa=1")
    frag = renderer.render(scene)
    vert = renderer.render(scene.with_overrides(["render.shading_rate=vertex"]))
    assert np.isfinite(vert.hdr).all()
    d = np.abs(vert.image[..., :3].astype(int) - frag.image[..., :3].astype(int))
    assert 0 < d.mean() <= VERTEX_MEAN_8BIT, f"mean {d.mean():.3f} 8-bit steps"
    assert d.max() <= VERTEX_MAX_8BIT, f"max {d.max()} 8-bit steps"
