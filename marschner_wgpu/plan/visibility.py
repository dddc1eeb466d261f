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

from marschner_wgpu.errors import SceneError
from marschner_wgpu.model.visibility import VISIBLE_MIN
from marschner_wgpu.plan.shadows import SLICE_BINDING_LIMIT, SLICE_SCALE, slice_bytes

__all__ = ["EYE_LAYERS", "VisibilityPlan", "eye_slice_bytes", "plan_eye_raster",
           "plan_visibility"]

#: Eye planes K (MW_EYE_LAYERS): 8 planes, two rgba16float targets.
EYE_LAYERS = 8


def eye_slice_bytes(width: int, height: int, layers: int) -> int:
    """Bytes of the eye splat's slices: width × height pixels × K u32 (the shadow splat's
    :func:`~marschner_wgpu.plan.shadows.slice_bytes` on a width × height target)."""
    return slice_bytes(width, layers, height)


@dataclasses.dataclass(frozen=True)
class VisibilityPlan:
    """What :func:`plan_visibility` decided: the eye planes (0: none), the passes, the
    constants of the hair pass and of the eye passes, and why."""

    layers: int
    reason: str
    #: The eye planes are splatted in compute (eye_splat + eye_resolve), not rasterised.
    splat: bool = False

    @property
    def eye(self) -> bool:
        return self.layers > 0

    @property
    def passes(self) -> tuple[str, ...]:
        if not self.eye:
            return ()
        build = ("eye_splat", "eye_resolve") if self.splat else ("eye_depth", "eye_opacity")
        return (*build, "eye_cut")

    @property
    def hair_constants(self) -> dict[str, bool | int]:
        """The hair_oit overrides (only when on: the WGSL default is off)."""
        return {"MW_EYE_VISIBILITY": True, "MW_EYE_LAYERS": self.layers} if self.eye else {}

    @property
    def pass_constants(self) -> dict[str, dict[str, bool | int]]:
        """The eye passes' overrides: their vertex stage is the transform alone."""
        if not self.eye:
            return {}
        if self.splat:
            k = {"MW_EYE_LAYERS": self.layers}
            return {"eye_splat": dict(k), "eye_resolve": dict(k), "eye_cut": {}}
        cheap = {"MW_PER_VERTEX": False, "MW_SMOOTH_PER_VERTEX": False}
        return {"eye_depth": dict(cheap),
                "eye_opacity": {**cheap, "MW_EYE_LAYERS": self.layers}, "eye_cut": {}}


def plan_eye_raster(scene: Any, primitive: str, layers: int = EYE_LAYERS) -> tuple[bool, str]:
    """(compute, reason): how the eye planes are built (``effects.eye_raster``).

    Compute (``eye_splat`` + ``eye_resolve``): a compute shader walks each segment's pixels,
    one sample per major-axis column (the fragment ``mw_line_fragment_coverage`` keeps), keeps
    the first hair depth with an atomic max and adds each sample's optical depth to one u32
    slice with an atomic add; the resolve writes ℓ₀ and the planes. Lines (``eye_depth`` +
    ``eye_opacity``): the rasterised passes. "auto" is compute for line strands where the
    slices fit :data:`~marschner_wgpu.plan.shadows.SLICE_BINDING_LIMIT`; ribbons are
    rasterised (a ribbon lights several pixels of a column, each with its own coverage).

    Raises
    ------
    SceneError
        ``"compute"`` is asked for with ribbons, or with slices beyond the limit.
    """
    want = scene.effects.eye_raster
    r = scene.render
    need = eye_slice_bytes(r.width, r.height, layers)
    size = f"{r.width} × {r.height} × {layers} slices × 4 bytes = {need / 2**20:.1f} MiB"
    if want == "lines":
        return False, "effects.eye_raster = 'lines': rasterised passes eye_depth, eye_opacity"
    if primitive != "line":
        if want == "compute":
            raise SceneError(
                f"effects.eye_raster = 'compute' splats line strands (one sample per "
                f"major-axis pixel column), but the strands are drawn as {primitive}s (wider "
                "than 0.707 px): use 'auto' or 'lines', or render.primitive = 'line'")
        return False, (f"effects.eye_raster = 'auto': rasterised passes eye_depth, "
                       f"eye_opacity, as the strands are {primitive}s")
    if need > SLICE_BINDING_LIMIT:
        if want == "compute":
            raise SceneError(
                f"effects.eye_raster = 'compute' needs {size}, more than the "
                f"{SLICE_BINDING_LIMIT // 2**20} MiB storage binding every WebGPU device "
                "offers: lower render.width × height, or use 'auto' or 'lines'")
        return False, (f"effects.eye_raster = 'auto': rasterised passes eye_depth, "
                       f"eye_opacity, as the splat's slices ({size}) exceed WebGPU's default "
                       f"{SLICE_BINDING_LIMIT // 2**20} MiB storage binding")
    how = "'compute'" if want == "compute" else "'auto'"
    return True, (f"effects.eye_raster = {how}: a compute splat walks each segment's pixels "
                  "(one sample per major-axis column), keeps ℓ₀ with an atomic max and adds τ "
                  f"to one u32 slice per sample ({size}, 1/{SLICE_SCALE:g} units); "
                  "eye_resolve writes ℓ₀ and the planes (passes eye_splat, eye_resolve)")


def plan_visibility(scene: Any, draws_hair: bool = True,
                    primitive: str = "line") -> VisibilityPlan:
    """Decide ``effects.visibility`` for ``scene`` (module docstring) drawn as ``primitive``
    strands, with a reason."""
    fx = scene.effects
    if not draws_hair:
        return VisibilityPlan(0, "no hair is drawn")
    if fx.visibility == "weighted":
        return VisibilityPlan(0, "effects.visibility = 'weighted': every fragment weighted by "
                                 "[MB13]'s depth weight")
    splat, how = plan_eye_raster(scene, primitive)
    return VisibilityPlan(EYE_LAYERS, (
        f"effects.visibility = 'eye': each fragment weighted by its visibility from the eye, "
        f"exp(−τ in front), from {EYE_LAYERS} planes of optical depth over "
        f"{fx.visibility_depth:g} scene units behind each pixel's first hair; fragments "
        f"whose visibility is below 2^{math.log2(VISIBLE_MIN):.0f} are not shaded: "
        f"the depth test rejects those past the first plane that reaches it (eye_cut); "
        f"{how}"), splat)
