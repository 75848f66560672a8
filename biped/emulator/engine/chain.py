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

from biped.emulator.faults import Faults
from biped.emulator.history import HISTORY_CAPACITY
from biped.emulator.servo import EmulatedServo
from biped.servo.models import Item
from biped.protocol.packets import (
    BROADCAST_ID,
    STATUS,
    Damaged,
    Error1,
    Error2,
    Instruction,
    InstructionPacket,
    PacketParser,
    build_fast_status,
    build_status,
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

    ``devices``: other devices on the line that are no servos (an
    :class:`~biped.emulator.opencr.EmulatedOpenCR`); they answer as a servo does, and are
    not in :attr:`servos`.  An OpenCR switches the servos' power: while it is off
    (``EmulatedOpenCR(power=False)``, or a write of 0 to its address 24) no servo hears or
    answers anything (their RAM is lost, torque off), and when it comes on every servo
    powers up as after a power cycle.
    """

    def __init__(self, servos: Iterable[EmulatedServo], *, protocol: float, baudrate: int,
                 wire_timing: bool = False, clock: Callable[[], float] = time.monotonic,
                 faults: Faults | None = None,
                 sleep: Callable[[float], None] = time.sleep, devices: Iterable = ()) -> None:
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
        self.devices: list = list(devices)
        ids = [s.id for s in self.servos + self.devices]
        if len(set(ids)) != len(ids):
            raise ValueError(f"duplicate servo ids: {sorted(ids)}")
        self.start = clock()
        for d in self.devices:
            if hasattr(d, "on_power"):
                d.on_power = self._power_switched
        for s in self.servos + self.devices:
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
        # who answers at a baud rate, but for the stops: (key, servos, by id); see _answering
        self._answer_cache: tuple | None = None

    # --- construction --------------------------------------------------------------------

    @classmethod
    def from_config(cls, config, *, pose: str = "rest", history: int = HISTORY_CAPACITY,
                    power: bool = True, imu_source=None, **kw) -> "EmulatedChain":
        """All servos of a :class:`biped.servo.config.RobotConfig` on the config's protocol
        and baud rate (keywords override, e.g. ``wire_timing``), standing in ``pose`` (a
        :class:`~biped.servo.poses.Pose` or its name): the rest pose (their rest positions),
        the home pose (the model's zero position; "zero" says the same) or the calibration
        pose (each at its offset), each keeping its last ``history`` goals (see
        :class:`~biped.emulator.history.GoalHistory`).
        The config's IMU (``config.imu``) is an emulated OpenCR at its id, the servos' power
        on at start unless ``power`` is False, its IMU reading ``imu_source`` (default: a
        robot standing still)."""
        from biped.servo.poses import Pose

        try:
            which = Pose.parse(pose) if isinstance(pose, str) else Pose(pose)
        except ValueError:
            valid = ", ".join(p.value for p in Pose)
            raise ValueError(f"pose {pose!r}; valid: {valid}") from None
        positions = {Pose.REST: lambda s: s.rest_position, Pose.HOME: lambda s: None,
                     Pose.CALIBRATION: lambda s: int(s.model.position_of(s.offset_deg))}[which]
        servos = [EmulatedServo(spec.id, spec.model, position=positions(spec), history=history)
                  for spec in config.servos]
        kw.setdefault("protocol", config.bus.protocol)
        kw.setdefault("baudrate", config.bus.baudrate)
        kw.setdefault("devices", imu_devices(config, power=power, source=imu_source))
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
        for d in self.devices:
            d.faults = faults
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

    def device(self, device_id: int):
        """The device (not a servo) whose id is ``device_id`` now."""
        for d in self.devices:
            if d.id == device_id:
                return d
        raise KeyError(f"no emulated device with id {device_id}; ids: "
                       f"{sorted(d.id for d in self.devices)}")

    @property
    def servo_power(self) -> bool:
        """Whether the servos have power: every power switch on the line is on."""
        return all(getattr(d, "power", True) for d in self.devices)

    def _power_switched(self, on: bool, now: float) -> None:
        """Power off: every servo's RAM is lost and its shaft limp (torque off); power back
        on: each boots as after a power cycle."""
        if on and not self.servo_power:
            return  # another switch still keeps it off
        for s in self.servos:
            s.power_cycle(now)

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
        for d in self.devices:
            d.update(now)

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
        """The servos that hear a packet at ``baud`` at ``now``, by id (do not change it)."""
        f = self._faults
        # Ids and baud rates change only with a servo's version (unique to it): the list is
        # kept until one does, or the servos, the absent ones or the baud rate change.
        key = (baud, self.protocol, frozenset(f.absent), [s.version for s in self.servos],
               [d.version for d in self.devices])
        cache = self._answer_cache
        if cache is None or cache[0] != key:
            out = []
            powered = self.servo_power
            for s in (self.servos if powered else []) + self.devices:
                if s.id in f.absent or s.model.protocol != self.protocol:
                    continue
                if s.baudrate not in (None, baud):
                    continue
                out.append(s)
            out.sort(key=lambda s: s.id)
            cache = self._answer_cache = (key, out, _by_id(out))
        out = cache[1]
        if f.stops:
            stopped = {sid for sid, at in f.stops.items() if now >= self.start + at}
            if stopped:
                return [s for s in out if s.id not in stopped]
        return out

    def _index(self, servos: list[EmulatedServo]) -> dict[int, EmulatedServo]:
        """``servos`` by id (the last of an id wins); kept for the list _answering keeps."""
        cache = self._answer_cache
        if cache is not None and servos is cache[1]:
            return cache[2]
        return _by_id(servos)

    def _status(self, servo: EmulatedServo, error: int, params: bytes = b"", *,
                sid: int | None = None) -> bytes:
        return build_status(self.protocol, servo.id if sid is None else sid,
                            error | servo.status_error_bits(), params)

    def _dispatch(self, pkt, now: float, baud: int) -> list[tuple[EmulatedServo, bytes]]:
        servos = self._answering(now, baud)
        if isinstance(pkt, Damaged):
            for s in servos:  # the id byte as received; a status return level 0 stays silent
                if s.id == pkt.id and s.status_return_level >= 1:
                    return [(s, self._status(s, Error2.CRC if self._p2 else Error1.CHECKSUM))]
            return []
        assert isinstance(pkt, InstructionPacket)
        inst, params, target = pkt.instruction, pkt.params, pkt.id
        if inst == STATUS:
            return []  # another device's answer
        if target == BROADCAST_ID:
            step = self._BROADCAST.get(inst) or (self._BROADCAST_2.get(inst) if self._p2
                                                 else None)
            return [] if step is None else step(self, params, servos, now)  # unknown: silence
        servo = next((s for s in servos if s.id == target), None)
        if servo is None:
            return []
        servo.update(now)
        # The servo answers from the id it was addressed by and at the status return level it
        # had when the packet came: a write that changes either takes effect from the next
        # instruction (how ROBOTIS's tools renumber servos and read the answer).
        answer_id, level = servo.id, servo.status_return_level
        error, payload = self._unicast(servo, inst, params, now)
        if inst == Instruction.PING or (inst in _READS and level >= 1) or level >= 2:
            if isinstance(payload, _Prebuilt):
                return [(servo, bytes(payload))]
            return [(servo, self._status(servo, error, payload, sid=answer_id))]
        return []

    @property
    def _p2(self) -> bool:
        return self.protocol == 2.0

    def _unicast(self, s: EmulatedServo, inst: int, params: bytes, now: float
                 ) -> tuple[int, bytes]:
        p2 = self._p2
        bad_inst = Error2.INSTRUCTION if p2 else Error1.INSTRUCTION
        bad_len = Error2.DATA_LENGTH if p2 else Error1.INSTRUCTION
        if inst == Instruction.PING:
            if p2:
                fw = s.firmware_version
                return 0, s.model.number.to_bytes(2, "little") + bytes((fw,))
            return 0, b""
        if inst == Instruction.READ:
            if len(params) != (4 if p2 else 2):
                return bad_len, b""
            address, length = _address_length(params, p2)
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
            status = self._status(s, 0)  # answer first (from the old id), then reset
            s.factory_reset(option, now)
            return 0, _Prebuilt(status)
        if inst == Instruction.REBOOT and p2:
            status = self._status(s, 0)
            s.reboot(now)
            return 0, _Prebuilt(status)
        if inst == Instruction.CLEAR and p2 and isinstance(s, EmulatedServo):
            if params[:1] == b"\x01" and s.get(Item.MOVING):
                return Error2.RESULT_FAIL, b""
            return 0, b""
        return bad_inst, b""

    # --- broadcast instructions: one step each; nobody answers unless it is a read ---------

    def _bc_ping(self, params, servos, now):
        return [(s, self._status(s, *self._unicast(s, Instruction.PING, params, now)))
                for s in servos]

    def _bc_each(self, params, servos, now, *, inst):
        for s in servos:
            self._unicast(s, inst, params, now)
        return []

    def _bc_write(self, params, servos, now):
        return self._bc_each(params, servos, now, inst=Instruction.WRITE)

    def _bc_reg_write(self, params, servos, now):
        return self._bc_each(params, servos, now, inst=Instruction.REG_WRITE)

    def _bc_action(self, params, servos, now):
        return self._bc_each(params, servos, now, inst=Instruction.ACTION)

    def _bc_factory_reset(self, params, servos, now):
        if self._p2 and params[:1] == b"\xff":
            return []  # the e-Manual: a broadcast "reset all" is not carried out
        option = params[0] if (self._p2 and params) else 0xFF
        for s in servos:
            s.factory_reset(option, now)
        return []

    def _bc_reboot(self, params, servos, now):
        for s in servos:
            s.reboot(now)
        return []

    def _bc_sync_write(self, params, servos, now):
        p2 = self._p2
        head = 4 if p2 else 2
        if len(params) < head:
            return []
        address = params[0] | (params[1] << 8 if p2 else 0)
        length = (params[2] | params[3] << 8) if p2 else params[1]
        body = params[head:]
        if length == 0 or len(body) % (length + 1):
            return []  # malformed: every servo ignores it
        by_id = self._index(servos)
        for i in range(0, len(body), length + 1):
            s = by_id.get(body[i])
            if s is not None:
                s.write(address, body[i + 1:i + 1 + length], now)
        return []

    def _bc_bulk_write(self, params, servos, now):
        by_id = self._index(servos)
        i = 0
        while i + 5 <= len(params):
            address, length = _address_length(params[i + 1:i + 5], True)
            data = params[i + 5:i + 5 + length]
            if len(data) != length:
                break
            s = by_id.get(params[i])
            if s is not None:
                s.write(address, data, now)
            i += 5 + length
        return []

    def _bc_sync_read(self, params, servos, now, *, fast=False):
        if len(params) < 4:
            return []
        address, length = _address_length(params[:4], True)
        order = [(sid, address, length) for sid in params[4:]]
        return (self._fast_read if fast else self._reads)(order, self._index(servos), now)

    def _bc_fast_sync_read(self, params, servos, now):
        return self._bc_sync_read(params, servos, now, fast=True)

    def _bc_bulk_read(self, params, servos, now, *, fast=False):
        if self._p2:
            order = [(params[i], *_address_length(params[i + 1:i + 5], True))
                     for i in range(0, len(params) - len(params) % 5, 5)]
            return (self._fast_read if fast else self._reads)(order, self._index(servos), now)
        if fast or params[:1] != b"\x00":
            return []
        body = params[1:]  # 1.0: length, id, address per servo
        order = [(body[i + 1], body[i + 2], body[i])
                 for i in range(0, len(body) - len(body) % 3, 3)]
        return self._reads(order, _by_id(s for s in servos if s.model.bulk_read), now)

    def _bc_fast_bulk_read(self, params, servos, now):
        return self._bc_bulk_read(params, servos, now, fast=True)

    _BROADCAST = {
        Instruction.PING: _bc_ping,
        Instruction.WRITE: _bc_write,
        Instruction.REG_WRITE: _bc_reg_write,
        Instruction.ACTION: _bc_action,
        Instruction.FACTORY_RESET: _bc_factory_reset,
        Instruction.SYNC_WRITE: _bc_sync_write,
        Instruction.BULK_READ: _bc_bulk_read,
    }
    _BROADCAST_2 = {  # Protocol 2.0 only
        Instruction.REBOOT: _bc_reboot,
        Instruction.BULK_WRITE: _bc_bulk_write,
        Instruction.SYNC_READ: _bc_sync_read,
        Instruction.FAST_SYNC_READ: _bc_fast_sync_read,
        Instruction.FAST_BULK_READ: _bc_fast_bulk_read,
    }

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
        parts = []
        first = None
        for sid, address, n in order:
            s = by_id.get(sid)
            if s is None or not s.fast_read or s.status_return_level < 1:
                continue
            error, data = s.read(address, n, now)
            parts.append((error | s.status_error_bits(), sid, bytes(n) if error else data))
            if first is None:
                first = s
        if first is None:
            return []
        return [(first, build_fast_status(1 + sum(4 + n for _, _, n in order), parts))]


def imu_devices(config, *, power: bool = True, source=None) -> list:
    """The emulated devices of ``config``'s IMU (an OpenCR at its id), or none."""
    imu = getattr(config, "imu", None)
    if imu is None:
        return []
    from biped.emulator.opencr import EmulatedOpenCR, at_rest

    return [EmulatedOpenCR(imu.id, spec=imu.model, power=power, source=source or at_rest)]


def _address_length(params: bytes, p2: bool) -> tuple[int, int]:
    if p2:
        return params[0] | params[1] << 8, params[2] | params[3] << 8
    return params[0], params[1]


def _by_id(servos) -> dict[int, EmulatedServo]:
    return {s.id: s for s in servos}


class _Prebuilt(bytes):
    """A status packet built before the instruction changed the servo (reboot, reset)."""
