"""Format 3: the optional dual-scattering table (``dual``, ``dual_theta``) in the LUT file;
version-2 files (no table) still load, version 1 stays refused."""

from __future__ import annotations

import numpy as np
import pytest

from marschner_wgpu import LutFormatError, MarschnerParams, lut
from marschner_wgpu.model import dual


@pytest.fixture(scope="module")
def with_dual():
    return lut.bake_numpy(MarschnerParams(), 16, 16, n_axis="cos_phi", dual=True)


@pytest.fixture(scope="module")
def without_dual():
    return lut.bake_numpy(MarschnerParams(), 16, 16, n_axis="cos_phi")


def test_numpy_dual_table_is_the_float64_reference_rows(with_dual):
    """Row r of ``dual`` is ``dual.dual_table``'s DUAL_ROWS[r] in r, g, b (rounded to f32),
    alpha 0; ``dual_theta`` the θ centres, end points included."""
    t = dual.dual_table(MarschnerParams())
    table = with_dual["dual"]
    assert table.shape == (9, dual.DUAL_SIZE, 4) and table.dtype == np.float32
    for r, name in enumerate(dual.DUAL_ROWS):
        np.testing.assert_allclose(table[r, :, :3], t[name], rtol=1e-6, atol=1e-30,
                                   err_msg=name)
    assert not table[..., 3].any()
    theta = with_dual["dual_theta"]
    assert theta[0] == np.float32(-np.pi / 2) and theta[-1] == np.float32(np.pi / 2)
    np.testing.assert_allclose(theta, -np.pi / 2 + np.pi * np.arange(64) / 63, atol=1e-7)


@pytest.mark.parametrize("which", ["with_dual", "without_dual"])
def test_version_3_round_trip(tmp_path, which, request):
    arrays = request.getfixturevalue(which)
    path = lut.save_luts(tmp_path / "l.npz", arrays)
    back = lut.load_luts(path)
    assert int(back["format_version"]) == 3
    assert ("dual" in back) == (which == "with_dual")
    for k, v in arrays.items():
        np.testing.assert_array_equal(back[k], v, err_msg=k)


def test_a_version_2_file_loads_without_a_dual_table(tmp_path, without_dual):
    """A file as version 2 wrote it (same keys, format_version 2) is read as it is."""
    a = dict(without_dual, format_version=np.array(2, np.int32))
    p = tmp_path / "v2.npz"
    np.savez(p, **a)
    back = lut.load_luts(p)
    assert int(back["format_version"]) == 2 and "dual" not in back
    np.testing.assert_array_equal(back["M"], without_dual["M"])


def _saved(tmp_path, arrays, **changes):
    a = dict(arrays)
    for k, v in changes.items():
        if v is None:
            a.pop(k)
        else:
            a[k] = v
    p = tmp_path / "bad.npz"
    np.savez(p, **a)
    return p


def _bad_dual(change):
    def make(table):
        t = table.copy()
        change(t)
        return t
    return make


def _nan_in_sigma(t):
    t[4, 7, 1] = np.nan


def _inf_in_ng_trt(t):
    t[8, 0, 2] = np.inf


@pytest.mark.parametrize(("change", "message"), [
    (dict(dual_theta=None), "holds 'dual' but not 'dual_theta'"),
    (dict(dual=None), "holds 'dual_theta' but not 'dual'"),
    (dict(format_version=np.array(2, np.int32)), "holds 'dual' but format_version is 2"),
    (dict(dual=lambda t: t[:8]), "dual has shape (8, 64, 4), expected (9, W, 4)"),
    (dict(dual=lambda t: t[..., :3]), "dual has shape (9, 64, 3), expected (9, W, 4)"),
    (dict(dual=lambda t: t[:, :8]), "dual has shape (9, 8, 4)"),
    (dict(dual=lambda t: t.astype(np.float64)), "dual has dtype float64, expected float32"),
    (dict(dual_theta=lambda t: t[:32]), "dual_theta has shape (32,), expected (64,)"),
    (dict(dual_theta=lambda t: (t * 0.5).astype(np.float32)),
     "dual_theta does not hold the texel centres"),
    (dict(dual=_bad_dual(_nan_in_sigma)),
     "dual has a non-finite texel nan at index (4, 7, 1) (row sigma_b)"),
    (dict(dual=_bad_dual(_inf_in_ng_trt)),
     "dual has a non-finite texel inf at index (8, 0, 2) (row NG_TRT)"),
])
def test_corrupt_dual_arrays_are_named(tmp_path, with_dual, change, message):
    changes = {k: (v(with_dual[k]) if callable(v) else v) for k, v in change.items()}
    p = _saved(tmp_path, with_dual, **changes)
    with pytest.raises(LutFormatError) as ei:
        lut.load_luts(p)
    assert message in str(ei.value) and str(p) in str(ei.value), str(ei.value)
    with pytest.raises(LutFormatError, match="dual"):
        lut.save_luts(tmp_path / "never.npz", {**with_dual, **changes})
    assert not (tmp_path / "never.npz").exists()


def test_version_1_still_refused_with_the_rebake_command(tmp_path, without_dual):
    a = dict(without_dual, format_version=np.array(1, np.int32))
    p = tmp_path / "v1.npz"
    np.savez(p, **a)
    with pytest.raises(LutFormatError) as ei:
        lut.load_luts(p)
    msg = str(ei.value)
    assert "format_version 1 is an older LUT layout" in msg
    assert f"marschner-wgpu bake -o {p}" in msg and "versions 2 or 3" in msg


def test_dual_preview_has_one_band_per_row(tmp_path, with_dual):
    """``<prefix>_dual.png``: 9 bands of DUAL_PREVIEW_BAND pixels, each row at its own scale
    1/max |value|; the JSON gives each row's file, scale and band."""
    import json

    import imageio.v3 as iio

    files = lut.write_previews(tmp_path / "luts", with_dual)
    assert [f.name for f in files][-2:] == ["luts_dual.png", "luts_previews.json"]
    img = iio.imread(tmp_path / "luts_dual.png")
    band = lut.DUAL_PREVIEW_BAND
    assert img.shape == (9 * band, dual.DUAL_SIZE, 3)
    meta = json.loads((tmp_path / "luts_previews.json").read_text())
    for r, name in enumerate(dual.DUAL_ROWS):
        m = meta[f"dual_{name}"]
        assert m["file"] == "luts_dual.png" and m["band"] == [r * band, band]
        a = np.abs(with_dual["dual"][r, :, :3].astype(np.float64))
        assert m["scale"] == pytest.approx(1.0 / a.max(), rel=1e-5), name
        # the band's brightest value is 255 and every pixel row of the band is the same
        rows = img[r * band:(r + 1) * band].astype(int)
        assert rows.max() == 255 and (rows == rows[0]).all(), name
        np.testing.assert_allclose(rows[0] / 255.0, a * m["scale"], atol=0.5 / 255 + 1e-6)
