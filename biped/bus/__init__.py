"""The Dynamixel servo bus.

- :class:`DynamixelBus`: scan, check against the config, prepare, torque, one sync write of
  goals and one read of positions per frame, status reads, reboot; typed errors; ``stats``.
- :func:`open_bus`: a bus for a :class:`~biped.servo.config.RobotConfig` on a given port
  (:mod:`biped.backends` chooses which: a serial device or the emulated robot).
- :mod:`biped.bus.port`: the :class:`Port` the bus drives; the exclusive serial port with
  timeouts from the baud rate, USB ``latency_timer`` check.  :mod:`biped.bus.errors`: SDK
  results -> exceptions.  :mod:`biped.bus.probe`: when nothing answers, which protocol and
  baud rate do.
"""

from __future__ import annotations

import os

from biped.bus.dynamixel import BusStats, DynamixelBus, ScanResult, position_limits, velocity_value
from biped.bus.port import Port, SerialPortHandler, TimedPortMixin, read_latency_timer

__all__ = [
    "BusStats",
    "Port",
    "DynamixelBus",
    "ScanResult",
    "SerialPortHandler",
    "TimedPortMixin",
    "open_bus",
    "port_name",
    "position_limits",
    "read_latency_timer",
    "velocity_value",
]


#: the environment variable naming the serial device (below --port, above the config)
PORT_ENV = "BIPED_PORT"


def port_name(port: str | None, config) -> str:
    """The serial device to open: ``port`` (the command line) > ``$BIPED_PORT`` > the
    config's ``bus.port``; one rule for every command that opens the bus."""
    return port or os.environ.get(PORT_ENV) or config.bus.port


def open_bus(config, port: "Port | str | None" = None, *, hold: bool = False,
             retries: int = 2) -> DynamixelBus:
    """A :class:`DynamixelBus` for ``config`` (a RobotConfig) on ``port``: a :class:`Port`
    (which backend is the caller's choice, see :mod:`biped.backends`), or a device name,
    or None for :func:`port_name`'s rule; a device is opened exclusively at the config's baud
    rate, and a busy or missing one raises PortError."""
    if port is None or isinstance(port, str):
        port = SerialPortHandler(port_name(port, config))
    return DynamixelBus(port, protocol=config.bus.protocol, baudrate=config.bus.baudrate,
                        servos=config.servos, hold=hold, retries=retries,
                        imu=getattr(config, "imu", None))
