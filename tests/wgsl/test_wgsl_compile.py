"""Every WGSL file compiles (naga, through wgpu) composed with the files it requires and only
those; headers, prefixes and the three kinds of file (library mw_*, bindings bind_*, entry
entry_*) follow wgsl/README.md."""

from __future__ import annotations

import re

import pytest

from marschner_wgpu import gpu, wgsl

FILES = wgsl.list_files()
LIBRARY = [f for f in FILES if f.startswith("mw_")]
BINDINGS = [f for f in FILES if f.startswith("bind_")]
ENTRY = [f for f in FILES if f.startswith("entry_")]
BAKE_ENTRY = ["entry_bake_m.wgsl", "entry_bake_n.wgsl"]
BAKE_FILES = ["mw_constants.wgsl", "mw_math.wgsl", "mw_angles.wgsl", "mw_marschner.wgsl",
              "mw_lut.wgsl", "bind_bake.wgsl", *BAKE_ENTRY]
#: A file may require files of its own kind or a lower one; entry files no other entry file.
MAY_REQUIRE = {"library": {"library"}, "bindings": {"library", "bindings"},
               "entry": {"library", "bindings"}}
BINDING = re.compile(r"@group\s*\(|@binding\s*\(")
ENTRY_POINT = re.compile(r"@(?:compute|vertex|fragment)\b")


def _strip_comments(text: str) -> str:
    return re.sub(r"//[^\n]*", "", text)


def test_the_expected_files_exist():
    for name in [*BAKE_FILES, "bind_hair.wgsl", "entry_hair_lines.wgsl", "entry_hair_oit.wgsl",
                 "entry_hair_ribbon.wgsl", "mw_coverage.wgsl", "mw_oit.wgsl"]:
        assert name in FILES


def test_every_file_is_of_one_kind_by_its_name():
    unprefixed = set(FILES) - {*LIBRARY, *BINDINGS, *ENTRY}
    assert not unprefixed, f"files without a kind prefix (mw_, bind_, entry_): {unprefixed}"
    assert {wgsl.kind(f) for f in LIBRARY} == {"library"}
    assert {wgsl.kind(f) for f in BINDINGS} == {"bindings"}
    assert {wgsl.kind(f) for f in ENTRY} == {"entry"}
    with pytest.raises(ValueError, match="starts with one of mw_, bind_, entry_"):
        wgsl.kind("hair.wgsl")


@pytest.mark.parametrize("name", FILES)
def test_requires_only_files_of_a_lower_kind(name):
    """entry → bindings/library, bindings → library/bindings, library → library."""
    allowed = MAY_REQUIRE[wgsl.kind(name)]
    bad = [r for r in wgsl.direct_requirements(name) if wgsl.kind(r) not in allowed]
    assert not bad, f"{name} ({wgsl.kind(name)}) requires {bad}: allowed kinds {sorted(allowed)}"


@pytest.mark.parametrize("name", BINDINGS)
def test_bind_files_have_bindings_and_no_entry_points(name):
    code = _strip_comments(wgsl.read(name))
    assert BINDING.search(code), f"{name} (bindings) declares no @group/@binding"
    assert not ENTRY_POINT.search(code), f"{name} (bindings) declares an entry point"


@pytest.mark.parametrize("name", ENTRY)
def test_entry_files_have_entry_points(name):
    assert ENTRY_POINT.search(_strip_comments(wgsl.read(name))), f"{name}: no entry point"


def test_entry_points_and_bindings_kept_their_names_and_numbers():
    """The file split (bind_hair.wgsl) and renames changed no entry point and no binding: the
    Python side only changed file names."""
    def points(names):
        code = "".join(_strip_comments(wgsl.read(n)) for n in names)
        return set(re.findall(r"@(?:compute|vertex|fragment)[^{]*?\bfn\s+(\w+)", code))

    def bindings(name):
        return set(re.findall(r"@group\((\d)\)\s*@binding\((\d)\)\s*var(?:<[\w, ]+>)?\s+(\w+)",
                              _strip_comments(wgsl.source(name))))

    assert points(["entry_hair_lines.wgsl"]) == {"vs_hair", "fs_hair"}
    # The eye-visibility planes (plan.visibility) add one fragment entry to each.
    assert points(["entry_hair_oit.wgsl"]) == {"vs_hair_oit", "fs_hair_oit",
                                               "fs_hair_oit_eye_opacity"}
    assert points(["entry_hair_ribbon.wgsl"]) == {"vs_hair_ribbon", "fs_hair_ribbon",
                                                  "fs_hair_ribbon_eye_opacity"}
    hair = {("0", "0", "frame"), ("0", "1", "lights"), ("0", "2", "hair_material"),
            ("1", "0", "lut_m"), ("1", "1", "lut_n"), ("1", "2", "lut_sampler"),
            ("1", "3", "lut_dual"), ("1", "4", "lut_dual_response"),
            ("2", "0", "shadow_frames"), ("2", "1", "shadow_maps"),
            ("2", "2", "shadow_first_depth"), ("2", "3", "shadow_sampler"),
            ("2", "4", "shadow_gather_sampler")}
    # Group 3 (issue 17): the coverage passes' MwStrandRaster, and the ribbon's storage.
    hair |= {("3", "0", "strand_raster")}
    eye = {("3", "4", "eye_visibility"), ("3", "5", "eye_planes"), ("3", "6", "eye_first_depth")}
    assert bindings("entry_hair_lines.wgsl") == hair
    assert bindings("entry_hair_oit.wgsl") == hair | eye
    assert bindings("entry_hair_ribbon.wgsl") == hair | eye | {
        ("3", "1", "ribbon_points"), ("3", "2", "ribbon_indices"), ("3", "3", "ribbon_alpha")}
    assert bindings("entry_bake_m.wgsl") == bindings("entry_bake_n.wgsl") == {
        ("0", "0", "mw_bake_params"), ("0", "1", "mw_bake_out")}


def test_old_file_names_still_work():
    for old, new in wgsl.RENAMED.items():
        assert old not in FILES and new in FILES
        assert wgsl.read(old) == wgsl.read(new)
        assert wgsl.source(old) == wgsl.source(new)
        assert wgsl.requirements(old) == wgsl.requirements(new)
        assert wgsl.kind(old) == wgsl.kind(new)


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
    req = wgsl.requirements("entry_bake_n.wgsl")
    assert req.index("mw_constants.wgsl") < req.index("mw_math.wgsl") < \
        req.index("mw_marschner.wgsl") < req.index("bind_bake.wgsl")
    assert len(req) == len(set(req))
    assert wgsl.requirements("mw_constants.wgsl") == []
    assert wgsl.source("mw_math.wgsl", with_requirements=False) == \
        "// ---- mw_math.wgsl ----\n" + wgsl.read("mw_math.wgsl")


def test_unknown_file_is_a_clear_error():
    with pytest.raises(FileNotFoundError, match="expected one of"):
        wgsl.read("nope.wgsl")


REFERENCE_TWINS = ["safe_sqrt", "safe_asin", "safe_acos", "wrap_angle", "smoothstep",
                   "cos_theta_d_from_sines", "hair_angles", "gaussian", "i0_scaled",
                   "tilt_inclination", "longitudinal_deon", "longitudinal",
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
