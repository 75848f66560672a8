"""One emulated Dynamixel servo: a register file built from the model's whole control
table, and a motion (:mod:`biped.emulator.motion`: an ideal joint, or a simulated robot's)
asked lazily at the times the packets come (no threads).

The servo knows nothing about packets; :mod:`biped.emulator.engine.chain` turns packets into
calls of :meth:`EmulatedServo.read` / :meth:`EmulatedServo.write` and builds the status
packets.  Both return an *error* value in the protocol's own encoding
(:class:`~biped.protocol.packets.Error2` numbers on 2.0, :class:`~biped.protocol.packets.Error1`
bits on 1.0) so the engine can put it in the status packet as it is.

What the e-Manual says and the servo does (each model's page, "Control Table" and
"Protocol 2.0" / "Protocol 1.0" error sections):

- A write to an address no item has, or to a read-only item, is an Access Error (2.0) or a
  Range Error bit (1.0).  A 2.0 write that covers part of a multi-byte item is a Data Length
  Error; Protocol 1.0 takes byte writes (its tables list every item as L and H bytes).
- EEPROM: the X series, the MX on 2.0 and the XL-320 refuse EEPROM writes while torque is
  on; the Protocol 1.0 models do not, but Lock (47) = 1 locks it until power off.
- Indirect Data n reads and writes the byte Indirect Address n names (X series, MX on 2.0).
- Realtime Tick counts milliseconds from power-on, modulo 32768.
- Operating modes: position (3), extended position (4) and velocity (1) move as the servo
  does; current (0), current-based position (5) and PWM (16) need a torque model the ideal
  joint does not have, so they are refused with Data Range Error, as a value the servo does
  not take.  Wheel mode (1.0: both angle limits 0; XL-320: Control Mode 1) turns at Moving
  Speed; the MX-64's torque control mode (70) is refused the same way.
"""

from __future__ import annotations

import itertools
import math

from biped.emulator.history import HISTORY_CAPACITY, GoalHistory
from biped.emulator.motion import Motion, ProfileMotion
from biped.protocol.packets import Error1, Error2
from biped.servo.models import BAUD_CODES, EepromLock, Item, ModelSpec, Register

__all__ = ["EmulatedServo", "HARDWARE_KINDS"]

#: fault kind -> (2.0 Hardware Error Status bit, 1.0 error bit)
HARDWARE_KINDS: dict[str, tuple[int, int]] = {
    "voltage": (0x01, Error1.VOLTAGE),
    "overheating": (0x04, Error1.OVERHEATING),
    "encoder": (0x08, 0),
    "electrical_shock": (0x10, 0),
    "overload": (0x20, Error1.OVERLOAD),
}

AMBIENT_C = 30.0
HEAT_TAU_S = 600.0  # temperature follows load with this time constant ("rises slowly")
HEAT_RISE_C = 30.0  # equilibrium rise at full load

#: Operating Mode (11) values and what the emulated servo does with them.
MODE_VELOCITY, MODE_POSITION, MODE_EXTENDED = 1, 3, 4
EMULATED_MODES = frozenset((MODE_VELOCITY, MODE_POSITION, MODE_EXTENDED))
EXTENDED_LIMIT = 1_048_575  # extended position mode: Goal Position range (e-Manual)
INDIRECT_TARGETS = (64, 661)  # what an Indirect Address may name (e-Manual: 64 ~ 661)
FAR_STEPS = 1e12  # a goal that velocity and wheel mode never reach
_VERSIONS = itertools.count(1)  # EmulatedServo.version: unique across all servos

