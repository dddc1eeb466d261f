"""A scene as a Mitsuba 3 scene: an XML file plus a curve file, written without Mitsuba.

What each part of a :class:`~marschner_wgpu.scene.Scene` becomes (``docs/reference.md``):

- **camera** → ``perspective`` sensor, ``to_world`` = look-at(eye, target, up), ``fov`` =
  ``fov_deg`` with ``fov_axis = "y"`` (our field of view is vertical); the image rows run top
  to bottom in both (checked: a sphere off-centre lands on the same pixel).
- **film** → ``hdrfilm`` of ``render.width × render.height``, RGBA, box filter (one pixel,
  like our resolved MSAA), an ``independent`` sampler of ``spp`` samples.
- **lights** → a directional light becomes ``directional`` with ``irradiance`` = intensity ·
  colour and ``direction`` = −(toward the light); a point light becomes ``point`` with
  ``intensity`` = intensity · colour (radiant intensity: E = I/d² in both).
- **hair** → one ``bsplinecurve`` shape with the ``hair`` BSDF of :mod:`.material`. Each
  strand's polyline points are the B-spline's control points, plus one point extrapolated at
  each end (2p₀ − p₁, 2pₙ − pₙ₋₁) so that the uniform cubic B-spline starts at the root and
  ends at the tip (it does not reach its end control points otherwise). Interior points are
  approximated, not interpolated: the curve is the polyline smoothed, a deviation far below a
  pixel for the generator's and the bundled files' point spacing. Consecutive duplicate points
  and undrawable strands (``HairModel.drawable``) are dropped, as our renderer drops them.
- **strand radius** (:func:`strand_radii`): the model's own radii,
  :meth:`HairModel.point_radius <marschner_wgpu.hair.HairModel.point_radius>` (per-point
  thickness / 2, else the uniform radius — the scene's ``hair.radius`` — with the tip taper),
  so both renderers see the same strands; ``radius=`` forces one constant. Our renderer
  draws every strand one pixel wide whatever its radius, so coverage differs: compare
  coverage-normalised radiance (:func:`marschner_wgpu.pathtrace.compare.strand_coverage`),
  not raw pixel means, on sub-pixel hair.
- **head** (when ``head.enabled``) → ``obj`` shape, two-sided ``diffuse`` with reflectance
  ``head.color`` (ours is Lambert, albedo/π, lit the same way; its ambient term has no
  counterpart).
- **background** → not a light: the film's alpha composites ``render.background`` behind the
  render afterwards (:func:`marschner_wgpu.pathtrace.render.reference_render`), as our clear
  colour is drawn behind the hair without lighting it.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any
from xml.sax.saxutils import quoteattr

import numpy as np

from marschner_wgpu.errors import ArgumentError
from marschner_wgpu.hair.model import DEFAULT_RADIUS, HairModel
from marschner_wgpu.pathtrace.material import DEFAULT_AZIMUTHAL_ROUGHNESS, hair_bsdf

if TYPE_CHECKING:
    from marschner_wgpu.scene import Scene

__all__ = [
    "DEFAULT_MAX_DEPTH",
    "DEFAULT_RADIUS",
    "SINGLE_SCATTERING",
    "curve_control_points",
    "drawn_model",
    "scene_xml",
    "strand_radii",
    "write_curves",
    "write_mitsuba_scene",
]

#: Mitsuba ``path`` ``max_depth`` of the full multiple-scattering reference.
DEFAULT_MAX_DEPTH = 32
#: ``max_depth`` of single scattering: the camera ray's first hit lit directly (with shadows).
SINGLE_SCATTERING = 2


def drawn_model(scene: Scene) -> HairModel:
    """The hair our renderer draws for ``scene`` (``Renderer.load_hair``): the strands of its
    level of detail (``plan.drawn.lod_hair_model``: ``strands / level`` strands ``level`` × as
    wide), so that Mitsuba gets the same strands with the same per-point radii."""
    from marschner_wgpu.plan.drawn import lod_hair_model

    return lod_hair_model(scene, scene.hair_model)[0]


def strand_radii(model: HairModel, radius: float | None = None) -> np.ndarray:
    """(N,) float64 radius per point of ``model``.

    ``radius`` given: that constant. Else ``model.point_radius()``: the radii our renderer
    draws (:data:`DEFAULT_RADIUS`, re-exported from :mod:`marschner_wgpu.hair.model`, is the
    uniform radius of a model without a size of its own).
    """
    if radius is not None:
        if not (math.isfinite(radius) and radius > 0):
            raise ArgumentError(f"strand radius must be a positive number, got {radius!r}")
        return np.full(model.n_points, float(radius))
    return model.point_radius().astype(np.float64)


def _control_point_rows(model: HairModel, radii: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every drawable strand's control points ``x y z r`` as one (M, 4) array, and the number
    of rows of each strand (:func:`curve_control_points`, without a Python loop per strand)."""
    pts = model.points.astype(np.float64)
    radii = np.asarray(radii, dtype=np.float64)
    off = np.asarray(model.offsets)
    counts = np.diff(off)
    keep = np.ones(len(pts), dtype=bool)  # a point equal to the one before it is dropped
    keep[1:] = np.any(pts[1:] != pts[:-1], axis=1)
    keep[off[:-1][counts > 0]] = True     # ... but never a strand's root
    strand = np.repeat(np.arange(len(counts)), counts)[keep]
    kept = np.bincount(strand, minlength=len(counts))
    drawable = (kept >= 2)[strand]        # fewer than two points: undrawable
    q, r = pts[keep][drawable], radii[keep][drawable]
    c = kept[kept >= 2]
    first = np.cumsum(c) - c
    last = first + c - 1
    rows = c + 2
    row0 = np.cumsum(rows) - rows
    out = np.empty((int(rows.sum()), 4))
    inner = np.ones(len(out), dtype=bool)
    inner[row0] = inner[row0 + rows - 1] = False
    out[inner, :3], out[inner, 3] = q, r
    out[row0, :3], out[row0, 3] = 2 * q[first] - q[first + 1], r[first]
    out[row0 + rows - 1, :3], out[row0 + rows - 1, 3] = 2 * q[last] - q[last - 1], r[last]
    return out, rows


