"""Files written whole or not at all.

Everything biped writes for the user (CSV, BVH, PNG, a calibrated config) goes through
:func:`atomic_open`: the data goes to a temporary file in the target's directory, which
replaces the target only once it is complete, so an error or Ctrl-C half-way never leaves a
truncated file or destroys the old one.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path
from typing import IO, Iterator

from biped.errors import UsageError

__all__ = ["atomic_open", "check_writable"]


def check_writable(path: str | os.PathLike[str], *, key: str = "--out") -> Path:
    """``path`` as a Path, after checking that its directory exists and that it does not
    name a directory itself (UsageError if either fails)."""
    target = Path(path)
    directory = target.parent if str(target.parent) else Path(".")
    if not directory.is_dir():
        raise UsageError(f"directory {str(directory)!r} does not exist", file=str(target), key=key)
    if target.is_dir():
        raise UsageError("is a directory; valid: a file name", file=str(target), key=key)
    return target


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = "w", *, key: str = "--out",
                keep_mode: bool = False, encoding: str = "utf-8",
                newline: str = "\n") -> Iterator[IO]:
    """Open a temporary file beside ``path`` for writing (``mode`` "w" or "wb"); when the
    ``with`` block ends normally it is flushed to disk and renamed over ``path``; on any
    exception it is removed and ``path`` is left as it was.  ``keep_mode`` copies the old
    file's permission bits (for files edited in place); ``newline=""`` writes line endings
    as given (text mode)."""
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_open mode must be 'w' or 'wb', not {mode!r}")
    target = check_writable(path, key=key)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    except OSError as err:
        raise UsageError(f"cannot write here: {err.strerror}", file=str(target), key=key) from None
    try:
        text = {} if "b" in mode else {"encoding": encoding, "newline": newline}
        with os.fdopen(fd, mode, **text) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        if keep_mode and target.exists():
            os.chmod(tmp, target.stat().st_mode & 0o7777)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
