"""Tests of marschner_wgpu.hair.usd: USD stages built here with usd-core (several prims, nested
transforms, every width interpolation, time samples, cubic prims, a Mesh beside the curves)
render exactly like the same strands written as a HAIR file; malformed stages get one line
naming the prim; HAIR ↔ USD round trips; a missing ``[usd]`` extra is one line.

Every expected strand below is computed here from the values the test authored (transforms
and cubic bases written out by hand, with dyadic coordinates so that float64 arithmetic is
exact whichever order it runs in), never by the reader under test.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest
from support.hair_models import assert_same

from marschner_wgpu.errors import ArgumentError, HairFileError, SceneError
from marschner_wgpu.extras import MissingDependencyError
from marschner_wgpu.hair import HairModel, read_hair, read_usd, usd_stage_info, write_hair
from marschner_wgpu.hair.head import asset_path
from marschner_wgpu.hair.usd import CUBIC_STEPS
from marschner_wgpu.scene import load_scene

try:
    from pxr import Gf, Sdf, Usd, UsdGeom, Vt
except ImportError:  # the [usd] extra is in the test extra, so CI has it
    Usd = None

needs_usd = pytest.mark.skipif(Usd is None, reason="usd-core (the [usd] extra) not installed")
T = np.arange(CUBIC_STEPS + 1) / CUBIC_STEPS  # the documented evaluation density


# --------------------------------------------------------------------------------------------
# building stages
# --------------------------------------------------------------------------------------------


def _strands(n, pts, y0=-0.5, dy=0.25, z=0.0):
    """``n`` strands of ``pts`` dyadic points each, across the view (x from −0.75)."""
    out = []
    for i in range(n):
        x = -0.75 + np.arange(pts) * 0.1875
        y = np.full(pts, y0 + i * dy) + 0.0625 * (np.arange(pts) % 2)
        out.append(np.stack([x, y, np.full(pts, z)], axis=1))
    return out


def _curves(stage, path, strands, *, kind="linear", basis=None, wrap=None, widths=None,
            interp="vertex", color=None, color_interp="vertex"):
    c = UsdGeom.BasisCurves.Define(stage, path)
    c.CreateTypeAttr(kind)
    if basis is not None:
        c.CreateBasisAttr(basis)
    if wrap is not None:
        c.CreateWrapAttr(wrap)
    if strands is not None:
        pts = np.concatenate(strands).astype(np.float32)
        c.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(pts))
        c.CreateCurveVertexCountsAttr([len(s) for s in strands])
    if widths is not None:
        c.CreateWidthsAttr(Vt.FloatArray.FromNumpy(np.float32(widths)))
        c.SetWidthsInterpolation(interp)
    if color is not None:
        pv = UsdGeom.PrimvarsAPI(c.GetPrim()).CreatePrimvar(
            "displayColor", Sdf.ValueTypeNames.Color3fArray, color_interp)
        pv.Set(Vt.Vec3fArray.FromNumpy(np.float32(color)))
    return c


def _stage(tmp_path, name="groom.usda"):
    path = tmp_path / name
    return Usd.Stage.CreateNew(str(path)), path


def _hair_model(strands, thickness=None, colors=None):
    return HairModel(points=np.concatenate(strands), counts=[len(s) for s in strands],
                     thickness=thickness, colors=colors)


def _scene(path, **hair):
    return {"camera": {"eye": [0.0, 0.0, 3.0], "target": [0.0, 0.0, 0.0]},
            "head": {"enabled": False}, "hair": {"file": str(path), **hair},
            "render": {"width": 64, "height": 64, "msaa": 1}, "effects": {"shadows": "none"}}


def _assert_renders_like(renderer, usd_path, expected, tmp_path, **hair):
    """The USD stage renders exactly like ``expected`` written as a HAIR file (and its model
    is that model), at 64×64 on this device."""
    hair_path = tmp_path / "same.hair"
    write_hair(hair_path, expected)
    usd_scene, hair_scene = load_scene(_scene(usd_path, **hair)), load_scene(_scene(hair_path))
    assert_same(usd_scene.hair_model(), hair_scene.hair_model())
    a, b = renderer.render(usd_scene), renderer.render(hair_scene)
    assert (a.image[..., :3] > 20).sum() > 40  # the strands are in view
    np.testing.assert_array_equal(a.hdr, b.hdr)
    np.testing.assert_array_equal(a.image, b.image)
    return a


# --------------------------------------------------------------------------------------------
# stages render exactly like the same strands as HAIR
# --------------------------------------------------------------------------------------------


@needs_usd
def test_several_prims_nested_transforms_colours_and_a_mesh(renderer, tmp_path):
    """Two BasisCurves prims under nested xforms (an op order, a matrix op, a scale that
    scales the widths), a Mesh prim, guide and invisible curves: the Mesh and those curves
    are ignored, every point is in world space, widths scale with the transform."""
    stage, path = _stage(tmp_path)
    UsdGeom.SetStageMetersPerUnit(stage, 0.01)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    groom = UsdGeom.Xform.Define(stage, "/groom")
    groom.AddTranslateOp().Set(Gf.Vec3d(0.25, -0.125, 0.0))
    left = UsdGeom.Xform.Define(stage, "/groom/left")
    left.AddTranslateOp().Set(Gf.Vec3d(0.5, 0.0, 0.0))  # applied after the scale below
    left.AddScaleOp().Set(Gf.Vec3f(0.5, 0.5, 0.5))
    a_local = _strands(3, 6, y0=-0.5)
    wa = np.linspace(0.0625, 0.125, 18)
    a = _curves(stage, "/groom/left/a", a_local, widths=wa,
                color=np.tile([0.75, 0.5, 0.25], (18, 1)))
    # rotation by 90° about y as a matrix op (row-vector convention): (x, y, z) → (−z, y, x)
    a.AddTransformOp().Set(Gf.Matrix4d(0, 0, 1, 0, 0, 1, 0, 0, -1, 0, 0, 0, 0, 0, 0, 1))
    b_local = _strands(2, 7, y0=0.25)
    _curves(stage, "/groom/b", b_local)  # no widths: hair.radius and the taper apply
    mesh = UsdGeom.Mesh.Define(stage, "/head")
    mesh.CreatePointsAttr([(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)])
    mesh.CreateFaceVertexCountsAttr([4])
    mesh.CreateFaceVertexIndicesAttr([0, 1, 2, 3])
    guide = _curves(stage, "/groom/guides", _strands(1, 4, y0=0.0), widths=[0.5],
                    interp="constant")
    guide.CreatePurposeAttr(UsdGeom.Tokens.guide)
    hidden = _curves(stage, "/groom/hidden", _strands(1, 4, y0=0.0), widths=[0.5],
                     interp="constant")
    hidden.MakeInvisible()
    stage.GetRootLayer().Save()

    def world_a(p):
        r = np.stack([-p[:, 2], p[:, 1], p[:, 0]], axis=1)  # the matrix op
        return r * 0.5 + [0.5, 0.0, 0.0] + [0.25, -0.125, 0.0]

    strands = [world_a(s) for s in a_local] + [s + [0.25, -0.125, 0.0] for s in b_local]
    thickness = np.concatenate([wa * 0.5, np.zeros(14)])  # 0: no thickness of its own
    colors = np.concatenate([np.tile([0.75, 0.5, 0.25], (18, 1)), np.ones((14, 3))])
    expected = _hair_model(strands, thickness, colors)
    # the matrix op turns strands of a's along z: seen edge-on they would vanish
    assert np.ptp(expected.points[:18, 2]) > 0 and np.ptp(expected.points[:18, 1]) > 0
    _assert_renders_like(renderer, path, expected, tmp_path)
    info = usd_stage_info(path)
    assert (info.meters_per_unit, info.up_axis, info.prims) == (0.01, "Z",
                                                                 ("/groom/left/a", "/groom/b"))


@needs_usd
@pytest.mark.parametrize("interp", ["constant", "uniform", "vertex", "varying"])
def test_each_width_interpolation(renderer, tmp_path, interp):
    strands = [_strands(1, n, y0=y)[0] for n, y in ((5, -0.5), (6, 0.0), (7, 0.5))]
    counts = [len(s) for s in strands]
    values = {"constant": [0.09375], "uniform": [0.03125, 0.0625, 0.125],
              "vertex": np.linspace(0.03125, 0.125, 18),
              "varying": np.linspace(0.125, 0.03125, 18)}[interp]
    if interp == "constant":
        per_point = np.full(18, values[0])
    elif interp == "uniform":
        per_point = np.repeat(values, counts)
    else:  # linear curves: one vertex or varying value per point
        per_point = values
    stage, path = _stage(tmp_path)
    _curves(stage, "/hair", strands, widths=values, interp=interp)
    stage.GetRootLayer().Save()
    result = _assert_renders_like(renderer, path, _hair_model(strands, per_point), tmp_path)
    # the widths matter: the same strands at hair.radius, tapered, draw differently
    write_hair(tmp_path / "thin.hair", _hair_model(strands))
    thin = renderer.render(_scene(tmp_path / "thin.hair"))
    assert not np.array_equal(thin.image, result.image)


@needs_usd
def test_time_samples(renderer, tmp_path):
    """Points sampled at times 1 and 10: by default the first sample (no default value is
    authored), hair.time = 10 the second, hair.time = 5.5 halfway (USD interpolates)."""
    first, last = _strands(3, 6), _strands(3, 6, y0=-0.25, z=0.25)
    stage, path = _stage(tmp_path)
    c = _curves(stage, "/hair", None)
    c.CreateCurveVertexCountsAttr([6, 6, 6])
    attr = c.CreatePointsAttr()
    attr.Set(Vt.Vec3fArray.FromNumpy(np.float32(np.concatenate(first))), 1.0)
    attr.Set(Vt.Vec3fArray.FromNumpy(np.float32(np.concatenate(last))), 10.0)
    stage.GetRootLayer().Save()
    _assert_renders_like(renderer, path, _hair_model(last), tmp_path, time=10.0)
    np.testing.assert_array_equal(read_usd(path).points, np.concatenate(first))
    half = [(a + b) / 2 for a, b in zip(first, last, strict=True)]
    np.testing.assert_array_equal(read_usd(path, time=5.5).points, np.concatenate(half))
    # an authored default value is what the default time reads
    attr.Set(Vt.Vec3fArray.FromNumpy(np.float32(np.concatenate(half))))
    stage.GetRootLayer().Save()
    np.testing.assert_array_equal(read_usd(path).points, np.concatenate(half))
    assert "time 10" in usd_stage_info(path, time=10.0).describe()


@needs_usd
def test_time_sampled_transforms_follow_the_same_rule(tmp_path):
    """A parent translate with only samples (x = 1 at time 1, x = 3 at time 5): the default
    time reads the first, hair.time = 3 halfway; a resetXformStack prim ignores its parent."""
    stage, path = _stage(tmp_path)
    op = UsdGeom.Xform.Define(stage, "/g").AddTranslateOp()
    op.Set(Gf.Vec3d(1, 0, 0), 1.0)
    op.Set(Gf.Vec3d(3, 0, 0), 5.0)
    strand = _strands(1, 4)
    _curves(stage, "/g/c", strand)
    stage.GetRootLayer().Save()
    np.testing.assert_array_equal(read_usd(path).points, strand[0] + [1, 0, 0])
    np.testing.assert_array_equal(read_usd(path, time=3.0).points, strand[0] + [2, 0, 0])
    UsdGeom.Xformable(stage.GetPrimAtPath("/g/c")).SetResetXformStack(True)
    stage.GetRootLayer().Save()
    np.testing.assert_array_equal(read_usd(path).points, strand[0])


@needs_usd
def test_cubic_bezier_prim_renders_like_its_polyline(renderer, tmp_path):
    """Each curve is a quadratic (Q0, Q1, Q2) raised to a cubic bezier (P1 = Q0 + ⅔(Q1 − Q0),
    P2 = Q2 + ⅔(Q1 − Q2)): the polyline is the quadratic (1−t)²Q0 + 2t(1−t)Q1 + t²Q2 at
    t = 0, ⅛, …, 1; vertex widths follow the cubic's Bernstein weights."""
    quads = [np.array([[-0.75, y, 0.0], [0.0, y + 0.75, 0.0], [0.75, y, 0.0]])
             for y in (-0.5, -0.25, 0.0)]
    cubics = [np.stack([q[0], q[0] + 2 / 3 * (q[1] - q[0]), q[2] + 2 / 3 * (q[1] - q[2]), q[2]])
              for q in quads]
    w = np.tile([0.125, 0.0625, 0.0625, 0.03125], 3)
    stage, path = _stage(tmp_path)
    _curves(stage, "/hair", cubics, kind="cubic", basis="bezier", widths=w)
    stage.GetRootLayer().Save()
    t = T[:, None]
    strands = [(1 - t) ** 2 * q[0] + 2 * t * (1 - t) * q[1] + t * t * q[2] for q in quads]
    t = T
    bern = (1 - t) ** 3 * 0.125 + 3 * t * (1 - t) ** 2 * 0.0625 + 3 * t * t * (1 - t) * 0.0625 \
        + t**3 * 0.03125
    _assert_renders_like(renderer, path, _hair_model(strands, np.tile(bern, 3)), tmp_path)


