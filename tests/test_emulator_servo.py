"""The emulated servo's motion model and the wire timing, on a clock the test moves."""

from __future__ import annotations

import pytest

from biped.protocol import packets as P
from biped.emulator import EmulatedChain, EmulatedSerial, EmulatedServo
from biped.servo.models import Item, model_by_name


class Clock:
    def __init__(self) -> None:
        self.t = 10.0

    def __call__(self) -> float:
        return self.t


def one(model="XM430-W350", **kw):
    clock = Clock()
    servo = EmulatedServo(1, model_by_name(model))
    proto = model_by_name(model).protocol
    bus = EmulatedChain([servo], protocol=proto, baudrate=1_000_000, clock=clock, **kw)
    return clock, servo, bus


def steps_per_s(rpm: float, steps_per_rev: float = 4096.0) -> float:
    return rpm / 60.0 * steps_per_rev


def test_register_file_starts_from_the_model_table():
    servo = EmulatedServo(7, model_by_name("XM430-W350"))
    assert servo.get(Item.MODEL_NUMBER) == 1020
    assert servo.id == 7
    assert servo.get(Item.RETURN_DELAY_TIME) == 250
    assert servo.get(Item.OPERATING_MODE) == 3
    assert servo.get(Item.MAX_POSITION_LIMIT) == 4095
    assert servo.present_position == servo.goal_position == 2048
    assert servo.get(Item.PRESENT_TEMPERATURE) == 30


def test_position_moves_at_profile_velocity_and_moving_follows():
    clock, servo, bus = one()
    servo.write(112, (100).to_bytes(4, "little"), clock.t)  # 100 * 0.229 rpm
    servo.write(64, b"\x01", clock.t)
    servo.write(116, (3072).to_bytes(4, "little"), clock.t)
    speed = steps_per_s(100 * 0.229)
    clock.t += 0.1
    servo.update(clock.t)
    assert servo.present_position == pytest.approx(2048 + 0.1 * speed, abs=1)
    assert servo.get(Item.MOVING) == 1
    assert servo.get(Item.PRESENT_VELOCITY) == 100
    clock.t += 1.0
    servo.update(clock.t)
    assert servo.present_position == 3072
    assert servo.get(Item.MOVING) == 0 and servo.get(Item.PRESENT_VELOCITY) == 0


def test_without_profile_velocity_it_moves_at_no_load_speed_and_never_faster():
    clock, servo, bus = one()
    servo.write(64, b"\x01", clock.t)
    servo.write(116, (0).to_bytes(4, "little"), clock.t)
    clock.t += 0.2
    servo.update(clock.t)
    assert servo.present_position == pytest.approx(2048 - 0.2 * steps_per_s(46.0), abs=1)
    servo.write(112, (10_000).to_bytes(4, "little"), clock.t)  # asks for 2290 rpm
    before = servo.present_position
    clock.t += 0.1
    servo.update(clock.t)
    assert before - servo.present_position == pytest.approx(0.1 * steps_per_s(46.0), abs=1)


def test_time_based_profile_reaches_the_goal_in_the_profile_time():
    clock, servo, bus = one()
    servo.write(10, b"\x04", clock.t)  # drive mode: time-based profile
    servo.write(112, (500).to_bytes(4, "little"), clock.t)  # 500 ms
    servo.write(64, b"\x01", clock.t)
    servo.write(116, (2148).to_bytes(4, "little"), clock.t)
    clock.t += 0.25
    servo.update(clock.t)
    assert servo.present_position == pytest.approx(2098, abs=1)
    clock.t += 0.25
    servo.update(clock.t)
    assert servo.present_position == 2148


def test_torque_off_means_no_motion():
    clock, servo, bus = one()
    servo.write(116, (3000).to_bytes(4, "little"), clock.t)
    clock.t += 5.0
    servo.update(clock.t)
    assert servo.present_position == 2048 and servo.get(Item.MOVING) == 0


def test_ax12_moves_at_moving_speed_in_its_own_steps():
    clock, servo, bus = one("AX-12A")
    servo.write(32, (300).to_bytes(2, "little"), clock.t)  # 300 * 0.111 rpm
    servo.write(24, b"\x01", clock.t)
    servo.write(30, (1000).to_bytes(2, "little"), clock.t)
    clock.t += 0.1
    servo.update(clock.t)
    rev = 1024 * 360 / 300
    assert servo.present_position == pytest.approx(512 + 0.1 * steps_per_s(300 * 0.111, rev), abs=1)
    assert servo.get(Item.PRESENT_VELOCITY) == 300  # bit 10 clear: counter-clockwise
    servo.write(30, (0).to_bytes(2, "little"), clock.t)
    clock.t += 0.01
    servo.update(clock.t)
    assert servo.get(Item.PRESENT_VELOCITY) == 300 | 0x400  # clockwise sets bit 10


