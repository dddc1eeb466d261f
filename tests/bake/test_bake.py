"""GPU bake (marschner_wgpu.bake) against the NumPy float64 bake (lut.bake_numpy), channel by
channel, plus layout, cache, validation and the shader-side LUT readers of mw_lut.wgsl."""

from __future__ import annotations

import numpy as np
import pytest
from support.probe import PARAM_SETS, channels, check_channel

from marschner_wgpu import MarschnerParams, bake, gpu, lut, wgsl

pytestmark = pytest.mark.gpu

SIZE = 64


def channel_names(params):
    return list(channels(lut.bake_numpy(params, 16, 16), params))


@pytest.fixture(scope="module")
def reference_bakes():
    return {k: lut.bake_numpy(p, SIZE, SIZE) for k, p in PARAM_SETS.items()
            if k in ("default-rgb-caustic-chord", "single-plain-paper")}


CASES = [(k, fmt, ch) for k in ("default-rgb-caustic-chord", "single-plain-paper")
         for fmt in bake.FORMATS for ch in channel_names(PARAM_SETS[k])]


@pytest.mark.parametrize(("pset", "fmt", "channel"), CASES)
def test_bake_matches_numpy_channel(device, reference_bakes, pset, fmt, channel):
    params = PARAM_SETS[pset]
    got = channels(bake.bake_luts(params, SIZE, SIZE, format=fmt).to_numpy(), params)
    want = channels(reference_bakes[pset], params)
    check_channel(channel, got[channel], want[channel], fmt)


@pytest.mark.parametrize("k", [2, 3])
def test_supersampled_bake_matches_numpy(device, k):
    params = PARAM_SETS["default-rgb-caustic-chord"]
    got = channels(bake.bake_luts(params, 32, 32, format="rgba32float",
                                  supersample=k).to_numpy(), params)
    want = channels(lut.bake_numpy(params, 32, 32, supersample=k), params)
    for name in want:
        check_channel(name, got[name], want[name], "rgba32float")


def test_m_and_n_sizes_differ(device):
    params = PARAM_SETS["single-plain-paper"]
    a = bake.bake_luts(params, 16, 48, format="rgba32float").to_numpy()
    want = lut.bake_numpy(params, 16, 48)
    assert a["M"].shape == (16, 16, 4) and a["N_R"].shape == (48, 48)
    for name, w in channels(want, params).items():
        check_channel(name, channels(a, params)[name], w, "rgba32float")


@pytest.mark.parametrize("fmt", bake.FORMATS)
@pytest.mark.parametrize("pset", sorted(PARAM_SETS))
def test_no_nan_or_inf_and_within_lut_range(device, pset, fmt):
    params = PARAM_SETS[pset]
    a = bake.bake_luts(params, 32, 32, format=fmt, supersample=2).to_numpy()
    for k in ("M", "N_R", "N_TT", "N_TRT"):
        assert np.isfinite(a[k]).all(), f"{k} has a non-finite texel for {pset}"
        assert (a[k] >= 0).all() and (a[k] <= 65504.0).all(), f"{k} out of [0, 65504]"
    lut.validate_luts(a)


def test_tiny_beta_peak_survives(device):
    """β_R at the 0.5° floor: M_TT peaks at ≈ 91 per radian; the texel values still match."""
    params = PARAM_SETS["beta-floor-0.5"]
    got = bake.bake_luts(params, 128, 16, format="rgba32float").to_numpy()["M"]
    want = lut.bake_numpy(params, 128, 16)["M"]
    for i, name in enumerate(lut.M_CHANNELS):
        check_channel(name, got[..., i], want[..., i], "rgba32float")


def test_second_identical_request_does_no_gpu_work(device, monkeypatch):
    monkeypatch.setenv("MARSCHNER_WGPU_CACHE", "off")  # no stored bake: the last one dispatches
    params = MarschnerParams(eta=1.6)
    first = bake.bake_luts(params, 32, 32)
    before = gpu.stats.snapshot()
    second = bake.bake_luts(params, 32, 32)
    assert second is first
    assert gpu.stats.snapshot() == before
    bake.bake_luts(params, 32, 32, format="rgba32float")
    assert gpu.stats.dispatches == before["dispatches"] + 2  # M and N, one each


def test_layout_single_channel(device):
    params = PARAM_SETS["single-plain-paper"]
    luts = bake.bake_luts(params, 32, 32, format="rgba32float")
    assert luts.n_layers == 1 and tuple(luts.n_texture.size) == (32, 32, 1)
    raw = gpu.read_texture(luts.n_texture, (32, 32, 1))[0]
    a = luts.to_numpy()
    assert np.array_equal(raw[..., 0], a["N_R"])
    assert np.array_equal(raw[..., 1], a["N_TT"][..., 0])
    assert np.array_equal(raw[..., 2], a["N_TRT"][..., 0])
    assert not raw[..., 3].any()
    assert np.array_equal(gpu.read_texture(luts.m_texture), a["M"])  # npz row j = texture y