# --------------------------------------------------------------------------------------------
# cubic bases, wraps and varying primvars (the polylines, no render)
# --------------------------------------------------------------------------------------------


def _read_one(tmp_path, strands, **kw):
    stage, path = _stage(tmp_path, "c.usda")
    _curves(stage, "/c", strands, **kw)
    stage.GetRootLayer().Save()
    return read_usd(path)


@needs_usd
def test_bspline_of_evenly_spaced_collinear_points_is_evenly_sampled(tmp_path):
    """A uniform B-spline reproduces straight lines: control points x = 0 … 5 give the
    segment from x = 1 to 4, at CUBIC_STEPS points per unit."""
    pts = np.stack([np.arange(6.0), np.zeros(6), np.zeros(6)], axis=1)
    m = _read_one(tmp_path, [pts], kind="cubic", basis="bspline")
    assert m.counts.tolist() == [3 * CUBIC_STEPS + 1]
    np.testing.assert_allclose(m.points[:, 0], 1.0 + np.arange(3 * CUBIC_STEPS + 1) /
                               CUBIC_STEPS, atol=1e-6)


@needs_usd
def test_catmull_rom_passes_through_its_inner_control_points(tmp_path):
    pts = np.array([[0, 0, 0], [1, 0.5, 0], [2, -0.25, 0], [3, 1, 0], [4, 0, 0.5]], float)
    m = _read_one(tmp_path, [pts], kind="cubic", basis="catmullRom")
    assert m.counts.tolist() == [2 * CUBIC_STEPS + 1]
    np.testing.assert_allclose(m.points[::CUBIC_STEPS], pts[1:4], atol=1e-6)


