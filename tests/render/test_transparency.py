"""Strand transparency (weighted blended OIT, marschner_wgpu.shadows / wgsl/hair_oit.wgsl,
wgsl/oit_composite.wgsl): the plan's decision, one half-transparent strand over the
background, per-point transparency from a HAIR model, and opaque scenes unchanged."""

from __future__ import annotations

import numpy as np

from marschner_wgpu.hair import HairModel
from marschner_wgpu.plan import build_plan
from marschner_wgpu.scene import load_scene

SIZE = 64
BG = (0.2, 0.3, 0.4)


def _scene(*overrides: str):
    from marschner_wgpu.scene import assets_dir

    return load_scene(assets_dir() / "scenes" / "physics_strand.toml", overrides=[
        f"render.width={SIZE}", f"render.height={SIZE}", "render.msaa=1",
        f"render.background=[{BG[0]}, {BG[1]}, {BG[2]}]", *overrides])


def _strand(transparency=None) -> HairModel:
    x = np.linspace(-0.6, 0.6, 13)
    pts = np.stack([x, np.full_like(x, 0.01), np.zeros_like(x)], axis=1)
    return HairModel(points=pts, counts=[len(x)], transparency=transparency)


def test_plan_decides_transparency():
    opaque = build_plan(_scene())
    # Every strand goes through OIT since issue 17 (coverage is fractional); the decision
    # still says whether the strands themselves are transparent.
    assert "hair" not in opaque.passes and "hair_oit" in opaque.passes
    assert not {x.effect: x for x in opaque.decisions}["transparency"].enabled
    half = build_plan(_scene("material.opacity=0.5"))
    assert half.passes[-3:] == ("hair_oit", "oit_composite", "tonemap")
    assert "hair" not in half.passes
    d = {x.effect: x for x in half.decisions}["transparency"]
    assert d.enabled and "material.opacity = 0.5" in d.reason
    # the OIT pass's constants are the hair's plus the eye visibility's (plan.visibility)
    assert half.constants["hair_oit"] == {**half.constants["hair"], "MW_EYE_VISIBILITY": True,
                                          "MW_EYE_LAYERS": 8}
    per_point = build_plan(_scene(), strand_alpha_min=0.25)
    assert "hair_oit" in per_point.passes
    assert "per-point transparency" in {x.effect: x for x in
                                        per_point.decisions}["transparency"].reason


def test_half_transparent_strand_blends_over_background(renderer):
    """One layer: C·α + background·(1 − α) with C the opaque strand's radiance.
    Tolerance 3e-3 relative + 1e-3: f16 accumulation (C·α·w), revealage and HDR targets."""
    opaque = renderer.render_hair(_strand(), _scene())
    half = renderer.render_hair(_strand(), _scene("material.opacity=0.5"))
    assert "hair_oit" in half.plan.passes
    bg = np.asarray(BG, dtype=np.float32)
    drawn = np.abs(opaque.hdr[..., :3] - bg).max(axis=2) > 1e-3
    assert drawn.sum() > SIZE // 2
    want = 0.5 * opaque.hdr[drawn][:, :3] + 0.5 * bg
    np.testing.assert_allclose(half.hdr[drawn][:, :3], want, rtol=3e-3, atol=1e-3)
    # background untouched where no strand is
    np.testing.assert_array_equal(half.hdr[~drawn][:, :3], opaque.hdr[~drawn][:, :3])
    assert np.isfinite(half.hdr).all()


def test_per_point_transparency_from_the_hair_model(renderer):
    """HAIR transparency 0.75 (alpha 0.25) everywhere: the plan, fed by the renderer, turns
    OIT on and the strand blends with alpha 0.25."""
    n = 13
    opaque = renderer.render_hair(_strand(), _scene())
    faint = renderer.render_hair(_strand(np.full(n, 0.75)), _scene())
    assert "hair_oit" in faint.plan.passes
    bg = np.asarray(BG, dtype=np.float32)
    drawn = np.abs(opaque.hdr[..., :3] - bg).max(axis=2) > 1e-3
    want = 0.25 * opaque.hdr[drawn][:, :3] + 0.75 * bg
    np.testing.assert_allclose(faint.hdr[drawn][:, :3], want, rtol=3e-3, atol=1e-3)


def test_opaque_transparency_array_renders_exactly_as_before(renderer):
    """A model with an all-zero transparency array is opaque: same pixels as a model without
    the array."""
    plain = renderer.render_hair(_strand(), _scene("render.msaa=4"))
    zeros = renderer.render_hair(_strand(np.zeros(13)), _scene("render.msaa=4"))
    assert not {x.effect: x for x in zeros.plan.decisions}["transparency"].enabled
    np.testing.assert_array_equal(plain.hdr, zeros.hdr)


def test_transparent_default_scene_with_msaa_and_shadows_is_finite(renderer):
    scene = load_scene({"render": {"width": 64, "height": 64},
                        "material": {"opacity": 0.6},
                        "effects": {"shadows": "deep", "shadow_resolution": 64}})
    res = renderer.render(scene)
    assert {"hair_oit", "oit_composite", "shadow_depth"} <= set(res.plan.passes)
    assert np.isfinite(res.hdr).all()
    opaque = renderer.render(scene.with_overrides(["material.opacity=1.0"]))
    # transparent hair lets the head and background show through: the image differs
    assert np.abs(res.hdr - opaque.hdr).max() > 0.01
