"""MarschnerParams: validation messages, derived quantities, JSON round trip, content hash."""

from __future__ import annotations

import dataclasses
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from marschner_wgpu import MarschnerParams, ParamsError
from marschner_wgpu.model.params import BETA_R_MIN_DEG

FIELDS = ["eta", "sigma_a", "alpha_r_deg", "beta_r_deg", "glint_scale", "caustic_width_deg",
          "caustic_fade", "caustic_limit", "eccentricity", "trt", "absorption", "longitudinal"]


def test_field_names_are_the_contract():
    assert [f.name for f in dataclasses.fields(MarschnerParams)] == FIELDS


def test_defaults_inside_table_1():
    p = MarschnerParams()
    assert p.eta == 1.55
    assert all(s >= 0.2 for s in p.sigma_a_rgb)
    assert -10 <= p.alpha_r_deg <= -5
    assert 5 <= p.beta_r_deg <= 10
    assert 0.5 <= p.glint_scale <= 5
    assert 10 <= p.caustic_width_deg <= 25
    assert 0.2 <= p.caustic_fade <= 0.4
    assert 0.2 <= p.caustic_limit <= 0.5
    assert 0.85 <= p.eccentricity <= 1
    assert p.trt == "caustic" and p.absorption == "chord"
    assert p.longitudinal == "energy_conserving"


def test_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        MarschnerParams().eta = 1.6  # type: ignore[misc]


@pytest.mark.parametrize(
    ("field", "value", "expected"),
    [
        ("eta", 1.0, "(1, 3]"),
        ("eta", 0.5, "(1, 3]"),
        ("eta", math.nan, "finite"),
        ("eta", math.inf, "finite"),
        ("eta", "1.5", "finite number"),
        ("eta", True, "finite number"),
        ("sigma_a", -0.1, "[0, 10000]"),
        ("sigma_a", (0.1, -1.0, 0.2), "RGB triple"),
        ("sigma_a", (0.1, 0.2), "RGB triple"),
        ("sigma_a", (0.1, math.nan, 0.2), "RGB triple"),
        ("beta_r_deg", BETA_R_MIN_DEG / 2, f"[{BETA_R_MIN_DEG:g}, 45]"),
        ("beta_r_deg", 0.0, f"[{BETA_R_MIN_DEG:g}, 45]"),
        ("alpha_r_deg", 90.0, "[-30, 30]"),
        ("eccentricity", 0.0, "[0.001, 1]"),
        ("eccentricity", 1e-12, "[0.001, 1]"),
        ("eccentricity", 1.2, "[0.001, 1]"),
        ("trt", "glint", "('caustic', 'plain')"),
        ("absorption", "beer", "('chord', 'paper')"),
        ("longitudinal", "gaussian", "('energy_conserving', 'paper')"),
        ("longitudinal", 1, "('energy_conserving', 'paper')"),
        ("caustic_width_deg", 0.0, "[0.5, 90]"),
        ("caustic_limit", -0.1, "[0, 1]"),
        ("caustic_fade", 0.0, "[0.001, 2]"),
        ("glint_scale", -1.0, "[0, 100]"),
    ],
)
def test_invalid_values_name_field_value_and_range(field, value, expected):
    with pytest.raises(ValueError) as ei:
        MarschnerParams(**{field: value})
    msg = str(ei.value)
    assert isinstance(ei.value, ParamsError)
    assert f"MarschnerParams.{field}" in msg
    assert repr(value) in msg
    assert expected in msg


def test_boundary_values_accepted():
    p = MarschnerParams(beta_r_deg=BETA_R_MIN_DEG, eccentricity=1.0, sigma_a=0.0, eta=3.0)
    assert (p.beta_r_deg, p.eccentricity, p.sigma_a, p.eta) == (BETA_R_MIN_DEG, 1.0, 0.0, 3.0)
    assert MarschnerParams(eccentricity=1e-3).eccentricity == 1e-3


def test_tied_lobe_parameters_table_1():
    p = MarschnerParams(alpha_r_deg=-8.0, beta_r_deg=6.0)
    a_r, a_tt, a_trt = p.alphas_rad
    b_r, b_tt, b_trt = p.betas_rad
    assert a_r == pytest.approx(math.radians(-8.0))
    assert a_tt == pytest.approx(-a_r / 2)
    assert a_trt == pytest.approx(-3 * a_r / 2)
    assert b_tt == pytest.approx(b_r / 2)
    assert b_trt == pytest.approx(2 * b_r)


def test_from_melanin_coefficients():
    p = MarschnerParams.from_melanin(2.0, 1.0, beta_r_deg=6.0)
    assert p.sigma_a == pytest.approx((2 * 0.419 + 0.187, 2 * 0.697 + 0.4, 2 * 1.37 + 1.05))
    assert p.beta_r_deg == 6.0
    assert p.channels == 3
    with pytest.raises(ValueError, match="eumelanin"):
        MarschnerParams.from_melanin(-1.0)


def test_scalar_sigma_is_single_channel():
    p = MarschnerParams(sigma_a=0.3)
    assert not p.rgb and p.channels == 1 and p.sigma_a_rgb == (0.3, 0.3, 0.3)