@needs_usd
@pytest.mark.parametrize("basis", ["bspline", "catmullRom"])
def test_pinned_curves_reach_their_end_points(tmp_path, basis):
    pts = np.array([[0, 0, 0], [1, 0.5, 0], [2, -0.25, 0], [3, 1, 0]], float)
    m = _read_one(tmp_path, [pts], kind="cubic", basis=basis, wrap="pinned")
    assert m.counts.tolist() == [3 * CUBIC_STEPS + 1]
    np.testing.assert_allclose(m.points[[0, -1]], pts[[0, -1]], atol=1e-6)


@needs_usd
def test_periodic_curves_close(tmp_path):
    sq = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    lin = _read_one(tmp_path, [sq], wrap="periodic")
    np.testing.assert_array_equal(lin.points, np.concatenate([sq, sq[:1]]))
    cub = _read_one(tmp_path, [sq], kind="cubic", basis="bspline", wrap="periodic")
    assert cub.counts.tolist() == [4 * CUBIC_STEPS + 1]
    np.testing.assert_allclose(cub.points[0], cub.points[-1], atol=1e-7)
    np.testing.assert_allclose(cub.points[0], (sq[0] + 4 * sq[1] + sq[2]) / 6, atol=1e-7)


@needs_usd
def test_varying_widths_on_cubic_curves_are_linear_per_segment(tmp_path):
    """bspline, 6 points: 3 segments, so 4 varying values, linear in t along each."""
    pts = np.stack([np.arange(6.0), np.zeros(6), np.zeros(6)], axis=1)
    v = np.array([0.5, 0.25, 0.125, 0.0625])
    m = _read_one(tmp_path, [pts], kind="cubic", basis="bspline", widths=v, interp="varying")
    want = np.concatenate([(1 - T[:-1]) * v[i] + T[:-1] * v[i + 1] for i in range(3)] + [v[3:]])
    np.testing.assert_array_equal(m.thickness, np.float32(want))


