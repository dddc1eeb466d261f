"""Parity of our single scattering with a path-traced reference (Mitsuba 3, ``hair`` BSDF):
highlight positions within 2° and mean radiance within a stated band.

Scenes (``docs/reference.md``, "Parity test"):

- **one strand, front-lit**: a vertical strand at x = 0.25, the light at the camera, dark hair
  (σ_a = 8: TT and TRT absorbed), so the image is the R lobe alone. Along the strand the view
  direction sweeps θ_r over ±30°; R peaks where θ_i + θ_r = 2α_R.
- **one strand, back-lit**: the same strand, the light behind it, the default brown hair:
  TT dominates, peaking where θ_i + θ_r = 2α_TT.
- **many strands**: 300 straight strands on the sphere scalp (no head), the default key light.

Ours: analytic shading (the LUT path is held to the analytic one elsewhere), single scattering
(``effects.multiple_scattering = "none"``), no diffuse filler or environment light, no shadows,
one pixel per strand (msaa 1). The reference: single scattering,
``max_depth`` 2 for the strand (a lone fibre casts no shadow on itself: the ``hair`` BSDF's
back side is null), the unshadowed integrator for many strands (ours has no shadows).

Radiance is compared per covered area: ours summed over the image over our coverage (a
Kajiya–Kay render of white strands lit by ambient 1 only: each pixel is the fraction the
strands cover, issue 17; with Marschner shading ambient is the environment light, not 1), the
reference's film radiance over its coverage (alpha), so a fibre narrower than a pixel counts
at its own radiance. Luminance of the means. Our strands have the reference's radius, untapered.

The band depends on ``params.longitudinal`` (``getattr(params, "longitudinal", "paper")``):

- **"paper"** (M of unit area over θ_h, area 2 over θ_r: MODEL-SPEC §3.1): measured here
  2.00–2.01 (front-lit R), 2.18–2.24 (back-lit brown), 1.87–1.94 (300 strands) over three
  seeds at these settings, a factor 2 from M plus the model differences below; band
  [1.6, 2.4].
- **"energy_conserving"**: not measurable yet (the energy-conserving M is not merged); the
  measured ratios halved are 0.94–1.12. What is left between the models: the caustic TRT of
  [M03] (notch and glint, brighter near the caustic: +0…10 % on lighter hair, none on the
  dark strand), Fresnel through Bravais indices vs C16's Fresnel(cos θ cos γ) (a few % off
  θ = 0), our cos θ_i / cos²θ_d factor (≤ 7 % at these θ_d ≤ 15°, more at grazing on the many
  strands), which normalisation the energy-conserving M settles on (the issue measures the
  candidates within −17…+20 % at 70°), the p ≥ 3 term C16 adds (< 1 %), the near-field
  perspective of the reference's 3.3-pixel strand (≈ 2 %) and Monte Carlo noise (≈ 2–3 % at
  64 spp); band [0.75, 1.3].
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from marschner_wgpu.hair import HairModel
from marschner_wgpu.pathtrace import reference_render
from marschner_wgpu.scene import load_scene

#: Luminance ratio ours / reference, per ``params.longitudinal``.
BANDS = {"paper": (1.6, 2.4), "energy_conserving": (0.75, 1.3)}
#: Largest accepted offset of a highlight along the strand, degrees of θ_r.
HIGHLIGHT_TOL_DEG = 2.0

W, H, DIST, FOV = 64, 128, 2.0, 60.0
#: The strand's radius: r/D = 0.015 keeps the reference's near-field perspective effect
#: ≈ 2 % while the fibre is 3.3 pixels wide (≈ 200 samples per row at 64 spp).
STRAND_RADIUS = 0.03
#: Radius of the many strands (ours and the reference's).
MANY_RADIUS = 0.002
STRAND_X = 0.25
SPP = 64
REC709 = np.array([0.2126, 0.7152, 0.0722])
BROWN = [0.5447, 0.9061, 1.781]

pytestmark = pytest.mark.usefixtures("mitsuba")


def _strand() -> HairModel:
    y = np.linspace(-1.6, 1.6, 161)  # root at the bottom: T = +y
    return HairModel(points=np.stack([np.full_like(y, STRAND_X), y, np.zeros_like(y)], 1),
                     counts=[len(y)], default_thickness=2 * STRAND_RADIUS, taper=0.0)


def _parity_scene(**tables):
    """Ours single scattering without look terms: no filler, no environment light, no shadows,
    one pixel per strand."""
    base = {
        "head": {"enabled": False},
        "hair": {"generator": "straight", "strands": 1, "scalp": "sphere"},
        "material": {"diffuse_strength": 0.0, "ambient_color": [0.0, 0.0, 0.0]},
        "render": {"msaa": 1, "background": [0.0, 0.0, 0.0], "shading": "analytic"},
        "effects": {"diffuse": False, "ambient": False, "auto_cull": False,
                    "shadows": "none", "multiple_scattering": "none"},
    }
    for key, value in tables.items():
        base[key] = {**base.get(key, {}), **value} if isinstance(value, dict) else value
    return load_scene(base)


def _strand_scene(light_z: float, sigma_a):
    return _parity_scene(
        camera={"eye": [0.0, 0.0, DIST], "target": [0.0, 0.0, 0.0], "fov_deg": FOV},
        lights=[{"type": "directional", "direction": [0.0, 0.0, light_z], "intensity": 1.0}],
        material={"sigma_a": sigma_a}, render={"width": W, "height": H})


CASES = {
    "front_lit_R": lambda: _strand_scene(1.0, 8.0),
    "back_lit": lambda: _strand_scene(-1.0, BROWN),
}


def _ours(renderer, scene, model):
    """Our HDR and our coverage per pixel (a Kajiya–Kay render of the white strands lit by
    ambient 1 only: its ambient is the filler ambient_color·c, not the environment light)."""
    hdr = renderer.render_hair(model, scene).hdr
    lit = scene.with_overrides({"lights": [], "effects.ambient": True,
                                "material.ambient_color": [1.0, 1.0, 1.0],
                                "render.shading": "kajiya-kay"})
    coverage = renderer.render_hair(model, lit).hdr[..., :3].astype(np.float64).mean(axis=-1)
    return hdr, coverage


_cache: dict = {}


@pytest.fixture
def pair(request, renderer):
    """(scene, ours hdr, ours coverage, reference result) of a case, rendered once per
    session."""
    name = request.param
    if name not in _cache:
        if name == "many_strands":
            scene = _parity_scene(hair={"strands": 300, "radius": MANY_RADIUS, "taper": 0.0},
                                  render={"width": 128, "height": 128})
            model = scene.hair_model()
            ref = reference_render(scene, model=model, spp=32, bounces=2, shadows=False,
                                   radius=MANY_RADIUS)
        else:
            scene, model = CASES[name](), _strand()
            ref = reference_render(scene, model=model, spp=SPP, bounces=2,
                                   radius=STRAND_RADIUS)
        hdr, coverage = _ours(renderer, scene, model)
        _cache[name] = (scene, hdr, coverage, ref)
    return _cache[name]


def _theta_r_of_rows() -> np.ndarray:
    """θ_r (degrees) of the strand at each image row: the view ray to the point (x, y, 0)
    against the tangent +y; sin θ_r = ω_r·T."""
    f_px = 0.5 * H / math.tan(math.radians(FOV / 2))
    y = (H / 2 - 0.5 - np.arange(H)) / f_px * DIST
    to_eye = np.stack([np.full(H, -STRAND_X), -y, np.full(H, DIST)], axis=1)
    return np.degrees(np.arcsin(to_eye[:, 1] / np.linalg.norm(to_eye, axis=1)))


def _peak_theta(profile: np.ndarray) -> float:
    """θ_r of a profile's peak: a parabola fitted to its log over the rows above 60 % of the
    (5-row smoothed) maximum."""
    theta = _theta_r_of_rows()
    p = profile / profile.max()
    smooth = np.convolve(p, np.ones(5) / 5, mode="same")
    sel = smooth > 0.6 * smooth.max()
    c2, c1, _ = np.polyfit(theta[sel], np.log(np.maximum(p[sel], 1e-9)), 2)
    assert c2 < 0, "the profile has no peak inside the image"
    return float(-c1 / (2 * c2))


def _luminance_ratio(hdr, coverage, ref) -> tuple[float, np.ndarray]:
    ours = hdr[..., :3].astype(np.float64).sum(axis=(0, 1)) / float(coverage.sum())
    theirs = ref.hdr[..., :3].astype(np.float64).sum(axis=(0, 1)) / float(ref.alpha.sum())
    return float(ours @ REC709) / float(theirs @ REC709), ours / theirs


def _band(scene) -> tuple[str, tuple[float, float]]:
    mode = getattr(scene.material.params, "longitudinal", "paper")
    return mode, BANDS[mode]


@pytest.mark.parametrize("pair", list(CASES), indirect=True)
def test_strand_is_drawn_in_the_same_columns(pair):
    """Camera parity: the strand at x = 0.25 lands on the same pixel column in both."""
    _, _, coverage, ref = pair
    ours_col = np.average(np.arange(W), weights=coverage.sum(axis=0))
    ref_col = np.average(np.arange(W), weights=ref.alpha.sum(axis=0))
    assert abs(ours_col + 0.5 - (ref_col + 0.5)) <= 1.0, (ours_col, ref_col)


@pytest.mark.parametrize("pair", list(CASES), indirect=True)
def test_strand_highlight_position(pair):
    scene, hdr, _, ref = pair
    ours = _peak_theta(hdr[..., :3].sum(axis=(1, 2)))
    theirs = _peak_theta(ref.hdr[..., :3].sum(axis=(1, 2)))
    params = scene.material.params
    a_r = params.alpha_r_deg
    expected = 2 * a_r if scene.lights[0].direction[2] > 0 else -a_r  # 2α_R or 2α_TT
    assert abs(ours - expected) < 1.5, f"ours peaks at θ_r = {ours:.2f}°, not {expected}°"
    assert abs(ours - theirs) <= HIGHLIGHT_TOL_DEG, (
        f"highlight at θ_r = {ours:.2f}° (ours) vs {theirs:.2f}° (Mitsuba): "
        f"{ours - theirs:+.2f}° apart, tolerance {HIGHLIGHT_TOL_DEG}°")


@pytest.mark.parametrize("pair", [*CASES, "many_strands"], indirect=True)
def test_single_scattering_radiance_band(pair):
    scene, hdr, coverage, ref = pair
    mode, (lo, hi) = _band(scene)
    ratio, per_channel = _luminance_ratio(hdr, coverage, ref)
    assert lo <= ratio <= hi, (
        f"ours / Mitsuba = {ratio:.3f} (r, g, b: {np.round(per_channel, 3).tolist()}) is "
        f"outside [{lo}, {hi}] for longitudinal = {mode!r}")
