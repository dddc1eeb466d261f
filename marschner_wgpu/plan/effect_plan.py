"""The effect plan's data: ``EffectPlan`` and its ``Decision`` and ``Culled`` records."""

from __future__ import annotations

import dataclasses
import json
from typing import Any

from marschner_wgpu.model.params import MarschnerParams

__all__ = ["Culled", "Decision", "EffectPlan"]


@dataclasses.dataclass(frozen=True)
class Decision:
    """One decision of the plan: an effect, whether it runs, and why."""

    effect: str
    enabled: bool
    reason: str


@dataclasses.dataclass(frozen=True)
class Culled:
    """An effect dropped by automatic culling, with the bound that justified it (8-bit steps)."""

    effect: str
    reason: str
    bound: float


@dataclasses.dataclass(frozen=True)
class EffectPlan:
    """Everything downstream needs to know about what runs. Built by ``build_plan``."""

    lobes: tuple[str, ...]
    requested_lobes: tuple[str, ...]
    rgb: bool
    trt_mode: str
    absorption: str
    diffuse: bool
    ambient: bool
    head_pass: bool
    msaa: int
    shading: str
    shading_rate: str
    lut_size: int
    lut_format: str
    lut_filter: str
    n_axis: str
    supersample: int
    shadows: str
    light_count: int
    passes: tuple[str, ...]
    luts: tuple[str, ...]
    constants: dict[str, dict[str, bool | int | float]]
    culled: tuple[Culled, ...]
    decisions: tuple[Decision, ...]
    params: MarschnerParams
    #: "line" or "ribbon" (plan.primitive), and the projected strand widths it was chosen by.
    primitive: str = "line"
    strand_width_px: tuple[float, float] | None = None

    @property
    def bake_lobes(self) -> tuple[str, ...]:
        """Lobes whose LUT channels are baked (none unless the shading path uses LUTs)."""
        return self.lobes if self.shading == "lut" else ()

    @property
    def needs_luts(self) -> bool:
        return bool(self.luts)

    def to_json_dict(self) -> dict[str, Any]:
        """The ``--plan-json`` document: lobes, culled, passes, luts, constants, plus the rest."""
        return {
            "lobes": list(self.lobes),
            "culled": [dataclasses.asdict(c) for c in self.culled],
            "passes": list(self.passes),
            "luts": list(self.luts),
            "constants": {k: dict(v) for k, v in self.constants.items()},
            "decisions": [dataclasses.asdict(d) for d in self.decisions],
            "rgb": self.rgb,
            "trt_mode": self.trt_mode,
            "msaa": self.msaa,
            "shading": self.shading,
            "shading_rate": self.shading_rate,
            "primitive": self.primitive,
            "strand_width_px": (None if self.strand_width_px is None
                                else list(self.strand_width_px)),
            "lut": {"size": self.lut_size, "format": self.lut_format,
                    "filter": self.lut_filter, "n_axis": self.n_axis,
                    "supersample": self.supersample},
        }

    def to_json(self) -> str:
        return json.dumps(self.to_json_dict(), indent=2, sort_keys=False)

    def explain(self) -> str:
        """The plan in words, one decision per line."""
        lines = [f"Effect plan: shading {self.shading!r} at {self.shading_rate} rate, "
                 f"{self.msaa}x MSAA, {'RGB' if self.rgb else 'single-channel'} absorption."]
        for d in self.decisions:
            lines.append(f"  {'+' if d.enabled else '-'} {d.effect}: {d.reason}")
        for c in self.culled:
            lines.append(f"  culled {c.effect}: {c.reason} (bound {c.bound:.3g} of an 8-bit "
                         "step)")
        lines.append(f"  passes: {', '.join(self.passes)}")
        lines.append(f"  LUT channels baked: {', '.join(self.luts) if self.luts else 'none'}")
        for name, consts in self.constants.items():
            items = ", ".join(f"{k}={_fmt(v)}" for k, v in consts.items())
            lines.append(f"  {name} constants: {items}")
        return "\n".join(lines)


def _fmt(v: Any) -> str:
    return str(v).lower() if isinstance(v, bool) else str(v)
