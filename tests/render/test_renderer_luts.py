"""``Renderer(luts=...)``: each documented kind renders the same image, anything else is refused
in ``__init__``, and LUTs of another material give one warning per Renderer.

The scene keeps the default effects (dual scattering and the environment term of
``effects.ambient`` both sample ``lut_dual``), so every kind of LUTs here carries the
dual-scattering table (``dual=True``) and the comparisons show it travels through each kind."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from marschner_wgpu import lut
from marschner_wgpu.bake import bake_luts
from marschner_wgpu.errors import ArgumentError, LutFormatError
from marschner_wgpu.gpu.textures import HostLuts, luts_from_arrays
from marschner_wgpu.model.dual import DUAL_SIZE
from marschner_wgpu.model.params import MarschnerParams
from marschner_wgpu.render import Renderer
from marschner_wgpu.render.renderer import LutMaterialWarning
from marschner_wgpu.scene import load_scene

pytestmark = pytest.mark.gpu

SIZE = 32
SCENE = {"render": {"width": 48, "height": 48, "msaa": 1, "lut_size": SIZE,
                    "n_axis": "cos_phi"},
         # strands ≈ 0.7 px wide (not the physical 3.5e-4, ≈ 0.01 px here, which would leave the
         # image to the head and background): the LUTs must show for the comparisons to mean
         # anything (test_the_luts_show_in_the_image)
         "hair": {"strands": 150, "segments": 8, "radius": 0.02, "taper": 0.0}}


@pytest.fixture(scope="module")
def scene():
    return load_scene(SCENE)


@pytest.fixture(scope="module")
def arrays(scene):
    return lut.bake_numpy(scene.material.params, SIZE, SIZE, n_axis="cos_phi", dual=True)


@pytest.fixture(scope="module")
def npz(arrays, scene, tmp_path_factory):
    path = tmp_path_factory.mktemp("luts") / "luts.npz"
    lut.save_luts(path, arrays, scene.material.params)
    return path


@pytest.fixture(scope="module")
def reference(device, arrays, scene):
    return Renderer(luts=luts_from_arrays(arrays)).render(scene)


def _same(result, reference):
    assert np.array_equal(result.image, reference.image)


def _has_dual(renderer):
    """The LUTs the renderer was given kept the dual-scattering table."""
    assert renderer.luts_override.dual_view is not None
    assert renderer.luts_override.dual_size == DUAL_SIZE  # bake_numpy's default width


def test_the_luts_show_in_the_image(device, scene, reference):
    """LUTs of another material change the picture: an equality below would catch wrong LUTs."""
    other = lut.bake_numpy(MarschnerParams.from_melanin(8.0), SIZE, SIZE, n_axis="cos_phi",
                           dual=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LutMaterialWarning)
        image = Renderer(luts=luts_from_arrays(other)).render(scene).image
    changed = np.abs(image.astype(int) - reference.image.astype(int)).max(axis=-1) > 2
    assert changed.sum() > 50, int(changed.sum())


def test_host_luts(device, arrays, scene, reference):
    host = luts_from_arrays(arrays)
    assert isinstance(host, HostLuts) and host.params == scene.material.params
    r = Renderer(luts=host)
    _has_dual(r)
    assert r.luts_override is host
    _same(r.render(scene), reference)


def test_dict_of_arrays(device, arrays, scene, reference):
    r = Renderer(luts=arrays)
    _has_dual(r)
    assert isinstance(r.luts_override, HostLuts)
    _same(r.render(scene), reference)


def test_load_luts_dict(device, npz, scene, reference):
    loaded = lut.load_luts(npz)
    r = Renderer(luts=loaded)
    _has_dual(r)
    assert r.luts_override.params == scene.material.params
    _same(r.render(scene), reference)


@pytest.mark.parametrize("as_str", [False, True], ids=["Path", "str"])
def test_npz_path(device, npz, scene, reference, as_str):
    r = Renderer(luts=str(npz) if as_str else npz)
    _has_dual(r)
    assert isinstance(r.luts_override, HostLuts)
    assert r.luts_override.n_axis == "cos_phi"
    _same(r.render(scene), reference)


def test_gpu_bake(device, scene):
    luts = bake_luts(scene.material.params, SIZE, SIZE, n_axis="cos_phi", dual=True)
    r = Renderer(luts=luts)
    assert r.luts_override is luts
    assert np.array_equal(r.render(scene).image, Renderer().render(scene).image)


@pytest.mark.parametrize("bad", [42, [1, 2], np.zeros((4, 4)), object()],
                         ids=["int", "list", "ndarray", "object"])
def test_other_kinds_are_refused_in_init(device, bad):
    with pytest.raises(ArgumentError, match=r"Renderer\(luts=\.\.\.\): got .*; expected .*Luts"
                                            r".*HostLuts.*load_luts.*\.npz") as info:
        Renderer(luts=bad)
    assert type(bad).__qualname__ in str(info.value)


def test_dict_without_lut_arrays_is_refused(device):
    with pytest.raises(ArgumentError, match=r"lacks \['M', 'N_R', 'N_TT', 'N_TRT'\]"):
        Renderer(luts={"x": np.zeros(3)})


def test_bad_npz_path_is_a_lut_format_error(device, tmp_path):
    with pytest.raises(LutFormatError, match="no such file"):
        Renderer(luts=tmp_path / "missing.npz")


def test_other_material_warns_once_per_renderer(device, scene):
    other = MarschnerParams(eta=1.8, sigma_a=scene.material.params.sigma_a)
    r = Renderer(luts=lut.bake_numpy(other, SIZE, SIZE, n_axis="cos_phi", dual=True))
    with pytest.warns(LutMaterialWarning, match=r"eta 1\.8 \(LUTs\) vs 1\.55 \(scene\)"):
        r.render(scene)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r.render(scene)  # no second warning from this renderer
        r.render(scene.with_overrides(["material.eta=1.6"]))
    with pytest.warns(LutMaterialWarning):  # a new renderer warns again
        again = lut.bake_numpy(other, SIZE, SIZE, n_axis="cos_phi", dual=True)
        Renderer(luts=again).render(scene)


def test_same_material_does_not_warn(device, arrays, scene):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Renderer(luts=arrays).render(scene)


def test_luts_without_params_do_not_warn(device, arrays, scene):
    bare = {k: v for k, v in arrays.items() if k != "params_json"}
    r = Renderer(luts=bare)
    assert r.luts_override.params is None
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r.render(scene.with_overrides(["material.eta=1.7"]))
