"""Files written whole or not at all.

Everything biped writes for the user (CSV, BVH, PNG, a calibrated config) goes through
:func:`atomic_open`: the data goes to a temporary file in the target's directory, which
replaces the target only once it is complete, so an error, Ctrl-C, SIGTERM or SIGHUP
half-way never leaves a truncated file, destroys the old one or leaves the temporary file
behind.  The file gets the permissions the umask gives a new file (``-rw-r--r--`` under
umask 022), not the private ``-rw-------`` of a temporary file.

What the target is decides how it is written (:func:`resolve_target`):

* a symlink is followed to the file it names, which is replaced whole (the temporary file
  beside the real file, not beside the link), so the link stays a link;
* anything that is not a regular file -- a device (``/dev/stdout``, ``/dev/null``), a named
  pipe, a terminal, a ``/proc/self/fd`` link -- is written straight, as a shell's ``>``
  does: replacing it would put a plain file where the device or pipe was (as root, for
  every program);
* a write that fails (a full disk, ``/dev/full``) is one :class:`OutputError` naming the
  file, with the target left as it was.
"""

from __future__ import annotations

import contextlib
import errno
import os
import signal
import stat
import tempfile
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Iterator

from biped.errors import BipedError, OutputError

__all__ = ["atomic_open", "check_writable", "new_file_mode", "resolve_target", "Target",
           "Terminated"]

#: errors of the writing itself (not of the data's producer): said as one line
_WRITE_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO, errno.EROFS}

# Signals whose default action ends the process at once, skipping every cleanup.
_ENDING_SIGNALS = (signal.SIGTERM, signal.SIGHUP)


class Terminated(BaseException):
    """SIGTERM or SIGHUP arrived while a file was being written.  Raised from the signal
    handler so that the temporary file is removed on the way out, as KeyboardInterrupt
    does for Ctrl-C; the command line exits with 128 + the signal number, as a shell does."""

    def __init__(self, signum: int) -> None:
        self.signum = signum
        super().__init__(signal.Signals(signum).name)


@dataclass(frozen=True)
class Target:
    """Where a write to ``given`` goes: ``path``, the file itself (a symlink followed to the
    file it names), and whether it is written ``straight`` (not a regular file: a device, a
    pipe, a terminal) or whole, through a temporary file beside ``path``."""

    given: Path
    path: Path
    straight: bool


def _fd_link(path: str) -> bool:
    """Whether following ``path``'s symlinks passes through /proc (``/dev/stdout`` is
    ``/proc/self/fd/1``): such a link names an open file of a process, not a place."""
    seen = 0
    while os.path.islink(path) and seen < 40:
        link = os.readlink(path)
        path = os.path.join(os.path.dirname(path), link)
        if os.path.abspath(path).startswith(("/proc/", "/dev/fd/")):
            return True
        seen += 1
    return False


def resolve_target(path: str | os.PathLike[str], *, key: str = "--out") -> Target:
    """Where writing ``path`` goes (see the module's rules); OutputError where its directory
    does not exist or it is a directory."""
    given = Path(path)
    try:
        st = os.stat(given)  # follows symlinks
    except FileNotFoundError:
        st = None
    except OSError as err:
        raise OutputError(f"cannot write: {err.strerror}", file=str(given), key=key) from None
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise OutputError("is a directory; valid: a file name", file=str(given), key=key)
    if st is not None and not stat.S_ISREG(st.st_mode) or _fd_link(str(given)):
        return Target(given, given, straight=True)
    real = Path(os.path.realpath(given)) if given.is_symlink() else given
    directory = real.parent if str(real.parent) else Path(".")
    if not directory.is_dir():
        shown = directory if real == given else f"{directory} (where the link {given} points)"
        raise OutputError(f"directory {str(shown)!r} does not exist", file=str(given), key=key)
    return Target(given, real, straight=False)


def check_writable(path: str | os.PathLike[str], *, key: str = "--out",
                   probe: bool = False) -> Path:
    """``path`` as a Path, after checking that its directory exists and that it does not
    name a directory itself; with ``probe``, also that a file can be made there (a file is
    created and removed beside it; a device or pipe is opened for writing without blocking)
    -- before anything moves, rather than at the end of a walk.  OutputError if not."""
    target = resolve_target(path, key=key)
    if probe:
        try:
            if target.straight:
                fd = os.open(target.path, os.O_WRONLY | os.O_NONBLOCK)
                os.close(fd)
            else:
                fd, tmp = tempfile.mkstemp(prefix=f".{target.path.name}.", suffix=".probe",
                                           dir=target.path.parent)
                os.close(fd)
                os.unlink(tmp)
        except OSError as err:
            if not (target.straight and err.errno == errno.ENXIO):  # a pipe with no reader yet
                raise OutputError(f"cannot write here: {err.strerror}", file=str(path),
                                  key=key) from None
    return target.given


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


def _write_failed(err: OSError, target: Target, key: str) -> OutputError:
    kept = "" if target.straight else "; it was left as it was"
    return OutputError(f"cannot write: {err.strerror or err}{kept}", file=str(target.given),
                       key=key)


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = "w", *, key: str = "--out",
                keep_mode: bool = False, encoding: str = "utf-8",
                newline: str = "\n") -> Iterator[IO]:
    """Open a temporary file beside ``path`` for writing (``mode`` "w" or "wb"); when the
    ``with`` block ends normally it is flushed to disk and renamed over ``path``; on any
    exception (SIGTERM and SIGHUP included) it is removed and ``path`` is left as it was.
    A symlink is followed to its file; what is not a regular file is written straight
    (:func:`resolve_target`).  The new file's permissions follow the umask; ``keep_mode``
    copies the old file's instead (for files edited in place); ``newline=""`` writes line
    endings as given (text mode).  A failed write (a full disk) is an OutputError."""
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_open mode must be 'w' or 'wb', not {mode!r}")
    target = resolve_target(path, key=key)
    text = {} if "b" in mode else {"encoding": encoding, "newline": newline}
    if target.straight:
        try:
            fh = open(target.path, mode, **text)
        except OSError as err:
            raise OutputError(f"cannot write: {err.strerror}", file=str(target.given),
                              key=key) from None
        with _ending_signals_raise():
            try:
                with fh:
                    yield fh
                    fh.flush()
            except BipedError:
                raise
            except OSError as err:
                if err.errno not in _WRITE_ERRNOS:
                    raise
                raise _write_failed(err, target, key) from None
        return
    real = target.path
    tmp: str | None = None
    with _ending_signals_raise():
        try:
            try:
                fd, tmp = tempfile.mkstemp(prefix=f".{real.name}.", suffix=".tmp",
                                           dir=real.parent)
            except OSError as err:
                raise OutputError(f"cannot write here: {err.strerror}", file=str(target.given),
                                  key=key) from None
            os.fchmod(fd, new_file_mode())  # mkstemp makes it 0o600
            with os.fdopen(fd, mode, **text) as fh:
                yield fh
                fh.flush()
                os.fsync(fh.fileno())
            if keep_mode and real.exists():
                os.chmod(tmp, real.stat().st_mode & 0o7777)
            os.replace(tmp, real)
        except BaseException as err:
            if tmp is not None:
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(tmp)
            if isinstance(err, OSError) and not isinstance(err, BipedError) \
                    and err.errno in _WRITE_ERRNOS:
                raise _write_failed(err, target, key) from None
            raise
