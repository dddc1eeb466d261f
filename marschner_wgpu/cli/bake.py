"""``marschner-wgpu bake``: bake the M and N lookup textures and the dual-scattering table
to a LUT ``.npz`` (``docs/lut-format.md``, format 3) plus preview PNGs.

::

    marschner-wgpu bake [-o luts.npz] [--backend gpu|numpy] [--m-size N] [--n-size N]
                        [--format F] [--supersample K] [--n-axis phi|cos_phi] [--no-dual]
                        [--params FILE.json] [--set KEY=VALUE ...]

The file holds ``dual`` and ``dual_theta`` (``dual.DUAL_SIZE`` θ columns) unless
``--no-dual``: the GPU bake's ``lut_dual`` (``entry_bake_dual.wgsl``) or, with ``--backend
numpy``, the float64 ``dual.dual_table``. A render whose plan runs dual scattering or the
environment light needs them in the file it is given, and the default scene runs both, so a
plain ``bake -o luts.npz`` writes what ``render --luts luts.npz`` of the default scene reads
(``--dual``, once needed for that, is still accepted). The output is checked before the
bake (``files.check_output``); the file is written atomically and read back with
``lut.load_luts`` before the previews are drawn. Cheap to import: wgpu and the bake are
imported inside ``run``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from marschner_wgpu import vocabulary
from marschner_wgpu.cli import add_params_arguments, params_from_args, positive_int
from marschner_wgpu.errors import MarschnerError, UsageError

__all__ = ["configure", "run"]


def configure(parser: argparse.ArgumentParser):
    """Add the ``bake`` arguments to ``parser``; returns :func:`run`."""
    parser.add_argument("--backend", choices=("gpu", "numpy"), default="gpu",
                        help="gpu: WGSL compute bake (default); numpy: float64 reference bake")
    size = vocabulary.DEFAULT_LUT_SIZE
    parser.add_argument("--m-size", type=positive_int, default=size,
                        help=f"texels per axis of the M LUT (default {size})")
    parser.add_argument("--n-size", type=positive_int, default=size,
                        help=f"texels per axis of the N LUT (default {size})")
    parser.add_argument("--format", choices=vocabulary.LUT_FORMATS, default=None,
                        help="GPU texture format (gpu backend only; default "
                             f"{vocabulary.DEFAULT_LUT_FORMAT})")
    parser.add_argument("--supersample", type=positive_int, default=1,
                        help="samples per texel axis (default 1: the texel centre)")
    parser.add_argument("--n-axis", choices=vocabulary.N_AXES,
                        default=vocabulary.DEFAULT_N_AXIS,
                        help=f"N LUT column axis (default {vocabulary.DEFAULT_N_AXIS}, as "
                             "scenes' render.n_axis; docs/lut-format.md)")
    parser.add_argument("--dual", action=argparse.BooleanOptionalAction, default=True,
                        help="bake the dual-scattering table too (default; lut_dual, read by "
                             "dual scattering and the environment light, which the default "
                             "scene runs); --no-dual leaves it out")
    add_params_arguments(parser)
    parser.add_argument("-o", "--output", type=Path, default=Path("luts.npz"),
                        help="output .npz (default luts.npz); previews are written beside it "
                             "(<name>_<channel>.png, replaced on each bake)")
    return run


def run(args: argparse.Namespace) -> int:
    """Bake, write ``args.output`` and its previews; print each path written."""
    from marschner_wgpu.files import check_output

    params = params_from_args(args)
    out: Path = args.output
    check_output(out, "npz", what="-o", stdout=True)  # folder, suffix, '-': before the bake

    if args.backend == "numpy":
        if args.format is not None:
            raise UsageError("--format applies to --backend gpu only (the numpy backend "
                             "bakes in float64 and stores what docs/lut-format.md specifies)")
        from marschner_wgpu import lut

        arrays = lut.bake_numpy(params, m_size=args.m_size, n_size=args.n_size,
                                supersample=args.supersample, n_axis=args.n_axis,
                                dual=args.dual)
        lut.save_luts(out, arrays, params)  # validates, then writes atomically
    else:
        try:
            from marschner_wgpu.bake import bake_luts
        except ModuleNotFoundError as e:
            if e.name != "marschner_wgpu.bake":
                raise
            raise MarschnerError("the GPU baker (marschner_wgpu.bake) is not available in "
                                 "this installation; use --backend numpy") from None
        from marschner_wgpu import gpu, lut
        from marschner_wgpu.files import atomic_write

        luts = bake_luts(params, m_size=args.m_size, n_size=args.n_size,
                         format=args.format or vocabulary.DEFAULT_LUT_FORMAT,
                         supersample=args.supersample,
                         device=gpu.get_device(), n_axis=args.n_axis, dual=args.dual)
        with atomic_write(out) as tmp:  # whatever Luts.save does, `out` is never half-written
            luts.save(tmp)
        arrays = lut.load_luts(out)
    previews = lut.write_previews(out.with_suffix(""), arrays)
    print(f"wrote {out}")
    for p in previews:
        print(f"wrote {p}")
    return 0