# The present values, in groups computed together (bits of ``EmulatedServo._pending``).
_G_POSITION, _G_VELOCITY, _G_LOAD, _G_TEMPERATURE, _G_TICK = 1, 2, 4, 8, 16
_G_ALL = 31
_GROUPS = ((_G_POSITION, ("PRESENT_POSITION", "POSITION_TRAJECTORY")),
           (_G_VELOCITY, ("PRESENT_VELOCITY", "VELOCITY_TRAJECTORY", "MOVING", "MOVING_STATUS")),
           (_G_LOAD, ("PRESENT_LOAD", "PRESENT_PWM")),
           (_G_TEMPERATURE, ("PRESENT_TEMPERATURE",)),
           (_G_TICK, ("REALTIME_TICK",)))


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
        "MAX_POSITION_LIMIT", "REALTIME_TICK", "MOVING_STATUS", "MOVING_THRESHOLD",
        "OPERATING_MODE", "CONTROL_MODE", "GOAL_VELOCITY", "VELOCITY_LIMIT", "LOCK",
        "PRESENT_PWM", "PWM_LIMIT", "CURRENT_LIMIT", "VELOCITY_TRAJECTORY",
        "POSITION_TRAJECTORY", "PROFILE_ACCELERATION", "TORQUE_CONTROL_MODE_ENABLE",
        "TORQUE_LIMIT", "GOAL_CURRENT")


