"""The pseudo-terminal path: the plain SDK (no project code on the client side) reaches the
emulated robot through an ordinary serial device."""

from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
from pathlib import Path

import dynamixel_sdk as sdk
import pytest
import serial

from biped.emulator import EmulatedChain, EmulatedServo, Faults, serve_pty
from biped.servo.models import model_by_name
from sdk_calls import answered

ROOT = Path(__file__).resolve().parents[1]
OK = sdk.COMM_SUCCESS

pytestmark = pytest.mark.pty


def _read_line(proc: subprocess.Popen, timeout: float = 20.0) -> str:
    ready, _, _ = select.select([proc.stdout], [], [], timeout)
    assert ready, "virtual-bus printed no device path"
    return proc.stdout.readline().strip()


def test_virtual_bus_process_serves_the_default_op3_to_the_plain_sdk():
    env = {k: v for k, v in os.environ.items() if k != "BIPED_CONFIG"}
    proc = subprocess.Popen([sys.executable, "-m", "biped", "virtual-bus"], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        path = _read_line(proc)
        assert path.startswith("/dev/pts/")
        port = sdk.PortHandler(path)
        assert port.openPort() and port.setBaudRate(2_000_000)
        ph = sdk.PacketHandler(2.0)
        pings = [answered(lambda i=i: ph.ping(port, i))[:2] for i in range(1, 21)]
        assert pings == [(1020, OK)] * 20
        assert ph.ping(port, 21)[1] == sdk.COMM_RX_TIMEOUT
        write = sdk.GroupSyncWrite(port, ph, 116, 4)
        goals = {i: 1900 + 10 * i for i in range(1, 21)}
        for i, g in goals.items():
            write.addParam(i, list(g.to_bytes(4, "little")))
        assert write.txPacket() == OK
        read = sdk.GroupSyncRead(port, ph, 116, 4)
        for i in goals:
            read.addParam(i)
        assert answered(read.txRxPacket) == OK
        assert {i: read.getData(i, 116, 4) for i in goals} == goals
        assert answered(read.fastSyncRead) == OK
        assert {i: read.getData(i, 116, 4) for i in goals} == goals
        assert answered(lambda: ph.read4ByteTxRx(port, 5, 116)) == (goals[5], OK, 0)
        port.closePort()
    finally:
        proc.send_signal(signal.SIGTERM)
        rc = proc.wait(timeout=10)
        err = proc.stderr.read()
    assert rc == 0, err
    assert "20 servo(s)" in err


def test_virtual_bus_with_a_bad_config_is_one_line_exit_2(tmp_path):
    bad = tmp_path / "servos.yaml"
    bad.write_text("bus: [1, 2\n")
    proc = subprocess.run([sys.executable, "-m", "biped", "virtual-bus", "--config", str(bad)],
                          cwd=ROOT, capture_output=True, text=True, timeout=30)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert len(proc.stderr.strip().splitlines()) == 1
    assert proc.stderr.startswith("biped virtual-bus: error:")


def _bus(**kw):
    m = model_by_name("XM430-W350")
    return EmulatedChain([EmulatedServo(i, m) for i in (1, 2)], protocol=2.0, baudrate=1_000_000,
                       **kw)


def test_pty_in_a_thread_honours_the_clients_baud_rate():
    path, stop = serve_pty(_bus())
    try:
        port = sdk.PortHandler(path)
        ph = sdk.PacketHandler(2.0)
        assert port.openPort() and port.setBaudRate(57600)
        assert ph.ping(port, 1)[1] == sdk.COMM_RX_TIMEOUT  # the servos run at 1 Mbaud
        assert port.setBaudRate(1_000_000)
        assert answered(lambda: ph.ping(port, 1)) == (1020, OK, 0)
        port.closePort()
    finally:
        stop()


def test_pty_with_wire_timing_still_answers_every_read():
    """Every read gets its answer, right, with the bytes taking their time on the wire.  On
    a busy machine the serving thread can be held past the plain SDK's packet timeout
    (about 34 ms): a read that timed out is asked again, as biped's bus does, and its
    answer is still the servo's."""
    path, stop = serve_pty(_bus(wire_timing=True))
    try:
        port = sdk.PortHandler(path)
        ph = sdk.PacketHandler(2.0)
        assert port.openPort() and port.setBaudRate(1_000_000)
        for _ in range(20):
            assert answered(lambda: ph.read4ByteTxRx(port, 2, 132)) == (2048, OK, 0)
        port.closePort()
    finally:
        stop()


def test_pty_vanishes_under_the_client_after_n_packets():
    bus = _bus(faults=Faults(port_vanish_after_packets=2))
    path, stop = serve_pty(bus)
    try:
        port = sdk.PortHandler(path)
        ph = sdk.PacketHandler(2.0)
        assert port.openPort() and port.setBaudRate(1_000_000)
        # the two packets before the loss are answered; on a busy machine an answer can
        # come after the plain SDK's 34 ms (a retry would be a third packet)
        assert ph.ping(port, 1)[1] in (OK, sdk.COMM_RX_TIMEOUT)
        assert ph.ping(port, 2)[1] in (OK, sdk.COMM_RX_TIMEOUT)
        with pytest.raises((serial.SerialException, OSError)):
            for _ in range(50):  # the loss shows up on the next write or read
                port.is_using = False
                ph.ping(port, 1)
        assert bus.packets == 2  # both received, nothing after the loss
        try:
            port.closePort()
        except OSError:
            pass
    finally:
        stop()


@pytest.mark.parametrize("sig,rc", [(signal.SIGINT, 130), (signal.SIGTERM, 0)])
def test_virtual_bus_stops_on_a_signal_with_plays_exit_codes(sig, rc):
    env = {k: v for k, v in os.environ.items() if k != "BIPED_CONFIG"}
    proc = subprocess.Popen([sys.executable, "-m", "biped", "virtual-bus"], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    path = _read_line(proc)
    port = sdk.PortHandler(path)  # a client still connected does not hold it up
    assert port.openPort() and port.setBaudRate(2_000_000)
    assert answered(lambda: sdk.PacketHandler(2.0).ping(port, 1))[1] == OK
    proc.send_signal(sig)
    assert proc.wait(timeout=5) == rc
    port.closePort()
    assert ", wire timing;" in proc.stderr.read()  # the default: a stand-in for a robot


def test_virtual_bus_without_wire_timing_says_so():
    env = {k: v for k, v in os.environ.items() if k != "BIPED_CONFIG"}
    proc = subprocess.Popen([sys.executable, "-m", "biped", "virtual-bus", "--no-wire-timing"],
                            cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    _read_line(proc)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=5) == 0
    assert ", no wire timing;" in proc.stderr.read()
