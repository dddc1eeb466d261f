"""Atomic file output: a reader never sees a half-written file, and a failed write leaves the
previous file as it was.

Write to a temporary file in the destination's folder (same file system, so the final
``os.replace`` is atomic on POSIX and Windows), flush it to disk, then rename it over the
destination. On any exception the temporary file is removed and the destination is untouched.
"""

from __future__ import annotations

import contextlib
import errno
import os
import secrets
from collections.abc import Iterator
from pathlib import Path

__all__ = ["atomic_write", "write_bytes_atomic", "write_text_atomic"]


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path to write; on success it replaces ``path`` atomically.

    Raises ``IsADirectoryError`` before the body runs when ``path`` is a folder.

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
            raise FileNotFoundError(f"atomic_write({dest}): the body did not write {tmp}")
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, dest)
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