def test_temperature_rises_slowly_under_load():
    clock, servo, bus = one()
    servo.write(64, b"\x01", clock.t)
    servo.write(112, (1).to_bytes(4, "little"), clock.t)  # crawl, so it keeps moving
    servo.write(116, (4095).to_bytes(4, "little"), clock.t)
    clock.t += 10.0
    servo.update(clock.t)
    assert servo.get(Item.PRESENT_TEMPERATURE) == 30  # ten seconds change nothing
    clock.t += 1800.0
    servo.update(clock.t)
    hot = servo.get(Item.PRESENT_TEMPERATURE)
    assert 30 < hot < servo.get(Item.TEMPERATURE_LIMIT)
    servo.write(64, b"\x00", clock.t)
    clock.t += 3600.0
    servo.update(clock.t)
    assert servo.get(Item.PRESENT_TEMPERATURE) < hot  # cools without load


def test_wire_timing_answers_arrive_only_when_they_would():
    clock, servo, bus = one(wire_timing=True)
    serial = EmulatedSerial(bus, baudrate=1_000_000)
    byte = 10 / 1_000_000
    ping = P.build_instruction(2.0, 1, P.Instruction.PING)
    serial.write(ping)
    delay = 250 * 2e-6
    first_byte = clock.t + len(ping) * byte + delay + byte
    assert serial.in_waiting == 0
    clock.t = first_byte - 1e-7
    assert serial.in_waiting == 0 and serial.read(14) == b""
    clock.t = first_byte + 4.5 * byte
    assert serial.in_waiting == 5
    part = serial.read(100)
    assert len(part) == 5
    clock.t = first_byte + 13 * byte
    rest = serial.read(100)
    assert P.parse_status(part + rest, 2.0).params[:2] == (1020).to_bytes(2, "little")


def test_wire_timing_broadcast_ping_answers_one_after_another_with_return_delays():
    clock = Clock()
    m = model_by_name("XM430-W350")
    servos = [EmulatedServo(i, m) for i in (1, 2, 3)]
    servos[1].set(Item.RETURN_DELAY_TIME, 0)
    bus = EmulatedChain(servos, protocol=2.0, baudrate=2_000_000, clock=clock, wire_timing=True)
    chunks = bus.transmit(P.build_instruction(2.0, 0xFE, P.Instruction.PING))
    byte = 10 / 2_000_000
    t_rx = clock.t + 10 * byte
    assert chunks[0].t0 == pytest.approx(t_rx + 500e-6)
    assert chunks[1].t0 == pytest.approx(chunks[0].t_end)  # return delay 0
    assert chunks[2].t0 == pytest.approx(chunks[1].t_end + 500e-6)
    # the host's next packet waits until the wire is free
    later = bus.transmit(P.build_instruction(2.0, 2, P.Instruction.PING))
    assert later[0].t0 >= chunks[2].t_end + 10 * byte


def test_without_wire_timing_everything_is_there_at_once():
    clock, servo, bus = one()
    serial = EmulatedSerial(bus)
    serial.write(P.build_instruction(2.0, 1, P.Instruction.PING))
    assert serial.in_waiting == 14
    serial.reset_input_buffer()
    assert serial.in_waiting == 0


def test_parser_forgets_a_partial_packet_after_the_receive_timeout():
    clock, servo, bus = one()
    assert bus.transmit(bytes.fromhex("FF FF FD 00 01 40 00 02")) == []  # a stuck header
    clock.t += 0.05
    (chunk,) = bus.transmit(P.build_instruction(2.0, 1, P.Instruction.PING))
    assert P.parse_status(chunk.data, 2.0).id == 1


def test_goal_history_is_a_ring_that_reads_like_a_list():
    from biped.emulator.history import GoalHistory

    h = GoalHistory(3)
    assert not h and h == []
    for k in range(5):
        h.append(float(k), 100 + k)
    assert len(h) == 3 and h.dropped == 2
    assert h == [(2.0, 102), (3.0, 103), (4.0, 104)]
    assert h[0] == (2.0, 102) and h[-1] == (4.0, 104) and h[1:] == [(3.0, 103), (4.0, 104)]
    assert [g for _, g in h] == [102, 103, 104]
    with pytest.raises(IndexError):
        h[3]
    none = GoalHistory(0)
    none.append(1.0, 5)
    assert len(none) == 0 and none.dropped == 1


def test_a_servo_keeps_only_its_last_goals():
    clock, servo, bus = one()
    servo.history = type(servo.history)(4)
    for k in range(10):
        servo.write(116, (2000 + k).to_bytes(4, "little"), clock.t + k)
    assert [g for _, g in servo.history] == [2006, 2007, 2008, 2009]
    chain = EmulatedChain.from_config(_op3(), history=0)
    assert all(s.history.capacity == 0 for s in chain.servos)


def _op3():
    from biped.servo.config import load_config
    from pathlib import Path

    return load_config(Path(__file__).resolve().parents[1] / "config" / "servos.yaml")
