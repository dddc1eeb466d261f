"""``marschner-wgpu bake --dual``: both backends write a format-3 file with the dual table that
loads, agree with each other, and a render from the saved file equals the render from the
baked ``Luts``; a file without the table is refused by a dual render with the bake command."""

from __future__ import annotations

import numpy as np
import pytest

from marschner_wgpu import MarschnerParams, cli, lut
from marschner_wgpu.model import dual

SMALL = ["--m-size", "16", "--n-size", "16"]
#: As tests/bake/test_bake_dual.py: rgba32float per-row tolerance relative to the row's
#: largest |value| (float32 sums of 96 × 48 terms on lavapipe).
ROW_RTOL_F32 = 1e-4


def test_numpy_bake_dual_writes_a_format_3_file_that_loads(tmp_path, capsys):
    out = tmp_path / "d.npz"
    assert cli.main(["bake", "--backend", "numpy", *SMALL, "--dual", "-o", str(out)]) == 0
    a = lut.load_luts(out)
    assert int(a["format_version"]) == 3 and a["dual"].shape == (9, dual.DUAL_SIZE, 4)
    want = dual.dual_table(MarschnerParams())
    np.testing.assert_allclose(a["dual"][dual.DUAL_ROWS.index("a_f"), :, :3], want["a_f"],
                               rtol=1e-6)
    printed = capsys.readouterr().out
    assert f"wrote {tmp_path / 'd_dual.png'}" in printed and (tmp_path / "d_dual.png").is_file()


def test_bake_without_dual_has_no_table(tmp_path, capsys):
    out = tmp_path / "n.npz"
    assert cli.main(["bake", "--backend", "numpy", *SMALL, "--no-dual", "-o", str(out)]) == 0
    a = lut.load_luts(out)
    assert "dual" not in a and "dual_theta" not in a
    assert not (tmp_path / "n_dual.png").exists()


@pytest.mark.gpu
def test_gpu_bake_dual_file_loads_and_matches_the_numpy_backend(tmp_path, device, capsys):
    g, n = tmp_path / "g.npz", tmp_path / "n.npz"
    assert cli.main(["bake", *SMALL, "--format", "rgba32float", "--dual", "-o", str(g)]) == 0
    assert cli.main(["bake", "--backend", "numpy", *SMALL, "--dual", "-o", str(n)]) == 0
    got, want = lut.load_luts(g)["dual"], lut.load_luts(n)["dual"]
    np.testing.assert_array_equal(lut.load_luts(g)["dual_theta"], lut.load_luts(n)["dual_theta"])
    for r, name in enumerate(dual.DUAL_ROWS):
        scale = max(np.abs(want[r]).max(), 1e-6)
        err = np.abs(got[r] - want[r]).max() / scale
        assert err <= ROW_RTOL_F32, f"row {name}: {err:.2e} (> {ROW_RTOL_F32})"


DUAL_SCENE = ["render.width=48", "render.height=48", "render.msaa=1", "hair.strands=40",
              "render.lut_size=32", 'effects.multiple_scattering="dual"',
              "effects.auto_cull=false"]


@pytest.mark.gpu
def test_render_from_a_saved_v3_file_equals_the_render_from_the_baked_luts(tmp_path, device,
                                                                           capsys):
    """The file holds the GPU bake's texels exactly (f16 widened to f32 and back), so the two
    renders of the default scene with dual scattering are the same bytes."""
    from marschner_wgpu.render import Renderer
    from marschner_wgpu.scene import default_scene_path

    baked = Renderer().render(default_scene_path(), overrides=DUAL_SCENE)
    plan = baked.plan
    assert "bake_dual" in plan.passes and plan.shading == "lut"
    out = tmp_path / "v3.npz"
    assert cli.main(["bake", "--m-size", str(plan.lut_size), "--n-size", str(plan.lut_size),
                     "--supersample", str(plan.supersample), "--n-axis", plan.n_axis,
                     "--format", plan.lut_format, "--dual", "-o", str(out)]) == 0
    from_file = Renderer(luts=out).render(default_scene_path(), overrides=DUAL_SCENE)
    assert from_file.plan.passes == plan.passes
    np.testing.assert_array_equal(from_file.hdr, baked.hdr)
    np.testing.assert_array_equal(from_file.image, baked.image)
    # the dual table matters here: the render without it differs
    single = Renderer().render(default_scene_path(), overrides=[
        *DUAL_SCENE[:-2], 'effects.multiple_scattering="none"'])
    assert not np.array_equal(single.hdr, baked.hdr)


@pytest.mark.gpu
def test_a_dual_render_refuses_luts_without_the_table(tmp_path, device, capsys):
    """A format-2 style file (no dual) given to a render that runs dual scattering: a
    RenderError naming the bake --dual command; the same file renders with dual off and the
    environment light off (with Marschner shading ``effects.ambient`` reads the dual table
    too, docs/model.md "Environment light")."""
    from marschner_wgpu.errors import RenderError
    from marschner_wgpu.render import Renderer
    from marschner_wgpu.scene import default_scene_path

    out = tmp_path / "v2.npz"
    assert cli.main(["bake", "--m-size", "32", "--n-size", "32", "--no-dual", "-o",
                     str(out)]) == 0
    renderer = Renderer(luts=out)
    with pytest.raises(RenderError) as ei:
        renderer.render(default_scene_path(), overrides=DUAL_SCENE)
    msg = str(ei.value)
    assert "marschner-wgpu bake --dual -o" in msg and "multiple_scattering" in msg, msg
    with pytest.raises(RenderError) as ei:  # dual off, the environment on: still the table
        renderer.render(default_scene_path(), overrides=[
            *DUAL_SCENE[:-2], 'effects.multiple_scattering="none"', "effects.ambient=true"])
    msg = str(ei.value)  # the error names the reader that needs the table
    assert "the environment term (effects.ambient)" in msg and "dual scattering (" not in msg
    result = renderer.render(default_scene_path(), overrides=[
        *DUAL_SCENE[:-2], 'effects.multiple_scattering="none"', "effects.ambient=false"])
    assert "bake_dual" not in result.plan.passes
    assert result.image[..., :3].any()

