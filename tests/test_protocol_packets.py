"""biped.protocol.packets against the e-Manual's example packets and the SDK's own functions."""

from __future__ import annotations

import pytest
from dynamixel_sdk.protocol2_packet_handler import Protocol2PacketHandler
from hypothesis import given, settings
from hypothesis import strategies as st

from biped.protocol import packets as P
from biped.errors import CorruptPacketError


def h(text: str) -> bytes:
    return bytes.fromhex(text)


# (protocol, id, instruction, params, bytes on the wire) from the ROBOTIS e-Manual
INSTRUCTIONS = [
    (2.0, 1, P.Instruction.PING, "", "FF FF FD 00 01 03 00 01 19 4E"),
    (2.0, 0xFE, P.Instruction.PING, "", "FF FF FD 00 FE 03 00 01 31 42"),
    (2.0, 1, P.Instruction.READ, "84 00 04 00", "FF FF FD 00 01 07 00 02 84 00 04 00 1D 15"),
    (2.0, 1, P.Instruction.WRITE, "74 00 00 02 00 00",
     "FF FF FD 00 01 09 00 03 74 00 00 02 00 00 CA 89"),
    (2.0, 1, P.Instruction.REG_WRITE, "68 00 C8 00 00 00",
     "FF FF FD 00 01 09 00 04 68 00 C8 00 00 00 AE 8E"),
    (2.0, 1, P.Instruction.ACTION, "", "FF FF FD 00 01 03 00 05 02 CE"),
    (2.0, 1, P.Instruction.FACTORY_RESET, "01", "FF FF FD 00 01 04 00 06 01 A1 E6"),
    (2.0, 1, P.Instruction.REBOOT, "", "FF FF FD 00 01 03 00 08 2F 4E"),
    (2.0, 0xFE, P.Instruction.SYNC_READ, "84 00 04 00 01 02",
     "FF FF FD 00 FE 09 00 82 84 00 04 00 01 02 CE FA"),
    (2.0, 0xFE, P.Instruction.SYNC_WRITE, "74 00 04 00 01 96 00 00 00 02 AA 00 00 00",
     "FF FF FD 00 FE 11 00 83 74 00 04 00 01 96 00 00 00 02 AA 00 00 00 82 87"),
    (2.0, 0xFE, P.Instruction.BULK_READ, "01 90 00 02 00 02 92 00 01 00",
     "FF FF FD 00 FE 0D 00 92 01 90 00 02 00 02 92 00 01 00 1A 05"),
    (2.0, 0xFE, P.Instruction.BULK_WRITE, "01 20 00 02 00 A0 00 02 1F 00 01 00 50",
     "FF FF FD 00 FE 10 00 93 01 20 00 02 00 A0 00 02 1F 00 01 00 50 B7 68"),
    (2.0, 0xFE, P.Instruction.FAST_SYNC_READ, "84 00 04 00 03 07 04",
     "FF FF FD 00 FE 0A 00 8A 84 00 04 00 03 07 04 20 F2"),
    (1.0, 1, P.Instruction.PING, "", "FF FF 01 02 01 FB"),
    (1.0, 1, P.Instruction.READ, "2B 01", "FF FF 01 04 02 2B 01 CC"),
    (1.0, 0xFE, P.Instruction.WRITE, "03 01", "FF FF FE 04 03 03 01 F6"),
    (1.0, 1, P.Instruction.REG_WRITE, "1E F4 01", "FF FF 01 05 04 1E F4 01 E2"),
    (1.0, 0xFE, P.Instruction.ACTION, "", "FF FF FE 02 05 FA"),
    (1.0, 0, P.Instruction.FACTORY_RESET, "", "FF FF 00 02 06 F7"),
    (1.0, 0xFE, P.Instruction.SYNC_WRITE, "1E 04 00 10 00 50 01 01 20 02 60 03",
     "FF FF FE 0E 83 1E 04 00 10 00 50 01 01 20 02 60 03 67"),
    (1.0, 0xFE, P.Instruction.BULK_READ, "00 02 01 1E 02 02 24",
     "FF FF FE 09 92 00 02 01 1E 02 02 24 1D"),
]

