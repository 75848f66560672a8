"""``dynamixel_sdk.PortHandler`` s that talk to an :class:`EmulatedChain` in-process: the SDK's
own (:class:`EmulatedPortHandler`) and the one the bus uses, with the bus's honest timeouts
(:class:`TimedEmulatedPortHandler`)."""

from __future__ import annotations

import dynamixel_sdk

from biped.bus.port import TimedPortMixin
from biped.emulator.engine.chain import EmulatedChain
from biped.emulator.serial import EmulatedSerial

__all__ = ["EmulatedPortHandler", "TimedEmulatedPortHandler"]


class EmulatedPortHandler(dynamixel_sdk.PortHandler):
    """The SDK's own PortHandler, except that ``setupPort`` opens an :class:`EmulatedSerial`
    on ``bus`` instead of ``serial.Serial(port_name)``; every other line is the SDK's."""

    def __init__(self, bus: EmulatedChain, port_name: str = "emulated") -> None:
        super().__init__(port_name)
        self.bus = bus
        self.baudrate = bus.baudrate

    def setupPort(self, cflag_baud):  # noqa: N802 (the SDK's name)
        if self.is_open:
            self.closePort()
        self.ser = EmulatedSerial(self.bus, port=self.port_name, baudrate=self.baudrate,
                                  timeout=0)
        self.is_open = True
        self.ser.reset_input_buffer()
        self.tx_time_per_byte = (1000.0 / self.baudrate) * 10.0
        return True


class TimedEmulatedPortHandler(TimedPortMixin, EmulatedPortHandler):
    """The emulated port with the timing of :class:`~biped.bus.port.TimedPortMixin`: no USB
    latency in-process, the margin stays, so a silent servo costs about 2 ms."""

    def __init__(self, bus: EmulatedChain, port_name: str = "emulated") -> None:
        super().__init__(bus, port_name=port_name)
        self.latency_ms = 0.0
