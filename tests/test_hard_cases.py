"""MODEL-SPEC §12 hard cases, each checked at every level where it can occur.

Level 1, here: the float64 reference. Each case asserts finite, non-negative, bounded output,
and continuity where the physics is continuous. (GPU levels: see the ``gpu`` tests below.)
"""

from __future__ import annotations

import numpy as np
import pytest

from marschner_wgpu import reference as ref
from hard_cases import CASES

CASE_IDS = [c.name for c in CASES]


def reference_radiance(case):
    """S·cos θ_i from the vectors, per triple and colour, as the render computes it."""
    L, V, T = case.arrays()
    a = ref.hair_angles(L, V, T)
    sin_i, sin_r, cos_phi = a[..., 0], a[..., 1], a[..., 2]
    th_i, th_r = ref.safe_asin(sin_i), ref.safe_asin(sin_r)
    s = ref.scattering(th_i, th_r, ref.safe_acos(cos_phi), case.params)
    return a, s * ref.safe_sqrt(1 - sin_i**2)[..., None]


@pytest.mark.parametrize("case", CASES, ids=CASE_IDS)
def test_reference_angles_finite_and_in_range(case):
    a, _ = reference_radiance(case)
    assert np.isfinite(a).all()
    assert (np.abs(a[..., :3]) <= 1).all() and (a[..., 3] >= 0).all() and (a[..., 3] <= 1).all()


@pytest.mark.parametrize("case", CASES, ids=CASE_IDS)
def test_reference_radiance_finite_nonnegative_bounded(case):
    _, s = reference_radiance(case)
    assert np.isfinite(s).all() and (s >= 0).all() and (s <= ref.S_MAX).all(), case.spec_item


@pytest.mark.parametrize("case", CASES, ids=CASE_IDS)
def test_reference_lobes_finite_nonnegative(case):
    L, V, T = case.arrays()
    a = ref.hair_angles(L, V, T)
    th_d = 0.5 * (ref.safe_asin(a[..., 1]) - ref.safe_asin(a[..., 0]))
    n = ref.azimuthal(ref.safe_acos(a[..., 2]), th_d, case.params, phi_h=0.3)
    m = ref.longitudinal(ref.safe_asin(a[..., 0]), ref.safe_asin(a[..., 1]), case.params)
    for x in (n, m):
        assert np.isfinite(x).all() and (x >= 0).all()
    assert (n <= 3 / (2 * ref.DPHI_MIN) + 1e3).all()


@pytest.mark.parametrize("case", [c for c in CASES if c.continuity],
                         ids=[c.name for c in CASES if c.continuity])
def test_reference_continuity(case):
    for td_a, phi_a, td_b, phi_b in case.continuity:
        a = ref.azimuthal(phi_a, td_a, case.params)
        b = ref.azimuthal(phi_b, td_b, case.params)
        np.testing.assert_allclose(a, b, atol=2e-4, err_msg=case.name)


def test_plain_trt_at_the_caustic_is_capped_not_infinite():
    """The cap of DPHI_MIN is the documented bound of plain N_TRT per root."""
    case = {c.name: c for c in CASES}["trt_caustic_plain"]
    _, phi_c, _, _ = ref.trt_caustic(np.array(case.params.eta), case.params)
    phi = float(phi_c) + np.linspace(-1e-9, 1e-9, 201)
    n = ref.azimuthal(phi, 0.0, case.params)[:, 2, 0]
    assert np.isfinite(n).all() and n.max() <= 3 / (2 * ref.DPHI_MIN)


def test_tangent_sign_flip_moves_the_r_highlight():
    """§12.11: flipping T mirrors θ (sin θ → −sin θ); R is shifted by α_R toward the tip, so
    the sign matters and a flipped strip would move its highlight to the other side."""
    p = CASES[0].params
    th = np.linspace(-0.6, 0.6, 2001)
    m_r = ref.longitudinal(th, th, p)[:, 0]
    m_r_flipped = ref.longitudinal(-th, -th, p)[:, 0]
    assert th[np.argmax(m_r)] == pytest.approx(p.alphas_rad[0], abs=1e-3)
    assert th[np.argmax(m_r_flipped)] == pytest.approx(-p.alphas_rad[0], abs=1e-3)
