"""What a frame dispatches by itself, so that the tests counting bake dispatches subtract it:
the deep maps' splat (front and slices per hair index buffer, then the resolve, per light)
unless the maps were kept (``Renderer.reuse_shadow_maps``), and the eye splat (front, slices,
resolve). For frames of one hair index buffer (up to ``geometry.PASS_POINTS`` points)."""

from __future__ import annotations

from typing import Any

#: Dispatches of one splat over one index buffer: front, slices, resolve.
SPLAT_DISPATCHES = 3


def frame_dispatches(res: Any) -> int:
    """The dispatches the frame of ``res`` (a RenderResult) recorded for itself, not bakes."""
    drawn = "shadow_splat" in res.plan.passes and "shadow_maps_reused" not in res.outputs
    return (SPLAT_DISPATCHES * len(res.scene.lights) if drawn else 0) + (
        SPLAT_DISPATCHES if "eye_splat" in res.plan.passes else 0)
