"""The LUT file contract: axes, maps, the NumPy bake, npz round trip and load errors."""

from __future__ import annotations

import numpy as np
import pytest

from marschner_wgpu import LutFormatError, MarschnerParams, lut
from marschner_wgpu import reference as ref


@pytest.fixture(scope="module")
def small():
    return lut.bake_numpy(MarschnerParams(), 32, 24, n_axis="cos_phi")


@pytest.mark.parametrize("n", [16, 17, 256, 2048])
def test_texel_centres(n):
    s = lut.texel_centers_signed(n)
    c = lut.texel_centers_unsigned(n)
    np.testing.assert_allclose(s, -1 + (2 * np.arange(n) + 1) / n)
    np.testing.assert_allclose(c, (np.arange(n) + 0.5) / n)
    # value → u lands exactly on the texel centre (i + ½)/n, and back
    u = (np.arange(n) + 0.5) / n
    np.testing.assert_allclose(lut.signed_to_u(s), u, atol=1e-15)
    np.testing.assert_allclose(lut.unsigned_to_u(c), u, atol=1e-15)
    np.testing.assert_allclose(lut.u_to_signed(lut.signed_to_u(s)), s, atol=1e-15)
    np.testing.assert_allclose(lut.u_to_unsigned(lut.unsigned_to_u(c)), c, atol=1e-15)
    assert s.min() > -1 and s.max() < 1 and c.min() > 0 and c.max() < 1


def test_bake_numpy_layout_and_values(small):
    p = MarschnerParams()
    a = small
    assert a["M"].shape == (32, 32, 4) and a["N_R"].shape == (24, 24)
    assert a["N_TT"].shape == (24, 24, 3) and a["N_TRT"].shape == (24, 24, 3)
    for k in ("M", "N_R", "N_TT", "N_TRT", "sin_theta_i", "cos_phi"):
        assert a[k].dtype == np.float32
    # rows index sin θ_r, columns sin θ_i
    i, j = 5, 20
    # the float64 centres (the stored axes are their float32 roundings)
    si, sr = lut.texel_centers_signed(32)[i], lut.texel_centers_signed(32)[j]
    m = ref.longitudinal(np.arcsin(si), np.arcsin(sr), p)
    np.testing.assert_allclose(a["M"][j, i, :3], m, rtol=1e-6)
    assert a["M"][j, i, 3] == pytest.approx(ref.cos_theta_d_from_sines(si, sr), rel=1e-6)
    # rows index cos θ_d, columns cos φ
    i, j = 3, 17
    n = ref.azimuthal(np.arccos(lut.texel_centers_signed(24)[i]),
                      np.arccos(lut.texel_centers_unsigned(24)[j]), p)
    np.testing.assert_allclose(a["N_R"][j, i], n[0, 0], rtol=1e-6)
    np.testing.assert_allclose(a["N_TT"][j, i], n[1], rtol=1e-6)
    np.testing.assert_allclose(a["N_TRT"][j, i], n[2], rtol=1e-6)


def test_single_channel_has_one_channel():
    a = lut.bake_numpy(MarschnerParams(sigma_a=0.4), 16, 16)
    assert a["N_TT"].shape == (16, 16, 1) and a["N_TRT"].shape == (16, 16, 1)


def test_supersampling_averages_the_singular_lobes_only():
    p = MarschnerParams(sigma_a=0.0, trt="plain")
    a1 = lut.bake_numpy(p, 16, 32, supersample=1)
    a4 = lut.bake_numpy(p, 16, 32, supersample=4)
    np.testing.assert_array_equal(a1["N_R"], a4["N_R"])
    np.testing.assert_array_equal(a1["M"], a4["M"])
    assert not np.array_equal(a1["N_TRT"], a4["N_TRT"])
    # an average of a non-negative function stays within its range on the texel
    assert a4["N_TRT"].max() <= ref.LUT_VALUE_MAX


def test_values_clamped_to_f16_range():
    a = lut.bake_numpy(MarschnerParams(beta_r_deg=0.5, sigma_a=0.0, trt="plain"), 64, 64)
    for k in ("M", "N_R", "N_TT", "N_TRT"):
        assert np.isfinite(a[k]).all() and a[k].max() <= ref.LUT_VALUE_MAX


@pytest.mark.parametrize("bad", [15, 2049, 0, 3.5, True, "256"])
def test_bad_sizes(bad):
    with pytest.raises(ValueError, match="m_size"):
        lut.bake_numpy(MarschnerParams(), bad, 16)


def test_npz_round_trip(tmp_path, small):
    path = lut.save_luts(tmp_path / "l.npz", small)
    back = lut.load_luts(path)
    assert back["params"] == MarschnerParams()
    for k, v in small.items():
        np.testing.assert_array_equal(back[k], v)