def test_layout_rgb(device):
    params = PARAM_SETS["default-rgb-caustic-chord"]
    luts = bake.bake_luts(params, 32, 32, format="rgba32float")
    assert luts.n_layers == 2 and tuple(luts.n_texture.size) == (32, 32, 2)
    raw = gpu.read_texture(luts.n_texture, (32, 32, 2))
    want = lut.bake_numpy(params, 32, 32)
    check_channel("layer0.x = N_R", raw[0][..., 0], want["N_R"], "rgba32float")
    for c in range(3):
        check_channel(f"layer0[{c + 1}] = N_TT[{c}]", raw[0][..., 1 + c], want["N_TT"][..., c],
                      "rgba32float")
        check_channel(f"layer1[{c}] = N_TRT[{c}]", raw[1][..., c], want["N_TRT"][..., c],
                      "rgba32float")
    assert not raw[1][..., 3].any()
    # the colours really differ (σ_a is RGB), so a swapped channel would fail above
    assert not np.allclose(want["N_TT"][..., 0], want["N_TT"][..., 2])


@pytest.mark.parametrize("lobes", [("R", "TT"), ("TRT",), ("R",), ()])
@pytest.mark.parametrize("pset", ["default-rgb-caustic-chord", "single-plain-paper"])
def test_disabled_lobes_are_zero_and_layer_absent(device, pset, lobes):
    params = PARAM_SETS[pset]
    luts = bake.bake_luts(params, 32, 32, format="rgba32float", lobes=lobes)
    a = luts.to_numpy()
    want = lut.bake_numpy(params, 32, 32)
    expected_layers = 2 if params.rgb and "TRT" in lobes else 1
    assert tuple(luts.n_texture.size) == (32, 32, expected_layers)
    arrays = {"R": [("N_R", a["N_R"], want["N_R"]), ("M_R", a["M"][..., 0], want["M"][..., 0])],
              "TT": [("N_TT", a["N_TT"], want["N_TT"]), ("M_TT", a["M"][..., 1],
                                                         want["M"][..., 1])],
              "TRT": [("N_TRT", a["N_TRT"], want["N_TRT"]), ("M_TRT", a["M"][..., 2],
                                                             want["M"][..., 2])]}
    for lobe, items in arrays.items():
        for name, got, ref_ in items:
            if lobe in lobes:
                check_channel(name, got.reshape(32, -1), ref_.reshape(32, -1), "rgba32float")
            else:
                assert not got.any(), f"{name} should be 0 with lobes={lobes}"
    check_channel("cos_theta_d", a["M"][..., 3], want["M"][..., 3], "rgba32float")


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"m_size": 15}, "m_size"), ({"n_size": 2049}, "n_size"), ({"m_size": 32.0}, "m_size"),
    ({"format": "rgba8unorm"}, "format"), ({"supersample": 0}, "supersample"),
    ({"supersample": 9}, "supersample"), ({"supersample": True}, "supersample"),
    ({"lobes": ("R", "XX")}, "lobes"), ({"lobes": "R"}, "lobes"), ({"lobes": ("R", "R")}, "lobes"),
])
def test_invalid_arguments_raise_value_error(device, kwargs, match):
    with pytest.raises(ValueError, match=match):
        bake.bake_luts(MarschnerParams(), **kwargs)


def test_foreign_device_is_rejected(device):
    with pytest.raises(ValueError, match="device"):
        bake.bake_luts(MarschnerParams(), 16, 16, device=object())
    bake.bake_luts(MarschnerParams(), 16, 16, device=device)  # the process device is fine


def test_save_round_trip(device, tmp_path):
    params = PARAM_SETS["default-rgb-caustic-chord"]
    luts = bake.bake_luts(params, 16, 16)
    path = luts.save(tmp_path / "l.npz")
    back = lut.load_luts(path)
    assert back["params"] == params
    for k in ("M", "N_R", "N_TT", "N_TRT"):
        assert np.array_equal(back[k], luts.to_numpy()[k])