# --------------------------------------------------------------------------------------------
# malformed stages: one line naming the prim
# --------------------------------------------------------------------------------------------


def _error(path, **kw) -> str:
    with pytest.raises(HairFileError) as info:
        read_usd(path, **kw)
    msg = str(info.value)
    assert "\n" not in msg and str(path) in msg
    return msg


@needs_usd
def test_a_stage_without_curves(tmp_path):
    stage, path = _stage(tmp_path)
    UsdGeom.Mesh.Define(stage, "/head").CreatePointsAttr([(0, 0, 0)])
    stage.GetRootLayer().Save()
    assert "has no (visible, drawn) BasisCurves prim" in _error(path)
    assert "/head is a Mesh, not a BasisCurves prim" in _error(path, prim="/head")
    assert "no prim at /nothing" in _error(path, prim="/nothing")


@needs_usd
@pytest.mark.parametrize("case, expected", [
    ("empty", "/bad: the prim is empty"),
    ("counts", "/bad: curveVertexCounts sum to 7 but points has 6 entries"),
    ("nan", "/bad: points[4] is not finite"),
    ("widths", "/bad: widths has 5 values; vertex interpolation on 2 linear curves of 6 "
               "points needs 6"),
    ("uniform", "/bad: widths has 1 values; uniform interpolation on 2 linear curves"),
    ("bezier", "/bad: curve 0 has 3 points; a nonperiodic bezier curve needs 4, 7, 10"),
    ("zero", "/bad: curveVertexCounts[1] = 0"),
])
def test_malformed_prims(tmp_path, case, expected):
    stage, path = _stage(tmp_path)
    _curves(stage, "/good", _strands(1, 4))
    pts = np.concatenate(_strands(2, 3))
    c = UsdGeom.BasisCurves.Define(stage, "/bad")
    c.CreateTypeAttr("linear")
    if case != "empty":
        if case == "nan":
            pts[4, 1] = np.nan
        c.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(np.float32(pts)))
        c.CreateCurveVertexCountsAttr({"counts": [3, 4], "bezier": [3, 3],
                                       "zero": [6, 0]}.get(case, [3, 3]))
    if case == "bezier":
        c.CreateTypeAttr("cubic")
        c.CreateBasisAttr("bezier")
    if case in ("widths", "uniform"):
        c.CreateWidthsAttr([0.1] * (5 if case == "widths" else 1))
        c.SetWidthsInterpolation("vertex" if case == "widths" else "uniform")
    stage.GetRootLayer().Save()
    assert expected in _error(path)


