"""What ``bench accuracy`` measures, as data: the scenes, our variants, Mitsuba's rows.

A new knob is one more :class:`Variant` in :data:`OURS` (scene overrides, as ``--set``
writes them): no code. A variant whose keys this tree's scene format does not know (a knob
another branch adds) becomes a row with status ``n/a: …``, never an error; a variant the
renderer refuses (e.g. a format the device cannot filter) becomes ``error: …``.
"""

from __future__ import annotations

import dataclasses

__all__ = ["COMBOS", "FORCED", "FULL", "HAIR_ONLY", "MITSUBA_BOUNCES", "OURS", "QUICK",
           "SCENES", "Mode", "SceneCase", "Variant", "variants"]

#: Our look terms that Mitsuba has no counterpart for, off on both sides of every scene.
FORCED = ("effects.ambient=false", "effects.diffuse=false")
#: The hair alone: no head, black background.
HAIR_ONLY = ("head.enabled=false", "render.background=[0.0, 0.0, 0.0]")


@dataclasses.dataclass(frozen=True)
class SceneCase:
    """One scene of the sweep: a bundled scene name (``default`` → ``bundled:scenes/
    default.toml``) plus overrides (after :data:`FORCED`); ``quick``: part of ``--quick``."""

    name: str
    source: str
    overrides: tuple[str, ...] = ()
    quick: bool = False
    note: str = ""


#: The scenes, in order.
SCENES: list[SceneCase] = [
    SceneCase("hair", "default", HAIR_ONLY, quick=True,
              note="the default scene's straight brown hair, head off, black background"),
    SceneCase("head", "default", (), note="the default scene, head on"),
    SceneCase("backlit", "backlit", (), note="wavy blond hair lit from behind, head on"),
    SceneCase("curly", "default", (*HAIR_ONLY, "hair.style='curly'"),
              note="the default scene with the curly style, head off, black background"),
]


@dataclasses.dataclass(frozen=True)
class Variant:
    """One of our configurations: ``overrides`` on top of the scene; ``strands``, when set,
    multiplies the scene's ``hair.strands`` (fewer hairs: a different head of hair, held
    against the reference of the full count); ``drawn``, when set, multiplies the strands the
    level of detail draws (``hair.lod_budget`` set to that share of min(strands, budget): the
    same head of hair, fewer and wider strands). ``knob`` groups rows in the tables;
    ``quick``: part of ``--quick``."""

    name: str
    overrides: tuple[str, ...] = ()
    knob: str = ""
    quick: bool = False
    strands: float | None = None
    drawn: float | None = None


def _v(name: str, knob: str, *overrides: str, quick: bool = False,
       strands: float | None = None, drawn: float | None = None) -> Variant:
    return Variant(name, tuple(overrides), knob, quick, strands, drawn)


