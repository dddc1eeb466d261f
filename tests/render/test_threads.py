"""One Renderer shared by two threads: each thread's images are those of the same render made
alone (per-frame objects from the pool, locked caches: the Renderer docstring)."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from marschner_wgpu.render import Renderer
from marschner_wgpu.scene import load_scene

pytestmark = pytest.mark.gpu

RENDERS = 15

SMALL = {"render": {"width": 64, "height": 64, "msaa": 1, "lut_size": 32},
         "hair": {"strands": 300, "segments": 8}}
#: Two scenes that differ in camera, light and material (so in uniforms, LUTs and plan).
SCENE_A = {**SMALL, "camera": {"eye": [0.0, 0.3, 4.5]}}
SCENE_B = {**SMALL, "camera": {"eye": [2.5, 1.0, 3.5], "fov_deg": 28.0},
           "lights": [{"type": "point", "position": [1.0, 2.0, 3.0], "intensity": 6.0}],
           "material": {"eta": 1.7, "sigma_a": [0.2, 0.4, 0.9], "beta_r_deg": 5.0}}


def test_two_threads_share_one_renderer(device):
    scenes = [load_scene(SCENE_A), load_scene(SCENE_B)]
    # The references come from renderers of their own, single-threaded; the shared renderer
    # starts cold, so the two threads also race for its caches (models, GPU buffers, LUTs,
    # pipelines, LUT bind groups, the frame pool).
    refs = [Renderer().render(s) for s in scenes]
    assert not np.array_equal(refs[0].image, refs[1].image)
    shared = Renderer()
    barrier = threading.Barrier(2)
    results: list[list] = [[], []]
    errors: list[BaseException] = []

    def work(k: int) -> None:
        try:
            barrier.wait()
            for _ in range(RENDERS):
                results[k].append(shared.render(scenes[k]))
        except BaseException as e:  # reported below; a thread's exception is otherwise lost
            errors.append(e)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=300)
    assert not errors, errors
    for k in range(2):
        assert len(results[k]) == RENDERS
        for i, r in enumerate(results[k]):
            assert np.array_equal(r.image, refs[k].image), f"scene {k}, render {i}: image"
            assert np.array_equal(r.hdr, refs[k].hdr), f"scene {k}, render {i}: hdr"
