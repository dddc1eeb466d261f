"""The names that several modules share, defined once, and the checks built on them.

This is the lowest floor of the package: it imports nothing from marschner_wgpu except
:mod:`marschner_wgpu.errors` (and nothing heavy at all), so every module, the cheap CLI
registration included, may import it. A module that uses a name re-exports it under its old
name where users import it from there (``lut.N_AXES``, ``bake.FORMATS``, ``plan.LOBES`` ...).

The ``check_*`` helpers validate a user-supplied argument and raise
:class:`~marschner_wgpu.errors.ArgumentError` (a ``MarschnerError`` and a ``ValueError``) whose
message names the argument, what was expected and what was found. Scenes keep their own
checkers (a ``SceneError`` that names the TOML key) but take their options from here.
"""

from __future__ import annotations

import numbers
from collections.abc import Iterable, Sequence
from typing import Any, TypeVar

from marschner_wgpu.errors import ArgumentError

__all__ = [
    "ABSORPTION_MODES",
    "DEFAULT_LUT_FILTER",
    "DEFAULT_LUT_FORMAT",
    "DEFAULT_LUT_SIZE",
    "DEFAULT_N_AXIS",
    "DEFAULT_LONGITUDINAL",
    "LOBES",
    "LONGITUDINAL_MODES",
    "LONGITUDINAL_UNMARKED",
    "LUT_FILTERS",
    "LUT_FORMATS",
    "LUT_SIZE_MAX",
    "LUT_SIZE_MIN",
    "N_AXES",
    "N_AXIS_UNMARKED",
    "SHADING_CODES",
    "SHADING_MODES",
    "SHADING_RATES",
    "SMOOTH_RATES",
    "VISIBILITY_MODES",
    "SHADOW_MODES",
    "SHADOW_RASTERS",
    "EYE_RASTERS",
    "SUPERSAMPLE_MAX",
    "TRT_MODES",
    "check_choice",
    "check_int",
    "check_lobes",
    "check_lut_format",
    "check_lut_size",
    "check_n_axis",
    "check_supersample",
]

T = TypeVar("T")

# ---- the model ----------------------------------------------------------------------------

#: Marschner lobe names in channel order p = 0, 1, 2 (bake, plan, scene ``effects.lobes``,
#: the WGSL ``MW_LOBE_*`` overrides and the lobe mask bit p).
LOBES = ("R", "TT", "TRT")
#: ``MarschnerParams.trt``: the full [M03] §4.3 caustic TRT, or the plain N_P(2) (params).
TRT_MODES = ("caustic", "plain")
#: ``MarschnerParams.absorption``: path length inside the fibre (params, reference).
ABSORPTION_MODES = ("chord", "paper")
#: ``MarschnerParams.longitudinal``: the longitudinal term M_p and its normalisation (params,
#: reference, the WGSL ``MW_LONGITUDINAL_*`` codes, which are the indices here).
#: "energy_conserving": d'Eon et al. 2011, normalised over the outgoing direction, with
#: S = Σ M_p N_p / cos θ_d; "paper": the unit-area Gaussian over θ_h of [M03] as printed,
#: S = Σ M_p N_p / cos²θ_d (about twice as bright: docs/model.md).
LONGITUDINAL_MODES = ("energy_conserving", "paper")
#: ``longitudinal`` of new parameters when none is given (params, scenes, CLI).
DEFAULT_LONGITUDINAL = "energy_conserving"
#: ``longitudinal`` of a parameters JSON that does not say (``MarschnerParams.from_json``):
#: JSON written before the field existed — the ``params_json`` of older LUT files, params
#: files — was made with the paper's M. This is the file contract, not a default.
LONGITUDINAL_UNMARKED = "paper"

# ---- LUTs (docs/lut-format.md) -------------------------------------------------------------

#: Texels per LUT axis, inclusive bounds (lut, bake, scene ``render.lut_size``, CLI).
LUT_SIZE_MIN = 16
LUT_SIZE_MAX = 2048
#: Texels per axis of a new bake when none is asked for (bake, lut, scene, CLI).
DEFAULT_LUT_SIZE = 256
#: GPU LUT texture formats: rgba16float is filterable in core WebGPU, rgba32float needs
#: ``float32-filterable`` for linear filtering (bake, render, scene ``render.lut_format``, CLI).
LUT_FORMATS = ("rgba16float", "rgba32float")
#: Format of a new bake or upload when none is asked for (bake, render, scene, CLI).
DEFAULT_LUT_FORMAT = "rgba16float"
#: LUT sampler filters (scene ``render.lut_filter``, render, plan).
LUT_FILTERS = ("linear", "nearest")
#: Filter when none is asked for (scene).
DEFAULT_LUT_FILTER = "linear"
#: First axis of the N LUT: cos φ ∈ [−1, 1] or φ/π ∈ [0, 1] (lut, bake, render, scene, CLI).
N_AXES = ("cos_phi", "phi")
#: N axis of a new bake when none is asked for: φ, the knee of the measured accuracy sweep
#: (README "What accuracy costs", docs/accuracy.md) and the scenes' default (bake, lut, scene,
#: CLI). Every default agrees, so LUTs baked with defaults render the default scene.
DEFAULT_N_AXIS = "phi"
#: N axis of a LUT file (or LUT object) that does not say: files without an ``n_axis`` key
#: were written by v0.1 with a cos φ axis. This is the file contract, not a default (lut,
#: render).
N_AXIS_UNMARKED = "cos_phi"
#: Largest k of k×k sub-texel supersampling of N_TT and N_TRT; the smallest is 1 (lut, bake,
#: scene ``render.supersample``).
SUPERSAMPLE_MAX = 8

