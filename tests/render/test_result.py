"""``RenderResult``: a short repr, outputs checked before encoding, HDR as .npy or OpenEXR.

No GPU: the results are built by hand."""

from __future__ import annotations

import sys
import types

import numpy as np
import pytest
from support.expect import require_module

from marschner_wgpu.errors import ArgumentError, RenderError
from marschner_wgpu.extras import MissingDependencyError
from marschner_wgpu.render import RenderResult


def _result(h=6, w=5, hdr=True) -> RenderResult:
    rng = np.random.default_rng(3)
    image = rng.integers(0, 256, (h, w, 4), dtype=np.uint8)
    image[..., 3] = 255
    radiance = None
    if hdr:  # values the rgba16float target can hold: exact in half floats
        with np.errstate(under="ignore"):
            radiance = (rng.random((h, w, 4)) * 40.0).astype(np.float16).astype(np.float32)
            radiance[..., 3] = rng.random((h, w)).astype(np.float16)
    plan = types.SimpleNamespace(shading="lut", lobes=("R", "TT", "TRT"),
                                 passes=("bake_m", "bake_n", "hair", "tonemap"))
    return RenderResult(image=image, hdr=radiance, plan=plan, scene=None,
                        timings={"load": 1.2, "bake": 0.0, "encode": 2.4, "gpu": 30.6,
                                 "total": 34.9},
                        stats={"chunks": 1, "strands": 20})


def test_repr_is_short_and_holds_no_arrays():
    r = repr(_result(h=512, w=256))
    assert r == ("RenderResult(256×512, 35 ms [load 1, bake 0, encode 2, gpu 31], shading lut, "
                 "lobes R+TT+TRT, passes bake_m+bake_n+hair+tonemap, 20 strands, hdr)")
    assert "array" not in r and len(r) < 200
    assert repr(_result(hdr=False)).endswith("20 strands, no hdr)")
    assert _result()._repr_png_().startswith(b"\x89PNG")  # notebooks still show the image


def test_save_checks_the_path_first(tmp_path):
    res = _result()
    (tmp_path / "file.txt").write_text("x")
    with pytest.raises(NotADirectoryError, match="is a file, not a folder") as ei:
        res.save(tmp_path / "file.txt" / "out.png")
    assert str(tmp_path / "file.txt" / "out.png") in str(ei.value)
    with pytest.raises(FileNotFoundError, match="does not exist"):
        res.save(tmp_path / "missing" / "out.png")
    with pytest.raises(ArgumentError, match="must name a .png"):
        res.save(tmp_path / "out.xyz")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.txt"]


def test_save_jpeg_drops_alpha(tmp_path):
    import imageio.v3 as iio

    res = _result()
    assert iio.imread(res.save(tmp_path / "a.png")).shape == (6, 5, 4)
    assert iio.imread(res.save(tmp_path / "a.jpg")).shape == (6, 5, 3)


def test_save_hdr_npy_and_refusals(tmp_path, monkeypatch):
    res = _result()
    np.testing.assert_array_equal(np.load(res.save_hdr(tmp_path / "h.npy")), res.hdr)
    with pytest.raises(ArgumentError, match=r"must name a .npy / .exr file.*'\.hdr'"):
        res.save_hdr(tmp_path / "h.hdr")
    with pytest.raises(RenderError, match="no HDR image"):
        _result(hdr=False).save_hdr(tmp_path / "n.npy")
    monkeypatch.setitem(sys.modules, "OpenEXR", None)  # not installed
    with pytest.raises(MissingDependencyError, match=r"marschner-wgpu\[exr\]"):
        res.save_hdr(tmp_path / "h.exr")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["h.npy"]


def test_save_hdr_exr_round_trip(tmp_path):
    """Written as a real OpenEXR file (linear RGBA, half floats), read back by the same
    library: equal within float16 rounding (exact here: the values are f16 already). The
    [test] extra installs OpenEXR, so CI runs this (and fails without it)."""
    require_module("OpenEXR", "pip install 'marschner-wgpu[exr]'")
    import OpenEXR

    res = _result()
    path = res.save_hdr(tmp_path / "h.exr")
    assert path.read_bytes()[:4] == b"\x76\x2f\x31\x01"  # the OpenEXR magic number
    with OpenEXR.File(str(path)) as f:
        channel = f.channels()["RGBA"]
        back = np.asarray(channel.pixels)
        assert channel.type() == OpenEXR.HALF
    assert back.shape == res.hdr.shape
    np.testing.assert_allclose(back.astype(np.float32), res.hdr, rtol=2.0**-11, atol=0)
    # values beyond half's range are kept in 32-bit floats, not turned into inf
    bright = _result()
    bright.hdr[0, 0, 0] = 1e6
    with OpenEXR.File(str(bright.save_hdr(tmp_path / "b.exr"))) as f:
        channel = f.channels()["RGBA"]
        assert channel.type() == OpenEXR.FLOAT and channel.pixels[0, 0, 0] == 1e6
