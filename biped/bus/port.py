"""Serial ports for the Dynamixel SDK with honest timeouts and an exclusive lock.

The SDK's ``PortHandler`` waits ``wire time + 2 x 16 ms + 2 ms`` for every reply because it
assumes the FTDI adapter's default 16 ms latency timer, so a servo that does not answer costs
34 ms.  :class:`TimedPortMixin` replaces that with the wire time of the request and the reply at
the real baud rate, the servos' return delay, the adapter's measured latency and a small
margin.  It also turns a port that fails under the SDK (adapter unplugged) into a recorded
:class:`~biped.errors.PortError` instead of an exception from deep inside the SDK, which would
leave the SDK's ``is_using`` flag stuck.

:class:`SerialPortHandler` opens the device exclusively (pyserial ``exclusive=True``, an
``flock``), so a second process on the same port gets a clear :class:`PortError`.
"""

from __future__ import annotations

import errno
import logging
import os
import re
import stat
import time
from pathlib import Path
from typing import Protocol

import serial
from dynamixel_sdk import PortHandler

try:
    from termios import error as _TermiosError  # tcflush / tcsetattr on an unplugged device
except ImportError:  # not POSIX
    class _TermiosError(Exception):  # type: ignore[no-redef]
        pass

from biped.errors import PortError

log = logging.getLogger("biped.bus")

#: what pyserial raises when the device went away under it: SerialException from read and
#: write, OSError from ``in_waiting`` (ioctl), termios.error (not an OSError) from
#: ``reset_input_buffer`` (tcflush) and settings; TypeError from ``read`` on a closed fd
PORT_FAILURES: tuple[type[BaseException], ...] = (OSError, serial.SerialException, _TermiosError)

SYSFS_ROOT = "/sys"
DEFAULT_MARGIN_MS = 2.0
UNKNOWN_LATENCY_MS = 16.0  # what an FTDI adapter does when nobody changed it
DEFAULT_RETURN_DELAY_MS = 0.5  # factory return delay time: 250 x 2 us
PTY_MARGIN_MS = 10.0  # a pseudo-terminal's server (biped virtual-bus) is a scheduled process
#: how long one read may wait for the bytes it asks for (see TimedPortMixin.set_read_wait)
DEFAULT_READ_WAIT_S = 0.002


def byte_time_ms(baudrate: int) -> float:
    """Time one byte takes on the wire: 10 bits (start, 8 data, stop) at ``baudrate``."""
    return 10_000.0 / baudrate


def packet_timeout_ms(
    baudrate: int,
    n_bytes: int,
    *,
    latency_ms: float = 0.0,
    margin_ms: float = DEFAULT_MARGIN_MS,
    reply_delay_ms: float = 0.0,
    replies: int = 1,
) -> float:
    """How long to wait for ``replies`` status packets totalling ``n_bytes`` with the request.

    ``n_bytes`` counts every reply byte (and any instruction bytes still to be sent).  Each reply adds the servo's return delay; the adapter's
    latency timer holds received bytes once; ``margin_ms`` covers USB frames and scheduling.
    """
    return (
        n_bytes * byte_time_ms(baudrate)
        + max(0, replies) * reply_delay_ms
        + latency_ms
        + margin_ms
    )


class Port(Protocol):
    """What the bus needs of a port: the SDK's ``PortHandler`` calls it makes, and the timing
    that :class:`TimedPortMixin` adds.  Every backend's port is one of these (a serial device,
    the emulated servos); the bus never asks which."""

    is_open: bool
    is_using: bool
    baudrate: int
    latency_ms: float
    margin_ms: float
    reply_delay_ms: float
    replies: int
    port_error: PortError | None

    def openPort(self) -> bool: ...  # noqa: N802, E704 (the SDK's names)
    def closePort(self) -> None: ...  # noqa: N802, E704
    def setBaudRate(self, baudrate: int) -> bool: ...  # noqa: N802, E704
    def getPortName(self) -> str: ...  # noqa: N802, E704
    def getBytesAvailable(self) -> int: ...  # noqa: N802, E704
    def readPort(self, length: int) -> bytes: ...  # noqa: N802, E704
    def set_read_wait(self, seconds: float) -> None: ...  # noqa: E704
    def setPacketTimeout(self, packet_length: int) -> None: ...  # noqa: N802, E704


