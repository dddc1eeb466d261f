"""``HairGeometry`` streams its buffers block by block and draws large models in passes of
bounded size (``geometry.PASS_POINTS``): the buffers hold what one pass over the whole model
gives, and a frame drawn in many passes is bit-identical to the frame drawn in one."""

from __future__ import annotations

import numpy as np
import pytest

import marschner_wgpu.gpu.geometry as geometry
import marschner_wgpu.hair.model as model_module
from marschner_wgpu import gpu
from marschner_wgpu.gpu.geometry import VERTEX_STRIDE, HairGeometry, hair_vertex_data, strip_indices
from marschner_wgpu.hair import generate_hair
from marschner_wgpu.render import Renderer
from marschner_wgpu.scene import load_scene

pytestmark = pytest.mark.gpu


@pytest.mark.parametrize(("chunk_bytes", "block"), [(1 << 30, 1 << 30), (1 << 30, 37),
                                                    (20_000, 1 << 30), (20_000, 50)])
def test_streamed_buffers_hold_the_whole_arrays(device, monkeypatch, chunk_bytes, block):
    monkeypatch.setattr(model_module, "BLOCK_POINTS", block)
    model = generate_hair(700, "wavy", "sphere", seed=3, segments=12)
    geo = HairGeometry(model, chunk_bytes, 1 << 30)
    vertices = hair_vertex_data(model)
    assert (len(geo) > 1) == (chunk_bytes < 1 << 30)
    for c, (vb, ib, n) in zip(geo.chunks, geo.draws, strict=True):
        got_v = gpu.read_buffer(vb, np.float32).reshape(-1, VERTEX_STRIDE // 4)
        assert np.array_equal(got_v, vertices[c.point_lo:c.point_hi])
        want_i = strip_indices(model.counts[c.strand_lo:c.strand_hi])
        assert n == want_i.size
        assert np.array_equal(gpu.read_buffer(ib, np.uint32), want_i)


def test_pass_draws_cover_every_strand_once(device):
    model = generate_hair(500, "straight", "sphere", segments=9)
    geo = HairGeometry(model, 12_000, 1 << 30)  # several chunks
    groups = geo.pass_draws(1000)
    assert len(groups) > 1 and all(sum(d.points for d in g) <= 1000 for g in groups)
    drawn = []
    for g in groups:
        for d in g:
            idx = gpu.read_buffer(d.indices, np.uint32)[d.first_index:d.first_index
                                                            + d.index_count]
            assert idx[0] != geometry.RESTART_INDEX and idx[-1] != geometry.RESTART_INDEX
            drawn.append(np.count_nonzero(idx == geometry.RESTART_INDEX) + 1)
    assert sum(drawn) == model.n_strands
    assert geo.pass_draws() == [[d for g in geo.pass_draws() for d in g]]  # small: one pass


@pytest.mark.parametrize("step", [2, 3])
def test_pass_draws_with_a_step_draw_every_kth_strand_of_each_chunk(device, step):
    """pass_draws(step=k) (effects.shadow_strand_step): across several chunks and passes,
    exactly the vertices of strands lo, lo + k, … of each chunk, each strand whole, in
    order."""
    model = generate_hair(500, "straight", "sphere", segments=9)
    geo = HairGeometry(model, 12_000, 1 << 30)
    groups = geo.pass_draws(1000, step=step)
    assert len(groups) > 1 and all(sum(d.points for d in g) <= 1000 for g in groups)
    got = []
    for g in groups:
        for d in g:
            idx = gpu.read_buffer(d.indices, np.uint32)[d.first_index:d.first_index
                                                            + d.index_count].astype(np.int64)
            assert idx[0] != geometry.RESTART_INDEX and idx[-1] != geometry.RESTART_INDEX
            restart = np.flatnonzero(idx == geometry.RESTART_INDEX)
            base = geo.chunks[d.chunk].point_lo
            got += [x[x != geometry.RESTART_INDEX] + base for x in np.split(idx, restart)]
    off = model.offsets
    want = [np.arange(off[s], off[s + 1]) for c in geo.chunks
            for s in range(c.strand_lo, c.strand_hi, step)]
    assert len(got) == len(want) and all(np.array_equal(a, b) for a, b in zip(got, want))
    with pytest.raises(ValueError, match="step = 0: expected an integer ≥ 1"):
        geo.pass_draws(step=0)


SMALL = {"render": {"width": 64, "height": 64, "lut_size": 32},
         "hair": {"strands": 400, "segments": 10}}


@pytest.mark.parametrize("case", [
    {"render": {"msaa": 1}},
    {"render": {"msaa": 4}},
    {"render": {"msaa": 4}, "material": {"opacity": 0.4}},
    {"render": {"msaa": 1}, "effects": {"shadows": "opacity", "shadow_resolution": 64}},
    {"render": {"msaa": 4}, "effects": {"shadows": "deep", "shadow_resolution": 64}},
], ids=["hair", "hair-msaa4", "transparent", "shadows-opacity", "shadows-deep"])
def test_many_passes_draw_the_same_frame(device, monkeypatch, case):
    raw = {k: {**SMALL.get(k, {}), **case.get(k, {})} for k in SMALL.keys() | case.keys()}
    scene = load_scene(raw)
    one = Renderer().render(scene)
    monkeypatch.setattr(geometry, "PASS_POINTS", 500)  # ≈ 11 passes per hair pass
    many = Renderer(max_chunk_bytes=60_000).render(scene)  # and several chunks
    assert many.stats["chunks"] > 1
    assert np.array_equal(many.image, one.image)
    assert np.array_equal(many.hdr, one.hdr)


def test_axes_are_uploaded_only_for_an_elliptical_fibre(device):
    """The cross-section axes (vertex columns 9–11) are read only with MW_ECCENTRIC: a round
    fibre's buffers hold zeros there (parallel transport skipped), and the first elliptical
    plan for the same model builds them again with the axes, which later round plans reuse.
    The other columns are the same either way."""
    from marschner_wgpu.hair.cross_section import vertex_axes

    renderer = Renderer()
    base = {**SMALL, "render": {**SMALL["render"], "shading": "analytic"}}
    round_ = load_scene(base)
    model = renderer.load_hair(round_)
    renderer.render_hair(model, round_)
    geo = renderer._hair_geometry[id(model)]
    assert not geo.axes
    got = np.concatenate([gpu.read_buffer(vb, np.float32).reshape(-1, VERTEX_STRIDE // 4)
                          for vb, _, _ in geo.draws])
    want = hair_vertex_data(model)
    assert not got[:, 9:12].any()
    assert np.array_equal(got[:, :9], want[:, :9]) and np.array_equal(got[:, 12], want[:, 12])
    oval = load_scene({**base, "material": {"eccentricity": 0.85}})
    assert renderer.render_hair(model, oval).plan.constants["hair"]["MW_ECCENTRIC"]
    geo = renderer._hair_geometry[id(model)]
    assert geo.axes
    got = np.concatenate([gpu.read_buffer(vb, np.float32).reshape(-1, VERTEX_STRIDE // 4)
                          for vb, _, _ in geo.draws])
    assert np.array_equal(got[:, 9:12], vertex_axes(model))
    renderer.render_hair(model, round_)
    assert renderer._hair_geometry[id(model)] is geo  # kept: axes are harmless when unread
