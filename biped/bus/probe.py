"""When nothing answers: which protocol and baud rate the servos on the port do answer at.

A robot that is silent at the config's settings is most often set to the other protocol or
another baud rate (or it is another robot: the wrong config).  :func:`probe` tries the other
protocol at the same baud rate first, then both protocols at the common baud rates, and
stops at the first setting where any servo answers; the port is set back to its own rate
afterwards.  Protocol 2.0 is probed with one broadcast ping per rate; Protocol 1.0 has none,
so each id is pinged (the config's ids, else ``PROBE_IDS_1``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Iterable, Sequence

from dynamixel_sdk import PacketHandler
from dynamixel_sdk import robotis_def as rd

from biped.bus.ping import MAX_ID, PING_REPLY_BYTES, parse_ping_replies
from biped.bus.port import Port, packet_timeout_ms
from biped.errors import NothingAnswersError

__all__ = ["COMMON_BAUDRATES", "Heard", "nothing_answers_error", "probe"]

#: the rates tried, most likely first: the OP3's and the AX-12A's factory 1 Mbaud, the X
#: series' factory 57600, then the other rates both families offer that the SDK can open
COMMON_BAUDRATES: tuple[int, ...] = (1_000_000, 57_600, 2_000_000, 115_200, 3_000_000,
                                     4_000_000, 9_600, 500_000)
#: ids pinged on Protocol 1.0 when no config names them (robots number their servos from 1)
PROBE_IDS_1: tuple[int, ...] = tuple(range(0, 32))
#: the longest a broadcast ping listens for at one rate when the ids are unknown
MAX_LISTEN_S = 0.5


@dataclass(frozen=True)
class Heard:
    """Servos that answered the probe, and at which setting."""

    protocol: float
    baudrate: int
    ids: tuple[int, ...]


def probe(port: Port, *, protocol: float, baudrate: int,
          ids: Iterable[int] | None = None) -> Heard | None:
    """The first setting other than (``protocol``, ``baudrate``) at which servos answer on
    ``port``, with their ids; None when none does.  ``ids``: the ids to expect (a config's),
    which makes it faster."""
    other = 1.0 if float(protocol) == 2.0 else 2.0
    expected = None if ids is None else sorted({int(i) for i in ids})
    tries = [(other, int(baudrate))] + [
        (p, b) for b in COMMON_BAUDRATES if b != int(baudrate) for p in (float(protocol), other)]
    try:
        for p, b in tries:
            if not port.setBaudRate(b):
                continue
            found = _listen2(port, b, expected) if p == 2.0 else _ping1(port, expected)
            if found:
                return Heard(p, b, tuple(sorted(found)))
        return None
    finally:
        port.setBaudRate(int(baudrate))


def _listen2(port: Port, baudrate: int, expected: Sequence[int] | None) -> set[int]:
    """Ids that answer one Protocol 2.0 broadcast ping (they answer in id order)."""
    ph = PacketHandler(2.0)
    tx = [0] * 10
    tx[4], tx[5], tx[6], tx[7] = rd.BROADCAST_ID, 3, 0, rd.INST_PING
    port.replies = 0
    if ph.txPacket(port, tx) != rd.COMM_SUCCESS:
        port.is_using = False
        return set()
    last = MAX_ID if expected is None else max(expected)
    listen_ms = packet_timeout_ms(baudrate, 10 + (last + 1) * PING_REPLY_BYTES,
                                  latency_ms=port.latency_ms, margin_ms=port.margin_ms,
                                  reply_delay_ms=port.reply_delay_ms, replies=last + 1)
    if expected is None:
        listen_ms = min(listen_ms, MAX_LISTEN_S * 1000.0)
    deadline = time.monotonic() + listen_ms / 1000.0
    buf = bytearray()
    found: dict[int, tuple[int, int | None]] = {}
    try:
        while time.monotonic() < deadline and port.port_error is None:
            chunk = port.readPort(max(port.getBytesAvailable(), PING_REPLY_BYTES))
            if chunk:
                buf.extend(chunk)
                parse_ping_replies(buf, found)
                if expected and set(expected) <= found.keys():
                    break
    finally:
        port.is_using = False
    return set(found)


def _ping1(port: Port, expected: Sequence[int] | None) -> set[int]:
    """Ids that answer a Protocol 1.0 ping; once one has, the rest are pinged to count them."""
    ph = PacketHandler(1.0)
    found: set[int] = set()
    for sid in expected if expected is not None else PROBE_IDS_1:
        port.replies = 1
        _, result, _ = ph.ping(port, sid)
        if result == rd.COMM_SUCCESS:
            found.add(sid)
        elif port.port_error is not None:
            break
    return found


def _ids_text(ids: Sequence[int]) -> str:
    """``1-20`` or ``1-3, 7`` for a sorted list of ids."""
    runs: list[list[int]] = []
    for i in ids:
        if runs and i == runs[-1][-1] + 1:
            runs[-1].append(i)
        else:
            runs.append([i])
    return ", ".join(str(r[0]) if len(r) == 1 else f"{r[0]}-{r[-1]}" for r in runs)


def nothing_answers_error(port_name: str, *, protocol: float, baudrate: int,
                          heard: Heard | None,
                          power_switch: str | None = None) -> NothingAnswersError:
    """The one-line error for a port on which nothing answered, saying what to check
    (``power_switch``: what switches the servos' power, e.g. the OP3's OpenCR)."""
    here = f"nothing answers on {port_name} at Protocol {protocol:.1f}, {baudrate} baud"
    if heard is not None:
        n = len(heard.ids)
        return NothingAnswersError(
            f"{here}, but {n} servo{'s' if n != 1 else ''} (id {_ids_text(heard.ids)}) "
            f"answer{'s' if n == 1 else ''} at Protocol {heard.protocol:.1f}, {heard.baudrate} "
            "baud: is this the robot's config? Use the config of that robot, or set its "
            f"bus.protocol: {heard.protocol:.1f} and bus.baudrate: {heard.baudrate} "
            f"(biped scan: --protocol {heard.protocol:.1f} --baud {heard.baudrate})")
    rates = ", ".join(str(b) for b in COMMON_BAUDRATES)
    return NothingAnswersError(
        f"{here}, nor at Protocol 1.0 or 2.0 at {rates} baud: check that the servos have "
        f"power (their LEDs flash once at power-on"
        + (f"; on this robot {power_switch} switches it, and the board's own power switch"
           if power_switch else "")
        + f"), the cable from the adapter to the "
        f"first servo, that {port_name} is the adapter the robot is on, and that this is "
        "the robot's config")
