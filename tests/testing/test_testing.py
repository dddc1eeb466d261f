"""marschner_wgpu.testing: image comparison, golden files, and the pytest plugin."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from marschner_wgpu.testing import (
    assert_image_matches_golden,
    compare_images,
    load_png,
    save_png,
    to_uint8,
)

pytest_plugins = ["pytester"]


def _image(h: int = 32, w: int = 48) -> np.ndarray:
    """A deterministic smooth RGB test image, uint8."""
    y, x = np.mgrid[0:h, 0:w]
    img = np.stack([x / (w - 1), y / (h - 1), 0.5 + 0.25 * np.sin(x / 5.0)], axis=-1)
    return to_uint8(img)


def test_identical_images_pass():
    img = _image()
    r = compare_images(img, img.copy())
    assert r.passed and bool(r)
    assert r.max_abs_diff == 0.0 and r.mean_flip == 0.0 and r.pixels_over == 0


def test_one_changed_pixel_is_detected():
    ref = _image()
    test = ref.copy()
    test[10, 20, 1] = 255 - test[10, 20, 1]
    r = compare_images(ref, test)
    assert not r.passed
    assert r.pixels_over == 1
    assert r.max_abs_diff == pytest.approx(abs(255 - 2 * int(ref[10, 20, 1])) / 255)
    assert "1 pixel(s)" in r.describe()


def test_uint8_and_float_inputs_agree():
    ref = _image()
    test = ref.copy()
    test[5:9, 5:9] = 0
    a = compare_images(ref, test)
    b = compare_images(ref.astype(np.float32) / 255, test.astype(np.float64) / 255)
    assert a.max_abs_diff == pytest.approx(b.max_abs_diff)
    assert a.mean_flip == pytest.approx(b.mean_flip, rel=1e-5)


def test_flip_nonzero_for_different_images():
    ref = _image().astype(np.float32) / 255
    test = np.clip(ref * 0.8, 0, 1)  # a global exposure change
    r = compare_images(ref, test, max_abs=1.0)
    assert r.mean_flip > 0.01
    assert not r.passed  # FLIP alone fails it: max_abs was opened wide
    # The uint8 trap of flip_evaluator (returns 0 for uint8 input) is avoided:
    assert compare_images(to_uint8(ref), to_uint8(test), max_abs=1.0).mean_flip > 0.01


def test_shape_mismatch_and_nan_are_errors():
    with pytest.raises(ValueError, match="shapes differ"):
        compare_images(_image(32, 48), _image(32, 40))
    bad = _image().astype(np.float32) / 255
    bad[0, 0, 0] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        compare_images(_image(), bad)


def test_missing_golden_fails_with_regenerate_hint(tmp_path):
    golden = tmp_path / "goldens" / "hair.png"
    with pytest.raises(AssertionError, match=r"pytest --regenerate-goldens"):
        assert_image_matches_golden(_image(), golden, failure_dir=tmp_path / "fail")
    assert not golden.exists()  # never written silently
    assert (tmp_path / "fail" / "hair-actual.png").is_file()


def test_regenerate_then_match(tmp_path):
    golden = tmp_path / "goldens" / "hair.png"
    img = _image().astype(np.float64) / 255  # float input is quantised like the golden
    assert assert_image_matches_golden(img, golden, regenerate=True) is None
    np.testing.assert_array_equal(load_png(golden), _image())
    r = assert_image_matches_golden(img, golden, failure_dir=tmp_path / "fail")
    assert r is not None and r.passed and r.max_abs_diff == 0.0
    assert not (tmp_path / "fail").exists()


def test_failure_writes_named_diff_files(tmp_path):
    golden = save_png(tmp_path / "goldens" / "strands.png", _image())
    changed = _image()
    changed[0:4, 0:4] = (255, 0, 255)
    fail = tmp_path / "fail"
    with pytest.raises(AssertionError) as info:
        assert_image_matches_golden(changed, golden, failure_dir=fail)
    msg = str(info.value)
    for kind in ("expected", "actual", "diff"):
        path = fail / f"strands-{kind}.png"
        assert path.is_file()
        assert str(path) in msg
    np.testing.assert_array_equal(load_png(fail / "strands-actual.png"), changed)
    np.testing.assert_array_equal(load_png(fail / "strands-expected.png"), _image())
    diff = load_png(fail / "strands-diff.png")
    assert (diff[0:4, 0:4] == (255, 0, 0)).all()  # over tolerance: red
    assert (diff[10:, 10:] == 0).all()  # unchanged: black
    assert re.search(r"max abs diff [0-9.]+ .* mean FLIP", msg)


def test_shape_change_against_golden_fails(tmp_path):
    golden = save_png(tmp_path / "g.png", _image(32, 48))
    with pytest.raises(AssertionError, match="shape"):
        assert_image_matches_golden(_image(16, 48), golden, failure_dir=tmp_path / "f")


# --- the plugin, run in a child pytest ---------------------------------------------------------

PLUGIN_TEST = """
import numpy as np

