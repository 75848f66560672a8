"""Every control-table item of every emulated model, read with the unmodified SDK, against
its initial value; and the write rules of the e-Manual, case by case."""

from __future__ import annotations

import dynamixel_sdk as sdk
import pytest

from biped.emulator import EmulatedChain, EmulatedPortHandler, EmulatedServo
from biped.protocol.packets import Error1, Error2
from biped.servo.models import MODELS, model_by_name

OK = sdk.COMM_SUCCESS


class Clock:
    def __init__(self) -> None:
        self.t = 50.0

    def __call__(self) -> float:
        return self.t


def make(model: str, ids=(1,), **kw):
    m = model_by_name(model)
    clock = Clock()
    baud = m.default_baudrate
    bus = EmulatedChain([EmulatedServo(i, m) for i in ids], protocol=m.protocol, baudrate=baud,
                        clock=clock, **kw)
    port = EmulatedPortHandler(bus)
    assert port.openPort() and port.setBaudRate(baud)
    return bus, port, sdk.PacketHandler(m.protocol), clock


def read(ph, port, sid, address, size):
    if size == 1:
        value, result, error = ph.read1ByteTxRx(port, sid, address)
    elif size == 2:
        value, result, error = ph.read2ByteTxRx(port, sid, address)
    else:
        value, result, error = ph.read4ByteTxRx(port, sid, address)
    assert (result, error) == (OK, 0), (address, size)
    return value


def write(ph, port, sid, address, size, value):
    raw = value & ((1 << (8 * size)) - 1)
    fn = {1: ph.write1ByteTxRx, 2: ph.write2ByteTxRx, 4: ph.write4ByteTxRx}[size]
    return fn(port, sid, address, raw)


# --- every item, as the SDK reads it ---------------------------------------------------------


@pytest.mark.parametrize("number", sorted(MODELS))
def test_the_sdk_reads_every_table_item_at_its_initial_value(number):
    m = MODELS[number]
    bus, port, ph, clock = make(m.name)
    for reg in m.table:
        if reg.name == "ID":
            want = 1
        else:
            want = reg.default & ((1 << (8 * reg.size)) - 1)
        assert read(ph, port, 1, reg.address, reg.size) == want, (m.name, reg.name)


# The initial values as the e-Manual pages list them (the list for the XM430-W350
# and the AX-12A, a few items of every other model).
EMANUAL = {
    "XM430-W350": {7: 1, 9: 250, 11: 3, 12: 255, 13: 2, 24: 10, 31: 80, 32: 160, 34: 95, 36: 885,
                   38: 1193, 40: 32767, 44: 350, 48: 4095, 63: 52, 76: 1920, 78: 100, 84: 800,
                   168: 224, 222: 251, 578: 634, 632: 661},
    "XM430-W210": {38: 1193, 44: 330, 60: 0, 76: 1920, 84: 800, 168: 224},
    "XL430-W250": {31: 72, 32: 140, 34: 60, 44: 265, 76: 1000, 80: 4000, 84: 640, 168: 224},
    "XM540-W270": {38: 2047, 44: 128, 56: 3, 57: 3, 58: 3, 84: 800},
    "MX-28(2.0)": {40: 32767, 44: 380, 84: 850, 12: 255},
    "MX-64(2.0)": {38: 1941, 40: 32767, 44: 435, 84: 850},
    "MX-28(1.0)": {4: 34, 8: 4095, 13: 160, 22: 1, 28: 32, 48: 0, 73: 0},
    "MX-64(1.0)": {4: 34, 13: 240, 28: 32, 70: 0},
    "AX-12A": {4: 1, 5: 250, 11: 70, 14: 1023, 17: 36, 18: 36, 26: 1, 27: 1, 28: 32, 29: 32,
               34: 1023, 47: 0, 48: 32},
    "AX-18A": {11: 75, 14: 983, 34: 983, 48: 32},
    "XL-320": {4: 3, 11: 2, 12: 65, 14: 90, 18: 3, 29: 32, 51: 32},
}


@pytest.mark.parametrize("name", sorted(EMANUAL))
def test_initial_values_are_the_emanual_ones(name):
    m = model_by_name(name)
    bus, port, ph, clock = make(name)
    sizes = {r.address: r.size for r in m.table}
    got = {a: read(ph, port, 1, a, sizes[a]) for a in EMANUAL[name]}
    assert got == EMANUAL[name]


def test_realtime_tick_counts_milliseconds_modulo_32768():
    bus, port, ph, clock = make("XM430-W350")
    t0 = read(ph, port, 1, 120, 2)
    clock.t += 0.25
    assert read(ph, port, 1, 120, 2) == t0 + 250
    clock.t += 40.0
    assert read(ph, port, 1, 120, 2) == (t0 + 40_250) % 32768
    bus, port, ph, clock = make("MX-28(1.0)")
    t0 = read(ph, port, 1, 50, 2)
    clock.t += 0.1
    assert read(ph, port, 1, 50, 2) == t0 + 100


