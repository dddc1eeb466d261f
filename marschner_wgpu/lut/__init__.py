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
"""

from __future__ import annotations

import json
import os
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from marschner_wgpu import vocabulary as vocab
from marschner_wgpu.errors import ArgumentError, LutFormatError, ParamsError
from marschner_wgpu.files import atomic_write
from marschner_wgpu.model import dual as dual_model
from marschner_wgpu.model import reference as ref
from marschner_wgpu.model.params import MarschnerParams

__all__ = [
    "DUAL_KEYS",
    "FORMAT_VERSION",
    "READ_VERSIONS",
    "REBAKE_COMMAND",
    "REBAKE_DUAL_COMMAND",
    "LUT_SIZE_MIN",
    "LUT_SIZE_MAX",
    "texel_centers_fraction",
    "texel_step",
    "fraction_to_u",
    "u_to_fraction",
    "texel_centers_theta",
    "theta_to_u",
    "u_to_theta",
    "texel_centers_signed",
    "texel_centers_unsigned",
    "signed_to_u",
    "u_to_signed",
    "unsigned_to_u",
    "u_to_unsigned",
    "texel_centers_phi",
    "phi_to_u",
    "u_to_phi",
    "N_AXES",
    "N_AXIS_UNMARKED",
    "check_n_axis",
    "bake_dual_numpy",
    "bake_numpy",
    "save_luts",
    "load_luts",
    "write_previews",
    "check_size",
]

#: Version of the npz contract written by new bakes (docs/lut-format.md). 3: version 2 plus
#: the optional dual-scattering table (``DUAL_KEYS``); 2: texel centres on the axis end
#: points, M indexed by θ; 1: centres (i + ½)/n, M by sin θ (refused).
FORMAT_VERSION = 3
#: The versions :func:`load_luts` reads (a version-2 file is a version-3 file without dual).
READ_VERSIONS = (2, 3)
#: How to make a current file from the parameters of an older one (in the refusal message).
REBAKE_COMMAND = "marschner-wgpu bake -o {path} [--params FILE.json] [--set KEY=VALUE ...]"
#: How to make a file with the dual-scattering table (in the messages that need one).
REBAKE_DUAL_COMMAND = ("marschner-wgpu bake --dual -o {path} [--params FILE.json] "
                       "[--set KEY=VALUE ...]")
#: The optional keys of a version-3 file: the dual-scattering table and its θ axis.
DUAL_KEYS = ("dual", "dual_theta")
#: Texels per axis, inclusive (``vocabulary``; kept here for importers).
LUT_SIZE_MIN = vocab.LUT_SIZE_MIN
LUT_SIZE_MAX = vocab.LUT_SIZE_MAX
M_CHANNELS = ("M_R", "M_TT", "M_TRT", "cos_theta_d")
#: First axis of the N LUT: cos φ ∈ [−1, 1] or φ/π ∈ [0, 1] (``vocabulary``).
N_AXES = vocab.N_AXES
#: N axis of a file without the ``n_axis`` key (v0.1 files): cos φ. The file contract.
N_AXIS_UNMARKED = vocab.N_AXIS_UNMARKED

_EXPECTED_KEYS = ("theta_i", "theta_r", "M", "cos_phi", "cos_theta_d", "N_R", "N_TT",
                  "N_TRT", "params_json", "format_version", "n_axis")


def check_size(name: str, n: Any) -> int:
    """Validate one LUT axis size (16 … 2048); ``ArgumentError`` otherwise."""
    return vocab.check_lut_size(name, n)


# ---- axis maps (WGSL twins of the same names in mw_lut.wgsl: mw_theta_to_u, ...) ----------
# One rule for every axis: n texels, centres at the fractions t_i = i/(n − 1) of the range,
# u = (t(n − 1) + ½)/n. The named axes only scale t to their range.


def _n(n: Any) -> int:
    n = int(n)
    if n < 2:
        raise ValueError(f"an axis needs at least 2 texels (one on each end point), got {n}")
    return n


def texel_centers_fraction(n: int) -> np.ndarray:
    """Axis fractions t_i = i/(n − 1) of the n texel centres: 0 and 1 are centres.

    >>> texel_centers_fraction(5).tolist()
    [0.0, 0.25, 0.5, 0.75, 1.0]
    """
    return np.arange(_n(n)) / (n - 1.0)


def texel_step(n: int) -> float:
    """The fraction of its range between neighbouring texel centres, 1/(n − 1)."""
    return 1.0 / (_n(n) - 1.0)


def fraction_to_u(t: Any, n: int) -> np.ndarray:
    """u = (t(n − 1) + ½)/n: texture coordinate of axis fraction t; t_i → (i + ½)/n.

    >>> fraction_to_u([0.0, 0.5, 1.0], 4).tolist()
    [0.125, 0.5, 0.875]
    """
    n = _n(n)
    return (np.asarray(t, dtype=np.float64) * (n - 1.0) + 0.5) / n


def u_to_fraction(u: Any, n: int) -> np.ndarray:
    """t = (u·n − ½)/(n − 1), the inverse of :func:`fraction_to_u`."""
    n = _n(n)
    return (np.asarray(u, dtype=np.float64) * n - 0.5) / (n - 1.0)


def texel_centers_theta(n: int) -> np.ndarray:
    """Centres θ_i = π(i/(n − 1) − ½) of an M axis over [−π/2, π/2] (θ_i and θ_r)."""
    return np.pi * (texel_centers_fraction(n) - 0.5)


def theta_to_u(theta: Any, n: int) -> np.ndarray:
    """u of θ ∈ [−π/2, π/2] on an n-texel M axis: t = θ/π + ½."""
    return fraction_to_u(np.asarray(theta, dtype=np.float64) / np.pi + 0.5, n)


def u_to_theta(u: Any, n: int) -> np.ndarray:
    """θ = π(t − ½) at texture coordinate u of an n-texel M axis."""
    return np.pi * (u_to_fraction(u, n) - 0.5)


def texel_centers_signed(n: int) -> np.ndarray:
    """Centres −1 + 2i/(n − 1) of an axis over [−1, 1] (cos φ)."""
    return 2.0 * texel_centers_fraction(n) - 1.0


def signed_to_u(s: Any, n: int) -> np.ndarray:
    """u of s ∈ [−1, 1] on an n-texel signed axis: t = (s + 1)/2."""
    return fraction_to_u((np.asarray(s, dtype=np.float64) + 1.0) * 0.5, n)


def u_to_signed(u: Any, n: int) -> np.ndarray:
    """s = 2t − 1 at texture coordinate u of an n-texel signed axis."""
    return u_to_fraction(u, n) * 2.0 - 1.0


def texel_centers_unsigned(n: int) -> np.ndarray:
    """Centres j/(n − 1) of an axis over [0, 1] (cos θ_d)."""
    return texel_centers_fraction(n)


def unsigned_to_u(c: Any, n: int) -> np.ndarray:
    """u of c ∈ [0, 1] on an n-texel unsigned axis: t = c."""
    return fraction_to_u(c, n)


def u_to_unsigned(u: Any, n: int) -> np.ndarray:
    """c = t at texture coordinate u of an n-texel unsigned axis."""
    return u_to_fraction(u, n)


def texel_centers_phi(n: int) -> np.ndarray:
    """Centres π·i/(n − 1) of a φ axis over [0, π] (``n_axis = "phi"``)."""
    return np.pi * texel_centers_fraction(n)


def phi_to_u(phi: Any, n: int) -> np.ndarray:
    """u of φ ∈ [0, π] on an n-texel φ axis: t = φ/π."""
    return fraction_to_u(np.asarray(phi, dtype=np.float64) / np.pi, n)


def u_to_phi(u: Any, n: int) -> np.ndarray:
    """φ = πt at texture coordinate u of an n-texel φ axis."""
    return np.pi * u_to_fraction(u, n)


check_n_axis = vocab.check_n_axis  # an N-axis name (``N_AXES``); ``ArgumentError`` otherwise


# ---- NumPy reference bake ----------------------------------------------------------------

def bake_m_numpy(params: MarschnerParams, size: int) -> dict[str, np.ndarray]:
    """M LUT (size, size, 4) at the texel centres θ_i (columns), θ_r (rows), float64."""
    th = texel_centers_theta(size)
    th_i = th[None, :]  # columns
    th_r = th[:, None]  # rows
    m = ref.longitudinal(*np.broadcast_arrays(th_i, th_r), params)
    cos_d = ref.cos_theta_d_from_sines(*np.broadcast_arrays(np.sin(th_i), np.sin(th_r)))
    out = np.concatenate([m, cos_d[..., None]], axis=-1)
    return {"theta_i": th, "theta_r": th, "M": out}


def bake_n_numpy(params: MarschnerParams, size: int, supersample: int = 1,
                 n_axis: str = vocab.DEFAULT_N_AXIS) -> dict[str, np.ndarray]:
    """N LUTs at texel centres; N_TT and N_TRT averaged over k×k sub-texel samples when
    ``supersample`` = k > 1 (the lobes with a support edge or a caustic). N_R is smooth and
    always point-sampled at the centre. ``n_axis``: columns at cos φ_i = −1 + 2i/(W − 1)
    ("cos_phi") or at φ_i = π·i/(W − 1) ("phi"); rows at cos θ_d = j/(H − 1). A sub-texel
    offset of o texels is o times the centre spacing (2/(W − 1) in cos φ, π/(W − 1) in φ,
    1/(H − 1) in cos θ_d), clamped to the axis range."""
    n_axis = check_n_axis(n_axis)
    cd = texel_centers_unsigned(size)
    step = texel_step(size)
    if n_axis == "phi":
        phi_c = texel_centers_phi(size)
        cphi = np.cos(phi_c)

        def column_phi(ox: float) -> np.ndarray:
            return np.clip(phi_c + ox * np.pi * step, 0.0, np.pi)
    else:
        cphi = texel_centers_signed(size)

        def column_phi(ox: float) -> np.ndarray:
            return ref.safe_acos(np.clip(cphi + ox * 2.0 * step, -1.0, 1.0))
    phi = column_phi(0.0)[None, :]
    cdg = cd[:, None]
    phi_b, cd_b = np.broadcast_arrays(phi, cdg)
    n = ref.azimuthal_cos(phi_b, cd_b, params)  # (H, W, 3 lobes, 3 colours)
    C = params.channels
    n_r = n[..., 0, 0]
    n_tt = n[..., 1, :C]
    n_trt = n[..., 2, :C]
    k = int(supersample)
    if k > 1:
        acc_tt = np.zeros_like(n_tt)
        acc_trt = np.zeros_like(n_trt)
        offs = (np.arange(k) + 0.5) / k - 0.5  # in texels
        for ox in offs:
            for oy in offs:
                cdd = np.clip(cd + oy * step, 0.0, 1.0)
                pb, cb = np.broadcast_arrays(column_phi(ox)[None, :], cdd[:, None])
                ns = ref.azimuthal_cos(pb, cb, params)
                acc_tt += ns[..., 1, :C]
                acc_trt += ns[..., 2, :C]
        n_tt = acc_tt / (k * k)
        n_trt = acc_trt / (k * k)
    out = {"cos_phi": cphi, "cos_theta_d": cd, "N_R": n_r, "N_TT": n_tt, "N_TRT": n_trt}
    if n_axis == "phi":
        out["phi"] = column_phi(0.0)
    return out


def bake_dual_numpy(params: MarschnerParams, size: int = dual_model.DUAL_SIZE
                    ) -> dict[str, np.ndarray]:
    """``dual`` (rows, size, 4) and ``dual_theta`` (size,) from the float64
    ``dual.dual_table``: row r holds ``dual.DUAL_ROWS[r]`` in r, g, b; alpha 0 (as
    ``entry_bake_dual.wgsl`` writes it), float64."""
    t = dual_model.dual_table(params, size)
    table = np.zeros((len(dual_model.DUAL_ROWS), size, 4))
    for r, name in enumerate(dual_model.DUAL_ROWS):
        table[r, :, :3] = t[name]
    return {"dual": table, "dual_theta": t["theta"]}


def bake_numpy(params: MarschnerParams, m_size: int = vocab.DEFAULT_LUT_SIZE,
               n_size: int = vocab.DEFAULT_LUT_SIZE, supersample: int = 1,
               n_axis: str = vocab.DEFAULT_N_AXIS, *, dual: bool = False
               ) -> dict[str, np.ndarray]:
    """The whole LUT set of the npz contract, computed by the float64 reference and stored as
    float32 (values clamped to ``LUT_VALUE_MAX``); ``n_axis`` as :func:`bake_n_numpy`;
    ``dual`` adds the dual-scattering table (:func:`bake_dual_numpy`, ``dual.DUAL_SIZE``
    columns).

    Raises ``ArgumentError`` for a size, supersample or N axis out of range."""
    if not isinstance(params, MarschnerParams):
        raise ArgumentError(f"params must be a MarschnerParams, got {type(params).__name__}")
    m_size = check_size("m_size", m_size)
    n_size = check_size("n_size", n_size)
    supersample = vocab.check_supersample(supersample)
    n_axis = check_n_axis(n_axis)
    out: dict[str, Any] = {}
    out.update(bake_m_numpy(params, m_size))
    out.update(bake_n_numpy(params, n_size, supersample, n_axis))
    if dual:
        out.update(bake_dual_numpy(params))
    for k in ("M", "N_R", "N_TT", "N_TRT", *(("dual",) if dual else ())):
        out[k] = np.minimum(out[k], ref.LUT_VALUE_MAX)
    with np.errstate(under="ignore"):  # tails below f32's range are stored as 0
        arrays = {k: np.asarray(v, dtype=np.float32) for k, v in out.items()}
    arrays["params_json"] = np.array(params.to_json())
    arrays["format_version"] = np.array(FORMAT_VERSION, dtype=np.int32)
    arrays["n_axis"] = np.array(n_axis)
    return arrays


# ---- npz I/O -----------------------------------------------------------------------------

def _atomic_savez(path: Path, arrays: dict[str, np.ndarray]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path) as tmp:
        np.savez_compressed(tmp, **arrays)


def save_luts(path: str | os.PathLike, arrays: dict[str, np.ndarray],
              params: MarschnerParams | None = None) -> Path:
    """Validate ``arrays`` against the contract and write them to ``path`` (.npz), atomically."""
    arrays = dict(arrays)
    if params is not None:
        arrays["params_json"] = np.array(params.to_json())
    arrays.setdefault("format_version", np.array(FORMAT_VERSION, dtype=np.int32))
    validate_luts(arrays, source="<arrays to save>")
    path = Path(path)
    _atomic_savez(path, arrays)
    return path


def _check_version(arrays: dict[str, Any], source: str) -> None:
    """``format_version`` first, so that an old file is named as such rather than as one that
    misses the keys of the new layout."""
    if "format_version" not in arrays:
        raise LutFormatError(f"{source}: missing key 'format_version' (expected keys: "
                             f"{', '.join(_EXPECTED_KEYS)})")
    fv = np.asarray(arrays["format_version"])
    readable = " or ".join(str(v) for v in READ_VERSIONS)
    if fv.shape != () or not np.issubdtype(fv.dtype, np.integer):
        raise LutFormatError(f"{source}: unknown format_version {fv.tolist()!r} (expected the "
                             f"integer {readable})")
    if 1 <= int(fv) < READ_VERSIONS[0]:
        raise LutFormatError(
            f"{source}: format_version {int(fv)} is an older LUT layout that this version no "
            f"longer reads (texel centres (i + ½)/n, M indexed by sin θ; versions "
            f"{readable} put texel centres on the axis end points and index M by θ, "
            f"docs/lut-format.md): bake it again with the parameters in its params_json, "
            f"{REBAKE_COMMAND.format(path=source)}")
    if int(fv) not in READ_VERSIONS:
        raise LutFormatError(f"{source}: unknown format_version {int(fv)} (expected "
                             f"{readable})")


def validate_luts(arrays: dict[str, np.ndarray], source: str = "<arrays>") -> MarschnerParams:
    """Check version, keys, dtypes, shapes, axes, finiteness; return the parameters it holds.

    A version-1 file is refused with :data:`REBAKE_COMMAND`; versions 2 and 3 require
    ``n_axis``; the dual table (:data:`DUAL_KEYS`, version 3 only) is checked when present."""
    def fail(msg: str) -> LutFormatError:
        return LutFormatError(f"{source}: {msg}")

    _check_version(arrays, source)
    missing = [k for k in _EXPECTED_KEYS if k not in arrays]
    if missing:
        raise fail(f"missing key {missing[0]!r} (expected keys: {', '.join(_EXPECTED_KEYS)})")
    try:
        params = MarschnerParams.from_json(str(np.asarray(arrays["params_json"])[()]))
    except ParamsError as e:
        raise fail(f"params_json is not valid MarschnerParams JSON: {e}") from None
    for k in _EXPECTED_KEYS[:8]:
        a = np.asarray(arrays[k])
        if a.dtype != np.float32:
            raise fail(f"{k} has dtype {a.dtype}, expected float32")
    wm = arrays["theta_i"].shape
    hm = arrays["theta_r"].shape
    wn = arrays["cos_phi"].shape
    hn = arrays["cos_theta_d"].shape
    for k, shp in (("theta_i", wm), ("theta_r", hm), ("cos_phi", wn), ("cos_theta_d", hn)):
        if len(shp) != 1 or not LUT_SIZE_MIN <= shp[0] <= LUT_SIZE_MAX:
            raise fail(f"{k} has shape {shp}, expected (n,) with {LUT_SIZE_MIN} <= n <= "
                       f"{LUT_SIZE_MAX}")
    C = params.channels
    expected = {
        "M": (hm[0], wm[0], 4),
        "N_R": (hn[0], wn[0]),
        "N_TT": (hn[0], wn[0], C),
        "N_TRT": (hn[0], wn[0], C),
    }
    for k, shp in expected.items():
        if arrays[k].shape != shp:
            raise fail(f"{k} has shape {arrays[k].shape}, expected {shp} "
                       f"(rows, columns{', channels' if len(shp) == 3 else ''})")
    for k in _EXPECTED_KEYS[:8]:
        a = np.asarray(arrays[k])
        bad = ~np.isfinite(a)
        if bad.any():
            idx = tuple(int(i) for i in np.argwhere(bad)[0])
            raise fail(f"{k} has a non-finite texel {float(a[idx])!r} at index {idx}")
    n_axis = lut_n_axis(arrays, source)
    if n_axis == "phi":
        phi = np.asarray(arrays["phi"]) if "phi" in arrays else None
        if phi is None:
            raise fail("n_axis is 'phi' but the key 'phi' (the φ texel centres) is missing")
        if phi.dtype != np.float32 or phi.shape != wn:
            raise fail(f"phi has dtype {phi.dtype} and shape {phi.shape}, expected float32 "
                       f"{wn} (one per N column)")
        cos_centres = np.cos(texel_centers_phi(wn[0]))
    elif "phi" in arrays:
        raise fail("the key 'phi' is present but n_axis is 'cos_phi': expected n_axis = "
                   "'phi' for a φ-axis N LUT")
    else:
        cos_centres = texel_centers_signed(wn[0])
    centres_of = [("theta_i", texel_centers_theta(wm[0])),
                  ("theta_r", texel_centers_theta(hm[0])),
                  ("cos_phi", cos_centres),
                  ("cos_theta_d", texel_centers_unsigned(hn[0]))]
    if n_axis == "phi":
        centres_of.append(("phi", texel_centers_phi(wn[0])))
    for k, centres in centres_of:
        if not np.allclose(arrays[k], centres, rtol=0, atol=1e-6):
            raise fail(f"{k} does not hold the texel centres of docs/lut-format.md (format "
                       f"version {FORMAT_VERSION}: end points included)")
    _validate_dual(arrays, fail)
    return params


def _validate_dual(arrays: dict[str, Any], fail: Any) -> None:
    """The optional dual table: both keys or neither, version 3 only, float32, ``dual``
    (len(DUAL_ROWS), W, 4) with LUT_SIZE_MIN <= W <= LUT_SIZE_MAX, ``dual_theta`` (W,) the
    centres ``dual.dual_texel_centers(W)``, every texel finite."""
    present = [k for k in DUAL_KEYS if k in arrays]
    if not present:
        return
    if int(np.asarray(arrays["format_version"])) < 3:
        raise fail(f"holds {present[0]!r} but format_version is "
                   f"{int(np.asarray(arrays['format_version']))}: the dual-scattering table "
                   f"(keys {', '.join(DUAL_KEYS)}) is part of format version 3")
    if len(present) != len(DUAL_KEYS):
        have, lack = present[0], next(k for k in DUAL_KEYS if k not in arrays)
        raise fail(f"holds {have!r} but not {lack!r}: the dual-scattering table needs both "
                   f"keys ({', '.join(DUAL_KEYS)})")
    for k in DUAL_KEYS:
        a = np.asarray(arrays[k])
        if a.dtype != np.float32:
            raise fail(f"{k} has dtype {a.dtype}, expected float32")
    table, theta = np.asarray(arrays["dual"]), np.asarray(arrays["dual_theta"])
    rows = len(dual_model.DUAL_ROWS)
    if (table.ndim != 3 or table.shape[0] != rows or table.shape[2] != 4
            or not LUT_SIZE_MIN <= table.shape[1] <= LUT_SIZE_MAX):
        raise fail(f"dual has shape {table.shape}, expected ({rows}, W, 4) (rows "
                   f"{', '.join(dual_model.DUAL_ROWS)}; W θ columns, {LUT_SIZE_MIN} <= W <= "
                   f"{LUT_SIZE_MAX}; r, g, b, alpha)")
    if theta.shape != (table.shape[1],):
        raise fail(f"dual_theta has shape {theta.shape}, expected ({table.shape[1]},) (one per "
                   "dual column)")
    for k, a in (("dual", table), ("dual_theta", theta)):
        bad = ~np.isfinite(a)
        if bad.any():
            idx = tuple(int(i) for i in np.argwhere(bad)[0])
            where = f" (row {dual_model.DUAL_ROWS[idx[0]]})" if k == "dual" else ""
            raise fail(f"{k} has a non-finite texel {float(a[idx])!r} at index {idx}{where}")
    if not np.allclose(theta, dual_model.dual_texel_centers(theta.shape[0]), rtol=0,
                       atol=1e-6):
        raise fail("dual_theta does not hold the texel centres π(i/(W − 1) − ½) of "
                   "docs/lut-format.md (lut_dual)")


def lut_n_axis(arrays: dict[str, Any], source: str = "<arrays>") -> str:
    """The N axis of LUT arrays: the 0-d string ``n_axis``, which every version-2 or 3 file holds
    (:func:`validate_luts` requires it). Arrays without it (built by hand, not a file) are
    taken as cos φ (:data:`N_AXIS_UNMARKED`, the convention of v0.1 files; not the default of
    new bakes, which is ``vocabulary.DEFAULT_N_AXIS``)."""
    if "n_axis" not in arrays:
        return N_AXIS_UNMARKED
    v = np.asarray(arrays["n_axis"])
    value = str(v[()]) if v.shape == () and v.dtype.kind in "US" else None
    if value not in N_AXES:
        raise LutFormatError(f"{source}: n_axis is {v.tolist()!r}, expected a string, one of "
                             f"{N_AXES}")
    return value


_ZIP_MAGIC = (b"PK\x03\x04", b"PK\x05\x06")  # a local file header; an empty archive
_NPY_MAGIC = b"\x93NUMPY"


def _read_npz(path: Path) -> dict[str, Any]:
    """The arrays of an npz archive; ``LutFormatError`` for anything else. Pickles are never
    loaded (``allow_pickle=False``), and NumPy's advice to allow them is not passed on."""
    def fail(msg: str) -> LutFormatError:
        return LutFormatError(f"{path}: {msg}")

    with open(path, "rb") as fh:  # closed here even when np.load fails half-way
        head = fh.read(len(_NPY_MAGIC))
        if not head:
            raise fail("empty file, expected an .npz archive of named arrays")
        if head.startswith(_NPY_MAGIC):
            raise fail("not a readable .npz file (a single .npy array, expected an npz "
                       "archive of named arrays)")
        if not head.startswith(_ZIP_MAGIC):
            raise fail("not a readable .npz file (it does not start like a zip archive; "
                       "expected an npz archive of named arrays)")
        fh.seek(0)
        arrays: dict[str, Any] = {}
        key = None
        try:
            with np.load(fh, allow_pickle=False) as z:
                for key in z.files:
                    arrays[key] = z[key]
        except ValueError as e:
            if "pickle" in str(e):
                raise fail(f"{key} holds pickled Python objects (an object array): a LUT file "
                           "holds numeric arrays and strings only, and pickles are never "
                           "loaded") from None
            raise fail(f"not a readable .npz file ({' '.join(str(e).split())})") from None
        except (OSError, EOFError, zipfile.BadZipFile, zlib.error) as e:
            # what np.load and the zip reader raise for a file that is not an intact npz
            detail = " ".join(str(e).split()) or type(e).__name__
            raise fail(f"not a readable .npz file ({detail})") from None
    return arrays