# --- what kind of device ------------------------------------------------------------------

#: Linux's major device numbers of UNIX 98 pseudo-terminal slaves (/dev/pts/N)
_PTY_SLAVE_MAJORS = range(136, 144)


def is_pseudo_terminal(port_name: str) -> bool:
    """Whether ``port_name`` (or the device a link of that name points to) is a
    pseudo-terminal: a program on this machine (``biped virtual-bus``), not an adapter."""
    try:
        real = os.path.realpath(port_name)
        st = os.stat(real)
    except (OSError, ValueError):
        return False
    if real.startswith("/dev/pts/"):
        return True
    return stat.S_ISCHR(st.st_mode) and os.major(st.st_rdev) in _PTY_SLAVE_MAJORS


# --- USB adapter latency timer (Linux) ---------------------------------------------------


def usb_serial_name(port_name: str) -> str | None:
    """``ttyUSB0`` for ``/dev/ttyUSB0`` or a ``/dev/serial/by-id/...`` link to it, else None."""
    try:
        real = os.path.realpath(port_name)
    except (OSError, ValueError):
        return None
    name = os.path.basename(real)
    return name if name.startswith("ttyUSB") else None


def latency_timer_path(port_name: str, sysfs_root: str | os.PathLike[str] = SYSFS_ROOT) -> Path | None:
    """The sysfs file holding the adapter's latency timer, or None for a non-USB-serial port."""
    name = usb_serial_name(port_name)
    if name is None:
        return None
    return Path(sysfs_root) / "bus" / "usb-serial" / "devices" / name / "latency_timer"


def read_latency_timer(port_name: str, sysfs_root: str | os.PathLike[str] = SYSFS_ROOT) -> int | None:
    """The adapter's latency timer in ms (Linux usb-serial), or None when it cannot be read."""
    path = latency_timer_path(port_name, sysfs_root)
    if path is None:
        return None
    try:
        return int(path.read_text().strip())
    except (OSError, ValueError):
        return None


def latency_fix_command(port_name: str, sysfs_root: str | os.PathLike[str] = SYSFS_ROOT) -> str:
    """The shell command that sets the adapter's latency timer to 1 ms."""
    path = latency_timer_path(port_name, sysfs_root)
    return f"echo 1 | sudo tee {path}"


def latency_warning(port_name: str, latency_ms: int, sysfs_root: str | os.PathLike[str] = SYSFS_ROOT) -> str | None:
    """The warning for a latency timer above 1 ms (None when it is fine)."""
    if latency_ms <= 1:
        return None
    return (
        f"the USB adapter of {port_name} holds received bytes for {latency_ms} ms (latency_timer); "
        f"every read waits that long. Set it to 1 ms with: {latency_fix_command(port_name, sysfs_root)}"
    )


def is_pseudo_terminal(port_name: str) -> bool:
    """True for /dev/pts/N (what ``biped virtual-bus`` serves): no USB latency there."""
    try:
        real = os.path.realpath(port_name)
    except (OSError, ValueError):
        return False
    return real.startswith("/dev/pts/") or os.path.basename(real).startswith("ttys")


# --- port handlers -----------------------------------------------------------------------


