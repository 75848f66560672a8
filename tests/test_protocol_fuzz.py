"""Fuzz: random and mutated packets at the emulator's parser and at biped.protocol.packets's
status parsing.  Nothing but biped.errors classes may come out, and the emulator keeps
answering good packets afterwards."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from biped.bus.errors import status_error
from biped.protocol import packets as P
from biped.emulator import EmulatedChain, EmulatedServo
from biped.errors import BipedError
from biped.servo.models import Item, model_by_name

SETTINGS = settings(max_examples=200, deadline=None)


def _valid_packets(protocol: float) -> list[bytes]:
    inst = P.Instruction
    out = [
        P.build_instruction(protocol, 1, inst.PING),
        P.build_instruction(protocol, 0xFE, inst.PING),
        P.build_status(protocol, 1, 0, bytes.fromhex("FF FF FD 00 06 04")),
        P.build_status(protocol, 2, 0x80 if protocol == 2.0 else 0x20, b"\x01\x02"),
    ]
    if protocol == 2.0:
        out += [
            P.build_instruction(2.0, 1, inst.READ, bytes.fromhex("84 00 04 00")),
            P.build_instruction(2.0, 1, inst.WRITE, bytes.fromhex("74 00 FF FF FD 00")),
            P.build_instruction(2.0, 0xFE, inst.SYNC_READ, bytes.fromhex("84 00 04 00 01 02")),
            P.build_instruction(2.0, 0xFE, inst.FAST_SYNC_READ, bytes.fromhex("84 00 04 00 01 02")),
            P.build_instruction(2.0, 0xFE, inst.SYNC_WRITE,
                                bytes.fromhex("74 00 04 00 01 00 08 00 00 02 00 08 00 00")),
            P.build_instruction(2.0, 0xFE, inst.BULK_READ, bytes.fromhex("01 84 00 04 00")),
            P.build_instruction(2.0, 0xFE, inst.BULK_WRITE, bytes.fromhex("01 41 00 01 00 01")),
            P.build_instruction(2.0, 1, inst.REG_WRITE, bytes.fromhex("41 00 01")),
            P.build_instruction(2.0, 1, inst.ACTION),
            P.build_instruction(2.0, 1, inst.REBOOT),
            P.build_instruction(2.0, 1, inst.FACTORY_RESET, b"\x02"),
        ]
    else:
        out += [
            P.build_instruction(1.0, 1, inst.READ, bytes((36, 2))),
            P.build_instruction(1.0, 1, inst.WRITE, bytes((30, 0, 2))),
            P.build_instruction(1.0, 0xFE, inst.SYNC_WRITE, bytes((30, 2, 1, 0, 2, 2, 0, 2))),
            P.build_instruction(1.0, 0xFE, inst.BULK_READ, bytes((0, 2, 1, 36))),
            P.build_instruction(1.0, 1, inst.REG_WRITE, bytes((25, 1))),
            P.build_instruction(1.0, 0xFE, inst.ACTION),
        ]
    return out


@st.composite
def mutated(draw, protocol: float) -> bytes:
    data = bytearray(draw(st.sampled_from(_valid_packets(protocol))))
    for _ in range(draw(st.integers(0, 4))):
        op = draw(st.sampled_from(["flip", "insert", "delete", "truncate", "dup"]))
        if not data:
            break
        i = draw(st.integers(0, len(data) - 1))
        if op == "flip":
            data[i] ^= draw(st.integers(1, 255))
        elif op == "insert":
            data.insert(i, draw(st.sampled_from([0x00, 0xFD, 0xFE, 0xFF, 0x55])))
        elif op == "delete":
            del data[i]
        elif op == "truncate":
            del data[i:]
        else:
            data += data[:i]
    return bytes(data)


def streams(protocol: float):
    return st.lists(st.one_of(st.binary(max_size=40), mutated(protocol)), max_size=6)


def _only_biped_errors(fn, *args, **kw):
    try:
        fn(*args, **kw)
    except BipedError:
        pass  # the project's own error: allowed
    # anything else propagates and fails the test


def _bus(protocol: float, clock):
    model = model_by_name("XM430-W350" if protocol == 2.0 else "MX-28(1.0)")
    servos = [EmulatedServo(i, model) for i in (1, 2)]
    return EmulatedChain(servos, protocol=protocol, baudrate=1_000_000, clock=clock)


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


@SETTINGS
@given(st.sampled_from([1.0, 2.0]), st.data())
def test_status_parsing_raises_only_project_errors(protocol, data):
    for chunk in data.draw(streams(protocol)):
        _only_biped_errors(P.parse_status, chunk, protocol)
        _only_biped_errors(P.parse_status, chunk, protocol, expect_id=1)
        _only_biped_errors(P.parse_instruction, chunk, protocol)
        for status in P.PacketParser(protocol, status=True).feed(chunk):
            if not isinstance(status, P.StatusPacket):
                continue
            err = status_error(status.error, status.id, status.protocol)
            assert err is None or isinstance(err, BipedError)
            assert isinstance(status.reasons, list)


@SETTINGS
@given(st.sampled_from([1.0, 2.0]), st.booleans(), st.data())
def test_stream_parser_never_raises_on_any_bytes(protocol, status, data):
    parser = P.PacketParser(protocol, status=status)
    for chunk in data.draw(streams(protocol)):
        for item, end in parser.feed_with_offsets(chunk):
            assert isinstance(item, (P.InstructionPacket, P.StatusPacket, P.Damaged))
            assert 0 <= end < max(len(chunk), 1)
    parser.drop_partial()


@SETTINGS
@given(st.sampled_from([1.0, 2.0]), st.data())
def test_emulator_survives_any_bytes_and_still_answers(protocol, data):
    clock = Clock()
    bus = _bus(protocol, clock)
    for chunk in data.draw(streams(protocol)):
        _only_biped_errors(bus.transmit, chunk)
        clock.t += 0.001
    clock.t += 0.05  # longer than a servo's receive timeout: it drops any half packet
    for sid, s in zip((1, 2), bus.servos):  # garbage may have renumbered or muted them
        s.set(Item.ID, sid)
        s.set_baudrate(1_000_000)
        s.set(Item.STATUS_RETURN_LEVEL, 2)
    chunks = bus.transmit(P.build_instruction(protocol, 2, P.Instruction.PING))
    statuses = [P.parse_status(c.data, protocol) for c in chunks]
    assert [s.id for s in statuses] == [2]
