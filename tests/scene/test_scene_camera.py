"""Tests of marschner_wgpu.scene.camera: view and projection matrices, the WGSL upload, and
near/far planes from bounds."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from marschner_wgpu import scene as S
from marschner_wgpu.errors import SceneError
from marschner_wgpu.scene import Camera


@pytest.fixture(autouse=True)
def _raise_on_fp_errors():
    with np.errstate(all="raise"):
        yield


def ndc(m: np.ndarray, p) -> np.ndarray:
    c = m.astype(np.float64) @ np.append(np.asarray(p, dtype=np.float64), 1.0)
    return c[:3] / c[3]


def test_view_matrix_is_right_handed_looking_down_minus_z():
    cam = Camera(eye=(1, 2, 5), target=(1, 2, 0))
    v = cam.view_matrix()
    np.testing.assert_allclose(v @ [1, 2, 5, 1], [0, 0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(v @ [1, 2, 0, 1], [0, 0, -5, 1], atol=1e-12)
    np.testing.assert_allclose(v[:3, :3] @ v[:3, :3].T, np.eye(3), atol=1e-12)
    assert np.linalg.det(v[:3, :3]) == pytest.approx(1.0)


def test_projection_maps_target_to_centre_and_near_far_to_0_1():
    cam = Camera(eye=(0.5, 1.0, 4.0), target=(0.0, 0.2, 0.0), up=(0, 1, 0), fov_deg=35)
    near, far = 0.5, 20.0
    m = cam.view_proj(640, 480, near=near, far=far)
    assert m.dtype == np.float32 and m.shape == (4, 4)
    np.testing.assert_allclose(ndc(m, cam.target)[:2], [0, 0], atol=1e-6)
    eye, f = np.asarray(cam.eye), cam.forward
    assert ndc(m, eye + near * f)[2] == pytest.approx(0.0, abs=1e-5)
    assert ndc(m, eye + far * f)[2] == pytest.approx(1.0, abs=1e-5)
    # screen orientation: up is +y, the camera's right is +x
    right = np.cross(f, [0, 1, 0])
    assert ndc(m, np.asarray(cam.target) + 0.1 * np.array([0, 1, 0]))[1] > 0
    assert ndc(m, np.asarray(cam.target) + 0.1 * right)[0] > 0
    # the vertical field of view reaches the top edge; aspect scales x
    top = eye + 3.0 * (f * math.cos(math.radians(17.5)) +
                       np.cross(right / np.linalg.norm(right), f) * math.sin(math.radians(17.5)))
    assert ndc(m, top)[1] == pytest.approx(1.0, abs=1e-5)


def test_view_proj_for_wgsl_is_column_major():
    cam = Camera()
    m = cam.view_proj(512, 256, near=0.1, far=10.0)
    w = cam.view_proj_for_wgsl(512, 256, near=0.1, far=10.0)
    assert w.dtype == np.float32 and w.flags.c_contiguous and w.nbytes == 64
    cols = np.frombuffer(w.tobytes(), dtype=np.float32).reshape(4, 4)  # row i = column i
    np.testing.assert_array_equal(cols.T, m)


def test_near_far_encloses_bounds():
    cam = Camera()
    lo, hi = np.array([-1.0, -1.2, -1.0]), np.array([1.0, 1.5, 1.0])
    near, far = cam.near_far(lo, hi)
    assert 0 < near < far
    m = cam.view_proj(512, 512, bounds=(lo, hi))
    for x in (lo[0], hi[0]):
        for y in (lo[1], hi[1]):
            for z in (lo[2], hi[2]):
                assert 0.0 < ndc(m, (x, y, z))[2] < 1.0
    # eye inside the box: near is floored, not ≤ 0
    n2, f2 = cam.near_far([-10, -10, -10], [10, 10, 10])
    assert n2 == pytest.approx(f2 * S.NEAR_FAR_MIN_RATIO)
    # box behind the eye: nothing visible, the defaults come back
    assert cam.near_far([-1, -1, 10], [1, 1, 11]) == (S.DEFAULT_NEAR, S.DEFAULT_FAR)
    with pytest.raises(SceneError, match="bounds_min ≤ bounds_max"):
        cam.near_far(hi, lo)
    with pytest.raises(SceneError, match="finite 3-vectors"):
        cam.near_far([0, 0, math.nan], hi)


def test_tiny_components_do_not_raise():
    # under np.seterr(all="raise") a harmless underflow must not escape the camera maths
    cam = Camera(eye=(0.0, 5e-324, 0.0), target=(1.0, 0.0, 1e-300), up=(1e-200, 1.0, 0.0))
    assert np.all(np.isfinite(cam.view_proj(64, 64, bounds=((-1, -1, -1), (1, 1, 1)))))


_coord = st.integers(-500, 500).map(lambda i: i / 10)  # a grid: no subnormal noise


@settings(max_examples=60, deadline=None)
@given(eye=st.tuples(_coord, _coord, _coord), target=st.tuples(_coord, _coord, _coord),
       fov=st.floats(5, 150), t=st.floats(0, 1))
def test_projection_depth_is_monotone_in_0_1(eye, target, fov, t):
    d = np.subtract(target, eye)
    if np.linalg.norm(d) < 1e-3 or np.linalg.norm(np.cross(d / np.linalg.norm(d),
                                                           [0, 1, 0])) < 1e-2:
        return
    cam = Camera(eye=eye, target=target, fov_deg=fov)
    near, far = 0.1, 100.0
    m = cam.view_proj(300, 200, near=near, far=far)
    depth = near + t * (far - near)
    z = ndc(m, np.asarray(eye) + depth * cam.forward)[2]
    # float32 matrix: the eye translation (|eye| ≤ 87) rounds at ~5e-6 absolute, which
    # the near plane (0.1) magnifies in z_ndc = f(1 − near/d)/(f − near): allow 1e-4
    assert -1e-4 <= z <= 1 + 1e-4
    z2 = ndc(m, np.asarray(eye) + min(far, depth * 1.01 + 1e-3) * cam.forward)[2]
    assert z2 >= z - 1e-4
