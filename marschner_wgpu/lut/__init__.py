"""The LUT file contract (``docs/lut-format.md``): axes, the NumPy reference bake, npz I/O.

Axes hold texel centres. Sines and cos φ: s_i = −1 + (2i + 1)/W; cos θ_d: c_j = (j + ½)/H.
The maps come in pairs (value ↔ texture coordinate u ∈ [0, 1]) and are the same in WGSL
(``mw_lut.wgsl``): ``signed_to_u(s) = (s + 1)/2``, ``u_to_signed(u) = 2u − 1``,
``unsigned_to_u(c) = c``, ``u_to_unsigned(u) = u``. A sampler at u = (i + ½)/W reads texel
i exactly, so a shader that computes u from the value with these maps hits the same centres
that the bake evaluated.

Arrays (float32): ``sin_theta_i`` (W_m,), ``sin_theta_r`` (H_m,), ``M`` (H_m, W_m, 4) with
channels [M_R, M_TT, M_TRT, cos_theta_d]; ``cos_phi`` (W_n,), ``cos_theta_d`` (H_n,),
``N_R`` (H_n, W_n), ``N_TT`` and ``N_TRT`` (H_n, W_n, C); ``params_json``, ``format_version``.
Rows index the second axis, columns the first.

The N columns are indexed by φ/π (``n_axis = "phi"``, the default of new bakes: centres
φ_i = π(i + ½)/W, maps ``phi_to_u(φ) = φ/π``, ``u_to_phi(u) = πu``) or by cos φ
(``n_axis = "cos_phi"``); a φ-axis file also holds ``phi`` (W_n,). The key ``n_axis`` says
which; a file without it was written by v0.1 and is a cos φ file (the file contract,
:data:`N_AXIS_UNMARKED`). ``cos_phi`` always holds cos φ of each column.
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
from marschner_wgpu.model import reference as ref
from marschner_wgpu.model.params import MarschnerParams

__all__ = [
    "FORMAT_VERSION",
    "LUT_SIZE_MIN",
    "LUT_SIZE_MAX",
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
    "bake_numpy",
    "save_luts",
    "load_luts",
    "write_previews",
    "check_size",
]

FORMAT_VERSION = 1
#: Texels per axis, inclusive (``vocabulary``; kept here for importers).
LUT_SIZE_MIN = vocab.LUT_SIZE_MIN
LUT_SIZE_MAX = vocab.LUT_SIZE_MAX
M_CHANNELS = ("M_R", "M_TT", "M_TRT", "cos_theta_d")
#: First axis of the N LUT: cos φ ∈ [−1, 1] or φ/π ∈ [0, 1] (``vocabulary``).
N_AXES = vocab.N_AXES
#: N axis of a file without the ``n_axis`` key (v0.1 files): cos φ. The file contract.
N_AXIS_UNMARKED = vocab.N_AXIS_UNMARKED

_EXPECTED_KEYS = ("sin_theta_i", "sin_theta_r", "M", "cos_phi", "cos_theta_d", "N_R", "N_TT",
                  "N_TRT", "params_json", "format_version")


def check_size(name: str, n: Any) -> int:
    """Validate one LUT axis size (16 … 2048); ``ArgumentError`` otherwise."""
    return vocab.check_lut_size(name, n)


# ---- axis maps (WGSL twins: mw_signed_to_u, mw_u_to_signed, ... in mw_lut.wgsl) ----------

def texel_centers_signed(n: int) -> np.ndarray:
    """Centres −1 + (2i + 1)/n of an axis over [−1, 1] (sines, cos φ)."""
    return -1.0 + (2.0 * np.arange(n) + 1.0) / n


def texel_centers_unsigned(n: int) -> np.ndarray:
    """Centres (j + ½)/n of an axis over [0, 1] (cos θ_d)."""
    return (np.arange(n) + 0.5) / n


def signed_to_u(s):
    return (np.asarray(s) + 1.0) * 0.5


def u_to_signed(u):
    return np.asarray(u) * 2.0 - 1.0


def unsigned_to_u(c):
    return np.asarray(c)


def u_to_unsigned(u):
    return np.asarray(u)


def texel_centers_phi(n: int) -> np.ndarray:
    """Centres π(i + ½)/n of a φ axis over [0, π] (``n_axis = "phi"``)."""
    return np.pi * texel_centers_unsigned(n)


def phi_to_u(phi):
    return np.asarray(phi) / np.pi


def u_to_phi(u):
    return np.asarray(u) * np.pi


check_n_axis = vocab.check_n_axis  # an N-axis name (``N_AXES``); ``ArgumentError`` otherwise


# ---- NumPy reference bake ----------------------------------------------------------------

def bake_m_numpy(params: MarschnerParams, size: int) -> dict[str, np.ndarray]:
    """M LUT (size, size, 4) at texel centres, float64 before storage."""
    s = texel_centers_signed(size)
    sin_i = s[None, :]  # columns
    sin_r = s[:, None]  # rows
    th_i = ref.safe_asin(sin_i)
    th_r = ref.safe_asin(sin_r)
    m = ref.longitudinal(*np.broadcast_arrays(th_i, th_r), params)
    cos_d = ref.cos_theta_d_from_sines(*np.broadcast_arrays(sin_i, sin_r))
    out = np.concatenate([m, cos_d[..., None]], axis=-1)
    return {"sin_theta_i": s, "sin_theta_r": s, "M": out}


def bake_n_numpy(params: MarschnerParams, size: int, supersample: int = 1,
                 n_axis: str = vocab.DEFAULT_N_AXIS) -> dict[str, np.ndarray]:
    """N LUTs at texel centres; N_TT and N_TRT averaged over k×k sub-texel samples when
    ``supersample`` = k > 1 (the lobes with a support edge or a caustic). N_R is smooth and
    always point-sampled at the centre. ``n_axis``: columns at cos φ_i = −1 + (2i + 1)/W
    ("cos_phi") or at φ_i = π(i + ½)/W ("phi"; a sub-texel offset is π/W per texel)."""
    n_axis = check_n_axis(n_axis)
    cd = texel_centers_unsigned(size)
    if n_axis == "phi":
        phi_c = texel_centers_phi(size)
        cphi = np.cos(phi_c)

        def column_phi(ox: float) -> np.ndarray:
            return np.clip(phi_c + ox * np.pi / size, 0.0, np.pi)
    else:
        cphi = texel_centers_signed(size)

        def column_phi(ox: float) -> np.ndarray:
            return ref.safe_acos(np.clip(cphi + ox * 2.0 / size, -1.0, 1.0))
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
                cdd = np.clip(cd + oy * 1.0 / size, 0.0, 1.0)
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


def bake_numpy(params: MarschnerParams, m_size: int = vocab.DEFAULT_LUT_SIZE,
               n_size: int = vocab.DEFAULT_LUT_SIZE, supersample: int = 1,
               n_axis: str = vocab.DEFAULT_N_AXIS) -> dict[str, np.ndarray]:
    """The whole LUT set of the npz contract, computed by the float64 reference and stored as
    float32 (values clamped to ``LUT_VALUE_MAX``); ``n_axis`` as :func:`bake_n_numpy`.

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
    for k in ("M", "N_R", "N_TT", "N_TRT"):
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