# (protocol, id, error, params, bytes) status packets from the e-Manual
STATUSES = [
    (2.0, 1, 0, "06 04 26", "FF FF FD 00 01 07 00 55 00 06 04 26 65 5D"),  # XM430-W210 ping
    (2.0, 2, 0, "06 04 26", "FF FF FD 00 02 07 00 55 00 06 04 26 6F 6D"),
    (2.0, 1, 0, "A6 00 00 00", "FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0"),
    (2.0, 2, 0, "1F 08 00 00", "FF FF FD 00 02 08 00 55 00 1F 08 00 00 BA BE"),
    (2.0, 1, 0, "", "FF FF FD 00 01 04 00 55 00 A1 0C"),
    (2.0, 1, 0, "77 00", "FF FF FD 00 01 06 00 55 00 77 00 C3 69"),
    (2.0, 2, 0, "24", "FF FF FD 00 02 05 00 55 00 24 8B A9"),
    (1.0, 1, 0, "", "FF FF 01 02 00 FC"),
    (1.0, 1, 0, "20", "FF FF 01 03 00 20 DB"),
    (1.0, 0, 0, "", "FF FF 00 02 00 FD"),
    (1.0, 1, 0, "00 80", "FF FF 01 04 00 00 80 7A"),
    (1.0, 2, 0, "00 80", "FF FF 02 04 00 00 80 79"),
    (1.0, 1, 0x24, "", "FF FF 01 02 24 D8"),  # overload + overheating example
]

# e-Manual "Fast Sync Read" answer of ids 3, 7, 4 (Present Position 166, 2079, 1023)
FAST_ANSWER = h("FF FF FD 00 FE 19 00 55 00 03 A6 00 00 00 84 08"
                "00 07 1F 08 00 00 16 CA 00 04 FF 03 00 00 D1 9E")


@pytest.mark.parametrize("protocol,sid,inst,params,wire", INSTRUCTIONS)
def test_instruction_packets_match_the_emanual(protocol, sid, inst, params, wire):
    assert P.build_instruction(protocol, sid, inst, h(params)) == h(wire)
    parsed = P.parse_instruction(h(wire), protocol)
    assert (parsed.id, parsed.instruction, parsed.params) == (sid, inst, h(params))


@pytest.mark.parametrize("protocol,sid,error,params,wire", STATUSES)
def test_status_packets_match_the_emanual(protocol, sid, error, params, wire):
    assert P.build_status(protocol, sid, error, h(params)) == h(wire)
    status = P.parse_status(h(wire), protocol)
    assert (status.id, status.error, status.params) == (sid, error, h(params))


def test_fast_sync_read_answer_is_kept_whole_and_its_inner_crcs_are_running_crcs():
    (got,) = P.PacketParser(2.0, status=True).feed(FAST_ANSWER)
    assert isinstance(got, P.StatusPacket) and got.id == P.BROADCAST_ID
    # per servo: error, id, 4 data bytes, CRC of everything before it
    parts = [got.params[i:i + 8] for i in range(0, len(got.params), 8)]
    assert [(p[1], int.from_bytes(p[2:6], "little")) for p in parts] == [(3, 166), (7, 2079),
                                                                         (4, 1023)]
    for end in (14, 22):
        assert P.crc16(FAST_ANSWER[:end]) == FAST_ANSWER[end] | FAST_ANSWER[end + 1] << 8


def test_fast_answer_with_a_wrong_crc_is_damaged():
    bad = FAST_ANSWER[:-1] + bytes((FAST_ANSWER[-1] ^ 1,))
    assert isinstance(P.PacketParser(2.0, status=True).feed(bad)[0], P.Damaged)


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=64))
def test_crc16_equals_the_sdks(data):
    assert P.crc16(data) == Protocol2PacketHandler().updateCRC(0, list(data), len(data))


@settings(max_examples=200, deadline=None)
@given(st.lists(st.sampled_from([0x00, 0xFD, 0xFF, 0x55]), max_size=30))
def test_stuffing_matches_the_sdk_and_round_trips(params):
    wire = P.build_instruction(2.0, 1, P.Instruction.WRITE, bytes(params))
    # the SDK builds the same bytes
    n = len(params) + 3
    pkt = [0xFF, 0xFF, 0xFD, 0x00, 1, n & 0xFF, n >> 8, 0x03] + list(params) + [0, 0]
    sdk = Protocol2PacketHandler()
    pkt = sdk.addStuffing(pkt)
    total = (pkt[5] | pkt[6] << 8) + 7
    crc = sdk.updateCRC(0, pkt, total - 2)
    pkt[total - 2:total] = [crc & 0xFF, crc >> 8]
    assert wire == bytes(pkt[:total])
    assert P.unstuff(P.stuff(bytes(params))) == bytes(params)
    assert P.parse_instruction(wire, 2.0).params == bytes(params)
    out = P.stuff(bytes(params))  # every FF FF FD in it is followed by the stuffed FD
    assert all(out[i + 3:i + 4] == b"\xfd" for i in range(len(out) - 2)
               if out[i:i + 3] == b"\xff\xff\xfd")


