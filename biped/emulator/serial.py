"""An in-process stand-in for ``serial.Serial`` wired to an :class:`EmulatedChain`.

No threads: the answers to a write are computed during the write; with wire timing they are
held back and ``in_waiting`` / ``read`` give only the bytes that would have arrived by now.
"""

from __future__ import annotations

import errno
from collections import deque

import serial

from biped.emulator.engine.chain import Chunk, EmulatedChain

try:
    from termios import error as _FlushError  # what pyserial's tcflush raises on a lost device
except ImportError:  # not POSIX: pyserial reports it as a SerialException there
    _FlushError = serial.SerialException  # type: ignore[assignment,misc]

__all__ = ["EmulatedSerial"]

_UNPLUGGED_READ = ("device reports readiness to read but returned no data "
                   "(device disconnected or multiple access on port?)")


class EmulatedSerial:
    """The part of ``serial.Serial`` the Dynamixel SDK and :mod:`biped.bus` use:
    ``read``, ``write``, ``in_waiting``, ``reset_input_buffer``, ``reset_output_buffer``,
    ``flush``, ``close``, ``open``, ``is_open``, ``baudrate``, ``timeout``, ``port``.

    ``timeout`` as in pyserial: 0 = return what is there, None = wait for ``size`` bytes,
    t > 0 = wait at most t seconds (only meaningful with wire timing; without it everything
    the servos will ever send for the last write is already there)."""

    def __init__(self, bus: EmulatedChain, *, port: str = "emulated", baudrate: int | None = None,
                 timeout: float | None = 0, write_timeout: float | None = None,
                 **_ignored) -> None:
        self.bus = bus
        self.port = port
        self.name = port
        self._baudrate = int(baudrate or bus.baudrate)
        self.timeout = timeout
        self.write_timeout = write_timeout
        self.is_open = True
        self._rx: deque[list] = deque()  # [chunk, bytes already taken]
        self.bytes_written = 0
        self.bytes_read = 0

    # --- settings ------------------------------------------------------------------------

    @property
    def baudrate(self) -> int:
        return self._baudrate

    @baudrate.setter
    def baudrate(self, value: int) -> None:
        self._baudrate = int(value)

    def open(self) -> None:
        self.is_open = True

    def close(self) -> None:
        self.is_open = False
        self._rx.clear()

    def __enter__(self) -> "EmulatedSerial":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _check(self) -> None:
        if not self.is_open:
            raise serial.PortNotOpenError()

    # --- data ----------------------------------------------------------------------------

    def write(self, data) -> int:
        self._check()
        if self.bus.port_gone():
            raise serial.SerialException(f"write failed: [Errno {errno.EIO}] Input/output error")
        data = bytes(data)
        chunks = self.bus.transmit(data, baudrate=self._baudrate)
        for chunk in chunks:
            self._rx.append([chunk, 0])
        self.bytes_written += len(data)
        return len(data)

    def _available(self, now: float) -> int:
        total = 0
        for chunk, taken in self._rx:
            arrived = chunk.arrived(now)
            total += arrived - taken
            if arrived < len(chunk.data):
                break  # later chunks start after this one ends
        return total

    @property
    def in_waiting(self) -> int:
        self._check()
        if self.bus.vanished:
            raise OSError(errno.EIO, "Input/output error")
        return self._available(self.bus.now())

    def _take(self, size: int, now: float) -> bytes:
        out = bytearray()
        while self._rx and len(out) < size:
            entry = self._rx[0]
            chunk, taken = entry
            arrived = chunk.arrived(now)
            n = min(arrived - taken, size - len(out))
            if n > 0:
                out += chunk.data[taken:taken + n]
                entry[1] = taken + n
            if entry[1] >= len(chunk.data):
                self._rx.popleft()
                continue
            break
        return bytes(out)

    def read(self, size: int = 1) -> bytes:
        self._check()
        if self.bus.vanished:
            raise serial.SerialException(_UNPLUGGED_READ)
        now = self.bus.now()
        out = self._take(size, now)
        if len(out) >= size or self.timeout == 0 or not self.bus.wire_timing:
            self.bytes_read += len(out)
            return out
        deadline = None if self.timeout is None else now + self.timeout
        while len(out) < size and self._rx:
            wait = self._next_arrival() - self.bus.now()
            if deadline is not None:
                wait = min(wait, deadline - self.bus.now())
                if wait <= 0 and self.bus.now() >= deadline:
                    break
            if wait > 0:
                self.bus.sleep(wait)
            out += self._take(size - len(out), self.bus.now())
        self.bytes_read += len(out)
        return out

    def _next_arrival(self) -> float:
        chunk, taken = self._rx[0]
        return chunk.t0 + (taken + 1) * chunk.byte_time

    def reset_input_buffer(self) -> None:
        """Drop what has arrived; bytes still on the wire will come in later.

        On a vanished port this fails as pyserial's does on POSIX: ``termios.tcflush``
        raises ``termios.error``, which is not an OSError (the SDK calls this before every
        instruction packet, so that is where an unplugged adapter shows first)."""
        self._check()
        if self.bus.port_gone():
            raise _FlushError(errno.EIO, "Input/output error")
        now = self.bus.now()
        while self._rx:
            entry = self._rx[0]
            chunk = entry[0]
            arrived = chunk.arrived(now)
            if arrived >= len(chunk.data):
                self._rx.popleft()
                continue
            entry[1] = max(entry[1], arrived)
            break

    flushInput = reset_input_buffer

    def reset_output_buffer(self) -> None:
        self._check()

    def flush(self) -> None:
        """Wait until the written bytes are on the wire (wire timing only)."""
        self._check()
        if self.bus.wire_timing:
            wait = self.bus.tx_end - self.bus.now()
            if wait > 0:
                self.bus.sleep(wait)

    def fileno(self) -> int:
        raise OSError(errno.ENOTSUP, "an emulated serial port has no file descriptor")

    def __repr__(self) -> str:
        return f"EmulatedSerial(port={self.port!r}, baudrate={self._baudrate}, open={self.is_open})"


__all__ += ["Chunk"]
