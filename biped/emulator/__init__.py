"""Emulated Dynamixel servos at the byte level, for tests and rehearsals without a robot.

- :class:`EmulatedServo`: a register file from :mod:`biped.servo.models` plus a motion model.
- :class:`EmulatedChain`: the chain of servos answering Protocol 1.0 or 2.0 packets.
- :class:`EmulatedSerial`: an in-process ``serial.Serial`` stand-in (no threads).
- :class:`EmulatedPortHandler`: a ``dynamixel_sdk.PortHandler`` on an EmulatedSerial.
- :class:`Faults`: seeded fault injection.
- :func:`serve_pty`: the same bus on a real pseudo-terminal (``biped virtual-bus``).
"""

from biped.emulator.engine.chain import Chunk, EmulatedChain
from biped.emulator.opencr import EmulatedOpenCR
from biped.emulator.faults import Faults
from biped.emulator.sdk_port import EmulatedPortHandler, TimedEmulatedPortHandler
from biped.emulator.serial import EmulatedSerial
from biped.emulator.servo import HARDWARE_KINDS, EmulatedServo


def serve_pty(bus, **kw):
    """Serve ``bus`` on a new pseudo-terminal; returns ``(device_path, stop)``.
    See :func:`biped.emulator.pty.serve_pty`."""
    from biped.emulator.pty import serve_pty as _serve

    return _serve(bus, **kw)


__all__ = [
    "Chunk",
    "EmulatedChain",
    "EmulatedOpenCR",
    "EmulatedPortHandler",
    "EmulatedSerial",
    "EmulatedServo",
    "Faults",
    "HARDWARE_KINDS",
    "TimedEmulatedPortHandler",
    "serve_pty",
]
