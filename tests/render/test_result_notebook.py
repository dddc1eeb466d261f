"""``RenderResult`` in a notebook: ``_repr_png_`` and ``_repr_html_`` carry the image itself
(the bytes decode to the same pixels), so a result on its own in a cell shows the picture.

No GPU: the result is built by hand."""

from __future__ import annotations

import base64
import re
import types

import imageio.v3 as iio
import numpy as np

from marschner_wgpu.render import RenderResult


def _result(h=7, w=5) -> RenderResult:
    rng = np.random.default_rng(11)
    image = rng.integers(0, 256, (h, w, 4), dtype=np.uint8)
    image[..., 3] = 255
    plan = types.SimpleNamespace(shading="lut", lobes=("R",), passes=("hair", "tonemap"))
    return RenderResult(image=image, hdr=None, plan=plan, scene=None,
                        timings={"total": 3.0}, stats={"strands": 2})


def test_repr_png_decodes_to_the_image():
    res = _result()
    decoded = iio.imread(res._repr_png_(), extension=".png")
    np.testing.assert_array_equal(decoded, res.image)


def test_repr_html_embeds_the_image_and_the_repr_line():
    res = _result()
    page = res._repr_html_()
    m = re.search(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', page)
    assert m is not None, page[:200]
    decoded = iio.imread(base64.b64decode(m.group(1)), extension=".png")
    np.testing.assert_array_equal(decoded, res.image)
    assert 'width="5" height="7"' in page
    assert "RenderResult(5×7, 3 ms, shading lut" in page  # the caption, HTML-escaped