@needs_usd
def test_not_a_usd_stage(tmp_path):
    path = tmp_path / "x.usda"
    path.write_text("#usda 1.0\ndef Nonsense {{{\n")
    msg = _error(path)
    assert "not a readable USD stage: " in msg and "parse error" in msg
    assert "pxrInternal" not in msg and "textParserHelpers" not in msg  # no C++ noise
    path = tmp_path / "x.usdc"
    path.write_bytes(asset_path("hair/curly_1k.hair").read_bytes())
    assert "not a readable USD stage" in _error(path)


@needs_usd
def test_a_usd_stage_named_hair_is_told_so(tmp_path):
    m = HairModel(points=[[0, 0, 0], [0, 1, 0]], counts=[2])
    for suffix in (".usda", ".usdc"):
        m.save(tmp_path / f"g{suffix}")
        (tmp_path / f"g{suffix}").rename(tmp_path / "g.hair")
        with pytest.raises(HairFileError, match=r"this is a USD stage: give it a \.usda/\.usdc"):
            read_hair(tmp_path / "g.hair")


# --------------------------------------------------------------------------------------------
# HAIR ↔ USD round trips
# --------------------------------------------------------------------------------------------


@needs_usd
@pytest.mark.parametrize("suffix", [".usda", ".usdc", ".usd"])
def test_hair_to_usd_to_hair_gives_the_same_bytes(tmp_path, suffix):
    src = asset_path("hair/curly_1k.hair")
    model = read_hair(src)
    out = model.save(tmp_path / f"c{suffix}")
    back = HairModel.load(out)
    back.save(tmp_path / "back.hair")
    assert (tmp_path / "back.hair").read_bytes() == src.read_bytes()


