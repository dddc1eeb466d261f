"""USD hair: ``BasisCurves`` prims read into a ``HairModel``, and a ``HairModel`` written back
as one linear ``BasisCurves`` prim, through Pixar's ``usd-core`` bindings (the ``[usd]`` extra;
``pxr`` is imported inside each function, so this module is cheap to import).

Reading (:func:`read_usd`): every ``BasisCurves`` prim of the stage, or the one named by
``prim``, each in world space (its xformOps and its parents'); ``widths`` are diameters, used
as given whatever their interpolation (as a HAIR file's per-point thickness: no taper); a prim
without widths gets per-point thickness 0, "no thickness of its own", so the scene's
``hair.radius`` and ``hair.taper`` apply to it. ``primvars:displayColor`` and
``primvars:displayOpacity`` become colours and transparency. ``linear`` curves are taken as
they are; ``cubic`` curves (``bezier``, ``bspline``, ``catmullRom``) are evaluated to
polylines of :data:`CUBIC_STEPS` segments per cubic segment. Points stay in the stage's units;
its ``metersPerUnit`` and up axis are reported (:func:`usd_stage_info`), not applied. Every
rule, and what is ignored (normals, velocities, guides), is in ``docs/usd.md``.

Writing (:func:`write_usd`): ``/hair``, a linear, non-periodic ``BasisCurves`` prim with the
model's points and counts, ``widths`` (vertex) where the model has a per-point thickness, and
``displayColor``/``displayOpacity`` (constant or vertex), so HAIR → USD → HAIR gives the same
model back.
"""

from __future__ import annotations

import dataclasses
import os
import re
from pathlib import Path
from typing import Any

import numpy as np

from marschner_wgpu.errors import ArgumentError, HairFileError
from marschner_wgpu.extras import require
from marschner_wgpu.hair.model import (
    DEFAULT_COLOR,
    DEFAULT_THICKNESS,
    DEFAULT_TRANSPARENCY,
    HairModel,
    register_format,
)

__all__ = [
    "CUBIC_STEPS",
    "USD_PRIM",
    "USD_SUFFIXES",
    "StageInfo",
    "is_usd_path",
    "read_usd",
    "read_usd_mesh",
    "split_prim_path",
    "usd_stage_info",
    "write_usd",
]

#: File suffixes read and written through usd-core (text, crate binary, either, zip package).
USD_SUFFIXES = (".usd", ".usda", ".usdc", ".usdz")
#: Polyline segments per cubic curve segment: each cubic segment is evaluated at
#: t = 0, 1/8, …, 7/8 (and the curve's end), enough that a strand of the bundled heads' ≈ 16
#: control points bends by under a degree per drawn segment.
CUBIC_STEPS = 8
#: Prim path :func:`write_usd` writes the strands to.
USD_PRIM = "/hair"
#: Prim purposes read by a whole-stage traversal (``guide`` and ``proxy`` curves are skipped).
_DRAWN_PURPOSES = ("default", "render")
#: Control points each cubic basis needs per segment step, and its weights at t.
_CUBIC_VSTEP = {"bezier": 3, "bspline": 1, "catmullRom": 1}
_INFO_BYTES = 88  # the HAIR header's info field, so a stage's text always fits there
#: Prim customData key holding a model's ``default_thickness`` (a HAIR header field with no
#: USD counterpart: not a width, since it is tapered and yields to ``hair.radius``), written
#: only where it is not the placeholder 1.0, so HAIR → USD → HAIR gives the same bytes.
DEFAULT_THICKNESS_KEY = "marschner_wgpu:defaultThickness"


def _weights(basis: str, t: np.ndarray) -> np.ndarray:
    """(len(t), 4) float64 weights of the four control points of a cubic segment at t."""
    t = np.asarray(t, dtype=np.float64)[:, None]
    s = 1.0 - t
    if basis == "bezier":
        cols = (s**3, 3.0 * t * s * s, 3.0 * t * t * s, t**3)
    elif basis == "bspline":
        cols = (s**3, 3.0 * t**3 - 6.0 * t * t + 4.0, -3.0 * t**3 + 3.0 * t * t + 3.0 * t + 1.0,
                t**3)
        cols = tuple(c / 6.0 for c in cols)
    else:  # catmullRom
        cols = (-t**3 + 2.0 * t * t - t, 3.0 * t**3 - 5.0 * t * t + 2.0,
                -3.0 * t**3 + 4.0 * t * t + t, t**3 - t * t)
        cols = tuple(0.5 * c for c in cols)
    return np.concatenate(cols, axis=1)


