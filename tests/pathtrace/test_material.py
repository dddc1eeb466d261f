"""``pathtrace.material``: MarschnerParams → Mitsuba ``hair`` (no Mitsuba needed)."""

from __future__ import annotations

import math

import pytest

from marschner_wgpu.model.params import MarschnerParams
from marschner_wgpu.pathtrace import material


@pytest.mark.parametrize("beta", [0.5, 2.5, 5.0, 7.5, 10.0, 20.0, 45.0])
def test_longitudinal_roughness_gives_twice_beta_over_theta_r(beta):
    b = material.longitudinal_roughness(beta)
    assert 0.0 < b <= 1.0
    assert material.longitudinal_width(b) == pytest.approx(2.0 * math.radians(beta), rel=1e-9)


def test_longitudinal_roughness_refuses_what_c16_cannot_reach():
    with pytest.raises(ValueError, match="2β_R"):
        material.longitudinal_roughness(200.0)


def test_hair_bsdf_maps_eta_tilt_and_absorption():
    p = MarschnerParams(eta=1.6, alpha_r_deg=-5.0, sigma_a=0.7)
    d = material.hair_bsdf(p, azimuthal_roughness=0.3)
    assert d["int_ior"] == ("float", 1.6) and d["ext_ior"] == ("float", 1.0)
    assert d["scale_tilt"] == ("float", -5.0)  # α_R as is on root → tip curves
    assert d["sigma_a"] == ("rgb", (0.7, 0.7, 0.7))  # per unit radius in both
    assert d["azimuthal_roughness"] == ("float", 0.3)
    with pytest.raises(ValueError):
        material.hair_bsdf(p, azimuthal_roughness=1.5)


def test_unmapped_differences_name_what_the_reference_cannot_do():
    notes = material.unmapped_differences(MarschnerParams())
    assert any("caustic" in n for n in notes)
    plain = MarschnerParams(trt="plain", eccentricity=0.9, absorption="paper")
    notes = " ".join(material.unmapped_differences(plain))
    assert "eccentricity = 0.9" in notes and "absorption = 'paper'" in notes
    assert "caustic" not in notes


def test_logistic_scale_of_the_default():
    s = material.logistic_scale(material.DEFAULT_AZIMUTHAL_ROUGHNESS)
    assert 0.03 < s < 0.1  # a few degrees: narrow next to Marschner's N, converges at 16+ spp


@pytest.mark.parametrize("name", ["material", "mitsuba_scene", "compare", "render"])
def test_doctests(name):
    import doctest
    import importlib

    module = importlib.import_module(f"marschner_wgpu.pathtrace.{name}")
    result = doctest.testmod(module)
    assert result.failed == 0
