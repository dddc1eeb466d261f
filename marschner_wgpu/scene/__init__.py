"""Scenes: a TOML file (or a dict) read into frozen, validated dataclasses.

A scene describes what to draw — camera, lights, hair, head, material, render settings and
effects — and nothing is loaded from it here: the hair and head files are only resolved and
checked for existence; ``render`` loads them later. Every key has a default, so an empty file
(``assets/scenes/minimal.toml``) is a valid scene, and ``assets/scenes/default.toml`` spells the
built-in defaults out (a test keeps the two equal).

Tables and keys
---------------
``[camera]``
    ``eye`` [0, 0.3, 4.5], ``target`` [0, 0.2, 0], ``up`` [0, 1, 0], ``fov_deg`` 35 (vertical
    field of view, degrees, open range (1, 170)). ``eye`` ≠ ``target``; ``up`` may not be
    parallel to the view direction (angle under ~0.06°).
``[[lights]]`` (array of tables, at most ``MAX_LIGHTS``)
    ``type`` "directional" | "point"; ``direction`` (directional only) is the vector **from the
    scene toward the light** — the same sense as the shading vector L of MODEL-SPEC §1 — and
    need not be unit length; ``position`` (point only, required); ``color`` (3 numbers ≥ 0,
    default white); ``intensity`` ≥ 0 (default 3): for a directional light the irradiance E on a
    surface perpendicular to L, for a point light the radiant intensity I (E = I/d²).
    No ``[[lights]]`` gives one directional key light from the front-upper-left
    (direction [-1, 1, 1.5], intensity 3); ``lights = []`` gives none (ambient only).
``[hair]``
    Either ``file = "x.hair"`` or generator keys — never both: ``generator`` "straight" |
    "wavy" | "curly" (default "straight"), ``strands`` (default 6000), ``seed`` (default 0),
    ``scalp`` "head" | "sphere" (default "head": roots on ``head.mesh``, whether or not the head
    is drawn), and ``segments``, ``length``, ``curl_radius``, ``curl_frequency``, ``jitter``,
    which default to *absent*, meaning ``hair.generate_hair``'s own defaults (this module does not
    restate another module's units). Generator keys that a style ignores (``curl_radius`` on
    "straight") are accepted, so a style can be switched by one override.
``[head]``
    ``mesh`` (default the bundled ``assets/head/head.obj``), ``color`` (albedo, 3 numbers in
    [0, 1]), ``enabled`` (default true; false neither draws the head nor lets it occlude hair).
``[material]``
    Every ``MarschnerParams`` field under the same name with the same default (the dataclass
    is the one source of truth; its ``ParamsError`` is re-raised as ``SceneError`` naming
    ``material.<field>``), plus the look terms ``diffuse_color`` (3 numbers in [0, 1]),
    ``diffuse_strength`` (≥ 0) and ``ambient_color`` (3 numbers ≥ 0) — [CS] style filler terms,
    not physics; ``opacity`` (α_m in [0, 1], default 1): a strand point's alpha is
    α_m·(1 − transparency) with the HAIR file's per-point transparency (clamped to [0, 1]);
    any alpha below 1 makes the plan render the hair order-independently transparent.
``[render]``
    ``width``, ``height`` (integers 16..4096, default 512), ``msaa`` 1 | 4 (default 4),
    ``lut_size`` 16..2048 (256), ``lut_format`` "rgba16float" | "rgba32float" (rgba16float: it is
    filterable in core WebGPU; rgba32float with ``lut_filter = "linear"`` needs the
    ``float32-filterable`` feature, which the renderer checks), ``background`` (linear RGB,
    3 numbers ≥ 0), ``exposure`` in **EV stops**: pixel values are scaled by 2**exposure
    (range [-20, 20], default 0), ``shading`` "lut" | "analytic" | "kajiya-kay",
    ``shading_rate`` "fragment" | "vertex", ``lut_filter`` "linear" | "nearest", ``n_axis``
    "phi" | "cos_phi" (the N LUT's azimuth axis; default "phi", the knee of the measured
    accuracy/time front, docs/accuracy.md), ``supersample`` 1..8.
``[effects]``
    ``lobes`` (a subset of ["R", "TT", "TRT"], default all; stored in that order), ``diffuse``,
    ``ambient``, ``auto_cull`` (booleans, default true), ``shadows`` "none" | "opacity" | "deep"
    (default "none", see Decisions), ``shadow_resolution`` (texels per side of each light's
    shadow maps, 16..4096, default 512), ``shadow_layers`` (opacity planes per light: 4, 8,
    12 or 16; absent: 16 for "opacity" [GG2], 4 for "deep" [YK08]), ``shadow_kappa`` (κ in
    [0.01, 10], default 0.5: the optical thickness of one opaque strand fragment, so light
    through n strand fragments of opacity α is attenuated by exp(−κ·n·α)),
    ``shadow_deep_depth`` (scene units > 0, default 0.25: how far behind the first hair the
    deep layers reach). ``shadows`` needs directional lights (a point light is a
    ``SceneError`` from the plan). *Extension point*: a new effect is one field on ``Effects`` with
    ``metadata=_check(...)``; loading, validation, ``to_dict``, overrides and error messages
    follow from the field.

Rules
-----
Unknown keys at any level and wrong types are a ``SceneError`` whose message starts with the
file (or ``<dict>``) and the dotted key (``render.msaa``, ``lights[0].color``) and says what was
expected and what was found. Booleans are not integers; integers are accepted where floats are
expected (and stored as floats). Vectors are exactly 3 finite numbers with |x| ≤ ``COORD_MAX``
(1e6; the GPU works in f32); NaN and inf (which TOML can spell) are rejected everywhere. The
dataclasses validate themselves too, so ``RenderSettings(msaa=2)`` or ``scene.replace(...)``
raise the same ``SceneError`` (prefixed with the class name instead of the file).

Paths: relative paths resolve against the scene file's folder (for a dict, the current working
directory); ``~`` is expanded; a path that starts with ``bundled:`` resolves against
``assets_dir()``, so a scene anywhere can name ``"bundled:hair/wavy_2k.hair"``. Relative paths
given in *overrides* resolve against the current working directory (what a command-line user
expects). ``load_scene`` checks that every file the scene will read exists (``hair.file``;
``head.mesh`` when the head is drawn or is the scalp) and names the key and resolved path if not.

Decisions
---------
- The default hair is the generator (straight, 6000 strands grown on the head: 0.3 s, and
  self-describing in TOML) rather than a bundled ``.hair`` file. Straight rather than wavy:
  the wavy generator's per-strand random phase reads as a criss-cross mesh at this density,
  and 6000 strands rather than 2000 so the bob reads as hair, not as separate lines, at 512².
- The head is switched off with ``enabled = false``, not with a special ``mesh`` value.
- Light ``direction`` points toward the light; ``exposure`` is in stops; at most
  ``MAX_LIGHTS`` lights; an empty ``lights = []`` is allowed.
- Generator shape keys left out mean ``generate_hair``'s defaults, not restated here.
- ``render.n_axis`` defaults to "phi" (one acos per fragment): in the measured sweep
  (``marschner-wgpu bench accuracy``, docs/accuracy.md) it cut the back-lit image error 6×
  (mean FLIP 0.0094 → 0.0015) at no measurable frame or bake cost, because a cos φ axis puts
  few texels near forward scattering, where TT lives. The other LUT defaults (256², rgba16float,
  linear, no supersampling) were already at the knee.
- ``effects.shadows`` defaults to "none": it is the cheapest and keeps every existing image.
  Measured with ``bench_shadows`` on lavapipe (default scene, 512², 4× MSAA, 512² maps):
  "opacity" costs 1.6× (2000 strands) to 2.0× (10 000) the frame time, "deep" 1.4× to 2.0×,
  while on a sparse 2000-strand head (the default before it grew to 6000) they darken the
  hair by only 2–4 % on average (mostly the side away from the light, in the head's shadow).
  A user who wants self-shadowing should pick "deep": at 4 layers it is no dearer than 16
  opacity slices and resolves the lit surface more finely (``marschner_wgpu.shadows``).

Overrides are ``"section.key=value"`` strings (the value parsed as a TOML value, falling back to
the plain string, so ``hair.file=x.hair`` needs no quotes), ``"lights[0].key=value"``, or
``"section=value"`` to replace a whole table; or a dict of the same dotted keys (or of section
→ sub-dict) with Python values. The hair source follows the last override: ``hair.file=…``
drops the generator keys, and a generator key drops ``hair.file``.

Camera conventions
------------------
Right-handed view space looking down −z (``view_matrix``), WebGPU clip space with depth z in
[0, 1] (``projection_matrix``), vertical ``fov_deg``. Matrices are NumPy **row-major** acting on
column vectors (``clip = M @ [x, y, z, 1]``). WGSL ``mat4x4f`` is column-major, so upload
``M.T`` in C order: ``view_proj_for_wgsl`` returns exactly that, 64 bytes ready for
``queue.write_buffer``. ``near_far`` derives planes from scene bounds.
"""

