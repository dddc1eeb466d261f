"""Dual scattering in the render: the one-strand physics render with dual on (n = 0: F = S +
d_b f_back) against the float64 evaluation at each pixel's angles, and mw_dual_response on
the GPU against dual.dual_response with strands in front (n > 0)."""

from __future__ import annotations

import math

import numpy as np
from support.probe import PHYS_E, PHYS_EYE, PHYS_L, physics_pixels, physics_setup, probe_rows

from marschner_wgpu import MarschnerParams
from marschner_wgpu import reference as ref
from marschner_wgpu.model import dual


def _rows_at(table, theta, keys):
    """The table's rows at θ, linear between column centres (as the shader's sampler)."""
    return {k: np.stack([np.interp(theta, table["theta"], table[k][:, c]) for c in range(3)],
                        axis=-1) for k in keys}


def _with_dual(scene):
    import dataclasses

    return dataclasses.replace(scene, effects=dataclasses.replace(
        scene.effects, multiple_scattering="dual"))


AT_I = ("a_f", "A_b", "delta_b", "sigma_b", "beta_f")
AT_D = ("NG_R", "NG_TT", "NG_TRT")


def test_physics_strand_with_dual_matches_reference(renderer):
    """HDR = (S + d_b f_back)·E·cos θ_i (fillers off), the dual rows interpolated from the
    float64 table. Tolerance 1.5 % relative + 3e-4: the LUT path's 1 % (test_render.py) plus
    lut_dual's rgba16float rows. Dual must matter: the render differs from S alone."""
    model, scene, y0, f = physics_setup(256, diffuse=False)
    scene = scene.replace_effects(multiple_scattering="dual") if hasattr(
        scene, "replace_effects") else _with_dual(scene)
    result = renderer.render_hair(model, scene)
    assert "bake_dual" in result.plan.passes
    cols, got, p = physics_pixels(result, y0, f)
    params = scene.material.params
    T = np.array([1.0, 0.0, 0.0])
    V = np.array([0.0, 0.0, PHYS_EYE]) - p
    V /= np.linalg.norm(V, axis=1, keepdims=True)
    ang = ref.hair_angles(np.broadcast_to(PHYS_L, V.shape), V, np.broadcast_to(T, V.shape))
    ti, tr = np.arcsin(ang[:, 0]), np.arcsin(ang[:, 1])
    s = ref.scattering(ti, tr, np.arccos(ang[:, 2]), params)
    table = dual.dual_table(params)
    F = dual.dual_response(ang[:, 0], ang[:, 1], ang[:, 3], np.zeros(len(p)), s,
                           _rows_at(table, ti, AT_I), _rows_at(table, 0.5 * (tr - ti), AT_D),
                           params)
    cos_i = np.sqrt(1.0 - ang[:, 0] ** 2)[:, None]
    want = F * PHYS_E * cos_i
    err = np.abs(got - want) / (np.abs(want) + 3e-4 / 0.015)
    assert err.max() < 0.015, f"max relative error {err.max():.4f}"
    single = s * PHYS_E * cos_i
    # The backscatter shows: somewhere it exceeds three times the tolerance (measured: +11 %
    # at the dim end of the strand, radiance 0.0067).
    assert (np.abs(want - single) > 3 * 0.015 * np.abs(want) + 3e-4).any()


def test_gpu_response_matches_reference_with_strands_in_front():
    """mw_dual_response for n ∈ {0, 0.3, 2, 8} over a grid of angles, table rows given
    explicitly: f32 vs float64 within 2e-4 relative (+1e-6)."""
    params = MarschnerParams.from_melanin(0.3)
    table = dual.dual_table(params, 9)
    rows = []
    for i in (2, 4, 6):
        for sr in (-0.6, 0.0, 0.4, 0.9):
            for n in (0.0, 0.3, 2.0, 8.0):
                rows.append((i, math.sin(table["theta"][i]), sr, n))
    si = np.array([r[1] for r in rows])
    sr = np.array([r[2] for r in rows])
    n = np.array([r[3] for r in rows])
    cd = ref.cos_theta_d_from_sines(si, sr)
    idx = [r[0] for r in rows]
    at = {k: table[k][idx] for k in dual.DUAL_ROWS}
    single = np.stack([0.2 + 0 * si, 0.1 + 0 * si, 0.05 + 0 * si], -1)
    want = dual.dual_response(si, sr, cd, n, single, at, at, params)

    def v4(*cs):
        return np.stack([np.broadcast_to(np.asarray(c, np.float64), si.shape) for c in cs], -1)

    a = v4(si, sr, cd, n)
    inputs = [a, v4(*single.T, 0), *(v4(*at[k].T, 0) for k in (
        "a_f", "A_b", "delta_b", "sigma_b", "beta_f", "NG_R"))]
    # NG_TT and NG_TRT go in the alpha columns (8 inputs at most).
    inputs[2][:, 3] = at["NG_TT"][:, 0]
    inputs[3][:, 3] = at["NG_TRT"][:, 0]
    hp_alpha = "vec3f({:.9e}, {:.9e}, {:.9e})".format(*params.alphas_rad)
    hp_beta = "vec3f({:.9e}, {:.9e}, {:.9e})".format(*params.betas_rad)
    body = f"""
    let d = MwDualTexel(c.xyz, d.xyz, e.xyz, f.xyz, g.xyz, h.xyz, vec3f(c.w), vec3f(d.w));
    o[0] = vec4f(mw_dual_response(a.x, a.y, a.z, a.w, b.xyz, d, {hp_alpha}, {hp_beta}, false),
                 0.0);
    """
    # Scalar σ_a would make NG_TT and NG_TRT grey; melanin is RGB, so test its red channel
    # for those two rows only when the three agree: use the grey rows' red value everywhere.
    at_grey = dict(at)
    at_grey["NG_TT"] = np.repeat(at["NG_TT"][:, :1], 3, axis=1)
    at_grey["NG_TRT"] = np.repeat(at["NG_TRT"][:, :1], 3, axis=1)
    want = dual.dual_response(si, sr, cd, n, single, at_grey, at_grey, params)
    got = probe_rows(body.replace("let d = ", "let dd = ").replace(", d, ", ", dd, "),
                     *inputs, requires="mw_dual.wgsl")[:, 0, :3]
    err = np.abs(got - want) / (np.abs(want) + 1e-6 / 2e-4)
    assert err.max() < 2e-4, f"max relative error {err.max():.2e}"
    assert np.any(want[n > 0] != want[n > 0][0])  # the scattered part varies with n
