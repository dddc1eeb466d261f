"""A path-traced reference: the scene rendered by Mitsuba 3 (optional extra ``[reference]``),
and comparisons of two renders.

Modules
-------
``material``
    ``MarschnerParams`` → Mitsuba's ``hair`` BSDF (Chiang 2016), with the table of what maps
    and what cannot.
``mitsuba_scene``
    A ``Scene`` as Mitsuba XML plus a curve file (no Mitsuba needed to write them).
``render``
    ``reference_render``: one render per subprocess (``worker``), a ``ReferenceResult``
    shaped like our ``RenderResult`` (``hdr`` before exposure, ``image``).
``compare``
    Per-channel means over hair pixels, ratios, chromaticity, FLIP, a diff image;
    ``strand_coverage`` for coverage-normalised radiance of sub-pixel strands.

Mitsuba is imported only in the worker process (and checked for, through
``marschner_wgpu.extras.require``, before any work). ``docs/reference.md`` has the details.
"""

from __future__ import annotations

from marschner_wgpu.pathtrace.compare import Comparison, compare_renders, load_render
from marschner_wgpu.pathtrace.material import hair_bsdf, unmapped_differences
from marschner_wgpu.pathtrace.mitsuba_scene import (
    DEFAULT_MAX_DEPTH,
    DEFAULT_RADIUS,
    SINGLE_SCATTERING,
    write_mitsuba_scene,
)
from marschner_wgpu.pathtrace.render import ReferenceResult, reference_render, require_mitsuba

__all__ = [
    "DEFAULT_MAX_DEPTH",
    "DEFAULT_RADIUS",
    "SINGLE_SCATTERING",
    "Comparison",
    "ReferenceResult",
    "compare_renders",
    "hair_bsdf",
    "load_render",
    "reference_render",
    "require_mitsuba",
    "unmapped_differences",
    "write_mitsuba_scene",
]