def validate_luts(arrays: dict[str, np.ndarray], source: str = "<arrays>") -> MarschnerParams:
    """Check keys, version, dtypes, shapes, finiteness; return the parameters it holds."""
    def fail(msg: str) -> LutFormatError:
        return LutFormatError(f"{source}: {msg}")

    missing = [k for k in _EXPECTED_KEYS if k not in arrays]
    if missing:
        raise fail(f"missing key {missing[0]!r} (expected keys: {', '.join(_EXPECTED_KEYS)})")
    fv = np.asarray(arrays["format_version"])
    if fv.shape != () or not np.issubdtype(fv.dtype, np.integer) or int(fv) != FORMAT_VERSION:
        raise fail(f"unknown format_version {fv.tolist()!r} (expected {FORMAT_VERSION})")
    try:
        params = MarschnerParams.from_json(str(np.asarray(arrays["params_json"])[()]))
    except ParamsError as e:
        raise fail(f"params_json is not valid MarschnerParams JSON: {e}") from None
    for k in _EXPECTED_KEYS[:8]:
        a = np.asarray(arrays[k])
        if a.dtype != np.float32:
            raise fail(f"{k} has dtype {a.dtype}, expected float32")
    wm = arrays["sin_theta_i"].shape
    hm = arrays["sin_theta_r"].shape
    wn = arrays["cos_phi"].shape
    hn = arrays["cos_theta_d"].shape
    for k, shp in (("sin_theta_i", wm), ("sin_theta_r", hm), ("cos_phi", wn),
                   ("cos_theta_d", hn)):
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
    centres_of = [("sin_theta_i", texel_centers_signed(wm[0])),
                  ("sin_theta_r", texel_centers_signed(hm[0])),
                  ("cos_phi", cos_centres),
                  ("cos_theta_d", texel_centers_unsigned(hn[0]))]
    if n_axis == "phi":
        centres_of.append(("phi", texel_centers_phi(wn[0])))
    for k, centres in centres_of:
        if not np.allclose(arrays[k], centres, rtol=0, atol=1e-6):
            raise fail(f"{k} does not hold the texel centres of docs/lut-format.md")
    return params


def lut_n_axis(arrays: dict[str, Any], source: str = "<arrays>") -> str:
    """The N axis of LUT arrays: the optional 0-d string ``n_axis``. Absent, the arrays are
    a v0.1 file's, whose axis is cos φ (:data:`N_AXIS_UNMARKED`: the file contract, not the
    default of new bakes, which is ``vocabulary.DEFAULT_N_AXIS``)."""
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
    array (never unpickled), a missing key, a wrong shape or dtype, a non-finite texel, an
    unknown version.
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


def write_previews(path_prefix: str | os.PathLike, arrays: dict[str, np.ndarray]
                   ) -> list[Path]:
    """Write a preview PNG of each channel, scaled for the eye: value·scale clipped to [0, 1],
    scale = 1/(99.5th percentile), row 0 at the bottom.

    The names are stable, ``<prefix>_<channel>.png`` (``luts_M_R.png``), so baking again
    replaces the previews instead of adding files; each file is written atomically. The
    scales, to read an image back as numbers, are in ``<prefix>_previews.json``:
    ``{"M_R": {"file": "luts_M_R.png", "scale": 0.0219}, …}``. Returns the paths written,
    the JSON last.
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
    mp = prefix.with_name(f"{prefix.name}_previews.json")
    with atomic_write(mp) as tmp:
        tmp.write_text(json.dumps(meta, indent=1) + "\n", encoding="utf-8")
    written.append(mp)
    return written
