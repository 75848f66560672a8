"""One emulated Dynamixel servo: a register file built from the model table, and a motion
(:mod:`biped.emulator.motion`: an ideal joint, or a simulated robot's) asked lazily at the
times the packets come (no threads).

The servo knows nothing about packets; :mod:`biped.emulator.engine.chain` turns packets into
calls of :meth:`EmulatedServo.read` / :meth:`EmulatedServo.write` and builds the status
packets.  Both return an *error* value in the protocol's own encoding (2.0: an error number
0..7, 1.0: a bit mask) so the engine can put it in the status packet as it is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from biped.emulator.motion import Motion, ProfileMotion
from biped.servo.models import BAUD_CODES, Item, ModelSpec, Register

__all__ = ["EmulatedServo", "HARDWARE_KINDS"]

# Protocol 2.0 error numbers
E2_RESULT_FAIL, E2_INSTRUCTION, E2_CRC, E2_RANGE, E2_LENGTH, E2_LIMIT, E2_ACCESS = range(1, 8)
# Protocol 1.0 error bits
B1_VOLTAGE, B1_ANGLE, B1_OVERHEAT, B1_RANGE, B1_CHECKSUM, B1_OVERLOAD, B1_INSTRUCTION = (
    0x01, 0x02, 0x04, 0x08, 0x10, 0x20, 0x40)

#: fault kind -> (2.0 Hardware Error Status bit, 1.0 error bit)
HARDWARE_KINDS: dict[str, tuple[int, int]] = {
    "voltage": (0x01, B1_VOLTAGE),
    "overheating": (0x04, B1_OVERHEAT),
    "encoder": (0x08, 0),
    "electrical_shock": (0x10, 0),
    "overload": (0x20, B1_OVERLOAD),
}

AMBIENT_C = 30.0
HEAT_TAU_S = 600.0  # temperature follows load with this time constant ("rises slowly")
HEAT_RISE_C = 30.0  # equilibrium rise at full load


@dataclass(frozen=True)
class _Slot:
    item: Item
    reg: Register


class _Reg:
    """Address, size and sign of one item, for the hot paths (no Enum hashing)."""

    __slots__ = ("address", "size", "signed", "end", "mask", "half")

    def __init__(self, reg: Register) -> None:
        self.address = reg.address
        self.size = reg.size
        self.signed = reg.signed
        self.end = reg.address + reg.size
        self.mask = (1 << (8 * reg.size)) - 1
        self.half = 1 << (8 * reg.size - 1)


_HOT = ("ID", "BAUD_RATE", "RETURN_DELAY_TIME", "STATUS_RETURN_LEVEL", "TORQUE_ENABLE",
        "GOAL_POSITION", "PRESENT_POSITION", "PRESENT_VELOCITY", "PRESENT_LOAD",
        "PRESENT_TEMPERATURE", "MOVING", "HOMING_OFFSET", "PROFILE_VELOCITY", "MOVING_SPEED",
        "DRIVE_MODE", "HARDWARE_ERROR_STATUS", "FIRMWARE_VERSION", "MIN_POSITION_LIMIT",
        "MAX_POSITION_LIMIT", "OPERATING_MODE", "TORQUE_LIMIT", "PWM_LIMIT", "CURRENT_LIMIT",
        "GOAL_CURRENT")


class EmulatedServo:
    """A servo of ``model`` with id ``id``.

    Public state for tests: :attr:`history` (list of ``(t, goal)`` for every goal position
    accepted, ``t`` on the bus clock), :attr:`hardware_error` (2.0 Hardware Error Status or
    1.0 error bits latched by a fault), :attr:`fast_read` (answers Fast Sync/Bulk Read),
    :meth:`get` / :meth:`set` of any item by :class:`Item`.
    """

    def __init__(self, id: int, model: ModelSpec, *, position: int | None = None,
                 fast_read: bool | None = None, ambient_c: float = AMBIENT_C,
                 motion: Motion | None = None) -> None:
        self.model = model
        self.protocol = float(model.protocol)
        self.mem = bytearray(model.control_table_size)
        self._slots: dict[int, _Slot] = {}  # start address -> item (first item at an address)
        self._owner: list[int | None] = [None] * model.control_table_size  # byte -> start
        for item, reg in sorted(model.registers.items(), key=lambda kv: kv[1].address):
            if reg.address in self._slots:  # e.g. PRESENT_LOAD / PRESENT_CURRENT share 126
                continue
            self._slots[reg.address] = _Slot(item, reg)
            for a in range(reg.address, min(reg.address + reg.size, len(self.mem))):
                self._owner[a] = reg.address
        for name in _HOT:
            reg = model.registers.get(Item[name])
            setattr(self, "_r_" + name.lower(), None if reg is None else _Reg(reg))
        series = getattr(model, "series", None)
        self._baud_of_code = {c: b for b, c in BAUD_CODES.get(series, {}).items()}
        ram = [r.address for r in model.registers.values() if not r.eeprom]
        self.ram_start = min(ram) if ram else 0
        self.ambient_c = ambient_c
        self._steps_per_rev = model.resolution * 360.0 / model.range_deg
        self._unsigned_speed = self.protocol == 1.0 or not (
            model.has(Item.PRESENT_VELOCITY) and model.reg(Item.PRESENT_VELOCITY).signed)
        if fast_read is None:  # X430/X540/X330 firmware >= 45 know Fast Sync/Bulk Read
            fast_read = self.protocol == 2.0 and model.name.upper().startswith("X") \
                and not model.name.upper().startswith("XL-320")
        self.fast_read = bool(fast_read)
        self.history: list[tuple[float, int]] = []
        self.hardware_error = 0
        self._shutdown = False  # torque dropped by a hardware error; only a reboot clears it
        self._pending_faults: list[tuple[float, str]] = []
        self.registered: tuple[int, bytes] | None = None
        self._t: float | None = None
        self._factory_reset(keep_id=False, keep_baud=False)
        self.set(Item.ID, id)
        start = model.zero_position if position is None else int(position)
        self.motion: Motion = ProfileMotion(start) if motion is None else motion
        self.motion.place(float(start))
        self._pos = float(start)  # the shaft, steps: what the motion said last
        self._temp = ambient_c
        self._vel = 0.0  # steps/s, signed
        self._load = 0.0
        self._time_profile: float | None = None  # steps/s of a time-based profile move
        self._load_sign = 1.0
        self.set(Item.GOAL_POSITION, start)
        self._goal = float(start)
        self._publish()

    # --- identity ----------------------------------------------------------------------

    def _rd(self, r: _Reg | None, default: int = 0) -> int:
        if r is None:
            return default
        raw = int.from_bytes(self.mem[r.address:r.end], "little")
        if r.signed and raw >= r.half:
            raw -= r.mask + 1
        return raw

    def _wr(self, r: _Reg | None, value: int) -> None:
        if r is not None:
            self.mem[r.address:r.end] = (int(value) & r.mask).to_bytes(r.size, "little")

    @property
    def id(self) -> int:
        return self.mem[self._r_id.address]

    @property
    def baudrate(self) -> int | None:
        """The baud rate its BAUD_RATE register selects (None if the code is unknown)."""
        if self._r_baud_rate is None:
            return None
        return self._baud_of_code.get(self.mem[self._r_baud_rate.address])

    def set_baudrate(self, baudrate: int) -> None:
        code = self.model.baud_code(baudrate) if hasattr(self.model, "baud_code") else None
        if code is None:
            raise ValueError(f"{self.model.name} cannot run at {baudrate} baud")
        self.set(Item.BAUD_RATE, code)

    @property
    def return_delay_s(self) -> float:
        return self._rd(self._r_return_delay_time) * 2e-6

    @property
    def status_return_level(self) -> int:
        return self._rd(self._r_status_return_level, 2)

    # --- raw register access -------------------------------------------------------------

    def get(self, item: Item) -> int:
        reg = self.model.reg(item)
        raw = int.from_bytes(self.mem[reg.address:reg.address + reg.size], "little")
        if reg.signed and raw >= 1 << (8 * reg.size - 1):
            raw -= 1 << (8 * reg.size)
        return raw

    def set(self, item: Item, value: int) -> None:
        """Store ``value`` without any check (tests, the motion model)."""
        reg = self.model.reg(item)
        value = int(value) & ((1 << (8 * reg.size)) - 1)
        self.mem[reg.address:reg.address + reg.size] = value.to_bytes(reg.size, "little")

    @property
    def present_position(self) -> int:
        return self.get(Item.PRESENT_POSITION)

    @property
    def goal_position(self) -> int:
        return self.get(Item.GOAL_POSITION)

    @property
    def torque(self) -> bool:
        return bool(self._rd(self._r_torque_enable))

    # --- faults --------------------------------------------------------------------------

    def schedule_hardware_error(self, at: float, kind: str) -> None:
        """Raise hardware error ``kind`` (see :data:`HARDWARE_KINDS`) at bus time ``at``."""
        if kind not in HARDWARE_KINDS:
            raise ValueError(f"hardware error kind {kind!r}; valid: {', '.join(HARDWARE_KINDS)}")
        self._pending_faults.append((at, kind))
        self._pending_faults.sort()

    def raise_hardware_error(self, kind: str, now: float | None = None) -> None:
        """Raise it now, as the servo's own protection would: the bit is latched, and if the
        Shutdown (1.0: Alarm Shutdown) mask has it, torque drops and stays off until reboot."""
        if now is not None:
            self.update(now)
        bit2, bit1 = HARDWARE_KINDS[kind]
        bit = bit1 if self.protocol == 1.0 else bit2
        if not bit:
            raise ValueError(f"{self.model.name} has no {kind} error bit")
        self.hardware_error |= bit
        if self.model.has(Item.HARDWARE_ERROR_STATUS):
            self.set(Item.HARDWARE_ERROR_STATUS, self.hardware_error)
        if kind == "overheating" and self.model.has(Item.TEMPERATURE_LIMIT):
            self._temp = self.get(Item.TEMPERATURE_LIMIT) + 1.0
        if kind == "voltage" and self.model.has(Item.MIN_VOLTAGE_LIMIT):
            self.set(Item.PRESENT_VOLTAGE, max(self.get(Item.MIN_VOLTAGE_LIMIT) - 10, 0))
        mask = self.get(Item.SHUTDOWN) if self.model.has(Item.SHUTDOWN) else 0xFF
        if mask & bit:
            self._shutdown = True
            self.set(Item.TORQUE_ENABLE, 0)
            self._goal = self._pos
            self._command()
        self._publish()

    def status_error_bits(self) -> int:  # noqa: D401
        """What every status packet carries besides the instruction's own error:
        2.0 the alert bit 0x80, 1.0 the latched hardware error bits."""
        if not self.hardware_error:
            return 0
        return self.hardware_error if self.protocol == 1.0 else 0x80

    # --- motion model --------------------------------------------------------------------

    def speed_steps_s(self) -> float:
        """Speed toward the goal: profile velocity (1.0: moving speed) where set, else the
        no-load speed; never above the no-load speed."""
        m = self.model
        rpm = m.max_velocity_rpm
        if self._r_profile_velocity is not None:
            value = self._rd(self._r_profile_velocity)
        else:
            value = self._rd(self._r_moving_speed) & 0x3FF
        if value > 0:
            rpm = min(rpm, value * m.velocity_unit_rpm)
        return rpm / 60.0 * self._steps_per_rev

    def update(self, now: float) -> None:
        """Advance the motion and temperature to ``now`` (bus clock seconds)."""
        while self._pending_faults and self._pending_faults[0][0] <= now:
            at, kind = self._pending_faults.pop(0)
            self._advance(at)
            self.raise_hardware_error(kind)
        if self._t is None or now > self._t:
            self._advance(now)
            self._publish()

    def _command(self, now: float | None = None) -> None:
        """Tell the motion what the registers now ask for (goal, speed, torque, its limit)."""
        t = self._t if now is None else now
        if t is None:
            return
        speed = self._time_profile or self.speed_steps_s()
        self.motion.command(t, self._goal, speed, self.torque, self.torque_limit())

    def torque_limit(self) -> float:
        """The share of its full (stall) torque the registers let the motor give, 0..1.
        Torque Limit / 1023 where the model has one (Protocol 1.0, XL-320).  X series: PWM
        Limit / 885, an output limit in every operating mode; in Current-based Position
        Control Mode (5) also Goal Current, never above Current Limit, over Current Limit's
        range (e-Manual, PWM Limit(36), Current Limit(38), Goal Current(102): the current
        limits apply only in the current-based modes).  The stall torque scales with both."""
        if self._r_torque_limit is not None:
            return min(self._rd(self._r_torque_limit), 1023) / 1023.0
        share, mem, r = 1.0, self.mem, self._r_pwm_limit  # (every write asks: kept cheap)
        if r is not None:
            share = min((mem[r.address] | mem[r.address + 1] << 8) / 885.0, 1.0)
        mode = self._r_operating_mode
        if self._r_goal_current is not None and mode is not None and mem[mode.address] == 5:
            top = self.model.reg(Item.CURRENT_LIMIT).default
            amps = min(abs(self._rd(self._r_goal_current)), self._rd(self._r_current_limit))
            share = min(share, amps / top)
        return share

    def _advance(self, now: float) -> None:
        if self._t is None:
            self._t = now
            self._command(now)
            return
        dt = now - self._t
        if dt <= 0:
            return
        self._t = now
        state = self.motion.state(now)
        self._pos, self._vel, self._load = state.position, state.velocity, abs(state.load)
        self._load_sign = -1.0 if state.load < 0 else 1.0
        if self.hardware_error & (0x04 if self.protocol == 2.0 else B1_OVERHEAT):
            return  # stays above the limit until reboot
        target = self.ambient_c + HEAT_RISE_C * self._load
        self._temp += (target - self._temp) * (1.0 - math.exp(-dt / HEAT_TAU_S))

    def _homing(self) -> int:
        return self._rd(self._r_homing_offset)

    def _publish(self) -> None:
        self._wr(self._r_present_position, int(round(self._pos)) + self._homing())
        self._wr(self._r_moving, 1 if self._vel else 0)
        rpm = self._vel / self._steps_per_rev * 60.0
        self._wr(self._r_present_velocity, self._encode(rpm / self.model.velocity_unit_rpm))
        load = self._load * self._load_sign
        scale = 1000.0 if self.protocol == 2.0 else 1023.0  # 0.1 % units / 1023 = 100 %
        self._wr(self._r_present_load, self._encode(load * scale))
        self._wr(self._r_present_temperature, int(round(self._temp)))

    def _encode(self, value: float) -> int:
        v = int(round(value))
        if not self._unsigned_speed:
            return v
        # Protocol 1.0 style: magnitude in bits 0..9, bit 10 = direction (set for CW/negative)
        mag = min(abs(v), 1023)
        return mag | (0x400 if v < 0 else 0)

    # --- register file as the packets see it ---------------------------------------------

    def read(self, address: int, length: int, now: float) -> tuple[int, bytes]:
        """(error, data) of a read; an error returns no data."""
        self.update(now)
        if address < 0 or length < 0 or address + length > len(self.mem):
            return (E2_ACCESS if self.protocol == 2.0 else B1_RANGE), b""
        return 0, bytes(self.mem[address:address + length])

    def check_write(self, address: int, data: bytes) -> int:
        """The error a write of ``data`` at ``address`` gets, 0 if it would be accepted."""
        p2 = self.protocol == 2.0
        access = E2_ACCESS if p2 else B1_RANGE
        end = address + len(data)
        if address < 0 or end > len(self.mem) or not data:
            return access if p2 or data else B1_RANGE
        torque_on = self.torque
        starts = []
        for a in range(address, end):
            start = self._owner[a]
            if start is not None and (not starts or starts[-1] != start):
                starts.append(start)
            if a < self.ram_start and torque_on:
                return access  # EEPROM is locked while torque is on
        for start in starts:
            slot = self._slots[start]
            reg = slot.reg
            if start < address or start + reg.size > end:
                if p2:
                    return E2_LENGTH
                continue  # 1.0 accepts a part of an item
            if reg.access != "RW":
                return access
            raw = int.from_bytes(data[start - address:start - address + reg.size], "little")
            if reg.signed and raw >= 1 << (8 * reg.size - 1):
                raw -= 1 << (8 * reg.size)
            err = self._check_value(slot.item, raw)
            if err:
                return err
        return 0

    def _check_value(self, item: Item, value: int) -> int:
        p2 = self.protocol == 2.0
        bad_range = E2_RANGE if p2 else B1_RANGE
        if item is Item.ID and not (0 <= value <= (252 if p2 else 253)):
            return bad_range
        if item is Item.TORQUE_ENABLE and value not in (0, 1):
            return bad_range
        if item is Item.STATUS_RETURN_LEVEL and value not in (0, 1, 2):
            return bad_range
        if item is Item.RETURN_DELAY_TIME and value > 254:
            return bad_range
        if item is Item.BAUD_RATE:
            series = getattr(self.model, "series", None)
            if series in BAUD_CODES and value not in BAUD_CODES[series].values():
                return bad_range
        if item is Item.OPERATING_MODE and value not in (0, 1, 3, 4, 5, 16):
            return bad_range
        if item is Item.GOAL_POSITION:
            lo, hi = self.model.min_position, self.model.max_position
            if self._r_min_position_limit is not None:
                lo_l = self._rd(self._r_min_position_limit)
                hi_l = self._rd(self._r_max_position_limit)
                if not (lo_l == 0 and hi_l == 0):  # both 0 is wheel mode on 1.0
                    lo, hi = max(lo, lo_l), min(hi, hi_l)
            if not p2 and not (self.model.min_position <= value <= self.model.max_position):
                return B1_RANGE
            if not (lo <= value <= hi):
                return E2_LIMIT if p2 else B1_ANGLE
        return 0

    def write(self, address: int, data: bytes, now: float) -> int:
        """Apply a write if :meth:`check_write` allows it; return the error (0 = done)."""
        self.update(now)
        err = self.check_write(address, data)
        if err:
            return err
        self._apply(address, bytes(data), now)
        return 0

    def _apply(self, address: int, data: bytes, now: float) -> None:
        was_torque = self.torque
        self.mem[address:address + len(data)] = data
        end = address + len(data)

        def touched(r: _Reg | None) -> bool:
            return r is not None and r.address < end and address < r.end

        if touched(self._r_torque_enable):
            if self._shutdown and self.torque:
                self._wr(self._r_torque_enable, 0)  # refused until reboot; the alert bit says why
            elif self.torque and not was_torque:
                self._goal = float(self._rd(self._r_goal_position) - self._homing())
        if touched(self._r_goal_position):
            goal = self._rd(self._r_goal_position)
            self.history.append((now, goal))
            self._goal = float(goal - self._homing())
            self._time_profile = None
            profile_ms = self._rd(self._r_profile_velocity)
            if self._rd(self._r_drive_mode) & 0x04 and profile_ms:
                # time-based profile: PROFILE_VELOCITY is the time of the move in ms
                span = abs(self._goal - self._pos)
                self._time_profile = max(span / (profile_ms / 1000.0), 1e-9)
        if touched(self._r_hardware_error_status):
            self._wr(self._r_hardware_error_status, self.hardware_error)
        self._command(now)
        if touched(self._r_homing_offset) or touched(self._r_present_position) \
                or touched(self._r_present_temperature):
            self._publish()  # the present values are computed, not stored

    # --- instructions that are not reads or writes ---------------------------------------

    def reg_write(self, address: int, data: bytes, now: float) -> int:
        self.update(now)
        err = self.check_write(address, data)
        if err:
            return err
        self.registered = (address, bytes(data))
        if self.model.has(Item.REGISTERED_INSTRUCTION):
            self.set(Item.REGISTERED_INSTRUCTION, 1)
        return 0

    def action(self, now: float) -> int:
        self.update(now)
        if self.registered is None:
            return E2_INSTRUCTION if self.protocol == 2.0 else B1_INSTRUCTION
        address, data = self.registered
        self.registered = None
        if self.model.has(Item.REGISTERED_INSTRUCTION):
            self.set(Item.REGISTERED_INSTRUCTION, 0)
        err = self.check_write(address, data)
        if not err:
            self._apply(address, data, now)
        return err

    def reboot(self, now: float) -> None:
        """Reboot: RAM back to its power-on values, hardware error cleared, EEPROM and the
        physical position kept."""
        self.update(now)
        eeprom = bytes(self.mem[:self.ram_start])
        self.hardware_error = 0
        self._shutdown = False
        self._factory_reset(keep_id=True, keep_baud=True)
        self.mem[:self.ram_start] = eeprom
        self.registered = None
        if self.model.has(Item.PRESENT_VOLTAGE):
            self.set(Item.PRESENT_VOLTAGE, self.model.reg(Item.PRESENT_VOLTAGE).default)
        self._temp = min(self._temp, self.ambient_c + HEAT_RISE_C)
        self._vel = 0.0
        self._goal = self._pos
        self.set(Item.GOAL_POSITION, int(round(self._pos)) + self._homing())
        self._command(now)
        self._publish()

    power_cycle = reboot

    def factory_reset(self, option: int, now: float) -> None:
        """2.0 option 0xFF all, 0x01 all but ID, 0x02 all but ID and baud; 1.0 resets all."""
        self.update(now)
        keep_id = self.protocol == 2.0 and option in (0x01, 0x02)
        keep_baud = self.protocol == 2.0 and option == 0x02
        self._factory_reset(keep_id=keep_id, keep_baud=keep_baud)
        self.set(Item.GOAL_POSITION, int(round(self._pos)))
        self._goal = self._pos
        self._command(now)
        self._publish()

    def _factory_reset(self, *, keep_id: bool, keep_baud: bool) -> None:
        old_id = self.mem[self.model.reg(Item.ID).address] if keep_id else None
        old_baud = self.get(Item.BAUD_RATE) if keep_baud and self.model.has(Item.BAUD_RATE) \
            else None
        self.mem[:] = bytes(len(self.mem))
        for slot in self._slots.values():
            self.set(slot.item, slot.reg.default)
        if old_id is not None:
            self.set(Item.ID, old_id)
        if old_baud is not None:
            self.set(Item.BAUD_RATE, old_baud)
        if self.model.has(Item.MODEL_NUMBER):
            self.set(Item.MODEL_NUMBER, self.model.number)
        if self.model.has(Item.HARDWARE_ERROR_STATUS):
            self.set(Item.HARDWARE_ERROR_STATUS, self.hardware_error)

    def __repr__(self) -> str:
        return (f"EmulatedServo(id={self.id}, model={self.model.name!r}, "
                f"position={self.present_position}, torque={int(self.torque)})")
