"""DynamixelBus on the emulated servos, with the real SDK end to end, on both protocols."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from biped.backends import Backend, open_robot_bus
from biped.bus import DynamixelBus, open_bus, position_limits, velocity_value
from biped.emulator import EmulatedChain, EmulatedServo, Faults, TimedEmulatedPortHandler
from biped.errors import (
    BusError,
    CorruptPacketError,
    HardwareError,
    PortError,
    ServoMismatchError,
    ServoTimeoutError,
)
from biped.servo.config import load_config
from biped.servo.models import Item, model_by_name
from crc_reference import crc16

OP3 = load_config()
AX = model_by_name("AX-12A")


def ax_config(config=OP3):
    """The OP3's servos as AX-12A on Protocol 1.0 at 1 Mbaud (limits inside the AX range)."""

    def ax(s):
        lo, hi = max(s.min_deg, -140.0), min(s.max_deg, 140.0)
        return dataclasses.replace(s, model=AX, min_deg=lo, max_deg=hi,
                                   offset_deg=min(max(s.offset_deg, lo), hi),
                                   rest_deg=min(max(s.rest_deg, lo), hi))

    return dataclasses.replace(
        config,
        bus=dataclasses.replace(config.bus, protocol=1.0, baudrate=1_000_000),
        servos=tuple(ax(s) for s in config.servos), imu=None,
    )


class Clock:
    """A clock the test moves by hand, so nothing moves between a write and a read."""

    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def make_bus(config=OP3, *, faults=None, clock=None, retries=2, hold=False):
    kw = {}
    if clock is not None:
        kw["clock"] = clock
    emu = EmulatedChain.from_config(config, faults=faults, **kw)
    bus = open_bus(config, TimedEmulatedPortHandler(emu), retries=retries, hold=hold)
    bus.port.trace = []
    return bus, emu


def instructions(trace, protocol):
    at = 7 if protocol == 2.0 else 4
    return [p[at] for p in trace]


@pytest.fixture(params=[2.0, 1.0], ids=["p2", "p1"])
def config(request):
    return OP3 if request.param == 2.0 else ax_config()


# --- scan and check ---------------------------------------------------------------------


def test_scan_finds_every_servo_and_model(config):
    bus, _ = make_bus(config)
    with bus:
        found = bus.scan(expected=bus.ids)
    imu = {} if config.imu is None else {config.imu.id: config.imu.model.number}
    assert found == {s.id: s.model.number for s in config.servos} | imu


def test_scan_broadcast_ping_is_one_packet_on_protocol2():
    bus, _ = make_bus()
    with bus:
        rows = bus.scan_details()
        assert instructions(bus.port.trace, 2.0) == [0x01]
        assert bus.port.trace[0] == bytes([0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x03, 0x00, 0x01, 0x31, 0x42])
    assert [r.id for r in rows] == sorted(bus.ids) + [OP3.imu.id]  # the OpenCR answers too
    assert all(r.firmware is not None for r in rows)


def test_check_passes_for_the_config(config):
    bus, _ = make_bus(config)
    with bus:
        bus.check()


def test_check_reports_every_difference_at_once():
    xl = model_by_name("XL430-W250")
    servos = [EmulatedServo(s.id, xl if s.id == 7 else s.model) for s in OP3.servos if s.id != 5]
    servos.append(EmulatedServo(30, OP3.servos[0].model))
    emu = EmulatedChain(servos, protocol=2.0, baudrate=OP3.bus.baudrate)  # and no OpenCR
    bus = open_bus(OP3, TimedEmulatedPortHandler(emu))
    with bus, pytest.raises(ServoMismatchError) as info:
        bus.check()
    diffs = info.value.differences
    assert len(diffs) == 3
    text = str(info.value)
    assert "servo 5" in text and "does not answer" in text
    assert "servo 7" in text and "XL430-W250" in text and "XM430-W350" in text
    assert "imu 200 (OpenCR) does not answer" in text  # a missing IMU is a missing servo
    assert "servo 30" not in text  # a device the config does not name is only warned about


def test_check_reports_missing_servos_on_protocol1():
    cfg = ax_config()
    bus, _ = make_bus(cfg, faults=Faults(absent={3, 11}))
    with bus, pytest.raises(ServoMismatchError) as info:
        bus.check()
    assert len(info.value.differences) == 2
    assert "servo 3" in str(info.value) and "servo 11" in str(info.value)


