"""A progress line on stderr for turntables and long renders, drawn only on a terminal.

One line, redrawn in place with ``\\r``: ``render [######........] 3/8`` for frames, or a
stage (``render: loading hair…``) for a single frame. Nothing at all is written when the
stream is not a terminal (a file or a pipe gets no ``\\r`` lines) or when ``enabled`` is
False (``--quiet``). Used as a context manager, the line is always finished before the block
ends, so an error or ``interrupted`` message printed afterwards starts on a line of its own:
a frame bar is kept (ended with a newline, showing where it stopped); a stage line is wiped.
"""

from __future__ import annotations

import sys
from typing import IO, Any

__all__ = ["Progress"]

BAR_WIDTH = 30


class Progress:
    """``with Progress("render", total=n) as p: p.update(i)``; or ``p.stage("…")``.

    Parameters
    ----------
    label : str
        What the line starts with.
    total : int, optional
        Number of steps of a bar; None for a stage line only.
    stream : file, optional
        Default ``sys.stderr`` (looked up when the object is made, so tests can swap it).
    enabled : bool
        False draws nothing (``--quiet``). Even when True, nothing is drawn unless
        ``stream.isatty()``.
    """

    def __init__(self, label: str, total: int | None = None, *, stream: IO[str] | None = None,
                 enabled: bool = True) -> None:
        self.label = label
        self.total = total
        self.stream = sys.stderr if stream is None else stream
        self.enabled = bool(enabled) and _isatty(self.stream)
        self._shown = 0  # length of the line on screen; 0: nothing to finish
        self._bar = False  # the line on screen is a bar (kept at the end) or a stage (wiped)

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def update(self, done: int) -> None:
        """Draw the bar at ``done`` of ``total`` steps."""
        if not self.enabled or not self.total:
            return
        filled = int(BAR_WIDTH * min(done, self.total) / self.total)
        self._draw(f"{self.label} [{'#' * filled}{'.' * (BAR_WIDTH - filled)}] "
                   f"{done}/{self.total}", bar=True)

    def stage(self, text: str) -> None:
        """Show what is happening now (``loading hair``, ``rendering 1024×1024``)."""
        if self.enabled:
            self._draw(f"{self.label}: {text}…", bar=False)

    def close(self) -> None:
        """Finish the line: a bar ends with a newline; a stage line is wiped. Idempotent."""
        if not self._shown:
            return
        if self._bar:
            self.stream.write("\n")
        else:
            self.stream.write("\r" + " " * self._shown + "\r")
        self.stream.flush()
        self._shown = 0

    def _draw(self, line: str, *, bar: bool) -> None:
        pad = " " * max(0, self._shown - len(line))  # cover the rest of a longer line
        self.stream.write(f"\r{line}{pad}")
        self.stream.flush()
        self._shown = len(line)
        self._bar = bar


def _isatty(stream: Any) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):  # closed or not a real stream
        return False