def _corrupt(tmp_path, arrays, name="bad.npz", **changes):
    a = dict(arrays)
    for k, v in changes.items():
        if v is None:
            a.pop(k)
        else:
            a[k] = v
    p = tmp_path / name
    np.savez(p, **a)
    return p


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (dict(N_TT=None), "missing key 'N_TT'"),
        (dict(format_version=np.array(2, np.int32)), "unknown format_version 2"),
        (dict(M=np.zeros((32, 32, 3), np.float32)), "M has shape (32, 32, 3), expected "
                                                     "(32, 32, 4)"),
        (dict(N_R=np.zeros((24, 24), np.float64)), "N_R has dtype float64, expected float32"),
        (dict(params_json=np.array('{"eta": 0.5}')), "params_json is not valid"),
        (dict(cos_phi=np.linspace(-1, 1, 24).astype(np.float32)), "texel centres"),
    ],
)
def test_load_errors(tmp_path, small, change, message):
    p = _corrupt(tmp_path, small, **change)
    with pytest.raises(LutFormatError) as ei:
        lut.load_luts(p)
    assert message in str(ei.value) and str(p) in str(ei.value)


def test_load_non_finite_texel_names_index(tmp_path, small):
    m = small["M"].copy()
    m[3, 4, 1] = np.nan
    p = _corrupt(tmp_path, small, M=m)
    with pytest.raises(LutFormatError, match=r"M has a non-finite texel nan at index \(3, 4, 1\)"):
        lut.load_luts(p)


def test_load_not_a_file(tmp_path):
    with pytest.raises(LutFormatError, match="no such file"):
        lut.load_luts(tmp_path / "nope.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(LutFormatError, match="not a readable .npz"):
        lut.load_luts(tmp_path / "junk.npz")


def test_save_refuses_invalid_and_keeps_existing_file(tmp_path, small):
    target = tmp_path / "l.npz"
    lut.save_luts(target, small)
    before = target.read_bytes()
    bad = dict(small)
    bad["N_R"] = bad["N_R"][:3]
    with pytest.raises(LutFormatError):
        lut.save_luts(target, bad)
    assert target.read_bytes() == before


def test_previews_have_stable_names_and_a_second_bake_replaces_them(tmp_path, small):
    """``<prefix>_<channel>.png`` without the scale in the name: baking again with other
    values overwrites the same files (no accumulation); the scales are in the JSON."""
    import json

    files = lut.write_previews(tmp_path / "luts", small)
    names = [f.name for f in files]
    assert names == [f"luts_{c}.png" for c in (*lut.M_CHANNELS, "N_R", "N_TT", "N_TRT")] + [
        "luts_previews.json"]
    meta = json.loads((tmp_path / "luts_previews.json").read_text())
    assert meta["M_R"]["file"] == "luts_M_R.png" and meta["M_R"]["scale"] > 0
    other = dict(small)
    other["N_R"] = small["N_R"] * 3.0
    again = lut.write_previews(tmp_path / "luts", other)
    assert [f.name for f in again] == names
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(names)  # nothing added
    meta2 = json.loads((tmp_path / "luts_previews.json").read_text())
    assert meta2["N_R"]["scale"] == pytest.approx(meta["N_R"]["scale"] / 3.0, rel=1e-5)


def test_load_corrupt_zip_is_a_format_error(tmp_path, small):
    """A truncated or damaged npz (the zip reader's BadZipFile, not a ValueError) is still a
    LutFormatError naming the file."""
    good = lut.save_luts(tmp_path / "good.npz", small).read_bytes()
    cut = tmp_path / "cut.npz"
    cut.write_bytes(good[: len(good) // 2])
    damaged = tmp_path / "damaged.npz"
    damaged.write_bytes(good[:200] + bytes(64) + good[264:])
    for p in (cut, damaged):
        with pytest.raises(LutFormatError, match="not a readable .npz") as ei:
            lut.load_luts(p)
        assert str(p) in str(ei.value)


def test_new_bakes_default_to_phi_but_an_unmarked_file_is_cos_phi(tmp_path, small):
    """``vocabulary.DEFAULT_N_AXIS`` ("phi") is the default of every new bake; a file without
    the ``n_axis`` key (written by v0.1) is a cos φ file: the format's contract, unchanged."""
    from marschner_wgpu import vocabulary

    a = lut.bake_numpy(MarschnerParams(sigma_a=0.3), 16, 16)
    assert str(a["n_axis"]) == vocabulary.DEFAULT_N_AXIS == "phi" and "phi" in a
    assert "phi" in lut.bake_n_numpy(MarschnerParams(sigma_a=0.3), 16)
    v01 = {k: v for k, v in small.items() if k != "n_axis"}  # cos φ centres, no key
    back = lut.load_luts(lut.save_luts(tmp_path / "v01.npz", v01))
    assert "n_axis" not in back and lut.lut_n_axis(back) == "cos_phi" == lut.N_AXIS_UNMARKED


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"m_size": 8}, "m_size = 8 is invalid"), ({"n_size": np.int64(4096)}, "n_size"),
    ({"supersample": 9}, "supersample = 9 is invalid"), ({"supersample": 2.0}, "supersample"),
    ({"n_axis": "theta"}, "n_axis = 'theta' is invalid"), ({"n_axis": None}, "n_axis"),
])
def test_bad_bake_arguments_are_argument_errors(kwargs, match):
    from marschner_wgpu.errors import ArgumentError

    with pytest.raises(ArgumentError, match=match):
        lut.bake_numpy(MarschnerParams(), **{"m_size": 16, "n_size": 16, **kwargs})
    with pytest.raises(ArgumentError, match="params must be a MarschnerParams"):
        lut.bake_numpy({"eta": 1.55}, 16, 16)


