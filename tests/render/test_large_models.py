"""A model too large for the machine, or for a reasonable render time, is warned about before
any work (``LargeModelWarning``; ``filterwarnings = error`` turns it into an exception here,
which is also what stops the test before the model is generated)."""

from __future__ import annotations

import warnings

import pytest

from marschner_wgpu.hair import HairModel
from marschner_wgpu.plan.lod import plan_lod
from marschner_wgpu.render import Renderer
from marschner_wgpu.render.renderer import (
    LONG_RENDER_POINTS,
    LargeModelWarning,
    MarschnerWarning,
    estimate_host_bytes,
)
from marschner_wgpu.scene import load_scene

pytestmark = pytest.mark.gpu


def _scene(strands: int, segments: int):
    # hair.lod = "full": the model drawn has every one of ``strands`` strands (the default
    # styled hair's level of detail would draw, and so check, fewer: plan.lod).
    return load_scene({"render": {"width": 32, "height": 32, "msaa": 1},
                       "hair": {"strands": strands, "segments": segments, "lod": "full"}})


def test_more_memory_than_the_machine_has(device):
    scene = _scene(1_000_000, 65535)  # 6.6e10 points
    with warnings.catch_warnings():
        warnings.simplefilter("error", LargeModelWarning)
        with pytest.raises(LargeModelWarning, match=r"65,536,000,000 points and needs about "
                                                    r".* GiB of host memory, more than this "
                                                    r"machine's .* GiB"):
            Renderer().render(scene)


def test_very_many_points(device):
    # 12.8 M points: within this machine's memory (≈ 1.3 GB), beyond LONG_RENDER_POINTS.
    scene = _scene(400_000, 31)
    assert 400_000 * 32 > LONG_RENDER_POINTS
    with pytest.raises(LargeModelWarning, match=r"12,800,000 points \(more than 10,000,000\): "
                                                "the render will take very long"):
        Renderer().load_hair(scene)


def test_the_drawn_level_of_detail_is_what_is_checked(device):
    # Styled hair under hair.lod = "auto" draws strands / level strands: the size checked is
    # that of the model drawn (and generated), not of the full count.
    scene = load_scene({"render": {"width": 32, "height": 32, "msaa": 1},
                        "hair": {"strands": 1_000_000, "segments": 65535}})
    lod = plan_lod(scene)
    assert lod.level > 1 and lod.strands < 1_000_000
    with warnings.catch_warnings():
        warnings.simplefilter("error", LargeModelWarning)
        with pytest.raises(LargeModelWarning, match=rf"hair.strands = {lod.strands} × 65536 "
                                                    rf"points: the hair model has "
                                                    rf"{lod.strands * 65536:,} points"):
            Renderer().load_hair(scene)


def test_a_given_model_is_checked_once(device, monkeypatch):
    import marschner_wgpu.render.renderer as renderer_module

    monkeypatch.setattr(renderer_module, "LONG_RENDER_POINTS", 50)
    model = HairModel(points=[[0, 0, 0], [0, 1, 0]] * 30, counts=[2] * 30)
    scene = _scene(10, 1)
    r = Renderer()
    with pytest.warns(LargeModelWarning, match="60 points"):
        r.render_hair(model, scene)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r.render_hair(model, scene)  # the same model: no second warning


def test_warning_classes_and_estimate():
    assert issubclass(LargeModelWarning, MarschnerWarning)
    assert issubclass(MarschnerWarning, UserWarning)
    assert estimate_host_bytes(10**6, cpu_adapter=True) > estimate_host_bytes(10**6, False)
