"""Serve an :class:`EmulatedChain` on a real pseudo-terminal.

Any program that opens the printed device (``/dev/pts/N``) with pyserial - the plain
Dynamixel SDK, ``biped play --port ...`` - talks to the emulated servos as to a U2D2.

The server reads what the client writes from the pty master, hands it to the bus, and
writes the answers back; with wire timing each answer byte is written only when it would
have arrived.  It honours the baud rate the client set on its end (read back with
``tcgetattr``): a client at the wrong baud rate gets no answers, as on a real bus.
"""

from __future__ import annotations

import errno
import os
import select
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


class PtyServer:
    """The serving loop; :meth:`serve` runs until :meth:`stop` (any thread) is called."""

    def __init__(self, bus: EmulatedChain) -> None:
        self.bus = bus
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)  # no echo, no line discipline until the client sets its own
        self.path = os.ttyname(self.slave)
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
        """Write the answer bytes that have arrived; return when the next one arrives."""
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
            return chunk.t0 + (entry[1] + 1) * chunk.byte_time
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
                if not data:
                    continue
                if self.bus.port_gone():
                    break  # "unplugged": close the device under the client
                for chunk in self.bus.transmit(data, baudrate=self.client_baudrate()):
                    self._out.append([chunk, 0])
        finally:
            self.close()

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        for fd in (self.master, self.slave, self._wake_r, self._wake_w):
            try:
                os.close(fd)
            except OSError:
                pass


def serve_pty(bus: EmulatedChain, *, thread: bool = True
              ) -> tuple[str, Callable[[], None]]:
    """Start serving ``bus`` on a new pseudo-terminal; return ``(device_path, stop)``.

    With ``thread=True`` (default) the loop runs in a daemon thread and ``stop()`` ends it
    and waits for it.  With ``thread=False`` nothing runs yet: call ``stop.server.serve()``
    yourself (the ``biped virtual-bus`` process does, in its main thread)."""
    server = PtyServer(bus)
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