def curve_control_points(model: HairModel, radii: np.ndarray) -> list[np.ndarray]:
    """Per drawable strand, its (k + 2, 4) B-spline control points ``x y z r``: the polyline
    without consecutive duplicates, one point extrapolated before the root and one after the
    tip."""
    out, rows = _control_point_rows(model, radii)
    return np.split(out, np.cumsum(rows)[:-1]) if len(rows) else []


def write_curves(model: HairModel, path: str | os.PathLike[str],
                 radius: float | None = None) -> int:
    """Write ``model`` as a Mitsuba curve file (``x y z r`` per line, ``%.9g``, a blank line
    between strands); return the number of strands written.

    The text is formatted in one ``%`` operation (what ``np.savetxt`` does row by row, 3–4×
    slower on the default scene's million control points)."""
    out, rows = _control_point_rows(model, strand_radii(model, radius))
    line = "%.9g %.9g %.9g %.9g\n"
    with open(path, "w", encoding="ascii") as fh:
        fh.write("\n".join(line * int(k) for k in rows) % tuple(out.ravel().tolist()))
    return len(rows)


def _v(values: Sequence[float]) -> str:
    return quoteattr(", ".join(f"{float(x) + 0.0:.9g}" for x in values))  # + 0.0: no "-0"


def _props(props: dict[str, tuple[str, Any]], indent: str) -> list[str]:
    lines = []
    for name, (tag, value) in props.items():
        text = _v(value) if isinstance(value, (tuple, list)) else quoteattr(
            f"{value:.9g}" if isinstance(value, float) else str(value))
        lines.append(f"{indent}<{tag} name={quoteattr(name)} value={text}/>")
    return lines