# --- write rules -------------------------------------------------------------------------


def test_protocol_2_write_errors():
    bus, port, ph, clock = make("XM430-W350")
    assert write(ph, port, 1, 14, 1, 0) == (OK, Error2.ACCESS)  # no item at 14
    assert write(ph, port, 1, 59, 1, 0) == (OK, Error2.ACCESS)  # nor at 59 (before Shutdown)
    assert write(ph, port, 1, 132, 4, 0) == (OK, Error2.ACCESS)  # read-only
    assert write(ph, port, 1, 116, 2, 0) == (OK, Error2.DATA_LENGTH)  # half of an item
    assert write(ph, port, 1, 117, 4, 0) == (OK, Error2.DATA_LENGTH)  # straddles two
    assert write(ph, port, 1, 64, 1, 1) == (OK, 0)
    assert write(ph, port, 1, 31, 1, 70) == (OK, Error2.ACCESS)  # EEPROM with torque on
    assert write(ph, port, 1, 64, 1, 0) == (OK, 0)
    assert write(ph, port, 1, 31, 1, 70) == (OK, 0)  # torque off: EEPROM writable
    assert read(ph, port, 1, 31, 1) == 70


def test_protocol_1_write_errors_and_the_lock():
    bus, port, ph, clock = make("AX-12A")
    assert write(ph, port, 1, 19, 1, 0) == (OK, Error1.RANGE)  # no item at 19
    assert write(ph, port, 1, 36, 2, 0) == (OK, Error1.RANGE)  # read-only
    assert write(ph, port, 1, 31, 1, 1) == (OK, 0)  # 1.0 takes a byte of an item
    assert write(ph, port, 1, 24, 1, 1) == (OK, 0)  # torque on...
    assert write(ph, port, 1, 11, 1, 65) == (OK, 0)  # ...does not lock the EEPROM
    assert write(ph, port, 1, 47, 1, 1) == (OK, 0)  # Lock
    assert write(ph, port, 1, 11, 1, 60) == (OK, Error1.RANGE)
    assert write(ph, port, 1, 24, 1, 0) == (OK, 0)
    assert write(ph, port, 1, 11, 1, 60) == (OK, Error1.RANGE)  # torque off: still locked
    assert write(ph, port, 1, 47, 1, 0) == (OK, Error1.RANGE)  # only power off unlocks
    assert read(ph, port, 1, 11, 1) == 65
    bus.servo(1).power_cycle(clock.t)
    assert read(ph, port, 1, 47, 1) == 0 and read(ph, port, 1, 11, 1) == 65  # EEPROM kept
    assert write(ph, port, 1, 11, 1, 60) == (OK, 0)


@pytest.mark.parametrize("model,address", [("XM430-W350", 7), ("AX-12A", 3), ("XL-320", 3)])
def test_a_new_id_is_answered_from_the_old_one(model, address):
    bus, port, ph, clock = make(model, ids=(1, 2))
    # the SDK waits for an answer from the id it wrote to: it gets one
    assert ph.write1ByteTxRx(port, 1, address, 7) == (OK, 0)
    assert ph.ping(port, 7)[1] == OK
    assert ph.ping(port, 1)[1] == sdk.COMM_RX_TIMEOUT
    assert ph.write1ByteTxRx(port, 7, address, 2)[0] == OK  # a clash, as on a real bus
    assert sorted(s.id for s in bus.servos) == [2, 2]


@pytest.mark.parametrize("model,address", [("XM430-W350", 68), ("AX-12A", 16)])
def test_a_new_status_return_level_applies_from_the_next_instruction(model, address):
    bus, port, ph, clock = make(model)
    assert ph.write1ByteTxRx(port, 1, address, 1) == (OK, 0)  # answered: the old level 2
    assert ph.write1ByteTxRx(port, 1, address, 2)[0] == sdk.COMM_RX_TIMEOUT  # level 1
    assert ph.write1ByteTxRx(port, 1, address, 0) == (OK, 0)  # back at 2, answered
    assert read_silent(ph, port, address)


def read_silent(ph, port, address) -> bool:
    return ph.read1ByteTxRx(port, 1, address)[1] == sdk.COMM_RX_TIMEOUT


# --- indirect addresses ----------------------------------------------------------------


