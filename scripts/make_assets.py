"""Generate the bundled assets: a simple head mesh and three hair models on its scalp.

Writes, relative to the repository root:

- ``assets/head/head.obj``: an icosphere (3 subdivisions, 1280 faces) projected radially onto
  an implicit head (cranium, jaw, nose and neck ellipsoids/cylinder, smooth union). Radius
  ≈ 1, centred at the origin, +y up, face toward +z.
- ``assets/hair/straight_2k.hair``, ``wavy_2k.hair`` (``DEFAULT_HAIR``, the bundled example
  file): 2000 strands × 32 points;
  ``curly_1k.hair``: 1000 strands × 64 points (a helix needs more points per turn).

Everything is seeded, so rerunning the script reproduces the files byte for byte.

Usage: ``python scripts/make_assets.py [--out ASSETS_DIR]``
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

import numpy as np
import trimesh

from marschner_wgpu.hair import (
    HEAD_SCALP_CONE,
    generate_hair,
    vertex_normals,
    write_hair,
)

ROOT = Path(__file__).resolve().parent.parent

#: (file name, style, strands, segments, seed). wavy_2k is DEFAULT_HAIR: the same model as
#: ``generate_hair(2000, "wavy", scalp="head", seed=0)``.
HAIR_ASSETS = (
    ("straight_2k.hair", "straight", 2000, 31, 0),
    ("wavy_2k.hair", "wavy", 2000, 31, 0),
    ("curly_1k.hair", "curly", 1000, 63, 0),
)


def _ellipsoid(p: np.ndarray, centre: tuple[float, ...], radii: tuple[float, ...]) -> np.ndarray:
    """Approximate signed distance to an ellipsoid (exact sign, distance scaled by min radius)."""
    q = (p - np.asarray(centre)) / np.asarray(radii)
    return (np.sqrt(np.einsum("...i,...i->...", q, q)) - 1.0) * min(radii)


def _capped_cylinder(p: np.ndarray, x: float, z: float, r: float, y0: float, y1: float):
    """Signed distance to a vertical cylinder of radius r between heights y0 < y1."""
    dxz = np.hypot(p[..., 0] - x, p[..., 2] - z) - r
    dy = np.maximum(y0 - p[..., 1], p[..., 1] - y1)
    outside = np.hypot(np.maximum(dxz, 0.0), np.maximum(dy, 0.0))
    return outside + np.minimum(np.maximum(dxz, dy), 0.0)


def _smin(a: np.ndarray, b: np.ndarray, k: float) -> np.ndarray:
    """Polynomial smooth minimum (Quilez): blends surfaces within distance k."""
    h = np.clip(0.5 + 0.5 * (b - a) / k, 0.0, 1.0)
    return b + (a - b) * h - k * h * (1.0 - h)


def head_sdf(p: np.ndarray) -> np.ndarray:
    """Implicit head: negative inside. Units: head radius ≈ 1; +y up, face toward +z."""
    cranium = _ellipsoid(p, (0.0, 0.12, -0.05), (0.8, 0.88, 0.93))
    jaw = _ellipsoid(p, (0.0, -0.38, 0.14), (0.55, 0.52, 0.66))
    nose = _ellipsoid(p, (0.0, -0.18, 0.78), (0.11, 0.2, 0.16))
    neck = _capped_cylinder(p, 0.0, -0.12, 0.4, -1.25, -0.2)
    d = _smin(cranium, jaw, 0.15)
    d = _smin(d, nose, 0.06)
    return _smin(d, neck, 0.15)


def make_head(subdivisions: int = 3) -> trimesh.Trimesh:
    """Project an icosphere radially onto ``head_sdf``'s zero set (bisection on each ray)."""
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions, radius=1.0)
    u = np.asarray(sphere.vertices, dtype=np.float64)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    lo = np.full(len(u), 0.05)  # inside for every ray
    hi = np.full(len(u), 2.0)  # outside for every ray
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        inside = head_sdf(u * mid[:, None]) < 0.0
        lo = np.where(inside, mid, lo)
        hi = np.where(inside, hi, mid)
    verts = u * (0.5 * (lo + hi))[:, None]
    mesh = trimesh.Trimesh(vertices=verts, faces=sphere.faces, process=False)
    assert mesh.is_watertight and mesh.volume > 0, "head mesh must be closed and outward"
    return mesh


def _atomic_write_text(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.chmod(tmp, 0o644)
        with os.fdopen(fd, "w", encoding="ascii", newline="\n") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def write_obj(path: Path, mesh: trimesh.Trimesh) -> None:
    """Plain OBJ with smooth vertex normals (deterministic formatting)."""
    v = np.asarray(mesh.vertices)
    n = vertex_normals(v, mesh.faces)
    f = np.asarray(mesh.faces) + 1
    lines = [
        "# marschner_wgpu bundled head (scripts/make_assets.py): radius ~1, +y up, face +z",
        *(f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in v),
        *(f"vn {x:.6f} {y:.6f} {z:.6f}" for x, y, z in n),
        *(f"f {a}//{a} {b}//{b} {c}//{c}" for a, b, c in f),
    ]
    _atomic_write_text(path, "\n".join(lines) + "\n")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "marschner_wgpu" / "assets",
                    help="assets folder")
    args = ap.parse_args(argv)
    (args.out / "head").mkdir(parents=True, exist_ok=True)
    (args.out / "hair").mkdir(parents=True, exist_ok=True)

    head = make_head()
    head_path = args.out / "head" / "head.obj"
    write_obj(head_path, head)
    print(f"{head_path}: {len(head.faces)} faces, {head_path.stat().st_size} bytes")

    mesh = trimesh.load(head_path, force="mesh")
    for name, style, n, segments, seed in HAIR_ASSETS:
        model = generate_hair(
            n,
            style,
            scalp=mesh,
            seed=seed,
            segments=segments,
            cap_angle_deg=HEAD_SCALP_CONE[0],
            axis=HEAD_SCALP_CONE[1],
        )
        path = args.out / "hair" / name
        write_hair(path, model, info=f"marschner_wgpu {style} seed {seed}")
        print(
            f"{path}: {model.n_strands} strands, {model.n_points} points, "
            f"{path.stat().st_size} bytes"
        )


if __name__ == "__main__":
    main()
