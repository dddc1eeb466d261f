"""The head in the light (``wgsl/mw_head_shading.wgsl``, ``wgsl/entry_head_mesh.wgsl``): the
WGSL against its float64 twins (``marschner_wgpu.model.head_shading``), and known answers of
the head pass on sphere meshes: Lambert and the environment term exactly, no self-shadow on a
convex head (the receiver offset's edge), a sphere in the shadow of another (the chin on the
neck), and the shadow of a sheet of hair on the head, exp(−n) with n the strands crossed.
Renders 64², shadow maps 256².
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from support.probe import assert_close, cols, f64, probe_rows

from marschner_wgpu.hair import HairModel
from marschner_wgpu.model import head_shading as hs
from marschner_wgpu.scene import load_scene

RNG = np.random.default_rng(23)
ALBEDO = (0.55, 0.42, 0.36)
SIZE = 64


# --- WGSL against the float64 twins --------------------------------------------------------


def _unit(n: int) -> np.ndarray:
    v = RNG.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def test_lambert_and_environment_match_the_twins():
    n = 200
    normal, light = _unit(n), _unit(n)
    albedo, irr = RNG.uniform(0, 1, (n, 3)), RNG.uniform(0, 5, (n, 3))
    t = RNG.uniform(-0.2, 1.2, (n, 3))  # clamped to [0, 1] by both
    amb, w = RNG.uniform(0, 0.1, (n, 3)), RNG.integers(0, 2, n).astype(float)
    out = probe_rows(
        "o[0] = vec4f(mw_head_lambert(a.xyz, b.xyz, c.xyz, d.xyz, f.xyz), 0.0);"
        "o[1] = vec4f(mw_head_environment(a.xyz, e.xyz, e.w), 0.0);",
        cols(*albedo.T), cols(*normal.T), cols(*light.T), cols(*irr.T), cols(*amb.T, w),
        cols(*t.T), k=2, requires="mw_head_shading.wgsl")
    want = hs.head_lambert(f64(albedo), f64(normal), f64(light), f64(irr), f64(t))
    assert_close("mw_head_lambert", out[:, 0, :3], want, atol=1e-6, rtol=1e-5)
    assert_close("mw_head_environment", out[:, 1, :3],
                 hs.head_environment(f64(albedo), f64(amb), f64(w)), atol=1e-7, rtol=1e-6)
    # the clamp's edges: T < 0 is 0, T > 1 is 1; a back-facing light gives 0
    assert np.all(out[..., 0, :3][t <= 0] == 0.0)
    back = np.sum(normal * light, axis=1) < 0
    assert np.all(out[back, 0, :3] == 0.0)


def test_transmittance_matches_the_twin_with_and_without_forward_light():
    """e^(−n) without, e^(−n(1 − ā_f)) with the forward-scattered light; the guards' edges:
    n < 0 is 0, n > 88 is 88, ā_f outside [0, 1] clamped."""
    n_strands = np.concatenate([RNG.uniform(0, 6, 60), [-1.0, 0.0, 88.0, 500.0]])
    a_f = RNG.uniform(-0.2, 1.2, (len(n_strands), 3))
    out = probe_rows("o[0] = vec4f(mw_head_transmittance(a.x, b.xyz, true), 0.0);"
                     "o[1] = vec4f(mw_head_transmittance(a.x, b.xyz, false), 0.0);",
                     cols(n_strands), cols(*a_f.T), k=2, requires="mw_head_shading.wgsl")
    for i, forward in enumerate((True, False)):
        want = hs.head_transmittance(f64(n_strands), f64(a_f), forward)
        assert_close(f"mw_head_transmittance forward={forward}", out[:, i, :3], want,
                     atol=1e-7, rtol=2e-6)
    assert np.all(out[:, 0, :3] >= out[:, 1, :3] - 1e-7), "forward light made it darker"
    assert np.all(out[-4, :, :3] == 1.0), "n < 0 is no strand"


def test_shadow_point_matches_the_twin_in_both_modes():
    """The receiver offset: 1.5 texels along the normal turned toward the light, plus one
    plane spacing toward the light with opacity maps (the light frame's depth range from
    its z row)."""
    from marschner_wgpu.gpu.structs import SHADOW_LIGHT_DTYPE
    from marschner_wgpu.plan.shadows import light_frame

    frame = light_frame([-1.0, 1.0, 1.5] / np.linalg.norm([-1.0, 1.0, 1.5]),
                        np.full(3, -1.2), np.full(3, 1.3))
    n = 64
    p, normal = RNG.uniform(-1, 1, (n, 3)), _unit(n)
    light = np.broadcast_to(-frame.forward, (n, 3))
    s, layer = frame.texel_size(256), 0.25 / frame.depth_range / 16
    rec = np.zeros(1, SHADOW_LIGHT_DTYPE)
    rec[0]["view_proj"] = frame.wgsl_matrix()
    rec[0]["layer_depth"], rec[0]["texel_size"] = layer, s
    m = frame.wgsl_matrix().reshape(4, 4)  # columns
    body = ("let vp = mat4x4f(e, f, g, h);"
            "let sl = MwShadowLight(vp, d.x, 1.0, 0u, 0u, d.y, 0u, 0.0, 0.0);"
            "o[0] = vec4f(mw_head_shadow_point(sl, a.xyz, b.xyz, c.xyz, true), 0.0);"
            "o[1] = vec4f(mw_head_shadow_point(sl, a.xyz, b.xyz, c.xyz, false), 0.0);")
    rows = [cols(*p.T), cols(*normal.T), cols(*light.T), cols(np.full(n, layer), s)] + [
        np.broadcast_to(m[j].astype(np.float32), (n, 4)) for j in range(4)]
    out = probe_rows(body, *rows, k=2, requires="mw_head_shading.wgsl")
    for i, deep in enumerate((True, False)):
        want = hs.head_shadow_point(f64(p), f64(normal), f64(light), float(np.float32(s)),
                                    float(np.float32(layer)), frame.depth_range, deep)
        assert_close(f"mw_head_shadow_point deep={deep}", out[:, i, :3], want, atol=2e-6,
                     rtol=1e-5)
    moved = np.sum((out[:, 0, :3] - p) * light, axis=1)
    assert np.all(moved >= -1e-6), "the receiver moved away from the light"


# --- the head pass on sphere meshes --------------------------------------------------------


def _sphere(centre, radius, n_lat=48, n_lon=96) -> tuple[np.ndarray, np.ndarray]:
    lat = np.linspace(0, math.pi, n_lat + 1)
    lon = np.linspace(0, 2 * math.pi, n_lon, endpoint=False)
    v = np.array([[math.sin(a) * math.cos(b), math.cos(a), math.sin(a) * math.sin(b)]
                  for a in lat for b in lon]) * radius + np.asarray(centre)
    f = []
    for i in range(n_lat):
        for j in range(n_lon):
            a, b = i * n_lon + j, i * n_lon + (j + 1) % n_lon
            c, d = a + n_lon, b + n_lon
            f += [(a, c, b), (b, c, d)]
    return v, np.array(f)


def _write_obj(path, *spheres) -> str:
    lines, base = [], 0
    for v, f in spheres:
        lines += [f"v {x:.7f} {y:.7f} {z:.7f}" for x, y, z in v]
        lines += [f"f {a + base + 1} {b + base + 1} {c + base + 1}" for a, b, c in f]
        base += len(v)
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def _scene(mesh: str, *, light=(0.0, 0.0, 1.0), **effects):
    return load_scene({
        "camera": {"eye": [0.0, 0.0, 5.0], "target": [0.0, 0.0, 0.0], "fov_deg": 30.0},
        "lights": [{"type": "directional", "direction": list(light), "intensity": 2.0}],
        "head": {"enabled": True, "mesh": mesh, "color": list(ALBEDO)},
        "material": {"ambient_color": [0.0, 0.0, 0.0]},
        "render": {"width": SIZE, "height": SIZE, "msaa": 1, "background": [0.0, 0.0, 0.0]},
        "effects": {"ambient": False, "diffuse": False, "shadow_resolution": 256,
                    "shadows": "deep", "multiple_scattering": "none", **effects},
        "hair": {"generator": "straight", "strands": 1, "scalp": "sphere"},
    })


def _speck() -> HairModel:
    """A hair model too small to matter (the bounds stay the head's)."""
    return HairModel(points=np.array([[0.0, 0.0, 0.0], [0.0, 1e-3, 0.0]]), counts=[2],
                     default_thickness=1e-6)


def _pixel_rays(scene) -> tuple[np.ndarray, np.ndarray]:
    """Eye and unit ray directions of every pixel centre (rows top to bottom)."""
    cam = scene.camera
    eye, fwd = np.asarray(cam.eye, float), np.asarray(cam.target, float) - cam.eye
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, cam.up)
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    t = math.tan(math.radians(cam.fov_deg) / 2)
    x = ((np.arange(SIZE) + 0.5) / SIZE * 2 - 1) * t
    y = (1 - (np.arange(SIZE) + 0.5) / SIZE * 2) * t
    d = fwd + x[None, :, None] * right + y[:, None, None] * up
    return eye, d / np.linalg.norm(d, axis=-1, keepdims=True)


