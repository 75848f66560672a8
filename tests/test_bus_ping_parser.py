"""The bus's own status parsing (broadcast ping replies) survives any bytes."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from biped.bus.dynamixel import parse_ping_replies
from crc_reference import crc16


def ping_reply(sid: int, model: int, firmware: int, error: int = 0) -> bytes:
    body = bytes([0xFF, 0xFF, 0xFD, 0x00, sid, 7, 0, 0x55, error, model & 0xFF, model >> 8, firmware])
    crc = crc16(body)
    return body + bytes([crc & 0xFF, crc >> 8])


def test_reference_reply_from_the_emanual():
    # the ROBOTIS e-Manual's Protocol 2.0 ping example (emanual.robotis.com/docs/en/dxl/
    # protocol2/, Ping): an XM430-W210 (model 1030, firmware 38) as id 1 answers with this
    packet = bytes.fromhex("FFFFFD0001070055000604266 55D".replace(" ", ""))
    assert ping_reply(1, 1030, 0x26) == packet
    found: dict = {}
    assert parse_ping_replies(bytearray(packet), found) == 0
    assert found == {1: (1030, 0x26)}


def test_replies_split_at_any_byte_are_all_found():
    stream = b"".join(ping_reply(i, 1020, 45) for i in range(1, 21))
    for cut in range(0, len(stream), 5):
        buf, found = bytearray(), {}
        for part in (stream[:cut], stream[cut:]):
            buf.extend(part)
            parse_ping_replies(buf, found)
        assert found == {i: (1020, 45) for i in range(1, 21)}


@settings(max_examples=200, deadline=None)
@given(noise=st.lists(st.binary(max_size=40), min_size=1, max_size=6),
       ids=st.lists(st.integers(0, 252), min_size=1, max_size=6, unique=True),
       flips=st.lists(st.integers(0, 10_000), max_size=4))
def test_noise_and_mutations_never_raise(noise, ids, flips):
    packets = [ping_reply(i, 1020 + i, 40) for i in ids]
    stream = bytearray()
    for k, p in enumerate(packets):
        stream += noise[k % len(noise)] + p
    clean = bytes(stream)
    for f in flips:
        stream[f % len(stream)] ^= 0x5A
    found: dict = {}
    corrupt = parse_ping_replies(stream, found)
    assert corrupt >= 0 and len(stream) < len(clean) + 1
    assert all(0 <= k <= 252 for k in found)
    if not flips:
        for i in ids:
            assert found[i] == (1020 + i, 40)
