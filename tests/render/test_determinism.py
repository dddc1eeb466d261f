"""Determinism on lavapipe: the same scene renders to identical bytes, twice in one process
(with warm caches and with a fresh renderer and an empty bake cache) and in two separate
processes running the CLI (PNG bytes and decoded pixels, compared with the in-process render
too). Nothing in a render depends on the clock or on unseeded randomness.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

pytestmark = pytest.mark.gpu

OVERRIDES = ["render.width=64", "render.height=48", "render.msaa=4", "render.lut_size=32",
             "hair.strands=200"]


def _scene(shading: str):
    from marschner_wgpu.scene import default_scene_path, load_scene

    return load_scene(default_scene_path(), overrides=[*OVERRIDES, f"render.shading={shading}"])


@pytest.mark.parametrize("shading", ["lut", "analytic"])
def test_same_scene_twice_in_one_process_is_bit_identical(device, shading):
    from marschner_wgpu import bake
    from marschner_wgpu.render import Renderer

    scene = _scene(shading)
    renderer = Renderer()
    first = renderer.render(scene)
    second = renderer.render(scene)  # warm caches: pipelines, LUTs, hair buffers
    bake.clear_cache()
    third = Renderer().render(scene)  # a fresh renderer and a new bake
    assert first.image[..., :3].max() > 0
    for other in (second, third):
        assert other.image.tobytes() == first.image.tobytes()
        assert other.hdr.tobytes() == first.hdr.tobytes()


def test_two_processes_write_identical_pngs(device, tmp_path):
    import imageio.v3 as iio

    from marschner_wgpu.render import Renderer

    sets = [arg for o in OVERRIDES for arg in ("--set", o)]
    env = {k: v for k, v in os.environ.items() if k != "MARSCHNER_WGPU_TRACEBACK"}
    outs = [tmp_path / "a.png", tmp_path / "b.png"]
    # two processes at once (each pays its own device and pipeline start-up)
    procs = [subprocess.Popen([sys.executable, "-m", "marschner_wgpu", "render", *sets, "-o",
                               str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True, env=env) for out in outs]
    for proc in procs:
        _, err = proc.communicate(timeout=180)
        assert proc.returncode == 0, err
    a, b = (p.read_bytes() for p in outs)
    assert a == b, "two processes wrote different PNG bytes"
    here = Renderer().render(_scene("lut")).image
    pixels = iio.imread(outs[0])
    assert pixels.shape[:2] == here.shape[:2]
    assert np.array_equal(pixels[..., :3], here[..., :3]), \
        "the CLI's pixels differ from the same scene rendered in this process"
