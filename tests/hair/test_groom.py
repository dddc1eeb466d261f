"""The groom generator (``hair.groom``) and the named styles (``hair.styles``): the scalp stops
at the hairline, strands fall around the face under gravity and stay out of the colliders,
the controls do what they say, and the output is deterministic and prefix-stable (what the
level of detail relies on)."""

from __future__ import annotations

import numpy as np
import pytest

from marschner_wgpu.errors import ArgumentError
from marschner_wgpu.hair import load_head_mesh
from marschner_wgpu.hair.groom import groom_hair, push_out_of_colliders, sample_hairline_scalp
from marschner_wgpu.hair.head import (
    HAIRLINE_SOFT_DEG,
    HEAD_COLLIDERS,
    hairline_elevation,
    head_angles,
)
from marschner_wgpu.hair.styles import STYLE_NAMES, STYLES, GroomStyle, get_style


@pytest.fixture(scope="module")
def mesh():
    return load_head_mesh()


@pytest.fixture(scope="module")
def styled(mesh):
    """Every style, 3000 strands, frizz off (so lengths and cuts are exact)."""
    return {name: groom_hair(3000, name, mesh=mesh, frizz=0.0) for name in STYLE_NAMES}


def _strands(model):
    n = int(model.counts[0])
    return np.asarray(model.points, dtype=np.float64).reshape(-1, n, 3)


def _arc(strands):
    return np.linalg.norm(np.diff(strands, axis=1), axis=-1).sum(axis=1)


def test_roots_lie_above_the_hairline_never_on_the_face(mesh):
    roots, normals = sample_hairline_scalp(20000, mesh, seed=3)
    phi, elev = head_angles(roots)
    assert (elev >= hairline_elevation(phi) - HAIRLINE_SOFT_DEG - 1e-9).all()
    # the forehead below the hairline (28° at the front, 21° at |φ| = 30°) holds no root
    face = (np.abs(phi) < 30) & (elev < 16)
    assert not face.any()
    # and the scalp is not just a cap: the nape and the temples are covered
    assert ((np.abs(phi) > 150) & (elev < -30)).sum() > 100
    assert ((np.abs(phi) > 40) & (np.abs(phi) < 60) & (elev < 25)).sum() > 100
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-9)


def test_hairline_density_fades_in_over_the_soft_band(mesh):
    roots, _ = sample_hairline_scalp(40000, mesh, seed=1)
    phi, elev = head_angles(roots)
    above = elev - hairline_elevation(phi)
    inner = ((above > -HAIRLINE_SOFT_DEG) & (above < 0)).sum()
    outer = ((above > 0) & (above < HAIRLINE_SOFT_DEG)).sum()
    assert 0 < inner < outer  # thinner below the line than above it


def test_deterministic_by_seed_and_prefix_stable(mesh):
    a = groom_hair(1200, "curly", mesh=mesh, seed=5)
    b = groom_hair(1200, "curly", mesh=mesh, seed=5)
    np.testing.assert_array_equal(a.points, b.points)
    c = groom_hair(1200, "curly", mesh=mesh, seed=6)
    assert not np.array_equal(a.points, c.points)
    # the first n strands of a larger count are the n strands (the level of detail's prefix),
    # across the generator's block boundary too
    big = groom_hair(9000, "curly", mesh=mesh, seed=5)
    np.testing.assert_array_equal(_strands(big)[:1200], _strands(a))
    mid = groom_hair(8500, "curly", mesh=mesh, seed=5)
    np.testing.assert_array_equal(_strands(big)[:8500], _strands(mid))


@pytest.mark.parametrize("name", STYLE_NAMES)
def test_strands_stay_out_of_the_head_and_off_the_face(styled, name):
    s = _strands(styled[name])[:, 1:]
    (c, radii) = HEAD_COLLIDERS["ellipsoids"][0]
    rho = np.linalg.norm((s - np.asarray(c)) / np.asarray(radii), axis=-1)
    assert rho.min() > 0.97, name  # the cranium (pushes by later colliders may nick it)
    # nothing hangs in front of the face (below the eyes to the chin, ±0.3 of the midline)
    face = (np.abs(s[..., 0]) < 0.3) & (s[..., 1] < -0.15) & (s[..., 1] > -0.85) & (
        s[..., 2] > 0.5)
    assert face.sum() == 0, name


def test_long_hair_falls_under_gravity_past_the_chin(styled):
    s = _strands(styled["long_straight"])
    assert np.median(s[:, -1, 1]) < -1.0  # chin at y ≈ −0.9
    assert (s[:, -1, 1] < s[:, 0, 1]).mean() > 0.95
    no_gravity = groom_hair(1000, "long_straight", gravity=0.0, frizz=0.0)
    assert np.median(_strands(no_gravity)[:, -1, 1]) > np.median(s[:1000, -1, 1]) + 0.3