# --- prepare ------------------------------------------------------------------------------


def test_prepare_sets_items_and_second_prepare_writes_nothing(config):
    bus, emu = make_bus(config)
    with bus:
        first = bus.prepare()
        assert first > 0
        for s in config.servos:
            servo = emu.servo(s.id)
            lo, hi = position_limits(s)
            assert servo.get(Item.RETURN_DELAY_TIME) == 0
            assert servo.get(Item.MIN_POSITION_LIMIT) == lo
            assert servo.get(Item.MAX_POSITION_LIMIT) == hi
            assert lo == min(s.min_position, s.max_position)
            if config.bus.protocol == 2.0:
                assert servo.get(Item.OPERATING_MODE) == 3
                assert servo.get(Item.PROFILE_VELOCITY) == velocity_value(s)
            else:
                assert servo.get(Item.MOVING_SPEED) == velocity_value(s)
        bus.port.trace.clear()
        assert bus.prepare() == 0
        write = 0x03
        assert write not in instructions(bus.port.trace, config.bus.protocol)
        assert bus.port.trace  # it did read


def test_prepare_turns_torque_off_before_eeprom(config):
    bus, emu = make_bus(config)
    with bus:
        bus.set_torque(True)
        bus.prepare()  # would be an access error with torque on
        sid = config.servos[0].id
        assert emu.servo(sid).get(Item.RETURN_DELAY_TIME) == 0
        assert not emu.servo(sid).torque


# --- per-frame I/O ------------------------------------------------------------------------


def test_sync_write_bytes_on_protocol2():
    bus, emu = make_bus()
    with bus:
        goals = np.array([int(np.mean(position_limits(s))) + s.id for s in OP3.servos])
        bus.port.trace.clear()
        bus.write_goals(goals)
        (packet,) = bus.port.trace
    body = bytearray([0xFF, 0xFF, 0xFD, 0x00, 0xFE])
    params = bytearray([116, 0, 4, 0])
    for s, g in zip(OP3.servos, goals):
        params += bytes([s.id]) + int(g).to_bytes(4, "little")
    length = len(params) + 3
    body += bytes([length & 0xFF, length >> 8, 0x83]) + params
    crc = crc16(bytes(body))
    expected = bytes(body) + bytes([crc & 0xFF, crc >> 8])
    assert len(expected) == 14 + 5 * len(OP3.servos)
    if b"\xff\xff\xfd" not in expected[7:]:  # no stuffing needed for these values
        assert packet == expected
    for s, g in zip(OP3.servos, goals):
        assert emu.servo(s.id).history[-1][1] == g


def test_sync_write_bytes_on_protocol1():
    cfg = ax_config()
    bus, emu = make_bus(cfg)
    with bus:
        goals = np.array([int(np.mean(position_limits(s))) for s in cfg.servos])
        bus.port.trace.clear()
        bus.write_goals(goals)
        (packet,) = bus.port.trace
    params = bytearray([30, 2])
    for s, g in zip(cfg.servos, goals):
        params += bytes([s.id]) + int(g).to_bytes(2, "little")
    body = bytes([0xFE, len(params) + 2, 0x83]) + params
    expected = b"\xff\xff" + body + bytes([~sum(body) & 0xFF])
    assert len(expected) == 8 + 3 * len(cfg.servos)
    assert packet == expected
    for s, g in zip(cfg.servos, goals):
        assert emu.servo(s.id).history[-1][1] == g


def test_write_goals_clips_to_limits(config):
    bus, emu = make_bus(config)
    with bus:
        lows = np.array([position_limits(s)[0] for s in config.servos])
        bus.write_goals(lows - 50)
        assert bus.stats.clipped == len(config.servos)
        for s, lo in zip(config.servos, lows):
            assert emu.servo(s.id).history[-1][1] == lo
        with pytest.raises(ValueError, match="positions for") as info:
            bus.write_goals(lows[:-1])
        assert not isinstance(info.value, BusError)  # a caller's mistake, not a bus failure


def test_read_positions_match_the_servos(config):
    clock = Clock()
    bus, emu = make_bus(config, clock=clock)
    with bus:
        bus.prepare()
        bus.set_torque(True)
        goals = np.array([int(np.mean(position_limits(s))) + 3 * s.id for s in config.servos])
        bus.write_goals(goals)
        clock.t += 5.0  # long enough for every servo to arrive
        got = bus.read_positions()
        assert got.dtype == np.int64
        assert list(got) == [emu.servo(s.id).present_position for s in config.servos]
        assert np.all(np.abs(got - goals) <= 2)


