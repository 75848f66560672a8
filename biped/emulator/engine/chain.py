"""The packet engine of the emulated bus: bytes in, status packets out, with their times.

:meth:`EmulatedChain.transmit` takes the bytes the host writes and returns the answers as
:class:`Chunk` s: the bytes and when each arrives.  Without wire timing every answer is there
at once; with it each byte takes 10 bits at the baud rate, the host's bytes occupy the wire
too, and a servo starts answering its return delay time after the packet's last byte (and
after the servo before it has finished, for broadcast ping, sync and bulk read).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, Iterable

from biped.protocol.packets import (
    BROADCAST_ID,
    STATUS,
    Damaged,
    InstructionPacket,
    Instruction,
    PacketParser,
    build_status,
    crc16,
)
from biped.emulator.faults import Faults
from biped.emulator.servo import (
    B1_CHECKSUM,
    B1_INSTRUCTION,
    E2_CRC,
    E2_INSTRUCTION,
    E2_LENGTH,
    E2_RESULT_FAIL,
    EmulatedServo,
)

__all__ = ["EmulatedChain", "Chunk", "RX_TIMEOUT_S"]

#: A servo forgets an incomplete packet when no byte came for this long.
RX_TIMEOUT_S = 0.010

_READS = {Instruction.READ, Instruction.SYNC_READ, Instruction.FAST_SYNC_READ,
          Instruction.BULK_READ, Instruction.FAST_BULK_READ}


@dataclass(frozen=True)
class Chunk:
    """Bytes sent by the servos: byte ``i`` has fully arrived at ``t0 + (i + 1) * byte_time``."""

    t0: float
    byte_time: float
    data: bytes

    def arrived(self, now: float) -> int:
        """How many of the bytes have arrived by ``now``."""
        if self.byte_time <= 0:
            return len(self.data) if now >= self.t0 else 0
        n = int((now - self.t0) / self.byte_time + 1e-9)
        return max(0, min(len(self.data), n))

    @property
    def t_end(self) -> float:
        return self.t0 + len(self.data) * self.byte_time


class EmulatedChain:
    """A chain of emulated servos on one half-duplex line.

    ``servos``: :class:`EmulatedServo` s (ids unique); ``protocol`` 1.0 or 2.0; ``baudrate``
    the rate the servos are set to (their BAUD_RATE registers are set to it); ``wire_timing``
    makes bytes take 10 bits each; ``clock`` gives seconds (monotonic); ``faults`` see
    :class:`Faults`.  A servo answers only packets at its own baud rate and protocol.
    """

    def __init__(self, servos: Iterable[EmulatedServo], *, protocol: float, baudrate: int,
                 wire_timing: bool = False, clock: Callable[[], float] = time.monotonic,
                 faults: Faults | None = None,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        protocol = float(protocol)
        if protocol not in (1.0, 2.0):
            raise ValueError(f"protocol {protocol}; valid: 1.0, 2.0")
        if int(baudrate) <= 0:
            raise ValueError(f"baud rate {baudrate}; must be > 0")
        self.protocol = protocol
        self.baudrate = int(baudrate)
        self.wire_timing = bool(wire_timing)
        self.clock = clock
        self.sleep = sleep
        self.servos: list[EmulatedServo] = list(servos)
        ids = [s.id for s in self.servos]
        if len(set(ids)) != len(ids):
            raise ValueError(f"duplicate servo ids: {sorted(ids)}")
        self.start = clock()
        for s in self.servos:
            if s.baudrate != self.baudrate and s.model.baud_code(self.baudrate) is not None:
                s.set_baudrate(self.baudrate)
            s.update(self.start)
        self._parser = PacketParser(protocol)
        self._last_rx = self.start
        self._wire_free = self.start
        self.tx_end = self.start  # when the host's last byte is on the wire
        self.packets = 0  # instruction packets received (damaged ones too)
        self.vanished = False
        self._faults = Faults()
        self.faults = faults if faults is not None else Faults()

    # --- construction --------------------------------------------------------------------

    @classmethod
    def from_config(cls, config, *, pose: str = "rest", **kw) -> "EmulatedChain":
        """All servos of a :class:`biped.servo.config.RobotConfig` on the config's protocol
        and baud rate (keywords override, e.g. ``wire_timing``), standing at their rest
        position (``pose="rest"``) or at the model's zero position (``pose="zero"``)."""
        if pose not in ("rest", "zero"):
            raise ValueError(f"pose {pose!r}; valid: rest, zero")
        servos = [EmulatedServo(spec.id, spec.model,
                                position=spec.rest_position if pose == "rest" else None)
                  for spec in config.servos]
        kw.setdefault("protocol", config.bus.protocol)
        kw.setdefault("baudrate", config.bus.baudrate)
        return cls(servos, **kw)

    def __repr__(self) -> str:
        return (f"EmulatedChain({len(self.servos)} servos, ids {self.ids}, protocol {self.protocol},"
                f" {self.baudrate} baud{', wire timing' if self.wire_timing else ''})")

    @property
    def faults(self) -> Faults:
        return self._faults

    @faults.setter
    def faults(self, faults: Faults) -> None:
        self._faults = faults
        for servo_id, at_s, kind in faults.hardware:
            self.servo(servo_id).schedule_hardware_error(self.start + at_s, kind)

    def servo(self, servo_id: int) -> EmulatedServo:
        """The servo whose ID register is ``servo_id`` now."""
        for s in self.servos:
            if s.id == servo_id:
                return s
        raise KeyError(f"no emulated servo with id {servo_id}; ids: {sorted(self.ids)}")

    @property
    def ids(self) -> list[int]:
        return sorted(s.id for s in self.servos)

    def now(self) -> float:
        return self.clock()

    def elapsed(self) -> float:
        """Seconds since the bus was created (the time base of :class:`Faults`)."""
        return self.clock() - self.start

    def byte_time(self, baudrate: int | None = None) -> float:
        """Seconds per byte on the wire (0 without wire timing)."""
        return 10.0 / (baudrate or self.baudrate) if self.wire_timing else 0.0

    def port_gone(self) -> bool:
        """True once the port has vanished (see ``Faults.port_vanish_after_packets``)."""
        n = self._faults.port_vanish_after_packets
        if not self.vanished and n is not None and self.packets >= n:
            self.vanished = True
        return self.vanished

    def update(self, now: float | None = None) -> None:
        """Bring every servo's motion up to ``now``."""
        now = self.clock() if now is None else now
        for s in self.servos:
            s.update(now)

    # --- the wire ------------------------------------------------------------------------

    def transmit(self, data: bytes, *, now: float | None = None,
                 baudrate: int | None = None) -> list[Chunk]:
        """The host sends ``data`` at ``now`` (default: the clock); the answers."""
        now = self.clock() if now is None else now
        baud = int(baudrate or self.baudrate)
        bt = self.byte_time(baud)
        t0 = max(now, self._wire_free) if self.wire_timing else now
        if self._parser.pending and t0 - self._last_rx > RX_TIMEOUT_S:
            self._parser = PacketParser(self.protocol)  # a servo's receive timeout
        tx_end = t0 + len(data) * bt
        self.tx_end = tx_end
        self._last_rx = tx_end
        self._wire_free = tx_end
        out: list[Chunk] = []
        cursor = tx_end
        for item, end in self._parser.feed_with_offsets(bytes(data)):
            t_end = t0 + (end + 1) * bt
            self.packets += 1
            replies = self._dispatch(item, t_end, baud)
            cursor = max(cursor, t_end)
            for servo, payload in replies:
                if self._faults.drop():
                    continue
                if self._faults.corrupt():
                    payload = payload[:-1] + bytes((payload[-1] ^ 0xFF,))
                start = cursor + (servo.return_delay_s if self.wire_timing else 0.0)
                chunk = Chunk(start, bt, payload)
                cursor = chunk.t_end
                out.append(chunk)
        self._wire_free = max(self._wire_free, cursor)
        return out

    # --- instructions --------------------------------------------------------------------

    def _answering(self, now: float, baud: int) -> list[EmulatedServo]:
        f = self._faults
        out = []
        for s in self.servos:
            sid = s.id
            if sid in f.absent or s.model.protocol != self.protocol:
                continue
            stop = f.stops.get(sid)
            if stop is not None and now >= self.start + stop:
                continue
            if s.baudrate not in (None, baud):
                continue
            out.append(s)
        out.sort(key=lambda s: s.id)
        return out

    def _status(self, servo: EmulatedServo, error: int, params: bytes = b"") -> bytes:
        return build_status(self.protocol, servo.id, error | servo.status_error_bits(), params)

    def _dispatch(self, pkt, now: float, baud: int) -> list[tuple[EmulatedServo, bytes]]:
        servos = self._answering(now, baud)
        p2 = self.protocol == 2.0
        if isinstance(pkt, Damaged):
            for s in servos:  # the id byte as received; a status return level 0 stays silent
                if s.id == pkt.id and s.status_return_level >= 1:
                    return [(s, self._status(s, E2_CRC if p2 else B1_CHECKSUM))]
            return []
        assert isinstance(pkt, InstructionPacket)
        inst, params, target = pkt.instruction, pkt.params, pkt.id
        if inst == STATUS:
            return []  # another device's answer
        if target == BROADCAST_ID:
            return self._broadcast(inst, params, servos, now)
        servo = next((s for s in servos if s.id == target), None)
        if servo is None:
            return []
        servo.update(now)
        error, payload = self._unicast(servo, inst, params, now)
        level = servo.status_return_level
        if inst == Instruction.PING or (inst in _READS and level >= 1) or level >= 2:
            if isinstance(payload, _Prebuilt):
                return [(servo, bytes(payload))]
            return [(servo, self._status(servo, error, payload))]
        return []

    def _unicast(self, s: EmulatedServo, inst: int, params: bytes, now: float
                 ) -> tuple[int, bytes]:
        p2 = self.protocol == 2.0
        bad_inst = E2_INSTRUCTION if p2 else B1_INSTRUCTION
        bad_len = E2_LENGTH if p2 else B1_INSTRUCTION
        if inst == Instruction.PING:
            if p2:
                fw = s._rd(s._r_firmware_version)
                return 0, s.model.number.to_bytes(2, "little") + bytes((fw,))
            return 0, b""
        if inst == Instruction.READ:
            if p2:
                if len(params) != 4:
                    return bad_len, b""
                address = params[0] | params[1] << 8
                length = params[2] | params[3] << 8
            else:
                if len(params) != 2:
                    return bad_len, b""
                address, length = params[0], params[1]
            return s.read(address, length, now)
        if inst in (Instruction.WRITE, Instruction.REG_WRITE):
            head = 2 if p2 else 1
            if len(params) <= head:
                return bad_len, b""
            address = params[0] | (params[1] << 8 if p2 else 0)
            data = params[head:]
            if inst == Instruction.WRITE:
                return s.write(address, data, now), b""
            return s.reg_write(address, data, now), b""
        if inst == Instruction.ACTION:
            return s.action(now), b""
        if inst == Instruction.FACTORY_RESET:
            option = params[0] if (p2 and params) else 0xFF
            # answer first (from the old id), then reset
            status = self._status(s, 0)
            s.factory_reset(option, now)
            return 0, _Prebuilt(status)
        if inst == Instruction.REBOOT and p2:
            status = self._status(s, 0)
            s.reboot(now)
            return 0, _Prebuilt(status)
        if inst == Instruction.CLEAR and p2:
            if params[:1] == b"\x01" and s._rd(s._r_moving):
                return E2_RESULT_FAIL, b""
            return 0, b""
        return bad_inst, b""

    def _broadcast(self, inst: int, params: bytes, servos: list[EmulatedServo], now: float
                   ) -> list[tuple[EmulatedServo, bytes]]:
        p2 = self.protocol == 2.0
        if inst == Instruction.PING:
            return [(s, self._status(s, *self._unicast(s, inst, params, now))) for s in servos]
        if inst in (Instruction.WRITE, Instruction.REG_WRITE, Instruction.ACTION):
            for s in servos:
                self._unicast(s, inst, params, now)
            return []
        if inst == Instruction.FACTORY_RESET:
            if p2 and params[:1] == b"\xff":
                return []  # the e-Manual: broadcast "reset all" is not carried out
            for s in servos:
                s.factory_reset(params[0] if (p2 and params) else 0xFF, now)
            return []
        if inst == Instruction.REBOOT and p2:
            for s in servos:
                s.reboot(now)
            return []
        by_id = {s.id: s for s in servos}
        if inst == Instruction.SYNC_WRITE:
            head = 4 if p2 else 2
            if len(params) < head:
                return []
            address = params[0] | (params[1] << 8 if p2 else 0)
            length = (params[2] | params[3] << 8) if p2 else params[1]
            body = params[head:]
            if length == 0 or len(body) % (length + 1):
                return []  # malformed: every servo ignores it
            for i in range(0, len(body), length + 1):
                s = by_id.get(body[i])
                if s is not None:
                    s.write(address, body[i + 1:i + 1 + length], now)
            return []
        if inst == Instruction.BULK_WRITE and p2:
            i = 0
            while i + 5 <= len(params):
                sid = params[i]
                address = params[i + 1] | params[i + 2] << 8
                length = params[i + 3] | params[i + 4] << 8
                data = params[i + 5:i + 5 + length]
                if len(data) != length:
                    break
                s = by_id.get(sid)
                if s is not None:
                    s.write(address, data, now)
                i += 5 + length
            return []
        if inst in (Instruction.SYNC_READ, Instruction.FAST_SYNC_READ) and p2:
            if len(params) < 4:
                return []
            address = params[0] | params[1] << 8
            length = params[2] | params[3] << 8
            order = [(sid, address, length) for sid in params[4:]]
            if inst == Instruction.SYNC_READ:
                return self._reads(order, by_id, now)
            return self._fast_read(order, by_id, now)
        if inst in (Instruction.BULK_READ, Instruction.FAST_BULK_READ):
            order = []
            if p2:
                for i in range(0, len(params) - len(params) % 5, 5):
                    order.append((params[i], params[i + 1] | params[i + 2] << 8,
                                  params[i + 3] | params[i + 4] << 8))
            elif inst == Instruction.BULK_READ and params[:1] == b"\x00":
                body = params[1:]
                for i in range(0, len(body) - len(body) % 3, 3):
                    order.append((body[i + 1], body[i + 2], body[i]))
                # only the MX series knows bulk read on Protocol 1.0
                by_id = {k: v for k, v in by_id.items() if v.model.name.upper().startswith("MX")}
            else:
                return []
            if inst == Instruction.BULK_READ:
                return self._reads(order, by_id, now)
            if p2:
                return self._fast_read(order, by_id, now)
        return []  # unknown broadcast instruction: nobody answers

    def _reads(self, order, by_id, now) -> list[tuple[EmulatedServo, bytes]]:
        out = []
        seen = set()
        for sid, address, length in order:
            s = by_id.get(sid)
            if s is None or sid in seen:
                continue
            seen.add(sid)
            error, data = s.read(address, length, now)
            if s.status_return_level >= 1:
                out.append((s, self._status(s, error, data)))
        return out

    def _fast_read(self, order, by_id, now) -> list[tuple[EmulatedServo, bytes]]:
        """One status packet for all (e-Manual "Fast Sync Read"): per servo ``err id data
        crc`` where crc is the running CRC so far; the last one is the packet's CRC.  A
        servo that is absent or does not know the instruction leaves its part out, so the
        packet comes out short and the host sees it as corrupt."""
        length = 1 + sum(4 + n for _, _, n in order)
        buf = bytearray(b"\xff\xff\xfd\x00" + bytes((BROADCAST_ID, length & 0xFF, length >> 8,
                                                     STATUS)))
        first = None
        crc, done = 0, 0  # the running CRC, continued over the bytes added since (not O(n^2))
        for sid, address, n in order:
            s = by_id.get(sid)
            if s is None or not s.fast_read or s.status_return_level < 1:
                continue
            error, data = s.read(address, n, now)
            if error:
                data = bytes(n)
            buf += bytes(((error | s.status_error_bits()) & 0xFF, sid)) + data
            crc, done = crc16(buf[done:], crc), len(buf)
            buf += bytes((crc & 0xFF, crc >> 8))
            first = first or s
        if first is None:
            return []
        return [(first, bytes(buf))]


class _Prebuilt(bytes):
    """A status packet built before the instruction changed the servo (reboot, reset)."""