def test_bangs_are_cut_at_their_length(styled):
    s = _strands(styled["bangs"])
    phi, elev = head_angles(s[:, 0])
    front = (np.abs(phi) < 30) & (elev < hairline_elevation(phi) + 10)
    assert front.sum() > 20
    # cut at a fraction of the child's curve, which interpolation and clumping make a few
    # per cent longer than its guides
    assert (_arc(s[front]) <= STYLES["bangs"].bangs * 1.06).all()
    # the other strands keep their length (up to the length variation)
    assert np.median(_arc(s[~front])) > 0.7 * STYLES["bangs"].length


def test_a_bob_is_cut_at_its_height(styled):
    s = _strands(styled["wavy_bob"])
    cut = STYLES["wavy_bob"].cut_y
    assert s[..., 1].min() > cut - 0.02
    assert (s[:, -1, 1] < cut + 0.15).mean() > 0.3  # and many strands reach the cut


def test_parting_combs_hair_away_from_it(styled):
    s = _strands(styled["long_straight"])
    part = STYLES["long_straight"].parting
    _, elev = head_angles(s[:, 0])
    top = elev > 55
    right = top & (s[:, 0, 0] > part + 0.05)
    left = top & (s[:, 0, 0] < part - 0.05)
    assert right.sum() > 20 and left.sum() > 20
    assert (s[right, 4, 0] > s[right, 0, 0]).mean() > 0.9
    assert (s[left, 4, 0] < s[left, 0, 0]).mean() > 0.9


def test_curl_clump_and_length_controls(mesh):
    def chord_ratio(m):
        s = _strands(m)
        return float(np.median(_arc(s) / np.linalg.norm(s[:, -1] - s[:, 0], axis=1)))

    straight = groom_hair(800, "long_straight", mesh=mesh, frizz=0.0, curl="none")
    curly = groom_hair(800, "curly", mesh=mesh, frizz=0.0)
    assert chord_ratio(curly) > chord_ratio(straight) + 0.3
    # clumping pulls the tips of neighbours together
    even = {"frizz": 0.0, "length_variation": 0.0}
    loose = _strands(groom_hair(800, "long_straight", mesh=mesh, clump=0.0, **even))
    tight = _strands(groom_hair(800, "long_straight", mesh=mesh, clump=1.0, **even))
    def nearest_tip(s):
        d = np.linalg.norm(s[:, None, -1] - s[None, :, -1], axis=-1)
        np.fill_diagonal(d, np.inf)
        return float(np.median(d.min(axis=1)))

    assert nearest_tip(tight) < 0.5 * nearest_tip(loose)
    # no length variation: every strand of a guide-length style has the same point spacing
    even = _strands(groom_hair(500, "short", mesh=mesh, length_variation=0.0, frizz=0.0))
    lv = _strands(groom_hair(500, "short", mesh=mesh, length_variation=0.5, frizz=0.0))
    assert np.std(_arc(lv)) > 3 * np.std(_arc(even))


def test_radius_and_taper_are_the_models():
    m = groom_hair(50, "short", radius=1e-3, taper=0.0)
    np.testing.assert_allclose(m.point_radius(), 1e-3, rtol=1e-6)
    assert m.n_strands == 50 and (np.asarray(m.counts) == 32).all()
    assert groom_hair(0, "short").n_strands == 0


def test_push_out_moves_points_onto_the_surface():
    (c, radii) = HEAD_COLLIDERS["ellipsoids"][0]
    p = np.array([[0.0, 0.5, 0.0], [0.0, 3.0, 0.0]])
    push_out_of_colliders(p)
    q = (p[0] - np.asarray(c)) / np.asarray(radii)
    assert np.linalg.norm(q) == pytest.approx(1.0)
    np.testing.assert_array_equal(p[1], [0.0, 3.0, 0.0])  # outside: untouched


def test_bad_styles_and_controls_name_what_was_wrong():
    with pytest.raises(ArgumentError, match="unknown hair style 'afro': expected one of "
                                            "long_straight, wavy_bob, curly, short, bangs"):
        get_style("afro")
    with pytest.raises(ArgumentError, match=r"GroomStyle\.clump: expected a finite number in "
                                            r"\[0, 1\], found 2"):
        GroomStyle(clump=2)
    with pytest.raises(ArgumentError, match=r"GroomStyle\.curl: expected one of none, wave, "
                                            "helix"):
        GroomStyle(curl="zigzag")
    with pytest.raises(ArgumentError, match="GroomStyle.guides"):
        GroomStyle(guides=2)
    with pytest.raises(ArgumentError, match=r"unknown controls \['curliness'\]"):
        groom_hair(10, "short", curliness=1.0)
    with pytest.raises(ArgumentError, match="n_strands must be >= 0"):
        groom_hair(-1, "short")
