"""How much room a file will take, and whether its disk has that much free.

A dump's size is known before its first row: the rows are counted from the rate and the
span, and the length of a row is measured on a few rows formatted ahead
(:func:`mean_line_length`).  :func:`check_room` refuses, in one line, a file larger than
the free space of the filesystem it goes to, before anything is written.
"""

from __future__ import annotations

import os
import stat
import sys
import tempfile
from pathlib import Path
from typing import Callable

import numpy as np

from biped.errors import UsageError
from biped.files.progress import human_bytes

__all__ = ["mean_line_length", "check_room", "free_bytes"]


def mean_line_length(format_frames: Callable[[np.ndarray], str], rows: int,
                     samples: int = 64) -> float:
    """Mean length of the text ``format_frames(k)`` gives per frame, for frame indices
    ``k`` at the middle of ``samples`` equal shares of ``0..rows-1`` (all of them when
    there are fewer): each stands for an equal share of the rows, so the digits that time
    and distance gain along a long walk are counted in proportion."""
    if rows <= 0:
        return 0.0
    n = min(rows, samples)
    k = np.floor((np.arange(n) + 0.5) * rows / n).astype(np.int64)
    return len(format_frames(k)) / n


def free_bytes(where: Path | int) -> tuple[int, int]:
    """(free bytes for an unprivileged user, device id) of the filesystem holding the
    directory ``where`` or the open file descriptor ``where``."""
    if isinstance(where, int):
        st, vfs = os.fstat(where), os.fstatvfs(where)
    else:
        st, vfs = os.stat(where), os.statvfs(where)
    return vfs.f_bavail * vfs.f_frsize, st.st_dev


def _stdout_file() -> int | None:
    """stdout's descriptor if it is a regular file (``biped dump > big.csv``), else None:
    a pipe or a terminal holds nothing."""
    try:
        fd = sys.stdout.fileno()
        return fd if stat.S_ISREG(os.fstat(fd).st_mode) else None
    except (AttributeError, OSError, ValueError):  # a replaced stdout (tests, notebooks)
        return None


def check_room(nbytes: int, rows: int, target: str | os.PathLike[str] | None, *,
               temporary_copy: bool = False, key: str = "--out") -> None:
    """UsageError if ``nbytes`` (``rows`` rows) do not fit in the free space where they go:
    the directory of ``target``, or stdout when ``target`` is None and stdout is a file.
    ``temporary_copy``: the data are first collected in a temporary file in
    :func:`tempfile.gettempdir` (the BVH writer does), which needs the room too."""
    places: list[tuple[str | None, str, Path | int, str]] = []  # file, key, where, why
    if target is not None:
        from biped.files.atomic import resolve_target

        to = resolve_target(target, key=key)
        if not to.straight:  # a device or a pipe holds nothing
            real = to.path
            places.append((str(to.given), key, real.parent if str(real.parent) else Path("."),
                           ""))
    else:
        fd = _stdout_file()
        if fd is not None:
            places.append((None, "stdout", fd, " (the disk of the file stdout goes to)"))
    if temporary_copy:
        tmp = tempfile.gettempdir()
        places.append((tmp, "TMPDIR", Path(tmp), " (the motion is collected there first)"))
    needed: dict[int, int] = {}
    for file, where_key, where, why in places:
        free, dev = free_bytes(where)
        needed[dev] = needed.get(dev, 0) + nbytes  # two copies on one disk need twice
        if needed[dev] > free:
            raise UsageError(
                f"about {human_bytes(needed[dev])} to write ({rows:,} rows), more than the "
                f"{human_bytes(free)} free on its disk{why}; valid: a shorter --duration or "
                "--cycles, a lower --rate, or a disk with room", file=file, key=where_key)
