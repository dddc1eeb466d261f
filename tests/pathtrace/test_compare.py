"""``pathtrace.compare`` and ``marschner-wgpu compare`` (no Mitsuba needed)."""

from __future__ import annotations

import builtins
import json

import numpy as np
import pytest
from support.expect import require_module

from marschner_wgpu.errors import MarschnerError
from marschner_wgpu.pathtrace import compare
from marschner_wgpu.testing import load_png, save_png

BG = np.array([0.05, 0.05, 0.06])


def _hdr(value, alpha=None, shape=(16, 16)):
    """A background image with a 4×8 block of ``value`` (optionally a coverage alpha)."""
    img = np.zeros((*shape, 4), dtype=np.float32)
    img[..., :3] = BG
    img[..., 3] = 1.0
    if alpha is None:
        img[4:8, 2:10, :3] = value
    else:
        img[4:8, 2:10, :3] = np.asarray(value) * alpha + (1 - alpha) * BG
        img[..., 3] = 0.0
        img[4:8, 2:10, 3] = alpha
    return img


def test_means_ratios_and_chromaticity(tmp_path):
    a, b = tmp_path / "a.npy", tmp_path / "b.npy"
    np.save(a, _hdr([0.4, 0.2, 0.1]))
    np.save(b, _hdr([0.2, 0.1, 0.1]))
    c = compare.compare_renders(a, b, diff=tmp_path / "d.png")
    assert c.pixels == 32 and c.total_pixels == 256
    np.testing.assert_allclose(c.mean_a, [0.4, 0.2, 0.1], rtol=1e-6)
    np.testing.assert_allclose(c.ratio, [2.0, 2.0, 1.0], rtol=1e-6)
    np.testing.assert_allclose(c.chroma_a, [2.0, 0.5], rtol=1e-6)
    np.testing.assert_allclose(c.chroma_b, [2.0, 1.0], rtol=1e-6)
    assert 0 < c.flip_mean < c.flip_hair
    assert load_png(tmp_path / "d.png").shape == (16, 16 * 3 + 4, 3)
    assert "A/B" in c.table() and "FLIP" in c.table()


def test_coverage_alpha_is_averaged_per_covered_area():
    """A sub-pixel fibre of radiance 0.3 covering 10 % of its pixels counts as 0.3."""
    ref = compare.load_render(_hdr([0.3, 0.3, 0.3], alpha=0.1))
    assert ref.alpha is not None
    ours = compare.load_render(_hdr([0.6, 0.6, 0.6]))
    assert ours.alpha is None  # alpha 1 everywhere: no coverage
    c = compare.compare_renders(ours, ref)
    np.testing.assert_allclose(c.mean_b, [0.3] * 3, rtol=1e-5)
    np.testing.assert_allclose(c.ratio, [2.0] * 3, rtol=1e-5)
    assert c.per_coverage == (False, True)
    plain = compare.compare_renders(ours, ref, coverage=False)
    np.testing.assert_allclose(plain.mean_b, 0.1 * 0.3 + 0.9 * BG, rtol=1e-5)


def test_png_is_decoded_and_its_hair_found(tmp_path):
    from marschner_wgpu.model.strand_image import srgb_encode

    hdr = _hdr([0.4, 0.2, 0.1])
    save_png(tmp_path / "a.png", srgb_encode(hdr[..., :3]))
    loaded = compare.load_render(tmp_path / "a.png")
    assert loaded.kind == "png" and compare.hair_mask(loaded).sum() == 32
    c = compare.compare_renders(tmp_path / "a.png", hdr)
    np.testing.assert_allclose(c.ratio, [1, 1, 1], rtol=0.02)  # 8-bit quantisation


def test_mask_from_and_size_mismatch():
    a, b = _hdr([0.4] * 3), _hdr([0.4] * 3)
    b[0, 0, :3] = 1.0
    assert compare.compare_renders(a, b, mask_from="B").pixels == 33
    assert compare.compare_renders(a, b, mask_from="union").pixels == 33
    assert compare.compare_renders(a, b, mask_from="both").pixels == 32
    with pytest.raises(ValueError, match="mask_from"):
        compare.compare_renders(a, b, mask_from="C")
    with pytest.raises(ValueError, match="differ in size"):
        compare.compare_renders(a, _hdr([0.4] * 3, shape=(8, 8)))


def test_exr_without_openexr_is_one_clear_refusal(tmp_path, monkeypatch):
    real_import = builtins.__import__

    def no_openexr(name, *args, **kw):
        if name == "OpenEXR":
            raise ImportError("no OpenEXR")
        return real_import(name, *args, **kw)

    monkeypatch.setattr(builtins, "__import__", no_openexr)
    (tmp_path / "x.exr").write_bytes(b"\x76\x2f\x31\x01")
    with pytest.raises(MarschnerError, match="pip install openexr"):
        compare.load_render(tmp_path / "x.exr")


def test_unknown_inputs_are_refused(tmp_path):
    with pytest.raises(ValueError, match="no such file"):
        compare.load_render(tmp_path / "nope.npy")
    (tmp_path / "x.tif").write_bytes(b"x")
    with pytest.raises(ValueError, match=".png, .npy or .exr"):
        compare.load_render(tmp_path / "x.tif")
    np.save(tmp_path / "bad.npy", np.zeros((4, 4, 2)))
    with pytest.raises(ValueError, match="shape"):
        compare.load_render(tmp_path / "bad.npy")


def test_compare_command_prints_the_table_and_writes_the_diff(tmp_path, cli_main, capsys):
    np.save(tmp_path / "a.npy", _hdr([0.4, 0.2, 0.1]))
    np.save(tmp_path / "b.npy", _hdr([0.2, 0.1, 0.1]))
    diff = tmp_path / "diff.png"
    assert cli_main(["compare", str(tmp_path / "a.npy"), str(tmp_path / "b.npy"),
                     "--diff", str(diff)]) == 0
    out = capsys.readouterr().out
    assert "hair pixels: 32 of 256" in out and "luminance A/B" in out and diff.is_file()
    assert cli_main(["compare", str(tmp_path / "a.npy"), str(tmp_path / "b.npy"),
                     "--json", "--mask-from", "B"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["ratio"] == pytest.approx([2.0, 2.0, 1.0], rel=1e-6)


def test_compare_command_errors_are_one_line(tmp_path, cli_main, capsys):
    assert cli_main(["compare", str(tmp_path / "a.npy"), str(tmp_path / "b.npy")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no such file" in err[0]


def test_exr_is_read_when_openexr_is_installed(tmp_path):
    require_module("OpenEXR", "pip install 'marschner-wgpu[exr]'")
    import OpenEXR as openexr
    img = _hdr([0.3, 0.3, 0.3], alpha=0.5)
    with openexr.File({"type": openexr.scanlineimage}, {"RGBA": img}) as f:
        f.write(str(tmp_path / "a.exr"))
    loaded = compare.load_render(tmp_path / "a.exr")
    assert loaded.kind == "exr" and loaded.alpha is not None
    np.testing.assert_allclose(loaded.linear, img[..., :3], rtol=1e-6)
