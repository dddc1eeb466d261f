"""Every WGSL file compiles (naga, through wgpu) composed with the files it requires and only
those; headers, prefixes and the library/entry split follow wgsl/README.md."""

from __future__ import annotations

import re

import pytest

from marschner_wgpu import gpu, wgsl

FILES = wgsl.list_files()
LIBRARY = [f for f in FILES if f.startswith("mw_")]
ENTRY = ["bake_m.wgsl", "bake_n.wgsl"]
BAKE_FILES = ["mw_constants.wgsl", "mw_math.wgsl", "mw_angles.wgsl", "mw_marschner.wgsl",
              "mw_lut.wgsl", "bake_common.wgsl", *ENTRY]


def _strip_comments(text: str) -> str:
    return re.sub(r"//[^\n]*", "", text)


def test_the_expected_files_exist():
    for name in BAKE_FILES:
        assert name in FILES


@pytest.mark.gpu
@pytest.mark.parametrize("name", FILES)
def test_compiles_with_exactly_its_requirements(device, name):
    src = wgsl.source(name)
    banners = re.findall(r"^// ---- (\S+) ----$", src, re.M)
    assert banners == [*wgsl.requirements(name), name]
    device.create_shader_module(label=name, code=src)  # raises GPUValidationError


@pytest.mark.gpu
@pytest.mark.parametrize("name", [f for f in FILES if wgsl.direct_requirements(f)])
def test_fails_without_its_requirements(device, name):
    """The header is needed: the file alone does not compile (so the test above composes
    what it claims)."""
    import wgpu

    with pytest.raises(wgpu.GPUValidationError):
        gpu.get_device().create_shader_module(label=f"{name} alone", code=wgsl.read(name))


@pytest.mark.parametrize("name", FILES)
def test_header(name):
    lines = wgsl.read(name).splitlines()
    assert re.match(r"^// requires:( [\w.]+\.wgsl(, [\w.]+\.wgsl)*)?$", lines[0]), lines[0]
    for req in wgsl.direct_requirements(name):
        assert req in FILES, f"{name} requires missing file {req}"
    assert lines[1] == "//" and lines[2].startswith(f"// {name} — "), \
        "second comment block must start with '// <file> — <purpose>'"
    if name in BAKE_FILES:  # the files of the bake; other passes document their own headers
        head = "\n".join(line for line in lines[:40] if line.startswith("//"))
        assert "Reference" in head, f"{name}: header names no references"


@pytest.mark.parametrize("name", LIBRARY)
def test_library_files_have_no_bindings_or_entry_points_and_prefix_everything(name):
    code = _strip_comments(wgsl.read(name))
    for forbidden in ("@group", "@binding", "@compute", "@vertex", "@fragment", "override ",
                      "var<"):
        assert forbidden not in code, f"{name} (library) contains {forbidden!r}"
    symbols = re.findall(r"^(?:fn|const|struct|alias)\s+(\w+)", code, re.M)
    assert symbols
    bad = [s for s in symbols if not s.startswith(("mw_", "MW_", "Mw"))]
    assert not bad, f"{name}: unprefixed symbols {bad}"


def test_requirements_are_transitive_and_ordered():
    req = wgsl.requirements("bake_n.wgsl")
    assert req.index("mw_constants.wgsl") < req.index("mw_math.wgsl") < \
        req.index("mw_marschner.wgsl") < req.index("bake_common.wgsl")
    assert len(req) == len(set(req))
    assert wgsl.requirements("mw_constants.wgsl") == []
    assert wgsl.source("mw_math.wgsl", with_requirements=False) == \
        "// ---- mw_math.wgsl ----\n" + wgsl.read("mw_math.wgsl")


def test_unknown_file_is_a_clear_error():
    with pytest.raises(FileNotFoundError, match="expected one of"):
        wgsl.read("nope.wgsl")


REFERENCE_TWINS = ["safe_sqrt", "safe_asin", "safe_acos", "wrap_angle", "smoothstep",
                   "cos_theta_d_from_sines", "hair_angles", "gaussian", "longitudinal",
                   "bravais_indices", "fresnel", "transmittance", "sigma_a_prime",
                   "attenuation", "phi_hat", "dphi_hat", "solve_depressed_cubic",
                   "gamma_roots", "azimuthal_lobe", "trt_caustic", "azimuthal_trt",
                   "eccentric_eta", "azimuthal"]


def test_every_reference_function_has_its_wgsl_twin():
    from marschner_wgpu import reference

    code = "".join(_strip_comments(wgsl.read(f)) for f in LIBRARY)
    defined = set(re.findall(r"^fn (mw_\w+)", code, re.M))
    for name in REFERENCE_TWINS:
        assert hasattr(reference, name), name
        assert f"mw_{name}" in defined, f"mw_{name} missing"
