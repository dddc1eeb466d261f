"""Image-regression helpers for your own CI (lavapipe), also used by this package's tests.

Golden images are small lossless PNGs. A missing golden fails (it is never written silently);
goldens are refreshed only on request (``pytest --regenerate-goldens`` with the plugin in
:mod:`marschner_wgpu.testing.plugin`, which pytest loads automatically once the package is
installed). On a mismatch the expected, actual and diff images are written to a failure folder
and named in the assertion message.

Two measures are used together, because each misses what the other sees:

- ``max_abs``: the largest absolute difference of any channel, in [0, 1] units (a uint8 step
  is 1/255). It catches a single wrong pixel.
- ``max_flip``: the mean FLIP error [FLIP] of the RGB channels (LDR). It catches a broad
  perceptual shift (colour, exposure) that small per-pixel differences spread over the image.

Comparisons are meaningful on one rasteriser only. :func:`expect_lavapipe` tells a test
whether it runs on Mesa lavapipe and fails it when lavapipe was expected (``CI=true`` or
``MARSCHNER_EXPECT_LAVAPIPE=1``) but another adapter, or none, was found.

References
----------
[FLIP] Andersson, Nilsson, Akenine-Möller, Oskarsson, Åström, Fairchild, "FLIP: A Difference
       Evaluator for Alternating Images", HPG 2020. PyPI ``flip-evaluator``.
"""

from marschner_wgpu.testing.images import (
    DEFAULT_MAX_ABS,
    DEFAULT_MAX_FLIP,
    ImageComparison,
    assert_image_matches_golden,
    compare_images,
    expect_lavapipe,
    lavapipe_expected,
    load_png,
    save_png,
    to_float,
    to_uint8,
)

__all__ = [
    "DEFAULT_MAX_ABS",
    "DEFAULT_MAX_FLIP",
    "ImageComparison",
    "assert_image_matches_golden",
    "compare_images",
    "expect_lavapipe",
    "lavapipe_expected",
    "load_png",
    "save_png",
    "to_float",
    "to_uint8",
]