from __future__ import annotations

import copy
import dataclasses
import importlib.resources
import json
import math
import numbers
import os
import re
import tomllib
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from marschner_wgpu.errors import ParamsError, SceneError
from marschner_wgpu.model.params import MarschnerParams

__all__ = [
    "BUNDLED_PREFIX",
    "LOBES",
    "MAX_LIGHTS",
    "Camera",
    "Effects",
    "HairSpec",
    "HeadSpec",
    "Light",
    "Material",
    "RenderSettings",
    "Scene",
    "assets_dir",
    "default_scene_path",
    "load_scene",
]

#: Most lights a scene may hold: the renderer's light uniform is a fixed-size array.
MAX_LIGHTS = 8
#: The Marschner lobes, in canonical order (p = 0, 1, 2).
LOBES = ("R", "TT", "TRT")
#: Path prefix that resolves against ``assets_dir()``.
BUNDLED_PREFIX = "bundled:"
#: Near/far used by ``view_proj`` when neither planes nor bounds are given.
DEFAULT_NEAR, DEFAULT_FAR = 0.01, 100.0
#: Largest accepted |coordinate| of any scene vector, and largest light intensity: the GPU
#: works in f32, and bounded inputs keep every host-side product finite.
COORD_MAX = 1.0e6
#: Smallest accepted distance between camera eye and target.
MIN_EYE_TARGET = 1.0e-6
#: Smallest near/far ratio ``near_far`` returns (keeps depth precision usable).
NEAR_FAR_MIN_RATIO = 1e-3


# ----------------------------------------------------------------------------------------
# Assets
def assets_dir() -> Path:
    """Folder of the bundled assets (scenes, hair, head): ``marschner_wgpu/assets``."""
    return Path(str(importlib.resources.files("marschner_wgpu") / "assets"))


def default_scene_path() -> Path:
    """Path of the bundled ``scenes/default.toml``."""
    return assets_dir() / "scenes" / "default.toml"


def _bundled(rel: str) -> Path:
    return assets_dir() / rel


# ----------------------------------------------------------------------------------------
# Field validation: each dataclass field carries a checker in its metadata.
class _Invalid(Exception):
    """Raised by a checker: ``expected`` says what would have been accepted."""

    def __init__(self, expected: str, found: str | None = None) -> None:
        super().__init__(expected)
        self.expected = expected
        self.found = found


class _FieldError(SceneError):
    """A field of a scene dataclass is invalid. ``load_scene`` re-raises it with the file."""

    def __init__(self, owner: str, key: str, detail: str) -> None:
        super().__init__(f"{owner}.{key}: {detail}")
        self.key = key
        self.detail = detail


