"""`biped virtual-bus` serves the OP3's OpenCR at id 200 to any Dynamixel program: the plain
SDK (no project code on the client side) reads what a real board would give, and with
``--power off`` the servos stay silent until address 24 is written."""

from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
from pathlib import Path

import dynamixel_sdk as sdk
import pytest

from sdk_calls import answered

ROOT = Path(__file__).resolve().parents[1]
OK = sdk.COMM_SUCCESS
ONE_G = (16384).to_bytes(2, "little")  # 2 g over 32768 counts

pytestmark = pytest.mark.pty


def serve(*args: str) -> tuple[subprocess.Popen, str]:
    env = {k: v for k, v in os.environ.items() if k != "BIPED_CONFIG"}
    proc = subprocess.Popen([sys.executable, "-m", "biped", "virtual-bus", *args], cwd=ROOT,
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ready, _, _ = select.select([proc.stdout], [], [], 60.0)
    assert ready, "virtual-bus printed no device path"
    return proc, proc.stdout.readline().strip()


def stop(proc: subprocess.Popen) -> str:
    proc.send_signal(signal.SIGTERM)
    rc = proc.wait(timeout=20)
    err = proc.stderr.read()
    assert rc == 0, err
    return err


def open_sdk(path: str):
    port = sdk.PortHandler(path)
    assert port.openPort() and port.setBaudRate(2_000_000)
    return port, sdk.PacketHandler(2.0)


def test_power_off_the_servos_answer_once_address_24_is_1():
    proc, path = serve("--power", "off")
    try:
        port, ph = open_sdk(path)
        assert ph.ping(port, 1)[1] == sdk.COMM_RX_TIMEOUT
        assert answered(lambda: ph.ping(port, 200))[:2] == (29696, OK)
        data, result, error = answered(lambda: ph.readTxRx(port, 200, 32, 12))
        assert (result, error) == (OK, 0) and bytes(data) == bytes(10) + ONE_G
        assert answered(lambda: ph.write1ByteTxRx(port, 200, 24, 1)) == (OK, 0)
        assert [answered(lambda i=i: ph.ping(port, i))[:2] for i in range(1, 21)] == [(1020, OK)] * 20
        port.closePort()
    finally:
        err = stop(proc)
    assert "OpenCR at id 200, servo power off until its address 24 is set to 1" in err


def test_power_off_needs_an_opencr_in_the_config():
    proc = subprocess.run([sys.executable, "-m", "biped", "virtual-bus", "--power", "off",
                           "--config", str(ROOT / "biped" / "robots" / "bioloid-ax12.yaml")],
                          cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
    assert proc.stderr.startswith("biped virtual-bus: error:") and "--power" in proc.stderr


def test_the_simulated_robot_serves_its_torso_imu():
    pytest.importorskip("mujoco", reason="MuJoCo is not installed (pip install 'biped[sim]')")
    proc, path = serve("--sim")
    try:
        port, ph = open_sdk(path)
        data, result, error = answered(lambda: ph.readTxRx(port, 200, 32, 12))
        assert (result, error) == (OK, 0)
        raw = [int.from_bytes(bytes(data[i:i + 2]), "little", signed=True)
               for i in range(0, 12, 2)]
        port.closePort()
    finally:
        stop(proc)
    assert raw[:3] == [0, 0, 0]  # held still before the first torque on
    assert 16000 < raw[5] <= 16400 and abs(raw[3]) < 1500 and abs(raw[4]) < 1500  # ~1 g up