def load_luts(path: str | os.PathLike) -> dict[str, Any]:
    """Read and validate a LUT npz; returns its arrays plus ``"params"`` (MarschnerParams).

    Raises ``LutFormatError`` naming the file and the problem: missing, a folder, empty, not
    an npz (random bytes, a pickle, a single .npy, a truncated or damaged zip), an object
    array (never unpickled), a missing key, a wrong shape or dtype, axes that do not hold the
    texel centres, a non-finite texel, an unknown version, or a version-1 file (with the
    command that bakes it again, :data:`REBAKE_COMMAND`).
    """
    path = Path(path)
    if path.is_dir():
        raise LutFormatError(f"{path}: a folder, expected an .npz file")
    if not path.is_file():
        raise LutFormatError(f"{path}: no such file")
    try:
        arrays = _read_npz(path)
    except OSError as e:  # unreadable (permissions, I/O error)
        raise LutFormatError(f"{path}: cannot read ({e.strerror or e})") from None
    params = validate_luts(arrays, source=str(path))
    arrays["params"] = params
    return arrays


#: Pixel height of one ``lut_dual`` row in its preview image.
DUAL_PREVIEW_BAND = 8


def _write_dual_preview(prefix: Path, table: np.ndarray) -> tuple[Path, dict[str, Any]]:
    import imageio.v3 as iio

    band = DUAL_PREVIEW_BAND
    img = np.zeros((table.shape[0] * band, table.shape[1], 3))
    meta: dict[str, dict[str, Any]] = {}
    p = prefix.with_name(f"{prefix.name}_dual.png")
    for r, name in enumerate(dual_model.DUAL_ROWS):
        a = np.abs(table[r, :, :3])
        top = float(a.max()) if a.size else 0.0
        scale = 1.0 / top if top > 0 else 1.0
        img[r * band:(r + 1) * band] = np.clip(a * scale, 0.0, 1.0)[None]
        meta[f"dual_{name}"] = {"file": p.name, "scale": float(f"{scale:.6g}"),
                                "band": [r * band, band]}
    with atomic_write(p) as tmp:
        iio.imwrite(tmp, np.round(img * 255.0).astype(np.uint8), extension=".png")
    return p, meta


