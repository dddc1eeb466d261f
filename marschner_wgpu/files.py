"""File output: outputs checked before any work, and atomic writes.

:func:`check_output` looks at an output path before anything expensive runs (the CLI calls it
before it asks for a GPU, :class:`~marschner_wgpu.render.RenderResult` before it encodes): the
folder exists and is writable, the path is not a folder, the suffix names a format of that
kind of output and its writer is installed. It returns an :class:`Output` that writes the data
in that format, so a checked path and the way it is written cannot drift apart.

========== ================================================ ==============================
kind       suffixes (format)                                writer
========== ================================================ ==============================
image      .png, .jpg/.jpeg, .bmp, .gif (alpha dropped),    imageio (Pillow plugin)
           .tif/.tiff, .webp (alpha kept)
animation  .gif, .mp4                                       imageio; MP4: imageio-ffmpeg
                                                            (``[video]``)
hdr        .npy (float32), .exr (OpenEXR RGBA, linear)      NumPy; OpenEXR (``[exr]``)
npz        .npz                                             NumPy
text       any                                              UTF-8 text
========== ================================================ ==============================

JPEG, BMP and GIF are written as RGB: JPEG has no alpha and the other two only a palette or a
1-bit one, and a rendered image's alpha is 255 everywhere, so nothing is lost. An EXR holds
half floats (the renderer's HDR target is ``rgba16float``, so this is lossless) unless a value
lies beyond half's range (±65504), then 32-bit floats.

``-`` is standard output where the caller allows it (``stdout=True``, the CLI) and the kind has
a stream format: PNG bytes for an image, the text itself for text; any other kind refuses it
in one line.

Atomic writes: write to a temporary file in the destination's folder (same file system, so the
final ``os.replace`` is atomic on POSIX and Windows), flush it to disk, then rename it over the
destination. On any exception the temporary file is removed, the destination is untouched, and
the error names the destination, never the hidden temporary name.
"""

from __future__ import annotations

import contextlib
import dataclasses
import errno
import os
import secrets
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from marschner_wgpu.errors import ArgumentError, UsageError

__all__ = ["FORMATS", "Output", "atomic_write", "check_output", "write_bytes_atomic",
           "write_text_atomic"]

#: kind → {suffix: format}; ``None``: any suffix (text).
FORMATS: dict[str, dict[str, str] | None] = {
    "image": {".png": "png", ".jpg": "jpeg", ".jpeg": "jpeg", ".bmp": "bmp", ".gif": "gif",
              ".tif": "tiff", ".tiff": "tiff", ".webp": "webp"},
    "animation": {".gif": "gif", ".mp4": "mp4"},
    "hdr": {".npy": "npy", ".exr": "exr"},
    "npz": {".npz": "npz"},
    "text": None,
}
#: Formats stored without alpha (see the module docstring).
_NO_ALPHA = frozenset({"jpeg", "bmp", "gif"})
#: kind → the format written to standard output for ``-``.
_STDOUT_FORMAT = {"image": "png", "text": "text"}
#: kind → what messages call it.
_NOUNS = {"image": "an image", "animation": "an animation (GIF/MP4)",
          "hdr": "an HDR image (.npy/.exr)", "npz": "a LUT .npz", "text": "text"}
#: Largest finite half float: an EXR switches to 32-bit floats beyond it.
_HALF_MAX = 65504.0


@dataclasses.dataclass(frozen=True)
class Output:
    """A checked output (made by :func:`check_output`): where it goes and in which format.

    Attributes
    ----------
    path : Path or None
        The destination; ``None`` for standard output.
    kind : str
        A key of :data:`FORMATS`.
    format : str
        ``png``, ``jpeg``, ``gif``, ``mp4``, ``npy``, ``exr``, ``npz``, ``text``, …
    name : str
        How messages name it: the path as given, or ``<stdout>``.
    """

    path: Path | None
    kind: str
    format: str
    name: str

    @property
    def is_stdout(self) -> bool:
        return self.path is None

    def write(self, data: Any, *, fps: float | None = None) -> Path | None:
        """Write ``data`` (an image or HDR array, a list of frames, a dict of arrays, a str)
        in :attr:`format`, atomically; return the path (``None`` for standard output).

        ``fps``: frames per second of an animation (required for that kind)."""
        if self.path is None:
            if self.format == "text":
                sys.stdout.write(str(data))
            else:
                png = _encode_png(data)
                sys.stdout.flush()  # text printed before stays before the bytes
                sys.stdout.buffer.write(png)
                sys.stdout.buffer.flush()
            sys.stdout.flush()
            return None
        with atomic_write(self.path) as tmp:
            if self.kind == "animation":
                _write_animation(tmp, data, self.format, fps)
            else:
                _WRITERS[self.format](tmp, data, self.format)
        return self.path


