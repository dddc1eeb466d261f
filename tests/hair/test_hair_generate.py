"""Tests of marschner_wgpu.hair.generate: scalp sampling and strand growth."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from support.hair_models import assert_valid

from marschner_wgpu.hair import encode_hair, generate_hair, grow_strands, sample_scalp


@pytest.fixture(autouse=True)
def _fp_raise():
    with np.errstate(all="raise"):
        yield


# --------------------------------------------------------------------------------------------
# Generators
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("style", ["straight", "wavy", "curly"])
def test_generator_deterministic(style):
    a = encode_hair(generate_hair(300, style, seed=5))
    b = encode_hair(generate_hair(300, style, seed=5))
    c = encode_hair(generate_hair(300, style, seed=6))
    assert a == b
    assert a != c


def test_sphere_scalp_samples():
    roots, normals = sample_scalp(2000, seed=1, cap_angle_deg=40.0)
    np.testing.assert_allclose(np.linalg.norm(roots, axis=1), 1.0, rtol=1e-12)
    np.testing.assert_allclose(roots, normals)
    assert normals[:, 1].min() >= np.cos(np.radians(40.0)) - 1e-12
    # Uniform on the cap: the mean height of a spherical cap is (1 + cos θ)/2.
    assert normals[:, 1].mean() == pytest.approx((1 + np.cos(np.radians(40.0))) / 2, abs=0.01)


def test_strands_start_on_the_scalp():
    model = generate_hair(500, "curly", seed=2)
    roots = model.points[model.offsets[:-1]]
    np.testing.assert_allclose(np.linalg.norm(roots, axis=1), 1.0, rtol=1e-6)
    # Collision keeps every other point outside the unit sphere.
    assert np.linalg.norm(model.points, axis=1).min() >= 1.0 - 1e-6
    assert_valid(model)


def test_mesh_scalp_restricted_to_cone():
    box = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    roots, normals = sample_scalp(1000, mesh=box, seed=3, cap_angle_deg=45.0)
    np.testing.assert_allclose(roots[:, 1], 0.5)  # only the top face faces up
    assert np.abs(roots[:, [0, 2]]).max() <= 0.5 + 1e-12
    assert (normals[:, 1] > 0).all()
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0)
    with pytest.raises(ValueError, match="no mesh face"):
        sample_scalp(10, mesh=box, seed=3, cap_angle_deg=45.0, axis=(1, 1, 1))


def test_straight_strand_geometry():
    roots = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    model = grow_strands(
        roots, roots, segments=8, length=0.5, jitter=0.0, gravity=0.0, lift_deg=90.0
    )
    for s in range(2):
        p = model.strand(s)
        np.testing.assert_allclose(p[0], roots[s])
        np.testing.assert_allclose(p[-1], roots[s] * 1.5, atol=1e-6)
    # With gravity the tips hang lower than the roots.
    hung = grow_strands(roots, roots, jitter=0.0, gravity=3.0)
    assert (hung.points[hung.offsets[1:] - 1, 1] < roots[:, 1] - 0.2).all()


def test_curly_is_a_helix_and_wavy_is_planar():
    root = np.array([[0.0, 1.0, 0.0]])
    kw = {"segments": 200, "length": 1.0, "jitter": 0.0, "gravity": 0.0, "lift_deg": 90.0}
    curly = grow_strands(root, root, style="curly", curl_radius=0.05, **kw).points
    axis_dist = np.hypot(curly[:, 0], curly[:, 2])
    np.testing.assert_allclose(axis_dist[40:], 0.05, rtol=1e-4)  # past the 15 % ramp
    wavy = grow_strands(root, root, style="wavy", curl_radius=0.05, **kw).points
    offsets = wavy[:, [0, 2]].astype(np.float64)
    assert np.linalg.matrix_rank(offsets, tol=1e-6) == 1  # one direction only
    assert np.linalg.norm(offsets, axis=1).max() == pytest.approx(0.05, rel=1e-3)