@pytest.mark.parametrize("n_axis", lut.N_AXES)
def test_to_numpy_holds_the_format_2_axes(device, n_axis):
    """Luts.to_numpy writes format_version 3 with the axes of docs/lut-format.md: θ centres
    from −90° to +90° on both M axes (no sin θ keys), φ or cos φ columns and cos θ_d rows from
    end point to end point, as lut.bake_numpy does."""
    a = bake.bake_luts(MarschnerParams(eta=1.57), 16, 24, n_axis=n_axis).to_numpy()
    want = lut.bake_numpy(MarschnerParams(eta=1.57), 16, 24, n_axis=n_axis)
    assert int(a["format_version"]) == lut.FORMAT_VERSION == 3 and str(a["n_axis"]) == n_axis
    assert "sin_theta_i" not in a and "sin_theta_r" not in a
    for k in ("theta_i", "theta_r", "cos_phi", "cos_theta_d", *(("phi",) * (n_axis == "phi"))):
        assert a[k].dtype == np.float32 and np.array_equal(a[k], want[k]), k
    assert a["theta_i"][0] == np.float32(-np.pi / 2) and a["theta_i"][-1] == np.float32(np.pi / 2)
    assert (a["cos_theta_d"][0], a["cos_theta_d"][-1]) == (0.0, 1.0)
    lut.validate_luts(a)


def test_to_numpy_reads_back_once(device, monkeypatch):
    luts = bake.bake_luts(MarschnerParams(eta=1.7), 16, 16)
    first = luts.to_numpy()
    monkeypatch.setattr(gpu, "read_texture", lambda *a, **k: pytest.fail("read again"))
    assert luts.to_numpy() is first


def test_uniform_matches_params():
    p = MarschnerParams(eta=1.6, sigma_a=(0.1, 0.2, 0.3), alpha_r_deg=-6.0, beta_r_deg=8.0)
    a = bake.marschner_params_array(p)[0]
    assert np.allclose(a["sigma_a"], p.sigma_a_rgb) and a["eta"] == np.float32(1.6)
    assert np.allclose(a["alpha"], p.alphas_rad) and np.allclose(a["beta"], p.betas_rad)
    assert a["caustic_width"] == np.float32(p.caustic_width_rad)
    assert a["eccentricity"] == np.float32(p.eccentricity)
    # the mode's index in vocabulary.LONGITUDINAL_MODES, the MW_LONGITUDINAL_* code
    assert a["longitudinal"] == 0 and p.longitudinal == "energy_conserving"
    assert bake.marschner_params_array(p.replace(longitudinal="paper"))[0]["longitudinal"] == 1


# --- mw_lut.wgsl readers on a baked LUT -------------------------------------------------------

READER = """
@group(0) @binding(0) var lut_m: texture_2d<f32>;
@group(0) @binding(1) var lut_n: texture_2d_array<f32>;
@group(0) @binding(2) var lut_sampler: sampler;
@group(0) @binding(3) var<storage, read_write> out: array<vec4f>;
override RGB: bool = true;
override NEAREST: bool = false;
@compute @workgroup_size(8, 8)
fn read_luts(@builtin(global_invocation_id) gid: vec3u) {
    let w = textureDimensions(lut_n).x;
    let h = textureDimensions(lut_n).y;
    if (gid.x >= w || gid.y >= h) { return; }
    // M at the texel centres of lut_m (same size as lut_n in this test), end points included
    let ti = mw_u_to_theta((f32(gid.x) + 0.5) / f32(w), w);
    let tr = mw_texel_center_theta(gid.y, h);
    let cphi = mw_texel_center_signed(gid.x, w);
    let cd = mw_u_to_unsigned((f32(gid.y) + 0.5) / f32(h), h);
    var m: vec4f;
    var n: MwNSample;
    if (NEAREST) {
        m = mw_load_m_theta(lut_m, ti, tr);
        n = mw_load_n(lut_n, cphi, cd, RGB);
    } else {
        m = mw_sample_m_theta(lut_m, lut_sampler, ti, tr);
        n = mw_sample_n(lut_n, lut_sampler, cphi, cd, RGB);
    }
    let i = 4u * (gid.y * w + gid.x);
    out[i] = m;
    out[i + 1u] = vec4f(n.n_r, n.n_tt);
    out[i + 2u] = vec4f(n.n_trt, 0.0);
    // the sine readers (what mw_lut_scattering calls): nearest hits the same texel
    out[i + 3u] = mw_load_m(lut_m, sin(ti), sin(tr));
}
"""


