"""The M LUT bake in both ``longitudinal`` modes against the NumPy float64 bake, channel by
channel; the mode reaching the bake through the uniform; the cache key and the npz
``params_json`` carrying the mode; old LUT files (no mode in their ``params_json``) reading as
the paper's M they were baked with."""

from __future__ import annotations

import json

import numpy as np
import pytest
from support.probe import check_channel

from marschner_wgpu import MarschnerParams, bake, lut

pytestmark = pytest.mark.gpu

MODES = ("energy_conserving", "paper")
M_SETS = {
    "default": MarschnerParams(),
    "beta-floor-0.5": MarschnerParams(beta_r_deg=0.5),
    "beta15-alpha-10": MarschnerParams(beta_r_deg=15.0, alpha_r_deg=-10.0, sigma_a=0.4),
    "beta45-alpha30": MarschnerParams(beta_r_deg=45.0, alpha_r_deg=30.0),
}


@pytest.mark.parametrize("fmt", bake.FORMATS)
@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("pset", sorted(M_SETS))
def test_m_bake_matches_numpy_in_both_modes(device, pset, mode, fmt):
    params = M_SETS[pset].replace(longitudinal=mode)
    size = 128 if pset == "beta-floor-0.5" else 64  # the 0.5° lobes need the texels
    got = bake.bake_luts(params, size, 16, format=fmt).to_numpy()["M"]
    want = lut.bake_numpy(params, size, 16)["M"]
    for i, name in enumerate(lut.M_CHANNELS):
        check_channel(f"{pset} {mode} {name}", got[..., i], want[..., i], fmt)
    assert np.isfinite(got).all() and got.max() <= 65504.0


def test_the_modes_bake_different_m_and_the_same_n(device):
    ec = MarschnerParams()
    a = bake.bake_luts(ec, 32, 32).to_numpy()
    b = bake.bake_luts(ec.replace(longitudinal="paper"), 32, 32).to_numpy()
    assert not np.allclose(a["M"][..., :3], b["M"][..., :3])
    np.testing.assert_array_equal(a["M"][..., 3], b["M"][..., 3])  # cos θ_d
    for k in ("N_R", "N_TT", "N_TRT"):
        np.testing.assert_array_equal(a[k], b[k])
    # near the specular peak the energy-conserving M is about half the paper's
    j = i = 16  # sin θ_i = sin θ_r ≈ 0 texels: θ_h ≈ 0 for α = 0 would be exact; ratio ~½
    assert 0.3 < a["M"][j, i, 0] / b["M"][j, i, 0] < 0.7


def test_cache_key_and_params_json_carry_the_mode(device):
    ec = MarschnerParams(eta=1.61)
    paper = ec.replace(longitudinal="paper")
    la, lb = bake.bake_luts(ec, 16, 16), bake.bake_luts(paper, 16, 16)
    assert la is not lb and la.key != lb.key
    assert la.key[0] == ec.content_hash != paper.content_hash == lb.key[0]
    for luts, mode in ((la, "energy_conserving"), (lb, "paper")):
        arrays = luts.to_numpy()
        assert json.loads(str(arrays["params_json"]))["longitudinal"] == mode
        assert lut.validate_luts(arrays).longitudinal == mode
        np_arrays = lut.bake_numpy(luts.params, 16, 16)
        assert json.loads(str(np_arrays["params_json"]))["longitudinal"] == mode


def test_a_lut_file_without_the_mode_reads_as_paper(tmp_path):
    """LUT files written before the field existed were baked with the paper's M: their
    params_json has no "longitudinal", and they load as "paper" (the file contract)."""
    paper = MarschnerParams(longitudinal="paper")
    arrays = lut.bake_numpy(paper, 16, 16)
    old = json.loads(str(arrays["params_json"]))
    del old["longitudinal"]
    arrays["params_json"] = np.array(json.dumps(old, sort_keys=True, separators=(",", ":")))
    path = lut.save_luts(tmp_path / "old.npz", arrays)
    loaded = lut.load_luts(path)
    assert loaded["params"] == paper
    np.testing.assert_array_equal(loaded["M"], lut.bake_numpy(paper, 16, 16)["M"])