def test_stuffed_example():
    assert P.stuff(h("FF FF FD 01")) == h("FF FF FD FD 01")
    assert P.unstuff(h("FF FF FD FD 01")) == h("FF FF FD 01")


@pytest.mark.parametrize("mutate", [
    lambda b: b[:-1] + bytes((b[-1] ^ 0x01,)),  # CRC
    lambda b: b[:5] + bytes((b[5] + 1,)) + b[6:],  # length
    lambda b: b"\x00" + b[1:],  # header
    lambda b: b[:-3],  # truncated
])
def test_parse_status_rejects_damaged_packets(mutate):
    good = h("FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0")
    with pytest.raises(CorruptPacketError):
        P.parse_status(mutate(good), 2.0)


def test_parse_status_checks_id_and_instruction():
    good = h("FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0")
    with pytest.raises(CorruptPacketError) as err:
        P.parse_status(good, 2.0, expect_id=2)
    assert err.value.servo_id == 2
    ping = h("FF FF FD 00 01 03 00 01 19 4E")  # an instruction, not a status
    with pytest.raises(CorruptPacketError):
        P.parse_status(ping, 2.0)
    with pytest.raises(CorruptPacketError):
        P.parse_status(h("FF FF 01 02 80 7C"), 1.0)  # bit 7 of a 1.0 error byte


def test_error_reasons_name_each_bit_and_number():
    assert P.error_reasons(2.0, 0) == []
    assert "access" in P.error_reasons(2.0, 7)[0]
    alert = P.error_reasons(2.0, 0x80 | 4)
    assert any("range" in r for r in alert) and any("Hardware Error Status" in r for r in alert)
    assert P.error_reasons(1.0, 0x24) == ["overheating", "overload"]
    assert len(P.error_reasons(1.0, 0x7F)) == 7
    assert P.hardware_error_reasons(0x20) == ["overload"]
    assert P.hardware_error_reasons(0x05) == ["input voltage error", "overheating"]


def test_stream_parser_finds_packets_in_garbage():
    ping = P.build_instruction(2.0, 1, P.Instruction.PING)
    read = P.build_instruction(2.0, 2, P.Instruction.READ, h("84 00 04 00"))
    parser = P.PacketParser(2.0)
    stream = b"\x00\xff\xff\xfd\xfd" + ping + b"\xff\xff" + read
    got = []
    for i in range(0, len(stream), 3):  # in small pieces
        got += parser.feed(stream[i:i + 3])
    assert [(p.id, p.instruction) for p in got] == [(1, 1), (2, 2)]


def test_stream_parser_reports_damaged_and_resyncs_inside_it():
    ping = P.build_instruction(2.0, 1, P.Instruction.PING)
    # a fake header whose length swallows the real packet: the CRC fails, the scan resumes
    fake = h("FF FF FD 00 05 0B 00 01")  # 18 bytes with the ping
    items = P.PacketParser(2.0).feed(fake + ping)
    assert isinstance(items[-1], P.InstructionPacket) and items[-1].id == 1
    assert any(isinstance(i, P.Damaged) and i.id == 5 for i in items)


def test_the_status_parser_gives_every_answer_of_a_broadcast_ping():
    answers = b"".join(P.build_status(2.0, i, 0, h("FC 03 2D")) for i in (1, 2, 3))
    got = P.PacketParser(2.0, status=True).feed(b"\x01" + answers + b"\xff")
    assert [s.id for s in got] == [1, 2, 3]
    assert all(s.params == h("FC 03 2D") for s in got)


def test_build_rejects_bad_ids():
    with pytest.raises(ValueError):
        P.build_instruction(2.0, 253, P.Instruction.PING)
    with pytest.raises(ValueError):
        P.build_instruction(1.0, 255, P.Instruction.PING)
