"""Hair shadows against a CPU ray cast of the same strands (issue 23's diagnostic): prints a table.

    .venv/bin/python scripts/shadow_raycast.py [--points 100000] [--size 256] [--set K=V ...]

The bundled default scene, hair only (bench pathtrace's forced settings: head off, black
background, no ambient), at ``--size``², the strands our renderer draws (its level of detail).
``--points`` points are taken uniformly along the strands; the eye sees a point when the ray
from the eye to it meets no other strand's tube (a 2D test in the camera's projective plane).
For each light and each visible point, the ray toward the light is tested against every
other strand's tube in light space (orthographic: a 2D distance test and a depth test), from
the strand's axis and from the fibre's surface point that faces the camera (where a path
tracer shades). Per 4×4 tile of the subject (our unshadowed image's lit box), weighted by
Kajiya–Kay's sin(T, L):

- ``axis``, ``surface``: the ray cast's lit fraction from the axis and from the surface;
- ``ours``: our renderer's shadowed / unshadowed Kajiya–Kay image over the tile (the same
  scene, that light alone, deep maps on and off), its camera pass and all.

docs/shadows.md ("Plane placement", "Filtering the transmittance") reads these figures;
Mitsuba's own ratios come from ``marschner-wgpu bench pathtrace``. The ray cast is NumPy
(``TubeIndex``, tested in tests/bench/test_shadow_raycast.py).
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

#: Grid cells of the 2D tube index, in units of the plane the tubes are projected on.
CAMERA_CELL = 0.004
LIGHT_CELL = 0.02


class TubeIndex:
    """Segments projected to 2D (``a``, ``b``: (M, 2)), with their depths at both ends, radii
    in the same 2D units and strand ids, binned by their bounding boxes into square cells."""

    def __init__(self, a, b, za, zb, radius, strand, cell):
        self.a, self.b = np.asarray(a, float), np.asarray(b, float)
        self.za, self.zb = np.asarray(za, float), np.asarray(zb, float)
        self.r, self.sid, self.cell = np.asarray(radius, float), np.asarray(strand), cell
        lo = np.minimum(self.a, self.b) - self.r[:, None]
        hi = np.maximum(self.a, self.b) + self.r[:, None]
        self.origin = lo.min(axis=0) - cell
        i0 = np.floor((lo - self.origin) / cell).astype(np.int64)
        i1 = np.floor((hi - self.origin) / cell).astype(np.int64)
        self.nx, self.ny = int(i1[:, 0].max()) + 2, int(i1[:, 1].max()) + 2
        wx, wy = i1[:, 0] - i0[:, 0] + 1, i1[:, 1] - i0[:, 1] + 1
        count = wx * wy
        seg = np.repeat(np.arange(len(self.a)), count)
        k = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
        cells = (i0[seg, 0] + k % wx[seg]) * self.ny + i0[seg, 1] + k // wx[seg]
        order = np.argsort(cells, kind="stable")
        self.segments = seg[order]
        self.start = np.searchsorted(cells[order], np.arange(self.nx * self.ny + 1))

    def blocked(self, q, zq, strand, chunk: int = 4000) -> np.ndarray:
        """(N,) bool: a tube of another strand covers 2D point q (N, 2) nearer than zq."""
        q, zq = np.asarray(q, float), np.asarray(zq, float)
        out = np.zeros(len(q), dtype=bool)
        for s0 in range(0, len(q), chunk):
            qq = q[s0:s0 + chunk]
            ci = np.floor((qq - self.origin) / self.cell).astype(np.int64)
            ok = (ci >= 0).all(axis=1) & (ci[:, 0] < self.nx) & (ci[:, 1] < self.ny)
            c = np.where(ok, ci[:, 0] * self.ny + ci[:, 1], 0)
            n = np.where(ok, self.start[c + 1] - self.start[c], 0)
            qi = np.repeat(np.arange(len(qq)), n)
            k = np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)
            sg = self.segments[self.start[c[qi]] + k]
            d = self.b[sg] - self.a[sg]
            t = np.clip(((qq[qi] - self.a[sg]) * d).sum(1) / np.maximum((d * d).sum(1), 1e-30),
                        0.0, 1.0)
            dist2 = ((qq[qi] - self.a[sg] - t[:, None] * d) ** 2).sum(1)
            z = self.za[sg] + t * (self.zb[sg] - self.za[sg])
            hit = ((dist2 < self.r[sg] ** 2) & (z < zq[s0 + qi] - 1e-5)
                   & (self.sid[sg] != np.asarray(strand)[s0 + qi]))
            out[s0 + np.unique(qi[hit])] = True
        return out


def _segments(model):
    from marschner_wgpu.pathtrace.mitsuba_scene import strand_radii

    p = model.points.astype(np.float64)
    r = strand_radii(model, None)
    last = np.zeros(len(p), dtype=bool)
    last[model.offsets[1:] - 1] = True
    i = np.nonzero(~last)[0]
    return p[i], p[i + 1], 0.5 * (r[i] + r[i + 1]), model.strand_ids()[i]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--points", type=int, default=100_000)
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE")
    args = ap.parse_args(argv)

    from marschner_wgpu import Renderer
    from marschner_wgpu.bench.pathtrace import forced
    from marschner_wgpu.pathtrace.mitsuba_scene import drawn_model
    from marschner_wgpu.plan.shadows import light_frame
    from marschner_wgpu.scene import default_scene_path, load_scene

    scene = load_scene(default_scene_path(), overrides=[
        f"render.width={args.size}", f"render.height={args.size}", *forced(False), *args.set])
    model = drawn_model(scene)
    a, b, rad, sid = _segments(model)
    rng = np.random.default_rng(1)
    length = np.linalg.norm(b - a, axis=1)
    pick = rng.choice(len(a), args.points, p=length / length.sum())
    t = rng.random(args.points)
    q = a[pick] + t[:, None] * (b[pick] - a[pick])
    tangent = (b - a)[pick] / np.maximum(length[pick], 1e-30)[:, None]
    qsid, qr = sid[pick], rad[pick]

    cam = scene.camera
    eye = np.asarray(cam.eye, float)
    fwd = np.asarray(cam.target, float) - eye
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, np.asarray(cam.up, float))
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)

    def project(x):
        d = x - eye
        z = d @ fwd
        return np.stack([d @ right / z, d @ up / z], axis=1), z

    (a2, za), (b2, zb), (q2, zq) = project(a), project(b), project(q)
    seen = ~TubeIndex(a2, b2, za, zb, rad / np.minimum(za, zb), sid, CAMERA_CELL).blocked(
        q2, zq, qsid)
    half = math.tan(math.radians(cam.fov_deg) / 2)
    px = (q2[:, 0] / half * 0.5 + 0.5) * args.size
    py = (0.5 - 0.5 * q2[:, 1] / half) * args.size
    view = eye - q
    view -= (view * tangent).sum(1)[:, None] * tangent
    view /= np.maximum(np.linalg.norm(view, axis=1), 1e-30)[:, None]
    surface = q + 0.999 * qr[:, None] * view
    print(f"{args.points} points, {seen.sum()} seen by the eye ({model.n_strands} strands)")

    renderer = Renderer()
    kk = ["render.shading=kajiya-kay", "effects.diffuse=true", "effects.multiple_scattering='none'"]
    lo, hi = model.points.min(axis=0), model.points.max(axis=0)
    d = scene.to_dict()
    for li, light in enumerate(scene.lights):
        one = dict(d, lights=[d["lights"][li]])
        lum = [renderer.render_hair(model, load_scene(one, overrides=[
                   *kk, f"effects.shadows='{mode}'"])).hdr[..., :3]
               @ np.array([0.2126, 0.7152, 0.0722]) for mode in ("none", "deep")]
        ys, xs = np.nonzero(lum[0] > 0)
        ey = np.linspace(ys.min(), ys.max() + 1, 5).astype(int)
        ex = np.linspace(xs.min(), xs.max() + 1, 5).astype(int)
        frame = light_frame(light.to_light(), lo, hi)

        def lproj(x, fr=frame):
            return np.stack([x @ fr.right, x @ fr.up], axis=1), x @ fr.forward

        (la, lza), (lb, lzb) = lproj(a), lproj(b)
        index = TubeIndex(la, lb, lza, lzb, rad, sid, LIGHT_CELL)
        ts = {}
        for name, pts in (("axis", q[seen]), ("surface", surface[seen])):
            p2, pz = lproj(pts)
            ts[name] = 1.0 - index.blocked(p2, pz, qsid[seen])
        to_light = np.asarray(light.to_light(), float)
        to_light /= np.linalg.norm(to_light)
        w = np.sqrt(np.maximum(1.0 - (tangent[seen] @ to_light) ** 2, 0.0))
        ti = np.clip(np.searchsorted(ey, py[seen], side="right") - 1, 0, 3)
        tj = np.clip(np.searchsorted(ex, px[seen], side="right") - 1, 0, 3)
        print(f"\nlight {li} (direction {list(light.direction)}): tiles axis / surface / ours "
              "(points)")
        for i in range(4):
            cells = []
            for j in range(4):
                k = (ti == i) & (tj == j)
                box = (slice(ey[i], ey[i + 1]), slice(ex[j], ex[j + 1]))
                ours = lum[1][box].sum() / max(lum[0][box].sum(), 1e-30)
                if w[k].sum() <= 0:
                    cells.append(f"   .    .  {ours:4.2f} (  0)")
                    continue
                ax, su = (float(np.sum(w[k] * ts[n][k]) / w[k].sum()) for n in ("axis", "surface"))
                cells.append(f"{ax:4.2f} {su:4.2f} {ours:4.2f} ({k.sum():3d})")
            print("  " + " | ".join(cells))
    return 0


if __name__ == "__main__":
    sys.exit(main())
