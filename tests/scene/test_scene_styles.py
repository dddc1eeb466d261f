"""``hair.style`` in the scene format and the level of detail the plan picks for it
(``plan.lod``): range checks, the rules between style, generator and file, and the decision
with its reason."""

from __future__ import annotations

import numpy as np
import pytest
from support.scene_files import error_of

from marschner_wgpu.hair.styles import STYLE_NAMES
from marschner_wgpu.plan import build_plan
from marschner_wgpu.plan.lod import LOD_MAX_WIDTH_PX, plan_lod
from marschner_wgpu.scene import HairSpec, load_scene


def test_unknown_style_lists_the_names():
    msg = error_of({"hair": {"style": "mohawk"}})
    assert msg.startswith("<dict>: hair.style: expected one of ")
    for name in STYLE_NAMES:
        assert f'"{name}"' in msg


@pytest.mark.parametrize(("hair", "expected"), [
    ({"style": "curly", "generator": "wavy"}, "hair.style: expected either generator or style"),
    ({"style": "curly", "jitter": 0.1}, "hair.jitter: expected no jitter with hair.style"),
    ({"style": "curly", "scalp": "sphere"}, 'hair.scalp: expected "head" with hair.style'),
    ({"generator": "wavy", "clump": 0.5}, "hair.clump: expected no style control with "
                                          "hair.generator"),
    ({"style": "curly", "clump": 1.5}, "hair.clump: expected a finite number in [0, 1]"),
    ({"style": "curly", "guides": 4}, "hair.guides: expected an integer in [8, 4096]"),
    ({"style": "curly", "lod": "half"}, 'hair.lod: expected one of "auto", "full"'),
    ({"style": "curly", "lod_budget": 10}, "hair.lod_budget: expected an integer in [100, "),
    ({"file": "x.hair", "style": "curly"}, "hair.style: expected no generator keys together "
                                           "with file"),
])
def test_style_rules_name_the_key(hair, expected):
    assert expected in error_of({"hair": hair})


def test_style_is_the_default_and_a_sphere_keeps_the_generator():
    spec = HairSpec()
    assert spec.styled and spec.style == "long_straight" and spec.strands == 120000
    sphere = HairSpec(scalp="sphere")
    assert not sphere.styled and sphere.generator == "straight" and sphere.strands == 30000
    assert HairSpec(generator="wavy").style is None


def test_style_kwargs_apply_the_level_and_the_overrides():
    spec = HairSpec(style="wavy_bob", strands=1000, clump=0.2, length=1.5)
    head = load_scene({}).head
    kw = spec.style_kwargs(head, level=4)
    assert kw["n_strands"] == 250 and kw["radius"] == pytest.approx(4 * spec.radius)
    assert kw["clump"] == 0.2 and kw["length"] == 1.5 and kw["style"] == "wavy_bob"
    assert "frizz" not in kw  # absent: the style's own


def test_default_scene_lod_draws_a_quarter_four_times_as_wide():
    s = load_scene({})
    d = plan_lod(s)
    assert (d.level, d.strands, d.full_strands) == (4, 30000, 120000)
    assert d.radius == pytest.approx(4 * s.hair.radius)
    assert d.width_px <= LOD_MAX_WIDTH_PX
    assert "30,000 of 120,000 strands, each 4× as wide" in d.reason
    p = build_plan(s)
    assert any(x.effect == "level of detail" and x.enabled and x.reason == d.reason
               for x in p.decisions)
    assert "level of detail: level 4" in p.explain()


def test_lod_full_under_budget_generator_and_close_up():
    s = load_scene({})
    assert plan_lod(s.with_overrides(["hair.lod='full'"])).level == 1
    under = plan_lod(s.with_overrides(["hair.strands=20000"]))
    assert under.level == 1 and "within hair.lod_budget" in under.reason
    gen = plan_lod(load_scene({"hair": {"generator": "wavy", "strands": 90000}}))
    assert gen.level == 1 and "hair.generator has no levels" in gen.reason
    # close up and large, a strand is already wide: the level is capped by the width
    close = s.with_overrides(["camera.eye=[0.0, 0.3, 1.6]", "render.height=2048",
                              "render.width=2048"])
    d = plan_lod(close)
    w1 = d.width_px / d.level
    assert d.level == max(1, int(LOD_MAX_WIDTH_PX / w1)) < 4
    assert d.level == 1 or d.width_px <= LOD_MAX_WIDTH_PX
    assert "over budget" in d.reason or d.level == 1


def test_styled_scene_model_is_the_prefix_of_the_full_count():
    s = load_scene({"head": {"enabled": False},
                    "hair": {"style": "short", "strands": 800, "lod_budget": 200}})
    full = s.hair_model()
    lod = s.hair_model(plan_lod(s).level)
    assert plan_lod(s).level == 4 and lod.n_strands == 200
    n = int(full.counts[0])
    np.testing.assert_array_equal(np.asarray(lod.points),
                                  np.asarray(full.points)[:200 * n])
    np.testing.assert_allclose(lod.uniform_radius, 4 * full.uniform_radius, rtol=1e-6)


def test_generator_override_replaces_the_default_style_and_back():
    """``--set hair.generator=…`` on the styled default draws the generator's hair (the style
    and its controls are dropped), and ``--set hair.style=…`` replaces a generator."""
    from marschner_wgpu.scene import load_scene

    s = load_scene("bundled:scenes/default.toml",
                   overrides=["hair.generator=straight", "hair.strands=10"])
    assert s.hair.generator == "straight" and not s.hair.styled
    s = load_scene({"hair": {"generator": "wavy"}}, overrides=["hair.style=curly"])
    assert s.hair.styled and s.hair.style == "curly"


def test_side_view_holds_the_level_so_the_nearest_strands_stay_lines():
    """From the side of the default head, the nearest strands are nearer than the camera
    target: level 4 (chosen at the target, as from the front) would widen them past
    LINE_MAX_WIDTH_PX and switch every strand to ribbons. ``lod_hair_model`` holds the
    level at 3, whose model is drawn as lines; the decision is the one ``build_plan`` finds
    from the drawn bounds. From the front, and with ribbons asked for, nothing is held."""
    from marschner_wgpu.plan.drawn import lod_hair_model
    from marschner_wgpu.plan.primitive import LINE_MAX_WIDTH_PX
    from marschner_wgpu.render import plan_for

    s = load_scene({})
    models: dict[int, object] = {}

    def model_at(level):
        return models.setdefault(level, s.hair_model(level))

    side = s.with_overrides(["camera.eye=[4.5, 0.3, 0.0]"])
    assert plan_lod(side).level == 4
    model, d = lod_hair_model(side, model_at)
    assert (d.level, model.n_strands) == (3, 40000)
    assert "nearest strands stay lines" in d.reason
    plan = plan_for(side, model)
    assert plan.primitive == "line" and plan.strand_width_px[1] <= LINE_MAX_WIDTH_PX
    assert any(x.effect == "level of detail" and x.reason == d.reason for x in plan.decisions)
    assert plan_for(side, model_at(4)).primitive == "ribbon"  # what holding avoids

    front_model, front = lod_hair_model(s, model_at)
    assert front.level == 4 and plan_for(s, front_model).primitive == "line"
    ribbon = side.with_overrides(["render.primitive='ribbon'"])
    assert lod_hair_model(ribbon, model_at)[1].level == 4