def split_prim_path(path: str | os.PathLike[str]) -> tuple[Path, str | None]:
    """``"groom.usda#/head"`` → ``(Path("groom.usda"), "/head")``; a path without ``#``:
    ``(Path(path), None)`` (how ``head.mesh`` names one Mesh prim of a stage)."""
    text = os.fspath(path)
    file, sep, prim = text.partition("#")
    return Path(file), (prim if sep else None)


def is_usd_path(path: str | os.PathLike[str]) -> bool:
    """True when ``path`` (less a ``#/prim`` part) has one of :data:`USD_SUFFIXES`."""
    return split_prim_path(path)[0].suffix.lower() in USD_SUFFIXES


@dataclasses.dataclass(frozen=True)
class StageInfo:
    """What a stage says about its units and which prims and time were read."""

    path: str
    meters_per_unit: float
    up_axis: str
    prims: tuple[str, ...]
    time: float | None

    def describe(self) -> str:
        """One line for ``render --explain``."""
        when = "default time" if self.time is None else f"time {self.time:g}"
        return (f"hair: USD stage {self.path}: {len(self.prims)} BasisCurves prim(s) "
                f"({', '.join(self.prims)}) at {when}; metersPerUnit {self.meters_per_unit:g}, "
                f"upAxis {self.up_axis} (reported, not applied: the scene's camera frames "
                "the points in the stage's own units)")


def _open(path: str | os.PathLike[str]) -> Any:
    require("pxr", f"reading the USD file {os.fspath(path)}")
    from pxr import Usd

    p = Path(path)
    if not p.is_file():
        raise HairFileError(f"cannot read USD file {os.fspath(path)!r}: no such file")
    try:
        stage = Usd.Stage.Open(str(p))
    except Exception as e:  # pxr raises Tf.ErrorException, no subclass of ours
        raise HairFileError(f"{os.fspath(path)}: not a readable USD stage: "
                            f"{_tf_message(str(e))}") from None
    if stage is None:
        raise HairFileError(f"{os.fspath(path)}: not a readable USD stage")
    return stage


def _tf_message(text: str) -> str:
    """The first diagnostic of a ``Tf.ErrorException`` without the C++ function and source
    line: ``"/x.usda:2:1: parse error matching … at 'def Nonsense {{{'"``."""
    first = text.strip().split("\n\tError in ")[0]
    detail = first.split(" : '", 1)[-1].rstrip("'\n ")
    detail = re.sub(r"pxrInternal_v\w+?__pxrReserved__\w*?::", "", detail)
    return " ".join(detail.split())[:200]


def _curve_prims(stage: Any, path: str, prim: str | None) -> list[Any]:
    from pxr import UsdGeom

    return _prims(stage, path, prim, UsdGeom.BasisCurves, "BasisCurves")


def _prims(stage: Any, path: str, prim: str | None, schema: Any, kind: str) -> list[Any]:
    """The prim ``prim`` (which must be a ``schema``), or every visible ``default``/``render``
    one of the stage in stage order."""
    from pxr import Sdf, Usd, UsdGeom

    if prim is not None:
        if not Sdf.Path.IsValidPathString(prim) or not prim.startswith("/"):
            raise HairFileError(f"{path}: prim {prim!r} is not an absolute prim path "
                                "(expected e.g. \"/groom/curves\")")
        p = stage.GetPrimAtPath(prim)
        if not p or not p.IsValid():
            raise HairFileError(f"{path}: no prim at {prim}")
        if not p.IsA(schema):
            raise HairFileError(f"{path}: prim {prim} is a {p.GetTypeName() or 'typeless prim'}"
                                f", not a {kind} prim")
        return [p]
    out = []
    it = Usd.PrimRange.Stage(stage, Usd.TraverseInstanceProxies(Usd.PrimDefaultPredicate))
    for p in it:
        if not p.IsA(schema):
            continue
        img = UsdGeom.Imageable(p)
        if img.ComputeVisibility() == UsdGeom.Tokens.invisible:
            continue
        if img.ComputePurpose() not in _DRAWN_PURPOSES:
            continue
        out.append(p)
    if not out:
        raise HairFileError(f"{path}: the stage has no (visible, drawn) {kind} prim")
    return out