_TOML_TYPE = {dict: "table", list: "array", tuple: "array", str: "string", bool: "boolean",
              int: "integer", float: "float"}


def _show(value: Any) -> str:
    text = repr(value) if not isinstance(value, Path) else repr(str(value))
    if len(text) > 80:
        text = text[:77] + "..."
    return f"{text} ({_TOML_TYPE.get(type(value), type(value).__name__)})"


def _detail(value: Any, err: _Invalid) -> str:
    return f"expected {err.expected}, found {err.found or _show(value)}"


def _is_real(v: Any) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))


def _rng(lo: float | None, hi: float | None, lo_open: bool, hi_open: bool) -> str:
    lo_s = "-inf" if lo is None else f"{lo:g}"
    hi_s = "inf" if hi is None else f"{hi:g}"
    left = "(" if lo_open or lo is None else "["
    right = ")" if hi_open or hi is None else "]"
    return f"{left}{lo_s}, {hi_s}{right}"


def _real(lo: float | None = None, hi: float | None = None, *, lo_open: bool = False,
          hi_open: bool = False) -> Callable[[Any], float]:
    expected = (f"a finite number in {_rng(lo, hi, lo_open, hi_open)}"
                if lo is not None or hi is not None else "a finite number")

    def check(v: Any) -> float:
        if not _is_real(v):
            raise _Invalid(expected)
        x = float(v)
        if not math.isfinite(x):
            raise _Invalid(expected)
        if lo is not None and (x <= lo if lo_open else x < lo):
            raise _Invalid(expected)
        if hi is not None and (x >= hi if hi_open else x > hi):
            raise _Invalid(expected)
        return x
    return check


def _int(lo: int, hi: int) -> Callable[[Any], int]:
    expected = f"an integer in [{lo}, {hi}]"

    def check(v: Any) -> int:
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Integral):
            raise _Invalid(expected)
        if not lo <= int(v) <= hi:
            raise _Invalid(expected)
        return int(v)
    return check


def _bool(v: Any) -> bool:
    if not isinstance(v, (bool, np.bool_)):
        raise _Invalid("true or false")
    return bool(v)


def _choice(*options: Any) -> Callable[[Any], Any]:
    expected = "one of " + ", ".join(json.dumps(o) for o in options)

    def check(v: Any) -> Any:
        # type() equality: True == 1 must not pass for the integer choice msaa = 1 | 4
        if not any(type(v) is type(o) and v == o for o in options):
            raise _Invalid(expected)
        return v
    return check


def _vec3(*, lo: float = -COORD_MAX, hi: float = COORD_MAX,
          nonzero: bool = False) -> Callable[[Any], tuple[float, float, float]]:
    what = f"an array of 3 finite numbers in [{lo:g}, {hi:g}]"
    if nonzero:
        what += ", not all 0"
    elem = _real(lo, hi)

    def check(v: Any) -> tuple[float, float, float]:
        if isinstance(v, np.ndarray):
            v = v.tolist()
        if isinstance(v, (str, bytes)) or not isinstance(v, Sequence) or len(v) != 3:
            raise _Invalid(what)
        try:
            out = (elem(v[0]), elem(v[1]), elem(v[2]))
        except _Invalid:
            raise _Invalid(what) from None
        if nonzero and not any(out):
            raise _Invalid(what)
        return out
    return check


def _optional(inner: Callable[[Any], Any]) -> Callable[[Any], Any]:
    def check(v: Any) -> Any:
        return None if v is None else inner(v)
    return check


def _resolve_path(value: str | os.PathLike[str], base: Path) -> Path:
    text = os.fspath(value)
    if text.startswith(BUNDLED_PREFIX):
        return _bundled(text[len(BUNDLED_PREFIX):])
    p = Path(text).expanduser()
    return Path(os.path.normpath(p if p.is_absolute() else base / p))


def _path(v: Any) -> Path:
    if not isinstance(v, (str, os.PathLike)) or not os.fspath(v):
        raise _Invalid("a non-empty path string")
    return _resolve_path(v, Path.cwd())


def _lobes(v: Any) -> tuple[str, ...]:
    expected = f"an array of distinct lobe names from {json.dumps(list(LOBES))}"
    if isinstance(v, (str, bytes)) or not isinstance(v, Sequence):
        raise _Invalid(expected)
    if any(not isinstance(x, str) or x not in LOBES for x in v) or len(set(v)) != len(v):
        raise _Invalid(expected)
    return tuple(name for name in LOBES if name in v)


def _check(checker: Callable[[Any], Any]) -> dict[str, Any]:
    return {"check": checker}


def _validate(obj: Any) -> None:
    """Run every field's checker and store the normalised value (frozen-safe)."""
    owner = type(obj).__name__
    for f in dataclasses.fields(obj):
        checker = f.metadata.get("check")
        if checker is None:
            continue
        value = getattr(obj, f.name)
        try:
            object.__setattr__(obj, f.name, checker(value))
        except _Invalid as e:
            raise _FieldError(owner, f.name, _detail(value, e)) from None


def _fail(obj: Any, key: str, expected: str, found: str) -> _FieldError:
    return _FieldError(type(obj).__name__, key, f"expected {expected}, found {found}")


# Validation geometry in Python floats: NumPy under np.seterr(all="raise") would turn a
# harmless underflow (a 1e-200 component squared) into an exception.
def _norm(v: Sequence[float]) -> float:
    return math.hypot(*v)


def _unit_t(v: Sequence[float]) -> tuple[float, float, float]:
    n = _norm(v)
    return (v[0] / n, v[1] / n, v[2] / n)


def _cross_t(a: Sequence[float], b: Sequence[float]) -> tuple[float, float, float]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _unit(v: Sequence[float]) -> np.ndarray:
    return np.array(_unit_t([float(x) for x in v]), dtype=np.float64)