def test_numpy_sigma_is_accepted():
    import numpy as np

    assert MarschnerParams(sigma_a=np.array([0.1, 0.2, 0.3])).sigma_a == (0.1, 0.2, 0.3)
    assert MarschnerParams(sigma_a=np.float32(0.5)).sigma_a == 0.5


finite = st.floats(allow_nan=False, allow_infinity=False)
params_strategy = st.builds(
    MarschnerParams,
    eta=st.floats(1.0001, 3.0),
    sigma_a=st.one_of(st.floats(0.0, 1e4), st.tuples(*[st.floats(0.0, 1e4)] * 3)),
    alpha_r_deg=st.floats(-30.0, 30.0),
    beta_r_deg=st.floats(BETA_R_MIN_DEG, 45.0),
    glint_scale=st.floats(0.0, 100.0),
    caustic_width_deg=st.floats(0.5, 90.0),
    caustic_fade=st.floats(1e-3, 2.0),
    caustic_limit=st.floats(0.0, 1.0),
    eccentricity=st.floats(1e-3, 1.0),
    trt=st.sampled_from(["caustic", "plain"]),
    absorption=st.sampled_from(["chord", "paper"]),
    longitudinal=st.sampled_from(["energy_conserving", "paper"]),
)


@settings(max_examples=200, derandomize=True, deadline=None)
@given(params_strategy)
def test_json_round_trip_is_exact(p):
    text = p.to_json()
    q = MarschnerParams.from_json(text)
    assert q == p
    assert q.to_json() == text
    assert q.content_hash == p.content_hash


def test_json_is_stable_and_hash_changes_with_any_field():
    p = MarschnerParams()
    assert p.to_json() == MarschnerParams().to_json()
    assert p.to_json().startswith('{"absorption":"chord"')
    seen = {p.content_hash}
    for change in [dict(eta=1.56), dict(sigma_a=0.3), dict(trt="plain"),
                   dict(alpha_r_deg=-7.0), dict(caustic_limit=0.4),
                   dict(longitudinal="paper")]:
        h = p.replace(**change).content_hash
        assert h not in seen
        seen.add(h)


def test_from_json_errors():
    with pytest.raises(ValueError, match="not valid JSON"):
        MarschnerParams.from_json("{")
    with pytest.raises(ValueError, match="no field 'colour'"):
        MarschnerParams.from_json('{"colour": 1}')
    with pytest.raises(ValueError, match="MarschnerParams.eta"):
        MarschnerParams.from_json('{"eta": 0.9}')


def test_input_mistakes_are_params_errors_not_type_errors():
    """Every way to hand MarschnerParams bad input is a ParamsError (a MarschnerError)."""
    from marschner_wgpu.errors import MarschnerError, ParamsError

    p = MarschnerParams()
    with pytest.raises(ParamsError, match="no field 'etta'"):
        p.replace(etta=1.6)
    with pytest.raises(ParamsError, match="must be a str, got int"):
        MarschnerParams.from_json(3)
    with pytest.raises(ParamsError, match="must be a mapping, got list"):
        MarschnerParams.from_dict([("eta", 1.6)])
    with pytest.raises(ParamsError, match="not valid JSON"):
        MarschnerParams.from_json(b"\xff")
    with pytest.raises(ParamsError, match=r"MarschnerParams.trt = 'glossy' is invalid: "
                                          r"expected one of \('caustic', 'plain'\)"):
        p.replace(trt="glossy")
    assert issubclass(ParamsError, MarschnerError)


def test_modes_come_from_the_vocabulary():
    from marschner_wgpu import vocabulary
    from marschner_wgpu.model import params

    assert params.TRT_MODES is vocabulary.TRT_MODES
    assert params.ABSORPTION_MODES is vocabulary.ABSORPTION_MODES
    assert params.LONGITUDINAL_MODES is vocabulary.LONGITUDINAL_MODES
    assert vocabulary.DEFAULT_LONGITUDINAL == MarschnerParams().longitudinal


def test_json_without_longitudinal_reads_as_paper_but_the_default_is_energy_conserving():
    """JSON written before the field existed (older LUT files' ``params_json``, params files)
    was made with the paper's M: a missing key reads as ``LONGITUDINAL_UNMARKED`` = "paper".
    The constructor and ``from_dict`` keep the dataclass default, as for every field."""
    from marschner_wgpu import vocabulary

    assert vocabulary.LONGITUDINAL_UNMARKED == "paper"
    new = MarschnerParams()
    old = {k: v for k, v in new.to_dict().items() if k != "longitudinal"}
    import json

    legacy = json.dumps(old, sort_keys=True, separators=(",", ":"))
    assert MarschnerParams.from_json(legacy) == new.replace(longitudinal="paper")
    assert MarschnerParams.from_dict(old) == new
    assert MarschnerParams.from_json(new.to_json()) == new  # written files say which
    assert '"longitudinal":"energy_conserving"' in new.to_json()


def test_variances_are_twice_beta_squared():
    """√v_p = 2β_p: the paper's lobe width over θ_r (β is over θ_h = (θ_i + θ_r)/2)."""
    p = MarschnerParams(beta_r_deg=6.0)
    for v, b in zip(p.variances, p.betas_rad, strict=True):
        assert math.sqrt(v) == pytest.approx(2 * b, rel=1e-15)