def _read_with_shader(luts, nearest):
    import wgpu

    device = gpu.get_device()
    size = luts.n_size
    src = wgsl.source("mw_lut.wgsl") + READER
    pipe = gpu.compute_pipeline(src, "read_luts", {"RGB": luts.rgb, "NEAREST": nearest},
                                label="mw_lut reader test")
    out = device.create_buffer(size=size * size * 64,
                               usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC)
    sampler = device.create_sampler(mag_filter="linear", min_filter="linear",
                                    address_mode_u="clamp-to-edge",
                                    address_mode_v="clamp-to-edge")
    bg = device.create_bind_group(layout=pipe.get_bind_group_layout(0), entries=[
        {"binding": 0, "resource": luts.m_view}, {"binding": 1, "resource": luts.n_view},
        {"binding": 2, "resource": sampler}, {"binding": 3, "resource": {"buffer": out}}])
    enc = device.create_command_encoder()
    cp = enc.begin_compute_pass()
    cp.set_pipeline(pipe)
    cp.set_bind_group(0, bg)
    gpu.dispatch(cp, size // 8, size // 8)
    cp.end()
    gpu.submit(enc.finish())
    return gpu.read_buffer(out, np.float32).reshape(size, size, 4, 4)


@pytest.mark.parametrize("nearest", [False, True])
@pytest.mark.parametrize(("pset", "lobes"), [("default-rgb-caustic-chord", bake.LOBES),
                                             ("default-rgb-caustic-chord", ("R", "TT")),
                                             ("single-plain-paper", bake.LOBES)])
def test_mw_lut_readers_hit_texel_centres(device, pset, lobes, nearest):
    params = PARAM_SETS[pset]
    luts = bake.bake_luts(params, 32, 32, format="rgba16float", lobes=lobes)
    a = luts.to_numpy()
    got = _read_with_shader(luts, nearest)
    # Nearest reads are exact. Linear reads at a centre computed in f32 put a weight of
    # ≈ 32·6e-8 on the neighbour texel: 1e-5 of the neighbour difference, far below 1e-4.
    tol = 0.0 if nearest else 1e-4

    def close(name, g, w):
        assert np.allclose(g, w, rtol=tol, atol=tol * max(float(np.abs(w).max()), 1e-30)), name

    close("M", got[:, :, 0], a["M"])
    assert np.array_equal(got[:, :, 3], a["M"]), "mw_load_m(sin θ) must read the θ texel"
    close("N_R", got[:, :, 1, 0], a["N_R"])
    close("N_TT", got[:, :, 1, 1:4], np.broadcast_to(a["N_TT"], (32, 32, 3)))
    close("N_TRT", got[:, :, 2, 0:3], np.broadcast_to(a["N_TRT"], (32, 32, 3)))
    if "TRT" not in lobes:
        assert not got[:, :, 2].any(), "a one-layer RGB LUT must read N_TRT = 0, not N_TT"


def critical_angle_mask(params: MarschnerParams, size: int) -> np.ndarray:
    """N texels (H, W) where a TT or TRT root meets a Fresnel critical angle within 1e-3:
    |h/η'' − 1| or |h·η''/η' − 1| < 1e-3 (η'' < 1 above θ_d = 57.2°, [SPEC] §12 case 6).
    F has an infinite derivative there (cos γ' = √(1 − sin²γ/n²) → 0), so f32 rounding of h
    becomes ≈ √ε in A; the texel value is not representable to 1e-3 in f32."""
    from marschner_wgpu import reference as ref

    phi = ref.safe_acos(lut.texel_centers_signed(size))[None, :]
    bi = ref.bravais_indices(params.eta, lut.texel_centers_unsigned(size))
    ep, epp = bi[:, 0][:, None], bi[:, 1][:, None]
    c = ref.safe_asin(1.0 / ep)
    mask = np.zeros((size, size), bool)
    for p in (1, 2):
        g, valid = ref.gamma_roots(p, *np.broadcast_arrays(c, phi))
        h = np.abs(np.sin(g))
        near = (np.abs(h / epp[..., None] - 1) < 1e-3) | \
            (np.abs(h * epp[..., None] / ep[..., None] - 1) < 1e-3)
        mask |= (near & valid).any(-1)
    return mask


@pytest.mark.parametrize("fmt", bake.FORMATS)
@pytest.mark.parametrize("pset", ["default-rgb-caustic-chord", "rgb-plain-chord-black",
                                  "single-plain-paper"])
def test_bake_matches_numpy_at_256(device, pset, fmt):
    """The default size, every channel. Excluded, here only, and counted: N_TT/N_TRT texels
    at a Fresnel critical angle (critical_angle_mask: 97 of 65536; one of them in these sets
    exceeds 1e-3 relative without it). No exclusion was needed at the TT support edge or the
    plain-TRT caustic."""
    params = PARAM_SETS[pset]
    # the cos φ axis: critical_angle_mask and the measured counts are for its columns
    got = channels(bake.bake_luts(params, 256, 256, format=fmt, n_axis="cos_phi").to_numpy(),
                   params)
    want = channels(lut.bake_numpy(params, 256, 256, n_axis="cos_phi"), params)
    edge = critical_angle_mask(params, 256)
    assert edge.sum() < 0.005 * edge.size, f"{edge.sum()} texels excluded"  # 97 at 256²
    for name in want:
        g, w = got[name], want[name]
        if name.startswith(("N_TT", "N_TRT")):
            g, w = np.where(edge, 0.0, g), np.where(edge, 0.0, w)
        check_channel(name, g, w, fmt)
