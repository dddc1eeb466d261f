"""A float64 CPU image of a sheet of straight strands: the reference that the accuracy
benchmark's ``strand`` scene (``bench accuracy``, ``docs/accuracy.md``) measures renders
against.

The sheet (:func:`strand_sheet`) is one straight strand along +x at z = 0 through the centre of
each pixel row, seen by a camera on +z looking at the origin (no roll). A 1-pixel line whose
screen row passes through the pixel centres covers exactly that row, so every covered pixel's
world point is the camera ray through its centre meeting the plane z = 0, its tangent is +x,
and :func:`cpu_strand_image` can shade the same fragments as the hair pass does, in float64
with :mod:`marschner_wgpu.model.reference`, and tone-map them as ``tonemap.wgsl`` does.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from marschner_wgpu.hair import HairModel
from marschner_wgpu.model import dual
from marschner_wgpu.model import reference as ref

if TYPE_CHECKING:
    from marschner_wgpu.scene import Scene

__all__ = ["STRAND_E", "STRAND_HALF", "STRAND_L", "STRAND_RADIUS", "cpu_strand_image",
           "srgb_encode", "strand_sheet"]

#: Light of the strand scene (toward the light: above, a little behind and to the side, so
#: that R, TT and TRT all reach the camera) and its irradiance.
STRAND_L = (0.3 / math.sqrt(1.34), 1.0 / math.sqrt(1.34), -0.5 / math.sqrt(1.34))
STRAND_E = 2.0
#: The strands span x ∈ [−STRAND_HALF, STRAND_HALF] at z = 0.
STRAND_HALF = 0.7
#: Points per strand (28 segments of 0.05).
STRAND_POINTS = 29
#: Radius of the sheet's strands (scene units, no tip taper): far wider than a pixel at the
#: strand scene's camera, so a strand drawn with ``render.primitive = "line"`` covers each
#: pixel of its row whole (coverage capped at 1, ``docs/coverage.md``) and the pixel holds
#: exactly the fragment :func:`cpu_strand_image` shades. A model without a thickness would
#: get the physical ``hair.model.DEFAULT_RADIUS`` and cover a few % of each pixel.
STRAND_RADIUS = 0.25


def strand_sheet(scene: Scene) -> tuple[HairModel, np.ndarray]:
    """Straight strands along +x at z = 0, one through the centre of each pixel row of
    ``scene``'s camera (eye on +z looking at the origin, no roll).

    Returns
    -------
    model : HairModel
        ``render.height`` strands of :data:`STRAND_POINTS` points over ±:data:`STRAND_HALF`,
        radius :data:`STRAND_RADIUS`, no taper.
    ys : ndarray, (render.height,)
        World y of each row's strand: (1 − 2(row + ½)/H)·d/f, d = |eye − target|,
        f = 1/tan(fov/2).
    """
    cam, r = scene.camera, scene.render
    f = 1.0 / math.tan(math.radians(cam.fov_deg) / 2)
    dist = float(np.linalg.norm(np.asarray(cam.eye) - np.asarray(cam.target)))
    rows = np.arange(r.height)
    ys = (1.0 - 2.0 * (rows + 0.5) / r.height) * dist / f
    x = np.linspace(-STRAND_HALF, STRAND_HALF, STRAND_POINTS)
    pts = np.concatenate([np.stack([x, np.full_like(x, y), np.zeros_like(x)], axis=1)
                          for y in ys])
    return HairModel(points=pts, counts=np.full(len(ys), len(x)),
                     default_thickness=2.0 * STRAND_RADIUS, taper=0.0), ys


def srgb_encode(x: Any) -> np.ndarray:
    """sRGB encoding of linear x clipped to [0, 1] (IEC 61966-2-1): 12.92·x up to 0.0031308,
    1.055·x^(1/2.4) − 0.055 above. Twin of ``mw_srgb_encode`` (``tonemap.wgsl``).

    >>> srgb_encode([-1.0, 0.002, 0.5, 2.0]).round(6).tolist()
    [0.0, 0.02584, 0.735357, 1.0]
    """
    x = np.clip(np.asarray(x, dtype=np.float64), 0.0, 1.0)
    lo = 12.92 * x
    hi = 1.055 * np.power(np.maximum(x, 0.0031308), 1.0 / 2.4) - 0.055
    return np.where(x <= 0.0031308, lo, hi)


def cpu_strand_image(scene: Scene, covered: np.ndarray) -> np.ndarray:
    """float64 CPU shading of the strand sheet: (H, W, 3) sRGB in [0, 1], quantised to 8 bits
    as the tonemap pass does.

    At each ``covered`` pixel (an (H, W) bool mask, e.g. where the render's HDR is non-zero):
    world point p = the ray through the pixel centre at z = 0, T = +x,
    V = (eye − p)/|eye − p|, L and E from the scene's single directional light,
    (sin θ_i, sin θ_r, cos φ, cos θ_d) from :func:`reference.hair_angles`,
    L_o = S(θ_i, θ_r, φ)·E·cos θ_i + k_d·cos θ_i·diffuse_color·E + L_env (white hair, the
    [CS] diffuse filler and the environment term as ``bind_hair.wgsl``), S from
    :func:`reference.scattering` (all three lobes), replaced by ``dual.dual_response`` at n = 0
    with ``effects.multiple_scattering = "dual"``, L_env = ``dual.dual_environment`` at n = 0.
    ``scene.effects`` switches the terms: S when ``lobes`` is not empty, the diffuse and
    ambient terms when ``diffuse`` and ``ambient`` are on. Then sRGB(2^EV · L_o); elsewhere
    the background colour.

    Raises
    ------
    ValueError
        The scene has other than one directional light.
    """
    cam, r, m = scene.camera, scene.render, scene.material
    if len(scene.lights) != 1 or scene.lights[0].type != "directional":
        kinds = [light.type for light in scene.lights]
        raise ValueError(f"cpu_strand_image expects one directional light, got {kinds}")
    light = scene.lights[0]
    h, w = covered.shape
    f = 1.0 / math.tan(math.radians(cam.fov_deg) / 2)
    eye = np.asarray(cam.eye, dtype=np.float64)
    dist = float(np.linalg.norm(eye - np.asarray(cam.target)))
    rr, cc = np.nonzero(covered)
    xw = (2.0 * (cc + 0.5) / w - 1.0) * dist / f * (w / h)
    yw = (1.0 - 2.0 * (rr + 0.5) / h) * dist / f
    p = np.stack([xw, yw, np.zeros_like(xw)], axis=1)
    V = eye - p
    V /= np.linalg.norm(V, axis=1, keepdims=True)
    L = np.broadcast_to(np.asarray(light.to_light(), dtype=np.float64), V.shape)
    T = np.broadcast_to(np.array([1.0, 0.0, 0.0]), V.shape)
    E = np.asarray(light.color, dtype=np.float64) * light.intensity
    ang = ref.hair_angles(L, V, T)
    cos_i = ref.safe_sqrt(1.0 - ang[:, 0] ** 2)
    out = np.zeros((len(p), 3))
    fx = scene.effects
    ti, tr = ref.safe_asin(ang[:, 0]), ref.safe_asin(ang[:, 1])
    table = dual.dual_table(m.params) if (fx.multiple_scattering == "dual" or
                                          fx.ambient) else None
    if fx.lobes:
        s = ref.scattering(ti, tr, ref.safe_acos(ang[:, 2]), m.params)
        if fx.multiple_scattering == "dual":  # unshadowed: n = 0
            s = dual.dual_response(ang[:, 0], ang[:, 1], ang[:, 3], np.zeros(len(p)), s,
                                   dual.dual_rows_at(table, ti, dual.ROWS_AT_THETA_I),
                                   dual.dual_rows_at(table, 0.5 * (tr - ti),
                                                     dual.ROWS_AT_THETA_D), m.params)
        out += s * E * cos_i[:, None]
    if fx.diffuse:
        out += m.diffuse_strength * cos_i[:, None] * np.asarray(m.diffuse_color) * E
    if fx.ambient:  # the environment term, unshadowed (n = 0)
        rows = dual.dual_rows_at(table, tr, ("a_f", "a_b", "A_b"))
        out += dual.dual_environment(m.ambient_color, rows["a_f"], rows["a_b"], rows["A_b"],
                                     np.zeros(len(p)))
    img = np.empty((h, w, 3))
    img[...] = np.asarray(r.background, dtype=np.float64)
    img[rr, cc] = out
    return np.round(srgb_encode(img * r.exposure_scale) * 255.0) / 255.0