# ----------------------------------------------------------------------------------------
# Sections
@dataclasses.dataclass(frozen=True)
class Camera:
    """Pinhole camera: right-handed view space looking down −z, WebGPU clip depth [0, 1].

    Matrices are row-major NumPy arrays acting on column vectors; see ``view_proj_for_wgsl``
    for the upload to a WGSL ``mat4x4f``.
    """

    eye: tuple[float, float, float] = dataclasses.field(
        default=(0.0, 0.3, 4.5), metadata=_check(_vec3()))
    target: tuple[float, float, float] = dataclasses.field(
        default=(0.0, 0.2, 0.0), metadata=_check(_vec3()))
    up: tuple[float, float, float] = dataclasses.field(
        default=(0.0, 1.0, 0.0), metadata=_check(_vec3(nonzero=True)))
    #: Vertical field of view, degrees.
    fov_deg: float = dataclasses.field(
        default=35.0, metadata=_check(_real(1.0, 170.0, lo_open=True, hi_open=True)))

    def __post_init__(self) -> None:
        _validate(self)
        d = [t - e for t, e in zip(self.target, self.eye, strict=True)]
        if _norm(d) < MIN_EYE_TARGET:
            raise _fail(self, "target", f"a point at least {MIN_EYE_TARGET:g} from eye "
                                        f"{list(self.eye)}", f"{list(self.target)}")
        # Reject an up vector within ~0.06° of the view axis: the basis would be ill-conditioned.
        if _norm(_cross_t(_unit_t(d), _unit_t(self.up))) < 1e-3:
            raise _fail(self, "up", f"a vector not parallel to target − eye = {d}",
                        f"{list(self.up)}")

    @property
    def forward(self) -> np.ndarray:
        """Unit view direction (target − eye), float64."""
        return _unit([t - e for t, e in zip(self.target, self.eye, strict=True)])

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
            raise SceneError("Camera.projection_matrix: expected 0 < near < far, "
                             f"found near={near!r}, far={far!r}")
        t = 1.0 / math.tan(math.radians(self.fov_deg) / 2.0)
        m = np.zeros((4, 4))
        m[0, 0] = t / aspect
        m[1, 1] = t
        m[2, 2] = far / (near - far)
        m[2, 3] = near * far / (near - far)
        m[3, 2] = -1.0
        return m

    def near_far(self, bounds_min: Sequence[float], bounds_max: Sequence[float],
                 margin: float = 0.02) -> tuple[float, float]:
        """Near and far planes that enclose an axis-aligned box, with a relative margin.

        The depths along the view direction of the box's 8 corners give
        ``far = max·(1 + margin)`` and ``near = min·(1 − margin)``, floored at
        ``NEAR_FAR_MIN_RATIO · far`` (an eye inside the box, or a box nearly edge-on, would
        otherwise give near ≤ 0 or waste the depth range). A box wholly behind the eye
        (nothing visible) gives ``(DEFAULT_NEAR, DEFAULT_FAR)``.
        """
        lo = np.asarray(bounds_min, dtype=np.float64)
        hi = np.asarray(bounds_max, dtype=np.float64)
        if lo.shape != (3,) or hi.shape != (3,) or not (np.all(np.isfinite(lo))
                                                        and np.all(np.isfinite(hi))):
            raise SceneError("Camera.near_far: expected two finite 3-vectors, "
                             f"found {lo.tolist()} and {hi.tolist()}")
        if np.any(lo > hi):
            raise SceneError(f"Camera.near_far: expected bounds_min ≤ bounds_max, "
                             f"found {lo.tolist()} and {hi.tolist()}")
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                            for z in (lo[2], hi[2])])
        with np.errstate(under="ignore"):
            depth = (corners - np.asarray(self.eye)) @ self.forward
        far = float(depth.max()) * (1.0 + margin)
        if far <= 0.0:
            return DEFAULT_NEAR, DEFAULT_FAR
        near = max(float(depth.min()) * (1.0 - margin), far * NEAR_FAR_MIN_RATIO)
        return near, far

    def view_proj(self, width: int, height: int, *, near: float | None = None,
                  far: float | None = None,
                  bounds: tuple[Sequence[float], Sequence[float]] | None = None) -> np.ndarray:
        """World → clip (4×4 float32, row-major) for a ``width``×``height`` target.

        Planes: explicit ``near``/``far`` win; else ``near_far(*bounds)``; else
        ``(DEFAULT_NEAR, DEFAULT_FAR)``.
        """
        if width <= 0 or height <= 0:
            raise SceneError(f"Camera.view_proj: expected a positive size, "
                             f"found {width}×{height}")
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