def _sphere_normals(scene, centre, radius):
    """(H, W, 3) unit normals where the pixel ray hits the sphere, NaN elsewhere."""
    eye, d = _pixel_rays(scene)
    oc = eye - centre
    b = d @ oc
    disc = b * b - (oc @ oc - radius * radius)
    t = -b - np.sqrt(np.where(disc > 0, disc, np.nan))
    return (eye + t[..., None] * d - centre) / radius


@pytest.fixture(scope="module")
def one_sphere(tmp_path_factory):
    return _write_obj(tmp_path_factory.mktemp("head") / "sphere.obj", _sphere((0, 0, 0), 1.0))


def test_lambert_of_a_lit_sphere_is_the_twin(renderer, one_sphere):
    """Shadows off: each pixel inside the silhouette is head_radiance with T = 1 (normals of
    the ray-traced sphere; the mesh is faceted, so 3 % and only away from the rim)."""
    light = np.array([0.3, 0.4, 1.0]) / np.linalg.norm([0.3, 0.4, 1.0])
    scene = _scene(one_sphere, light=light, shadows="none")
    hdr = renderer.render_hair(_speck(), scene).hdr[..., :3].astype(np.float64)
    nrm = _sphere_normals(scene, np.zeros(3), 1.0)
    inner = np.isfinite(nrm[..., 2]) & (np.nan_to_num(nrm[..., 2]) > 0.5)
    want = hs.head_radiance(ALBEDO, nrm[inner], [(light, 2.0 * np.ones(3))], [np.ones(3)],
                            (0.0, 0.0, 0.0), False)
    assert_close("head Lambert", hdr[inner], want, atol=2e-3, rtol=0.03)