def _time_code(time: float | None) -> Any:
    from pxr import Usd

    return Usd.TimeCode.Default() if time is None else Usd.TimeCode(float(time))


def _get(attr: Any, time: float | None) -> Any:
    """``attr``'s value at ``time``; without a time its default value, or where it has only
    time samples, its first sample (``Usd.TimeCode.EarliestTime``)."""
    from pxr import Usd

    if not attr or not attr.HasAuthoredValue():
        return None
    value = attr.Get(_time_code(time))
    if value is None and time is None and attr.GetNumTimeSamples():
        value = attr.Get(Usd.TimeCode.EarliestTime())
    return value


@dataclasses.dataclass
class _Curves:
    """One prim's curves in world space: control points and per-interpolation primvars."""

    name: str
    points: np.ndarray  # (n, 3) float64
    counts: np.ndarray  # (c,) int64
    kind: str  # linear | cubic
    basis: str
    wrap: str
    widths: tuple[np.ndarray, str] | None = None
    color: tuple[np.ndarray, str] | None = None
    opacity: tuple[np.ndarray, str] | None = None


def _segments(c: _Curves) -> np.ndarray:
    """(curves,) int64 segments per curve; raises where a curve has too few points."""
    n = c.counts
    periodic = c.wrap == "periodic"
    if c.kind == "linear":
        need, seg = (2 if periodic else 1), (n if periodic else n - 1)
    elif c.basis == "bezier":
        need = 3 if periodic else 4
        bad = (n % 3 != 0) if periodic else ((n - 4) % 3 != 0)
        if n.size and ((n < need) | bad).any():
            i = int(np.flatnonzero((n < need) | bad)[0])
            rule = "a multiple of 3" if periodic else "4, 7, 10, … (3k + 1, k ≥ 1)"
            raise HairFileError(f"{c.name}: curve {i} has {int(n[i])} points; a {c.wrap} "
                                f"bezier curve needs {rule}")
        seg = n // 3 if periodic else (n - 4) // 3 + 1
    else:
        need = {"periodic": 3, "pinned": 2}.get(c.wrap, 4)
        seg = {"periodic": n, "pinned": n - 1}.get(c.wrap, n - 3)
    if n.size and (n < need).any():
        i = int(np.flatnonzero(n < need)[0])
        raise HairFileError(f"{c.name}: curve {i} has {int(n[i])} points; a {c.wrap} "
                            f"{c.kind} {c.basis if c.kind == 'cubic' else ''} curve needs at "
                            f"least {need}".replace("  ", " "))
    return seg.astype(np.int64)


def _expected(c: _Curves, interp: str, seg: np.ndarray) -> int:
    n_curves, n_points = len(c.counts), len(c.points)
    if interp == "constant":
        return 1
    if interp == "uniform":
        return n_curves
    if interp == "vertex" or c.kind == "linear":
        return n_points
    return int(seg.sum() + (0 if c.wrap == "periodic" else n_curves))  # cubic varying


def _check_primvar(c: _Curves, label: str, pv: tuple[np.ndarray, str] | None,
                   seg: np.ndarray) -> None:
    if pv is None:
        return
    values, interp = pv
    if interp not in ("constant", "uniform", "vertex", "varying"):
        raise HairFileError(f"{c.name}: {label} has interpolation {interp!r}; expected "
                            "constant, uniform, vertex or varying")
    want = _expected(c, interp, seg)
    if len(values) != want:
        raise HairFileError(f"{c.name}: {label} has {len(values)} values; {interp} "
                            f"interpolation on {len(c.counts)} {c.kind} curves of "
                            f"{len(c.points)} points needs {want}")
    if not np.isfinite(values).all():
        i = int(np.flatnonzero(~np.isfinite(values.reshape(len(values), -1)).all(axis=1))[0])
        raise HairFileError(f"{c.name}: {label}[{i}] is not finite: {values[i].tolist()}")


_PRIMVARS = ("widths", "color", "opacity")