@dataclasses.dataclass(frozen=True)
class Light:
    """A directional or point light.

    ``direction`` points **from the scene toward the light** (the shading vector L);
    ``position`` is the point light's position. The field that does not apply is ``None``.
    """

    type: str = dataclasses.field(default="directional",
                                  metadata=_check(_choice("directional", "point")))
    direction: tuple[float, float, float] | None = dataclasses.field(
        default=None, metadata=_check(_optional(_vec3(nonzero=True))))
    position: tuple[float, float, float] | None = dataclasses.field(
        default=None, metadata=_check(_optional(_vec3())))
    color: tuple[float, float, float] = dataclasses.field(
        default=(1.0, 1.0, 1.0), metadata=_check(_vec3(lo=0.0)))
    #: Irradiance E (directional) or radiant intensity I (point; E = I/d²).
    intensity: float = dataclasses.field(default=3.0,
                                         metadata=_check(_real(0.0, COORD_MAX)))

    #: Direction of the default key light: front (+z, toward the default eye), upper, left.
    DEFAULT_DIRECTION = (-1.0, 1.0, 1.5)

    def __post_init__(self) -> None:
        _validate(self)
        if self.type == "directional":
            if self.position is not None:
                raise _fail(self, "position", "no position for a directional light (give "
                                              "direction, or type = \"point\")",
                            _show(_plain(self.position)))
            if self.direction is None:
                object.__setattr__(self, "direction", Light.DEFAULT_DIRECTION)
        else:
            if self.direction is not None:
                raise _fail(self, "direction", "no direction for a point light (give position)",
                            _show(_plain(self.direction)))
            if self.position is None:
                raise _fail(self, "position", "a position for a point light", "none")

    def to_light(self, point: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
        """Unit vector L from ``point`` toward the light (float64)."""
        if self.type == "directional":
            return _unit(self.direction)  # type: ignore[arg-type]
        d = np.subtract(self.position, point)  # type: ignore[arg-type]
        n = float(np.linalg.norm(d))
        if n == 0.0:
            raise SceneError(f"Light.to_light: point {list(point)} is at the light's position")
        return d / n


_HAIR_GEN_KEYS = ("generator", "strands", "segments", "length", "curl_radius",
                  "curl_frequency", "jitter", "seed", "scalp")


@dataclasses.dataclass(frozen=True)
class HairSpec:
    """Where the hair comes from: a ``.hair`` file or the procedural generator.

    With ``file`` set, every generator field is ``None``. Without it, ``generator``,
    ``strands``, ``seed`` and ``scalp`` get their defaults and the shape fields left ``None``
    take ``hair.generate_hair``'s defaults.
    """

    file: Path | None = dataclasses.field(default=None, metadata=_check(_optional(_path)))
    generator: str | None = dataclasses.field(
        default=None, metadata=_check(_optional(_choice("straight", "wavy", "curly"))))
    strands: int | None = dataclasses.field(
        default=None, metadata=_check(_optional(_int(1, 1_000_000))))
    segments: int | None = dataclasses.field(
        default=None, metadata=_check(_optional(_int(1, 65535))))
    length: float | None = dataclasses.field(
        default=None, metadata=_check(_optional(_real(0.0, lo_open=True))))
    curl_radius: float | None = dataclasses.field(
        default=None, metadata=_check(_optional(_real(0.0))))
    curl_frequency: float | None = dataclasses.field(
        default=None, metadata=_check(_optional(_real(0.0))))
    jitter: float | None = dataclasses.field(
        default=None, metadata=_check(_optional(_real(0.0))))
    seed: int | None = dataclasses.field(
        default=None, metadata=_check(_optional(_int(0, 2**63 - 1))))
    scalp: str | None = dataclasses.field(
        default=None, metadata=_check(_optional(_choice("head", "sphere"))))

    DEFAULTS = {"generator": "straight", "strands": 6000, "seed": 0, "scalp": "head"}

    def __post_init__(self) -> None:
        _validate(self)
        if self.file is not None:
            for key in _HAIR_GEN_KEYS:
                if getattr(self, key) is not None:
                    raise _fail(self, key, "no generator keys together with file (give one "
                                           "or the other)", _show(getattr(self, key)))
        else:
            for key, value in HairSpec.DEFAULTS.items():
                if getattr(self, key) is None:
                    object.__setattr__(self, key, value)

    @property
    def from_file(self) -> bool:
        """True when the hair is read from ``file``."""
        return self.file is not None

    def generator_kwargs(self, head: HeadSpec) -> dict[str, Any]:
        """Keyword arguments for ``hair.generate_hair`` (``scalp`` "head" → ``head.mesh``)."""
        if self.file is not None:
            raise SceneError(f"HairSpec.generator_kwargs: hair comes from file {self.file}")
        kw: dict[str, Any] = {
            "n_strands": self.strands, "style": self.generator, "seed": self.seed,
            "scalp": head.mesh if self.scalp == "head" else "sphere",
        }
        for key in ("segments", "length", "curl_radius", "curl_frequency", "jitter"):
            if getattr(self, key) is not None:
                kw[key] = getattr(self, key)
        return kw


@dataclasses.dataclass(frozen=True)
class HeadSpec:
    """The head mesh: drawn (and occluding) when ``enabled``; also the scalp for hair."""

    mesh: Path = dataclasses.field(default_factory=lambda: _bundled("head/head.obj"),
                                   metadata=_check(_path))
    #: Albedo (linear RGB).
    color: tuple[float, float, float] = dataclasses.field(
        default=(0.55, 0.42, 0.36), metadata=_check(_vec3(lo=0.0, hi=1.0)))
    enabled: bool = dataclasses.field(default=True, metadata=_check(_bool))

    def __post_init__(self) -> None:
        _validate(self)


@dataclasses.dataclass(frozen=True)
class Material:
    """Marschner parameters plus the non-physical diffuse and ambient look terms [CS]."""

    params: MarschnerParams = dataclasses.field(default_factory=MarschnerParams)
    diffuse_color: tuple[float, float, float] = dataclasses.field(
        default=(0.25, 0.15, 0.08), metadata=_check(_vec3(lo=0.0, hi=1.0)))
    diffuse_strength: float = dataclasses.field(default=0.2, metadata=_check(_real(0.0)))
    ambient_color: tuple[float, float, float] = dataclasses.field(
        default=(0.03, 0.03, 0.035), metadata=_check(_vec3(lo=0.0)))
    #: Strand opacity α_m ∈ [0, 1], times the HAIR file's per-point 1 − transparency.
    opacity: float = dataclasses.field(default=1.0, metadata=_check(_real(0.0, 1.0)))

    def __post_init__(self) -> None:
        if not isinstance(self.params, MarschnerParams):
            raise _fail(self, "params", "a MarschnerParams", _show(self.params))
        _validate(self)


@dataclasses.dataclass(frozen=True)
class RenderSettings:
    """Image size, sampling, LUT and shading-path settings (see the module docstring)."""

    width: int = dataclasses.field(default=512, metadata=_check(_int(16, 4096)))
    height: int = dataclasses.field(default=512, metadata=_check(_int(16, 4096)))
    msaa: int = dataclasses.field(default=4, metadata=_check(_choice(1, 4)))
    lut_size: int = dataclasses.field(default=256, metadata=_check(_int(16, 2048)))
    lut_format: str = dataclasses.field(
        default="rgba16float", metadata=_check(_choice("rgba16float", "rgba32float")))
    #: Linear RGB.
    background: tuple[float, float, float] = dataclasses.field(
        default=(0.05, 0.05, 0.06), metadata=_check(_vec3(lo=0.0)))
    #: EV stops: pixel values are scaled by 2**exposure.
    exposure: float = dataclasses.field(default=0.0, metadata=_check(_real(-20.0, 20.0)))
    shading: str = dataclasses.field(
        default="lut", metadata=_check(_choice("lut", "analytic", "kajiya-kay")))
    shading_rate: str = dataclasses.field(
        default="fragment", metadata=_check(_choice("fragment", "vertex")))
    lut_filter: str = dataclasses.field(
        default="linear", metadata=_check(_choice("linear", "nearest")))
    n_axis: str = dataclasses.field(default="phi",
                                    metadata=_check(_choice("cos_phi", "phi")))
    supersample: int = dataclasses.field(default=1, metadata=_check(_int(1, 8)))

    def __post_init__(self) -> None:
        _validate(self)

    @property
    def exposure_scale(self) -> float:
        """Linear multiplier 2**exposure."""
        return 2.0 ** self.exposure


@dataclasses.dataclass(frozen=True)
class Effects:
    """Switchable parts of the image. Extension point: add a field with ``metadata=_check``."""

    lobes: tuple[str, ...] = dataclasses.field(default=LOBES, metadata=_check(_lobes))
    diffuse: bool = dataclasses.field(default=True, metadata=_check(_bool))
    ambient: bool = dataclasses.field(default=True, metadata=_check(_bool))
    auto_cull: bool = dataclasses.field(default=True, metadata=_check(_bool))
    shadows: str = dataclasses.field(default="none",
                                     metadata=_check(_choice("none", "opacity", "deep")))
    #: Side of each light's square shadow maps, texels (marschner_wgpu.shadows).
    shadow_resolution: int = dataclasses.field(default=512, metadata=_check(_int(16, 4096)))
    #: Opacity planes per light: 4, 8, 12 or 16; absent: 16 ("opacity") or 4 ("deep").
    shadow_layers: int | None = dataclasses.field(
        default=None, metadata=_check(_optional(_choice(4, 8, 12, 16))))
    #: κ, the optical thickness of one opaque strand fragment: T = exp(−κ·Σα).
    shadow_kappa: float = dataclasses.field(default=0.5, metadata=_check(_real(0.01, 10.0)))
    #: Total depth of the deep opacity layers behind the first hair, scene units.
    shadow_deep_depth: float = dataclasses.field(
        default=0.25, metadata=_check(_real(0.0, COORD_MAX, lo_open=True)))

    def __post_init__(self) -> None:
        _validate(self)

    @property
    def lobe_mask(self) -> int:
        """Bit p set for each enabled lobe p (R = 1, TT = 2, TRT = 4): a WGSL override value."""
        return sum(1 << LOBES.index(name) for name in self.lobes)


def _default_lights() -> tuple[Light, ...]:
    return (Light(),)


@dataclasses.dataclass(frozen=True)
class Scene:
    """A validated scene. Build it with ``load_scene``; ``source`` is the file it came from."""

    camera: Camera = dataclasses.field(default_factory=Camera)
    lights: tuple[Light, ...] = dataclasses.field(default_factory=_default_lights)
    hair: HairSpec = dataclasses.field(default_factory=HairSpec)
    head: HeadSpec = dataclasses.field(default_factory=HeadSpec)
    material: Material = dataclasses.field(default_factory=Material)
    render: RenderSettings = dataclasses.field(default_factory=RenderSettings)
    effects: Effects = dataclasses.field(default_factory=Effects)
    source: Path | None = None

    def __post_init__(self) -> None:
        for name, cls in _SECTIONS.items():
            if not isinstance(getattr(self, name), cls):
                raise _fail(self, name, f"a {cls.__name__}", _show(getattr(self, name)))
        lights = self.lights
        if isinstance(lights, list):
            lights = tuple(lights)
            object.__setattr__(self, "lights", lights)
        if not isinstance(lights, tuple) or not all(isinstance(x, Light) for x in lights):
            raise _fail(self, "lights", "a tuple of Light", _show(lights))
        if len(lights) > MAX_LIGHTS:
            raise _fail(self, "lights", f"at most {MAX_LIGHTS} lights", f"{len(lights)}")
        if self.source is not None:
            object.__setattr__(self, "source", Path(self.source))

    def replace(self, **changes: Any) -> Scene:
        """A copy with some sections (or ``source``) replaced, validated again."""
        return dataclasses.replace(self, **changes)

    def with_overrides(self, overrides: Mapping[str, Any] | Sequence[str]) -> Scene:
        """A copy with ``section.key=value`` overrides applied (see the module docstring)."""
        label = str(self.source) if self.source is not None else "<dict>"
        raw = _apply_overrides(self.to_dict(), overrides, label)
        base = self.source.parent if self.source is not None else Path.cwd()
        return _from_raw(raw, label, base, self.source)

    def to_dict(self) -> dict[str, Any]:
        """Plain TOML-shaped data (paths absolute); ``load_scene(s.to_dict())`` equals ``s``
        up to ``source``."""
        out: dict[str, Any] = {
            "camera": _table(self.camera),
            "lights": [_table(x) for x in self.lights],
            "hair": _table(self.hair),
            "head": _table(self.head),
            "material": {**self.material.params.to_dict(),
                         **_table(self.material, skip=("params",))},
            "render": _table(self.render),
            "effects": _table(self.effects),
        }
        return out

    def to_toml(self) -> str:
        """``to_dict`` written as TOML text (``tomllib.loads`` gives ``to_dict`` back)."""
        d = self.to_dict()
        # top-level keys must come before the first table
        lines: list[str] = [] if d["lights"] else ["lights = []", ""]
        for section in _SECTION_ORDER:
            if section == "lights":
                for light in d["lights"]:
                    lines.append("[[lights]]")
                    lines += [f"{k} = {_toml_value(v)}" for k, v in light.items()]
                    lines.append("")
                continue
            lines.append(f"[{section}]")
            lines += [f"{k} = {_toml_value(v)}" for k, v in d[section].items()]
            lines.append("")
        return "\n".join(lines)

    def check_files(self) -> None:
        """Raise ``SceneError`` naming the key and resolved path of a file the scene needs
        and that does not exist."""
        label = str(self.source) if self.source is not None else "<dict>"
        needed: list[tuple[str, Path]] = []
        if self.hair.file is not None:
            needed.append(("hair.file", self.hair.file))
        if self.head.enabled or (self.hair.file is None and self.hair.scalp == "head"):
            needed.append(("head.mesh", self.head.mesh))
        for key, path in needed:
            if not path.is_file():
                raise SceneError(f"{label}: {key}: expected an existing file, found no file at "
                                 f"{path}")


_SECTIONS: dict[str, type] = {"camera": Camera, "hair": HairSpec, "head": HeadSpec,
                              "material": Material, "render": RenderSettings,
                              "effects": Effects}
_SECTION_ORDER = ("camera", "lights", "hair", "head", "material", "render", "effects")
_PATH_KEYS = {("hair", "file"), ("head", "mesh")}
_PARAM_FIELDS = {f.name: f for f in dataclasses.fields(MarschnerParams)}


def _plain(v: Any) -> Any:
    if isinstance(v, tuple):
        return [_plain(x) for x in v]
    if isinstance(v, Path):
        return str(v)
    return v


def _table(obj: Any, skip: tuple[str, ...] = ()) -> dict[str, Any]:
    return {f.name: _plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)
            if f.name not in skip and getattr(obj, f.name) is not None}


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"no TOML form for {v!r}")  # unreachable for validated scenes