def check_output(path: str | os.PathLike[str], kind: str, *, what: str = "output",
                 stdout: bool = False) -> Output:
    """Check that ``path`` can be written as a ``kind`` output; return its :class:`Output`.

    Nothing is written. Call it before the work that produces the data.

    Parameters
    ----------
    path : str or path
        The destination as the user gave it; ``-`` is standard output when ``stdout``.
    kind : str
        ``image``, ``animation``, ``hdr``, ``npz`` or ``text`` (:data:`FORMATS`).
    what : str
        How messages name the option (``-o``, ``--hdr``, ``--plan-json``).
    stdout : bool
        Whether ``-`` means standard output (the CLI); otherwise it is a file name.

    Raises
    ------
    ArgumentError
        The suffix names no format of this kind.
    UsageError
        ``-`` for a kind that cannot go to standard output, or a binary image to a terminal.
    MissingDependencyError
        The format's writer is not installed (MP4: ``[video]``, EXR: ``[exr]``).
    OSError
        The folder does not exist, is a file, or is not writable; or a folder or something
        that is not a regular file is in the path's place. The message names ``path``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = check_output(pathlib.Path(tempfile.mkdtemp()) / "a.png", "image")
    >>> out.format, out.is_stdout
    ('png', False)
    """
    if kind not in FORMATS:
        raise ArgumentError(f"check_output: unknown kind {kind!r}; expected one of "
                            f"{', '.join(FORMATS)}")
    if stdout and os.fspath(path) == "-":
        return _check_stdout(kind, what)
    dest = Path(path)
    name = os.fspath(path)
    fmt = _format_of(dest, kind, what, name)
    _check_place(dest, what, name)
    _check_writer(fmt, name)
    return Output(path=dest, kind=kind, format=fmt, name=name)


def _check_stdout(kind: str, what: str) -> Output:
    fmt = _STDOUT_FORMAT.get(kind)
    if fmt is None:
        raise UsageError(f"{what} -: {_NOUNS[kind]} cannot go to standard output; give a "
                         "file name")
    if fmt != "text" and sys.stdout.isatty():
        raise UsageError(f"{what} -: refusing to write {fmt.upper()} bytes to a terminal; "
                         "redirect standard output or give a file name")
    return Output(path=None, kind=kind, format=fmt, name="<stdout>")


def _format_of(dest: Path, kind: str, what: str, name: str) -> str:
    table = FORMATS[kind]
    if table is None:
        return "text"
    fmt = table.get(dest.suffix.lower())
    if fmt is None:
        found = f"{dest.suffix!r}" if dest.suffix else "no suffix"
        raise ArgumentError(f"{what} must name a {' / '.join(table)} file, got {name!r} "
                            f"({found})")
    return fmt


def _check_place(dest: Path, what: str, name: str) -> None:
    if dest.is_dir():
        raise IsADirectoryError(errno.EISDIR, f"cannot write {name!r}: a folder is in the "
                                "way (expected a file name)")
    if dest.exists() and not dest.is_file():
        raise OSError(errno.EEXIST, f"cannot write {name!r}: it exists and is not a regular "
                      "file (atomic writes replace files only)")
    folder = Path(os.path.abspath(dest)).parent
    if not folder.is_dir():
        up = folder
        while not up.exists() and up != up.parent:
            up = up.parent
        if up.exists() and not up.is_dir():
            raise NotADirectoryError(errno.ENOTDIR, f"cannot write {name!r}: {str(up)!r} is a "
                                     "file, not a folder")
        raise FileNotFoundError(errno.ENOENT, f"{what} folder {str(folder)!r} does not exist "
                                f"(for {name!r})")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise PermissionError(errno.EACCES, f"{what} folder {str(folder)!r} is not writable "
                              f"(for {name!r})")


def _check_writer(fmt: str, name: str) -> None:
    from marschner_wgpu.extras import require

    if fmt == "mp4":
        require("imageio_ffmpeg", f"writing {name!r} (MP4 video)")
    elif fmt == "exr":
        require("OpenEXR", f"writing {name!r} (OpenEXR)")
    elif fmt == "webp":
        from PIL import features

        if not features.check("webp"):
            raise ArgumentError(f"cannot write {name!r}: this Pillow has no WebP writer; "
                                "use .png")


# --- writers ---------------------------------------------------------------------------------


def _drop_alpha(data: Any, fmt: str) -> Any:
    """``data`` as an array, RGBA → RGB for a format without alpha (``_NO_ALPHA``)."""
    import numpy as np

    a = np.asarray(data)
    if a.ndim == 3 and a.shape[-1] == 4 and fmt in _NO_ALPHA:
        a = a[..., :3]
    return a


def _save_png(data: Any, dest: Any) -> None:
    """Write ``data`` as PNG to ``dest`` (a path or a binary file) with Pillow directly: the
    bytes imageio's pillow plugin writes (``tests/cli/test_png_bytes.py``), without importing
    imageio, whose pillow plugin loads every Pillow format plugin (issue 22: start-up)."""
    from PIL import Image

    Image.fromarray(_drop_alpha(data, "png")).save(dest, format="PNG")


