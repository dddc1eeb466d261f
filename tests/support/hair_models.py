"""Hair models and HAIR bytes shared by the hair tests (``test_hair_*.py``)."""

from __future__ import annotations

import struct

import numpy as np

from marschner_wgpu.hair import HairModel


def random_model(counts, *, seed=0, thickness=False, transparency=False, colors=False) -> HairModel:
    """Strands of ``counts`` points at random positions, optional per-point arrays, and
    defaults that differ from cyHairFile's (so a lost default shows)."""
    rng = np.random.default_rng(seed)
    n = int(np.sum(counts))
    return HairModel(
        points=rng.normal(size=(n, 3)),
        counts=counts,
        thickness=rng.uniform(0.1, 2.0, n) if thickness else None,
        transparency=rng.uniform(0.0, 1.0, n) if transparency else None,
        colors=rng.uniform(0.0, 1.0, (n, 3)) if colors else None,
        default_thickness=0.25,
        default_transparency=0.125,
        default_color=(0.5, 0.25, 0.75),
        info="test model",
    )


def hair_header(strands, points, flags, dseg=0, dthick=1.0, dtrans=0.0, color=(1, 1, 1)) -> bytes:
    """A 128-byte HAIR header with these fields (empty info)."""
    return struct.pack(
        "<4sIIIIff3f88s", b"HAIR", strands, points, flags, dseg, dthick, dtrans, *color, b""
    )


def assert_same(a: HairModel, b: HairModel) -> None:
    """Same points, counts and per-point values (resolved, so array vs default is equal)."""
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.counts, b.counts)
    np.testing.assert_array_equal(a.point_thickness(), b.point_thickness())
    np.testing.assert_array_equal(a.point_transparency(), b.point_transparency())
    np.testing.assert_array_equal(a.point_colors(), b.point_colors())


def assert_valid(m: HairModel) -> None:
    """The invariants every model read or generated must hold."""
    assert m.n_strands >= 1
    assert int(m.counts.sum()) == m.n_points == len(m.points)
    assert (m.counts >= 1).all()
    assert np.isfinite(m.points).all()
    for a in (m.thickness, m.transparency, m.colors):
        assert a is None or (len(a) == m.n_points and np.isfinite(a).all())
    t = m.tangents()
    assert np.isfinite(t).all()


#: HairModel keywords of a strand far wider than a pixel at the render tests' cameras (radius
#: 0.25 scene units, no taper): drawn with ``render.primitive = "line"`` each line fragment
#: covers its whole pixel (coverage capped at 1), so a pixel holds exactly one strand
#: fragment's radiance, as the per-pixel float64 checks assume. Before issue 17 every
#: ``HairModel(...)`` without a thickness drew this way (its default thickness 1.0 was taken
#: as a width); it now means the physical default radius (``hair.model.DEFAULT_RADIUS``).
LINE_WIDE = {"default_thickness": 0.5, "taper": 0.0}
