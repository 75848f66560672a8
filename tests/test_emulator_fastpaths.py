"""The emulator's shortcuts answer as the general paths do: the CRC two bytes a step, the Fast
Sync Read answer in one buffer, the plain Goal Position write, the present values written
lazily (yet fixed at the first read of an instant), the answering servos kept between
packets."""

from __future__ import annotations

import random

import pytest

from biped.emulator import EmulatedChain, EmulatedServo
from biped.emulator.faults import Faults
from biped.protocol import packets as P
from biped.servo.models import MODELS, Item, model_by_name
from crc_reference import crc16 as reference_crc16

FAST_ANSWER = bytes.fromhex("FF FF FD 00 FE 19 00 55 00 03 A6 00 00 00 84 08"
                            "00 07 1F 08 00 00 16 CA 00 04 FF 03 00 00 D1 9E")


class Clock:
    def __init__(self) -> None:
        self.t = 10.0

    def __call__(self) -> float:
        return self.t


def chain_of(model: str, n: int = 3, **kw) -> tuple[Clock, EmulatedChain]:
    clock = Clock()
    spec = model_by_name(model)
    servos = [EmulatedServo(i, spec) for i in range(1, n + 1)]
    return clock, EmulatedChain(servos, protocol=spec.protocol, baudrate=1_000_000,
                                clock=clock, **kw)


def send(chain: EmulatedChain, protocol: float, sid: int, inst: int, params: bytes) -> list:
    """The status packets ``chain`` answers an instruction with, parsed."""
    out = b"".join(c.data for c in chain.transmit(P.build_instruction(protocol, sid, inst,
                                                                      params)))
    return P.PacketParser(protocol, status=True).feed(out)


@pytest.mark.parametrize("n", [0, 1, 2, 3, 7, 8, 64, 255, 1001])
def test_crc16_matches_the_bit_by_bit_reference_on_every_length_and_start(n):
    rng = random.Random(n)
    data = bytes(rng.randrange(256) for _ in range(n))
    assert P.crc16(data) == reference_crc16(data)
    assert P.crc16(bytearray(data)) == P.crc16(memoryview(data)) == P.crc16(list(data)) \
        == reference_crc16(data)
    cut = n // 3  # a CRC continued from the one of a first part is the CRC of the whole
    assert P.crc16(data[cut:], P.crc16(data[:cut])) == reference_crc16(data)


def test_fast_status_builds_the_emanual_example():
    parts = [(0, 3, (166).to_bytes(4, "little")), (0, 7, (2079).to_bytes(4, "little")),
             (0, 4, (1023).to_bytes(4, "little"))]
    assert P.build_fast_status(0x19, parts) == FAST_ANSWER


def test_fast_status_with_odd_data_lengths_keeps_the_running_crc():
    parts = [(0x80, 1, b"\x01\x02\x03"), (0, 2, b"\x04"), (7, 3, b"")]
    packet = P.build_fast_status(1 + 7 + 5 + 4, parts)
    offset = 8
    for error, sid, data in parts:
        end = offset + 2 + len(data)
        assert packet[offset:end] == bytes((error, sid)) + data
        assert packet[end] | packet[end + 1] << 8 == reference_crc16(packet[:end])
        offset = end + 2
    assert offset == len(packet)


@pytest.mark.parametrize("name", sorted(m.name for m in MODELS.values()))
def test_a_goal_write_does_what_the_same_goal_inside_a_longer_write_does(name):
    """The plain Goal Position write (the shortcut) and a write of Goal Position with a
    neighbouring item written as it is (the general path) leave the same registers, history
    and motion."""
    spec = model_by_name(name)
    goal = spec.reg(Item.GOAL_POSITION)
    before = [r for r in spec.table if r.address + r.size == goal.address and r.access == "RW"]
    after = [r for r in spec.table if r.address == goal.address + goal.size and r.access == "RW"]
    fast, general = EmulatedServo(1, spec), EmulatedServo(1, spec)
    t = 5.0
    for servo in (fast, general):
        assert servo.write(spec.reg(Item.TORQUE_ENABLE).address, b"\x01", t) == 0
    values = [spec.zero_position + 200, spec.max_position + 1, spec.zero_position - 300]
    if goal.signed:
        values.append(spec.min_position - 1)
    for value in values:
        t += 0.25
        data = value.to_bytes(goal.size, "little", signed=goal.signed)
        if before:
            start, size = before[0].address, before[0].size + goal.size
        else:
            start, size = goal.address, goal.size + after[0].size
        whole = bytearray(general.read(start, size, t)[1])
        whole[goal.address - start:goal.address - start + goal.size] = data
        assert fast.write(goal.address, data, t) == general.write(start, bytes(whole), t)
        t += 0.1
        assert fast.read(0, len(fast.mem), t) == general.read(0, len(general.mem), t)
    assert fast.history == general.history and len(fast.history) == 2
    assert [g for _, g in fast.history] == [spec.zero_position + 200, spec.zero_position - 300]