def _evaluate(c: _Curves) -> dict[str, Any]:
    """The polyline of every curve: ``points`` (m, 3), ``counts``, and each primvar present
    (``widths``, ``color``, ``opacity``) per polyline point."""
    seg = _segments(c)
    for label, pv in (("widths", c.widths), ("primvars:displayColor", c.color),
                      ("primvars:displayOpacity", c.opacity)):
        _check_primvar(c, label, pv, seg)
    off = np.concatenate([[0], np.cumsum(c.counts)])
    return _linear(c, off) if c.kind == "linear" else _cubic(c, seg, off)


def _linear(c: _Curves, off: np.ndarray) -> dict[str, Any]:
    """Linear curves: the control points (a periodic curve's first again at its end)."""
    n = c.counts
    if c.wrap == "periodic":
        per_curve = n + 1
        curve = np.repeat(np.arange(len(n)), per_curve)
        local = np.arange(int(per_curve.sum())) - np.repeat(off[:-1] + np.arange(len(n)),
                                                             per_curve)
        vidx = off[curve] + np.where(local == n[curve], 0, local)
    else:
        per_curve, vidx = n, np.arange(len(c.points))
        curve = np.repeat(np.arange(len(n)), n)
    out: dict[str, Any] = {"points": c.points[vidx], "counts": per_curve}
    for key in _PRIMVARS:
        pv = getattr(c, key)
        if pv is not None:
            values, interp = pv
            if interp == "constant":
                out[key] = np.repeat(values[:1], len(vidx), axis=0)
            elif interp == "uniform":
                out[key] = values[curve]
            else:  # vertex and varying are both per control point on linear curves
                out[key] = values[vidx]
    return out


def _cubic(c: _Curves, seg: np.ndarray, off: np.ndarray) -> dict[str, Any]:
    """Cubic curves: each segment at t = 0, 1/CUBIC_STEPS, …, then each curve's end (its
    last segment at t = 1, or, periodic, its first at t = 0, closing the loop)."""
    n_curves, steps = len(c.counts), CUBIC_STEPS
    periodic = c.wrap == "periodic"
    pts, pad_off = c.points, off
    pinned = c.wrap == "pinned" and c.basis != "bezier"
    if pinned:
        pts, pad_off = _pin(c.points, off)
    seg_start = np.cumsum(seg) - seg
    seg_curve = np.repeat(np.arange(n_curves), seg)
    seg_local = np.arange(int(seg.sum())) - seg_start[seg_curve]
    k = seg_local[:, None] * _CUBIC_VSTEP[c.basis] + np.arange(4)
    if periodic:
        k %= np.diff(pad_off)[seg_curve][:, None]
    ctrl = pad_off[seg_curve][:, None] + k  # (segments, 4) control point indices
    end_seg = seg_start if periodic else seg_start + seg - 1
    t = np.arange(steps) / steps
    w, w_end = _weights(c.basis, t), _weights(c.basis, np.array([0.0 if periodic else 1.0]))
    ends = np.cumsum(seg * steps)  # where each curve's end point goes in the flat body

    def assemble(body: np.ndarray, end: np.ndarray) -> np.ndarray:
        """(segments, steps, d) body and (curves, d) ends → (m, d), curve by curve."""
        return np.insert(body.reshape(-1, body.shape[-1]), ends, end, axis=0)

    def basis(values: np.ndarray) -> np.ndarray:  # (N, d) per control point
        return assemble(np.matmul(w, values[ctrl]), (w_end @ values[ctrl[end_seg]])[:, 0])

    out: dict[str, Any] = {"points": basis(pts), "counts": seg * steps + 1}
    n_vals = seg + (0 if periodic else 1)  # varying: one value per segment end
    voff = np.cumsum(n_vals) - n_vals
    for key in _PRIMVARS:
        pv = getattr(c, key)
        if pv is None:
            continue
        values, interp = pv
        values = values.astype(np.float64).reshape(len(values), -1)
        if interp == "constant":
            v = np.repeat(values[:1], len(out["points"]), axis=0)
        elif interp == "uniform":
            v = assemble(np.repeat(values[seg_curve][:, None], steps, axis=1), values)
        elif interp == "varying":
            v0 = values[voff[seg_curve] + seg_local][:, None]
            v1 = values[voff[seg_curve] + (seg_local + 1) % n_vals[seg_curve]][:, None]
            tt = t[None, :, None]
            v = assemble((1.0 - tt) * v0 + tt * v1,
                         values[voff] if periodic else values[voff + n_vals - 1])
        else:
            v = basis(_pin(values, off)[0] if pinned else values)
            if key == "widths":  # a catmullRom overshoot below 0 is no width
                v = np.maximum(v, 0.0)
        out[key] = v[:, 0] if pv[0].ndim == 1 else v
    return out


