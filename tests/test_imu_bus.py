"""The OP3's OpenCR on the servo bus (issue 18, items 0-2): the plain dynamixel_sdk reads the
emulated board, its power switch holds the servos silent, the config names it, the play
warns about devices the config does not name and reads the IMU every frame."""

from __future__ import annotations

import csv
import dataclasses
import io
import math
from pathlib import Path

import dynamixel_sdk as sdk
import numpy as np
import pytest

from biped.backends import Backend, open_robot_bus
from biped.cli import main
from biped.emulator import EmulatedChain, EmulatedOpenCR, EmulatedPortHandler, EmulatedServo, Faults
from biped.errors import ServoMismatchError
from biped.imu import ImuReading
from biped.imu.reading import raw_from_si
from biped.play.clock import VirtualClock
from biped.play.session import PlayRequest, play
from biped.servo.config import load_config, parse_config
from biped.servo.models import Item, model_by_name
from crc_reference import crc16

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config" / "servos.yaml"
OP3 = load_config(CONFIG)
OK = sdk.COMM_SUCCESS
G = 9.80665


def sdk_port(chain):
    port = EmulatedPortHandler(chain)
    assert port.openPort() and port.setBaudRate(chain.baudrate)
    return port, sdk.PacketHandler(2.0)


def status_packet(sid: int, params: bytes) -> bytes:
    body = bytes([0xFF, 0xFF, 0xFD, 0x00, sid]) + (len(params) + 4).to_bytes(2, "little") \
        + bytes([0x55, 0x00]) + params
    return body + crc16(body).to_bytes(2, "little")


def without_imu(tmp_path) -> Path:
    """The OP3 config as it was before it named its OpenCR."""
    text = CONFIG.read_text(encoding="utf-8")
    path = tmp_path / "servos.yaml"
    path.write_text(text.replace("imu: {id: 200, model: OpenCR}", ""), encoding="utf-8")
    assert load_config(path).imu is None
    return path


# --- the board through the plain SDK -------------------------------------------------------


def test_the_sdk_pings_the_opencr_and_reads_gyro_0_and_plus_1_g_at_rest():
    chain = EmulatedChain.from_config(OP3)
    port, ph = sdk_port(chain)
    assert ph.ping(port, 200) == (29696, OK, 0)
    data, result, error = ph.readTxRx(port, 200, 32, 12)
    assert (result, error) == (OK, 0)
    # gyro x, y, z = 0; acc x, y = 0; acc z = +16384 counts = +1 g (2 g over 32768)
    assert bytes(data) == bytes(10) + (16384).to_bytes(2, "little")
    reading = ImuReading.from_bytes(bytes(data))
    assert reading.gyro == (0.0, 0.0, 0.0) and reading.acc == (0.0, 0.0, G)
    # the status packet on the wire, byte for byte
    board = chain.device(200)
    assert status_packet(200, bytes(data)) == bytes(
        chain.transmit(bytes([0xFF, 0xFF, 0xFD, 0x00, 0xC8, 0x07, 0x00, 0x02, 32, 0, 12, 0])
                       + crc16(bytes([0xFF, 0xFF, 0xFD, 0x00, 0xC8, 0x07, 0x00, 0x02, 32, 0, 12,
                                      0])).to_bytes(2, "little"))[0].data)
    assert board.reads == 2
    # the rest of its table: model number, id, voltage (0.1 V), the power switch
    assert ph.read2ByteTxRx(port, 200, 0)[:2] == (0x7400, OK)
    assert ph.read1ByteTxRx(port, 200, 3)[:2] == (200, OK)
    assert ph.read1ByteTxRx(port, 200, 31)[:2] == (120, OK)
    assert ph.read1ByteTxRx(port, 200, 24)[:2] == (1, OK)
    # a read-only item refuses a write (access error), the switch takes only 0 or 1
    assert ph.write2ByteTxRx(port, 200, 32, 5) == (OK, 7)
    assert ph.write1ByteTxRx(port, 200, 24, 2) == (OK, 4)