def scene_xml(scene: Scene, curves_file: str | None, *, spp: int, max_depth: int,
              seed: int = 0, width: int | None = None, height: int | None = None,
              azimuthal_roughness: float = DEFAULT_AZIMUTHAL_ROUGHNESS,
              integrator: str = "path") -> str:
    """The Mitsuba 3 XML of ``scene`` (``curves_file``: the hair's curve file, or None for no
    hair). ``integrator`` "path" (``max_depth``, shadows) or "mw_single_unshadowed" (the
    worker's own: direct light at the first hit without shadow rays)."""
    cam, rs = scene.camera, scene.render
    w, h = width or rs.width, height or rs.height
    out = ['<scene version="3.0.0">']
    if integrator == "path":
        out += ['  <integrator type="path">',
                f'    <integer name="max_depth" value="{int(max_depth)}"/>',
                "  </integrator>"]
    else:
        out.append(f"  <integrator type={quoteattr(integrator)}/>")
    out += [
        '  <sensor type="perspective">',
        f'    <float name="fov" value="{cam.fov_deg:.9g}"/>',
        '    <string name="fov_axis" value="y"/>',
        '    <transform name="to_world">',
        f"      <lookat origin={_v(cam.eye)} target={_v(cam.target)} up={_v(cam.up)}/>",
        "    </transform>",
        '    <sampler type="independent">',
        f'      <integer name="sample_count" value="{int(spp)}"/>',
        f'      <integer name="seed" value="{int(seed)}"/>',
        "    </sampler>",
        '    <film type="hdrfilm">',
        f'      <integer name="width" value="{int(w)}"/>',
        f'      <integer name="height" value="{int(h)}"/>',
        '      <string name="pixel_format" value="rgba"/>',
        '      <rfilter type="box"/>',
        "    </film>",
        "  </sensor>",
    ]
    for light in scene.lights:
        power = [light.intensity * c for c in light.color]
        if light.type == "directional":
            d = np.asarray(light.direction, dtype=np.float64)
            d = -d / np.linalg.norm(d)
            out += ['  <emitter type="directional">',
                    f'    <vector name="direction" value={_v(d)}/>',
                    f'    <rgb name="irradiance" value={_v(power)}/>',
                    "  </emitter>"]
        else:
            out += ['  <emitter type="point">',
                    f'    <point name="position" value={_v(light.position)}/>',
                    f'    <rgb name="intensity" value={_v(power)}/>',
                    "  </emitter>"]
    if curves_file is not None:
        bsdf = hair_bsdf(scene.material.params, azimuthal_roughness=azimuthal_roughness)
        out += ['  <shape type="bsplinecurve">',
                f'    <string name="filename" value={quoteattr(str(curves_file))}/>',
                '    <bsdf type="hair">', *_props(bsdf, "      "), "    </bsdf>",
                "  </shape>"]
    if scene.head.enabled:
        out += ['  <shape type="obj">',
                f'    <string name="filename" value={quoteattr(str(scene.head.mesh))}/>',
                '    <bsdf type="twosided">',
                '      <bsdf type="diffuse">',
                f'        <rgb name="reflectance" value={_v(scene.head.color)}/>',
                "      </bsdf>",
                "    </bsdf>",
                "  </shape>"]
    out.append("</scene>")
    return "\n".join(out) + "\n"


def write_mitsuba_scene(scene: Scene, folder: str | os.PathLike[str], *,
                        model: HairModel | None = None, spp: int = 16,
                        max_depth: int = DEFAULT_MAX_DEPTH, seed: int = 0,
                        radius: float | None = None, width: int | None = None,
                        height: int | None = None,
                        azimuthal_roughness: float = DEFAULT_AZIMUTHAL_ROUGHNESS,
                        integrator: str = "path") -> Path:
    """Write ``scene.xml`` and ``hair.txt`` (the curves) into ``folder``; return the XML's path.

    ``model`` defaults to :func:`drawn_model` (what our renderer draws); the XML names the curve file by its absolute
    path, so ``mitsuba scene.xml`` renders it from anywhere.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise ArgumentError(f"folder {str(folder)!r} does not exist")
    model = drawn_model(scene) if model is None else model
    curves = folder / "hair.txt"
    n = write_curves(model, curves, radius) if model.n_strands else 0
    xml = scene_xml(scene, str(curves.resolve()) if n else None, spp=spp, max_depth=max_depth,
                    seed=seed, width=width, height=height,
                    azimuthal_roughness=azimuthal_roughness, integrator=integrator)
    path = folder / "scene.xml"
    path.write_text(xml, encoding="utf-8")
    return path