# ----------------------------------------------------------------------------------------
# Loading
def _expect_table(value: Any, label: str, key: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise SceneError(f"{label}: {key}: expected a table, found {_show(value)}")
    return value


def _unknown(label: str, key: str, allowed: Sequence[str]) -> SceneError:
    return SceneError(f"{label}: {key}: unknown key; expected one of {', '.join(allowed)}")


def _build(cls: type, table: Mapping[str, Any], label: str, prefix: str, base: Path,
           allowed: Sequence[str] | None = None, section: str | None = None) -> Any:
    names = [f.name for f in dataclasses.fields(cls)]
    allowed = list(allowed if allowed is not None else names)
    kw: dict[str, Any] = {}
    for key, value in table.items():
        if key not in allowed:
            raise _unknown(label, f"{prefix}.{key}", allowed)
        if (section, key) in _PATH_KEYS and isinstance(value, str) and value:
            value = _resolve_path(value, base)
        kw[key] = value
    try:
        return cls(**kw)
    except _FieldError as e:
        raise SceneError(f"{label}: {prefix}.{e.key}: {e.detail}") from None


def _param_type_check(name: str, value: Any) -> str | None:
    """Expected-type text if ``value`` cannot be a MarschnerParams ``name`` (ranges are the
    dataclass's job), else None."""
    default = _PARAM_FIELDS[name].default
    if isinstance(default, str):
        return None if isinstance(value, str) else "a string"
    if name == "sigma_a":
        if _is_real(value):
            return None
        ok = (isinstance(value, (list, tuple)) and len(value) == 3
              and all(_is_real(x) for x in value))
        return None if ok else "a number or an array of 3 numbers"
    return None if _is_real(value) else "a number"


def _build_material(table: Mapping[str, Any], label: str, base: Path) -> Material:
    extra = [f.name for f in dataclasses.fields(Material) if f.name != "params"]
    allowed = list(_PARAM_FIELDS) + extra
    pkw: dict[str, Any] = {}
    mkw: dict[str, Any] = {}
    for key, value in table.items():
        if key not in allowed:
            raise _unknown(label, f"material.{key}", allowed)
        if key in _PARAM_FIELDS:
            expected = _param_type_check(key, value)
            if expected is not None:
                raise SceneError(f"{label}: material.{key}: expected {expected}, "
                                 f"found {_show(value)}")
            pkw[key] = tuple(value) if isinstance(value, list) else value
        else:
            mkw[key] = value
    try:
        params = MarschnerParams(**pkw)
    except ParamsError as e:
        # Name the field: retry each given field alone (MarschnerParams checks fields
        # independently); a failure only in combination names the whole table.
        culprit = "material"
        for key in pkw:
            try:
                MarschnerParams(**{key: pkw[key]})
            except ParamsError:
                culprit = f"material.{key}"
                break
        raise SceneError(f"{label}: {culprit}: {e}") from None
    return _build(Material, {**mkw, "params": params}, label, "material", base,
                  allowed=[*extra, "params"])


def _from_raw(raw: Mapping[str, Any], label: str, base: Path, source: Path | None) -> Scene:
    raw = _expect_table(raw, label, "scene")
    for key in raw:
        if key not in _SECTION_ORDER:
            raise SceneError(f"{label}: {key}: unknown table; expected one of "
                             f"{', '.join(_SECTION_ORDER)}")
    kw: dict[str, Any] = {}
    for name, cls in _SECTIONS.items():
        if name not in raw:
            continue
        table = _expect_table(raw[name], label, name)
        if name == "material":
            kw[name] = _build_material(table, label, base)
        else:
            kw[name] = _build(cls, table, label, name, base, section=name)
    if "lights" in raw:
        lights = raw["lights"]
        if not isinstance(lights, list):
            raise SceneError(f"{label}: lights: expected an array of tables ([[lights]]), "
                             f"found {_show(lights)}")
        kw["lights"] = tuple(
            _build(Light, _expect_table(t, label, f"lights[{i}]"), label, f"lights[{i}]", base)
            for i, t in enumerate(lights))
    try:
        scene = Scene(**kw, source=source)
    except _FieldError as e:
        raise SceneError(f"{label}: {e.key}: {e.detail}") from None
    scene.check_files()
    return scene


_LIGHT_KEY = re.compile(r"^lights\[(\d+)\]\.(.+)$")


def _set_override(raw: dict[str, Any], key: str, value: Any, label: str, text: str) -> None:
    where = f"{label}: override {text!r}"
    m = _LIGHT_KEY.match(key)
    if m:
        lights = raw.get("lights")
        if lights is None:
            lights = raw["lights"] = [_table(x) for x in _default_lights()]
        if not isinstance(lights, list):
            raise SceneError(f"{where}: lights is not an array of tables")
        i = int(m.group(1))
        if i >= len(lights):
            raise SceneError(f"{where}: expected a light index below {len(lights)}, found {i}")
        _expect_table(lights[i], label, f"lights[{i}]")[m.group(2)] = value
        return
    section, dot, sub = key.partition(".")
    if section not in _SECTION_ORDER:
        raise SceneError(f"{where}: {section}: unknown table; expected one of "
                         f"{', '.join(_SECTION_ORDER)}")
    if not dot:
        if isinstance(value, dict):  # a whole table: its paths are the command line's too
            value = {k: _cwd_path(section, k, v) for k, v in value.items()}
        raw[section] = value
        return
    if not sub:
        raise SceneError(f"{where}: expected section.key=value, found an empty key")
    if section == "lights":
        raise SceneError(f"{where}: expected lights[N].key=value, found {key!r}")
    table = _expect_table(raw.setdefault(section, {}), label, section)
    if section == "hair":
        # The hair source follows the last override: a file replaces the generator keys,
        # and a generator key replaces a file.
        for other in (_HAIR_GEN_KEYS if sub == "file" else ("file",) if sub in _HAIR_GEN_KEYS
                      else ()):
            table.pop(other, None)
    table[sub] = _cwd_path(section, sub, value)


def _cwd_path(section: str, key: str, value: Any) -> Any:
    """Relative override paths resolve against the working directory."""
    if (section, key) in _PATH_KEYS and isinstance(value, str) and value:
        return str(_resolve_path(value, Path.cwd()))
    return value


def _parse_value(text: str) -> Any:
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def _apply_overrides(raw: dict[str, Any], overrides: Mapping[str, Any] | Sequence[str],
                     label: str) -> dict[str, Any]:
    raw = copy.deepcopy(raw)
    if isinstance(overrides, Mapping):
        for key, value in overrides.items():
            if (isinstance(value, Mapping) and "." not in key and "[" not in key
                    and key in _SECTIONS):
                for sub, v in value.items():
                    _set_override(raw, f"{key}.{sub}", v, label, f"{key}.{sub}")
            else:
                _set_override(raw, key, value, label, key)
        return raw
    if isinstance(overrides, str):
        overrides = [overrides]
    for text in overrides:
        if not isinstance(text, str) or "=" not in text:
            raise SceneError(f"{label}: override {text!r}: expected section.key=value")
        key, _, value = text.partition("=")
        _set_override(raw, key.strip(), _parse_value(value.strip()), label, text)
    return raw


def load_scene(source: str | os.PathLike[str] | Mapping[str, Any] | Scene, *,
               overrides: Mapping[str, Any] | Sequence[str] | None = None) -> Scene:
    """Read and validate a scene.

    Parameters
    ----------
    source : str, path, dict or Scene
        A TOML file path (a ``str`` is always a path, never TOML text), a dict of the same
        shape (labelled ``<dict>`` in errors, relative paths against the working directory),
        or a ``Scene`` (returned with the overrides applied and its files re-checked).
    overrides : dict or list of str, optional
        ``"section.key=value"`` strings or a dict; see the module docstring.

    Raises
    ------
    SceneError
        Unreadable or invalid TOML, unknown keys, wrong types or values, missing files; the
        message starts with the file and the dotted key.
    """
    if isinstance(source, Scene):
        scene = source.with_overrides(overrides) if overrides else source
        scene.check_files()
        return scene
    if isinstance(source, Mapping):
        raw, label, base, path = copy.deepcopy(dict(source)), "<dict>", Path.cwd(), None
    elif isinstance(source, (str, os.PathLike)):
        path = Path(os.path.abspath(Path(source).expanduser()))
        label, base = str(path), path.parent
        try:
            with path.open("rb") as fh:
                raw = tomllib.load(fh)
        except FileNotFoundError:
            raise SceneError(f"{label}: scene file not found") from None
        except OSError as e:
            raise SceneError(f"{label}: cannot read scene file: {e.strerror}") from None
        except tomllib.TOMLDecodeError as e:
            raise SceneError(f"{label}: invalid TOML: {e}") from None
        except UnicodeDecodeError as e:
            raise SceneError(f"{label}: invalid TOML: not UTF-8 ({e.reason})") from None
    else:
        raise SceneError(f"load_scene: expected a path, dict or Scene, found {_show(source)}")
    if overrides:
        raw = _apply_overrides(raw, overrides, label)
    return _from_raw(raw, label, base, path)


def scene_hair_model(scene: Scene) -> Any:
    """The hair model ``scene`` draws (a ``HairModel``), read or generated, uncached and
    without a device (``Renderer.load_hair`` caches it)."""
    from marschner_wgpu import hair as hair_mod

    spec = scene.hair
    if spec.from_file:
        return hair_mod.read_hair(spec.file)
    return hair_mod.generate_hair(**spec.generator_kwargs(scene.head))