def test_fast_sync_read_used_and_fallback_when_unsupported():
    bus, _ = make_bus()
    with bus:
        bus.read_positions()
        assert bus.stats.fast_sync_read is True
    servos = [EmulatedServo(s.id, s.model, fast_read=(s.id != 4)) for s in OP3.servos]
    emu = EmulatedChain(servos, protocol=2.0, baudrate=OP3.bus.baudrate)
    bus = open_bus(OP3, TimedEmulatedPortHandler(emu))
    with bus:
        for _ in range(2):  # one failure could be a lost reply; two mean no fast form
            got = bus.read_positions()
            assert list(got) == [emu.servo(s.id).present_position for s in OP3.servos]
        assert bus.stats.fast_sync_read is False
        bus.port.trace = []
        bus.read_positions()
        assert instructions(bus.port.trace, 2.0) == [0x82]


def test_fast_sync_read_is_one_request_and_one_reply():
    bus, _ = make_bus()
    with bus:
        bus.read_positions()
        bus.port.trace.clear()
        rx = bus.port.rx_bytes
        bus.read_positions()
        assert instructions(bus.port.trace, 2.0) == [0x8A]
        # one status packet: header 8, per servo err+id+4 data+crc = 8 bytes
        assert bus.port.rx_bytes - rx == 8 + 8 * len(OP3.servos)


def test_bulk_read_on_protocol1_mx_and_per_servo_on_ax():
    mx = model_by_name("MX-28(1.0)")
    base = dataclasses.replace(OP3, bus=dataclasses.replace(OP3.bus, protocol=1.0, baudrate=1_000_000))
    cfg = dataclasses.replace(base, servos=tuple(dataclasses.replace(s, model=mx) for s in OP3.servos))
    bus, emu = make_bus(cfg)
    with bus:
        bus.port.trace.clear()
        got = bus.read_positions()
        assert instructions(bus.port.trace, 1.0) == [0x92]
        assert list(got) == [emu.servo(s.id).present_position for s in cfg.servos]
    bus, emu = make_bus(ax_config())
    with bus:
        bus.port.trace.clear()
        got = bus.read_positions()
        assert instructions(bus.port.trace, 1.0) == [0x02] * len(OP3.servos)


def test_status_reads(config):
    bus, emu = make_bus(config)
    with bus:
        temps = bus.read_temperatures()
        volts = bus.read_voltages()
        hw = bus.read_hardware_status()
    assert set(temps) == set(volts) == set(hw) == set(bus.ids)
    s = config.servos[0]
    assert temps[s.id] == emu.servo(s.id).get(Item.PRESENT_TEMPERATURE)
    assert volts[s.id] == pytest.approx(emu.servo(s.id).get(Item.PRESENT_VOLTAGE) / 10)
    assert all(v == 0 for v in hw.values())


# --- faults: typed errors, no hang ----------------------------------------------------------


def test_dropped_replies_are_retried_and_counted(config):
    bus, _ = make_bus(config, faults=Faults(drop_reply_fraction=0.1, seed=3), retries=6)
    with bus:
        for _ in range(30):
            assert len(bus.read_positions()) == len(config.servos)
    assert bus.stats.retries > 0 and bus.stats.timeouts > 0


def test_corrupt_replies_are_retried_and_counted(config):
    bus, _ = make_bus(config, faults=Faults(corrupt_crc_fraction=0.1, seed=5), retries=6)
    with bus:
        for _ in range(30):
            bus.read_positions()
    assert bus.stats.retries > 0 and bus.stats.corrupt > 0


def test_corrupt_every_reply_is_corrupt_packet_error(config):
    bus, emu = make_bus(config, faults=Faults(corrupt_crc_fraction=1.0), retries=1)
    for s in config.servos:
        emu.servo(s.id).set(Item.TORQUE_ENABLE, 1)
    with bus:
        with pytest.raises((CorruptPacketError, ServoTimeoutError)):
            bus.read_positions()
        assert bus.stats.failures == 1 and bus.stats.retries == 1
    # closing still turned torque off everywhere: the broadcast write needs no reply
    assert not any(emu.servo(s.id).torque for s in config.servos)


