"""An outside project's image-regression test of its hair look, on lavapipe in its own CI.

Install: ``pip install "marschner-wgpu[testing]"`` (and Mesa's lavapipe on the CI machine:
``apt-get install mesa-vulkan-drivers``). Refresh the golden with
``pytest --regenerate-goldens`` and look at ``goldens/my_hair.png`` before committing it.
"""

import pytest


@pytest.fixture(scope="module")
def my_hair(renderer):
    """``renderer`` comes from the marschner_wgpu plugin: one shared Renderer, skipped with
    the reason when the machine has no usable adapter (a failure under CI=true)."""
    scene = {
        "render": {"width": 96, "height": 96, "msaa": 1},
        "camera": {"eye": [0.0, 0.4, 3.2]},
        # 6000 strands of radius 0.0015 (about 4× the default 3.5e-4): reads as hair at 96²
        # (the default 30 000 strands of a 70 µm fibre are slower on lavapipe)
        "hair": {"generator": "wavy", "strands": 6000, "segments": 12, "seed": 7,
                 "radius": 0.0015},
        "material": {"sigma_a": [0.2, 0.35, 0.7]},
    }
    return renderer.render(scene)


def test_my_hair_look(my_hair, golden):
    golden("my_hair", my_hair.image)


def test_my_hair_is_finite(my_hair):
    assert my_hair.hdr is not None and (my_hair.hdr == my_hair.hdr).all()
