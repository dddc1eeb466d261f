"""The COS_THETA_D_MIN floor inside σ_a′ = σ_a/√(1 − sin²θ_d/η²): at θ_d = 90° with η = 1 in
f32 (``MarschnerParams`` accepts η = 1 + 2e-16, which rounds to 1) cos θ_t is 0, and σ_a′
was σ_a/0 (0/0 = NaN for σ_a = 0, NaN in N_TRT). Reference and WGSL clamp cos θ_d alike."""

from __future__ import annotations

import math

import numpy as np
import pytest
from support.probe import assert_close, cols, f64, probe

from marschner_wgpu import MarschnerParams
from marschner_wgpu import reference as ref

pytestmark = pytest.mark.gpu

ETA_NEXT = math.nextafter(1.0, 2.0)  # the smallest η accepted; 1.0 in f32
SIGMAS = np.array([0.0, 0.2, 1e4])


def test_below_the_floor_is_the_floor_in_the_reference():
    c = ref.COS_THETA_D_MIN
    for eta in (ETA_NEXT, 1.55):
        below = ref.sigma_a_prime(SIGMAS, eta, np.array([0.0, 0.5 * c, c])[:, None])
        assert np.isfinite(below).all()
        np.testing.assert_array_equal(below, np.broadcast_to(below[-1], below.shape))
    # at η = 1: cos θ_t = √(1 − (1 − c²)) = c at the floor, so σ_a′ = σ_a / c
    np.testing.assert_allclose(ref.sigma_a_prime(SIGMAS, 1.0, 0.0), SIGMAS / c, rtol=1e-9)
    # just above the floor, the unclamped formula
    c2 = 2.0 * c
    want = SIGMAS / math.sqrt(1.0 - (1.0 - c2 * c2) / 1.55**2)
    np.testing.assert_allclose(ref.sigma_a_prime(SIGMAS, 1.55, c2), want, rtol=1e-12)


def test_wgsl_at_the_floor_matches_the_reference_and_is_finite():
    c = ref.COS_THETA_D_MIN
    cos_d = f64([0.0, 0.25 * c, c, 2.0 * c, 0.5])
    for eta in (ETA_NEXT, 1.05):
        out = probe("o[0] = vec4f(mw_sigma_a_prime(vec3f(0.0, 0.2, 1e4), a.x, a.y), 0.0);",
                    cols(np.full(cos_d.size, eta), cos_d))[:, 0, :3]
        want = ref.sigma_a_prime(SIGMAS, f64(eta), cos_d[:, None])
        # η = 1 at the floor: cos θ_t = √(1 − (1 − c)(1 + c)) loses digits to the f32
        # cancellation (≈ 6e-8 of c² = 1e-6: 3 % of cos θ_t); elsewhere a few roundings
        rtol = 0.05 if f64(eta) == 1.0 else 4e-6
        assert_close(f"sigma_a_prime eta={eta!r}", out, want, 0.0, rtol)


def test_the_chain_at_eta_next_to_one_is_finite():
    from support.probe import marschner_chain

    # the case that gave NaN in N_TRT: η = 1 + 2e-16, σ_a = 0, θ_i = −90°, θ_r = 90°
    p = MarschnerParams(eta=ETA_NEXT, sigma_a=0.0, beta_r_deg=0.5, eccentricity=0.001)
    L = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0]])
    V = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    T = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    out = marschner_chain(L, V, T, p)
    for name, x in out.items():
        assert np.isfinite(x).all(), (name, x)
    assert (out["N"] >= 0).all()