def test_load_a_npy_file_is_a_format_error(tmp_path):
    p = tmp_path / "one.npz"
    with open(p, "wb") as fh:
        np.save(fh, np.zeros(3, np.float32))
    with pytest.raises(LutFormatError, match="a single .npy array"):
        lut.load_luts(p)


# --- every malformed file is a LutFormatError naming the file and the problem ---------------


def _write_malformed(tmp_path, small, case):
    """Write the malformed LUT file ``case`` into tmp_path; return its path."""
    import io
    import pickle

    p = tmp_path / f"{case}.npz"
    good = io.BytesIO()
    np.savez_compressed(good, **small)
    good = good.getvalue()
    a = dict(small)
    if case == "empty":
        p.write_bytes(b"")
    elif case == "random_bytes":
        p.write_bytes(np.random.default_rng(7).integers(0, 256, 4096, dtype=np.uint8)
                      .tobytes())
    elif case == "not_a_zip":
        p.write_text("sin_theta_i,sin_theta_r\n0.1,0.2\n")
    elif case == "truncated_zip":
        p.write_bytes(good[: len(good) // 3])
    elif case == "zip_without_npy":
        import zipfile

        with zipfile.ZipFile(p, "w") as z:
            z.writestr("readme.txt", "no arrays here")
    elif case == "pickle_file":  # a pickle, which np.load would run with allow_pickle=True
        p.write_bytes(pickle.dumps({"M": [1, 2, 3]}))
    elif case == "pickled_object_array":
        a["params_json"] = np.array([{"eta": 1.55}], dtype=object)
        np.savez(p, **a)
    elif case == "npy_pickled_object":
        with open(p, "wb") as fh:
            np.save(fh, np.array([object()], dtype=object), allow_pickle=True)
    elif case == "wrong_shape":
        a["N_TT"] = a["N_TT"][:, :5]
        np.savez(p, **a)
    elif case == "wrong_ndim":
        a["sin_theta_i"] = a["sin_theta_i"][None, :]
        np.savez(p, **a)
    elif case == "wrong_dtype":
        with np.errstate(under="ignore"):  # tiny texels flush to 0
            a["M"] = a["M"].astype(np.float16)
        np.savez(p, **a)
    elif case == "int_texels":
        a["N_R"] = np.zeros(a["N_R"].shape, np.int32)
        np.savez(p, **a)
    elif case == "missing_key":
        a.pop("cos_theta_d")
        np.savez(p, **a)
    elif case == "params_json_not_text":
        a["params_json"] = np.array(3.5)
        np.savez(p, **a)
    elif case == "format_version_text":
        a["format_version"] = np.array("1")
        np.savez(p, **a)
    elif case == "folder":
        p.mkdir()
    else:  # pragma: no cover
        raise AssertionError(case)
    return p


MALFORMED = {
    "empty": "empty file",
    "random_bytes": "not a readable .npz",
    "not_a_zip": "not a readable .npz",
    "truncated_zip": "not a readable .npz",
    "zip_without_npy": "missing key",
    "pickle_file": "not a readable .npz",
    "pickled_object_array": "params_json holds pickled Python objects",
    "npy_pickled_object": "not a readable .npz",
    "wrong_shape": "N_TT has shape (24, 5, 3)",
    "wrong_ndim": "sin_theta_i has shape (1, 32)",
    "wrong_dtype": "M has dtype float16, expected float32",
    "int_texels": "N_R has dtype int32, expected float32",
    "missing_key": "missing key 'cos_theta_d'",
    "params_json_not_text": "params_json",
    "format_version_text": "unknown format_version",
    "folder": "a folder, expected an .npz file",
}


@pytest.mark.parametrize("case", list(MALFORMED))
def test_every_malformed_file_is_a_lut_format_error(tmp_path, small, case):
    """One message per file: it names the file and what is wrong, and none of NumPy's own
    advice leaks through (``allow_pickle=True`` would run code from the file)."""
    p = _write_malformed(tmp_path, small, case)
    with pytest.raises(LutFormatError) as ei:
        lut.load_luts(p)
    msg = str(ei.value)
    assert msg.startswith(f"{p}: "), msg
    assert MALFORMED[case] in msg, msg
    assert "allow_pickle" not in msg, msg
    assert "\n" not in msg, msg
