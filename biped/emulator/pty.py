"""Serve an :class:`EmulatedChain` on a real pseudo-terminal.

Any program that opens the printed device (``/dev/pts/N``) with pyserial - the plain
Dynamixel SDK, ``biped play --port ...`` - talks to the emulated servos as to a U2D2.

The server reads what the client writes from the pty master, hands it to the bus, and
writes the answers back; with wire timing each answer byte is written only when it would
have arrived.  It honours the baud rate the client set on its end (read back with
``tcgetattr``): a client at the wrong baud rate gets no answers, as on a real bus.

What a pseudo-terminal cannot do that a USB adapter does: a client that flushes its output
(``tcflush(TCOFLUSH)``: pyserial's ``reset_output_buffer`` / ``flushOutput``) makes Linux
drop the bytes it wrote that the kernel has not yet moved to the master side, even when the
server is waiting in ``read`` (the move is done by a kernel worker, tens of microseconds to
milliseconds later under load); on a U2D2 those bytes are already on the wire.  The master
runs in packet mode (``TIOCPKT``), so such flushes are seen, counted
(:attr:`PtyServer.output_flushes`; two before the server reads count as one) and reported
once through ``note``.  A pty also has no
DTR/RTS lines: a client that toggles them gets an error from the kernel.
"""

from __future__ import annotations

import errno
import fcntl
import os
import select
import struct
import termios
import threading
import time
import tty
from collections import deque
from typing import Callable

from biped.emulator.engine.chain import EmulatedChain

__all__ = ["PtyServer", "serve_pty"]

_SPEEDS = {getattr(termios, name): int(name[1:]) for name in dir(termios)
           if name.startswith("B") and name[1:].isdigit()}

# Packet mode (Linux ioctl_tty(2)): every read starts with a control byte, 0 for data, else
# flags; TIOCPKT_FLUSHWRITE says the slave side flushed its output queue.
_TIOCPKT = getattr(termios, "TIOCPKT", None)
_TIOCPKT_DATA = 0x00
_TIOCPKT_FLUSHWRITE = 0x02

DELIVERY_STEP_S = 0.0002

FLUSH_NOTE = ("the client flushed its output (tcflush TCOFLUSH: pyserial reset_output_buffer"
              " or flushOutput); on a pseudo-terminal Linux drops what the client wrote that"
              " it has not yet passed on, so a packet written just before may be lost (a USB"
              " adapter would have sent it); see README, \"The emulated bus\"")


class PtyServer:
    """The serving loop; :meth:`serve` runs until :meth:`stop` (any thread) is called."""

    def __init__(self, bus: EmulatedChain, *, note: Callable[[str], None] | None = None) -> None:
        self.bus = bus
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)  # no echo, no line discipline until the client sets its own
        self.path = os.ttyname(self.slave)
        self.packet_mode = False
        if _TIOCPKT is not None:
            try:
                fcntl.ioctl(self.master, _TIOCPKT, struct.pack("i", 1))
                self.packet_mode = True
            except OSError:
                pass
        self.note = note
        self.output_flushes = 0  # TCOFLUSH by the client, seen through packet mode
        self.bytes_in = 0
        self._stop = threading.Event()
        self._wake_r, self._wake_w = os.pipe()
        self._out: deque[list] = deque()  # [chunk, bytes already written]
        self.closed = False
        self.serving = False

    def client_baudrate(self) -> int:
        """The baud rate the client set on its end, or the bus's if it cannot be told."""
        try:
            speed = termios.tcgetattr(self.slave)[5]
        except termios.error:
            return self.bus.baudrate
        return _SPEEDS.get(speed, self.bus.baudrate) or self.bus.baudrate

    def stop(self) -> None:
        self._stop.set()
        try:
            os.write(self._wake_w, b"x")
        except OSError:
            pass

    def _flush_arrived(self) -> float | None:
        """Write the answer bytes that have arrived; return when to write again: when the
        next byte arrives, but in steps of at least :data:`DELIVERY_STEP_S` (a client reads
        in milliseconds; waking for every 5 us byte at 2 Mbaud only costs CPU), and at the
        latest when the answer is complete."""
        now = self.bus.now()
        while self._out:
            entry = self._out[0]
            chunk, done = entry
            n = chunk.arrived(now)
            if n > done:
                os.write(self.master, chunk.data[done:n])
                entry[1] = n
            if entry[1] >= len(chunk.data):
                self._out.popleft()
                continue
            next_byte = chunk.t0 + (entry[1] + 1) * chunk.byte_time
            return min(chunk.t_end, max(next_byte, now + DELIVERY_STEP_S))
        return None

    def serve(self) -> None:
        self.serving = True
        try:
            while not self._stop.is_set():
                nxt = self._flush_arrived()
                timeout = 0.2 if nxt is None else max(0.0, nxt - self.bus.now())
                ready, _, _ = select.select([self.master, self._wake_r], [], [], timeout)
                if self._wake_r in ready:
                    break
                if self.master not in ready:
                    continue
                try:
                    data = os.read(self.master, 4096)
                except OSError as err:
                    if err.errno == errno.EIO:  # nobody has the slave open; keep serving
                        time.sleep(0.01)
                        continue
                    raise
                data = self._payload(data)
                if not data:
                    continue
                self.bytes_in += len(data)
                if self.bus.port_gone():
                    break  # "unplugged": close the device under the client
                for chunk in self.bus.transmit(data, baudrate=self.client_baudrate()):
                    self._out.append([chunk, 0])
        finally:
            self.close()

    def _payload(self, data: bytes) -> bytes:
        """The client's bytes of one read (packet mode: after the control byte)."""
        if not self.packet_mode or not data:
            return data
        if data[0] == _TIOCPKT_DATA:
            return data[1:]
        if data[0] & _TIOCPKT_FLUSHWRITE:
            self.output_flushes += 1
            if self.output_flushes == 1 and self.note is not None:
                self.note(FLUSH_NOTE)
        return b""  # a status byte alone (the client's input flushes are normal: the SDK)

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        for fd in (self.master, self.slave, self._wake_r, self._wake_w):
            try:
                os.close(fd)
            except OSError:
                pass


def serve_pty(bus: EmulatedChain, *, thread: bool = True,
              note: Callable[[str], None] | None = None) -> tuple[str, Callable[[], None]]:
    """Start serving ``bus`` on a new pseudo-terminal; return ``(device_path, stop)``.

    With ``thread=True`` (default) the loop runs in a daemon thread and ``stop()`` ends it
    and waits for it.  With ``thread=False`` nothing runs yet: call ``stop.server.serve()``
    yourself (the ``biped virtual-bus`` process does, in its main thread).  ``note`` is
    called once, with :data:`FLUSH_NOTE`, the first time the client flushes its output."""
    server = PtyServer(bus, note=note)
    worker: threading.Thread | None = None

    def stop() -> None:
        server.stop()
        if worker is not None and worker is not threading.current_thread():
            worker.join(timeout=5.0)
        if worker is None and not server.serving:
            server.close()

    stop.server = server  # type: ignore[attr-defined]
    if thread:
        worker = threading.Thread(target=server.serve, name=f"virtual-bus {server.path}",
                                  daemon=True)
        worker.start()
    return server.path, stop