def test_indirect_data_mirrors_its_targets_both_ways():
    bus, port, ph, clock = make("XM430-W350")
    for k in range(4):  # Indirect Address 1..4 -> Goal Position 116..119
        assert write(ph, port, 1, 168 + 2 * k, 2, 116 + k) == (OK, 0)
    for k in range(4):  # Indirect Address 5..8 -> Present Position 132..135
        assert write(ph, port, 1, 176 + 2 * k, 2, 132 + k) == (OK, 0)
    assert write(ph, port, 1, 116, 4, 1500) == (OK, 0)  # direct write, indirect read
    assert read(ph, port, 1, 224, 4) == 1500
    assert write(ph, port, 1, 64, 1, 1) == (OK, 0)
    assert write(ph, port, 1, 224, 4, 2500) == (OK, 0)  # indirect write, direct read
    assert read(ph, port, 1, 116, 4) == 2500
    assert bus.servo(1).history[-1][1] == 2500
    clock.t += 5.0
    assert read(ph, port, 1, 228, 4) == 2500  # Present Position through Indirect Data 5..8
    # a write through the indirect data follows the target's rules
    assert write(ph, port, 1, 228, 4, 7) == (OK, Error2.ACCESS)  # Present Position is read-only
    assert write(ph, port, 1, 224, 2, 7) == (OK, Error2.DATA_LENGTH)  # half the goal
    assert write(ph, port, 1, 168, 2, 700) == (OK, Error2.DATA_RANGE)  # beyond 661
    sync = sdk.GroupSyncRead(port, ph, 224, 8)  # as the OP3 framework reads: one sync read
    sync.addParam(1)
    assert sync.txRxPacket() == OK
    assert (sync.getData(1, 224, 4), sync.getData(1, 228, 4)) == (2500, 2500)
    assert write(ph, port, 1, 578, 2, 65) == (OK, 0)  # the second block: LED through 634
    assert write(ph, port, 1, 634, 1, 1) == (OK, 0)
    assert read(ph, port, 1, 65, 1) == 1


# --- operating modes -------------------------------------------------------------------


def test_modes_the_emulator_cannot_move_in_are_refused_as_bad_values():
    bus, port, ph, clock = make("XM430-W350")
    for mode in (0, 5, 16, 2, 7):
        assert write(ph, port, 1, 11, 1, mode) == (OK, Error2.DATA_RANGE), mode
    assert read(ph, port, 1, 11, 1) == 3
    bus, port, ph, clock = make("XL430-W250")  # no current sensing: no current modes
    assert write(ph, port, 1, 11, 1, 0) == (OK, Error2.DATA_RANGE)
    bus, port, ph, clock = make("MX-64(1.0)")
    assert write(ph, port, 1, 70, 1, 1) == (OK, Error1.RANGE)  # torque control mode


def test_velocity_mode_turns_at_the_goal_velocity():
    bus, port, ph, clock = make("XM430-W350")
    assert write(ph, port, 1, 11, 1, 1) == (OK, 0)
    assert write(ph, port, 1, 104, 4, 400) == (OK, Error2.DATA_LIMIT)  # beyond Velocity Limit
    assert write(ph, port, 1, 104, 4, -100) == (OK, 0)
    assert write(ph, port, 1, 64, 1, 1) == (OK, 0)
    clock.t += 2.0
    steps = 100 * 0.229 / 60 * 4096 * 2.0
    assert _signed(read(ph, port, 1, 132, 4)) == pytest.approx(2048 - steps, abs=2)
    assert _signed(read(ph, port, 1, 128, 4)) == -100
    assert read(ph, port, 1, 122, 1) == 1


def _signed(raw: int) -> int:
    return raw - (1 << 32) if raw >= 1 << 31 else raw


def test_extended_position_mode_goes_beyond_one_turn():
    bus, port, ph, clock = make("XM430-W350")
    assert write(ph, port, 1, 11, 1, 4) == (OK, 0)
    assert write(ph, port, 1, 64, 1, 1) == (OK, 0)
    assert write(ph, port, 1, 116, 4, 10_000) == (OK, 0)
    assert write(ph, port, 1, 116, 4, 2_000_000) == (OK, Error2.DATA_LIMIT)
    clock.t += 10.0
    assert read(ph, port, 1, 132, 4) == 10_000
    assert read(ph, port, 1, 123, 1) & 0x01  # Moving Status: in position


def test_ax_wheel_mode_turns_at_moving_speed():
    bus, port, ph, clock = make("AX-12A")
    assert write(ph, port, 1, 6, 2, 0) == (OK, 0)
    assert write(ph, port, 1, 8, 2, 0) == (OK, 0)  # both angle limits 0: wheel mode
    assert write(ph, port, 1, 32, 2, 1023 | 0x400) == (OK, 0)  # full output, clockwise
    assert write(ph, port, 1, 24, 1, 1) == (OK, 0)
    before = read(ph, port, 1, 36, 2)
    clock.t += 0.1
    assert read(ph, port, 1, 36, 2) != before
    assert read(ph, port, 1, 38, 2) & 0x400  # Present Speed says clockwise
    bus, port, ph, clock = make("XL-320")
    assert write(ph, port, 1, 11, 1, 1) == (OK, 0)  # Control Mode 1: wheel
    assert write(ph, port, 1, 11, 1, 3) == (OK, Error2.DATA_RANGE)