class EmulatedServo:
    """A servo of ``model`` with id ``id``.

    Public state for tests: :attr:`history` (the last ``history`` accepted goal positions as
    ``(t, goal)``, ``t`` on the bus clock; a ring, see :class:`GoalHistory`),
    :attr:`hardware_error` (2.0 Hardware Error Status or 1.0 error bits latched by a fault),
    :attr:`fast_read` (answers Fast Sync/Bulk Read), :meth:`get` / :meth:`set` of any item.
    """

    def __init__(self, id: int, model: ModelSpec, *, position: int | None = None,
                 fast_read: bool | None = None, ambient_c: float = AMBIENT_C,
                 motion: Motion | None = None, history: int = HISTORY_CAPACITY) -> None:
        self.model = model
        self.protocol = float(model.protocol)
        self._p2 = self.protocol == 2.0
        self.mem = bytearray(model.control_table_size)
        self._slots: dict[int, Register] = {r.address: r for r in model.table}
        self._items: dict[int, Item] = {}  # start address -> item (the first one there)
        for item, reg in model.registers.items():
            self._items.setdefault(reg.address, item)
        self._owner: list[int | None] = [None] * model.control_table_size  # byte -> start
        for reg in model.table:
            for a in range(reg.address, min(reg.address + reg.size, len(self.mem))):
                self._owner[a] = reg.address
        for name in _HOT:
            reg = model.registers.get(Item[name])
            setattr(self, "_r_" + name.lower(), None if reg is None else _Reg(reg))
        # Indirect Data byte -> the address of the Indirect Address that names its target
        self._indirect: dict[int, int] = {}
        for block in model.indirect:
            for k in range(block.count):
                self._indirect[block.data + k] = block.address + 2 * k
        self._indirect_spans = tuple((b.data, b.data + b.count) for b in model.indirect)
        self._indirect_addresses = frozenset(b.address + 2 * k for b in model.indirect
                                             for k in range(b.count))
        self._indirect_lo = min((b.data for b in model.indirect), default=0)
        self._indirect_hi = max((b.data + b.count for b in model.indirect), default=0)
        self._baud_of_code = {c: b for b, c in BAUD_CODES.get(model.series, {}).items()}
        ram = [r.address for r in model.registers.values() if not r.eeprom]
        self.ram_start = min(ram) if ram else 0
        self.ambient_c = ambient_c
        self._steps_per_rev = model.resolution * 360.0 / model.range_deg
        self._unsigned_speed = not self._p2 or not (
            model.has(Item.PRESENT_VELOCITY) and model.reg(Item.PRESENT_VELOCITY).signed)
        self._current_scale = model.has(Item.PRESENT_CURRENT)
        self._overheated = 0x04 if self._p2 else int(Error1.OVERHEATING)  # its error bit
        self.fast_read = model.fast_read if fast_read is None else bool(fast_read)
        self.history = GoalHistory(history)
        self.hardware_error = 0
        self._shutdown = False  # torque dropped by a hardware error; only a reboot clears it
        self._pending_faults: list[tuple[float, str]] = []
        self.registered: tuple[int, bytes] | None = None
        self._t: float | None = None
        # Present values are written into the table lazily, each group when a read first
        # needs it (see _published): the groups not yet written for this instant, and
        # whether this instant's values have begun to be shown (then the rest are written
        # before anything changes what they are computed from, see _settle).
        self._pending = 0
        self._open = False
        self._group_spans = tuple((r.address, r.end, bit) for bit, names in _GROUPS
                                  for r in (getattr(self, "_r_" + n.lower()) for n in names)
                                  if r is not None)
        self._read_groups: dict[tuple[int, int], int] = {}  # (address, end) -> groups
        self._position_regs = tuple(r for r in (self._r_present_position,
                                                self._r_position_trajectory) if r is not None)
        self._turn: float | None = None  # velocity / wheel mode speed, as last commanded
        self._settings_cache: tuple[int, int, int, int, int] | None = None
        self._drive_cache: tuple[float | None, float, float] | None = None
        self._goal_cache: tuple[tuple[tuple[int, int, int], ...], int] | None = None
        self._goal_fast = self._goal_write_is_plain()
        #: changes (to a number no servo had) whenever a setting may have changed: any
        #: register but Goal Position and the present values (the chain keeps what it
        #: derives from the ids and baud rates until then)
        self.version = next(_VERSIONS)
        self._power_on: float | None = None  # bus time of power-on (Realtime Tick's zero)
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
        if r.size == 1:
            return self.mem[r.address]  # no 1-byte item is signed
        raw = int.from_bytes(self.mem[r.address:r.end], "little")
        if r.signed and raw >= r.half:
            raw -= r.mask + 1
        return raw

    def _wr(self, r: _Reg | None, value: int) -> None:
        if r is not None:
            self.mem[r.address:r.end] = (int(value) & r.mask).to_bytes(r.size, "little")

    def _goal_write_is_plain(self) -> bool:
        """Whether a write of exactly Goal Position is just that item: a RAM item of its
        own, read-write, no indirect byte and no other item the write reacts to in it (then
        :meth:`write` takes it without the general byte-by-byte plan)."""
        g = self._r_goal_position
        if g is None or g.address < self.ram_start or g.end > len(self.mem):
            return False
        slot = self._slots.get(g.address)
        if slot is None or slot.size != g.size or slot.signed != g.signed or slot.access != "RW":
            return False
        if any(self._owner[a] != g.address for a in range(g.address, g.end)):
            return False
        if self._items.get(g.address) is not Item.GOAL_POSITION \
                or g.address in self._indirect_addresses \
                or self._touches_indirect(g.address, g.end):
            return False
        others = (self._r_torque_enable, self._r_hardware_error_status, self._r_homing_offset,
                  self._r_present_position, self._r_present_temperature,
                  self._r_moving_threshold)
        return not any(r is not None and r.address < g.end and g.address < r.end
                       for r in others)

    def _registers_changed(self) -> None:
        """Forget what is computed from the settings (a write that is not just a goal)."""
        self._settings_cache = None
        self._drive_cache = None
        self._goal_cache = None
        self.version = next(_VERSIONS)

    @property
    def id(self) -> int:
        return self.mem[self._r_id.address]

    @property
    def firmware_version(self) -> int:
        return self._rd(self._r_firmware_version)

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
        self._published(_G_ALL)
        reg = self.model.reg(item)
        raw = int.from_bytes(self.mem[reg.address:reg.address + reg.size], "little")
        if reg.signed and raw >= 1 << (8 * reg.size - 1):
            raw -= 1 << (8 * reg.size)
        return raw

    def set(self, item: Item, value: int) -> None:
        """Store ``value`` without any check (tests, the motion model)."""
        reg = self.model.reg(item)
        value = int(value) & ((1 << (8 * reg.size)) - 1)
        self._settle()
        self.mem[reg.address:reg.address + reg.size] = value.to_bytes(reg.size, "little")
        self._registers_changed()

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
        self._settle()
        bit2, bit1 = HARDWARE_KINDS[kind]
        bit = int(bit1 if self.protocol == 1.0 else bit2)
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
        return self._steps_s(rpm)

    def _steps_s(self, rpm: float) -> float:
        return rpm / 60.0 * self._steps_per_rev

    def _turning(self) -> float | None:
        """Signed steps/s when the servo turns at a speed rather than to a position
        (velocity mode, wheel mode), None in a position mode."""
        m = self.model
        if self._r_operating_mode is not None:
            if self._rd(self._r_operating_mode) != MODE_VELOCITY:
                return None
            rpm = self._rd(self._r_goal_velocity) * m.velocity_unit_rpm
        elif self._wheel_mode():
            raw = self._rd(self._r_moving_speed)
            # wheel mode: bits 0..9 the output in 0.1 % of the no-load speed, bit 10 = CW
            rpm = (raw & 0x3FF) / 1023.0 * m.max_velocity_rpm * (-1.0 if raw & 0x400 else 1.0)
        else:
            return None
        rpm = max(-m.max_velocity_rpm, min(m.max_velocity_rpm, rpm))
        return self._steps_s(rpm)

    def _wheel_mode(self) -> bool:
        if self._r_control_mode is not None:  # XL-320
            return self._rd(self._r_control_mode) == 1
        if not self._p2 and self._r_min_position_limit is not None:
            return (self._rd(self._r_min_position_limit) == 0
                    and self._rd(self._r_max_position_limit) == 0)
        return False

    def update(self, now: float) -> None:
        """Advance the motion and temperature to ``now`` (bus clock seconds)."""
        while self._pending_faults and self._pending_faults[0][0] <= now:
            at, kind = self._pending_faults.pop(0)
            self._advance(at)
            self.raise_hardware_error(kind)
        if self._t is None or now > self._t:
            self._advance(now)
            # the present values are written when something reads them
            self._pending, self._open = _G_ALL, False

    def _published(self, groups: int) -> None:
        """The present values of ``groups`` written into the table.  Any read fixes all of
        them as of this moment, whether it shows them or not (see :meth:`_settle`)."""
        if self._pending:
            self._open = True
            todo = self._pending & groups
            if todo:
                self._publish(todo)

    def _settle(self) -> None:
        """Before the state they come from changes: the rest of this instant's present
        values, once some have been read (a read at this instant after the change sees
        them as they were, as if all had been written at the first read)."""
        if self._open:
            self._publish(self._pending)

    def _command(self, now: float | None = None) -> None:
        """Tell the motion what the registers now ask for (goal, speed, torque, its limit)."""
        t = self._t if now is None else now
        drive = self._drive_cache
        if drive is None:  # what the settings ask for, computed again after they change
            drive = self._drive_cache = (self._turning(), self.speed_steps_s(),
                                         self.torque_limit())
        turning, speed, limit = drive
        self._turn = turning
        if t is None:
            return
        te = self._r_torque_enable
        torque = te is not None and self.mem[te.address] != 0  # self.torque, inline
        if turning is not None:
            goal = self._pos + math.copysign(FAR_STEPS, turning) if turning else self._pos
            self.motion.command(t, goal, abs(turning), torque, limit)
            return
        self.motion.command(t, self._goal, self._time_profile or speed, torque, limit)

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
            if self._power_on is None:
                self._power_on = now
            self._command(now)
            return
        dt = now - self._t
        if dt <= 0:
            return
        self._t = now
        state = self.motion.state(now)
        self._pos, self._vel, self._load = state.position, state.velocity, abs(state.load)
        self._load_sign = -1.0 if state.load < 0 else 1.0
        if self.hardware_error & self._overheated:
            return  # stays above the limit until reboot
        target = self.ambient_c + HEAT_RISE_C * self._load
        self._temp += (target - self._temp) * (1.0 - math.exp(-dt / HEAT_TAU_S))

    def _homing(self) -> int:
        return self._rd(self._r_homing_offset)

    def _publish(self, groups: int = _G_ALL) -> None:
        """Write the present values (and the items computed from them) into the table: the
        ``groups`` of them (default all)."""
        self._pending &= ~groups
        self._open = self._pending != 0
        homing, threshold, current_limit, pwm_limit, profile = self._settings()
        if groups & _G_POSITION:  # (and Position Trajectory: the ideal joint follows its profile)
            position = int(round(self._pos)) + homing
            mem = self.mem
            for r in self._position_regs:
                mem[r.address:r.end] = (position & r.mask).to_bytes(r.size, "little")
        if groups & _G_VELOCITY:
            rpm = self._vel / self._steps_per_rev * 60.0
            velocity = self._encode(rpm / self.model.velocity_unit_rpm)
            self._wr(self._r_present_velocity, velocity)
            self._wr(self._r_velocity_trajectory, velocity)
            moving = abs(rpm) / self.model.velocity_unit_rpm > threshold if self._vel else False
            self._wr(self._r_moving, int(moving))
            self._wr(self._r_moving_status, self._moving_status(moving, profile))
        if groups & _G_LOAD:
            load = self._load * self._load_sign
            if self._current_scale:  # Present Current: full load draws the Current Limit
                self._wr(self._r_present_load, int(round(load * current_limit)))
            else:  # 2.0: 0.1 % units; 1.0: 1023 = 100 %, bit 10 = direction
                self._wr(self._r_present_load,
                         self._encode(load * (1000.0 if self._p2 else 1023.0)))
            self._wr(self._r_present_pwm, int(round(load * pwm_limit)))
        if groups & _G_TEMPERATURE:
            self._wr(self._r_present_temperature, int(round(self._temp)))
        if groups & _G_TICK and self._r_realtime_tick is not None and self._t is not None:
            self._wr(self._r_realtime_tick,
                     int((self._t - (self._power_on or 0.0)) * 1000.0) % 32768)

    def _settings(self) -> tuple[int, int, int, int, int]:
        """Homing offset, moving threshold, current and PWM limits and the profile bits of
        Moving Status, read again only after a write that is not just a goal."""
        if self._settings_cache is None:
            profile = 0
            if self._rd(self._r_profile_velocity):
                profile = 0x30 if self._rd(self._r_profile_acceleration) else 0x10
            self._settings_cache = (self._homing(), self._rd(self._r_moving_threshold),
                                    self._rd(self._r_current_limit),
                                    self._rd(self._r_pwm_limit), profile)
        return self._settings_cache

    def _moving_status(self, moving: bool, profile: int) -> int:
        """e-Manual "Moving Status(123)": bit 0 in position, bit 1 profile ongoing, bits 4-5
        the profile (0 none, 1 rectangular: velocity only, 3 trapezoidal: with acceleration);
        0 with torque off (no controller running)."""
        if self._r_moving_status is None or not self.torque:
            return 0
        status = 0
        if self._turn is None and abs(self._goal - self._pos) < 0.5:
            status |= 0x01
        if moving:
            status |= 0x02
        return status | profile

    def _encode(self, value: float) -> int:
        v = int(round(value))
        if not self._unsigned_speed:
            return v
        # Protocol 1.0 style: magnitude in bits 0..9, bit 10 = direction (set for CW/negative)
        mag = min(abs(v), 1023)
        return mag | (0x400 if v < 0 else 0)

    # --- register file as the packets see it ---------------------------------------------

    def _touches_indirect(self, address: int, end: int) -> bool:
        if end <= self._indirect_lo or address >= self._indirect_hi:
            return False
        return any(address < hi and lo < end for lo, hi in self._indirect_spans)

    def _target(self, address: int) -> int:
        """The byte an Indirect Data byte stands for (itself for any other byte)."""
        where = self._indirect.get(address)
        if where is None:
            return address
        return self.mem[where] | self.mem[where + 1] << 8

    def _groups_of(self, address: int, end: int) -> int:
        """The present-value groups with a byte in ``address .. end - 1``."""
        key = (address, end)
        groups = self._read_groups.get(key)
        if groups is None:
            groups = 0
            for lo, hi, bit in self._group_spans:
                if address < hi and lo < end:
                    groups |= bit
            if len(self._read_groups) < 256:  # a few layouts are read over and over
                self._read_groups[key] = groups
        return groups

    def read(self, address: int, length: int, now: float) -> tuple[int, bytes]:
        """(error, data) of a read; an error returns no data."""
        if self._pending_faults or self._t is None or now > self._t:
            self.update(now)
        end = address + length
        if address < 0 or length < 0 or end > len(self.mem):
            return (Error2.ACCESS if self._p2 else Error1.RANGE), b""
        indirect = (end > self._indirect_lo and address < self._indirect_hi
                    and self._touches_indirect(address, end))
        if self._pending:  # Indirect Data may stand for any present value
            self._published(_G_ALL if indirect else self._groups_of(address, end))
        if not indirect:
            return 0, bytes(self.mem[address:end])
        data = bytearray(self.mem[address:end])
        for i in range(length):
            target = self._target(address + i)
            if target != address + i and 0 <= target < len(self.mem):
                data[i] = self.mem[target]
        return 0, bytes(data)

    def _eeprom_locked(self) -> bool:
        if self.model.eeprom_lock is EepromLock.TORQUE:
            return self.torque
        return bool(self._rd(self._r_lock))

    def check_write(self, address: int, data: bytes) -> int:
        """The error a write of ``data`` at ``address`` gets, 0 if it would be accepted."""
        p2 = self._p2
        access = Error2.ACCESS if p2 else Error1.RANGE
        end = address + len(data)
        if address < 0 or end > len(self.mem) or not data:
            return access
        if address < self.ram_start and self._eeprom_locked():
            return access  # EEPROM locked (torque on, or Lock = 1)
        starts = []
        for a in range(address, end):
            start = self._owner[a]
            if start is None:
                return access  # no item at this address
            if not starts or starts[-1] != start:
                starts.append(start)
        for start in starts:
            reg = self._slots[start]
            if start < address or start + reg.size > end:
                if p2:
                    return Error2.DATA_LENGTH
                continue  # 1.0 takes a part of an item
            if reg.access != "RW":
                return access
            raw = int.from_bytes(data[start - address:start - address + reg.size], "little")
            if reg.signed and raw >= 1 << (8 * reg.size - 1):
                raw -= 1 << (8 * reg.size)
            err = self._check_value(start, raw)
            if err:
                return err
        return 0

    def _check_value(self, address: int, value: int) -> int:
        p2 = self._p2
        bad_range = Error2.DATA_RANGE if p2 else Error1.RANGE
        if address in self._indirect_addresses:
            lo, hi = INDIRECT_TARGETS
            return 0 if lo <= value <= hi else bad_range
        item = self._items.get(address)
        if item is None:
            return 0
        if item is Item.ID and not (0 <= value <= (252 if p2 else 253)):
            return bad_range
        if item in (Item.TORQUE_ENABLE, Item.LOCK) and value not in (0, 1):
            return bad_range
        if item is Item.LOCK and value == 0 and self._rd(self._r_lock):
            return bad_range  # only a power cycle unlocks
        if item is Item.STATUS_RETURN_LEVEL and value not in (0, 1, 2):
            return bad_range
        if item is Item.RETURN_DELAY_TIME and value > 254:
            return bad_range
        if item is Item.BAUD_RATE:
            if self.model.series in BAUD_CODES and value not in BAUD_CODES[self.model.series].values():
                return bad_range
        if item is Item.OPERATING_MODE:
            if value not in self.model.operating_modes or value not in EMULATED_MODES:
                return bad_range
        if item is Item.CONTROL_MODE and value not in (1, 2):
            return bad_range
        if item is Item.TORQUE_CONTROL_MODE_ENABLE and value != 0:
            return bad_range  # not emulated: refused as a value the servo does not take
        if item is Item.GOAL_VELOCITY:
            if abs(value) > self._rd(self._r_velocity_limit):
                return Error2.DATA_LIMIT
        if item is Item.MOVING_SPEED and value > (2047 if self._wheel_mode() else 1023):
            return bad_range
        if item is Item.GOAL_POSITION:
            return self._check_goal(value)
        return 0

    def _check_goal(self, value: int) -> int:
        for lo, hi, err in self._goal_settings()[0]:
            if not lo <= value <= hi:
                return err
        return 0

    def _goal_settings(self) -> tuple[tuple[tuple[int, int, int], ...], int]:
        """What a new Goal Position is checked against and moves by, read again only after
        a write that is not just a goal: the ranges it must be in, in order, each with the
        error it gets outside it; and the time of a time-based profile move in ms (0: none)."""
        if self._goal_cache is None:
            p2 = self._p2
            if self._rd(self._r_operating_mode) == MODE_EXTENDED:
                rules = ((-EXTENDED_LIMIT, EXTENDED_LIMIT, Error2.DATA_LIMIT),)
            else:
                lo, hi = self.model.min_position, self.model.max_position
                rules = () if p2 else ((lo, hi, Error1.RANGE),)
                if self._r_min_position_limit is not None and not self._wheel_mode():
                    lo = max(lo, self._rd(self._r_min_position_limit))
                    hi = min(hi, self._rd(self._r_max_position_limit))
                rules += ((lo, hi, Error2.DATA_LIMIT if p2 else Error1.ANGLE_LIMIT),)
            profile_ms = self._rd(self._r_profile_velocity)
            timed = profile_ms if self._rd(self._r_drive_mode) & 0x04 else 0
            self._goal_cache = (rules, timed)
        return self._goal_cache

    def write(self, address: int, data: bytes, now: float) -> int:
        """Apply a write if the servo takes it; return the error (0 = done)."""
        if self._pending_faults or self._t is None or now > self._t:
            self.update(now)
        g = self._r_goal_position
        if self._goal_fast and address == g.address and len(data) == g.size \
                and self._turn is None:
            return self._write_goal(bytes(data), now)
        err, runs = self._plan(address, bytes(data))
        if not err:
            for target, part in runs:
                self._apply(target, part, now)
        return err

    def _plan(self, address: int, data: bytes) -> tuple[int, list[tuple[int, bytes]]]:
        """The error of a write, and the writes it makes: itself, or, where it touches
        Indirect Data, the runs of consecutive bytes the Indirect Addresses name, each
        checked as a write of its own (all or nothing)."""
        end = address + len(data)
        if not (self._indirect and 0 <= address and end <= len(self.mem)
                and self._touches_indirect(address, end)):
            return self.check_write(address, data), [(address, data)]
        runs: list[tuple[int, bytearray]] = []
        for i, byte in enumerate(data):
            target = self._target(address + i)
            if runs and runs[-1][0] + len(runs[-1][1]) == target:
                runs[-1][1].append(byte)
            else:
                runs.append((target, bytearray((byte,))))
        for target, part in runs:
            err = self.check_write(target, bytes(part))
            if err:
                return err, []
        return 0, [(target, bytes(part)) for target, part in runs]

    def _write_goal(self, data: bytes, now: float) -> int:
        """A write of exactly Goal Position in a position mode (the frame's sync write):
        what :meth:`check_write` and :meth:`_apply` do with it, without their general
        byte-by-byte plan (see :meth:`_goal_write_is_plain`)."""
        g = self._r_goal_position
        goal = int.from_bytes(data, "little")
        if g.signed and goal >= g.half:
            goal -= g.mask + 1
        rules, profile_ms = self._goal_settings()
        for lo, hi, err in rules:
            if not lo <= goal <= hi:
                return err
        if self._open:
            self._settle()
        self.mem[g.address:g.end] = data
        self.history.append(now, goal)
        self._goal = float(goal - self._settings()[0])
        self._time_profile = None
        if profile_ms:  # time-based profile: PROFILE_VELOCITY is the time of the move in ms
            span = abs(self._goal - self._pos)
            self._time_profile = max(span / (profile_ms / 1000.0), 1e-9)
        self._command(now)
        return 0

    def _apply(self, address: int, data: bytes, now: float) -> None:
        self._settle()
        was_torque = self.torque
        was_turning = self._turn
        self.mem[address:address + len(data)] = data
        end = address + len(data)
        goal = self._r_goal_position
        if goal is None or address != goal.address or end != goal.end:
            self._registers_changed()

        def touched(r: _Reg | None) -> bool:
            return r is not None and r.address < end and address < r.end

        if touched(self._r_torque_enable):
            if self._shutdown and self.torque:
                self._wr(self._r_torque_enable, 0)  # refused until reboot; the alert bit says why
            elif self.torque and not was_torque:
                self._goal = float(self._rd(self._r_goal_position) - self._homing())
        if touched(self._r_goal_position):
            goal = self._rd(self._r_goal_position)
            self.history.append(now, goal)
            self._goal = float(goal - self._homing())
            self._time_profile = None
            profile_ms = self._rd(self._r_profile_velocity)
            if self._rd(self._r_drive_mode) & 0x04 and profile_ms:
                # time-based profile: PROFILE_VELOCITY is the time of the move in ms
                span = abs(self._goal - self._pos)
                self._time_profile = max(span / (profile_ms / 1000.0), 1e-9)
        if was_turning is not None and self._turning() is None:
            self._goal = self._pos  # back to a position mode: hold where it is
            self._wr(self._r_goal_position, int(round(self._pos)) + self._homing())
        if touched(self._r_hardware_error_status):
            self._wr(self._r_hardware_error_status, self.hardware_error)
        self._command(now)
        if touched(self._r_homing_offset) or touched(self._r_present_position) \
                or touched(self._r_present_temperature) or touched(self._r_moving_threshold):
            self._publish()  # the present values are computed, not stored

    # --- instructions that are not reads or writes ---------------------------------------

    def reg_write(self, address: int, data: bytes, now: float) -> int:
        self.update(now)
        err, _ = self._plan(address, bytes(data))
        if err:
            return err
        self.registered = (address, bytes(data))
        if self.model.has(Item.REGISTERED_INSTRUCTION):
            self.set(Item.REGISTERED_INSTRUCTION, 1)
        return 0

    def action(self, now: float) -> int:
        self.update(now)
        if self.registered is None:
            return Error2.INSTRUCTION if self._p2 else Error1.INSTRUCTION
        address, data = self.registered
        self.registered = None
        if self.model.has(Item.REGISTERED_INSTRUCTION):
            self.set(Item.REGISTERED_INSTRUCTION, 0)
        err, runs = self._plan(address, data)
        if not err:
            for target, part in runs:
                self._apply(target, part, now)
        return err

    def reboot(self, now: float) -> None:
        """Reboot: RAM back to its power-on values, hardware error cleared, EEPROM and the
        physical position kept."""
        self.update(now)
        self._settle()
        eeprom = bytes(self.mem[:self.ram_start])
        self.hardware_error = 0
        self._shutdown = False
        self._factory_reset(keep_id=True, keep_baud=True)
        self.mem[:self.ram_start] = eeprom
        self.registered = None
        self._power_on = now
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
        self._settle()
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
        self._registers_changed()
        for reg in self.model.table:
            value = reg.default & ((1 << (8 * reg.size)) - 1)
            self.mem[reg.address:reg.address + reg.size] = value.to_bytes(reg.size, "little")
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
