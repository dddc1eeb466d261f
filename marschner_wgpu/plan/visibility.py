"""How the coverage-weighted strands of a pixel share its colour: each fragment's visibility
from the eye, or [MB13]'s depth weight.

:func:`plan_visibility` is called by :func:`marschner_wgpu.plan.build_plan`; the GPU side is
:class:`marschner_wgpu.passes.oit.OitPass` with ``wgsl/mw_visibility.wgsl`` and
``wgsl/bind_oit.wgsl``; the float64 twin is :mod:`marschner_wgpu.model.visibility`; the method
and its measurements are in ``docs/coverage.md`` ("Visibility from the eye").

A pixel of sub-pixel strands is the front-to-back composite Σ C_i α_i Π_{j in front}(1 − α_j).
Weighted blended OIT [MB13] replaces the product by a weight of window depth, which for a
pixel of dense hair averages every layer: the shadowed inner hair as much as the lit surface.
With ``effects.visibility = "eye"`` (the default) two cheap passes over the strands come first
(the first hair depth of each pixel; each fragment's optical depth −ln(1 − α) into
:data:`EYE_LAYERS` planes over ``effects.visibility_depth`` behind it), and the hair pass
weights each fragment by exp(−τ in front of it) and discards, unshaded, those whose
visibility is below ``MW_EYE_VISIBLE_MIN`` (:data:`marschner_wgpu.model.visibility.VISIBLE_MIN`).

References
----------
[MB13] McGuire & Bavoil, "Weighted Blended Order-Independent Transparency", JCGT 2(2), 2013.
[YK08] Yuksel & Keyser, "Deep Opacity Maps", Computer Graphics Forum 27(2), 2008.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from marschner_wgpu.model.visibility import VISIBLE_MIN

__all__ = ["EYE_LAYERS", "VisibilityPlan", "plan_visibility"]

#: Eye planes K (MW_EYE_LAYERS): 8 planes, two rgba16float targets.
EYE_LAYERS = 8


@dataclasses.dataclass(frozen=True)
class VisibilityPlan:
    """What :func:`plan_visibility` decided: the eye planes (0: none), the passes, the
    constants of the hair pass and of the eye passes, and why."""

    layers: int
    reason: str

    @property
    def eye(self) -> bool:
        return self.layers > 0

    @property
    def passes(self) -> tuple[str, ...]:
        return ("eye_depth", "eye_opacity", "eye_cut") if self.eye else ()

    @property
    def hair_constants(self) -> dict[str, bool | int]:
        """The hair_oit overrides (only when on: the WGSL default is off)."""
        return {"MW_EYE_VISIBILITY": True, "MW_EYE_LAYERS": self.layers} if self.eye else {}

    @property
    def pass_constants(self) -> dict[str, dict[str, bool | int]]:
        """The eye passes' overrides: their vertex stage is the transform alone."""
        if not self.eye:
            return {}
        cheap = {"MW_PER_VERTEX": False, "MW_SMOOTH_PER_VERTEX": False}
        return {"eye_depth": dict(cheap),
                "eye_opacity": {**cheap, "MW_EYE_LAYERS": self.layers}, "eye_cut": {}}


def plan_visibility(scene: Any, draws_hair: bool = True) -> VisibilityPlan:
    """Decide ``effects.visibility`` for ``scene`` (module docstring), with a reason."""
    fx = scene.effects
    if not draws_hair:
        return VisibilityPlan(0, "no hair is drawn")
    if fx.visibility == "weighted":
        return VisibilityPlan(0, "effects.visibility = 'weighted': every fragment weighted by "
                                 "[MB13]'s depth weight")
    return VisibilityPlan(EYE_LAYERS, (
        f"effects.visibility = 'eye': each fragment weighted by its visibility from the eye, "
        f"exp(−τ in front), from {EYE_LAYERS} planes of optical depth over "
        f"{fx.visibility_depth:g} scene units behind each pixel's first hair (passes "
        f"eye_depth, eye_opacity); fragments whose visibility is below "
        f"2^{math.log2(VISIBLE_MIN):.0f} are not shaded: "
        f"the depth test rejects those past the first plane that reaches it (eye_cut)"))
