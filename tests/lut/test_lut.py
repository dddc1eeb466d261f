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
def test_texel_centres_include_the_end_points(n):
    """Format 2: n centres at the fractions i/(n − 1) of each range, both end points
    included; value → u lands exactly on the texel centre (i + ½)/n, and back."""
    i = np.arange(n)
    t = lut.texel_centers_fraction(n)
    np.testing.assert_allclose(t, i / (n - 1), rtol=0, atol=1e-15)
    th = lut.texel_centers_theta(n)
    s = lut.texel_centers_signed(n)
    c = lut.texel_centers_unsigned(n)
    phi = lut.texel_centers_phi(n)
    np.testing.assert_allclose(th, -np.pi / 2 + np.pi * i / (n - 1), atol=1e-15)
    np.testing.assert_allclose(s, -1 + 2 * i / (n - 1), atol=1e-15)
    np.testing.assert_allclose(c, i / (n - 1), atol=1e-15)
    np.testing.assert_allclose(phi, np.pi * i / (n - 1), atol=1e-15)
    assert (th[0], th[-1]) == (-np.pi / 2, np.pi / 2) and (s[0], s[-1]) == (-1.0, 1.0)
    assert (c[0], c[-1]) == (0.0, 1.0) and (phi[0], phi[-1]) == (0.0, np.pi)
    assert lut.texel_step(n) == pytest.approx(t[1] - t[0], rel=1e-12)
    u = (i + 0.5) / n
    for name, centres in (("fraction", t), ("theta", th), ("signed", s), ("unsigned", c),
                          ("phi", phi)):
        to_u = getattr(lut, f"{name}_to_u")
        from_u = getattr(lut, f"u_to_{name}")
        np.testing.assert_allclose(to_u(centres, n), u, rtol=0, atol=1e-15, err_msg=name)
        np.testing.assert_allclose(from_u(to_u(centres, n), n), centres, rtol=0, atol=1e-14,
                                   err_msg=name)
        # between the centres too, and the range maps into [½/n, 1 − ½/n]: never clamped
        x = np.linspace(centres[0], centres[-1], 1001)
        np.testing.assert_allclose(from_u(to_u(x, n), n), x, rtol=0, atol=1e-14, err_msg=name)
        uu = to_u(x, n)
        assert uu.min() >= 0.5 / n - 1e-15 and uu.max() <= 1 - 0.5 / n + 1e-15, name


def test_an_axis_needs_two_texels():
    with pytest.raises(ValueError, match="at least 2 texels"):
        lut.texel_centers_theta(1)


def test_bake_numpy_layout_and_values(small):
    p = MarschnerParams()
    a = small
    assert a["M"].shape == (32, 32, 4) and a["N_R"].shape == (24, 24)
    assert a["N_TT"].shape == (24, 24, 3) and a["N_TRT"].shape == (24, 24, 3)
    for k in ("M", "N_R", "N_TT", "N_TRT", "theta_i", "theta_r", "cos_phi"):
        assert a[k].dtype == np.float32
    assert int(a["format_version"]) == lut.FORMAT_VERSION == 3
    # rows index θ_r, columns θ_i; the corner texels sit on θ = ±90° (grazing)
    for i, j in ((5, 20), (0, 31), (31, 0), (31, 31)):
        # the float64 centres (the stored axes are their float32 roundings)
        ti, tr = lut.texel_centers_theta(32)[i], lut.texel_centers_theta(32)[j]
        m = ref.longitudinal(ti, tr, p)
        np.testing.assert_allclose(a["M"][j, i, :3], m, rtol=1e-6, atol=1e-30)
        assert a["M"][j, i, 3] == pytest.approx(abs(np.cos(0.5 * (tr - ti))), rel=1e-6,
                                                abs=1e-7)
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
        (dict(format_version=np.array(4, np.int32)), "unknown format_version 4 (expected 2 or 3)"),
        (dict(format_version=np.array(0, np.int32)), "unknown format_version 0"),
        (dict(theta_i=None), "missing key 'theta_i'"),
        (dict(n_axis=None), "missing key 'n_axis'"),
        (dict(M=np.zeros((32, 32, 3), np.float32)), "M has shape (32, 32, 3), expected "
                                                     "(32, 32, 4)"),
        (dict(N_R=np.zeros((24, 24), np.float64)), "N_R has dtype float64, expected float32"),
        (dict(params_json=np.array('{"eta": 0.5}')), "params_json is not valid"),
        # the format-1 centres −1 + (2i + 1)/n, and θ centres that miss the end points
        (dict(cos_phi=(-1 + (2 * np.arange(24) + 1) / 24).astype(np.float32)), "texel centres"),
        (dict(theta_i=np.arcsin(-1 + (2 * np.arange(32) + 1) / 32).astype(np.float32)),
         "theta_i does not hold the texel centres"),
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


