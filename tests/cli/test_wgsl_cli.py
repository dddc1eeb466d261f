"""``marschner-wgpu wgsl``: composed modules on stdout, errors as one line."""

from __future__ import annotations

from marschner_wgpu import wgsl
from marschner_wgpu.cli import main


def test_wgsl_prints_the_composed_module(capsys):
    assert main(["wgsl", "mw_angles.wgsl"]) == 0
    out = capsys.readouterr().out
    assert out == wgsl.source("mw_angles.wgsl", with_requirements=True)
    # requirements first, each once, then the file itself
    i_const, i_math, i_angles = (out.index(f"mw_{n}.wgsl ----") for n in
                                 ("constants", "math", "angles"))
    assert i_const < i_math < i_angles
    assert out.count("fn mw_hair_angles(") == 1


def test_wgsl_without_requirements_and_list(capsys, tmp_path):
    assert main(["wgsl", "mw_angles", "--no-requirements", "-o", str(tmp_path / "a.wgsl")]) == 0
    assert (tmp_path / "a.wgsl").read_text() == wgsl.source("mw_angles.wgsl",
                                                             with_requirements=False)
    assert main(["wgsl", "--list"]) == 0
    assert "entry_bake_n.wgsl: mw_constants.wgsl" in capsys.readouterr().out


def test_wgsl_unknown_file_is_one_line_error(capsys):
    assert main(["wgsl", "nope.wgsl"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no file 'nope.wgsl'" in err[0] and "mw_math.wgsl" in err[0]


def test_wgsl_old_file_name_prints_the_renamed_file(capsys):
    """Scripts may name a file by its name before the kind prefixes (wgsl.RENAMED)."""
    assert wgsl.source("hair_lines.wgsl") == wgsl.source("entry_hair_lines.wgsl")
    assert main(["wgsl", "hair_lines.wgsl"]) == 0
    assert capsys.readouterr().out == wgsl.source("entry_hair_lines.wgsl")
