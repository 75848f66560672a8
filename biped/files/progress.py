"""A one-line progress bar for long writes, on a terminal only: rows, bytes, time left.

It appears only once the work has taken ``delay_s`` (short dumps stay silent), redraws at
most every ``every_s``, and ends with a line saying what was written.  Piped or redirected
stderr gets nothing (:func:`terminal_progress` returns None there), so scripts and logs
see the same output as before.
"""

from __future__ import annotations

import os
import shutil
import sys
import time
from typing import IO, Callable, Iterable

__all__ = ["Progress", "terminal_progress", "human_bytes", "human_duration", "CHUNK_ROWS",
           "write_text_chunks"]

# Rows per chunk while a bar is shown: it can only move between chunks.
CHUNK_ROWS = 4096
# Seconds of work before the bar appears: a dump done sooner says nothing.
DELAY_S = 1.0


def human_bytes(n: float) -> str:
    """``n`` bytes in decimal units: ``812 B``, ``1.2 kB``, ``12.3 MB``, ``4.56 GB``."""
    if n < 1000:
        return f"{int(n)} B"
    for unit in ("kB", "MB", "GB", "TB", "PB"):
        n /= 1000.0
        if n < 1000 or unit == "PB":
            return f"{n:.3g} {unit}" if n < 100 else f"{n:.0f} {unit}"
    raise AssertionError("unreachable")


def human_duration(seconds: float) -> str:
    """``seconds`` as ``m:ss`` or ``h:mm:ss``."""
    s = int(round(max(seconds, 0.0)))
    h, rest = divmod(s, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Progress:
    """Draws ``[#####-----]  48%  rows  bytes  time left`` on ``stream`` with ``\\r``."""

    def __init__(self, rows_total: int, bytes_total: float, stream: IO[str], *,
                 delay_s: float | None = None, every_s: float = 0.25,
                 clock: Callable[[], float] = time.monotonic, width: int | None = None) -> None:
        self.rows_total = max(int(rows_total), 0)
        self.bytes_total = float(bytes_total)
        self.stream = stream
        self.delay_s = DELAY_S if delay_s is None else delay_s
        self.every_s, self.clock = every_s, clock
        self.width = width if width is not None else _columns(stream)
        self.start = clock()
        self.rows = 0
        self.bytes = 0
        self._drawn_at: float | None = None
        self._last_len = 0

    def update(self, rows: int, nbytes: int) -> None:
        """``rows`` and ``nbytes`` written so far."""
        self.rows, self.bytes = int(rows), int(nbytes)
        now = self.clock()
        if now - self.start < self.delay_s:
            return
        if self._drawn_at is not None and now - self._drawn_at < self.every_s:
            return
        self._draw(self.line(now))
        self._drawn_at = now

    def line(self, now: float) -> str:
        """The bar's text at time ``now``."""
        frac = min(self.rows / self.rows_total, 1.0) if self.rows_total else 1.0
        elapsed = now - self.start
        left = elapsed * (1.0 - frac) / frac if frac > 0 else float("nan")
        text = (f"{frac * 100:3.0f}%  {self.rows:,}/{self.rows_total:,} rows  "
                f"{human_bytes(self.bytes)}/~{human_bytes(self.bytes_total)}  "
                + (f"{human_duration(left)} left" if left == left else "--:-- left"))
        room = self.width - 1 - len(text) - 4  # "[", "]  " and the last column left free
        if room >= 10:
            bar = min(room, 30)
            done = int(round(frac * bar))
            text = "[" + "#" * done + "-" * (bar - done) + "]  " + text
        return text[:max(self.width - 1, 1)]

    def close(self, *, ok: bool = True) -> None:
        """End the bar: a closing line (``ok``) or just a line break (an error follows)."""
        if self._drawn_at is None:
            return
        if ok:
            self._draw(f"wrote {self.rows:,} rows, {human_bytes(self.bytes)} in "
                       f"{human_duration(self.clock() - self.start)}")
        self.stream.write("\n")
        self.stream.flush()
        self._drawn_at = None

    def _draw(self, text: str) -> None:
        pad = " " * max(self._last_len - len(text), 0)
        self.stream.write("\r" + text + pad)
        self.stream.flush()
        self._last_len = len(text)


def _columns(stream: IO[str]) -> int:
    """The width of the terminal ``stream`` is on ($COLUMNS, else 80 if it cannot say)."""
    try:
        return os.get_terminal_size(stream.fileno()).columns or 80
    except (AttributeError, OSError, ValueError):
        return shutil.get_terminal_size((80, 24)).columns


def terminal_progress(rows_total: int, bytes_total: float,
                      stream: IO[str] | None = None) -> Progress | None:
    """A :class:`Progress` on ``stream`` (default stderr) if it is a terminal, else None."""
    stream = sys.stderr if stream is None else stream
    try:
        tty = stream.isatty()
    except (AttributeError, ValueError):
        tty = False
    return Progress(rows_total, bytes_total, stream) if tty else None


def write_text_chunks(out: IO[str], header: str, chunks: Iterable[tuple[str, int]],
                      progress: Progress | None = None) -> int:
    """Write ``header``, then each chunk's text (``(text, rows)``) to ``out``; returns the
    rows.  ``progress`` is told the rows and bytes after each chunk."""
    out.write(header)
    rows, nbytes = 0, len(header)
    for text, n in chunks:
        out.write(text)
        rows += n
        nbytes += len(text)  # ASCII: one byte a character
        if progress is not None:
            progress.update(rows, nbytes)
    return rows
