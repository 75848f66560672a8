"""Dynamixel control tables as data.

Every table below was checked against the model's control table in the ROBOTIS e-Manual
(emanual.robotis.com, source ROBOTIS-GIT/emanual ``docs/en/dxl/...``): addresses, sizes,
access and the initial values of the EEPROM area.  Where the e-Manual gives no initial value
("-": firmware version, goal/present position, voltage, temperature) the default here is an
idle value for the emulator (centre position, 12 V or the model's nominal voltage, 30 degC),
marked ``# idle`` in the tables.

Conventions that differ between the protocols and are hidden behind :class:`Item`:

- Protocol 1.0 models (AX, MX on 1.0): CW/CCW angle limit are ``MIN_/MAX_POSITION_LIMIT``;
  the speed to the goal is ``MOVING_SPEED``; "alarm shutdown" is ``SHUTDOWN``; there is no
  ``HARDWARE_ERROR_STATUS`` (the status packet's error byte carries it); joint mode is
  selected by both angle limits being non-zero, there is no ``OPERATING_MODE``.
- XL-320 (Protocol 2.0 but an AX-like table): ``CONTROL_MODE`` (2 = joint, 1 = wheel) instead
  of ``OPERATING_MODE``; ``MOVING_SPEED`` instead of ``PROFILE_VELOCITY``.
- X series and MX on 2.0: ``OPERATING_MODE`` 3 = position; ``PROFILE_VELOCITY``.
  ``PRESENT_LOAD`` is address 126 on every one of them (it is "present current" on the models
  with current sensing; those also have ``PRESENT_CURRENT`` at the same address).

The single conversion between degrees and steps is :meth:`ModelSpec.position_of` /
:meth:`ModelSpec.degrees_of` (numpy-aware); :mod:`biped.servo.mapping` uses it.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Iterable, Mapping

import numpy as np

from biped.errors import ModelNotFoundError

__all__ = [
    "Item",
    "Register",
    "ModelSpec",
    "MODELS",
    "BAUD_CODES",
    "model_by_number",
    "model_by_name",
    "model_names",
]


class Item(enum.Enum):
    """A control-table item the project uses.  A model lacking it has no entry."""

    MODEL_NUMBER = "model_number"
    FIRMWARE_VERSION = "firmware_version"
    ID = "id"
    BAUD_RATE = "baud_rate"
    RETURN_DELAY_TIME = "return_delay_time"
    DRIVE_MODE = "drive_mode"
    OPERATING_MODE = "operating_mode"
    CONTROL_MODE = "control_mode"  # XL-320 only: 1 wheel, 2 joint
    HOMING_OFFSET = "homing_offset"
    TEMPERATURE_LIMIT = "temperature_limit"
    MAX_VOLTAGE_LIMIT = "max_voltage_limit"
    MIN_VOLTAGE_LIMIT = "min_voltage_limit"
    PWM_LIMIT = "pwm_limit"  # X / MX(2.0), EEPROM
    CURRENT_LIMIT = "current_limit"  # X / MX(2.0) with current sensing, EEPROM
    MAX_TORQUE = "max_torque"  # Protocol 1.0 / XL-320, EEPROM; TORQUE_LIMIT starts from it
    VELOCITY_LIMIT = "velocity_limit"
    MAX_POSITION_LIMIT = "max_position_limit"  # CCW angle limit on 1.0 / XL-320
    MIN_POSITION_LIMIT = "min_position_limit"  # CW angle limit on 1.0 / XL-320
    ALARM_LED = "alarm_led"
    SHUTDOWN = "shutdown"
    TORQUE_ENABLE = "torque_enable"
    LED = "led"
    STATUS_RETURN_LEVEL = "status_return_level"
    REGISTERED_INSTRUCTION = "registered_instruction"
    HARDWARE_ERROR_STATUS = "hardware_error_status"
    POSITION_P_GAIN = "position_p_gain"
    GOAL_CURRENT = "goal_current"  # X / MX(2.0) with current sensing
    PROFILE_ACCELERATION = "profile_acceleration"
    PROFILE_VELOCITY = "profile_velocity"
    GOAL_ACCELERATION = "goal_acceleration"  # MX on 1.0
    MOVING_SPEED = "moving_speed"
    TORQUE_LIMIT = "torque_limit"
    GOAL_POSITION = "goal_position"
    MOVING = "moving"
    PRESENT_LOAD = "present_load"
    PRESENT_CURRENT = "present_current"
    PRESENT_VELOCITY = "present_velocity"
    PRESENT_POSITION = "present_position"
    PRESENT_VOLTAGE = "present_voltage"
    PRESENT_TEMPERATURE = "present_temperature"


@dataclass(frozen=True)
class Register:
    """One item of a control table.  ``default`` is the value after power-on."""

    address: int
    size: int
    access: str  # "R" or "RW"
    eeprom: bool
    default: int = 0
    signed: bool = False


@dataclass(frozen=True)
class ModelSpec:
    """One Dynamixel model: its position scale and its control table."""

    name: str
    number: int
    protocol: float
    resolution: int  # steps across range_deg
    range_deg: float
    min_position: int
    max_position: int
    zero_position: int
    velocity_unit_rpm: float  # what 1 in PROFILE_VELOCITY / MOVING_SPEED means
    max_velocity_rpm: float  # no-load speed at the recommended voltage
    control_table_size: int
    registers: Mapping[Item, Register] = field(repr=False)
    default_baudrate: int = 57600
    series: str = "X"  # key into BAUD_CODES
    aliases: tuple[str, ...] = field(default=())

    def reg(self, item: Item) -> Register:
        """The register of ``item``; KeyError naming the model if it lacks one."""
        try:
            return self.registers[item]
        except KeyError:
            raise KeyError(f"{self.name} (model {self.number}) has no {item.name}") from None

    def has(self, item: Item) -> bool:
        return item in self.registers

    @property
    def deg_per_step(self) -> float:
        return self.range_deg / self.resolution

    @property
    def min_deg(self) -> float:
        """The angle of ``min_position`` (degrees from the zero position)."""
        return (self.min_position - self.zero_position) * self.deg_per_step

    @property
    def max_deg(self) -> float:
        return (self.max_position - self.zero_position) * self.deg_per_step

    @property
    def max_velocity_dps(self) -> float:
        return self.max_velocity_rpm * 6.0

    def position_of(self, deg):
        """Degrees from the zero position -> whole steps (int64), the one formula used
        everywhere: ``zero_position + rint(deg * resolution / range_deg)``.  Not clipped."""
        steps = np.rint(np.asarray(deg, dtype=np.float64) * (self.resolution / self.range_deg))
        return (steps + self.zero_position).astype(np.int64)

    def degrees_of(self, position):
        """Steps -> degrees from the zero position (float64)."""
        pos = np.asarray(position, dtype=np.float64)
        return (pos - self.zero_position) * (self.range_deg / self.resolution)

    def baud_code(self, baudrate: int) -> int | None:
        """The BAUD_RATE register value for ``baudrate``, None if the model cannot run at it."""
        return BAUD_CODES[self.series].get(int(baudrate))

    def baudrates(self) -> tuple[int, ...]:
        return tuple(sorted(BAUD_CODES[self.series]))


# --- baud rate register values (e-Manual "Baud Rate" of each family) --------------------

_P2_BAUDS = {9600: 0, 57600: 1, 115200: 2, 1_000_000: 3, 2_000_000: 4, 3_000_000: 5,
             4_000_000: 6, 4_500_000: 7}
# Protocol 1.0: value = 2 Mbps / (baud) - 1; the e-Manual lists these.
_AX_BAUDS = {1_000_000: 1, 500_000: 3, 400_000: 4, 250_000: 7, 200_000: 9, 115200: 16,
             57600: 34, 19200: 103, 9600: 207}
_MX1_BAUDS = {**_AX_BAUDS, 2_250_000: 250, 2_500_000: 251, 3_000_000: 252}
_XL320_BAUDS = {9600: 0, 57600: 1, 115200: 2, 1_000_000: 3}

BAUD_CODES: Mapping[str, Mapping[int, int]] = MappingProxyType({
    "X": MappingProxyType(_P2_BAUDS),       # X series and MX on 2.0
    "AX": MappingProxyType(_AX_BAUDS),
    "MX1": MappingProxyType(_MX1_BAUDS),
    "XL320": MappingProxyType(_XL320_BAUDS),
})


# --- control tables ------------------------------------------------------------------------
# Rows: (item, address, size, access, default, signed).  EEPROM is below ``ram_start``.

I = Item  # noqa: E741  (short name keeps the tables readable)

# X series (XM430-W350, XM430-W210, XM540-W270, XL430-W250) and MX-28/MX-64 on 2.0.
_X_COMMON = (
    (I.MODEL_NUMBER, 0, 2, "R", None, False),
    (I.FIRMWARE_VERSION, 6, 1, "R", 45, False),  # idle
    (I.ID, 7, 1, "RW", 1, False),
    (I.BAUD_RATE, 8, 1, "RW", 1, False),
    (I.RETURN_DELAY_TIME, 9, 1, "RW", 250, False),
    (I.DRIVE_MODE, 10, 1, "RW", 0, False),
    (I.OPERATING_MODE, 11, 1, "RW", 3, False),
    (I.HOMING_OFFSET, 20, 4, "RW", 0, True),
    (I.PWM_LIMIT, 36, 2, "RW", 885, False),  # 885 = 100 %
    (I.MAX_POSITION_LIMIT, 48, 4, "RW", 4095, False),
    (I.MIN_POSITION_LIMIT, 52, 4, "RW", 0, False),
    (I.SHUTDOWN, 63, 1, "RW", 52, False),
    (I.TORQUE_ENABLE, 64, 1, "RW", 0, False),
    (I.LED, 65, 1, "RW", 0, False),
    (I.STATUS_RETURN_LEVEL, 68, 1, "RW", 2, False),
    (I.REGISTERED_INSTRUCTION, 69, 1, "R", 0, False),
    (I.HARDWARE_ERROR_STATUS, 70, 1, "R", 0, False),
    (I.PROFILE_ACCELERATION, 108, 4, "RW", 0, False),
    (I.PROFILE_VELOCITY, 112, 4, "RW", 0, False),
    (I.GOAL_POSITION, 116, 4, "RW", 2048, True),  # idle
    (I.MOVING, 122, 1, "R", 0, False),
    (I.PRESENT_LOAD, 126, 2, "R", 0, True),
    (I.PRESENT_VELOCITY, 128, 4, "R", 0, True),
    (I.PRESENT_POSITION, 132, 4, "R", 2048, True),  # idle
    (I.PRESENT_VOLTAGE, 144, 2, "R", 120, False),  # idle
    (I.PRESENT_TEMPERATURE, 146, 1, "R", 30, False),  # idle
)


def _x_table(*, temp_limit: int, max_volt: int, min_volt: int, velocity_limit: int,
             p_gain: int, current: bool, current_limit: int = 1193):
    rows = list(_X_COMMON) + [
        (I.TEMPERATURE_LIMIT, 31, 1, "RW", temp_limit, False),
        (I.MAX_VOLTAGE_LIMIT, 32, 2, "RW", max_volt, False),
        (I.MIN_VOLTAGE_LIMIT, 34, 2, "RW", min_volt, False),
        (I.VELOCITY_LIMIT, 44, 4, "RW", velocity_limit, False),
        (I.POSITION_P_GAIN, 84, 2, "RW", p_gain, False),
    ]
    if current:
        # Goal Current starts at the Current Limit (unit 2.69 mA on every one of them)
        rows += [(I.PRESENT_CURRENT, 126, 2, "R", 0, True),
                 (I.CURRENT_LIMIT, 38, 2, "RW", current_limit, False),
                 (I.GOAL_CURRENT, 102, 2, "RW", current_limit, True)]
    return rows


# AX-12A, AX-18A (Protocol 1.0, 1024 steps over 300 degrees).
_AX_COMMON = (
    (I.MODEL_NUMBER, 0, 2, "R", None, False),
    (I.FIRMWARE_VERSION, 2, 1, "R", 24, False),  # idle
    (I.ID, 3, 1, "RW", 1, False),
    (I.BAUD_RATE, 4, 1, "RW", 1, False),
    (I.RETURN_DELAY_TIME, 5, 1, "RW", 250, False),
    (I.MIN_POSITION_LIMIT, 6, 2, "RW", 0, False),
    (I.MAX_POSITION_LIMIT, 8, 2, "RW", 1023, False),
    (I.MIN_VOLTAGE_LIMIT, 12, 1, "RW", 60, False),
    (I.MAX_VOLTAGE_LIMIT, 13, 1, "RW", 140, False),
    (I.STATUS_RETURN_LEVEL, 16, 1, "RW", 2, False),
    (I.ALARM_LED, 17, 1, "RW", 36, False),
    (I.SHUTDOWN, 18, 1, "RW", 36, False),
    (I.TORQUE_ENABLE, 24, 1, "RW", 0, False),
    (I.LED, 25, 1, "RW", 0, False),
    (I.GOAL_POSITION, 30, 2, "RW", 512, False),  # idle
    (I.MOVING_SPEED, 32, 2, "RW", 0, False),
    (I.PRESENT_POSITION, 36, 2, "R", 512, False),  # idle
    (I.PRESENT_VELOCITY, 38, 2, "R", 0, False),  # "present speed": bit 10 = direction
    (I.PRESENT_LOAD, 40, 2, "R", 0, False),  # bit 10 = direction
    (I.PRESENT_VOLTAGE, 42, 1, "R", 111, False),  # idle
    (I.PRESENT_TEMPERATURE, 43, 1, "R", 30, False),  # idle
    (I.REGISTERED_INSTRUCTION, 44, 1, "R", 0, False),
    (I.MOVING, 46, 1, "R", 0, False),
)


def _ax_table(*, temp_limit: int, max_torque: int):
    return list(_AX_COMMON) + [
        (I.TEMPERATURE_LIMIT, 11, 1, "RW", temp_limit, False),
        (I.MAX_TORQUE, 14, 2, "RW", max_torque, False),
        (I.TORQUE_LIMIT, 34, 2, "RW", max_torque, False),  # initial value = Max Torque
    ]


# MX-28 / MX-64 on Protocol 1.0: AX addresses, 4096 steps over 360, PID instead of
# compliance, goal acceleration at 73.
def _mx1_table(*, max_volt: int):
    rows = [r for r in _ax_table(temp_limit=80, max_torque=1023)
            if r[0] not in (I.MAX_POSITION_LIMIT, I.GOAL_POSITION, I.PRESENT_POSITION,
                            I.MAX_VOLTAGE_LIMIT, I.FIRMWARE_VERSION, I.BAUD_RATE,
                            I.PRESENT_VOLTAGE)]
    return rows + [
        (I.FIRMWARE_VERSION, 2, 1, "R", 39, False),  # idle
        (I.BAUD_RATE, 4, 1, "RW", 34, False),
        (I.MAX_POSITION_LIMIT, 8, 2, "RW", 4095, False),
        (I.MAX_VOLTAGE_LIMIT, 13, 1, "RW", max_volt, False),
        (I.POSITION_P_GAIN, 28, 1, "RW", 32, False),
        (I.GOAL_POSITION, 30, 2, "RW", 2048, False),  # idle
        (I.PRESENT_POSITION, 36, 2, "R", 2048, False),  # idle
        (I.PRESENT_VOLTAGE, 42, 1, "R", 120, False),  # idle
        (I.GOAL_ACCELERATION, 73, 1, "RW", 0, False),
    ]


# XL-320: Protocol 2.0 packets, but its own small table.
_XL320 = (
    (I.MODEL_NUMBER, 0, 2, "R", None, False),
    (I.FIRMWARE_VERSION, 2, 1, "R", 29, False),  # idle
    (I.ID, 3, 1, "RW", 1, False),
    (I.BAUD_RATE, 4, 1, "RW", 3, False),
    (I.RETURN_DELAY_TIME, 5, 1, "RW", 250, False),
    (I.MIN_POSITION_LIMIT, 6, 2, "RW", 0, False),
    (I.MAX_POSITION_LIMIT, 8, 2, "RW", 1023, False),
    (I.CONTROL_MODE, 11, 1, "RW", 2, False),
    (I.TEMPERATURE_LIMIT, 12, 1, "RW", 65, False),
    (I.MIN_VOLTAGE_LIMIT, 13, 1, "RW", 60, False),
    (I.MAX_VOLTAGE_LIMIT, 14, 1, "RW", 90, False),
    (I.MAX_TORQUE, 15, 2, "RW", 1023, False),
    (I.STATUS_RETURN_LEVEL, 17, 1, "RW", 2, False),
    (I.SHUTDOWN, 18, 1, "RW", 3, False),
    (I.TORQUE_ENABLE, 24, 1, "RW", 0, False),
    (I.LED, 25, 1, "RW", 0, False),
    (I.POSITION_P_GAIN, 29, 1, "RW", 32, False),
    (I.GOAL_POSITION, 30, 2, "RW", 512, False),  # idle
    (I.MOVING_SPEED, 32, 2, "RW", 0, False),
    (I.TORQUE_LIMIT, 35, 2, "RW", 1023, False),
    (I.PRESENT_POSITION, 37, 2, "R", 512, False),  # idle
    (I.PRESENT_VELOCITY, 39, 2, "R", 0, False),
    (I.PRESENT_LOAD, 41, 2, "R", 0, False),
    (I.PRESENT_VOLTAGE, 45, 1, "R", 74, False),  # idle
    (I.PRESENT_TEMPERATURE, 46, 1, "R", 30, False),  # idle
    (I.REGISTERED_INSTRUCTION, 47, 1, "R", 0, False),
    (I.MOVING, 49, 1, "R", 0, False),
    (I.HARDWARE_ERROR_STATUS, 50, 1, "R", 0, False),
)


def _registers(rows: Iterable[tuple], *, number: int, ram_start: int) -> Mapping[Item, Register]:
    table: dict[Item, Register] = {}
    for item, address, size, access, default, signed in rows:
        if item in table:
            raise AssertionError(f"duplicate {item} in table of model {number}")
        table[item] = Register(address, size, access, address < ram_start,
                               number if default is None else default, signed)
    return MappingProxyType(dict(sorted(table.items(), key=lambda kv: kv[1].address)))


def _x4096(name, number, protocol, rows, *, rpm, unit, size, baud, series, ram_start,
           aliases=()):
    return ModelSpec(name=name, number=number, protocol=protocol, resolution=4096,
                     range_deg=360.0, min_position=0, max_position=4095, zero_position=2048,
                     velocity_unit_rpm=unit, max_velocity_rpm=rpm, control_table_size=size,
                     registers=_registers(rows, number=number, ram_start=ram_start),
                     default_baudrate=baud, series=series, aliases=tuple(aliases))


def _ax1024(name, number, protocol, rows, *, rpm, size, baud, series, aliases=()):
    return ModelSpec(name=name, number=number, protocol=protocol, resolution=1024,
                     range_deg=300.0, min_position=0, max_position=1023, zero_position=512,
                     velocity_unit_rpm=0.111, max_velocity_rpm=rpm, control_table_size=size,
                     registers=_registers(rows, number=number, ram_start=24),
                     default_baudrate=baud, series=series, aliases=tuple(aliases))


_X = dict(unit=0.229, size=662, baud=57600, series="X", ram_start=64)

_ALL = (
    # name, number; no-load rpm at the recommended voltage (12 V unless noted)
    _x4096("XM430-W350", 1020, 2.0, _x_table(temp_limit=80, max_volt=160, min_volt=95,
           velocity_limit=350, p_gain=800, current=True), rpm=46.0, **_X),
    _x4096("XM430-W210", 1030, 2.0, _x_table(temp_limit=80, max_volt=160, min_volt=95,
           velocity_limit=330, p_gain=800, current=True), rpm=77.0, **_X),
    _x4096("XL430-W250", 1060, 2.0, _x_table(temp_limit=72, max_volt=140, min_volt=60,
           velocity_limit=265, p_gain=640, current=False), rpm=57.0, **_X),  # at 11.1 V
    _x4096("XM540-W270", 1120, 2.0, _x_table(temp_limit=80, max_volt=160, min_volt=95,
           velocity_limit=128, p_gain=800, current=True, current_limit=2047), rpm=30.0, **_X),
    _x4096("MX-28(2.0)", 30, 2.0, _x_table(temp_limit=80, max_volt=160, min_volt=95,
           velocity_limit=380, p_gain=850, current=False), rpm=55.0, **_X),
    _x4096("MX-64(2.0)", 311, 2.0, _x_table(temp_limit=80, max_volt=160, min_volt=95,
           velocity_limit=435, p_gain=850, current=True, current_limit=1941), rpm=63.0, **_X),
    _x4096("MX-28(1.0)", 29, 1.0, _mx1_table(max_volt=160), rpm=55.0, unit=0.114, size=74,
           baud=57600, series="MX1", ram_start=24),
    _x4096("MX-64(1.0)", 310, 1.0, _mx1_table(max_volt=240), rpm=63.0, unit=0.114, size=74,
           baud=57600, series="MX1", ram_start=24),
    _ax1024("AX-12A", 12, 1.0, _ax_table(temp_limit=70, max_torque=1023), rpm=59.0, size=50,
            baud=1_000_000, series="AX", aliases=("AX-12", "AX-12+")),
    _ax1024("AX-18A", 18, 1.0, _ax_table(temp_limit=75, max_torque=983), rpm=97.0, size=50,
            baud=1_000_000, series="AX", aliases=("AX-18F",)),
    _ax1024("XL-320", 350, 2.0, list(_XL320), rpm=114.0, size=53, baud=1_000_000,
            series="XL320", aliases=("XL320",)),  # at 7.4 V
)

del I

MODELS: Mapping[int, ModelSpec] = MappingProxyType({m.number: m for m in _ALL})


def _norm(name: str) -> str:
    return "".join(str(name).upper().split())


# Names that need the protocol to pick a model: "MX-28" -> MX-28(1.0) or MX-28(2.0).
_BY_NAME: dict[str, list[ModelSpec]] = {}
for _m in _ALL:
    keys = {_norm(_m.name), *(_norm(a) for a in _m.aliases)}
    if "(" in _m.name:
        keys.add(_norm(_m.name.split("(")[0]))
    for _k in keys:
        _BY_NAME.setdefault(_k, []).append(_m)
del _m, _k, keys


def model_names() -> tuple[str, ...]:
    """Every canonical model name, in table order."""
    return tuple(m.name for m in _ALL)


def model_by_number(number: int) -> ModelSpec:
    """The model with this model number; ModelNotFoundError naming the known ones."""
    try:
        return MODELS[int(number)]
    except (KeyError, TypeError, ValueError):
        known = ", ".join(f"{m.number} ({m.name})" for m in _ALL)
        raise ModelNotFoundError(
            f"unknown Dynamixel model number {number!r}; known: {known}") from None


def model_by_name(name: str, protocol: float | None = None) -> ModelSpec:
    """The model called ``name`` (case and spaces ignored: "xm430-w350", "AX-12A",
    "MX-28(2.0)").  "MX-28" / "MX-64" need ``protocol`` to choose 1.0 or 2.0."""
    found = _BY_NAME.get(_norm(name), [])
    if len(found) > 1 and protocol is not None:
        found = [m for m in found if m.protocol == float(protocol)]
    if len(found) == 1:
        return found[0]
    if len(found) > 1:
        raise ModelNotFoundError(
            f"model {name!r} exists on both protocols; valid: "
            + ", ".join(m.name for m in found))
    raise ModelNotFoundError(
        f"unknown Dynamixel model {name!r}; valid: " + ", ".join(model_names()))
