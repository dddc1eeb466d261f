"""``marschner-wgpu bench pathtrace``: the metric, the tiles, the reference cache key, the n/a
rows and the cache without Mitsuba; with Mitsuba, issue 16's CI band on the dual-scattering
row (image means) and issue 23's tiles, hair only and head on (96², 32 spp, one melanin: two
Mitsuba renders).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from support.expect import require_module

import marschner_wgpu.bench.pathtrace as bp
from marschner_wgpu.hair import HairModel
from marschner_wgpu.pathtrace import tiles
from marschner_wgpu.scene import load_scene

# --- the metric ---------------------------------------------------------------------------


def test_image_mean_is_over_every_pixel_and_hair_mean_per_covered_area():
    """4×4 image, two pixels lit. Ours-like (alpha 1): image mean 2·(1, 2, 3)/16, hair mean
    over the lit pixels. Mitsuba-like (half coverage, rgb halved): the same image mean at
    half the radiance, the hair mean per covered area (1, 2, 3) again."""
    ours = np.zeros((4, 4, 4), np.float32)
    ours[..., 3] = 1.0
    ours[1, 1, :3] = ours[2, 3, :3] = (1.0, 2.0, 3.0)
    m = bp.image_metrics(ours)
    assert m["image_mean"] == pytest.approx((0.125, 0.25, 0.375))
    assert m["hair_mean"] == pytest.approx((1.0, 2.0, 3.0))
    assert m["chroma"] == pytest.approx((0.5, 1.5))
    assert m["coverage"] == pytest.approx(2 / 16)

    ref = np.zeros((4, 4, 4), np.float32)
    ref[1, 1] = ref[2, 3] = (0.5, 1.0, 1.5, 0.5)
    r = bp.image_metrics(ref)
    assert r["image_mean"] == pytest.approx((0.0625, 0.125, 0.1875))
    assert r["hair_mean"] == pytest.approx((1.0, 2.0, 3.0))
    assert r["coverage"] == pytest.approx(1 / 16)


def _m(rgb):
    return {"image_mean": rgb, "hair_mean": rgb, "chroma": bp.chromaticity(rgb)}


@pytest.mark.parametrize(("ours", "radiance_inside", "chroma_inside"), [
    ((1.0, 1.0, 1.0), True, True),
    ((1.19, 1.19, 1.19), True, True),      # 19 % brighter, same colour
    ((1.21, 1.21, 1.21), False, True),     # 21 %: outside ±20 %
    ((0.81, 0.81, 0.81), True, True),
    ((1.09, 1.0, 0.92), True, True),       # r/g +9 %, b/g −8 %
    ((1.11, 1.0, 1.0), True, False),       # r/g +11 %: outside 10 %
    ((1.0, 0.0, 1.0), False, False),       # g = 0: NaN chroma is outside
])
def test_bands_at_their_edges(ours, radiance_inside, chroma_inside):
    c = bp.compare_metrics(_m(ours), _m((1.0, 1.0, 1.0)))
    assert c["radiance_inside"] is radiance_inside
    assert c["chroma_inside"] is chroma_inside


def test_ratio_and_chroma_error_values():
    c = bp.compare_metrics(_m((0.3, 0.2, 0.1)), _m((0.2, 0.2, 0.2)))
    assert c["ratio"] == pytest.approx((1.5, 1.0, 0.5))
    assert c["chroma_error"] == pytest.approx((0.5, -0.5))


def test_melanin_override_is_from_melanin():
    """σ_a = c·(0.419, 0.697, 1.37) [C16] per unit radius."""
    scene = load_scene(_tiny_dict(), overrides=[bp.melanin_override(0.3)])
    assert scene.material.params.sigma_a == pytest.approx((0.1257, 0.2091, 0.411))


# --- the cache key ------------------------------------------------------------------------


def _tiny_dict():
    return {"head": {"enabled": False},
            "hair": {"generator": "straight", "strands": 20, "scalp": "sphere"},
            "render": {"width": 48, "height": 48, "msaa": 1}}


def _model():
    y = np.linspace(-1.0, 1.0, 11)
    return HairModel(points=np.stack([np.zeros_like(y), y, np.zeros_like(y)], 1), counts=[11])


def _key(scene=None, model=None, ref="full", spp=16, radius=None, version="3.9.1",
         code="c0"):
    scene = load_scene(_tiny_dict()) if scene is None else scene
    return bp.reference_key(bp.reference_inputs(
        scene, _model() if model is None else model, bp.REFERENCES[ref], spp, radius,
        mitsuba_version=version, code=code))


def _with(*overrides):
    return load_scene(_tiny_dict(), overrides=list(overrides))


def _moved_model():
    m = _model()
    pts = m.points.copy()
    pts[3, 0] += 1e-3
    return HairModel(points=pts, counts=m.counts)


@pytest.mark.parametrize("change", [
    {"scene": "camera.fov_deg=40.0"}, {"scene": "material.sigma_a=[1.0, 2.0, 3.0]"},
    {"scene": "lights=[]"}, {"scene": "render.width=64"},
    {"scene": "render.background=[0.1, 0.0, 0.0]"}, {"scene": "hair.strands=21"},
    {"model": "moved"}, {"ref": "single_shadowed"}, {"ref": "single"}, {"spp": 17},
    {"radius": 1e-3}, {"version": "3.9.2"}, {"code": "c1"},
], ids=lambda c: next(iter(c.values())))
def test_key_changes_with_what_determines_the_reference(change):
    kw = dict(change)
    if "scene" in kw:
        kw["scene"] = _with(kw["scene"])
    if "model" in kw:
        kw["model"] = _moved_model()
    assert _key(**kw) != _key()


@pytest.mark.parametrize("override", [
    "effects.shadows='deep'", "effects.lobes=['R']", "render.msaa=4", "render.lut_size=64",
    "render.shading='analytic'", "render.exposure=1.0", "material.diffuse_strength=0.5",
    "material.ambient_color=[0.1, 0.1, 0.1]", "material.opacity=0.5",
])
def test_key_ignores_what_only_ours_uses(override):
    """A re-run after changing our renderer's settings reuses the cached references."""
    assert _key(_with(override)) == _key()