# ---- shading -------------------------------------------------------------------------------

#: Scene ``render.shading`` values (scene, render, CLI help).
SHADING_MODES = ("lut", "analytic", "kajiya-kay")
#: ``MW_SHADING`` override value of the hair pass per shading mode (``bind_hair.wgsl``);
#: "flat" is a plan-only baseline for the benchmarks (plan, bench).
SHADING_CODES = {"flat": 0, "kajiya-kay": 1, "lut": 2, "analytic": 3}
#: Scene ``render.shading_rate`` values (scene, plan, render).
SHADING_RATES = ("fragment", "vertex")
#: Scene ``effects.smooth_rate`` values (scene, plan.evaluation).
SMOOTH_RATES = ("vertex", "fragment")
#: Scene ``effects.dual_response`` values (scene, plan.evaluation).
DUAL_RESPONSES = ("table", "analytic")
#: Scene ``effects.visibility`` values (scene, plan.visibility).
VISIBILITY_MODES = ("eye", "weighted")
#: Scene ``effects.shadows`` values (scene, plan, passes.shadow_maps).
SHADOW_MODES = ("auto", "none", "opacity", "deep")
#: How the deep maps' light-space passes draw the hair (effects.shadow_raster,
#: plan.shadows.plan_raster): "auto", "compute" (a splat in compute), "lines".
SHADOW_RASTERS = ("auto", "compute", "lines")
#: How the eye visibility planes are built (effects.eye_raster, plan.visibility): the same
#: choices.
EYE_RASTERS = SHADOW_RASTERS


# ---- checks --------------------------------------------------------------------------------

def _same_kind(value: Any, option: Any) -> bool:
    """``value`` may stand for ``option``: same type family, and a bool is never an int."""
    if isinstance(value, bool) != isinstance(option, bool):
        return False
    return isinstance(value, type(option)) or (
        isinstance(option, numbers.Integral) and isinstance(value, numbers.Integral))


def check_choice(name: str, value: Any, options: Sequence[T]) -> T:
    """Return the option equal to ``value`` (the canonical object, e.g. a plain ``str`` for a
    NumPy string); else raise :class:`ArgumentError`.

    >>> check_choice("n_axis", "phi", N_AXES)
    'phi'
    >>> check_choice("axis", "x", N_AXES)
    Traceback (most recent call last):
    ...
    marschner_wgpu.errors.ArgumentError: axis = 'x' is invalid: expected one of ('cos_phi', 'phi')
    """
    for option in options:
        if _same_kind(value, option) and value == option:
            return option
    raise ArgumentError(f"{name} = {value!r} is invalid: expected one of {tuple(options)}")


def check_int(name: str, value: Any, lo: int, hi: int) -> int:
    """Return ``value`` as an ``int`` when it is an integer (not a bool; NumPy integers
    accepted) in [lo, hi]; else raise :class:`ArgumentError`."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or not (
            lo <= int(value) <= hi):
        raise ArgumentError(f"{name} = {value!r} is invalid: expected an integer from {lo} "
                            f"to {hi}")
    return int(value)


def check_lut_size(name: str, value: Any) -> int:
    """One LUT axis size, :data:`LUT_SIZE_MIN` … :data:`LUT_SIZE_MAX`."""
    return check_int(name, value, LUT_SIZE_MIN, LUT_SIZE_MAX)


def check_supersample(value: Any) -> int:
    """The supersampling factor k, 1 … :data:`SUPERSAMPLE_MAX`."""
    return check_int("supersample", value, 1, SUPERSAMPLE_MAX)


def check_n_axis(value: Any) -> str:
    """An N-axis name, one of :data:`N_AXES`."""
    return check_choice("n_axis", value, N_AXES)


def check_lut_format(value: Any) -> str:
    """A LUT texture format, one of :data:`LUT_FORMATS`."""
    return check_choice("format", value, LUT_FORMATS)


def check_lobes(value: Iterable[str]) -> tuple[str, ...]:
    """Distinct lobe names from :data:`LOBES`, returned in canonical order.

    >>> check_lobes(["TRT", "R"])
    ('R', 'TRT')
    """
    if isinstance(value, (str, bytes)):
        raise ArgumentError(f"lobes = {value!r} is invalid: expected a sequence of names from "
                            f"{LOBES}, e.g. ('R', 'TT')")
    try:
        given = list(value)
    except TypeError:
        raise ArgumentError(f"lobes = {value!r} is invalid: expected a sequence of names from "
                            f"{LOBES}, e.g. ('R', 'TT')") from None
    bad = [x for x in given if not isinstance(x, str) or x not in LOBES]
    if bad or len(set(given)) != len(given):
        raise ArgumentError(f"lobes = {tuple(given)!r} is invalid: expected distinct names "
                            f"from {LOBES}")
    return tuple(x for x in LOBES if x in given)