#: Every knob one at a time around the scene's defaults (the first row is the default).
OURS: list[Variant] = [
    _v("default", "default", quick=True),
    # LUT
    _v("lut 64²", "lut_size", "render.lut_size=64", quick=True),
    _v("lut 128²", "lut_size", "render.lut_size=128"),
    _v("lut 512²", "lut_size", "render.lut_size=512"),
    _v("lut rgba32float", "lut_format", "render.lut_format='rgba32float'"),
    _v("lut nearest", "lut_filter", "render.lut_filter='nearest'"),
    _v("N axis cos φ", "n_axis", "render.n_axis='cos_phi'"),
    _v("supersample 2", "supersample", "render.supersample=2"),
    _v("analytic", "shading", "render.shading='analytic'", quick=True),
    # where the terms are evaluated
    _v("shading_rate vertex", "shading_rate", "render.shading_rate='vertex'", quick=True),
    _v("smooth_rate fragment", "smooth_rate", "effects.smooth_rate='fragment'", quick=True),
    _v("dual response analytic", "dual_response", "effects.dual_response='analytic'"),
    # visibility of the strands from the eye
    _v("visibility weighted", "visibility", "effects.visibility='weighted'", quick=True),
    # rasterisation
    _v("primitive line", "primitive", "render.primitive='line'"),
    _v("primitive ribbon", "primitive", "render.primitive='ribbon'"),
    _v("msaa 1", "msaa", "render.msaa=1", quick=True),
    # shadows: mode × resolution × planes
    _v("shadows none", "shadows", "effects.shadows='none'", quick=True),
    _v("shadows opacity", "shadows", "effects.shadows='opacity'", quick=True),
    _v("shadows opacity 8 planes", "shadows", "effects.shadows='opacity'",
       "effects.shadow_layers=8"),
    _v("shadows deep 256", "shadows", "effects.shadows='deep'",
       "effects.shadow_resolution=256", quick=True),
    _v("shadows deep 512", "shadows", "effects.shadows='deep'",
       "effects.shadow_resolution=512"),
    _v("shadows deep 8 planes", "shadows", "effects.shadows='deep'", "effects.shadow_layers=8"),
    _v("shadows deep 4 planes", "shadows", "effects.shadows='deep'", "effects.shadow_layers=4"),
    _v("shadow strands every 2nd", "shadows", "effects.shadow_strand_step=2"),
    _v("shadow strands every 4th", "shadows", "effects.shadow_strand_step=4"),
    # multiple scattering
    _v("multiple scattering none", "multiple_scattering",
       "effects.multiple_scattering='none'", quick=True),
    # level of detail: the same hair drawn as fewer, wider strands, or every strand
    _v("lod drawn ×0.5", "lod", drawn=0.5, quick=True),
    _v("lod drawn ×0.25", "lod", drawn=0.25),
    _v("lod full", "lod", "hair.lod='full'"),
    # strand count (the scene's hair.strands times a factor: a thinner head of hair)
    _v("strands ×0.5", "strands", strands=0.5, quick=True),
]

#: Combinations of knobs that are candidates for the front (cheap corners).
COMBOS: list[Variant] = [
    _v("no shadows, no MS", "combo", "effects.shadows='none'",
       "effects.multiple_scattering='none'", quick=True),
    _v("opacity shadows, msaa 1", "combo", "effects.shadows='opacity'", "render.msaa=1"),
    _v("deep 256, msaa 1, lut 64²", "combo", "effects.shadows='deep'",
       "effects.shadow_resolution=256", "render.msaa=1", "render.lut_size=64", quick=True),
    _v("vertex rate, msaa 1", "combo", "render.shading_rate='vertex'", "render.msaa=1"),
    _v("lod drawn ×0.5, msaa 1", "combo", "render.msaa=1", drawn=0.5),
    _v("lod drawn ×0.5, deep 512, 8 planes", "combo", "effects.shadow_resolution=512",
       "effects.shadow_layers=8", drawn=0.5),
]


@dataclasses.dataclass(frozen=True)
class Mode:
    """Sizes of a run: image side, the scene's strand count (None: the scene's own), the
    converged reference's samples (split over two seeds), Mitsuba's spp rows, the spp of the
    2-bounce row, and repeats of our timed frames."""

    name: str
    size: int
    strands: int | None
    reference_spp: int
    spp: tuple[int, ...]
    bounces_spp: int
    repeats: int


#: ``--quick``: 128², 6000 strands, a 256-spp reference (2 × 128).
QUICK = Mode("quick", 128, 6000, 256, (1, 4, 16, 64), 16, 3)
#: The full run: 256², the scenes' own strand counts, a 512-spp reference (2 × 256).
FULL = Mode("full", 256, None, 512, (1, 4, 16, 64, 256), 64, 5)
#: Mitsuba ``max_depth`` of the reference and the spp rows, and of the single-scattering row.
MITSUBA_BOUNCES = (32, 2)


def variants(quick: bool) -> list[Variant]:
    """Our rows of a run, in order."""
    return [v for v in (*OURS, *COMBOS) if v.quick or not quick]
