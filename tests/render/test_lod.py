"""The level of detail (``plan.lod``) against the full strand count: N/k strands k times as
wide must give the image of N strands, up to the noise of which pixels get a strand.

Measured on lavapipe (this scene, 128², 16 000 strands vs 4 000 four times as wide): mean FLIP
0.025, image means within 0.23 %; the same pair with the width *not* scaled (4 000 strands of
the full radius) gives FLIP 0.125 and an image 12.7 % brighter (less hair over the lighter
background) — so the bounds below separate a kept coverage from a lost one. The default
view's numbers are in docs/hair.md (Level of detail).
"""

from __future__ import annotations

import numpy as np

from marschner_wgpu.plan.lod import plan_lod
from marschner_wgpu.scene import load_scene
from marschner_wgpu.testing import compare_images

#: Mean FLIP of the level-4 image against the full count (measured 0.025, module docstring).
LOD_MAX_FLIP = 0.05
#: Relative difference of the mean pixel value (measured 0.23 %).
LOD_MAX_MEAN_RATIO = 0.03

SMALL = {"render": {"width": 128, "height": 128},
         "hair": {"style": "long_straight", "strands": 16000, "lod_budget": 4000}}


def test_lod_image_matches_the_full_count(renderer):
    scene = load_scene(SMALL)
    lod = plan_lod(scene)
    assert (lod.level, lod.strands) == (4, 4000)
    drawn = renderer.load_hair(scene)
    assert drawn.n_strands == 4000
    assert float(drawn.uniform_radius) == np.float32(lod.radius)
    full = renderer.render(scene.with_overrides(["hair.lod='full'"])).image
    low = renderer.render(scene).image
    c = compare_images(full, low, max_abs=1.0, max_flip=1.0)
    print(f"LOD level 4 vs full count: mean FLIP {c.mean_flip:.4f}")
    assert c.mean_flip < LOD_MAX_FLIP
    m_full, m_low = float(full[..., :3].mean()), float(low[..., :3].mean())
    assert abs(m_low / m_full - 1.0) < LOD_MAX_MEAN_RATIO
    # the width matters: the same 4000 strands at the full radius are visibly thinner hair
    thin = renderer.render(scene.with_overrides(["hair.lod='full'", "hair.strands=4000"]))
    c_thin = compare_images(full, thin.image, max_abs=1.0, max_flip=1.0)
    print(f"mean ratio {m_low / m_full:.4f}; unscaled width: FLIP {c_thin.mean_flip:.4f}, "
          f"mean ratio {float(thin.image[..., :3].mean()) / m_full:.4f}")
    assert c_thin.mean_flip > 2 * LOD_MAX_FLIP