def _encode_png(data: Any) -> bytes:
    import io

    buf = io.BytesIO()
    _save_png(data, buf)
    return buf.getvalue()


def _write_image(tmp: Path, data: Any, fmt: str) -> None:
    if fmt == "png":
        _save_png(data, tmp)
        return
    import imageio.v3 as iio

    iio.imwrite(tmp, _drop_alpha(data, fmt), plugin="pillow", extension=tmp.suffix.lower())


def _write_animation(tmp: Path, frames: Any, fmt: str, fps: float | None) -> None:
    import imageio.v3 as iio

    if fps is None or not fps > 0:
        raise ArgumentError(f"an animation needs fps > 0, got {fps!r}")
    rgb = [_drop_alpha(f, "gif") for f in frames]  # GIF: 1-bit alpha; H.264: none
    if fmt == "gif":
        iio.imwrite(tmp, rgb, plugin="pillow", extension=".gif", duration=1000.0 / fps,
                    loop=0)
    else:
        iio.imwrite(tmp, rgb, extension=".mp4", fps=fps)


def _write_npy(tmp: Path, data: Any, fmt: str) -> None:
    import numpy as np

    with open(tmp, "wb") as fh:
        np.save(fh, np.asarray(data))


def _write_exr(tmp: Path, data: Any, fmt: str) -> None:
    import numpy as np
    import OpenEXR

    a = np.asarray(data, dtype=np.float32)
    if a.ndim != 3 or a.shape[-1] not in (3, 4):
        raise ArgumentError(f"an EXR image is (H, W, 3 or 4), got shape {a.shape}")
    finite = a[np.isfinite(a)]
    if not finite.size or float(np.abs(finite).max()) <= _HALF_MAX:
        with np.errstate(under="ignore"):  # below half's subnormals: 0, as on the GPU
            a = a.astype(np.float16)  # lossless for the renderer's rgba16float target
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    channels = {"RGBA" if a.shape[-1] == 4 else "RGB": np.ascontiguousarray(a)}
    with OpenEXR.File(header, channels) as f:
        f.write(str(tmp))


def _write_npz(tmp: Path, data: Any, fmt: str) -> None:
    import numpy as np

    np.savez_compressed(tmp, **dict(data))


def _write_text(tmp: Path, data: Any, fmt: str) -> None:
    tmp.write_text(str(data), encoding="utf-8")


#: format → writer(temporary path, data, format) for one image, array or text.
_WRITERS = {"png": _write_image, "jpeg": _write_image, "bmp": _write_image,
            "gif": _write_image, "tiff": _write_image, "webp": _write_image,
            "npy": _write_npy, "exr": _write_exr, "npz": _write_npz, "text": _write_text}


# --- atomic writes --------------------------------------------------------------------------


def _rename_in_error(err: BaseException, tmp: Path, dest: Path) -> None:
    """Make ``err`` name ``dest`` where it names the temporary file ``tmp``."""
    def fix(text: str) -> str:
        return text.replace(str(tmp), str(dest)).replace(tmp.name, dest.name)

    if isinstance(err, OSError):
        if isinstance(err.filename, str) and err.filename == str(tmp):
            err.filename = str(dest)
        if isinstance(err.filename2, str) and err.filename2 in (str(tmp), str(dest)):
            err.filename2 = None  # os.replace(tmp, dest): one name is enough
        if isinstance(err.strerror, str):
            err.strerror = fix(err.strerror)
    with contextlib.suppress(TypeError, AttributeError):  # an exception with fixed args
        err.args = tuple(fix(a) if isinstance(a, str) else a for a in err.args)


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path to write; on success it replaces ``path`` atomically.

    Raises ``IsADirectoryError`` before the body runs when ``path`` is a folder. An error
    raised in the body or while replacing that names the temporary file is changed to name
    ``path`` (a user never sees ``.out.1a2b3c4d.tmp.png``).

    The temporary name keeps ``path``'s suffix (``np.savez`` appends ``.npz`` to a name that
    lacks it, imageio picks the format from it) and starts with a dot so it is hidden.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "a.txt"
    >>> with atomic_write(out) as tmp:
    ...     _ = tmp.write_text("hello")
    >>> out.read_text()
    'hello'
    """
    dest = Path(path)
    if dest.is_dir():  # checked first: os.replace would fail only after the body's work
        raise IsADirectoryError(errno.EISDIR, "cannot write the output: a folder is in the way "
                                "(expected a file name)", str(dest))
    tmp = dest.with_name(f".{dest.stem}.{secrets.token_hex(4)}.tmp{dest.suffix}")
    try:
        yield tmp
        if not tmp.exists():
            raise FileNotFoundError(f"atomic_write({dest}): the body did not write the "
                                    "temporary file")
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, dest)
    except BaseException as e:
        _rename_in_error(e, tmp, dest)
        raise
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; return the path."""
    with atomic_write(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def write_text_atomic(path: str | os.PathLike[str], text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically; return the path."""
    with atomic_write(path) as tmp:
        tmp.write_text(text, encoding=encoding)
    return Path(path)