def write_previews(path_prefix: str | os.PathLike, arrays: dict[str, np.ndarray]
                   ) -> list[Path]:
    """Write a preview PNG of each channel, scaled for the eye: value·scale clipped to [0, 1],
    scale = 1/(99.5th percentile), row 0 at the bottom.

    The names are stable, ``<prefix>_<channel>.png`` (``luts_M_R.png``), so baking again
    replaces the previews instead of adding files; each file is written atomically. The
    scales, to read an image back as numbers, are in ``<prefix>_previews.json``:
    ``{"M_R": {"file": "luts_M_R.png", "scale": 0.0219}, …}``. Arrays with the dual table
    (``dual``) add one image ``<prefix>_dual.png``: its rows (``dual.DUAL_ROWS``, top to
    bottom) as bands of :data:`DUAL_PREVIEW_BAND` pixels, r, g, b, each row scaled by
    1/max |value| (δ̄_b can be negative: |value| is shown); the JSON names each row
    ``dual_<row>`` with its file, scale and ``band`` (top pixel row, height). Returns the
    paths written, the JSON last.
    """
    import imageio.v3 as iio

    prefix = Path(path_prefix)
    chans: list[tuple[str, np.ndarray]] = [
        (name, arrays["M"][..., i]) for i, name in enumerate(M_CHANNELS)]
    chans.append(("N_R", arrays["N_R"]))
    for k in ("N_TT", "N_TRT"):
        a = arrays[k]
        chans.append((k, a[..., 0] if a.shape[-1] == 1 else a))
    prefix.parent.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    meta: dict[str, dict[str, Any]] = {}
    for name, a in chans:
        a = np.asarray(a, dtype=np.float64)
        top = float(np.percentile(a, 99.5)) if a.size else 0.0
        scale = 1.0 / top if top > 0 else 1.0
        img = np.clip(a * scale, 0.0, 1.0)
        img8 = np.round(img[::-1] * 255.0).astype(np.uint8)  # row 0 at the bottom
        p = prefix.with_name(f"{prefix.name}_{name}.png")
        with atomic_write(p) as tmp:
            iio.imwrite(tmp, img8, extension=".png")
        written.append(p)
        meta[name] = {"file": p.name, "scale": float(f"{scale:.6g}")}
    if arrays.get("dual") is not None:
        p, dual_meta = _write_dual_preview(prefix, np.asarray(arrays["dual"], np.float64))
        written.append(p)
        meta.update(dual_meta)
    mp = prefix.with_name(f"{prefix.name}_previews.json")
    with atomic_write(mp) as tmp:
        tmp.write_text(json.dumps(meta, indent=1) + "\n", encoding="utf-8")
    written.append(mp)
    return written
