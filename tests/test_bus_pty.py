"""DynamixelBus through a real serial device: the emulated robot on a pseudo-terminal."""

from __future__ import annotations

import numpy as np
import pytest

from biped.bus import SerialPortHandler, open_bus, position_limits
from biped.emulator import EmulatedChain, serve_pty
from biped.errors import PortError
from biped.servo.config import load_config

OP3 = load_config()

pytestmark = pytest.mark.pty


@pytest.fixture
def pty_bus():
    emu = EmulatedChain.from_config(OP3)
    path, stop = serve_pty(emu)
    yield path, emu
    stop()


def test_bus_over_a_pseudo_terminal(pty_bus):
    path, emu = pty_bus
    # the server is a thread of this process: on a busy machine it can be held past the
    # pty's margin several times running, so the bus asks again more often than on a robot
    with open_bus(OP3, path, retries=8) as bus:
        assert isinstance(bus.port, SerialPortHandler) and bus.port.latency_ms == 0.0
        bus.check()
        bus.prepare()
        bus.set_torque(True)
        goals = np.array([int(np.mean(position_limits(s))) for s in OP3.servos])
        bus.write_goals(goals)
        got = bus.read_positions()
        assert got.shape == (len(OP3.servos),)
        assert all(emu.servo(s.id).history[-1][1] == g for s, g in zip(OP3.servos, goals))
        with pytest.raises(PortError, match="in use by another process"):
            open_bus(OP3, path)
    assert not any(emu.servo(s.id).torque for s in OP3.servos)