def test_servo_that_stops_answering_times_out_quickly(config):
    sid = config.servos[4].id
    bus, _ = make_bus(config, faults=Faults().stop_answering(sid, 0.0), retries=1)
    with bus:
        with pytest.raises(ServoTimeoutError) as info:
            bus.read_positions()
        assert info.value.servo_id == sid
        assert isinstance(info.value, TimeoutError)
        # the SDK would wait 34 ms per try; here the wait is the wire time plus 2 ms
        assert bus.port.packet_timeout < 5.0


def test_hardware_error_is_reported_with_its_reason(config):
    sid = config.servos[2].id
    bus, emu = make_bus(config, faults=Faults().hardware_error(sid, 0.0, "overload"))
    with bus:
        with pytest.raises(HardwareError) as info:
            bus.read_positions()
        assert info.value.servo_id == sid and "overload" in str(info.value)
        assert info.value.exit_code == 3
        with pytest.raises(HardwareError):
            bus.set_torque(True, [sid])
        bus.set_torque(False)  # turning torque off works on a faulted servo
        if config.bus.protocol == 2.0:
            assert bus.read_hardware_status()[sid] & (1 << 5)
            bus.reboot(sid)
            assert bus.read_hardware_status()[sid] == 0
            bus.read_positions()
        else:
            assert bus.read_hardware_status()[sid] & 0x20
            with pytest.raises(BusError, match="no reboot"):
                bus.reboot(sid)


def test_port_vanishing_is_a_port_error(config):
    bus, _ = make_bus(config, faults=Faults(port_vanish_after_packets=3))
    with pytest.raises(PortError):
        for _ in range(10):
            bus.read_positions()
            bus.write_goals(bus.read_positions())
    bus.close()  # closing a lost port does not raise
    bus.close()


# --- close ----------------------------------------------------------------------------------


def test_close_turns_torque_off_once(config):
    bus, emu = make_bus(config)
    bus.set_torque(True)
    assert all(emu.servo(s.id).torque for s in config.servos)
    bus.close()
    assert not any(emu.servo(s.id).torque for s in config.servos)
    assert bus.closed
    bus.close()
    with pytest.raises(PortError):
        bus.read_positions()


def test_close_with_hold_keeps_torque():
    bus, emu = make_bus(hold=True)
    bus.set_torque(True)
    bus.close()
    assert all(emu.servo(s.id).torque for s in OP3.servos)


def test_open_bus_dry_run_and_bare_constructor():
    with open_robot_bus(OP3, Backend.EMULATED) as bus:
        assert set(bus.scan(expected=bus.ids)) == set(bus.ids) | {OP3.imu.id}
    emu = EmulatedChain.from_config(OP3)
    with DynamixelBus(TimedEmulatedPortHandler(emu), protocol=2.0, baudrate=2_000_000, servos=OP3.servos) as bus:
        assert len(bus.read_positions()) == 20
    with pytest.raises(ValueError, match="valid: 1.0, 2.0"):
        DynamixelBus(TimedEmulatedPortHandler(emu), protocol=3.0, baudrate=2_000_000)


def test_status_error_of_a_write_is_typed(config):
    from biped.errors import StatusPacketError

    bus, _ = make_bus(config)
    sid = config.servos[0].id
    with bus:
        bus.set_torque(True, [sid])
        if config.bus.protocol == 2.0:  # EEPROM with torque on: access error
            with pytest.raises(StatusPacketError, match="access") as info:
                bus._write(sid, Item.RETURN_DELAY_TIME, 0, strict=False)
            assert info.value.servo_id == sid and info.value.error_byte & 0x7F == 7
        else:  # a value out of range: range error, even when hardware alarms are ignored
            with pytest.raises(StatusPacketError, match="range") as info:
                bus._write(sid, Item.TORQUE_ENABLE, 5, strict=False)
            assert info.value.error_byte & 0x08


def test_timeout_waits_for_bytes_still_on_the_wire():
    emu = EmulatedChain.from_config(OP3)
    port = TimedEmulatedPortHandler(emu)
    port.setBaudRate(57600)
    port.margin_ms = 2.0
    port.writePort(bytes(1000))  # noise no servo answers, 174 ms on the wire at 57600
    port.replies = 1
    port.setPacketTimeout(15)
    byte_ms = 10_000 / 57600
    assert port.packet_timeout >= 1000 * byte_ms - 1.0
    assert port.packet_timeout <= 1015 * byte_ms + port.reply_delay_ms + 2.0 + 1.0


