"""Which servos a command talks to, chosen by name: the composition root of the bus.

The bus (:mod:`biped.bus`) drives whatever port it is handed and knows no backend; the
commands and the play session choose one here (python-can's ``interface=`` idea):

- :attr:`Backend.SERIAL`: a real serial device (a U2D2, or a pseudo-terminal of
  ``biped virtual-bus``), opened exclusively;
- :attr:`Backend.EMULATED`: the config's robot as emulated servos, in-process;
- :attr:`Backend.SIM`: the same emulated servos whose shafts are a simulated robot's joints
  (MuJoCo, extra ``sim``; :class:`biped.sim.robot.SimRobot`).
"""

from __future__ import annotations

import enum
from typing import Callable

from biped.bus import DynamixelBus, Port, SerialPortHandler, port_name

__all__ = ["Backend", "backend_for", "open_port", "open_robot_bus"]


class Backend(enum.Enum):
    SERIAL = "serial"
    EMULATED = "emulated"
    SIM = "sim"


def backend_for(*, dry_run: bool, sim: bool = False) -> Backend:
    """The backend the robot options ask for (``--port DEVICE``, ``--dry-run`` or ``--sim``):
    the one rule every command and the play session follow."""
    if sim:
        return Backend.SIM
    return Backend.EMULATED if dry_run else Backend.SERIAL


def open_port(config, backend: Backend, *, device: str | None = None, chain=None,
              wire_timing: bool = False, clock: Callable[[], float] | None = None) -> Port:
    """A port for ``config``'s robot on ``backend``.

    SERIAL: ``device`` (the command line) > ``$BIPED_PORT`` > the config's ``bus.port``.
    EMULATED: ``chain`` (an :class:`biped.emulator.EmulatedChain`) when given, else the
    config's servos standing at their rest pose; ``wire_timing`` makes its bytes take their
    time on the wire, ``clock`` is the time it runs on (default: monotonic).
    SIM: ``chain`` (a :class:`biped.sim.robot.SimRobot`'s ``chain``) when given, else the
    config's robot simulated, standing on the floor in its rest pose.
    """
    if backend is Backend.SERIAL:
        return SerialPortHandler(port_name(device, config))
    from biped.emulator import EmulatedChain, TimedEmulatedPortHandler

    if chain is None and backend is Backend.SIM:
        import time

        from biped.sim.robot import SimRobot

        chain = SimRobot.from_config(config, clock=clock or time.monotonic,
                                     wire_timing=wire_timing).chain
    if chain is None:
        kw = {} if clock is None else {"clock": clock}
        chain = EmulatedChain.from_config(config, wire_timing=wire_timing, **kw)
    return TimedEmulatedPortHandler(chain, port_name=device or backend.value)


def open_robot_bus(config, backend: Backend, *, hold: bool = False, retries: int = 2,
                   **port_options) -> DynamixelBus:
    """:func:`open_port` handed to a :class:`DynamixelBus` for ``config``'s servos."""
    from biped.bus import open_bus

    return open_bus(config, open_port(config, backend, **port_options), hold=hold,
                    retries=retries)