def test_img(golden):
    y, x = np.mgrid[0:8, 0:8]
    img = np.stack([x / 7, y / 7, np.full((8, 8), {blue})], axis=-1)
    golden("plugin_case", img, require_lavapipe=False)
"""


def test_plugin_golden_fixture_and_regenerate_option(pytester):
    pytester.makepyfile(test_plugin_case=PLUGIN_TEST.format(blue=0.5))
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*--regenerate-goldens*"])
    golden = Path(pytester.path) / "goldens" / "plugin_case.png"  # next to the test file
    assert not golden.exists()

    result = pytester.runpytest_subprocess("-p", "no:cacheprovider", "--regenerate-goldens")
    result.assert_outcomes(passed=1)
    result.stdout.fnmatch_lines(["*1 golden image(s) regenerated*", f"*{golden}*"])
    assert golden.is_file()

    assert pytester.runpytest_subprocess("-p", "no:cacheprovider").ret == 0

    pytester.makepyfile(test_plugin_case=PLUGIN_TEST.format(blue=0.9))
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*plugin_case-diff.png*"])
    assert (Path(pytester.path) / "golden-failures" / "plugin_case-diff.png").is_file()


def _outside_env(**extra):
    import os

    env = {k: v for k, v in os.environ.items() if k not in ("CI", "MARSCHNER_EXPECT_LAVAPIPE")}
    env.update(extra)
    return env


def test_goldens_are_found_next_to_the_test_file_from_any_folder(pytester, monkeypatch):
    """An outside project run from its parent folder still finds its goldens."""
    sub = pytester.mkdir("project")
    (sub / "test_case.py").write_text(PLUGIN_TEST.format(blue=0.5))
    r = pytester.runpytest_subprocess("-p", "no:cacheprovider", "--regenerate-goldens",
                                      str(sub))
    r.assert_outcomes(passed=1)
    assert (sub / "goldens" / "plugin_case.png").is_file()
    monkeypatch.chdir(pytester.path.parent)  # run from further up: same goldens
    r = pytester.runpytest_subprocess("-p", "no:cacheprovider", str(sub / "test_case.py"))
    r.assert_outcomes(passed=1)


def test_goldens_folder_from_ini_option_and_command_line(pytester):
    pytester.makepyfile(test_plugin_case=PLUGIN_TEST.format(blue=0.5))
    pytester.makeini("[pytest]\nmarschner_goldens = shared/golden\n")
    r = pytester.runpytest_subprocess("-p", "no:cacheprovider", "--regenerate-goldens")
    r.assert_outcomes(passed=1)
    assert (Path(pytester.path) / "shared" / "golden" / "plugin_case.png").is_file()
    elsewhere = Path(pytester.path) / "cli-goldens"
    r = pytester.runpytest_subprocess("-p", "no:cacheprovider", "--goldens-dir", str(elsewhere))
    r.assert_outcomes(failed=1)  # the command line wins, and that folder is empty
    r.stdout.fnmatch_lines([f"*{elsewhere}*"])


RENDERER_TEST = """
import pytest

@pytest.fixture(scope="module")
def image(renderer):
    return renderer.render({"render": {"width": 16, "height": 16, "msaa": 1},
                            "hair": {"strands": 100}}).image

def test_uses_renderer(image):
    assert image.shape == (16, 16, 4)
"""


def test_renderer_fixture_skips_without_an_adapter(pytester, monkeypatch):
    pytester.makepyfile(test_r=RENDERER_TEST)
    for k, v in _outside_env(MARSCHNER_WGPU_NO_ADAPTER="1").items():
        monkeypatch.setenv(k, v)
    monkeypatch.delenv("CI", raising=False)
    monkeypatch.delenv("MARSCHNER_EXPECT_LAVAPIPE", raising=False)
    r = pytester.runpytest_subprocess("-p", "no:cacheprovider", "-rs")
    r.assert_outcomes(skipped=1)
    r.stdout.fnmatch_lines(["*no usable wgpu adapter*mesa-vulkan-drivers*"])


def test_renderer_fixture_fails_where_an_adapter_is_expected(pytester, monkeypatch):
    pytester.makepyfile(test_r=RENDERER_TEST)
    monkeypatch.setenv("MARSCHNER_WGPU_NO_ADAPTER", "1")
    monkeypatch.setenv("MARSCHNER_EXPECT_LAVAPIPE", "1")
    r = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    r.assert_outcomes(errors=1)
    r.stdout.fnmatch_lines(["*a wgpu adapter is expected*"])


@pytest.mark.gpu
def test_renderer_fixture_renders(pytester):
    pytester.makepyfile(test_r=RENDERER_TEST)
    r = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    r.assert_outcomes(passed=1)