def test_robotis_conversion_and_axes():
    """ROBOTIS open_cr_module: gyro 2000/32800 deg/s a count, acc 2/32768 g a count, robot
    x and y are the board's -x and -y."""
    r = ImuReading.from_raw([1640, -1640, 3280, 8192, -4096, 16384])
    dps = 2000.0 / 32800.0
    assert r.gyro == pytest.approx((-math.radians(1640 * dps), math.radians(1640 * dps),
                                    math.radians(3280 * dps)), abs=1e-12)
    assert r.acc == pytest.approx((-0.5 * G, 0.25 * G, G), abs=1e-12)
    back = raw_from_si(r.gyro, r.acc)
    assert back.tolist() == [1640, -1640, 3280, 8192, -4096, 16384]
    assert raw_from_si((0, 0, 100.0), (0, 0, 100.0)).tolist()[2::3] == [32767, 32767]  # saturates


def test_imu_bias_and_noise_are_faults_the_sdk_reads():
    chain = EmulatedChain.from_config(OP3, faults=Faults(seed=3).imu_bias(
        gyro=(0.1, -0.2, 0.0), acc=(1.0, 0.0, 0.0)))
    port, ph = sdk_port(chain)
    data, result, _ = ph.readTxRx(port, 200, 32, 12)
    r = ImuReading.from_bytes(bytes(data))
    count_gyro = math.radians(2000.0 / 32800.0)
    assert r.gyro == pytest.approx((0.1, -0.2, 0.0), abs=count_gyro)
    assert r.acc == pytest.approx((1.0, 0.0, G), abs=G * 2 / 32768)
    chain.faults = Faults(seed=4).imu_noise(gyro_std=0.05, acc_std=0.5)
    rows = np.array([ImuReading.from_bytes(bytes(ph.readTxRx(port, 200, 32, 12)[0])).acc
                     + ImuReading.from_bytes(bytes(ph.readTxRx(port, 200, 32, 12)[0])).gyro
                     for _ in range(300)])
    assert rows[:, :3].mean(axis=0) == pytest.approx([0, 0, G], abs=0.15)
    assert rows[:, :3].std(axis=0) == pytest.approx([0.5] * 3, rel=0.2)
    assert rows[:, 3:].std(axis=0) == pytest.approx([0.05] * 3, rel=0.2)
    with pytest.raises(ValueError):
        Faults().imu_noise(gyro_std=-1)


# --- the servos' power --------------------------------------------------------------------


def test_power_off_keeps_the_servos_silent_until_address_24_is_written():
    chain = EmulatedChain.from_config(OP3, power=False)
    port, ph = sdk_port(chain)
    assert ph.ping(port, 1)[1] == sdk.COMM_RX_TIMEOUT
    assert ph.read4ByteTxRx(port, 5, 132)[1] == sdk.COMM_RX_TIMEOUT
    assert ph.ping(port, 200)[:2] == (29696, OK)
    assert ph.read1ByteTxRx(port, 200, 24)[:2] == (0, OK)
    chain.servo(5).set(Item.LED, 1)  # set while unpowered: gone when it boots
    assert ph.write1ByteTxRx(port, 200, 24, 1) == (OK, 0)
    assert [ph.ping(port, i)[:2] for i in range(1, 21)] == [(1020, OK)] * 20
    assert ph.read1ByteTxRx(port, 5, 65)[:2] == (0, OK)  # powered up: RAM at its defaults
    assert ph.write1ByteTxRx(port, 5, 64, 1) == (OK, 0)  # torque on, then the power cut
    assert ph.write1ByteTxRx(port, 200, 24, 0) == (OK, 0)
    assert ph.ping(port, 1)[1] == sdk.COMM_RX_TIMEOUT
    assert not chain.servo(5).torque  # limp without power


def test_by_default_the_servos_answer_at_once():
    port, ph = sdk_port(EmulatedChain.from_config(OP3))
    assert ph.ping(port, 1)[:2] == (1020, OK)


def test_the_bus_switches_the_power_on_and_says_so():
    chain = EmulatedChain.from_config(OP3, power=False)
    with open_robot_bus(OP3, Backend.EMULATED, chain=chain) as bus:
        said = bus.power_servos()
        assert said.startswith("servo power: switched on through the OpenCR (id 200, "
                               "address 24); the servos answered after")
        assert chain.device(200).power and bus.check() == []
        assert bus.power_servos() == "servo power: on (the OpenCR (id 200, address 24) reads 1)"


