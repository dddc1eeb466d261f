"""PNG output is written by Pillow directly, byte for byte what imageio's pillow plugin wrote."""

from __future__ import annotations

import imageio.v3 as iio
import numpy as np
import pytest

from marschner_wgpu.files import check_output


@pytest.mark.parametrize("shape, dtype", [((16, 20, 3), np.uint8), ((16, 20, 4), np.uint8),
                                          ((16, 20), np.uint8), ((16, 20), np.uint16)])
def test_png_bytes_match_imageio(tmp_path, shape, dtype):
    data = np.random.default_rng(3).integers(0, np.iinfo(dtype).max, shape, dtype=dtype)
    written = check_output(tmp_path / "x.png", "image").write(data)
    expected = bytes(iio.imwrite("<bytes>", data, plugin="pillow", extension=".png"))
    assert written.read_bytes() == expected
    np.testing.assert_array_equal(iio.imread(written), data)
