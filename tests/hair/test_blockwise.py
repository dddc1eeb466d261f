"""The blockwise geometry of large models (``hair.model.BLOCK_POINTS``) gives the same arrays as
one pass over the whole model: generator points, tangents, drawable strands, cross-section
axes and vertex data, bit for bit, for any block size."""

from __future__ import annotations

import numpy as np
import pytest

import marschner_wgpu.hair.generate as generate_module
import marschner_wgpu.hair.model as model_module
from marschner_wgpu.gpu.geometry import hair_vertex_data
from marschner_wgpu.hair import HairModel, generate_hair
from marschner_wgpu.hair.cross_section import vertex_axes

WHOLE = 1 << 40  # one block for every model here


def _awkward_model() -> HairModel:
    """Strands of 1 to 40 points with degenerate runs, a hairpin and a point strand."""
    rng = np.random.default_rng(7)
    counts = rng.integers(1, 41, 120)
    pts = np.cumsum(rng.normal(size=(int(counts.sum()), 3)), axis=0).astype(np.float32)
    pts[50:60] = pts[50]  # zero-length segments
    pts[200:203] = [[0, 0, 0], [1, 0, 0], [0, 0, 0]]  # a hairpin
    return HairModel(points=pts, counts=counts,
                     colors=rng.uniform(0, 1, (len(pts), 3)).astype(np.float32))


def _arrays(model: HairModel) -> dict[str, np.ndarray]:
    drawn, skipped = model.drawable()
    return {"tangents": model.tangents(), "drawn": drawn.points,
            "skipped": np.array(skipped), "axes": vertex_axes(drawn),
            "vertices": hair_vertex_data(drawn)}


@pytest.mark.parametrize("block", [1, 5, 64, 1000])
def test_model_geometry_is_blockwise_exact(monkeypatch, block):
    models = [_awkward_model(), generate_hair(300, "curly", "sphere", seed=2, segments=11)]
    monkeypatch.setattr(model_module, "BLOCK_POINTS", WHOLE)
    whole = [_arrays(HairModel(points=m.points, counts=m.counts, colors=m.colors))
             for m in models]
    monkeypatch.setattr(model_module, "BLOCK_POINTS", block)
    for m, want in zip(models, whole, strict=True):
        got = _arrays(HairModel(points=m.points, counts=m.counts, colors=m.colors))
        for key in want:
            assert np.array_equal(got[key], want[key]), key


def test_strand_ranges_match_the_whole_arrays():
    m = _awkward_model()
    drawn, _ = m.drawable()
    t, axes, v = drawn.tangents(), vertex_axes(drawn), hair_vertex_data(drawn)
    off = drawn.offsets
    for lo, hi in [(0, 1), (3, 17), (40, drawn.n_strands)]:
        sl = slice(int(off[lo]), int(off[hi]))
        assert np.array_equal(drawn.tangents((lo, hi)), t[sl])
        assert np.array_equal(vertex_axes(drawn, (lo, hi)), axes[sl])
        assert np.array_equal(hair_vertex_data(drawn, (lo, hi)), v[sl])


def test_vertex_axes_from_given_tangents_are_the_same():
    """hair_vertex_data hands its tangents to vertex_axes (computed once): the same axes, and
    tangents of another range are refused by name."""
    drawn, _ = _awkward_model().drawable()
    lo, hi = 3, 17
    t = drawn.tangents((lo, hi))
    assert np.array_equal(vertex_axes(drawn, (lo, hi), t), vertex_axes(drawn, (lo, hi)))
    v = hair_vertex_data(drawn, (lo, hi))
    assert np.array_equal(v[:, 3:6], t)
    assert np.array_equal(v[:, 9:12], vertex_axes(drawn, (lo, hi)))
    with pytest.raises(ValueError, match=r"tangents of shape .*expected"):
        vertex_axes(drawn, (lo, hi), t[:-1])


def test_strand_blocks_cover_whole_strands():
    m = _awkward_model()
    off = m.offsets
    blocks = m.strand_blocks(block_points=50)
    assert blocks[0][0] == 0 and blocks[-1][1] == m.n_strands
    assert all(b0[1] == b1[0] for b0, b1 in zip(blocks, blocks[1:], strict=False))
    for a, b in blocks:
        assert b > a and (off[b] - off[a] <= 50 or b == a + 1)


@pytest.mark.parametrize("style", ["straight", "wavy", "curly"])
@pytest.mark.parametrize("scalp", ["sphere", "head"])
def test_generator_is_blockwise_exact(monkeypatch, style, scalp):
    monkeypatch.setattr(generate_module, "BLOCK_POINTS", WHOLE)
    want = generate_hair(500, style, scalp, seed=4, segments=9)
    for block in (1, 37, 1000):
        monkeypatch.setattr(generate_module, "BLOCK_POINTS", block)
        got = generate_hair(500, style, scalp, seed=4, segments=9)
        assert np.array_equal(got.points, want.points), block
        assert np.array_equal(got.counts, want.counts)
        assert got.points.dtype == np.float32


def test_drawable_is_computed_once():
    m = _awkward_model()
    d1, s1 = m.drawable()
    d2, s2 = m.drawable()
    assert d1 is d2 and s1 == s2 > 0
    whole = generate_hair(20, "straight", "sphere", segments=3)
    assert whole.drawable() == (whole, 0)
