"""Dynamixel programs nobody here wrote, against the emulated robot on a pseudo-terminal:
pypot (``DxlIO``), pyax12, pyservos and plain pyserial.  A client that is not installed is
skipped with the reason (``pip install -e .[clients]``); the SDK's own tests are elsewhere.
"""

from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import serial

from biped.emulator import EmulatedChain, serve_pty
from biped.protocol.packets import BROADCAST_ID, Instruction, build_instruction
from biped.servo.config import load_config

ROOT = Path(__file__).resolve().parents[1]
AX_CONFIG = ROOT / "config" / "examples" / "bioloid-ax12.yaml"
FRAME_S = 0.008  # a 125 Hz walk


@pytest.fixture()
def ax_robot():
    """The 18 AX-12A of the Bioloid config on a pty, wire timing on, as virtual-bus runs."""
    chain = EmulatedChain.from_config(load_config(AX_CONFIG), wire_timing=True)
    notes: list[str] = []
    path, stop = serve_pty(chain, note=notes.append)
    try:
        yield chain, path, stop.server, notes
    finally:
        stop()


def _goals(chain, sid):
    return [g for _, g in chain.servo(sid).history]


# --- pypot ---------------------------------------------------------------------------------


def test_pypot_scans_reads_and_walks_without_losing_a_goal(ax_robot):
    dynamixel = pytest.importorskip(
        "pypot.dynamixel", reason="pypot is not installed (pip install --no-deps pypot scipy)")
    chain, path, server, notes = ax_robot
    dxl = dynamixel.DxlIO(path, baudrate=1_000_000)
    try:
        ids = dxl.scan(range(1, 25))
        assert ids == list(range(1, 19))
        assert dxl.get_model(ids) == ("AX-12",) * 18
        rest = dxl.get_present_position(ids)  # degrees from the centre, 0.29 deg steps
        for sid, deg in zip(ids, rest):
            assert deg == pytest.approx((chain.servo(sid).present_position - 512) * 300 / 1023,
                                        abs=0.3)
        dxl.enable_torque(ids)
        before = {sid: len(chain.servo(sid).history) for sid in ids}
        frames = 125  # a second of walking: one sync write of 18 goals per frame
        for k in range(frames):
            dxl.set_goal_position({sid: -20.0 + 40.0 * k / frames for sid in ids})
            time.sleep(FRAME_S)
        time.sleep(0.05)
        for sid in ids:
            got = _goals(chain, sid)[before[sid]:]
            assert len(got) == frames, sid  # nothing lost
            assert got == sorted(got)  # in order
        assert dxl.get_goal_position([1])[0] == pytest.approx(20.0 - 40.0 / frames, abs=0.3)
    finally:
        dxl.close()
    # pypot flushes its output before every packet: the server saw it and said so once
    assert server.output_flushes > frames // 2 and len(notes) == 1


# --- pyax12 --------------------------------------------------------------------------------


def test_pyax12_scans_reads_and_moves(ax_robot):
    connection = pytest.importorskip("pyax12.connection",
                                     reason="pyax12 is not installed (pip install pyax12)")
    chain, path, server, notes = ax_robot
    conn = connection.Connection(port=path, baudrate=1_000_000, timeout=0.1,
                                 waiting_time=0.02)  # its default
    try:
        assert list(conn.scan(bytes(range(1, 22)))) == list(range(1, 19))
        assert conn.get_model_number(3) == 12
        assert conn.get_present_position(3) == chain.servo(3).present_position
        conn.write_data(3, 24, bytes((1,)))  # torque on
        conn.goto(3, 600, speed=300)
        time.sleep(0.4)
        assert conn.get_present_position(3) == 600
    finally:
        conn.close()


# --- pyservos and what a pseudo-terminal cannot do -----------------------------------------


def test_a_pty_has_no_dtr_or_rts_lines(ax_robot):
    """A U2D2 has them; a pseudo-terminal refuses the ioctl.  pyservos toggles RTS to switch
    its own half-duplex buffer: on a pty it needs its direction pin switched off (README)."""
    chain, path, server, notes = ax_robot
    with serial.Serial(path, 1_000_000, timeout=0.1) as s:
        for line in ("rts", "dtr"):
            with pytest.raises(OSError):
                setattr(s, line, True)
        # the port still works for everything else
        s.write(build_instruction(1.0, 1, Instruction.PING))
        assert s.read(6)[:3] == b"\xff\xff\x01"


def test_pyservos_on_a_pty(ax_robot):
    servo_serial = pytest.importorskip(
        "pyservos.servo_serial", reason="pyservos is not installed, or its colorama is not")
    chain, path, server, notes = ax_robot
    port = servo_serial.ServoSerial(path, 1_000_000)
    with pytest.raises(OSError):  # it toggles DTR/RTS as it opens: a pty has neither
        port.open()


# --- the flush-after-write pattern ---------------------------------------------------------


def test_every_output_flush_is_seen_and_what_arrives_is_whole_and_in_order(ax_robot):
    """Plain pyserial, write then reset_output_buffer() at once: Linux may drop the packet
    before the kernel passed it to the server (a race no server can win; README).  What the
    server can do: see every flush, say so once, and never act on a half packet."""
    chain, path, server, notes = ax_robot
    frames = 100
    sent = list(range(400, 400 + frames))
    with serial.Serial(path, 1_000_000, timeout=0.1) as s:
        for goal in sent:
            body = b"".join(bytes((sid, goal & 0xFF, goal >> 8)) for sid in range(1, 19))
            s.write(build_instruction(1.0, BROADCAST_ID, Instruction.SYNC_WRITE,
                                      bytes((30, 2)) + body))
            s.reset_output_buffer()  # the pattern that loses bytes on a pty
            time.sleep(FRAME_S)
        time.sleep(0.05)
    got = _goals(chain, 1)[1:]  # after the goal := rest written at power-on
    assert got == sorted(got) and set(got) <= set(sent)  # whole packets, in order
    for sid in range(2, 19):
        assert _goals(chain, sid)[1:] == got  # a packet arrives for all or for none
    # the flushes are seen (packet mode; two before the server reads count as one)...
    assert frames // 2 < server.output_flushes <= frames
    assert len(notes) == 1  # ...and said once


def _line(proc, timeout=20.0) -> str:
    ready, _, _ = select.select([proc.stdout], [], [], timeout)
    assert ready, "virtual-bus printed no device path"
    return proc.stdout.readline().strip()


def test_virtual_bus_says_once_on_stderr_that_the_client_flushed_its_output():
    env = {k: v for k, v in os.environ.items() if k != "BIPED_CONFIG"}
    proc = subprocess.Popen([sys.executable, "-m", "biped", "virtual-bus", "--config",
                             str(AX_CONFIG)], cwd=ROOT, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        path = _line(proc)
        with serial.Serial(path, 1_000_000, timeout=0.1) as s:
            for _ in range(5):
                s.write(build_instruction(1.0, 1, Instruction.PING))
                s.reset_output_buffer()
                time.sleep(0.02)
    finally:
        proc.send_signal(signal.SIGTERM)
        rc = proc.wait(timeout=10)
        err = proc.stderr.read()
    assert rc == 0, err
    notes = [line for line in err.splitlines() if "note:" in line]
    assert len(notes) == 1 and "flushed its output" in notes[0]
