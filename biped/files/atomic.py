"""Files written whole or not at all.

Everything biped writes for the user (CSV, BVH, PNG, a calibrated config) goes through
:func:`atomic_open`: the data goes to a temporary file in the target's directory, which
replaces the target only once it is complete, so an error, Ctrl-C, SIGTERM or SIGHUP
half-way never leaves a truncated file, destroys the old one or leaves the temporary file
behind.  The file gets the permissions the umask gives a new file (``-rw-r--r--`` under
umask 022), not the private ``-rw-------`` of a temporary file.
"""

from __future__ import annotations

import contextlib
import os
import signal
import tempfile
import threading
from pathlib import Path
from typing import IO, Iterator

from biped.errors import UsageError

__all__ = ["atomic_open", "check_writable", "new_file_mode", "Terminated"]

# Signals whose default action ends the process at once, skipping every cleanup.
_ENDING_SIGNALS = (signal.SIGTERM, signal.SIGHUP)


class Terminated(BaseException):
    """SIGTERM or SIGHUP arrived while a file was being written.  Raised from the signal
    handler so that the temporary file is removed on the way out, as KeyboardInterrupt
    does for Ctrl-C; the command line exits with 128 + the signal number, as a shell does."""

    def __init__(self, signum: int) -> None:
        self.signum = signum
        super().__init__(signal.Signals(signum).name)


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


def new_file_mode() -> int:
    """The permission bits of a new file under the current umask (0o644 under 022)."""
    mask = os.umask(0o022)  # reading the umask means setting it; put it back at once
    os.umask(mask)
    return 0o666 & ~mask


def _raise_terminated(signum: int, frame: object) -> None:  # noqa: ARG001
    for sig in _ENDING_SIGNALS:  # a second signal must not cut the cleanup short
        signal.signal(sig, signal.SIG_IGN)
    raise Terminated(signum)


@contextlib.contextmanager
def _ending_signals_raise() -> Iterator[None]:
    """While the block runs, SIGTERM and SIGHUP raise :class:`Terminated` instead of ending
    the process on the spot -- only where they would do that (their handler is the
    default) and only in the main thread, where Python runs signal handlers."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {}
    for sig in _ENDING_SIGNALS:
        if signal.getsignal(sig) is signal.SIG_DFL:
            previous[sig] = signal.signal(sig, _raise_terminated)
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = "w", *, key: str = "--out",
                keep_mode: bool = False, encoding: str = "utf-8",
                newline: str = "\n") -> Iterator[IO]:
    """Open a temporary file beside ``path`` for writing (``mode`` "w" or "wb"); when the
    ``with`` block ends normally it is flushed to disk and renamed over ``path``; on any
    exception (SIGTERM and SIGHUP included) it is removed and ``path`` is left as it was.
    The new file's permissions follow the umask; ``keep_mode`` copies the old file's
    instead (for files edited in place); ``newline=""`` writes line endings as given (text
    mode)."""
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_open mode must be 'w' or 'wb', not {mode!r}")
    target = check_writable(path, key=key)
    tmp: str | None = None
    with _ending_signals_raise():
        try:
            try:
                fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp",
                                           dir=target.parent)
            except OSError as err:
                raise UsageError(f"cannot write here: {err.strerror}", file=str(target),
                                 key=key) from None
            os.fchmod(fd, new_file_mode())  # mkstemp makes it 0o600
            text = {} if "b" in mode else {"encoding": encoding, "newline": newline}
            with os.fdopen(fd, mode, **text) as fh:
                yield fh
                fh.flush()
                os.fsync(fh.fileno())
            if keep_mode and target.exists():
                os.chmod(tmp, target.stat().st_mode & 0o7777)
            os.replace(tmp, target)
        except BaseException:
            if tmp is not None:
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(tmp)
            raise