def test_environment_term_is_albedo_times_sky(renderer, one_sphere):
    """No light: the head is ρ·ambient_color everywhere (a uniform sky, unoccluded)."""
    sky = (0.2, 0.3, 0.4)
    scene = _scene(one_sphere, shadows="none").with_overrides(
        {"lights": [], "effects.ambient": True, "material.ambient_color": list(sky)})
    hdr = renderer.render_hair(_speck(), scene).hdr[..., :3].astype(np.float64)
    inside = np.isfinite(_sphere_normals(scene, np.zeros(3), 1.0)[..., 2])
    assert_close("head environment", hdr[inside],
                 np.broadcast_to(np.multiply(ALBEDO, sky), hdr[inside].shape), atol=1e-3)


@pytest.mark.parametrize("light", [(0.0, 0.0, 1.0), (-1.0, 1.0, 1.5), (1.0, 0.2, 0.4)])
def test_a_convex_head_does_not_shadow_itself(renderer, one_sphere, light):
    """At most 1 % of the pixels of a sphere with N·L ≥ 0.1 are darker (by 2 %) with deep
    shadows than without: the normal offset removes the depth map's self-shadowing acne
    (without it: 1.1 % head-on, 23 % at the grazing third light)."""
    scene = _scene(one_sphere, light=light)
    a = renderer.render_hair(_speck(), scene).hdr[..., 1].astype(np.float64)
    b = renderer.render_hair(_speck(), scene.with_overrides(
        {"effects.shadows": "none"})).hdr[..., 1].astype(np.float64)
    nrm = _sphere_normals(scene, np.zeros(3), 1.0)
    cos = np.nan_to_num(nrm @ (np.asarray(light) / np.linalg.norm(light)), nan=-1.0)
    lit = cos >= 0.1
    assert lit.sum() > 100
    ratio = a[lit] / b[lit]
    assert np.mean(ratio < 0.98) <= 0.01, (
        f"{np.mean(ratio < 0.98):.1%} of the lit sphere is shadowed by itself "
        f"(smallest ratio {ratio.min():.3f})")