def test_with_the_power_off_and_no_switching_the_check_names_the_power():
    chain = EmulatedChain.from_config(OP3, power=False)
    with open_robot_bus(OP3, Backend.EMULATED, chain=chain) as bus:
        with pytest.raises(ServoMismatchError) as info:
            bus.check()
    assert "no servo answers but the OpenCR (id 200) does: is the servos' power on" \
        in str(info.value)


# --- the config -----------------------------------------------------------------------------


def test_the_op3_config_names_its_opencr_and_check_config_shows_it(capsys):
    assert OP3.imu.id == 200 and OP3.imu.model.number == 29696 and OP3.imu.switches_power
    packaged = load_config(ROOT / "biped" / "robots" / "op3.yaml")
    assert packaged.imu == dataclasses.replace(OP3.imu, line=packaged.imu.line)
    assert main(["check-config", str(CONFIG)]) == 0
    out = capsys.readouterr().out
    assert "imu: OpenCR (model 29696) at id 200, read every frame; it switches the servos' " \
           "power (address 24)" in out


@pytest.mark.parametrize("imu, key, words", [
    ("{id: 7, model: OpenCR}", "imu.id", "id 7 is servo 'r_hip_yaw'"),
    ("{id: 260, model: OpenCR}", "imu.id", "valid: 0..252"),
    ("{id: 200, model: OpenCM}", "imu.model", "unknown IMU model 'OpenCM'; did you mean 'OpenCR'?"),
    ("{id: 200}", "imu", "missing key 'model'"),
    ("{id: 200, model: OpenCR, rate: 5}", "imu.rate", "unknown key"),
])
def test_a_bad_imu_entry_is_one_line_naming_file_and_key(tmp_path, capsys, imu, key, words):
    path = tmp_path / "bad.yaml"
    path.write_text(CONFIG.read_text(encoding="utf-8").replace(
        "imu: {id: 200, model: OpenCR}", f"imu: {imu}"), encoding="utf-8")
    code = main(["check-config", str(path)])
    err = capsys.readouterr().err
    assert code != 0 and err.count("\n") == 1 and "Traceback" not in err
    assert str(path) in err and key in err and words in err


def test_an_opencr_on_a_protocol_1_bus_is_refused():
    text = (ROOT / "biped" / "robots" / "bioloid-ax12.yaml").read_text(encoding="utf-8")
    with pytest.raises(Exception) as info:
        parse_config(text + "\nimu: {id: 200, model: OpenCR}\n", file="ax.yaml")
    assert "OpenCR speaks Protocol 2 but the bus is Protocol 1" in str(info.value)
    assert info.value.key == "imu.model"


# --- scan and play -------------------------------------------------------------------------


def test_scan_lists_a_missing_imu_like_a_missing_servo():
    from biped.bus import ScanResult
    from biped.commands.scan import format_table

    rows = [ScanResult(s.id, s.model.number, 45) for s in OP3.servos]
    lines = format_table(rows, OP3.servos, OP3.imu)
    assert lines[-1].split() == ["200", "-", "-", "-", "imu:", "MISSING", "(OpenCR)"]
    lines = format_table(rows + [ScanResult(200, 1020, 45)], OP3.servos, OP3.imu)
    assert lines[-1].endswith("imu: config says OpenCR")


def play_on(chain, config, tmp_path, **kw):
    out, err = io.StringIO(), io.StringIO()
    request = PlayRequest(mood="normal", config=config, fast=True, cycles=1, **kw)
    result = play(request, out=out, err=err, emulated=chain, clock=VirtualClock(1000.0))
    return result, out.getvalue(), err.getvalue()


def test_play_on_an_op3_bus_with_an_opencr_the_config_does_not_name_warns_and_walks(tmp_path):
    chain = EmulatedChain.from_config(OP3)  # the board answers at 200
    result, out, err = play_on(chain, without_imu(tmp_path), tmp_path)
    assert result.exit_code == 0 and result.error is None, err
    lines = [line for line in err.splitlines() if "200" in line]
    assert lines == ["biped play: warning: device 200 (OpenCR (model 29696)) answers but is "
                     "not in the config; left alone"]
    assert "servo power" not in out  # the config knows no OpenCR: its power is left alone
    assert chain.device(200).reads == 0