def test_frames_with_wire_timing_need_no_retries():
    emu = EmulatedChain.from_config(OP3, wire_timing=True)
    bus = open_bus(OP3, TimedEmulatedPortHandler(emu))
    with bus:
        bus.prepare()
        rest = bus.read_positions()
        for k in range(30):
            bus.write_goals(rest + (k % 5))
            bus.read_positions()
        assert bus.stats.retries == 0 and bus.stats.timeouts == 0 and bus.stats.corrupt == 0
        assert bus.stats.fast_sync_read is True
        # the reads waited for their bytes (the port's read wait, set when it was opened)
        assert bus.port.ser.timeout == bus.port.read_wait_s > 0


def test_scan_with_waiting_reads_finds_every_servo_with_wire_timing():
    emu = EmulatedChain.from_config(OP3, wire_timing=True)
    with open_bus(OP3, TimedEmulatedPortHandler(emu), hold=True) as bus:
        assert bus.port.ser.timeout > 0
        # the scan stops once the expected servos answered: the OpenCR (200) may be heard
        assert set(bus.scan(expected=bus.ids)) - {OP3.imu.id} == set(bus.ids)
        assert [r.id for r in bus.scan_details()] == sorted(bus.ids) + [OP3.imu.id]


# --- subset, torque off once, nothing answers --------------------------------------------


def test_subset_addresses_only_its_servos_on_the_same_port():
    bus, emu = make_bus()
    ids = [OP3.servos[i].id for i in (3, 1, 10)]
    sub = bus.subset(ids)
    assert sub.port is bus.port and sub.ids == sorted(ids, key=[s.id for s in OP3.servos].index)
    assert (sub.protocol, sub.baudrate, sub.retries, sub.hold) == (bus.protocol, bus.baudrate,
                                                                   bus.retries, bus.hold)
    goals = np.array([int(np.mean(position_limits(s))) for s in sub.servos])
    sub.write_goals(goals)
    assert sub.read_positions().shape == (3,)
    assert [emu.servo(sid).history[-1][1] for sid in sub.ids] == goals.tolist()
    assert not emu.servo(OP3.servos[0].id).history
    with pytest.raises(ValueError):
        bus.subset([99])
    sub.close()
    assert bus.port_name == "emulated" and not bus.port.is_open


def test_torque_off_is_one_broadcast_then_each_servo_and_close_does_not_repeat_it(config):
    bus, emu = make_bus(config)
    bus.torque_on()
    bus.port.trace.clear()
    bus.torque_off()
    inst = instructions(bus.port.trace, config.bus.protocol)
    assert len(inst) == 1 + len(config.servos) and inst.count(0x03) == len(inst)  # writes
    assert not any(s.torque for s in emu.servos)
    bus.port.trace.clear()
    bus.close()
    assert bus.port.trace == []  # every servo confirmed it: nothing sent again


def test_torque_off_names_every_servo_that_did_not_confirm_and_stops_no_other(config):
    silent = [config.servos[2].id, config.servos[9].id]
    bus, emu = make_bus(config)
    with bus:
        bus.torque_on()
        emu.faults = Faults(absent=set(silent))
        with pytest.raises(BusError) as err:
            bus.torque_off()
        assert all(f"servo {sid}" in str(err.value) for sid in silent)
        assert not any(s.torque for s in emu.servos if s.id not in silent)


def test_nothing_answering_at_all_says_what_to_check():
    from biped.bus.probe import COMMON_BAUDRATES
    from biped.errors import NothingAnswersError

    one = dataclasses.replace(OP3, servos=OP3.servos[:1])
    bus, _ = make_bus(one, faults=Faults(absent={one.servos[0].id, OP3.imu.id}))
    with bus, pytest.raises(NothingAnswersError) as err:
        bus.check()
    text = str(err.value)
    assert err.value.exit_code == 4 and "\n" not in text
    assert "the OpenCR (id 200) that switches it, its address 24" in text
    assert text.startswith("nothing answers on emulated at Protocol 2.0, 2000000 baud")
    assert ", ".join(map(str, COMMON_BAUDRATES)) in text
    for what in ("power", "cable", "config"):
        assert what in text
    assert bus.port.baudrate == 2_000_000  # set back after the probe