def test_key_covers_the_reference_code_and_mitsuba_version():
    inputs = bp.reference_inputs(load_scene(_tiny_dict()), _model(), bp.REFERENCES["full"],
                                 16, None)
    assert len(inputs["code"]) == 64 and inputs["mitsuba"]


# --- rows ---------------------------------------------------------------------------------


def test_row_with_unknown_key_is_na_with_the_scene_errors_first_line():
    row = bp.Row("future", "full", ("effects.no_such_effect='dual'",))
    scene, why = bp.resolve_row(load_scene(_tiny_dict()), row)
    assert scene is None
    assert why.startswith("n/a: ") and "\n" not in why
    assert "effects.no_such_effect" in why and "unknown key" in why


def test_defaults_with_unknown_keys_are_dropped_known_ones_applied():
    base = load_scene(_tiny_dict())
    row = bp.Row("r", "single", ("render.lut_size=64",),
                 ("effects.no_such_effect='none'", "effects.shadows='deep'"))
    scene, why = bp.resolve_row(base, row)
    assert why is None
    assert scene.effects.shadows == "deep" and scene.render.lut_size == 64


def test_every_row_names_a_reference():
    assert [r.name for r in bp.ROWS] == ["single", "single_shadowed", "dual", "dual_shadowed"]
    assert {r.reference for r in bp.ROWS} <= set(bp.REFERENCES)
    assert {r.name: r.reference for r in bp.ROWS} == {
        "single": "single", "single_shadowed": "single_shadowed", "dual": "full",
        "dual_shadowed": "full"}


def test_bundled_name_is_a_bundled_scene():
    assert bp.scene_source("bundled:backlit") == "bundled:scenes/backlit.toml"
    assert bp.scene_source("bundled:scenes/x.toml") == "bundled:scenes/x.toml"


# --- the run without Mitsuba: a fake reference, the cache, the table ----------------------