@needs_usd
def test_every_per_point_array_round_trips(tmp_path):
    rng = np.random.default_rng(3)
    n = 9
    model = HairModel(points=rng.normal(size=(n, 3)), counts=[2, 3, 4],
                      thickness=rng.uniform(0.01, 0.1, n), colors=rng.uniform(0, 1, (n, 3)),
                      transparency=rng.uniform(0, 1, n), info="round trip")
    back = HairModel.load(model.save(tmp_path / "m.usda"))
    np.testing.assert_array_equal(back.points, model.points)
    np.testing.assert_array_equal(back.counts, model.counts)
    np.testing.assert_array_equal(back.thickness, model.thickness)
    np.testing.assert_array_equal(back.colors, model.colors)
    # stored as displayOpacity = 1 − transparency in float32: one rounding each way
    np.testing.assert_allclose(back.transparency, model.transparency, atol=2**-23)
    assert back.info == "round trip"
    uniform = HairModel(points=model.points, counts=model.counts, default_color=(0.5, 0.25, 1),
                        default_transparency=0.25)
    back = HairModel.load(uniform.save(tmp_path / "u.usdc"))
    assert (back.colors, back.transparency) == (None, None)
    assert (back.default_color, back.default_transparency) == ((0.5, 0.25, 1.0), 0.25)


@needs_usd
def test_usd_to_hair_to_usd_keeps_the_strands(tmp_path):
    stage, path = _stage(tmp_path)
    _curves(stage, "/a", _strands(2, 5), widths=[0.25, 0.125], interp="uniform")
    _curves(stage, "/b", _strands(2, 4, y0=0.5))
    stage.GetRootLayer().Save()
    first = read_usd(path)
    first.save(tmp_path / "a.hair")
    read_hair(tmp_path / "a.hair").save(tmp_path / "b.usda")
    assert_same(read_usd(tmp_path / "b.usda"), first)


def test_unknown_suffixes_and_misplaced_options(tmp_path):
    m = HairModel(points=[[0, 0, 0], [0, 1, 0]], counts=[2])
    with pytest.raises(ArgumentError, match=r"x\.obj' has no hair file suffix; expected one "
                                            r"of \.hair, \.usd, \.usda, \.usdc, \.usdz"):
        m.save(tmp_path / "x.obj")
    with pytest.raises(ArgumentError, match=r"\.usdz package is not written"):
        m.save(tmp_path / "x.usdz")
    m.save(tmp_path / "x.hair")
    with pytest.raises(ArgumentError, match="prim applies to USD files only"):
        HairModel.load(tmp_path / "x.hair", prim="/hair")


# --------------------------------------------------------------------------------------------
# the scene's keys, and a missing extra
# --------------------------------------------------------------------------------------------


def test_prim_and_time_need_a_usd_file(tmp_path, monkeypatch):
    m = HairModel(points=[[0, 0, 0], [0, 1, 0]], counts=[2])
    m.save(tmp_path / "x.hair")
    # The message shortens long values (an xdist worker's tmp_path ends 'x.h... (PosixPath)').
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SceneError, match=r"hair\.prim: expected a USD hair\.file .* found "
                                         r"file '.*x\.h"):
        load_scene({"head": {"enabled": False}, "hair": {"file": "x.hair", "prim": "/a"}})
    with pytest.raises(SceneError, match=r"hair\.time: expected a USD hair\.file .* found no "
                                         r"hair\.file"):
        load_scene({"head": {"enabled": False}, "hair": {"scalp": "sphere", "time": 1.0}})
    with pytest.raises(SceneError, match=r"hair\.prim: expected an absolute USD prim path"):
        load_scene({"head": {"enabled": False}, "hair": {"scalp": "sphere", "prim": "a"}})