class TimedPortMixin:
    """Mix into a ``dynamixel_sdk.PortHandler`` (before it in the bases).

    The bus sets ``reply_delay_ms`` (return delay time of the servos) and ``replies``
    (status packets expected for the next transaction); ``latency_ms`` and ``margin_ms``
    describe the adapter.  ``port_error`` holds the first failure of the underlying port.

    Reads wait for their bytes (``read_wait_s``, see :meth:`set_read_wait`) instead of
    the SDK's busy polling; whoever opens the port (``setupPort``) applies it.
    """

    latency_ms: float = 0.0
    margin_ms: float = DEFAULT_MARGIN_MS
    reply_delay_ms: float = DEFAULT_RETURN_DELAY_MS
    replies: int = 1
    last_tx_bytes: int = 0
    _grace_used: bool = False
    wire_free_at: float = 0.0  # getCurrentTime() when the last byte written is on the wire
    tx_bytes: int = 0  # every byte written and read, for wire-time figures
    rx_bytes: int = 0
    port_error: PortError | None = None
    trace: list[bytes] | None = None  # set to a list to record every packet written
    read_wait_s: float = DEFAULT_READ_WAIT_S
    ser = None  # the serial device (the SDK's PortHandler opens it in setupPort)

    def set_read_wait(self, seconds: float) -> None:
        """Let each read wait up to ``seconds`` for the bytes asked for (0: the SDK's polling).

        The SDK opens the port with ``timeout=0`` and polls ``read`` in a loop until a reply
        is complete, burning a core for the whole wire time of every read.  With a small
        timeout the read itself waits (``select`` in pyserial, a sleep in the emulator) and
        returns as soon as the bytes are there; the SDK checks its packet timeout between
        reads as before, so a missing reply is noticed at most ``seconds`` later.
        """
        self.read_wait_s = max(0.0, float(seconds))
        if self.ser is not None:
            self.ser.timeout = self.read_wait_s

    def setupPort(self, cflag_baud):  # noqa: N802 (SDK name)
        ok = super().setupPort(cflag_baud)  # type: ignore[misc]
        self.set_read_wait(self.read_wait_s)
        return ok

    def getCurrentTime(self) -> float:  # noqa: N802 (SDK name); monotonic, in ms
        return time.monotonic() * 1000.0

    def setPacketTimeout(self, packet_length: int) -> None:  # noqa: N802
        now = self.getCurrentTime()
        self.packet_start_time = now
        self._grace_used = False
        # bytes written earlier (a sync write just before, the request itself) may still be
        # on their way out: the reply cannot start before the wire is free
        pending_ms = max(0.0, self.wire_free_at - now)
        self.packet_timeout = pending_ms + packet_timeout_ms(
            self.baudrate,
            packet_length,
            latency_ms=self.latency_ms,
            margin_ms=self.margin_ms,
            reply_delay_ms=self.reply_delay_ms,
            replies=self.replies,
        )

    def isPacketTimeout(self) -> bool:  # noqa: N802
        # The SDK reads, then checks the clock: a process descheduled between the two finds
        # its time up although the reply has arrived meanwhile.  Once per packet, look again.
        if self.getTimeSinceStart() > self.packet_timeout:
            if not self._grace_used and self.port_error is None and self.getBytesAvailable() > 0:
                self._grace_used = True
                return False
            self.packet_timeout = 0
            return True
        return False

    def _lost(self, err: BaseException) -> None:
        if self.port_error is None:
            self.port_error = PortError(f"port {self.port_name} failed: {err}")

    def writePort(self, packet):  # noqa: N802
        self.last_tx_bytes = len(packet)
        now = self.getCurrentTime()
        self.wire_free_at = max(now, self.wire_free_at) + len(packet) * byte_time_ms(self.baudrate)
        if self.trace is not None:
            self.trace.append(bytes(packet))
        if self.port_error is not None:
            return 0
        try:
            n = super().writePort(packet)  # type: ignore[misc]
            self.tx_bytes += n or 0
            return n
        except PORT_FAILURES as err:
            self._lost(err)
            return 0  # the SDK answers COMM_TX_FAIL and releases the port

    def readPort(self, length):  # noqa: N802
        if self.port_error is not None:
            return b""
        try:
            data = super().readPort(length)  # type: ignore[misc]
            self.rx_bytes += len(data)
            return data
        except (*PORT_FAILURES, TypeError) as err:
            self._lost(err)
            return b""

    def getBytesAvailable(self):  # noqa: N802
        try:
            return super().getBytesAvailable()  # type: ignore[misc]
        except PORT_FAILURES as err:
            self._lost(err)
            return 0

    def clearPort(self) -> None:  # noqa: N802
        if self.port_error is not None:
            return
        try:
            super().clearPort()  # type: ignore[misc]
        except PORT_FAILURES as err:
            self._lost(err)

    def closePort(self) -> None:  # noqa: N802
        try:
            if self.ser is not None:
                super().closePort()  # type: ignore[misc]
        except PORT_FAILURES:
            pass
        self.is_open = False


