"""Dynamixel packets, Protocol 1.0 and 2.0: build, check, parse.

Facts from the ROBOTIS e-Manual ("Protocol 1.0", "Protocol 2.0"):

- 1.0: ``FF FF id len inst|err params chk``; ``len = params + 2``;
  ``chk = ~(id + len + inst + params) & 0xFF``; no byte stuffing.
- 2.0: ``FF FF FD 00 id len_l len_h inst [err] params crc_l crc_h``; ``len`` counts
  instruction, error (status only), params and the CRC; CRC-16 (polynomial 0x8005, initial
  value 0, no reflection) over everything before it, *after* byte stuffing: inside
  instruction..params every ``FF FF FD`` gets an extra ``FD``.
- 2.0 status packets carry instruction 0x55; their error byte is bit 7 "alert" (read
  Hardware Error Status) plus an error number in bits 0..6.
- Fast Sync Read / Fast Bulk Read answer with one packet from id 0xFE that holds, per servo,
  ``err id data crc_l crc_h``; each inner CRC is the running CRC of the packet so far, the last
  one is the packet's CRC, and that packet is not byte-stuffed.

Everything that parses raises only :mod:`biped.errors` classes (``CorruptPacketError``).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from types import MappingProxyType
from typing import Collection, Iterable, Mapping

from biped.errors import CorruptPacketError

__all__ = [
    "Instruction",
    "BROADCAST_ID",
    "MAX_ID",
    "STATUS",
    "crc16",
    "checksum",
    "stuff",
    "unstuff",
    "InstructionPacket",
    "StatusPacket",
    "build_instruction",
    "build_status",
    "build_fast_status",
    "parse_status",
    "parse_instruction",
    "PacketParser",
    "Damaged",
    "Error1",
    "Error2",
    "error_reasons",
    "hardware_error_reasons",
    "ERROR_NUMBERS_2",
    "ERROR_BITS_1",
    "HARDWARE_ERROR_BITS",
    "ALERT_BIT",
]

BROADCAST_ID = 0xFE
#: Highest unicast id by protocol: 2.0 reserves 253 (0xFD, it would start a stuffed header)
#: and 1.0 allows it (e-Manual "Protocol 2.0" / "Protocol 1.0": Packet ID).
MAX_ID: Mapping[float, int] = MappingProxyType({1.0: 0xFD, 2.0: 0xFC})
STATUS = 0x55
ALERT_BIT = 0x80
HEADER1 = b"\xff\xff"
HEADER2 = b"\xff\xff\xfd\x00"
MAX_LENGTH_2 = 1024  # the SDK's RXPACKET_MAX_LEN; a length field above it is garbage
MAX_LENGTH_1 = 250


class Instruction(enum.IntEnum):
    """Instruction bytes (e-Manual; 1.0 knows PING..FACTORY_RESET, SYNC_WRITE, BULK_READ)."""

    PING = 0x01
    READ = 0x02
    WRITE = 0x03
    REG_WRITE = 0x04
    ACTION = 0x05
    FACTORY_RESET = 0x06
    REBOOT = 0x08
    CLEAR = 0x10
    STATUS = 0x55
    SYNC_READ = 0x82
    SYNC_WRITE = 0x83
    FAST_SYNC_READ = 0x8A
    BULK_READ = 0x92
    BULK_WRITE = 0x93
    FAST_BULK_READ = 0x9A


class Error2(enum.IntEnum):
    """Protocol 2.0 status error numbers (bits 0..6 of the error byte: a number, not a mask)."""

    RESULT_FAIL = 1
    INSTRUCTION = 2
    CRC = 3
    DATA_RANGE = 4
    DATA_LENGTH = 5
    DATA_LIMIT = 6
    ACCESS = 7


class Error1(enum.IntFlag):
    """Protocol 1.0 status error bits (a mask)."""

    VOLTAGE = 0x01
    ANGLE_LIMIT = 0x02
    OVERHEATING = 0x04
    RANGE = 0x08
    CHECKSUM = 0x10
    OVERLOAD = 0x20
    INSTRUCTION = 0x40


#: Readable text of each :class:`Error2` number.
ERROR_NUMBERS_2: dict[int, str] = {
    1: "result fail (the instruction could not be processed)",
    2: "instruction error (undefined instruction, or action without reg write)",
    3: "CRC error (the instruction packet was damaged)",
    4: "data range error (value outside the item's range)",
    5: "data length error (write shorter than the item)",
    6: "data limit error (value outside the limit, e.g. goal beyond position limits)",
    7: "access error (read-only or undefined address, or EEPROM written with torque on)",
}

#: Protocol 1.0 status error bits (a mask).
ERROR_BITS_1: dict[int, str] = {
    0x01: "input voltage error",
    0x02: "angle limit error (goal outside CW/CCW angle limits)",
    0x04: "overheating",
    0x08: "range error (value out of range, or EEPROM locked)",
    0x10: "checksum error (the instruction packet was damaged)",
    0x20: "overload",
    0x40: "instruction error (undefined instruction, or action without reg write)",
}

#: Protocol 2.0 Hardware Error Status bits (X series, address 70).
HARDWARE_ERROR_BITS: dict[int, str] = {
    0x01: "input voltage error",
    0x02: "motor hall sensor error",
    0x04: "overheating",
    0x08: "motor encoder error",
    0x10: "electrical shock error",
    0x20: "overload",
}

#: Protocol 1.0 error bits that are hardware conditions (the rest are about the packet).
HARDWARE_BITS_1 = int(Error1.VOLTAGE | Error1.OVERHEATING | Error1.OVERLOAD)


# --- checksums ---------------------------------------------------------------------------


def _crc_table() -> tuple[int, ...]:
    table = []
    for i in range(256):
        crc = i << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) if crc & 0x8000 else (crc << 1)
        table.append(crc & 0xFFFF)
    return tuple(table)


_CRC_TABLE = _crc_table()
# Two bytes a step: after bytes a, b the register (H, L) is
#   ((T[h] & 0xFF) << 8) ^ T[L ^ b ^ (T[h] >> 8)]  with h = H ^ a,
# the two halves of T[h] kept as tables of their own (256 entries each: they stay in cache,
# where a 65536-entry table for a whole word at once does not while the physics runs).
_CRC_HIGH = tuple(t >> 8 for t in _CRC_TABLE)
_CRC_LOW = tuple((t & 0xFF) << 8 for t in _CRC_TABLE)


def crc16(data: bytes | bytearray | memoryview, crc: int = 0) -> int:
    """CRC-16 of Protocol 2.0 (poly 0x8005, MSB first, initial ``crc``, default 0)."""
    if type(data) is not bytes and type(data) is not bytearray:
        data = bytes(data)
    return _crc16_span(data, 0, len(data), crc)


def _crc16_span(buf: bytes | bytearray, start: int, end: int, crc: int) -> int:
    """:func:`crc16` continued from ``crc`` over ``buf[start:end]``."""
    table, high, low = _CRC_TABLE, _CRC_HIGH, _CRC_LOW
    pairs = iter(buf[start:end])
    for a, b in zip(pairs, pairs):  # an odd last byte is left out here ...
        h = (crc >> 8) ^ a
        crc = low[h] ^ table[(crc & 0xFF) ^ b ^ high[h]]
    if (end - start) & 1:  # ... and taken here
        crc = ((crc << 8) & 0xFFFF) ^ table[(crc >> 8) ^ buf[end - 1]]
    return crc


def checksum(body: bytes | bytearray) -> int:
    """Protocol 1.0 checksum of ``id len inst/err params``: ``~sum & 0xFF``."""
    return ~sum(body) & 0xFF


def stuff(data: bytes | bytearray) -> bytes:
    """Byte stuffing: after every ``FF FF FD`` in ``data`` insert one more ``FD``.

    ``data`` is the instruction..params part; the pattern is looked for in what has been
    written so far, so the packet header (``FF FF FD 00``, then id, length) never matches."""
    out = bytearray()
    for byte in bytes(data):
        out.append(byte)
        if byte == 0xFD and len(out) >= 3 and out[-2] == 0xFF and out[-3] == 0xFF:
            out.append(0xFD)
    return bytes(out)


def unstuff(data: bytes | bytearray) -> bytes:
    """Undo :func:`stuff`: every ``FF FF FD FD`` becomes ``FF FF FD``."""
    src = bytes(data)
    if b"\xff\xff\xfd\xfd" not in src:
        return src  # nothing stuffed, the usual case: no byte-by-byte copy
    out = bytearray()
    i = 0
    n = len(src)
    while i < n:
        byte = src[i]
        out.append(byte)
        i += 1
        if (byte == 0xFD and len(out) >= 3 and out[-2] == 0xFF and out[-3] == 0xFF
                and i < n and src[i] == 0xFD):
            i += 1  # drop the stuffed FD
    return bytes(out)


# --- packets -----------------------------------------------------------------------------


@dataclass(frozen=True)
class InstructionPacket:
    """A parsed instruction packet (what a servo receives)."""

    protocol: float
    id: int
    instruction: int
    params: bytes


@dataclass(frozen=True)
class StatusPacket:
    """A parsed status packet (what a servo answers)."""

    protocol: float
    id: int
    error: int
    params: bytes

    @property
    def alert(self) -> bool:
        """2.0: bit 7 set, read Hardware Error Status.  1.0: a hardware bit is set."""
        if self.protocol == 1.0:
            return bool(self.error & HARDWARE_BITS_1)
        return bool(self.error & ALERT_BIT)

    @property
    def reasons(self) -> list[str]:
        return error_reasons(self.protocol, self.error)


def _check_id(servo_id: int, protocol: float) -> None:
    top = MAX_ID[protocol]
    if not (0 <= servo_id <= top or servo_id == BROADCAST_ID):
        raise ValueError(f"id {servo_id} out of range; valid: 0..{top} or {BROADCAST_ID}")


def build_instruction(protocol: float, servo_id: int, instruction: int,
                      params: bytes | bytearray = b"") -> bytes:
    """The bytes of an instruction packet (stuffed and with CRC on 2.0)."""
    _check_id(servo_id, protocol)
    params = bytes(params)
    if protocol == 1.0:
        if len(params) + 2 > 255:
            raise ValueError("a Protocol 1.0 packet carries at most 253 parameter bytes")
        body = bytes((servo_id, len(params) + 2, int(instruction))) + params
        return HEADER1 + body + bytes((checksum(body),))
    return _frame2(servo_id, stuff(bytes((int(instruction),)) + params))


def build_status(protocol: float, servo_id: int, error: int,
                 params: bytes | bytearray = b"") -> bytes:
    """The bytes of a status packet as a servo sends it."""
    params = bytes(params)
    if protocol == 1.0:
        body = bytes((servo_id, len(params) + 2, error & 0xFF)) + params
        return HEADER1 + body + bytes((checksum(body),))
    return _frame2(servo_id, stuff(bytes((STATUS, error & 0xFF)) + params))


def build_fast_status(length: int, parts: Iterable[tuple[int, int, bytes]]) -> bytes:
    """The one status packet that answers a Fast Sync Read or Fast Bulk Read: from id 0xFE,
    length field ``length`` (the host's, from what it asked), then per servo that answers
    ``(error, id, data)`` of ``parts``: ``err id data crc_l crc_h``, where the CRC is the
    running CRC of the packet so far; the last is the packet's own CRC.  Not stuffed."""
    out = bytearray(HEADER2)
    out += bytes((BROADCAST_ID, length & 0xFF, length >> 8, STATUS))
    crc, done = 0, 0
    for error, servo_id, data in parts:
        out += bytes((error & 0xFF, servo_id))
        out += data
        end = len(out)
        crc = _crc16_span(out, done, end, crc)
        out += bytes((crc & 0xFF, crc >> 8))
        done = end  # the CRC goes on over the CRC bytes too
    return bytes(out)


def _frame2(servo_id: int, stuffed: bytes) -> bytes:
    length = len(stuffed) + 2
    if length > 0xFFFF:
        raise ValueError("packet too long for Protocol 2.0")
    head = HEADER2 + bytes((servo_id, length & 0xFF, length >> 8))
    packet = head + stuffed
    crc = crc16(packet)
    return packet + bytes((crc & 0xFF, crc >> 8))


def _split_one(data: bytes, protocol: float, who: int | None) -> tuple[int, int, bytes]:
    """Check one whole packet; return (id, first byte after length, unstuffed payload)."""
    if protocol == 1.0:
        if len(data) < 6 or data[:2] != HEADER1:
            raise CorruptPacketError(who, f"not a Protocol 1.0 packet ({len(data)} bytes)")
        length = data[3]
        if length < 2 or len(data) != length + 4:
            raise CorruptPacketError(who, f"length field {length} does not match "
                                          f"{len(data)} bytes")
        if checksum(data[2:-1]) != data[-1]:
            raise CorruptPacketError(who, "checksum mismatch")
        return data[2], data[4], data[5:-1]
    if len(data) < 10 or data[:4] != HEADER2:
        raise CorruptPacketError(who, f"not a Protocol 2.0 packet ({len(data)} bytes)")
    length = data[5] | (data[6] << 8)
    if length < 3 or len(data) != length + 7:
        raise CorruptPacketError(who, f"length field {length} does not match "
                                      f"{len(data)} bytes")
    crc = data[-2] | (data[-1] << 8)
    if _crc16_span(data, 0, len(data) - 2, 0) != crc:
        raise CorruptPacketError(who, "CRC mismatch")
    payload = unstuff(data[7:-2])
    return data[4], payload[0], payload[1:]


def parse_status(data: bytes | bytearray, protocol: float, *,
                 expect_id: int | None = None) -> StatusPacket:
    """Parse exactly one status packet.  Raises CorruptPacketError on any defect
    (header, length, checksum/CRC, instruction byte 0x55, wrong id)."""
    data = bytes(data)
    servo_id, first, rest = _split_one(data, protocol, expect_id)
    if protocol == 1.0:
        error, params = first, rest
        if error & 0x80:
            raise CorruptPacketError(expect_id, f"error byte 0x{error:02X} has bit 7 set")
    else:
        if first != STATUS:
            raise CorruptPacketError(expect_id, f"instruction 0x{first:02X} is not a status")
        if not rest:
            raise CorruptPacketError(expect_id, "status packet without error byte")
        error, params = rest[0], rest[1:]
    if expect_id is not None and servo_id != expect_id:
        raise CorruptPacketError(expect_id, f"answer came from id {servo_id}")
    return StatusPacket(protocol, servo_id, error, params)


def parse_instruction(data: bytes | bytearray, protocol: float) -> InstructionPacket:
    """Parse exactly one instruction packet (for tests and tools)."""
    servo_id, inst, params = _split_one(bytes(data), protocol, None)
    return InstructionPacket(protocol, servo_id, inst, params)


# --- stream parser -------------------------------------------------------------------------


@dataclass(frozen=True)
class Damaged:
    """A packet whose frame looked right but whose checksum/CRC did not match."""

    protocol: float
    id: int
    end: int  # offset of its last byte in the chunk that completed it


class PacketParser:
    """Incremental parser of a byte stream into packets; survives any bytes.

    ``feed(chunk)`` returns the packets completed by the chunk, each with ``end`` (offset of
    its last byte within the chunk) via :meth:`feed_with_offsets`.  Garbage is skipped one byte
    at a time until a plausible header; a packet whose checksum fails yields :class:`Damaged`
    and scanning resumes one byte after its header, so a good packet hidden behind garbage
    that looked like a header is still found.  ``status=True`` parses status packets instead
    of instruction packets.  ``drop_partial()`` forgets an incomplete packet (a servo's
    receive timeout).  ``lengths``: the only length fields taken for a header (a scanner that
    waits for ping answers passes ``{7}``, so garbage that looks like the start of a long packet
    does not hold back the answers behind it)."""

    def __init__(self, protocol: float, *, status: bool = False,
                 lengths: Collection[int] | None = None) -> None:
        if protocol not in (1.0, 2.0):
            raise ValueError(f"protocol {protocol!r}; valid: 1.0, 2.0")
        self.protocol = protocol
        self.status = status
        self._lengths = None if lengths is None else frozenset(lengths)
        self._max_id = MAX_ID[protocol]
        self._buf = bytearray()

    @property
    def pending(self) -> int:
        """Bytes held (an incomplete packet or the start of one)."""
        return len(self._buf)

    def drop_partial(self) -> None:
        """Give up on an incomplete packet: skip its first byte and rescan what follows."""
        if self._buf:
            del self._buf[0]
            self._scan_only()

    def feed(self, chunk: bytes) -> list:
        return [item for item, _ in self.feed_with_offsets(chunk)]

    def feed_with_offsets(self, chunk: bytes) -> list[tuple[object, int]]:
        base = len(self._buf)  # offset of chunk[0] within the buffer
        self._buf += chunk
        out: list[tuple[object, int]] = []
        consumed = 0  # bytes deleted from the front since the chunk was appended
        while True:
            skipped = self._sync()
            consumed += skipped
            if not self._buf:
                break
            need = self._frame_length()
            if need is None:  # header not plausible at position 0
                del self._buf[0]
                consumed += 1
                continue
            if need == 0 or len(self._buf) < need:
                break  # wait for more bytes
            frame = bytes(self._buf[:need])
            end_in_chunk = need - 1 - base + consumed
            item = self._decode(frame, end_in_chunk)
            if isinstance(item, Damaged):
                del self._buf[0]
                consumed += 1
            else:
                del self._buf[:need]
                consumed += need
            out.append((item, max(end_in_chunk, 0)))
        return out

    def _scan_only(self) -> None:
        while self._buf:
            self._sync()
            if self._buf and self._frame_length() is None:
                del self._buf[0]
                continue
            break

    def _sync(self) -> int:
        """Drop bytes up to the next possible header start; return how many."""
        buf = self._buf
        header = HEADER1 if self.protocol == 1.0 else b"\xff\xff\xfd"
        idx = buf.find(header)
        if idx < 0:
            # keep a tail that could be the start of a header
            keep = 0
            for k in range(min(len(header) - 1, len(buf)), 0, -1):
                if bytes(buf[-k:]) == header[:k]:
                    keep = k
                    break
            drop = len(buf) - keep
        else:
            drop = idx
        if drop:
            del buf[:drop]
        return drop

    def _frame_length(self) -> int | None:
        """Total frame length if the header at 0 is plausible, 0 if more bytes are needed to
        tell, None if it is not a header."""
        buf = self._buf
        if self.protocol == 1.0:
            if len(buf) < 4:
                return 0
            if buf[2] == 0xFF:  # FF FF FF ...: the header starts one later
                return None
            length = buf[3]
            if length < 2 or length > MAX_LENGTH_1:
                return None
            if self._lengths is not None and length not in self._lengths:
                return None
            return length + 4
        if len(buf) < 7:
            if len(buf) >= 4 and buf[3] != 0x00:
                return None
            return 0
        if buf[3] != 0x00:  # reserved byte (0xFD here would be a stuffed FF FF FD FD)
            return None
        servo_id = buf[4]
        if servo_id > self._max_id and servo_id != BROADCAST_ID:
            return None
        length = buf[5] | (buf[6] << 8)
        if length < 3 or length > MAX_LENGTH_2:
            return None
        if self._lengths is not None and length not in self._lengths:
            return None
        return length + 7

    def _decode(self, frame: bytes, end: int):
        protocol = self.protocol
        try:
            if self.status:
                if protocol == 2.0 and frame[4] == BROADCAST_ID:
                    # a fast read answer: keep it whole, it is not stuffed
                    crc = frame[-2] | (frame[-1] << 8)
                    if crc16(frame[:-2]) != crc:
                        raise CorruptPacketError(None, "CRC mismatch")
                    return StatusPacket(protocol, BROADCAST_ID, frame[8] if len(frame) > 10
                                        else 0, frame[8:-2])
                return parse_status(frame, protocol)
            return parse_instruction(frame, protocol)
        except CorruptPacketError:
            return Damaged(protocol, frame[2] if protocol == 1.0 else frame[4], end)


# --- errors --------------------------------------------------------------------------------


def error_reasons(protocol: float, error: int) -> list[str]:
    """Readable reasons for a status error byte ([] when it reports nothing)."""
    error &= 0xFF
    if protocol == 1.0:
        return [name for bit, name in ERROR_BITS_1.items() if error & bit]
    out = []
    number = error & 0x7F
    if number:
        out.append(ERROR_NUMBERS_2.get(number, f"unknown error number {number}"))
    if error & ALERT_BIT:
        out.append("hardware alert (read Hardware Error Status)")
    return out


def hardware_error_reasons(status: int) -> list[str]:
    """Readable reasons for the Protocol 2.0 Hardware Error Status register."""
    out = [name for bit, name in HARDWARE_ERROR_BITS.items() if status & bit]
    unknown = status & ~sum(HARDWARE_ERROR_BITS) & 0xFF
    if unknown:
        out.append(f"unknown hardware error bits 0x{unknown:02X}")
    return out
