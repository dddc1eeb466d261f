"""The sections of a scene besides the camera, each a frozen dataclass that validates itself:
``Light`` (``[[lights]]``), ``HairSpec`` (``[hair]``), ``HeadSpec`` (``[head]``), ``Material``
(``[material]``), ``RenderSettings`` (``[render]``) and ``Effects`` (``[effects]``).

Every key, its type, default and range is listed in ``docs/scene-format.md``.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from marschner_wgpu import vocabulary as V
from marschner_wgpu.errors import SceneError
from marschner_wgpu.hair.head import HEAD_MESH
from marschner_wgpu.hair.model import DEFAULT_RADIUS, DEFAULT_TAPER
from marschner_wgpu.model.params import MarschnerParams
from marschner_wgpu.scene.assets import bundled_path
from marschner_wgpu.scene.camera import unit_vector
from marschner_wgpu.scene.fields import (
    COORD_MAX,
    Invalid,
    boolean,
    check_with,
    choice,
    fail,
    file_path,
    integer,
    optional,
    plain_value,
    real,
    show,
    validate,
    vec3,
)

__all__ = [
    "HAIR_GENERATOR_KEYS",
    "LOBES",
    "Effects",
    "HairSpec",
    "HeadSpec",
    "Light",
    "Material",
    "RenderSettings",
    "default_lights",
]

#: The Marschner lobes, in canonical order (p = 0, 1, 2).
LOBES = V.LOBES


@dataclasses.dataclass(frozen=True)
class Light:
    """A directional or point light.

    ``direction`` points **from the scene toward the light** (the shading vector L);
    ``position`` is the point light's position. The field that does not apply is ``None``.
    """

    type: str = dataclasses.field(
        default="directional", metadata=check_with(choice("directional", "point"))
    )
    direction: tuple[float, float, float] | None = dataclasses.field(
        default=None, metadata=check_with(optional(vec3(nonzero=True)))
    )
    position: tuple[float, float, float] | None = dataclasses.field(
        default=None, metadata=check_with(optional(vec3()))
    )
    color: tuple[float, float, float] = dataclasses.field(
        default=(1.0, 1.0, 1.0), metadata=check_with(vec3(lo=0.0))
    )
    #: Irradiance E (directional) or radiant intensity I (point; E = I/d²).
    intensity: float = dataclasses.field(default=3.0, metadata=check_with(real(0.0, COORD_MAX)))

    #: Direction of the default key light: front (+z, toward the default eye), upper, left.
    DEFAULT_DIRECTION = (-1.0, 1.0, 1.5)

    def __post_init__(self) -> None:
        validate(self)
        if self.type == "directional":
            if self.position is not None:
                raise fail(
                    self,
                    "position",
                    'no position for a directional light (give direction, or type = "point")',
                    show(plain_value(self.position)),
                )
            if self.direction is None:
                object.__setattr__(self, "direction", Light.DEFAULT_DIRECTION)
        else:
            if self.direction is not None:
                raise fail(
                    self,
                    "direction",
                    "no direction for a point light (give position)",
                    show(plain_value(self.direction)),
                )
            if self.position is None:
                raise fail(self, "position", "a position for a point light", "none")

    def to_light(self, point: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
        """Unit vector L from ``point`` toward the light (float64)."""
        if self.type == "directional":
            return unit_vector(self.direction)  # type: ignore[arg-type]
        d = np.subtract(self.position, point)  # type: ignore[arg-type]
        n = float(np.linalg.norm(d))
        if n == 0.0:
            raise SceneError(f"Light.to_light: point {list(point)} is at the light's position")
        return d / n


HAIR_GENERATOR_KEYS = (
    "generator",
    "strands",
    "segments",
    "length",
    "curl_radius",
    "curl_frequency",
    "jitter",
    "seed",
    "scalp",
)


@dataclasses.dataclass(frozen=True)
class HairSpec:
    """Where the hair comes from: a ``.hair`` file or the procedural generator, and how thick
    its strands are.

    With ``file`` set, every generator field is ``None``. Without it, ``generator``,
    ``strands``, ``seed`` and ``scalp`` get their defaults and the shape fields left ``None``
    take ``hair.generate_hair``'s defaults. ``radius`` and ``taper`` apply to either source:
    every point without a per-point thickness in its HAIR file gets ``radius`` (scene units),
    tapered over the tip fraction ``taper`` of its strand (``HairModel.point_radius``).
    """

    file: Path | None = dataclasses.field(default=None, metadata=check_with(optional(file_path)))
    generator: str | None = dataclasses.field(
        default=None, metadata=check_with(optional(choice("straight", "wavy", "curly")))
    )
    strands: int | None = dataclasses.field(
        default=None, metadata=check_with(optional(integer(1, 1_000_000)))
    )
    segments: int | None = dataclasses.field(
        default=None, metadata=check_with(optional(integer(1, 65535)))
    )
    length: float | None = dataclasses.field(
        default=None, metadata=check_with(optional(real(0.0, lo_open=True)))
    )
    curl_radius: float | None = dataclasses.field(
        default=None, metadata=check_with(optional(real(0.0)))
    )
    curl_frequency: float | None = dataclasses.field(
        default=None, metadata=check_with(optional(real(0.0)))
    )
    jitter: float | None = dataclasses.field(default=None, metadata=check_with(optional(real(0.0))))
    seed: int | None = dataclasses.field(
        default=None, metadata=check_with(optional(integer(0, 2**63 - 1)))
    )
    scalp: str | None = dataclasses.field(
        default=None, metadata=check_with(optional(choice("head", "sphere")))
    )
    #: Strand radius at the root, scene units (a 70 µm fibre on the bundled head).
    radius: float = dataclasses.field(
        default=DEFAULT_RADIUS, metadata=check_with(real(0.0, COORD_MAX, lo_open=True))
    )
    #: Fraction of each strand's length, at the tip, over which its radius tapers; 0: none.
    taper: float = dataclasses.field(default=DEFAULT_TAPER, metadata=check_with(real(0.0, 1.0)))

    DEFAULTS = {"generator": "straight", "strands": 30000, "seed": 0, "scalp": "head"}

    def __post_init__(self) -> None:
        validate(self)
        if self.file is not None:
            for key in HAIR_GENERATOR_KEYS:
                if getattr(self, key) is not None:
                    raise fail(
                        self,
                        key,
                        "no generator keys together with file (give one or the other)",
                        show(getattr(self, key)),
                    )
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
            "n_strands": self.strands,
            "style": self.generator,
            "seed": self.seed,
            "scalp": head.mesh if self.scalp == "head" else "sphere",
            "radius": self.radius,
            "taper": self.taper,
        }
        for key in ("segments", "length", "curl_radius", "curl_frequency", "jitter"):
            if getattr(self, key) is not None:
                kw[key] = getattr(self, key)
        return kw


@dataclasses.dataclass(frozen=True)
class HeadSpec:
    """The head mesh: drawn (and occluding) when ``enabled``; also the scalp for hair."""

    mesh: Path = dataclasses.field(
        default_factory=lambda: bundled_path(HEAD_MESH), metadata=check_with(file_path)
    )
    #: Albedo (linear RGB).
    color: tuple[float, float, float] = dataclasses.field(
        default=(0.55, 0.42, 0.36), metadata=check_with(vec3(lo=0.0, hi=1.0))
    )
    enabled: bool = dataclasses.field(default=True, metadata=check_with(boolean))

    def __post_init__(self) -> None:
        validate(self)


@dataclasses.dataclass(frozen=True)
class Material:
    """Marschner parameters plus the non-physical diffuse and ambient look terms [CS]."""

    params: MarschnerParams = dataclasses.field(default_factory=MarschnerParams)
    diffuse_color: tuple[float, float, float] = dataclasses.field(
        default=(0.25, 0.15, 0.08), metadata=check_with(vec3(lo=0.0, hi=1.0))
    )
    diffuse_strength: float = dataclasses.field(default=0.2, metadata=check_with(real(0.0)))
    ambient_color: tuple[float, float, float] = dataclasses.field(
        default=(0.03, 0.03, 0.035), metadata=check_with(vec3(lo=0.0))
    )
    #: Strand opacity α_m ∈ [0, 1], times the HAIR file's per-point 1 − transparency.
    opacity: float = dataclasses.field(default=1.0, metadata=check_with(real(0.0, 1.0)))

    def __post_init__(self) -> None:
        if not isinstance(self.params, MarschnerParams):
            raise fail(self, "params", "a MarschnerParams", show(self.params))
        validate(self)


@dataclasses.dataclass(frozen=True)
class RenderSettings:
    """Image size, sampling, LUT and shading-path settings (``docs/scene-format.md``)."""

    width: int = dataclasses.field(default=512, metadata=check_with(integer(16, 4096)))
    height: int = dataclasses.field(default=512, metadata=check_with(integer(16, 4096)))
    msaa: int = dataclasses.field(default=4, metadata=check_with(choice(1, 4)))
    lut_size: int = dataclasses.field(
        default=V.DEFAULT_LUT_SIZE, metadata=check_with(integer(V.LUT_SIZE_MIN, V.LUT_SIZE_MAX))
    )
    lut_format: str = dataclasses.field(
        default=V.DEFAULT_LUT_FORMAT, metadata=check_with(choice(*V.LUT_FORMATS))
    )
    #: Linear RGB.
    background: tuple[float, float, float] = dataclasses.field(
        default=(0.05, 0.05, 0.06), metadata=check_with(vec3(lo=0.0))
    )
    #: EV stops: pixel values are scaled by 2**exposure.
    exposure: float = dataclasses.field(default=0.0, metadata=check_with(real(-20.0, 20.0)))
    shading: str = dataclasses.field(
        default="lut", metadata=check_with(choice(*V.SHADING_MODES))
    )
    shading_rate: str = dataclasses.field(
        default="fragment", metadata=check_with(choice(*V.SHADING_RATES))
    )
    lut_filter: str = dataclasses.field(
        default=V.DEFAULT_LUT_FILTER, metadata=check_with(choice(*V.LUT_FILTERS))
    )
    n_axis: str = dataclasses.field(
        default=V.DEFAULT_N_AXIS, metadata=check_with(choice(*V.N_AXES))
    )
    supersample: int = dataclasses.field(
        default=1, metadata=check_with(integer(1, V.SUPERSAMPLE_MAX))
    )
    #: How strands are rasterised (``marschner_wgpu.plan.primitive.PRIMITIVES``).
    primitive: str = dataclasses.field(
        default="auto", metadata=check_with(choice("auto", "line", "ribbon"))
    )

    def __post_init__(self) -> None:
        validate(self)

    @property
    def exposure_scale(self) -> float:
        """Linear multiplier 2**exposure."""
        return 2.0**self.exposure


def _lobes(v: Any) -> tuple[str, ...]:
    """Checker of ``Effects.lobes``: distinct names from ``LOBES``, stored in that order."""
    expected = f"an array of distinct lobe names from {json.dumps(list(LOBES))}"
    if isinstance(v, (str, bytes)) or not isinstance(v, Sequence):
        raise Invalid(expected)
    if any(not isinstance(x, str) or x not in LOBES for x in v) or len(set(v)) != len(v):
        raise Invalid(expected)
    return tuple(name for name in LOBES if name in v)


@dataclasses.dataclass(frozen=True)
class Effects:
    """Switchable parts of the image.

    Extension point: a new effect is one field with ``metadata=check_with(...)``; loading,
    validation, ``to_dict``, overrides and error messages follow from the field.
    """

    lobes: tuple[str, ...] = dataclasses.field(default=LOBES, metadata=check_with(_lobes))
    diffuse: bool = dataclasses.field(default=False, metadata=check_with(boolean))
    ambient: bool = dataclasses.field(default=True, metadata=check_with(boolean))
    auto_cull: bool = dataclasses.field(default=True, metadata=check_with(boolean))
    #: Hair self-shadowing: "auto" (deep opacity maps when every light is directional and the
    #: shading is Marschner's, else none: marschner_wgpu.plan.shadows), "none", "opacity",
    #: "deep".
    shadows: str = dataclasses.field(
        default="auto", metadata=check_with(choice(*V.SHADOW_MODES))
    )
    #: Side of each light's square shadow maps, texels (marschner_wgpu.passes.shadow_maps).
    shadow_resolution: int = dataclasses.field(default=512, metadata=check_with(integer(16, 4096)))
    #: Opacity planes per light: 4, 8, 12 or 16; absent: 16 ("opacity") or 4 ("deep").
    shadow_layers: int | None = dataclasses.field(
        default=None, metadata=check_with(optional(choice(4, 8, 12, 16)))
    )
    #: κ, a calibration factor of the strand count n in front of a receiver (T = exp(−κ·n));
    #: 1 is physical: n counts the strands a light ray crosses (strand radius over texel size).
    shadow_kappa: float = dataclasses.field(default=1.0, metadata=check_with(real(0.01, 10.0)))
    #: Total depth of the deep opacity layers behind the first hair, scene units.
    shadow_deep_depth: float = dataclasses.field(
        default=0.25, metadata=check_with(real(0.0, COORD_MAX, lo_open=True))
    )
    #: Multiple scattering: "dual" (dual scattering [Z08], when its bound says it shows) or
    #: "none" (single scattering only).
    multiple_scattering: str = dataclasses.field(
        default="dual", metadata=check_with(choice("none", "dual"))
    )
    #: Where the smooth terms (strand count n, multiple scattering, diffuse, environment) are
    #: evaluated at render.shading_rate = "fragment": "vertex" (interpolated; the sharp single
    #: scattering stays per fragment) or "fragment" (plan.evaluation).
    smooth_rate: str = dataclasses.field(
        default="vertex", metadata=check_with(choice(*V.SMOOTH_RATES))
    )
    #: How the multiple-scattering response F(S = 0) is evaluated: "table" (baked over
    #: (θ_i, θ_r, n), one texture sample) or "analytic" (8 dual-table reads and the widened
    #: lobes per evaluation) (plan.evaluation).
    dual_response: str = dataclasses.field(
        default="table", metadata=check_with(choice(*V.DUAL_RESPONSES))
    )

    def __post_init__(self) -> None:
        validate(self)

    @property
    def lobe_mask(self) -> int:
        """Bit p set for each enabled lobe p (R = 1, TT = 2, TRT = 4): a WGSL override value."""
        return sum(1 << LOBES.index(name) for name in self.lobes)


def default_lights() -> tuple[Light, ...]:
    """The lights of a scene without ``[[lights]]``: one directional key light."""
    return (Light(),)