class SerialPortHandler(TimedPortMixin, PortHandler):
    """A real serial device (or pseudo-terminal), opened exclusively.

    ``sysfs_root`` is where the USB adapter's latency timer is looked up (tests pass a fake
    tree).  When the timer is above 1 ms a warning with the fixing command is logged and kept
    in ``latency_warning``; the timeouts use the measured value either way.
    """

    def __init__(self, port_name: str, *, sysfs_root: str | os.PathLike[str] = SYSFS_ROOT,
                 margin_ms: float = DEFAULT_MARGIN_MS) -> None:
        super().__init__(port_name)
        self.sysfs_root = sysfs_root
        self.margin_ms = margin_ms
        self.latency_warning: str | None = None
        measured = read_latency_timer(port_name, sysfs_root)
        if measured is not None:
            self.latency_ms = float(measured)
            self.latency_warning = latency_warning(port_name, measured, sysfs_root)
            if self.latency_warning:
                log.warning("%s", self.latency_warning)
        elif is_pseudo_terminal(port_name):
            # no USB, but the other end is a process that must be scheduled to answer
            self.latency_ms = 0.0
            self.margin_ms = max(margin_ms, PTY_MARGIN_MS)
        else:
            self.latency_ms = UNKNOWN_LATENCY_MS

    def setupPort(self, cflag_baud):  # noqa: N802
        if self.is_open:
            self.closePort()
        try:
            self.ser = serial.Serial(
                port=self.port_name,
                baudrate=self.baudrate,
                bytesize=serial.EIGHTBITS,
                timeout=self.read_wait_s,
                exclusive=True,
            )
        except (OSError, serial.SerialException, ValueError) as err:
            text = str(err)
            if "exclusive" in text.lower() or "lock" in text.lower():
                raise PortError(
                    f"port {self.port_name} is in use by another process (it is opened exclusively); "
                    "stop the other program first"
                ) from None
            raise PortError(f"cannot open port {self.port_name}: {_open_failure(err)}") from None
        self.is_open = True
        self.port_error = None
        self.ser.reset_input_buffer()
        self.tx_time_per_byte = (1000.0 / self.baudrate) * 10.0
        return True


_OPEN_HINTS = {
    errno.ENOENT: "no such device; is the adapter plugged in? (ls /dev/serial/by-id)",
    errno.EACCES: "permission denied; add yourself to the dialout group (then log in again)",
    errno.EISDIR: "a directory, not a serial device",
    errno.ENOTTY: "not a serial device",
    errno.ENXIO: "no such device or address",
}


def _open_failure(err: BaseException) -> str:
    """Why a serial device did not open, said once (pyserial nests the errno text twice)."""
    code = getattr(err, "errno", None)
    if code is None:  # "Could not configure port: (25, 'Inappropriate ioctl for device')"
        found = re.search(r"\((\d+), '", str(err))
        code = int(found.group(1)) if found else None
    if isinstance(code, int):
        return _OPEN_HINTS.get(code, os.strerror(code))
    return str(err)
