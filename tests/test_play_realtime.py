"""Real-time priority only toward a serial adapter; a wait that yields otherwise, so an
emulated bus on the same machine (a pseudo-terminal, the tests) is not starved."""

from __future__ import annotations

import io
import os
import time
from types import SimpleNamespace

import pytest

from biped.bus.port import is_pseudo_terminal
from biped.emulator import EmulatedChain, serve_pty
from biped.play.clock import RealClock, VirtualClock
from biped.play.session import PlayRequest, play, robot_part, wants_realtime


@pytest.fixture
def pty_slave():
    master, slave = os.openpty()
    try:
        yield os.ttyname(slave)
    finally:
        os.close(master)
        os.close(slave)


def test_a_pseudo_terminal_is_told_from_other_devices(pty_slave, tmp_path):
    assert is_pseudo_terminal(pty_slave)
    link = tmp_path / "ttyLINK"
    link.symlink_to(pty_slave)  # e.g. a udev or socat link
    assert is_pseudo_terminal(str(link))
    regular = tmp_path / "f"
    regular.write_text("x")
    for other in ("/dev/null", str(regular), str(tmp_path / "absent"), "emulated"):
        assert not is_pseudo_terminal(other), other


def test_real_time_is_asked_only_toward_a_serial_adapter(pty_slave):
    adapter = SimpleNamespace(port_name="/dev/ttyUSB0")  # what the bus says it opened
    pty = SimpleNamespace(port_name=pty_slave)
    real = RealClock()

    def wants(clock=real, bus=adapter, emulated=False, **options) -> bool:
        return wants_realtime(robot_part(PlayRequest(**options)), clock, bus, emulated=emulated)

    assert wants(port="/dev/ttyUSB0")
    assert not wants(port="/dev/ttyUSB0", realtime=False)
    assert not wants(bus=pty, port=pty_slave)
    assert not wants(dry_run=True)
    assert not wants(sim=True)
    assert not wants(emulated=True)
    assert not wants(clock=VirtualClock(), port="/dev/ttyUSB0")


@pytest.mark.parametrize("yielding", [True, False])
def test_the_wait_returns_at_not_before_the_deadline(yielding):
    clock = RealClock(yielding=yielding)
    for ahead in (0.0, 0.0003, 0.002, -0.001):
        deadline = time.monotonic() + ahead
        clock.sleep_until(deadline)
        assert time.monotonic() >= deadline


@pytest.mark.realtime
@pytest.mark.pty
@pytest.mark.skipif(not hasattr(os, "sched_getscheduler"), reason="Linux scheduling policies")
def test_a_walk_toward_a_pseudo_terminal_runs_at_normal_priority_with_a_yielding_wait(config):
    """Even as root (CI), where SCHED_FIFO is permitted: the emulated servos' server
    shares the machine.  The walk itself is as ever: it ends, torque off."""
    emu = EmulatedChain.from_config(config, wire_timing=True)
    path, stop = serve_pty(emu)
    seen = []

    def hook(player, stage, index):  # noqa: ARG001
        seen.append((os.sched_getscheduler(0), player.loop.clock.yielding))

    try:
        out = io.StringIO()
        result = play(PlayRequest(port=path, mood="normal", gait="paper", speed=1.0,
                                  duration_s=0.3), out=out, err=io.StringIO(), on_frame=hook)
    finally:
        stop()
    assert result.error is None, result.error
    assert seen and set(seen) == {(os.SCHED_OTHER, True)}
    assert "torque: off" in out.getvalue()