def _pin(values: np.ndarray, off: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each curve's values with a phantom value reflected before its first and after its last
    (P₋₁ = 2P₀ − P₁, Pₙ = 2Pₙ₋₁ − Pₙ₋₂: USD's ``pinned`` wrap), and the new offsets."""
    first, last = off[:-1], off[1:] - 1
    before = 2.0 * values[first] - values[first + 1]
    after = 2.0 * values[last] - values[last - 1]
    counts = np.diff(off) + 2
    new_off = np.concatenate([[0], np.cumsum(counts)])
    out = np.empty((int(new_off[-1]),) + values.shape[1:], dtype=np.float64)
    inner = np.ones(len(out), dtype=bool)
    inner[new_off[:-1]] = False
    inner[new_off[1:] - 1] = False
    out[inner] = values
    out[new_off[:-1]] = before
    out[new_off[1:] - 1] = after
    return out, new_off


def _primvar(prim: Any, name: str, time: float | None, dim: int) -> tuple[np.ndarray,
                                                                           str] | None:
    from pxr import UsdGeom

    pv = UsdGeom.PrimvarsAPI(prim).GetPrimvar(name)
    if not pv or not pv.HasAuthoredValue():
        return None
    value = pv.ComputeFlattened(_time_code(time))
    if value is None and time is None and pv.GetAttr().GetNumTimeSamples():
        from pxr import Usd

        value = pv.ComputeFlattened(Usd.TimeCode.EarliestTime())
    if value is None:
        return None
    a = np.asarray(value, dtype=np.float64).reshape((-1, dim) if dim > 1 else (-1,))
    return a, str(pv.GetInterpolation())


def _read_prim(prim: Any, path: str, time: float | None) -> _Curves:
    from pxr import UsdGeom

    name = f"{path}: {prim.GetPath()}"
    curves = UsdGeom.BasisCurves(prim)
    points = _get(curves.GetPointsAttr(), time)
    counts = _get(curves.GetCurveVertexCountsAttr(), time)
    if points is None or len(points) == 0 or counts is None or len(counts) == 0:
        raise HairFileError(f"{name}: the prim is empty (no points or no curveVertexCounts)")
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    n = np.asarray(counts, dtype=np.int64).reshape(-1)
    if (n < 1).any():
        i = int(np.flatnonzero(n < 1)[0])
        raise HairFileError(f"{name}: curveVertexCounts[{i}] = {int(n[i])}; every curve needs "
                            "at least one point")
    if int(n.sum()) != len(p):
        raise HairFileError(f"{name}: curveVertexCounts sum to {int(n.sum())} but points has "
                            f"{len(p)} entries")
    finite = np.isfinite(p).all(axis=1)
    if not finite.all():
        i = int(np.flatnonzero(~finite)[0])
        raise HairFileError(f"{name}: points[{i}] is not finite: {p[i].tolist()}")
    kind = str(curves.GetTypeAttr().Get())
    basis = str(curves.GetBasisAttr().Get())
    wrap = str(curves.GetWrapAttr().Get())
    if kind not in ("linear", "cubic"):
        raise HairFileError(f"{name}: curve type {kind!r}; expected linear or cubic")
    if wrap not in ("nonperiodic", "periodic", "pinned"):
        raise HairFileError(f"{name}: wrap {wrap!r}; expected nonperiodic, periodic or pinned")
    if kind == "cubic" and basis not in _CUBIC_VSTEP:
        raise HairFileError(f"{name}: cubic basis {basis!r} is not read (bezier, bspline and "
                            "catmullRom are); convert the curves to linear (or one of those "
                            "bases) in the tool that wrote them")
    # world transform: USD matrices act on row vectors, p' = p · M
    m = _world_matrix(prim, time)
    if not np.allclose(m[:, 3], [0.0, 0.0, 0.0, 1.0], rtol=0.0, atol=0.0):
        raise HairFileError(f"{name}: its world transform is projective (last column "
                            f"{m[:, 3].tolist()}); expected an affine transform")
    world = p @ m[:3, :3] + m[3, :3]
    if not np.isfinite(world).all() or np.abs(world).max() > float(np.finfo(np.float32).max):
        raise HairFileError(f"{name}: its points leave the float32 range in world space")
    scale = float(abs(np.linalg.det(m[:3, :3]))) ** (1.0 / 3.0)
    c = _Curves(name, world, n, kind, basis, wrap)
    w = _get(curves.GetWidthsAttr(), time)
    if w is not None and len(w):
        widths = np.asarray(w, dtype=np.float64).reshape(-1)
        if (widths < 0).any():
            i = int(np.flatnonzero(widths < 0)[0])
            raise HairFileError(f"{name}: widths[{i}] = {widths[i]} is negative")
        c.widths = (widths * scale, str(curves.GetWidthsInterpolation()))
    c.color = _primvar(prim, "displayColor", time, 3)
    c.opacity = _primvar(prim, "displayOpacity", time, 1)
    return c


def _world_matrix(prim: Any, time: float | None) -> np.ndarray:
    """(4, 4) float64 local-to-world matrix of ``prim`` (row vectors: p' = p · M). At a time,
    USD's own; at the default time op by op, each op's default value or, where it has only
    time samples, its first one (as :func:`_get` reads attributes)."""
    from pxr import Gf, Usd, UsdGeom

    if time is not None:
        return np.array(UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(
            Usd.TimeCode(float(time))), dtype=np.float64)
    world = Gf.Matrix4d(1.0)
    p = prim
    while p and not p.IsPseudoRoot():
        x = UsdGeom.Xformable(p)
        if x:
            local = Gf.Matrix4d(1.0)
            for op in x.GetOrderedXformOps():  # the last op acts on the point first
                has_default = op.GetAttr().Get(Usd.TimeCode.Default()) is not None
                when = Usd.TimeCode.Default() if has_default else Usd.TimeCode.EarliestTime()
                local = op.GetOpTransform(when) * local
            world = world * local
            if x.GetResetXformStack():
                break
        p = p.GetParent()
    return np.array(world, dtype=np.float64)


def _info_text(stage: Any) -> str:
    text = " ".join(str(stage.GetRootLayer().documentation or "").split())
    data = text.encode("utf-8")[:_INFO_BYTES]
    return data.decode("utf-8", errors="ignore")


def _load(path: str | os.PathLike[str], prim: str | None,
          time: float | None) -> tuple[HairModel, StageInfo]:
    label = os.fspath(path)
    stage = _open(path)  # first: a missing usd-core is one line before any pxr import
    from pxr import UsdGeom

    prims = _curve_prims(stage, label, prim)
    parts = [_evaluate(_read_prim(p, label, time)) for p in prims]
    pts = np.concatenate([q["points"] for q in parts])
    counts = np.concatenate([q["counts"] for q in parts])

    def join(key: str, fill: Any, dim: int) -> np.ndarray | None:
        if all(key not in q for q in parts):
            return None
        return np.concatenate([q[key] if key in q else
                               np.full((len(q["points"]),) + ((dim,) if dim > 1 else ()), fill)
                               for q in parts])

    # a prim without widths: thickness 0, "none of its own" (hair.radius and the taper apply)
    thickness = join("widths", 0.0, 1)
    colors = join("color", DEFAULT_COLOR, 3)
    opacity = join("opacity", 1.0 - DEFAULT_TRANSPARENCY, 1)
    kw: dict[str, Any] = {}
    for p in prims:
        d = p.GetCustomDataByKey(DEFAULT_THICKNESS_KEY)
        if d is not None:
            kw["default_thickness"] = float(d)
            break
    uniform = len(prims) == 1
    if colors is not None and uniform and _interp(prims, "displayColor") == "constant":
        kw["default_color"], colors = tuple(float(x) for x in np.float32(colors[0])), None
    if opacity is not None and uniform and _interp(prims, "displayOpacity") == "constant":
        kw["default_transparency"], opacity = float(np.float32(1.0 - opacity[0])), None
    transparency = None if opacity is None else np.clip(1.0 - opacity, 0.0, None)
    try:
        model = HairModel(points=pts, counts=counts, thickness=thickness,
                          transparency=transparency, colors=colors, info=_info_text(stage), **kw)
    except ArgumentError as e:
        raise HairFileError(f"{label}: {e}") from None
    info = StageInfo(label, float(UsdGeom.GetStageMetersPerUnit(stage)),
                     str(UsdGeom.GetStageUpAxis(stage)), tuple(str(p.GetPath()) for p in prims),
                     time)
    return model, info


def _interp(prims: list[Any], name: str) -> str:
    from pxr import UsdGeom

    return str(UsdGeom.PrimvarsAPI(prims[0]).GetPrimvar(name).GetInterpolation())


def read_usd(path: str | os.PathLike[str], prim: str | None = None,
             time: float | None = None) -> HairModel:
    """The strands of a USD stage's ``BasisCurves`` prims, in world space.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.usd``, ``.usda``, ``.usdc`` or ``.usdz`` file.
    prim : str, optional
        The absolute path of the one ``BasisCurves`` prim to read (the scene's ``hair.prim``);
        by default every visible one whose purpose is ``default`` or ``render``, in stage
        order.
    time : float, optional
        Time code to read time-sampled attributes at (``hair.time``); by default each
        attribute's default value, or where it has only time samples, its first sample.

    Raises
    ------
    MissingDependencyError
        usd-core is not installed (``pip install 'marschner-wgpu[usd]'``).
    HairFileError
        The stage cannot be read, has no curves, or a prim is empty, has counts that do not
        match its points or primvars, non-finite points, or a curve type it cannot take; the
        message names the file and the prim.
    """
    return _load(path, prim, time)[0]


def usd_stage_info(path: str | os.PathLike[str], prim: str | None = None,
                   time: float | None = None) -> StageInfo:
    """The stage's ``metersPerUnit``, up axis, and the prims :func:`read_usd` reads."""
    stage = _open(path)
    from pxr import UsdGeom

    prims = _curve_prims(stage, os.fspath(path), prim)
    return StageInfo(os.fspath(path), float(UsdGeom.GetStageMetersPerUnit(stage)),
                     str(UsdGeom.GetStageUpAxis(stage)), tuple(str(p.GetPath()) for p in prims),
                     time)


def read_usd_mesh(path: str | os.PathLike[str]) -> Any:
    """A USD stage's ``Mesh`` prims as one ``trimesh.Trimesh`` in world space (``head.mesh``):
    ``"head.usda#/head"`` reads that prim, a path without ``#`` every visible one. Polygons
    are split into triangle fans (holes ignored); a ``leftHanded`` prim's winding is reversed.

    Raises
    ------
    HairFileError
        No such stage or prim, no mesh, or a face with fewer than 3 points or an index out of
        range; the message names the prim.
    """
    import trimesh

    file, prim = split_prim_path(path)
    stage = _open(file)
    from pxr import UsdGeom

    label = os.fspath(file)
    verts, tris, base = [], [], 0
    for p in _prims(stage, label, prim, UsdGeom.Mesh, "Mesh"):
        name = f"{label}: {p.GetPath()}"
        mesh = UsdGeom.Mesh(p)
        points = _get(mesh.GetPointsAttr(), None)
        counts = _get(mesh.GetFaceVertexCountsAttr(), None)
        index = _get(mesh.GetFaceVertexIndicesAttr(), None)
        if points is None or counts is None or index is None or not len(counts):
            raise HairFileError(f"{name}: the mesh is empty (no points, faceVertexCounts or "
                                "faceVertexIndices)")
        v = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        n = np.asarray(counts, dtype=np.int64).reshape(-1)
        idx = np.asarray(index, dtype=np.int64).reshape(-1)
        if (n < 3).any() or int(n.sum()) != len(idx):
            raise HairFileError(f"{name}: faceVertexCounts (each ≥ 3, summing to "
                                f"{int(n.sum())}) do not match {len(idx)} faceVertexIndices")
        if idx.size and (idx.min() < 0 or idx.max() >= len(v)):
            raise HairFileError(f"{name}: a faceVertexIndex is outside the {len(v)} points")
        if not np.isfinite(v).all():
            raise HairFileError(f"{name}: the points are not all finite")
        m = _world_matrix(p, None)
        v = v @ m[:3, :3] + m[3, :3]
        start = np.cumsum(n) - n
        face = np.repeat(np.arange(len(n)), n - 2)  # fan: (0, k, k + 1), k = 1 … n − 2
        k = np.arange(len(face)) - np.repeat(np.cumsum(n - 2) - (n - 2), n - 2) + 1
        t = np.stack([idx[start[face]], idx[start[face] + k], idx[start[face] + k + 1]], axis=1)
        if str(mesh.GetOrientationAttr().Get()) == "leftHanded":
            t = t[:, ::-1]
        verts.append(v)
        tris.append(t + base)
        base += len(v)
    return trimesh.Trimesh(vertices=np.concatenate(verts), faces=np.concatenate(tris),
                           process=False)


def write_usd(path: str | os.PathLike[str], model: HairModel) -> None:
    """Write ``model`` as one linear ``BasisCurves`` prim, :data:`USD_PRIM`, at ``path``
    (``.usda`` text, ``.usdc``/``.usd`` binary crate; not ``.usdz``), written atomically.

    ``widths`` (a diameter, vertex interpolation) only where the model has a per-point
    thickness; ``displayColor`` and ``displayOpacity`` (1 − transparency) constant or per
    point as the model holds them; ``model.info`` as the layer's documentation; a
    ``default_thickness`` other than the placeholder 1.0 in the prim's customData
    (:data:`DEFAULT_THICKNESS_KEY`). The stage's
    up axis is Y (every bundled asset is +y up) and ``metersPerUnit`` is left unset.

    Raises
    ------
    ArgumentError
        The model has no strands, or the suffix is not a writable USD one.
    MissingDependencyError
        usd-core is not installed.
    """
    if model.n_strands == 0:
        raise ArgumentError("write_usd(): a USD hair file needs at least one strand")
    out = Path(path)
    suffix = out.suffix.lower()
    if suffix not in (".usd", ".usda", ".usdc"):
        raise ArgumentError(f"write_usd(): {os.fspath(path)!r}: expected a .usda, .usdc or "
                            ".usd path (a .usdz package is not written)")
    require("pxr", f"writing the USD file {os.fspath(path)}")
    from pxr import Sdf, Usd, UsdGeom, Vt

    from marschner_wgpu.files import atomic_write

    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    stage.GetRootLayer().documentation = model.info
    curves = UsdGeom.BasisCurves.Define(stage, USD_PRIM)
    stage.SetDefaultPrim(curves.GetPrim())
    if model.default_thickness != DEFAULT_THICKNESS:
        curves.GetPrim().SetCustomDataByKey(DEFAULT_THICKNESS_KEY, float(model.default_thickness))
    curves.CreateTypeAttr(UsdGeom.Tokens.linear)
    curves.CreateWrapAttr(UsdGeom.Tokens.nonperiodic)
    curves.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(model.points)))
    curves.CreateCurveVertexCountsAttr(Vt.IntArray.FromNumpy(model.counts.astype(np.int32)))
    if model.thickness is not None:
        curves.CreateWidthsAttr(Vt.FloatArray.FromNumpy(model.thickness))
        curves.SetWidthsInterpolation(UsdGeom.Tokens.vertex)
    api = UsdGeom.PrimvarsAPI(curves.GetPrim())
    if model.colors is not None or model.default_color != DEFAULT_COLOR:
        per_point = model.colors is not None
        pv = api.CreatePrimvar("displayColor", Sdf.ValueTypeNames.Color3fArray,
                               UsdGeom.Tokens.vertex if per_point else UsdGeom.Tokens.constant)
        values = model.colors if per_point else np.float32([model.default_color])
        pv.Set(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(values)))
    if model.transparency is not None or model.default_transparency != DEFAULT_TRANSPARENCY:
        per_point = model.transparency is not None
        pv = api.CreatePrimvar("displayOpacity", Sdf.ValueTypeNames.FloatArray,
                               UsdGeom.Tokens.vertex if per_point else UsdGeom.Tokens.constant)
        t = model.transparency if per_point else np.float64([model.default_transparency])
        pv.Set(Vt.FloatArray.FromNumpy((1.0 - t.astype(np.float64)).astype(np.float32)))
    with atomic_write(out) as tmp:  # its name keeps the suffix, which picks the format
        if not stage.GetRootLayer().Export(str(tmp)):
            raise OSError(f"usd-core could not write {os.fspath(path)}")


register_format(USD_SUFFIXES, read_usd, write_usd)
