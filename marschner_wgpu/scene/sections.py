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
from marschner_wgpu.extras import require
from marschner_wgpu.hair.head import HEAD_MESH
from marschner_wgpu.hair.model import DEFAULT_RADIUS, DEFAULT_TAPER
from marschner_wgpu.hair.styles import DEFAULT_STYLE, STYLE_NAMES
from marschner_wgpu.hair.usd import is_usd_path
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
    "HAIR_FILE_KEYS",
    "HAIR_GENERATOR_KEYS",
    "HAIR_STYLE_KEYS",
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
    "style",
    "guides",
    "clump",
    "frizz",
    "length_variation",
)
#: Keys that only a ``hair.style`` takes (not ``hair.generator``).
HAIR_STYLE_KEYS = ("guides", "clump", "frizz", "length_variation")
#: Shape keys of ``hair.style`` that override the style's controls (``GroomStyle`` fields).
_STYLE_CONTROLS = ("length", "curl_radius", "curl_frequency", *HAIR_STYLE_KEYS)


#: The keys of a hair file: a generator key drops them (``scene.overrides``).
HAIR_FILE_KEYS = ("file", "prim", "time")


def _prim_path(v: Any) -> str:
    """Checker of ``hair.prim``: an absolute USD prim path."""
    if not isinstance(v, str) or not v.startswith("/") or len(v) < 2:
        raise Invalid('an absolute USD prim path such as "/groom/curves"')
    return v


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
    #: A named hairstyle (``hair.styles.STYLES``), grown by ``hair.groom.groom_hair``; the
    #: default when neither ``file`` nor ``generator`` is given.
    style: str | None = dataclasses.field(
        default=None, metadata=check_with(optional(choice(*STYLE_NAMES)))
    )
    #: Style controls overriding the style's (``GroomStyle``; ``hair.style`` only).
    guides: int | None = dataclasses.field(
        default=None, metadata=check_with(optional(integer(8, 4096)))
    )
    clump: float | None = dataclasses.field(
        default=None, metadata=check_with(optional(real(0.0, 1.0)))
    )
    frizz: float | None = dataclasses.field(
        default=None, metadata=check_with(optional(real(0.0, 10.0)))
    )
    length_variation: float | None = dataclasses.field(
        default=None, metadata=check_with(optional(real(0.0, 0.95)))
    )
    #: Level of detail (``plan.lod``): "auto" draws ``strands / k`` strands ``k`` times as
    #: wide when the count is over ``lod_budget`` (styled hair); "full" draws every strand.
    lod: str = dataclasses.field(default="auto", metadata=check_with(choice("auto", "full")))
    #: Most strands drawn per frame under ``lod = "auto"``.
    lod_budget: int = dataclasses.field(
        default=30000, metadata=check_with(integer(100, 1_000_000))
    )
    #: Strand radius at the root, scene units (a 70 µm fibre on the bundled head).
    radius: float = dataclasses.field(
        default=DEFAULT_RADIUS, metadata=check_with(real(0.0, COORD_MAX, lo_open=True))
    )
    #: Fraction of each strand's length, at the tip, over which its radius tapers; 0: none.
    taper: float = dataclasses.field(default=DEFAULT_TAPER, metadata=check_with(real(0.0, 1.0)))
    #: USD files only (docs/usd.md): the one BasisCurves prim to read, and the time code.
    prim: str | None = dataclasses.field(default=None, metadata=check_with(optional(_prim_path)))
    time: float | None = dataclasses.field(default=None, metadata=check_with(optional(real())))

    DEFAULTS = {"generator": "straight", "strands": 30000, "seed": 0, "scalp": "head"}
    #: Defaults of styled hair (the default when neither file nor generator is given): a real
    #: head's count (100k–150k hairs), drawn under the level of detail.
    STYLE_DEFAULTS = {"style": DEFAULT_STYLE, "strands": 120000, "seed": 0, "scalp": "head"}

    def __post_init__(self) -> None:
        validate(self)
        usd = self.file is not None and is_usd_path(self.file)
        for key in ("prim", "time"):
            if getattr(self, key) is not None and not usd:
                raise fail(self, key, "a USD hair.file (.usd, .usda, .usdc, .usdz) with it",
                           "no hair.file" if self.file is None else f"file {show(self.file)}")
        if usd:  # a missing extra is one line now, before anything is read or rendered
            require("pxr", f"hair.file {self.file}")
        if self.file is not None:
            for key in HAIR_GENERATOR_KEYS:
                if getattr(self, key) is not None:
                    raise fail(
                        self,
                        key,
                        "no generator keys together with file (give one or the other)",
                        show(getattr(self, key)),
                    )
        elif self.generator is not None or (self.style is None and self.scalp == "sphere"):
            # A sphere scalp without a style keeps the generator (a style needs the head).
            if self.style is not None:
                raise fail(self, "style", "either generator or style, not both",
                           show(self.style))
            for key in HAIR_STYLE_KEYS:
                if getattr(self, key) is not None:
                    raise fail(self, key, "no style control with hair.generator (give "
                               "hair.style instead)", show(getattr(self, key)))
            for key, value in HairSpec.DEFAULTS.items():
                if getattr(self, key) is None:
                    object.__setattr__(self, key, value)
        else:
            for key, value in HairSpec.STYLE_DEFAULTS.items():
                if getattr(self, key) is None:
                    object.__setattr__(self, key, value)
            if self.jitter is not None:
                raise fail(self, "jitter", "no jitter with hair.style (it belongs to "
                           "hair.generator)", show(self.jitter))
            if self.scalp != "head":
                raise fail(self, "scalp", '"head" with hair.style (the hairline is on the '
                           "head)", show(self.scalp))

    @property
    def from_file(self) -> bool:
        """True when the hair is read from ``file``."""
        return self.file is not None

    @property
    def styled(self) -> bool:
        """True when the hair is a named style (``hair.groom.groom_hair``)."""
        return self.style is not None

    def style_kwargs(self, head: HeadSpec, level: int = 1) -> dict[str, Any]:
        """Keyword arguments for ``hair.groom.groom_hair`` at level of detail ``level``:
        ``strands / level`` strands (at least 1) of ``level`` × the radius (``plan.lod``)."""
        if self.style is None:
            raise SceneError("HairSpec.style_kwargs: the hair is not a hair.style")
        level = int(level)
        kw: dict[str, Any] = {
            "n_strands": max(1, round(self.strands / level)),  # type: ignore[operator]
            "style": self.style,
            "seed": self.seed,
            "mesh": head.mesh,
            "radius": self.radius * level,
            "taper": self.taper,
        }
        if self.segments is not None:
            kw["segments"] = self.segments
        for key in _STYLE_CONTROLS:
            if getattr(self, key) is not None:
                kw[key] = getattr(self, key)
        return kw

    def generator_kwargs(self, head: HeadSpec) -> dict[str, Any]:
        """Keyword arguments for ``hair.generate_hair`` (``scalp`` "head" → ``head.mesh``)."""
        if self.file is not None:
            raise SceneError(f"HairSpec.generator_kwargs: hair comes from file {self.file}")
        if self.style is not None:
            raise SceneError(f"HairSpec.generator_kwargs: the hair is hair.style = "
                             f"{self.style!r} (style_kwargs)")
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
        if is_usd_path(self.mesh):  # "groom.usda#/head": a missing extra is one line now
            require("pxr", f"head.mesh {self.mesh}")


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
    shadow_resolution: int = dataclasses.field(default=1024, metadata=check_with(integer(16, 4096)))
    #: Opacity planes per light: 4, 8, 12 or 16; absent: 16 ("opacity") or 4 ("deep").
    shadow_layers: int | None = dataclasses.field(
        default=None, metadata=check_with(optional(choice(4, 8, 12, 16)))
    )
    #: κ, a calibration factor of the strand count n in front of a receiver (T = exp(−κ·n));
    #: 1 is physical: n counts the strands a light ray crosses (strand radius over texel size).
    shadow_kappa: float = dataclasses.field(default=1.0, metadata=check_with(real(0.01, 10.0)))
    #: The shadow maps draw every k-th drawn strand, each counting k times (so the expected
    #: strand count n is kept; its spread across texels grows): 1 (every strand), 2, 4 or 8.
    #: k× fewer light-space segments (lines or the splat; plan.shadows, docs/shadows.md).
    shadow_strand_step: int = dataclasses.field(default=1, metadata=check_with(choice(1, 2, 4, 8)))
    #: How the deep maps' light-space passes draw the hair: "auto" (compute where the slices
    #: fit WebGPU's default 128 MiB storage binding, else lines), "compute" (a compute shader
    #: walks each segment's texels and adds to u32 slices with atomics; a resolve writes the
    #: planes), "lines" (rasterised line strips, blended into ≤ 4 rgba16float targets).
    #: plan.shadows, docs/shadows.md.
    shadow_raster: str = dataclasses.field(
        default="auto", metadata=check_with(choice(*V.SHADOW_RASTERS))
    )
    #: Total depth of the deep opacity layers behind the first hair, scene units.
    shadow_deep_depth: float = dataclasses.field(
        default=0.25, metadata=check_with(real(0.0, COORD_MAX, lo_open=True))
    )
    #: Deep maps: each plane spacing is this many times the one before, g in [1, 2] (1:
    #: evenly spaced planes, [YK08]'s layers; > 1: fine planes just behind the first hair
    #: that still reach hair far behind it, with a longer shadow_deep_depth; docs/shadows.md,
    #: "Plane placement").
    shadow_deep_growth: float = dataclasses.field(
        default=1.0, metadata=check_with(real(1.0, 2.0))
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
    #: How the coverage-weighted strands of a pixel share its colour: "eye" (each fragment
    #: weighted by its visibility from the eye, from deep opacity planes built from the
    #: camera; hidden fragments are not shaded) or "weighted" ([MB13]'s depth weight alone)
    #: (plan.visibility).
    visibility: str = dataclasses.field(
        default="eye", metadata=check_with(choice(*V.VISIBILITY_MODES))
    )
    #: Depth of the eye visibility planes behind each pixel's first hair, scene units.
    visibility_depth: float = dataclasses.field(
        default=0.1, metadata=check_with(real(0.0, COORD_MAX, lo_open=True))
    )
    #: How the eye planes of visibility = "eye" are built: "auto" (compute for line strands
    #: where the slices fit WebGPU's default 128 MiB storage binding, else the rasterised
    #: passes), "compute" (a compute shader splats each segment's pixels into u32 slices with
    #: atomics; a resolve writes the first depth and the planes), "lines" (the rasterised
    #: eye_depth and eye_opacity passes). plan.visibility, docs/coverage.md.
    eye_raster: str = dataclasses.field(
        default="auto", metadata=check_with(choice(*V.EYE_RASTERS))
    )

    def __post_init__(self) -> None:
        validate(self)

    @property
    def lobe_mask(self) -> int:
        """Bit p set for each enabled lobe p (R = 1, TT = 2, TRT = 4): a WGSL override value."""
        return sum(1 << LOBES.index(name) for name in self.lobes)


#: The rim light of a scene without ``[[lights]]``: behind the head, upper right.
DEFAULT_RIM = {"direction": (0.7, 0.6, -1.0), "color": (1.0, 0.95, 0.9), "intensity": 2.5}


def default_lights() -> tuple[Light, ...]:
    """The lights of a scene without ``[[lights]]``: a directional key light (front, upper
    left) and a rim light behind the head (``DEFAULT_RIM``)."""
    return (Light(), Light(**DEFAULT_RIM))