@needs_usd
def test_scene_keys_round_trip_through_toml(tmp_path):
    stage, path = _stage(tmp_path)
    _curves(stage, "/a", _strands(1, 4))
    stage.GetRootLayer().Save()
    s = load_scene({"head": {"enabled": False},
                    "hair": {"file": str(path), "prim": "/a", "time": 2.5}})
    assert (s.hair.prim, s.hair.time) == ("/a", 2.5)
    again = load_scene(s.to_dict())
    assert (again.hair.prim, again.hair.time) == ("/a", 2.5)
    # a generator key drops the file and its USD keys together
    gen = load_scene(s.to_dict(), overrides=["hair.generator=wavy", "hair.scalp=sphere"])
    assert (gen.hair.file, gen.hair.prim, gen.hair.time) == (None, None, None)


def test_a_missing_usd_extra_is_one_line_before_anything_is_read(tmp_path, monkeypatch):
    path = tmp_path / "groom.usda"
    path.write_text("#usda 1.0\n")
    monkeypatch.setitem(sys.modules, "pxr", None)  # import pxr now raises ImportError
    for call in (lambda: load_scene({"head": {"enabled": False}, "hair": {"file": str(path)}}),
                 lambda: load_scene({"head": {"mesh": f"{path}#/head"},
                                     "hair": {"scalp": "sphere"}}),
                 lambda: read_usd(path),
                 lambda: HairModel(points=[[0, 0, 0]], counts=[1]).save(tmp_path / "o.usda")):
        with pytest.raises(MissingDependencyError) as info:
            call()
        msg = str(info.value)
        assert "\n" not in msg and "usd-core" in msg
        assert "pip install 'marschner-wgpu[usd]'" in msg


# --------------------------------------------------------------------------------------------
# a head from the same stage: head.mesh = "groom.usda#/head"
# --------------------------------------------------------------------------------------------


@needs_usd
def test_head_mesh_prim_renders_like_the_same_mesh_as_obj(renderer, tmp_path):
    """A quad-and-triangle mesh under a translate, beside the curves: the head drawn from
    ``groom.usda#/head`` equals the same triangles (fans written out here) from an OBJ."""
    import trimesh

    a, b, c = 0.5, 0.375, 0.25
    v = np.array([(-a, -b, -c), (a, -b, -c), (a, b, -c), (-a, b, -c),
                  (-a, -b, c), (a, -b, c), (a, b, c), (-a, b, c)])
    quads = [(4, 5, 6, 7), (1, 0, 3, 2), (5, 1, 2, 6), (0, 4, 7, 3), (7, 6, 2, 3)]  # CCW out
    tris = [(0, 1, 5), (0, 5, 4)]  # the bottom as two triangles
    faces = [t for q in quads for t in ((q[0], q[1], q[2]), (q[0], q[2], q[3]))] + tris
    stage, path = _stage(tmp_path)
    x = UsdGeom.Xform.Define(stage, "/body")
    x.AddTranslateOp().Set(Gf.Vec3d(0.0, -0.25, -0.5))
    mesh = UsdGeom.Mesh.Define(stage, "/body/head")
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(np.float32(v)))
    mesh.CreateFaceVertexCountsAttr([4] * len(quads) + [3] * len(tris))
    mesh.CreateFaceVertexIndicesAttr([i for f in quads + tris for i in f])
    strands = _strands(3, 6, y0=-0.5, dy=0.5, z=0.25)
    _curves(stage, "/hair", strands, widths=[0.0625], interp="constant")
    stage.GetRootLayer().Save()
    obj = tmp_path / "head.obj"
    trimesh.Trimesh(vertices=v + [0.0, -0.25, -0.5], faces=np.array(faces),
                    process=False).export(obj)
    scene = _scene(path)
    scene["head"] = {"enabled": True, "mesh": f"{path}#/body/head"}
    usd = renderer.render(scene)
    scene["head"]["mesh"] = str(obj)
    same = renderer.render(scene)
    no_head = renderer.render({**scene, "head": {"enabled": False}})
    head_px = (np.abs(usd.hdr - no_head.hdr).max(axis=2) > 0).sum()
    assert head_px > 400, head_px  # the head fills part of the view
    np.testing.assert_array_equal(usd.hdr, same.hdr)
    with pytest.raises(HairFileError, match=r"prim /hair is a BasisCurves, not a Mesh prim"):
        renderer.render({**scene, "head": {"mesh": f"{path}#/hair"}})