def test_a_sphere_shadows_the_one_behind_it(tmp_path, renderer):
    """The chin on the neck: a small sphere between the light and a large one casts a disk of
    T ≈ 0 on it, and the sphere outside that disk stays lit."""
    mesh = _write_obj(tmp_path / "two.obj", _sphere((0, 0, 0), 1.0),
                      _sphere((0.0, 0.0, 1.8), 0.35, 24, 48))
    light = np.array([0.0, 0.0, 1.0])
    scene = _scene(mesh, light=tuple(light)).with_overrides(
        {"camera.eye": [3.5, 0.0, 3.5]})  # from the side: both spheres in view
    a = renderer.render_hair(_speck(), scene).hdr[..., 1].astype(np.float64)
    b = renderer.render_hair(_speck(), scene.with_overrides(
        {"effects.shadows": "none"})).hdr[..., 1].astype(np.float64)
    eye, d = _pixel_rays(scene)
    nrm = _sphere_normals(scene, np.zeros(3), 1.0)
    p = nrm  # the big sphere's points (radius 1 at the origin)
    # in front of the big sphere as seen by the camera: not hidden by the small one
    small = _sphere_normals(scene, np.array([0.0, 0.0, 1.8]), 0.35)
    seen = np.isfinite(nrm[..., 0]) & ~np.isfinite(small[..., 0]) & (
        np.nan_to_num(nrm[..., 2]) > 0.3)
    r_axis = np.hypot(p[..., 0], p[..., 1])
    umbra = seen & (r_axis < 0.25)
    lit = seen & (r_axis > 0.45)
    assert umbra.sum() >= 5 and lit.sum() >= 20, (umbra.sum(), lit.sum())
    assert np.all(a[umbra] <= 0.02 * b[umbra]), "the small sphere casts no shadow"
    assert np.all(a[lit] >= 0.98 * b[lit]), "the shadow spills outside the small sphere's"


def test_a_sheet_of_hair_shadows_the_head_by_exp_minus_n(renderer, one_sphere):
    """A sheet of parallel strands between the light and the sphere, evenly spaced (pitch p,
    radius r, a few per texel), in front of its face: a light ray crosses n = 2r/p strands,
    so the face behind the sheet gets T = exp(−n) of its unshadowed Lambert (within 10 %:
    texel aliasing of the lines, the piecewise-linear planes)."""
    pitch, r, z = 0.004, 0.0025, 1.4
    xs = np.arange(-0.6, 0.6, pitch)
    pts = np.concatenate([[[x, -0.6, z], [x, 0.6, z]] for x in xs])
    model = HairModel(points=pts, counts=[2] * len(xs), default_thickness=2 * r, taper=0.0)
    scene = _scene(one_sphere, light=(0.0, 0.0, 1.0)).with_overrides(
        {"camera.eye": [4.0, 0.0, 2.5]})  # from the side, past the sheet
    a = renderer.render_hair(model, scene).hdr[..., 1].astype(np.float64)
    b = renderer.render_hair(model, scene.with_overrides(
        {"effects.shadows": "none"})).hdr[..., 1].astype(np.float64)
    nrm = _sphere_normals(scene, np.zeros(3), 1.0)
    behind = (np.isfinite(nrm[..., 0]) & (np.abs(np.nan_to_num(nrm[..., 0])) < 0.45)
              & (np.abs(np.nan_to_num(nrm[..., 1])) < 0.45) & (np.nan_to_num(nrm[..., 2]) > 0.7)
              & (b > 0))
    assert behind.sum() >= 20
    t = float(np.median(a[behind] / b[behind]))
    want = math.exp(-2 * r / pitch)
    assert abs(t / want - 1.0) <= 0.10, f"T on the head = {t:.3f}, exp(−n) = {want:.3f}"
    # with dual scattering, blond hair lets its forward-scattered light through:
    # e^(−n(1 − ā_f)) > e^(−n), ā_f of blond ≈ 0.4–0.66 (r, g, b)
    blond = scene.with_overrides({"effects.multiple_scattering": "dual",
                                  "material.sigma_a": [0.1257, 0.2091, 0.411]})
    c = renderer.render_hair(model, blond).hdr[..., :3].astype(np.float64)
    lit = renderer.render_hair(model, blond.with_overrides(
        {"effects.shadows": "none"})).hdr[..., :3].astype(np.float64)
    t_dual = np.median(c[behind] / lit[behind], axis=0)
    assert np.all(t_dual > 1.3 * t) and np.all(t_dual < 1.0), (t_dual, t)
