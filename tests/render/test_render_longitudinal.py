"""``material.longitudinal`` through the renderer: the paper mode renders exactly the images
it rendered before the energy-conserving M became the default (its goldens began as the
former default goldens, and were re-rendered with every later change of the frame that is
not the longitudinal function: see the test's docstring); both shading paths follow the reference in both modes; the
energy-conserving specular is about half the paper's; ``--explain`` names the mode."""

from __future__ import annotations

import numpy as np
import pytest
from support.probe import bundled_scene, physics_pixels, physics_setup

from marschner_wgpu import reference as ref
from marschner_wgpu.plan import build_plan

pytestmark = pytest.mark.gpu

PAPER = 'material.longitudinal="paper"'
#: The strand's radiance through the analytic path against the float64 reference: f32
#: formulas plus the f16 target (tests/render/test_render_analytic.py measures ≤ 1e-3).
PATH_RTOL = 5e-3
#: The same through the LUT path: the LUT's bilinear error on top. LUT format 2 spaces the
#: M axes uniformly in θ (0.71° at 256 texels, end points included, so grazing angles are
#: exact) where format 1 spaced sin θ (0.45° at θ = 0): the paper M's narrow TT Gaussian
#: (β_TT = β_R/2) reads ≈ 6e-3 off near θ_d = 0 (docs/lut-format.md, measured 6.2e-3 here).
LUT_PATH_RTOL = 1e-2
#: Absolute floor of the relative error (radiance units; pixels 0.005–0.3 here).
FLOOR = 0.01


@pytest.mark.golden
@pytest.mark.parametrize("name", ["default", "backlit"])
def test_paper_mode_renders_the_former_goldens(renderer, golden, name):
    """These PNGs were the goldens of tests/render/test_render.py from before the change of
    default (render_<name>_256.png then): the paper mode is untouched. Those images had no
    shadows and single scattering only (effects.shadows became "auto" and
    effects.multiple_scattering "dual" with issue 16), so they are rendered without both;
    regenerated for issue 17 (strands weighted by their coverage; then the bundled scenes'
    physical radius and strand counts), as those were, for issue 21 (the environment term
    evaluated per vertex, effects.smooth_rate) and for issue 23 (each fragment weighted by its
    visibility from the eye, effects.visibility; 1024² shadow maps)."""
    result = renderer.render(bundled_scene(name, "render.width=256", "render.height=256",
                                           PAPER, "effects.shadows=none",
                                           "effects.multiple_scattering=none"))
    assert result.plan.params.longitudinal == "paper"
    # single scattering (the dual table is still baked: effects.ambient reads it)
    assert not result.plan.constants["hair"].get("MW_MULTIPLE_SCATTERING", False)
    golden(f"render_{name}_paper_256", result.image)


def _strand(renderer, *overrides):
    model, scene, y0, f = physics_setup(256, diffuse=False)
    scene = scene.with_overrides(list(overrides))
    result = renderer.render_hair(model, scene)
    cols, got, p = physics_pixels(result, y0, f)
    L = np.asarray(scene.lights[0].direction, dtype=np.float64)
    L = L / np.linalg.norm(L)
    V = np.array([0.0, 0.0, 3.0]) - p
    V /= np.linalg.norm(V, axis=1, keepdims=True)
    ang = ref.hair_angles(np.broadcast_to(L, V.shape), V, np.broadcast_to([1.0, 0.0, 0.0],
                                                                            V.shape))
    ti, tr, phi = np.arcsin(ang[:, 0]), np.arcsin(ang[:, 1]), np.arccos(ang[:, 2])
    params = scene.material.params
    want = (ref.scattering(ti, tr, phi, params) * scene.lights[0].intensity
            * np.sqrt(1.0 - ang[:, 0] ** 2)[:, None])
    return got.astype(np.float64), want


@pytest.mark.parametrize("shading", ["lut", "analytic"])
@pytest.mark.parametrize("mode", ["energy_conserving", "paper"])
def test_both_paths_follow_the_reference_in_both_modes(renderer, shading, mode):
    got, want = _strand(renderer, f"render.shading={shading}",
                        f'material.longitudinal="{mode}"')
    err = np.abs(got - want) / (np.abs(want) + FLOOR)
    tol = LUT_PATH_RTOL if shading == "lut" else PATH_RTOL
    assert err.max() < tol, f"{shading} {mode}: max relative error {err.max():.2e}"


def test_energy_conserving_strand_is_about_half_as_bright(renderer):
    ec, _ = _strand(renderer)
    paper, _ = _strand(renderer, PAPER)
    ratio = ec.sum(axis=0) / paper.sum(axis=0)
    assert np.all((ratio > 0.4) & (ratio < 0.6)), ratio


def test_explain_names_the_mode():
    for mode, words in (("energy_conserving", "d'Eon 2011"), ("paper", "[M03]")):
        plan = build_plan(bundled_scene("default", f'material.longitudinal="{mode}"'))
        (d,) = [d for d in plan.decisions if d.effect == "longitudinal"]
        assert d.enabled and d.reason.startswith(mode) and words in d.reason
        assert f"+ longitudinal: {mode}" in plan.explain()
    kk = build_plan(bundled_scene("default", "render.shading=kajiya-kay"))
    (d,) = [d for d in kk.decisions if d.effect == "longitudinal"]
    assert not d.enabled and "unused" in d.reason
