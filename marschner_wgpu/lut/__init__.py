"""The LUT file contract (``docs/lut-format.md``): axes, the NumPy reference bake, npz I/O.

Format version 3 (version 2 still read: 3 only adds the optional dual-scattering table).
Every axis of n texels over a range [a, b] holds its values at
x_i = a + (b − a)·i/(n − 1): the texel centres include both end points, so no value in the
range is ever clamped to a centre it does not belong to. With the axis fraction
t = (x − a)/(b − a) ∈ [0, 1] the texture coordinate is u = (t(n − 1) + ½)/n (texel i's
centre, (i + ½)/n, at t = i/(n − 1)), and back t = (u·n − ½)/(n − 1): :func:`fraction_to_u`
and :func:`u_to_fraction`. The axes:

- M (``lut_m``): θ_i (columns) and θ_r (rows) ∈ [−π/2, π/2], uniform in θ
  (:func:`texel_centers_theta`, :func:`theta_to_u` / :func:`u_to_theta`);
- N (``lut_n``) columns: φ ∈ [0, π] (``n_axis = "phi"``, the default of new bakes;
  :func:`texel_centers_phi`, :func:`phi_to_u` / :func:`u_to_phi`) or cos φ ∈ [−1, 1]
  (``"cos_phi"``; :func:`texel_centers_signed`, :func:`signed_to_u` / :func:`u_to_signed`);
- N rows: cos θ_d ∈ [0, 1] (:func:`texel_centers_unsigned`, :func:`unsigned_to_u` /
  :func:`u_to_unsigned`).

Each map has a WGSL twin of the same name in ``mw_lut.wgsl`` (``mw_theta_to_u`` …), and a
value at texel centre i maps to u = (i + ½)/n, which a sampler reads as texel i exactly.

Arrays (float32): ``theta_i`` (W_m,), ``theta_r`` (H_m,), ``M`` (H_m, W_m, 4) with channels
[M_R, M_TT, M_TRT, cos_theta_d]; ``cos_phi`` (W_n,), ``cos_theta_d`` (H_n,), ``N_R``
(H_n, W_n), ``N_TT`` and ``N_TRT`` (H_n, W_n, C); ``params_json``, ``format_version``,
``n_axis``; a φ-axis file also holds ``phi`` (W_n,). Rows index the second axis, columns the
first. ``cos_phi`` always holds cos φ of each column. A version-3 file may also hold the
dual-scattering table (``lut_dual``, ``model.dual``): ``dual`` (9, W_d, 4), one row per
``dual.DUAL_ROWS`` quantity (r, g, b, alpha 0), columns at θ = π(i/(W_d − 1) − ½), and
``dual_theta`` (W_d,) those centres (``dual.dual_texel_centers``); both or neither. Version-2
files (no dual table) are read as they are; version-1 files (centres (i + ½)/n on sin θ
axes) are refused with the command that bakes them again.

Modules: ``axes`` (texel centres and axis maps), ``reference_bake`` (the float64 bake),
``npz`` (reading, validating, writing files), ``previews`` (preview PNGs), ``sampling``.
"""

from marschner_wgpu.lut.axes import (
    LUT_SIZE_MAX,
    LUT_SIZE_MIN,
    N_AXES,
    N_AXIS_UNMARKED,
    check_n_axis,
    check_size,
    fraction_to_u,
    phi_to_u,
    signed_to_u,
    texel_centers_fraction,
    texel_centers_phi,
    texel_centers_signed,
    texel_centers_theta,
    texel_centers_unsigned,
    texel_step,
    theta_to_u,
    u_to_fraction,
    u_to_phi,
    u_to_signed,
    u_to_theta,
    u_to_unsigned,
    unsigned_to_u,
)
from marschner_wgpu.lut.npz import (
    DUAL_KEYS,
    FORMAT_VERSION,
    M_CHANNELS,
    READ_VERSIONS,
    REBAKE_COMMAND,
    REBAKE_DUAL_COMMAND,
    load_luts,
    lut_n_axis,
    save_luts,
    validate_luts,
)
from marschner_wgpu.lut.previews import (
    DUAL_PREVIEW_BAND,
    write_previews,
)
from marschner_wgpu.lut.reference_bake import (
    bake_dual_numpy,
    bake_m_numpy,
    bake_n_numpy,
    bake_numpy,
)

__all__ = [
    "LUT_SIZE_MAX",
    "LUT_SIZE_MIN",
    "N_AXES",
    "N_AXIS_UNMARKED",
    "check_n_axis",
    "check_size",
    "fraction_to_u",
    "phi_to_u",
    "signed_to_u",
    "texel_centers_fraction",
    "texel_centers_phi",
    "texel_centers_signed",
    "texel_centers_theta",
    "texel_centers_unsigned",
    "texel_step",
    "theta_to_u",
    "u_to_fraction",
    "u_to_phi",
    "u_to_signed",
    "u_to_theta",
    "u_to_unsigned",
    "unsigned_to_u",
    "DUAL_KEYS",
    "FORMAT_VERSION",
    "M_CHANNELS",
    "READ_VERSIONS",
    "REBAKE_COMMAND",
    "REBAKE_DUAL_COMMAND",
    "load_luts",
    "lut_n_axis",
    "save_luts",
    "validate_luts",
    "DUAL_PREVIEW_BAND",
    "write_previews",
    "bake_dual_numpy",
    "bake_m_numpy",
    "bake_n_numpy",
    "bake_numpy",
]
