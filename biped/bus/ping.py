"""A Protocol 2.0 broadcast ping's replies, parsed: what both the scan
(:mod:`biped.bus.scanning`) and the probe of other settings (:mod:`biped.bus.probe`) read."""

from __future__ import annotations

from biped.protocol.packets import MAX_ID as _MAX_IDS
from biped.protocol.packets import Damaged, PacketParser, StatusPacket

__all__ = ["MAX_ID", "PING_REPLY_BYTES", "parse_ping_replies"]

MAX_ID = _MAX_IDS[2.0]  # the scan covers ids 0..252 on both protocols
PING_REPLY_BYTES = 14  # a Protocol 2.0 ping status packet
_PING_LENGTH = PING_REPLY_BYTES - 7  # its length field


def parse_ping_replies(buf: bytearray, found: dict[int, tuple[int, int | None]]) -> int:
    """Take every complete Protocol 2.0 ping status packet off the front of ``buf`` into
    ``found`` (id -> (model number, firmware)); keep an incomplete tail for the next bytes.

    The packet parser of :mod:`biped.protocol` does the work (one CRC, one parser for the
    whole project): noise before a header is dropped, a packet with a bad CRC is skipped
    byte by byte.  Returns how many corrupt packets were skipped.
    """
    parser = PacketParser(2.0, status=True, lengths=(_PING_LENGTH,))
    corrupt = 0
    for item in parser.feed(bytes(buf)):
        if isinstance(item, Damaged):
            corrupt += 1
        elif isinstance(item, StatusPacket) and len(item.params) == 3 and item.id <= MAX_ID:
            found[item.id] = (item.params[0] | (item.params[1] << 8), item.params[2])
    del buf[:len(buf) - parser.pending]
    return corrupt
