"""The scene camera: a pinhole ``Camera`` with its view and WebGPU projection matrices.

Right-handed view space looking down −z (``view_matrix``), WebGPU clip space with depth z in
[0, 1] (``projection_matrix``), vertical ``fov_deg``. Matrices are NumPy **row-major** acting
on column vectors (``clip = M @ [x, y, z, 1]``). WGSL ``mat4x4f`` is column-major, so upload
``M.T`` in C order: ``view_proj_for_wgsl`` returns exactly that, 64 bytes ready for
``queue.write_buffer``. ``near_far`` derives planes from scene bounds. The ``[camera]`` keys
are in ``docs/scene-format.md``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from marschner_wgpu.errors import SceneError
from marschner_wgpu.scene.fields import check_with, fail, real, validate, vec3

__all__ = [
    "DEFAULT_FAR",
    "DEFAULT_NEAR",
    "MIN_EYE_TARGET",
    "NEAR_FAR_MIN_RATIO",
    "Camera",
    "turntable_eyes",
    "unit_vector",
]

#: Near/far used by ``view_proj`` when neither planes nor bounds are given.
DEFAULT_NEAR, DEFAULT_FAR = 0.01, 100.0
#: Smallest accepted distance between camera eye and target.
MIN_EYE_TARGET = 1.0e-6
#: Smallest near/far ratio ``near_far`` returns (keeps depth precision usable).
NEAR_FAR_MIN_RATIO = 1e-3


# Validation geometry in Python floats: NumPy under np.seterr(all="raise") would turn a
# harmless underflow (a 1e-200 component squared) into an exception.
def _norm(v: Sequence[float]) -> float:
    return math.hypot(*v)


def _unit_t(v: Sequence[float]) -> tuple[float, float, float]:
    n = _norm(v)
    return (v[0] / n, v[1] / n, v[2] / n)


def _cross_t(a: Sequence[float], b: Sequence[float]) -> tuple[float, float, float]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def unit_vector(v: Sequence[float]) -> np.ndarray:
    """``v`` normalised, as a float64 array (computed in Python floats: no underflow error)."""
    return np.array(_unit_t([float(x) for x in v]), dtype=np.float64)


@dataclasses.dataclass(frozen=True)
class Camera:
    """Pinhole camera: right-handed view space looking down −z, WebGPU clip depth [0, 1].

    Matrices are row-major NumPy arrays acting on column vectors; see ``view_proj_for_wgsl``
    for the upload to a WGSL ``mat4x4f``.
    """

    eye: tuple[float, float, float] = dataclasses.field(
        default=(0.0, 0.3, 4.5), metadata=check_with(vec3())
    )
    target: tuple[float, float, float] = dataclasses.field(
        default=(0.0, 0.2, 0.0), metadata=check_with(vec3())
    )
    up: tuple[float, float, float] = dataclasses.field(
        default=(0.0, 1.0, 0.0), metadata=check_with(vec3(nonzero=True))
    )
    #: Vertical field of view, degrees.
    fov_deg: float = dataclasses.field(
        default=35.0, metadata=check_with(real(1.0, 170.0, lo_open=True, hi_open=True))
    )

    def __post_init__(self) -> None:
        validate(self)
        d = [t - e for t, e in zip(self.target, self.eye, strict=True)]
        if _norm(d) < MIN_EYE_TARGET:
            raise fail(
                self,
                "target",
                f"a point at least {MIN_EYE_TARGET:g} from eye {list(self.eye)}",
                f"{list(self.target)}",
            )
        # Reject an up vector within ~0.06° of the view axis: the basis would be ill-conditioned.
        if _norm(_cross_t(_unit_t(d), _unit_t(self.up))) < 1e-3:
            raise fail(
                self, "up", f"a vector not parallel to target − eye = {d}", f"{list(self.up)}"
            )

    @property
    def forward(self) -> np.ndarray:
        """Unit view direction (target − eye), float64."""
        return unit_vector([t - e for t, e in zip(self.target, self.eye, strict=True)])

    def view_matrix(self) -> np.ndarray:
        """World → view (4×4 float64, row-major): the eye at the origin looking down −z."""
        f = _unit_t([t - e for t, e in zip(self.target, self.eye, strict=True)])
        s = _unit_t(_cross_t(f, self.up))
        u = _cross_t(s, f)
        m = np.eye(4)
        m[0, :3], m[1, :3], m[2, :3] = s, u, (-f[0], -f[1], -f[2])
        with np.errstate(under="ignore"):  # a tiny component times a coordinate
            m[:3, 3] = -m[:3, :3] @ np.asarray(self.eye, dtype=np.float64)
        return m

    def projection_matrix(self, aspect: float, near: float, far: float) -> np.ndarray:
        """View → clip (4×4 float64): perspective, vertical ``fov_deg``, depth z in [0, 1].

        A view-space point at z = −near maps to depth 0 and one at z = −far to depth 1
        (WebGPU's clip volume; OpenGL's [−1, 1] would be wrong here).
        """
        if not (math.isfinite(aspect) and aspect > 0):
            raise SceneError(f"Camera.projection_matrix: expected aspect > 0, found {aspect!r}")
        if not (math.isfinite(near) and math.isfinite(far) and 0 < near < far):
            raise SceneError(
                "Camera.projection_matrix: expected 0 < near < far, "
                f"found near={near!r}, far={far!r}"
            )
        t = 1.0 / math.tan(math.radians(self.fov_deg) / 2.0)
        m = np.zeros((4, 4))
        m[0, 0] = t / aspect
        m[1, 1] = t
        m[2, 2] = far / (near - far)
        m[2, 3] = near * far / (near - far)
        m[3, 2] = -1.0
        return m

    def near_far(
        self, bounds_min: Sequence[float], bounds_max: Sequence[float], margin: float = 0.02
    ) -> tuple[float, float]:
        """Near and far planes that enclose an axis-aligned box, with a relative margin.

        The depths along the view direction of the box's 8 corners give
        ``far = max·(1 + margin)`` and ``near = min·(1 − margin)``, floored at
        ``NEAR_FAR_MIN_RATIO · far`` (an eye inside the box, or a box nearly edge-on, would
        otherwise give near ≤ 0 or waste the depth range). A box wholly behind the eye
        (nothing visible) gives ``(DEFAULT_NEAR, DEFAULT_FAR)``.
        """
        lo = np.asarray(bounds_min, dtype=np.float64)
        hi = np.asarray(bounds_max, dtype=np.float64)
        if (
            lo.shape != (3,)
            or hi.shape != (3,)
            or not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)))
        ):
            raise SceneError(
                "Camera.near_far: expected two finite 3-vectors, "
                f"found {lo.tolist()} and {hi.tolist()}"
            )
        if np.any(lo > hi):
            raise SceneError(
                f"Camera.near_far: expected bounds_min ≤ bounds_max, "
                f"found {lo.tolist()} and {hi.tolist()}"
            )
        corners = np.array(
            [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
        )
        with np.errstate(under="ignore"):
            depth = (corners - np.asarray(self.eye)) @ self.forward
        far = float(depth.max()) * (1.0 + margin)
        if far <= 0.0:
            return DEFAULT_NEAR, DEFAULT_FAR
        near = max(float(depth.min()) * (1.0 - margin), far * NEAR_FAR_MIN_RATIO)
        return near, far

    def view_proj(
        self,
        width: int,
        height: int,
        *,
        near: float | None = None,
        far: float | None = None,
        bounds: tuple[Sequence[float], Sequence[float]] | None = None,
    ) -> np.ndarray:
        """World → clip (4×4 float32, row-major) for a ``width``×``height`` target.

        Planes: explicit ``near``/``far`` win; else ``near_far(*bounds)``; else
        ``(DEFAULT_NEAR, DEFAULT_FAR)``.
        """
        if width <= 0 or height <= 0:
            raise SceneError(f"Camera.view_proj: expected a positive size, found {width}×{height}")
        n, f = self.near_far(*bounds) if bounds is not None else (DEFAULT_NEAR, DEFAULT_FAR)
        n = n if near is None else near
        f = f if far is None else far
        with np.errstate(under="ignore"):
            m = self.projection_matrix(width / height, n, f) @ self.view_matrix()
            return m.astype(np.float32)

    def view_proj_for_wgsl(self, width: int, height: int, **planes: Any) -> np.ndarray:
        """``view_proj`` transposed into C order: its 64 bytes are a WGSL ``mat4x4f``.

        WGSL matrices are column-major (column ``i`` at byte offset 16·i), so the row-major
        ``M`` is uploaded as ``M.T``; pass the result straight to ``queue.write_buffer``.
        """
        return np.ascontiguousarray(self.view_proj(width, height, **planes).T)


def turntable_eyes(eye: Any, target: Any, up: Any, n: int) -> list[tuple[float, float, float]]:
    """N eye positions: ``eye`` rotated about the axis ``up`` through ``target`` by 2πk/N
    (Rodrigues' rotation), k = 0 … N − 1: the cameras of ``render --turntable N``."""
    e = np.asarray(eye, dtype=np.float64)
    t = np.asarray(target, dtype=np.float64)
    k = np.asarray(up, dtype=np.float64)
    k = k / np.linalg.norm(k)
    v = e - t
    out = []
    for i in range(n):
        a = 2.0 * math.pi * i / n
        c, s = math.cos(a), math.sin(a)
        with np.errstate(under="ignore"):
            r = v * c + np.cross(k, v) * s + k * float(np.dot(k, v)) * (1.0 - c)
        out.append(tuple(float(x) for x in t + r))
    return out