def test_new_bakes_default_to_phi_and_mark_their_axis(tmp_path, small):
    """``vocabulary.DEFAULT_N_AXIS`` ("phi") is the default of every new bake, and a
    version-2 file always says its N axis: a file without ``n_axis`` is refused (version 1's
    unmarked cos φ files are refused with their version anyway)."""
    from marschner_wgpu import vocabulary

    a = lut.bake_numpy(MarschnerParams(sigma_a=0.3), 16, 16)
    assert str(a["n_axis"]) == vocabulary.DEFAULT_N_AXIS == "phi" and "phi" in a
    assert "phi" in lut.bake_n_numpy(MarschnerParams(sigma_a=0.3), 16)
    back = lut.load_luts(lut.save_luts(tmp_path / "cos.npz", small))
    assert lut.lut_n_axis(back) == "cos_phi"
    unmarked = {k: v for k, v in small.items() if k != "n_axis"}
    with pytest.raises(LutFormatError, match="missing key 'n_axis'"):
        lut.save_luts(tmp_path / "unmarked.npz", unmarked)
    # arrays that are not a file (built by hand) keep the v0.1 reading of an absent key
    assert lut.lut_n_axis(unmarked) == "cos_phi" == lut.N_AXIS_UNMARKED


def _version_1_file(tmp_path, name="old.npz"):
    """A LUT file as format version 1 wrote it: sin θ M axes and (i + ½)/n centres."""
    a = dict(lut.bake_numpy(MarschnerParams(), 16, 16, n_axis="cos_phi"))
    s = (-1 + (2 * np.arange(16) + 1) / 16).astype(np.float32)
    del a["theta_i"], a["theta_r"], a["n_axis"]
    a.update(sin_theta_i=s, sin_theta_r=s, cos_phi=s,
             cos_theta_d=((np.arange(16) + 0.5) / 16).astype(np.float32),
             format_version=np.array(1, np.int32))
    p = tmp_path / name
    np.savez(p, **a)
    return p


def test_a_version_1_file_is_refused_with_the_command_that_bakes_it_again(tmp_path):
    """Format 1 (centres (i + ½)/n, M by sin θ) is not read: the message names the file, the
    version, what changed and the bake command, on one line; never 'missing key theta_i'."""
    p = _version_1_file(tmp_path)
    with pytest.raises(LutFormatError) as ei:
        lut.load_luts(p)
    msg = str(ei.value)
    assert msg.startswith(f"{p}: format_version 1 is an older LUT layout"), msg
    assert f"marschner-wgpu bake -o {p}" in msg and "params_json" in msg, msg
    assert "docs/lut-format.md" in msg and "missing key" not in msg and "\n" not in msg
    with pytest.raises(LutFormatError, match="format_version 1 is an older"):
        lut.validate_luts(dict(np.load(p)))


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
        p.write_text("theta_i,theta_r\n0.1,0.2\n")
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
        a["theta_i"] = a["theta_i"][None, :]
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
    "wrong_ndim": "theta_i has shape (1, 32)",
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