class _FakeReference:
    def __init__(self, scene, bounces):
        h, w = scene.render.height, scene.render.width
        self.hdr = np.zeros((h, w, 4), np.float32)
        self.hdr[h // 2, :, :] = (0.01 * bounces, 0.02, 0.03, 0.5)
        self.timings = {"total": 0.5}


@pytest.fixture
def fake_mitsuba(monkeypatch):
    import marschner_wgpu.pathtrace as pt

    calls = []

    def fake(scene, *, model, spp, bounces, shadows, radius):
        calls.append((bounces, shadows))
        return _FakeReference(scene, bounces)

    monkeypatch.setattr(pt, "require_mitsuba", lambda: None)
    monkeypatch.setattr(pt, "reference_render", fake)
    return calls


def test_cached_rerun_renders_only_ours_and_keeps_na_rows(fake_mitsuba, renderer, tmp_path):
    rows = [bp.ROWS[0], bp.Row("future", "full", ("effects.no_such_effect='dual'",))]
    kw = dict(source=_tiny_dict(), melanins=(1.3,), size=32, spp=4, rows=rows,
              cache_dir=tmp_path, renderer=renderer)
    first = bp.bench_pathtrace(**kw)
    assert sorted(fake_mitsuba) == [(2, False), (2, True), (32, True)]
    assert len(list(tmp_path.glob("*.npy"))) == 3
    second = bp.bench_pathtrace(**kw)
    assert len(fake_mitsuba) == 3, "a cached reference was rendered again"
    assert all(r["cached"] for r in second["references"])
    assert [r["row"] for r in second["rows"]] == ["single", "future"]
    ok, na = second["rows"]
    assert ok["status"] == "ok" and na["status"].startswith("n/a: ")
    assert ok["ratio"] == first["rows"][0]["ratio"]
    table = bp.format_table(second)
    assert "n/a: " in table and "future" in table and "(cached)" in table
    # the fake's image mean, by hand: one row of 32 pixels at 0.02 (g) over 32 × 32
    (full,) = [r for r in second["references"] if r["reference"] == "full"]
    assert full["image_mean"][1] == pytest.approx(0.02 / 32)


def test_a_refused_row_is_an_error_line_and_the_others_run(fake_mitsuba, tmp_path):
    """Our renderer raising a MarschnerError for one row's scene marks that row
    "error: <first line>"; the next row is still measured."""
    from marschner_wgpu.errors import RenderError

    class Renderer:
        def render_hair(self, model, scene):
            if scene.effects.shadows == "deep":
                raise RenderError("deep shadows refused here\nsecond line")
            return _FakeReference(scene, 2)

    rows = [bp.Row("refused", "single", ("effects.shadows='deep'",)),
            bp.Row("fine", "single", ("effects.shadows='none'",))]
    out = bp.bench_pathtrace(_tiny_dict(), melanins=(1.3,), size=16, spp=1, rows=rows,
                             cache_dir=None, renderer=Renderer())
    refused, fine = out["rows"]
    assert refused["status"] == "error: deep shadows refused here"
    assert fine["status"] == "ok" and fine["ratio"] == pytest.approx((1.0, 1.0, 1.0))


def test_missing_mitsuba_is_one_line(monkeypatch, capsys):
    import marschner_wgpu.pathtrace as pt
    from marschner_wgpu.cli import main
    from marschner_wgpu.extras import MissingDependencyError

    def missing():
        raise MissingDependencyError("marschner-wgpu reference needs mitsuba, which is not "
                                     "installed: pip install 'marschner-wgpu[reference]'")

    monkeypatch.setattr(pt, "require_mitsuba", missing)
    assert main(["bench", "pathtrace", "--size", "16"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "marschner-wgpu[reference]" in err


def test_registered_with_help(capsys):
    from marschner_wgpu.cli import main
    from marschner_wgpu.cli.bench import BENCHES

    assert BENCHES["pathtrace"] == "marschner_wgpu.bench.pathtrace:run_bench_pathtrace"
    with pytest.raises(SystemExit) as e:
        main(["bench", "pathtrace", "--help"])
    assert e.value.code == 0 and "--melanin" in capsys.readouterr().out


# --- where the light goes: the tiles, without Mitsuba ---------------------------------------


def test_tile_ratios_over_the_subject_box_and_the_share_floor():
    """A 40×40 black image with a 16×16 subject at rows 8–23, columns 12–27: 4×4 tiles of
    4×4 pixels. The reference is uniform (each tile 1/16 of the light); ours is twice as
    bright in the top-left tile and zero in the bottom-right one."""
    ref = np.zeros((40, 40, 3), np.float32)
    ref[8:24, 12:28] = 1.0
    ours = ref.copy()
    ours[8:12, 12:16] = 2.0
    ours[20:24, 24:28] = 0.0
    t = bp.tile_ratios(ours, ref)
    assert t["box"] == (8, 24, 12, 28)
    assert np.allclose(t["share"], 1 / 16)
    want = np.ones((4, 4))
    want[0, 0], want[3, 3] = 2.0, 0.0
    assert np.allclose(t["ratio"], want)
    assert (t["min"], t["max"]) == (0.0, 2.0)
    assert not t["inside"]
    # a tile with less than 2 % of the light does not count
    ref[8:12, 12:16] = 0.01
    t = bp.tile_ratios(ours, ref)
    assert np.isnan(t["ratio"][0, 0]) and t["share"][0, 0] < bp.TILE_MIN_SHARE
    ours[20:24, 24:28] = 1.0
    assert bp.tile_ratios(ours, ref)["inside"]


def test_tile_band_edges():
    assert bp.TILE_BAND == (0.75, 1.33)
    assert tiles.tiles_inside(np.array([[0.75, 1.33], [np.nan, 1.0]]))
    assert not tiles.tiles_inside(np.array([[0.749, 1.0]]))
    assert not tiles.tiles_inside(np.array([[1.331]]))
    assert not tiles.tiles_inside(np.full((2, 2), np.nan)), "no tile counts"


def test_tile_light_is_luminance_over_the_lit_pixels_of_either_image():
    """A red error weighs 0.2126 of a green one (Rec. 709), and light ours puts beyond the
    reference's silhouette widens the box."""
    ref = np.zeros((16, 16, 3), np.float32)
    ref[4:12, 4:12] = 1.0
    ours = ref.copy()
    ours[4:6, 4:6, 0] = 2.0  # tile (0, 0) of 2×2-pixel tiles: red doubled
    t = bp.tile_ratios(ours, ref)
    assert t["box"] == (4, 12, 4, 12)
    assert t["ratio"][0, 0] == pytest.approx(1 + tiles.LUMINANCE[0])
    ours[13, 14] = 1.0  # a stray lit pixel outside the reference's box
    assert bp.tile_ratios(ours, ref)["box"] == (4, 14, 4, 15)


def test_head_on_case_keeps_the_head_and_mitsuba_gets_per_point_radii():
    assert "head.enabled=false" in bp.forced(False) and not any(
        f.startswith("head.") for f in bp.forced(True))
    assert "effects.ambient=false" in bp.forced(True)
    import inspect
    src = inspect.getsource(bp.bench_pathtrace)
    assert "radius = None" in src  # the per-point radii of strand_radii, taper included


# --- with Mitsuba: issue 16's CI band, issue 23's tiles -----------------------------------

#: Issue 16's bands loosened for a small, noisy run (96², 32 spp). The hair is the default
#: scene's as our renderer draws it at 96² (its level of detail: 30 000 of 120 000 strands,
#: 4× as wide), the model's own per-point radii (taper included) in both renderers. 300 strands
#: (the run before issue 17) is hair 100× thinner optically, where dual scattering's
#: dense-hair model overshoots (blond 1.65 / 1.49 / 1.28). The chromaticity band was 15 %
#: until the deep maps filtered transmittance instead of the strand count (docs/shadows.md,
#: "Filtering the transmittance"): hair only, b/g went from −14.9 % (0.1 % inside it) to
#: −17.2 % here, the rim light's too-red forward scattering showing once the count's average
#: stopped darkening the shadows' edges, while the key light's shadows came within 2 % of
#: Mitsuba's and black hair from 0.72 to 0.80 of it; so 20 %, still a regression catcher.
CI_RADIANCE_BAND, CI_CHROMA_BAND = 0.35, 0.20
#: The tiles at 96², 32 spp (hair only and head on). Before the eye visibility (the hair's
#: fragments weighted by [MB13]'s depth weight alone) and the 1024² maps, today's default read
#: 0.14–1.42 hair only (0.61 / 0.54 / 0.46) and 0.31–1.02 head on; with them, at 256², 32 spp
#: (``marschner-wgpu bench pathtrace [--head] --melanin 1.3 --size 256 --spp 32``) the hair
#: only is 1.20 / 1.09 / 0.91, tiles 0.59–1.80, and the head on 1.00 / 0.98 / 0.95, tiles
#: 0.34–1.22 (0.43–1.67 and 0.25–1.03 before the transmittance filter; here at 96²:
#: 0.53–1.82 and 0.32–1.04). The worst are the rim light's: the crown under it (0.34 head
#: on) and the right edge (0.62), its terminators, and the broad forward scattering right of
#: the parting (1.80 hair only). So the CI band is a regression catcher around today's state:
#: 0.2 below (the crown tile), 2.0 above (the hair only's top); issue 23's target,
#: TILE_BAND [0.75, 1.33], is the strict xfail below.
CI_TILE_BAND = (0.2, 2.0)
#: One melanin for the hair only and one for the head on: 2 Mitsuba renders, no own ratios.
CI_CASES = {"hair": False, "head": True}
CI_PARAMS = list(CI_CASES)


@pytest.fixture(scope="module")
def dual_runs(renderer):
    require_module("mitsuba", "pip install 'marschner-wgpu[reference]'")
    from marschner_wgpu.pathtrace.mitsuba_scene import drawn_model
    from marschner_wgpu.scene import default_scene_path, load_scene

    rows = [r for r in bp.ROWS if r.name == "dual_shadowed"]
    # once for both cases: the strands our renderer draws at 96² (the level of detail: 30 000
    # of the 120 000, 4× as wide), the same strands and per-point radii in Mitsuba
    scene = load_scene(default_scene_path(), overrides=["render.width=96", "render.height=96"])
    model = drawn_model(scene)
    assert model.n_strands == 30000
    return {name: bp.bench_pathtrace(melanins=(1.3,), size=96, spp=32, strands=None,
                                     rows=rows, cache_dir=None, renderer=renderer,
                                     head=head, own_ratios=False, model=model)
            for name, head in CI_CASES.items()}


def _row(dual_runs, case):
    (row,) = dual_runs[case]["rows"]
    assert row["status"] == "ok", f"dual_shadowed ({case}): {row['status']}"
    return row


@pytest.mark.parametrize("case", CI_PARAMS)
def test_dual_shadowed_within_ci_band(dual_runs, case):
    row = _row(dual_runs, case)
    ratio, chroma = row["ratio"], row["chroma_error"]
    assert all(abs(r - 1.0) <= CI_RADIANCE_BAND for r in ratio), (
        f"{case}: image-mean ours / Mitsuba full = "
        f"{[round(r, 3) for r in ratio]}, outside ±{CI_RADIANCE_BAND:.0%}")
    assert all(abs(e) <= CI_CHROMA_BAND and math.isfinite(e) for e in chroma), (
        f"{case}: chromaticity error r/g, b/g = "
        f"{[f'{e:+.1%}' for e in chroma]}, outside {CI_CHROMA_BAND:.0%}")


@pytest.mark.parametrize("case", CI_PARAMS)
def test_dual_shadowed_tiles_within_ci_band(dual_runs, case):
    row = _row(dual_runs, case)
    t = row["tiles"]
    lo, hi = CI_TILE_BAND
    counted = np.isfinite(t["ratio"])
    assert counted.sum() >= 6, f"{case}: only {counted.sum()} tiles hold ≥ 2 % of the light"
    assert lo <= t["min"] and t["max"] <= hi, (
        f"{case}: tile ratios {t['min']:.2f}..{t['max']:.2f} outside {CI_TILE_BAND}:\n"
        f"{np.round(t['ratio'], 2)}")


@pytest.mark.xfail(strict=True, reason="issue 23: the rim light's tiles (crown 0.34, right edge "
                                        "0.62 head on; 0.59–1.80 hair only)")
@pytest.mark.parametrize("case", list(CI_CASES))
def test_dual_shadowed_tiles_within_issue_23_band(dual_runs, case):
    assert _row(dual_runs, case)["tiles_inside"], "some tile outside [0.75, 1.33]"
