"""Marschner parameters: one frozen dataclass, range-checked, hashable, JSON round-trip exact.

The fields follow [M03] Table 1 (see ``../shared/MODEL-SPEC.md`` §9). Angles are in degrees in
the dataclass (that is how Table 1 and every artist-facing tool states them); the ``*_rad``
properties give radians, which is what every formula uses.

References
----------
[M03] Marschner, Jensen, Cammarano, Worley, Hanrahan, "Light Scattering from Human Hair
      Fibers", SIGGRAPH 2003, Table 1 and §5.2.
[C16] Chiang, Bitterli, Tappan, Burley, "A Practical and Controllable Hair and Fur Model for
      Production Path Tracing", EGSR 2016 (melanin absorption coefficients, as in pbrt-v4).
[D11] d'Eon, Francois, Hill, Letteri, Aubry, "An Energy-Conserving Hair Reflectance Model",
      EGSR 2011 (the energy-conserving longitudinal term).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from typing import Any, Literal

from marschner_wgpu import vocabulary
from marschner_wgpu.errors import ParamsError

__all__ = [
    "BETA_R_MIN_DEG",
    "ECCENTRICITY_MIN",
    "ETA_MAX",
    "MarschnerParams",
    "TRT_MODES",
    "ABSORPTION_MODES",
    "LONGITUDINAL_MODES",
    "EUMELANIN_SIGMA_A",
    "PHEOMELANIN_SIGMA_A",
]

#: Smallest accepted R lobe width β_R, degrees. Below it β_TT = β_R/2 < 0.25° and the M lobes
#: are narrower than one texel of a 256-texel θ axis (≈ 0.71°, LUT format 2): no LUT could hold
#: them, and M_TT would peak above 90 per radian. Measured hair lies at 5°–10° [M03].
BETA_R_MIN_DEG = 0.5
#: Largest accepted index of refraction. Keratin is 1.55; the bound only keeps the Bravais
#: indices and Fresnel terms in a range the f32 shaders were tested on.
ETA_MAX = 3.0
#: Largest accepted absorption per unit radius. exp(-2·1e4) underflows to exactly 0 in f32
#: and f64, so larger values cannot change any result; refusing them catches unit mistakes.
SIGMA_A_MAX = 1.0e4
#: Smallest accepted eccentricity a. η*₂ = 2(η − 1)/a² − η + 2 [M03 §5.2.3] grows as 1/a²:
#: at a = 1e-3 it is ≤ 4e6 (η ≤ 3) and every f32 term of the eccentric TRT stays finite;
#: below ≈ 1e-10 η*² overflows f32 (the shaders return NaN) and at a ≲ 1e-154 the float64
#: reference divides by zero. Measured hair lies at 0.85 to 1 [M03 Table 1].
ECCENTRICITY_MIN = 1.0e-3
#: ``trt`` and ``absorption`` values (defined in ``vocabulary``; kept here for importers).
TRT_MODES = vocabulary.TRT_MODES
ABSORPTION_MODES = vocabulary.ABSORPTION_MODES
LONGITUDINAL_MODES = vocabulary.LONGITUDINAL_MODES

#: [C16] per-unit-radius absorption of eumelanin and pheomelanin (r, g, b), pbrt-v4 values.
EUMELANIN_SIGMA_A = (0.419, 0.697, 1.37)
PHEOMELANIN_SIGMA_A = (0.187, 0.4, 1.05)


def _fail(field: str, value: Any, expected: str) -> ParamsError:
    return ParamsError(f"MarschnerParams.{field} = {value!r} is invalid: expected {expected}")


def _check_real(field: str, value: Any, lo: float, hi: float, *, lo_open: bool = False,
                hi_open: bool = False, expected: str | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _fail(field, value, expected or "a real number")
    v = float(value)
    lo_bad = v <= lo if lo_open else v < lo
    hi_bad = v >= hi if hi_open else v > hi
    if not math.isfinite(v) or lo_bad or hi_bad:
        rng = f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
        raise _fail(field, value, expected or f"a finite number in {rng}")
    return v


@dataclasses.dataclass(frozen=True)
class MarschnerParams:
    """Parameters of the Marschner hair scattering model [M03].

    Defaults lie inside [M03] Table 1; each default's reason is given with the field.

    Parameters
    ----------
    eta : float
        Index of refraction of the fibre (keratin). Default 1.55, the value of Table 1 and of
        every measurement it cites. Accepted: 1 < eta ≤ 3.
    sigma_a : float or (float, float, float)
        Absorption coefficient per unit fibre radius, scalar (single-channel LUTs) or RGB.
        Default ``(0.5447, 0.9061, 1.781)``: ``from_melanin(1.3, 0)``, a medium brown [C16],
        so that the default render is coloured by absorption as in the physical model.
        Accepted: 0 ≤ sigma_a ≤ 1e4 per channel.
    alpha_r_deg : float
        Longitudinal shift of the R lobe, degrees. Default −7.5°, the middle of Table 1's
        −10° to −5° (cuticle scale tilt of measured hair). TT and TRT shifts follow as
        α_TT = −α_R/2 and α_TRT = −3α_R/2 (Table 1). Accepted: −30° to 30°.
    beta_r_deg : float
        Longitudinal width (standard deviation) of the R lobe, degrees. Default 7.5°, the
        middle of Table 1's 5°–10°; also wide enough that M_TT (β_R/2) spans several texels of
        a 256² LUT. β_TT = β_R/2, β_TRT = 2β_R. Accepted: 0.5° (``BETA_R_MIN_DEG``) to 45°.
    glint_scale : float
        k_G, glint intensity of the caustic TRT. Default 1.0, inside Table 1's 0.5–5 and at
        the low end on purpose: a larger k_G makes the glint dominate the TRT lobe.
        Accepted: 0 to 100.
    caustic_width_deg : float
        w_c, azimuthal width of the caustic notch and glint, degrees. Default 15°, inside
        Table 1's 10°–25°. Accepted: 0.5° to 90°.
    caustic_fade : float
        Δη', range of η' over which the caustic fades after the merge at η' = 2. Default 0.3,
        the middle of Table 1's 0.2–0.4. Accepted: 1e-3 to 2.
    caustic_limit : float
        Δh_M, the cap on the caustic's h-width (intensity limit). Default 0.5, Table 1's upper
        end and the value used in [M03]'s figures. Accepted: 0 to 1.
    eccentricity : float
        a, ratio of the fibre's minor to major axis. Default 1.0 (round): the LUT path cannot
        hold eccentricity (it needs φ_h), so the default keeps LUT and analytic paths equal.
        Table 1: 0.85 to 1. Accepted: 1e-3 (``ECCENTRICITY_MIN``) ≤ a ≤ 1.
    trt : {"caustic", "plain"}
        "caustic": the full [M03] §4.3 TRT with notch and glint (default: it is the model).
        "plain": the plain N_P(2) of the Crystal Space shader, singularity clamped.
    absorption : {"chord", "paper"}
        Path length inside the fibre. "chord" (default, [Z07] erratum, as pbrt/Cycles):
        T = exp(−2σ_a′ cos γ_t). "paper" (as printed in [M03]): T = exp(−2σ_a′(1 + cos 2γ_t)).
    longitudinal : {"energy_conserving", "paper"}
        The longitudinal term M_p and where the normalisation lives (docs/model.md).
        "energy_conserving" (default): [D11]'s M_p(θ_i, θ_r), normalised over the outgoing
        direction, of variance v_p = (2β_p)² (the paper's width over θ_r), tilted by 2α_p,
        with S = Σ M_p N_p / cos θ_d: a white fibre scatters what its three lobes carry
        (furnace ρ ≈ 0.93–0.99). "paper": [M03] as printed, a unit-area Gaussian over θ_h
        with S = Σ M_p N_p / cos²θ_d, which has area 2 over θ_r (furnace ρ ≈ 1.9–2.1: twice
        too bright). JSON without this key reads as "paper" (:meth:`from_json`).
    """

    eta: float = 1.55
    sigma_a: float | tuple[float, float, float] = (0.5447, 0.9061, 1.781)
    alpha_r_deg: float = -7.5
    beta_r_deg: float = 7.5
    glint_scale: float = 1.0
    caustic_width_deg: float = 15.0
    caustic_fade: float = 0.3
    caustic_limit: float = 0.5
    eccentricity: float = 1.0
    trt: Literal["caustic", "plain"] = "caustic"
    absorption: Literal["chord", "paper"] = "chord"
    longitudinal: Literal["energy_conserving", "paper"] = "energy_conserving"

    def __post_init__(self) -> None:
        put = object.__setattr__
        put(self, "eta", _check_real("eta", self.eta, 1.0, ETA_MAX, lo_open=True,
                                     expected=f"a finite number in (1, {ETA_MAX:g}]"))
        put(self, "sigma_a", self._check_sigma_a(self.sigma_a))
        put(self, "alpha_r_deg", _check_real("alpha_r_deg", self.alpha_r_deg, -30.0, 30.0))
        put(self, "beta_r_deg", _check_real("beta_r_deg", self.beta_r_deg, BETA_R_MIN_DEG,
                                            45.0))
        put(self, "glint_scale", _check_real("glint_scale", self.glint_scale, 0.0, 100.0))
        put(self, "caustic_width_deg",
            _check_real("caustic_width_deg", self.caustic_width_deg, 0.5, 90.0))
        put(self, "caustic_fade", _check_real("caustic_fade", self.caustic_fade, 1e-3, 2.0))
        put(self, "caustic_limit", _check_real("caustic_limit", self.caustic_limit, 0.0, 1.0))
        put(self, "eccentricity", _check_real("eccentricity", self.eccentricity,
                                              ECCENTRICITY_MIN, 1.0))
        if self.trt not in TRT_MODES:
            raise _fail("trt", self.trt, f"one of {TRT_MODES}")
        if self.absorption not in ABSORPTION_MODES:
            raise _fail("absorption", self.absorption, f"one of {ABSORPTION_MODES}")
        if self.longitudinal not in LONGITUDINAL_MODES:
            raise _fail("longitudinal", self.longitudinal, f"one of {LONGITUDINAL_MODES}")

    @staticmethod
    def _check_sigma_a(value: Any) -> float | tuple[float, float, float]:
        expected = f"a finite number in [0, {SIGMA_A_MAX:g}] or an RGB triple of them"
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return _check_real("sigma_a", value, 0.0, SIGMA_A_MAX, expected=expected)
        if isinstance(value, Sequence) and not isinstance(value, str) and len(value) == 3:
            try:
                return tuple(_check_real("sigma_a", v, 0.0, SIGMA_A_MAX, expected=expected)
                             for v in value)  # type: ignore[return-value]
            except ParamsError:
                raise _fail("sigma_a", value, expected) from None
        if isinstance(value, bool):
            raise _fail("sigma_a", value, expected)
        try:  # numpy arrays and scalars
            import numpy as np

            arr = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise _fail("sigma_a", value, expected) from None
        if arr.shape == ():
            return MarschnerParams._check_sigma_a(float(arr))
        if arr.shape == (3,):
            return MarschnerParams._check_sigma_a([float(v) for v in arr])
        raise _fail("sigma_a", value, expected)

    # ----------------------------------------------------------------------------------
    # Derived quantities [M03] Table 1
    @property
    def rgb(self) -> bool:
        """True when ``sigma_a`` is an RGB triple (three-channel N_TT and N_TRT)."""
        return isinstance(self.sigma_a, tuple)

    @property
    def channels(self) -> int:
        """Number of absorption channels C (1 or 3)."""
        return 3 if self.rgb else 1

    @property
    def sigma_a_rgb(self) -> tuple[float, float, float]:
        """σ_a as an RGB triple (a scalar repeated)."""
        s = self.sigma_a
        return s if isinstance(s, tuple) else (s, s, s)  # type: ignore[return-value]

    @property
    def alphas_rad(self) -> tuple[float, float, float]:
        """(α_R, α_TT, α_TRT) in radians: α_TT = −α_R/2, α_TRT = −3α_R/2 [M03 Table 1]."""
        a = math.radians(self.alpha_r_deg)
        return (a, -a / 2.0, -3.0 * a / 2.0)

    @property
    def betas_rad(self) -> tuple[float, float, float]:
        """(β_R, β_TT, β_TRT) in radians: β_TT = β_R/2, β_TRT = 2β_R [M03 Table 1]."""
        b = math.radians(self.beta_r_deg)
        return (b, b / 2.0, 2.0 * b)

    @property
    def variances(self) -> tuple[float, float, float]:
        """(v_R, v_TT, v_TRT), the variances of the energy-conserving M_p [D11]: v_p = (2β_p)².

        [D11]'s M_p is, for small v and away from grazing, a Gaussian of standard deviation √v
        in θ_r; the paper's M_p(θ_h) with θ_h = (θ_i + θ_r)/2 has width 2β_p over θ_r. So
        √v_p = 2β_p keeps every lobe as wide (in θ_r) as in the paper (a Chiang lobe with
        √v = 2β_R matched all three lobes' widths in Mitsuba, REFERENCE-NOTES).
        """
        return tuple((2.0 * b) ** 2 for b in self.betas_rad)  # type: ignore[return-value]

    @property
    def caustic_width_rad(self) -> float:
        """w_c in radians."""
        return math.radians(self.caustic_width_deg)

    # ----------------------------------------------------------------------------------
    @classmethod
    def from_melanin(cls, eumelanin: float, pheomelanin: float = 0.0,
                     **kw: Any) -> MarschnerParams:
        """Parameters whose RGB σ_a comes from melanin concentrations [C16].

        σ_a = c_eu·(0.419, 0.697, 1.37) + c_pheo·(0.187, 0.4, 1.05) per unit radius;
        c_eu ≈ 8 is black, 1.3 brown, 0.3 blond.

        >>> MarschnerParams.from_melanin(1.0, 0.0).sigma_a
        (0.419, 0.697, 1.37)
        """
        eu = _check_real("eumelanin", eumelanin, 0.0, 1e3)
        ph = _check_real("pheomelanin", pheomelanin, 0.0, 1e3)
        sigma = tuple(round(eu * a + ph * b, 12)
                      for a, b in zip(EUMELANIN_SIGMA_A, PHEOMELANIN_SIGMA_A, strict=True))
        return cls(sigma_a=sigma, **kw)  # type: ignore[arg-type]

    def replace(self, **changes: Any) -> MarschnerParams:
        """A copy with some fields changed (validated again)."""
        _check_names(changes)
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        if isinstance(d["sigma_a"], tuple):
            d["sigma_a"] = list(d["sigma_a"])
        return d

    def to_json(self) -> str:
        """Stable JSON: sorted keys, no whitespace, floats as Python's shortest repr
        (so ``from_json(p.to_json()) == p`` exactly)."""
        return json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"),
                          allow_nan=False)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> MarschnerParams:
        if not isinstance(d, Mapping):
            raise ParamsError("MarschnerParams fields must be a mapping, "
                              f"got {type(d).__name__}")
        _check_names(d)
        d = dict(d)
        if isinstance(d.get("sigma_a"), list):
            d["sigma_a"] = tuple(d["sigma_a"])
        return cls(**d)

    @classmethod
    def from_json(cls, text: str) -> MarschnerParams:
        """Parameters from :meth:`to_json` text (or any JSON object of fields).

        An object without ``"longitudinal"`` was written before that field existed (the
        ``params_json`` of LUT files baked with the paper's M, params files): it reads as
        ``vocabulary.LONGITUDINAL_UNMARKED`` = "paper", not the dataclass default, so an old
        file keeps meaning what it meant. :meth:`from_dict` and the constructor use the
        default ("energy_conserving") for a missing field, as for every other field.

        >>> MarschnerParams.from_json('{"eta": 1.55}').longitudinal
        'paper'
        """
        if not isinstance(text, (str, bytes, bytearray)):
            raise ParamsError(f"MarschnerParams JSON must be a str, got {type(text).__name__}")
        try:
            d = json.loads(text)
        except (json.JSONDecodeError, UnicodeDecodeError) as e:
            raise ParamsError(f"MarschnerParams JSON is not valid JSON: {e}") from None
        if not isinstance(d, dict):
            raise ParamsError("MarschnerParams JSON must be an object of fields, "
                              f"got {type(d).__name__}")
        d.setdefault("longitudinal", vocabulary.LONGITUDINAL_UNMARKED)
        return cls.from_dict(d)

    @property
    def content_hash(self) -> str:
        """SHA-256 (hex, 16 chars) of ``to_json()``: the LUT cache key."""
        return hashlib.sha256(self.to_json().encode()).hexdigest()[:16]


def _check_names(fields: Mapping[str, Any]) -> None:
    """Refuse a key that is not a field (``ParamsError``, not ``TypeError``: it is input)."""
    names = {f.name for f in dataclasses.fields(MarschnerParams)}
    unknown = sorted(str(k) for k in set(fields) - names)
    if unknown:
        raise ParamsError(f"MarschnerParams has no field {unknown[0]!r}: expected one of "
                          f"{sorted(names)}")
