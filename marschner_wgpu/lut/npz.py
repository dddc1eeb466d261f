"""Reading, validating and writing LUT ``.npz`` files (the contract of docs/lut-format.md)."""

from __future__ import annotations

import os
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from marschner_wgpu.errors import LutFormatError, ParamsError
from marschner_wgpu.files import atomic_write
from marschner_wgpu.lut.axes import (
    LUT_SIZE_MAX,
    LUT_SIZE_MIN,
    N_AXES,
    N_AXIS_UNMARKED,
    texel_centers_phi,
    texel_centers_signed,
    texel_centers_theta,
    texel_centers_unsigned,
)
from marschner_wgpu.model import dual as dual_model
from marschner_wgpu.model.params import MarschnerParams

__all__ = [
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
M_CHANNELS = ("M_R", "M_TT", "M_TRT", "cos_theta_d")

_EXPECTED_KEYS = ("theta_i", "theta_r", "M", "cos_phi", "cos_theta_d", "N_R", "N_TT",
                  "N_TRT", "params_json", "format_version", "n_axis")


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