def test_the_present_values_are_those_of_the_first_read_at_an_instant():
    """A read of anything fixes every present value as of then: a change at the same instant
    (torque off) shows only from the next instant on."""
    clock, chain = chain_of("XM430-W350", 1)
    (servo,) = chain.servos
    servo.write(64, b"\x01", clock.t)
    servo.write(112, (50).to_bytes(4, "little"), clock.t)
    servo.write(116, (3000).to_bytes(4, "little"), clock.t)
    clock.t += 0.1
    assert servo.read(7, 1, clock.t) == (0, b"\x01")  # the ID: no present value in it
    servo.write(64, b"\x00", clock.t)  # torque off at the same instant
    # still moving: Moving 1, Moving Status profile ongoing (bit 1), rectangular (0x10)
    assert servo.read(122, 2, clock.t)[1] == b"\x01\x12"
    clock.t += 0.001
    assert servo.read(122, 2, clock.t)[1] == b"\x00\x00"  # torque off: no controller


def test_present_values_written_lazily_are_all_there_for_any_read():
    clock, chain = chain_of("XM430-W350", 1)
    (servo,) = chain.servos
    servo.write(64, b"\x01", clock.t)
    servo.write(116, (2100).to_bytes(4, "little"), clock.t)
    clock.t += 0.002
    position = servo.read(132, 4, clock.t)[1]  # the frame's read: position only
    whole = servo.read(120, 27, clock.t)[1]  # then everything around it
    assert whole[132 - 120:136 - 120] == position
    assert int.from_bytes(whole[128 - 120:132 - 120], "little", signed=True) > 0  # velocity
    assert whole[122 - 120] == 1  # moving
    assert whole[120 - 120] | whole[121 - 120] << 8 > 0  # realtime tick


def test_indirect_data_shows_a_present_value_not_yet_written():
    clock, chain = chain_of("XM430-W350", 1)
    (servo,) = chain.servos
    for k in range(4):  # Indirect Address 1..4 -> Present Position
        assert servo.write(168 + 2 * k, (132 + k).to_bytes(2, "little"), clock.t) == 0
    servo.write(64, b"\x01", clock.t)
    servo.write(116, (2500).to_bytes(4, "little"), clock.t)
    clock.t += 0.05
    indirect = servo.read(224, 4, clock.t)[1]  # Indirect Data 1..4 first
    assert indirect == servo.read(132, 4, clock.t)[1]
    assert int.from_bytes(indirect, "little") > 2048


def test_renumbered_and_absent_servos_are_seen_at_the_next_packet():
    """The chain keeps who answers between packets; an id change or a fault changes that."""
    clock, chain = chain_of("XM430-W350", 3)
    ping = P.Instruction.PING
    assert sorted(p.id for p in send(chain, 2.0, 0xFE, ping, b"")) == [1, 2, 3]
    assert send(chain, 2.0, 2, P.Instruction.WRITE, bytes((7, 0, 9)))[0].error == 0
    assert sorted(p.id for p in send(chain, 2.0, 0xFE, ping, b"")) == [1, 3, 9]
    chain.faults.absent.add(3)
    assert sorted(p.id for p in send(chain, 2.0, 0xFE, ping, b"")) == [1, 9]
    chain.faults.stop_answering(1, clock.t - chain.start + 1.0)
    assert sorted(p.id for p in send(chain, 2.0, 0xFE, ping, b"")) == [1, 9]
    clock.t += 1.0
    assert [p.id for p in send(chain, 2.0, 0xFE, ping, b"")] == [9]
    chain.faults = Faults()
    assert sorted(p.id for p in send(chain, 2.0, 0xFE, ping, b"")) == [1, 3, 9]


def test_fast_sync_read_answers_the_sync_written_goals_after_the_move():
    clock, chain = chain_of("XM430-W350", 3)
    send(chain, 2.0, 0xFE, P.Instruction.SYNC_WRITE,
         bytes((64, 0, 1, 0)) + b"".join(bytes((i, 1)) for i in (1, 2, 3)))
    goals = {1: 1000, 2: 2048, 3: 3100}
    send(chain, 2.0, 0xFE, P.Instruction.SYNC_WRITE, bytes((116, 0, 4, 0)) + b"".join(
        bytes((i,)) + g.to_bytes(4, "little") for i, g in goals.items()))
    clock.t += 2.0
    (answer,) = send(chain, 2.0, 0xFE, P.Instruction.FAST_SYNC_READ,
                     bytes((132, 0, 4, 0, 1, 2, 3)))
    parts = [answer.params[i:i + 8] for i in range(0, len(answer.params), 8)]
    assert [(p[0], p[1], int.from_bytes(p[2:6], "little")) for p in parts] == [
        (0, 1, 1000), (0, 2, 2048), (0, 3, 3100)]