def test_play_refuses_a_device_of_the_wrong_model_on_a_configured_id(tmp_path):
    xl = model_by_name("XL430-W250")
    servos = [EmulatedServo(s.id, xl if s.id == 7 else s.model, position=s.rest_position)
              for s in OP3.servos]
    chain = EmulatedChain(servos, protocol=2.0, baudrate=OP3.bus.baudrate,
                          devices=[EmulatedOpenCR(200)])
    with pytest.raises(ServoMismatchError) as info:
        play_on(chain, CONFIG, tmp_path)
    assert info.value.exit_code == 4
    assert str(info.value) == ("servos differ from the config: servo 7 (r_hip_yaw) is "
                               "XL430-W250 (model 1060), the config says XM430-W350 (model 1020)")
    assert not any(s.torque for s in chain.servos)
    # a servo where the config has its IMU: refused too
    servos = [EmulatedServo(s.id, s.model, position=s.rest_position) for s in OP3.servos]
    chain = EmulatedChain(servos + [EmulatedServo(200, OP3.servos[0].model)], protocol=2.0,
                          baudrate=OP3.bus.baudrate)
    with pytest.raises(ServoMismatchError, match="imu 200 is XM430-W350 .model 1020., the "
                                                 "config says OpenCR .model 29696."):
        play_on(chain, CONFIG, tmp_path)


def test_play_switches_the_power_on_reads_the_imu_every_frame_and_hands_it_on(tmp_path):
    chain = EmulatedChain.from_config(OP3, power=False)
    seen = []
    telemetry = tmp_path / "t.csv"
    out, err = io.StringIO(), io.StringIO()
    request = PlayRequest(mood="normal", config=CONFIG, fast=True, cycles=1,
                          telemetry=telemetry)
    result = play(request, out=out, err=err, emulated=chain, clock=VirtualClock(1000.0),
                  on_frame=lambda player, stage, index: seen.append(player.imu))
    assert result.exit_code == 0, err.getvalue()
    assert "servo power: switched on through the OpenCR (id 200, address 24)" in out.getvalue()
    assert all(isinstance(r, ImuReading) for r in seen) and len(seen) == result.stats.frames
    t = [r.t for r in seen]
    assert all(b > a for a, b in zip(t, t[1:]))  # a new reading every frame
    assert chain.device(200).reads == result.stats.frames == result.stats.imu_reads
    assert "imu: %d readings, 0 reads failed" % result.stats.frames in out.getvalue()
    with open(telemetry, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == result.stats.frames
    cols = ["imu.gyro_x.rad_s", "imu.gyro_y.rad_s", "imu.gyro_z.rad_s",
            "imu.acc_x.m_s2", "imu.acc_y.m_s2", "imu.acc_z.m_s2"]
    values = np.array([[float(r[c]) for c in cols] for r in rows])
    assert np.all(values[:, :5] == 0) and np.allclose(values[:, 5], G)


def test_a_failed_imu_read_is_counted_and_the_walk_goes_on(tmp_path):
    chain = EmulatedChain.from_config(OP3)
    stop_at = [None]

    def hook(player, stage, index):
        if stage == "walk" and stop_at[0] is None:
            stop_at[0] = index
            chain.faults = Faults().stop_answering(200, chain.elapsed())

    out, err = io.StringIO(), io.StringIO()
    result = play(PlayRequest(mood="normal", config=CONFIG, fast=True, cycles=1), out=out,
                  err=err, emulated=chain, clock=VirtualClock(1000.0), on_frame=hook)
    assert result.exit_code == 0 and result.error is None
    assert result.stats.imu_errors == result.stats.frames - stop_at[0] - 1 > 0
    assert result.stats.read_errors == 0  # the positions were read every frame
    assert f"imu: {result.stats.imu_reads} readings, {result.stats.imu_errors} reads failed" \
        in out.getvalue()
