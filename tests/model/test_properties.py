"""Property tests: finite, non-negative, bounded output for any accepted parameters and any
direction triple (L, V, T), in the float64 reference and in the WGSL functions.

Parameters are drawn across and beyond [M03] Table 1, up to the edges ``MarschnerParams``
accepts (η ∈ (1, 3], σ_a ∈ [0, 1e4] scalar or RGB, α_R ∈ [−30°, 30°], β_R ∈ [0.5°, 45°],
a ∈ [1e-3, 1], …; the reference also evaluates the eccentric TRT at φ_h ∈ [−π, π]).
Each example carries 256 direction triples: generic unit vectors from a seeded generator mixed
with the exact degeneracies of MODEL-SPEC §12 (T = ±L, T = ±V, L = ±V, L = V = T,
axis-aligned vectors, vectors a rounding step longer than 1, L ⊥ T, L within 1e-4 rad of T).
The GPU evaluates all 256 triples of an example in one probe dispatch (one pipeline for every
example: the parameters travel per row). Hypothesis runs derandomized (fixed sequence).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from support.hard_cases import m_peak, n_bound

from marschner_wgpu import MarschnerParams
from marschner_wgpu import reference as ref
from marschner_wgpu.model.params import BETA_R_MIN_DEG, ECCENTRICITY_MIN, ETA_MAX, SIGMA_A_MAX

N_TRIPLES = 256
KINDS = ("generic", "T=L", "T=-L", "T=V", "T=-V", "L=V", "L=-V", "axis_aligned",
         "slightly_long", "L=V=T", "L_perp_T", "L_near_T")
ULP_LONG = 1.0 + 3e-7


def _edge_or(strategy, *edges):
    return st.one_of(st.sampled_from(edges), strategy)


def _floats(lo, hi, **kw):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False, **kw)


_sigma = _edge_or(st.floats(-6, 4).map(lambda e: min(10.0**e, SIGMA_A_MAX)), 0.0, 0.2, 1e4)

PARAMS = st.builds(
    MarschnerParams,
    eta=_edge_or(_floats(1.0, ETA_MAX, exclude_min=True), math.nextafter(1.0, 2.0), 1.0 + 1e-6,
                 1.55, 2.0, ETA_MAX),
    sigma_a=st.one_of(_sigma, st.tuples(_sigma, _sigma, _sigma)),
    alpha_r_deg=_edge_or(_floats(-30.0, 30.0), -30.0, -10.0, -5.0, 0.0, 30.0),
    beta_r_deg=_edge_or(_floats(BETA_R_MIN_DEG, 45.0), BETA_R_MIN_DEG, 5.0, 10.0, 45.0),
    glint_scale=_edge_or(_floats(0.0, 100.0), 0.0, 0.5, 5.0, 100.0),
    caustic_width_deg=_edge_or(_floats(0.5, 90.0), 0.5, 10.0, 25.0, 90.0),
    caustic_fade=_edge_or(_floats(1e-3, 2.0), 1e-3, 0.2, 0.4, 2.0),
    caustic_limit=_edge_or(_floats(0.0, 1.0), 0.0, 0.2, 0.5, 1.0),
    eccentricity=_edge_or(_floats(ECCENTRICITY_MIN, 1.0), ECCENTRICITY_MIN, 0.5, 0.85, 1.0),
    trt=st.sampled_from(["caustic", "plain"]),
    absorption=st.sampled_from(["chord", "paper"]),
    longitudinal=st.sampled_from(["energy_conserving", "paper"]),
)

SETTINGS = settings(max_examples=40, derandomize=True, deadline=None, database=None,
                    suppress_health_check=[HealthCheck.too_slow])


def _unit_rows(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(n > 1e-12, v / np.where(n > 1e-12, n, 1.0), np.array([0.0, 1.0, 0.0]))


def triples(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """256 (L, V, T) unit-vector triples: every kind of ``KINDS`` in turn, from ``seed``."""
    rng = np.random.default_rng(seed)
    L, V, T = (_unit_rows(rng.normal(size=(N_TRIPLES, 3))) for _ in range(3))
    kind = np.arange(N_TRIPLES) % len(KINDS)

    def sel(name):
        return kind == KINDS.index(name)

    T[sel("T=L")] = L[sel("T=L")]
    T[sel("T=-L")] = -L[sel("T=-L")]
    T[sel("T=V")] = V[sel("T=V")]
    T[sel("T=-V")] = -V[sel("T=-V")]
    V[sel("L=V")] = L[sel("L=V")]
    V[sel("L=-V")] = -L[sel("L=-V")]
    k = sel("axis_aligned")
    for arr in (L, V, T):
        axis = np.eye(3)[rng.integers(0, 3, k.sum())] * rng.choice([-1.0, 1.0], (k.sum(), 1))
        arr[k] = axis
    k = sel("slightly_long")
    L[k], V[k], T[k] = L[k] * ULP_LONG, V[k] * ULP_LONG, T[k] * ULP_LONG
    k = sel("L=V=T")
    V[k] = L[k]
    T[k] = L[k]
    k = sel("L_perp_T")
    L[k] = _unit_rows(L[k] - np.sum(L[k] * T[k], -1, keepdims=True) * T[k])
    k = sel("L_near_T")
    L[k] = _unit_rows(T[k] + 1e-4 * _unit_rows(np.cross(T[k], V[k] + 0.1)))
    return L, V, T


@SETTINGS
@given(params=PARAMS, seed=st.integers(0, 2**32 - 1))
def test_reference_is_finite_nonnegative_bounded(params, seed):
    L, V, T = triples(seed)
    a = ref.hair_angles(L, V, T)
    assert np.isfinite(a).all() and (np.abs(a[:, :3]) <= 1).all()
    assert ((a[:, 3] >= 0) & (a[:, 3] <= 1)).all()
    th_i, th_r = ref.safe_asin(a[:, 0]), ref.safe_asin(a[:, 1])
    phi = ref.safe_acos(a[:, 2])
    phi_h = np.linspace(-np.pi, np.pi, N_TRIPLES)  # exercises eccentricity's η*(φ_h)
    m = ref.longitudinal(th_i, th_r, params)
    n = ref.azimuthal(phi, 0.5 * (th_r - th_i), params, phi_h=phi_h)
    s = ref.scattering(th_i, th_r, phi, params, phi_h=phi_h)
    for name, x in (("M", m), ("N", n), ("S", s)):
        assert np.isfinite(x).all(), f"{name} not finite for {params}"
        assert (x >= 0).all(), f"{name} negative for {params}"
    assert (m <= m_peak(params) * (1 + 1e-12)).all()
    assert (n <= n_bound(params)).all()
    assert (s <= ref.S_MAX).all()


@pytest.mark.gpu
@SETTINGS
@given(params=PARAMS, seed=st.integers(0, 2**32 - 1))
# Found by this test: η = 1 + 2e-16 is 1 in f32, and at θ_d = 90° (triple 67 of seed 4)
# σ_a′ = σ_a / cos θ_t was 0/0 (N_TRT NaN) before the COS_THETA_D_MIN floor in σ_a′.
@example(params=MarschnerParams(eta=math.nextafter(1.0, 2.0), sigma_a=0.0, alpha_r_deg=-30.0,
                                beta_r_deg=BETA_R_MIN_DEG, glint_scale=0.0,
                                caustic_width_deg=0.5, caustic_fade=1e-3, caustic_limit=0.0,
                                eccentricity=ECCENTRICITY_MIN),
         seed=4)
def test_wgsl_chain_is_finite_nonnegative_bounded(params, seed):
    from support.probe import marschner_chain

    L, V, T = triples(seed)
    out = marschner_chain(L, V, T, params, phi_h=np.linspace(-np.pi, np.pi, N_TRIPLES))
    for name, x in out.items():
        bad = ~np.isfinite(x)
        assert not bad.any(), (f"{name}: {int(bad.sum())} NaN/inf, first at triple "
                               f"{int(np.flatnonzero(bad.any(axis=tuple(range(1, x.ndim))))[0])}"
                               f" for {params}")
    a = out["angles"]
    assert (np.abs(a[:, :3]) <= 1).all() and ((a[:, 3] >= 0) & (a[:, 3] <= 1)).all()
    assert (out["M"] >= 0).all() and (out["N"] >= 0).all(), params
    # f32 rounding of the peak value (a few ulps)
    assert (out["M"] <= m_peak(params) * (1 + 1e-5)).all(), params
    assert (out["N"] <= n_bound(params)).all(), params
    assert (out["N_TRT_eccentric"] >= 0).all(), params
    assert (out["N_TRT_eccentric"] <= n_bound(params)).all(), params
