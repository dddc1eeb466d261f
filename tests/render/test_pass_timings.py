"""``render_hair(..., pass_timings=True)``: one timing per pass object of the plan (and per
part it marks), the same image as the frame recorded in one command buffer."""

from __future__ import annotations

import numpy as np
from support.probe import bundled_scene

SMALL = ("hair.strands=300", "render.width=64", "render.height=64", "render.lut_size=64")


def test_pass_timings_name_every_pass_and_leave_the_image_alone(renderer):
    scene = bundled_scene("default", *SMALL)
    model = renderer.load_hair(scene)
    renderer.reuse_shadow_maps = False  # the timed frame draws its maps too
    try:
        plain = renderer.render_hair(model, scene)
        timed = renderer.render_hair(model, scene, pass_timings=True)
    finally:
        renderer.reuse_shadow_maps = True
    assert not any(k.startswith("pass:") for k in plain.timings)
    passes = {k.removeprefix("pass:"): v for k, v in timed.timings.items()
              if k.startswith("pass:")}
    # Each pass object once, named by the plan passes it records, in the plan's order; the
    # shadow pass's and the OIT pass's parts apart (Frame.mark: per light depth, splat and
    # resolve, added up; eye planes, eye cut, hair, composite).
    assert list(passes) == ["shadow_depth", "shadow_splat", "shadow_resolve", "head+head_depth",
                            "eye_splat+eye_resolve", "eye_cut", "hair_oit", "oit_composite",
                            "tonemap"]
    assert all(v > 0 for v in passes.values())
    assert sum(passes.values()) <= timed.timings["total"]
    np.testing.assert_array_equal(timed.image, plain.image)
    np.testing.assert_array_equal(timed.hdr, plain.hdr)
