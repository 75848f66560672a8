"""Dynamixel control tables as data.

Every table below is the model's whole control table as its ROBOTIS e-Manual page lists it
(emanual.robotis.com/docs/en/dxl/x/xm430-w350 etc., source ROBOTIS-GIT/emanual
``docs/en/dxl/...``): every item's address, size, access and initial value, EEPROM and RAM,
and the indirect addresses.  The pages differ a little between models of one series, and
the tables follow each page: the XM430-W350 and MX (2.0) pages list Acceleration Limit (40),
the pages of the XM430-W210, XL430-W250 and XM540-W270 list Startup Configuration (60) and
Backup Ready (147) instead.  Where the e-Manual gives no initial value ("-": firmware
version, goal/present position, voltage, temperature) the default here is an idle value for
the emulator (centre position, 12 V or the model's nominal voltage, 30 degC), marked
``# idle`` in the tables.  :attr:`ModelSpec.registers` holds the items by name,
:attr:`ModelSpec.table` every entry in address order; what a model knows beyond the common
instructions (bulk read, fast read, how its EEPROM locks, its operating modes) are flags on
the spec, never guessed from its name.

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
    "EepromLock",
    "Indirect",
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
    """A control-table item by its e-Manual name.  A model lacking it has no entry.

    The indirect addresses and data (X series, MX on 2.0) are not items: they are numbered
    entries of :attr:`ModelSpec.table` (see :attr:`ModelSpec.indirect`)."""

    MODEL_NUMBER = "model_number"
    MODEL_INFORMATION = "model_information"
    FIRMWARE_VERSION = "firmware_version"
    ID = "id"
    BAUD_RATE = "baud_rate"
    RETURN_DELAY_TIME = "return_delay_time"
    DRIVE_MODE = "drive_mode"
    OPERATING_MODE = "operating_mode"
    CONTROL_MODE = "control_mode"  # XL-320 only: 1 wheel, 2 joint
    SECONDARY_ID = "secondary_id"
    PROTOCOL_TYPE = "protocol_type"
    HOMING_OFFSET = "homing_offset"
    MOVING_THRESHOLD = "moving_threshold"
    MULTI_TURN_OFFSET = "multi_turn_offset"  # MX on 1.0
    RESOLUTION_DIVIDER = "resolution_divider"  # MX on 1.0
    TEMPERATURE_LIMIT = "temperature_limit"
    MAX_VOLTAGE_LIMIT = "max_voltage_limit"
    MIN_VOLTAGE_LIMIT = "min_voltage_limit"
    PWM_LIMIT = "pwm_limit"
    CURRENT_LIMIT = "current_limit"
    ACCELERATION_LIMIT = "acceleration_limit"
    MAX_TORQUE = "max_torque"  # Protocol 1.0 / XL-320, EEPROM; TORQUE_LIMIT starts from it
    VELOCITY_LIMIT = "velocity_limit"
    MAX_POSITION_LIMIT = "max_position_limit"  # CCW angle limit on 1.0 / XL-320
    MIN_POSITION_LIMIT = "min_position_limit"  # CW angle limit on 1.0 / XL-320
    EXTERNAL_PORT_MODE_1 = "external_port_mode_1"
    EXTERNAL_PORT_MODE_2 = "external_port_mode_2"
    EXTERNAL_PORT_MODE_3 = "external_port_mode_3"
    STARTUP_CONFIGURATION = "startup_configuration"
    ALARM_LED = "alarm_led"
    SHUTDOWN = "shutdown"
    TORQUE_ENABLE = "torque_enable"
    LED = "led"
    CW_COMPLIANCE_MARGIN = "cw_compliance_margin"  # AX
    CCW_COMPLIANCE_MARGIN = "ccw_compliance_margin"
    CW_COMPLIANCE_SLOPE = "cw_compliance_slope"
    CCW_COMPLIANCE_SLOPE = "ccw_compliance_slope"
    STATUS_RETURN_LEVEL = "status_return_level"
    REGISTERED_INSTRUCTION = "registered_instruction"
    HARDWARE_ERROR_STATUS = "hardware_error_status"
    VELOCITY_I_GAIN = "velocity_i_gain"
    VELOCITY_P_GAIN = "velocity_p_gain"
    POSITION_D_GAIN = "position_d_gain"
    POSITION_I_GAIN = "position_i_gain"
    POSITION_P_GAIN = "position_p_gain"
    FEEDFORWARD_2ND_GAIN = "feedforward_2nd_gain"
    FEEDFORWARD_1ST_GAIN = "feedforward_1st_gain"
    BUS_WATCHDOG = "bus_watchdog"
    GOAL_PWM = "goal_pwm"
    GOAL_CURRENT = "goal_current"
    GOAL_VELOCITY = "goal_velocity"
    PROFILE_ACCELERATION = "profile_acceleration"
    PROFILE_VELOCITY = "profile_velocity"
    GOAL_ACCELERATION = "goal_acceleration"  # MX on 1.0
    MOVING_SPEED = "moving_speed"
    TORQUE_LIMIT = "torque_limit"
    GOAL_POSITION = "goal_position"
    REALTIME_TICK = "realtime_tick"
    MOVING = "moving"
    MOVING_STATUS = "moving_status"
    PRESENT_PWM = "present_pwm"
    PRESENT_LOAD = "present_load"
    PRESENT_CURRENT = "present_current"
    PRESENT_VELOCITY = "present_velocity"
    PRESENT_POSITION = "present_position"
    VELOCITY_TRAJECTORY = "velocity_trajectory"
    POSITION_TRAJECTORY = "position_trajectory"
    PRESENT_VOLTAGE = "present_voltage"
    PRESENT_TEMPERATURE = "present_temperature"
    BACKUP_READY = "backup_ready"
    EXTERNAL_PORT_DATA_1 = "external_port_data_1"
    EXTERNAL_PORT_DATA_2 = "external_port_data_2"
    EXTERNAL_PORT_DATA_3 = "external_port_data_3"
    LOCK = "lock"  # Protocol 1.0: 1 locks the EEPROM until power off
    PUNCH = "punch"
    CONSUMING_CURRENT = "consuming_current"  # MX-64 on 1.0 ("Current", 68)
    TORQUE_CONTROL_MODE_ENABLE = "torque_control_mode_enable"  # MX-64 on 1.0
    GOAL_TORQUE = "goal_torque"  # MX-64 on 1.0


class EepromLock(enum.Enum):
    """What keeps a model's EEPROM area from being written (e-Manual, "Torque Enable" and
    "Lock"): the X series, the MX on 2.0 and the XL-320 while torque is on; the Protocol 1.0
    models only once Lock (47) was set to 1, and then until power off."""

    TORQUE = "torque"
    LOCK_ITEM = "lock_item"


@dataclass(frozen=True)
class Indirect:
    """One block of indirect addresses: ``count`` 2-byte addresses from ``address``, each
    naming the control-table byte that the 1-byte entry at ``data + n`` reads and writes."""

    address: int
    data: int
    count: int


@dataclass(frozen=True)
class Register:
    """One item of a control table.  ``default`` is the value after power-on."""

    address: int
    size: int
    access: str  # "R" or "RW"
    eeprom: bool
    default: int = 0
    signed: bool = False
    name: str = ""  # the item's name (INDIRECT_DATA_3 for the numbered indirect entries)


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
    #: every entry of the control table as the e-Manual lists it, in address order
    table: tuple[Register, ...] = field(default=(), repr=False)
    indirect: tuple[Indirect, ...] = ()
    #: instructions and rules the model knows, beyond what every model does
    bulk_read: bool = True  # Protocol 1.0: only the MX series
    fast_read: bool = False  # Fast Sync/Bulk Read (X430/X540 firmware v45 and later)
    eeprom_lock: EepromLock = EepromLock.TORQUE
    #: Operating Mode values the model accepts (2.0 X/MX); empty: no such item
    operating_modes: frozenset[int] = frozenset()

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
# Rows: (item, address, size, access, initial value, signed), transcribed from each model's
# e-Manual page (emanual.robotis.com/docs/en/dxl/...: "Control Table of EEPROM Area" and
# "... of RAM Area").  EEPROM is below ``ram_start``.  Where the e-Manual gives no initial
# value ("-") the row says what a servo standing still at power-on reads, marked ``# idle``:
# goal and present position at the zero position, the nominal voltage, 30 degC, Goal PWM /
# Goal Current at their limits (what the firmware loads at power-on), a firmware version.

I = Item  # noqa: E741  (short name keeps the tables readable)

_X_EEPROM = (  # XM430-W350, XM430-W210, XL430-W250, XM540-W270, MX-28/MX-64 on 2.0
    (I.MODEL_NUMBER, 0, 2, "R", None, False),
    (I.MODEL_INFORMATION, 2, 4, "R", 0, False),  # idle
    (I.FIRMWARE_VERSION, 6, 1, "R", 45, False),  # idle
    (I.ID, 7, 1, "RW", 1, False),
    (I.BAUD_RATE, 8, 1, "RW", 1, False),
    (I.RETURN_DELAY_TIME, 9, 1, "RW", 250, False),
    (I.DRIVE_MODE, 10, 1, "RW", 0, False),
    (I.OPERATING_MODE, 11, 1, "RW", 3, False),
    (I.SECONDARY_ID, 12, 1, "RW", 255, False),
    (I.PROTOCOL_TYPE, 13, 1, "RW", 2, False),
    (I.HOMING_OFFSET, 20, 4, "RW", 0, True),
    (I.MOVING_THRESHOLD, 24, 4, "RW", 10, False),
    (I.PWM_LIMIT, 36, 2, "RW", 885, False),
    (I.MAX_POSITION_LIMIT, 48, 4, "RW", 4095, False),
    (I.MIN_POSITION_LIMIT, 52, 4, "RW", 0, False),
    (I.SHUTDOWN, 63, 1, "RW", 52, False),
)

_X_RAM = (
    (I.TORQUE_ENABLE, 64, 1, "RW", 0, False),
    (I.LED, 65, 1, "RW", 0, False),
    (I.STATUS_RETURN_LEVEL, 68, 1, "RW", 2, False),
    (I.REGISTERED_INSTRUCTION, 69, 1, "R", 0, False),
    (I.HARDWARE_ERROR_STATUS, 70, 1, "R", 0, False),
    (I.VELOCITY_P_GAIN, 78, 2, "RW", 100, False),
    (I.POSITION_I_GAIN, 82, 2, "RW", 0, False),
    (I.FEEDFORWARD_2ND_GAIN, 88, 2, "RW", 0, False),
    (I.FEEDFORWARD_1ST_GAIN, 90, 2, "RW", 0, False),
    (I.BUS_WATCHDOG, 98, 1, "RW", 0, False),
    (I.GOAL_PWM, 100, 2, "RW", 885, True),  # idle: PWM Limit
    (I.GOAL_VELOCITY, 104, 4, "RW", 0, True),  # idle
    (I.PROFILE_ACCELERATION, 108, 4, "RW", 0, False),
    (I.PROFILE_VELOCITY, 112, 4, "RW", 0, False),
    (I.GOAL_POSITION, 116, 4, "RW", 2048, True),  # idle
    (I.REALTIME_TICK, 120, 2, "R", 0, False),  # counts milliseconds, 0..32767
    (I.MOVING, 122, 1, "R", 0, False),
    (I.MOVING_STATUS, 123, 1, "R", 0, False),
    (I.PRESENT_PWM, 124, 2, "R", 0, True),  # idle
    (I.PRESENT_LOAD, 126, 2, "R", 0, True),  # idle (Present Current on models with current)
    (I.PRESENT_VELOCITY, 128, 4, "R", 0, True),  # idle
    (I.PRESENT_POSITION, 132, 4, "R", 2048, True),  # idle
    (I.VELOCITY_TRAJECTORY, 136, 4, "R", 0, True),  # idle
    (I.POSITION_TRAJECTORY, 140, 4, "R", 2048, True),  # idle
    (I.PRESENT_VOLTAGE, 144, 2, "R", 120, False),  # idle
    (I.PRESENT_TEMPERATURE, 146, 1, "R", 30, False),  # idle
)

#: X series and MX on 2.0: Indirect Address 1..28 at 168 (data 224) and 29..56 at 578
#: (data 634); Indirect Address n starts out naming its own Indirect Data n.
_X_INDIRECT = (Indirect(168, 224, 28), Indirect(578, 634, 28))


def _x_table(*, temp_limit: int, max_volt: int, min_volt: int, velocity_limit: int,
             velocity_i: int, position_d: int, position_p: int, current_limit: int | None,
             acceleration_limit: bool = False, startup: bool = False,
             backup_ready: bool = False, external_ports: bool = False):
    """The X-series table; the keywords are what the models' pages differ in."""
    rows = list(_X_EEPROM) + list(_X_RAM) + [
        (I.TEMPERATURE_LIMIT, 31, 1, "RW", temp_limit, False),
        (I.MAX_VOLTAGE_LIMIT, 32, 2, "RW", max_volt, False),
        (I.MIN_VOLTAGE_LIMIT, 34, 2, "RW", min_volt, False),
        (I.VELOCITY_LIMIT, 44, 4, "RW", velocity_limit, False),
        (I.VELOCITY_I_GAIN, 76, 2, "RW", velocity_i, False),
        (I.POSITION_D_GAIN, 80, 2, "RW", position_d, False),
        (I.POSITION_P_GAIN, 84, 2, "RW", position_p, False),
    ]
    if current_limit is not None:  # models with current sensing
        rows += [(I.CURRENT_LIMIT, 38, 2, "RW", current_limit, False),
                 (I.GOAL_CURRENT, 102, 2, "RW", current_limit, True),  # idle: Current Limit
                 (I.PRESENT_CURRENT, 126, 2, "R", 0, True)]  # idle
    if acceleration_limit:  # listed by the XM430-W350 and MX (2.0) pages
        rows.append((I.ACCELERATION_LIMIT, 40, 4, "RW", 32767, False))
    if external_ports:  # X540
        rows += [(I.EXTERNAL_PORT_MODE_1, 56, 1, "RW", 3, False),
                 (I.EXTERNAL_PORT_MODE_2, 57, 1, "RW", 3, False),
                 (I.EXTERNAL_PORT_MODE_3, 58, 1, "RW", 3, False),
                 (I.EXTERNAL_PORT_DATA_1, 152, 2, "RW", 0, False),  # idle
                 (I.EXTERNAL_PORT_DATA_2, 154, 2, "RW", 0, False),  # idle
                 (I.EXTERNAL_PORT_DATA_3, 156, 2, "RW", 0, False)]  # idle
    if startup:  # firmware v46 pages: Startup Configuration (60) and Backup Ready (147)
        rows.append((I.STARTUP_CONFIGURATION, 60, 1, "RW", 0, False))
    if backup_ready:
        rows.append((I.BACKUP_READY, 147, 1, "R", 0, False))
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
    (I.CW_COMPLIANCE_MARGIN, 26, 1, "RW", 1, False),
    (I.CCW_COMPLIANCE_MARGIN, 27, 1, "RW", 1, False),
    (I.CW_COMPLIANCE_SLOPE, 28, 1, "RW", 32, False),
    (I.CCW_COMPLIANCE_SLOPE, 29, 1, "RW", 32, False),
    (I.GOAL_POSITION, 30, 2, "RW", 512, False),  # idle
    (I.MOVING_SPEED, 32, 2, "RW", 0, False),  # idle
    (I.PRESENT_POSITION, 36, 2, "R", 512, False),  # idle
    (I.PRESENT_VELOCITY, 38, 2, "R", 0, False),  # "Present Speed": bit 10 = direction
    (I.PRESENT_LOAD, 40, 2, "R", 0, False),  # bit 10 = direction
    (I.PRESENT_VOLTAGE, 42, 1, "R", 111, False),  # idle
    (I.PRESENT_TEMPERATURE, 43, 1, "R", 30, False),  # idle
    (I.REGISTERED_INSTRUCTION, 44, 1, "R", 0, False),
    (I.MOVING, 46, 1, "R", 0, False),
    (I.LOCK, 47, 1, "RW", 0, False),
    (I.PUNCH, 48, 2, "RW", 32, False),
)


def _ax_table(*, temp_limit: int, max_torque: int):
    return list(_AX_COMMON) + [
        (I.TEMPERATURE_LIMIT, 11, 1, "RW", temp_limit, False),
        (I.MAX_TORQUE, 14, 2, "RW", max_torque, False),
        (I.TORQUE_LIMIT, 34, 2, "RW", max_torque, False),  # initial value = Max Torque
    ]


# MX-28 / MX-64 on Protocol 1.0: AX addresses, 4096 steps over 360 degrees, PID gains
# instead of compliance, multi-turn offset, realtime tick, goal acceleration at 73.
def _mx1_table(*, max_volt: int, torque_control: bool):
    rows = [
        (I.MODEL_NUMBER, 0, 2, "R", None, False),
        (I.FIRMWARE_VERSION, 2, 1, "R", 39, False),  # idle
        (I.ID, 3, 1, "RW", 1, False),
        (I.BAUD_RATE, 4, 1, "RW", 34, False),
        (I.RETURN_DELAY_TIME, 5, 1, "RW", 250, False),
        (I.MIN_POSITION_LIMIT, 6, 2, "RW", 0, False),
        (I.MAX_POSITION_LIMIT, 8, 2, "RW", 4095, False),
        (I.TEMPERATURE_LIMIT, 11, 1, "RW", 80, False),
        (I.MIN_VOLTAGE_LIMIT, 12, 1, "RW", 60, False),
        (I.MAX_VOLTAGE_LIMIT, 13, 1, "RW", max_volt, False),
        (I.MAX_TORQUE, 14, 2, "RW", 1023, False),
        (I.STATUS_RETURN_LEVEL, 16, 1, "RW", 2, False),
        (I.ALARM_LED, 17, 1, "RW", 36, False),
        (I.SHUTDOWN, 18, 1, "RW", 36, False),
        (I.MULTI_TURN_OFFSET, 20, 2, "RW", 0, True),
        (I.RESOLUTION_DIVIDER, 22, 1, "RW", 1, False),
        (I.TORQUE_ENABLE, 24, 1, "RW", 0, False),
        (I.LED, 25, 1, "RW", 0, False),
        (I.POSITION_D_GAIN, 26, 1, "RW", 0, False),
        (I.POSITION_I_GAIN, 27, 1, "RW", 0, False),
        (I.POSITION_P_GAIN, 28, 1, "RW", 32, False),
        (I.GOAL_POSITION, 30, 2, "RW", 2048, False),  # idle
        (I.MOVING_SPEED, 32, 2, "RW", 0, False),  # idle
        (I.TORQUE_LIMIT, 34, 2, "RW", 1023, False),  # initial value = Max Torque
        (I.PRESENT_POSITION, 36, 2, "R", 2048, False),  # idle
        (I.PRESENT_VELOCITY, 38, 2, "R", 0, False),
        (I.PRESENT_LOAD, 40, 2, "R", 0, False),
        (I.PRESENT_VOLTAGE, 42, 1, "R", 120, False),  # idle
        (I.PRESENT_TEMPERATURE, 43, 1, "R", 30, False),  # idle
        (I.REGISTERED_INSTRUCTION, 44, 1, "R", 0, False),
        (I.MOVING, 46, 1, "R", 0, False),
        (I.LOCK, 47, 1, "RW", 0, False),
        (I.PUNCH, 48, 2, "RW", 0, False),
        (I.REALTIME_TICK, 50, 2, "R", 0, False),
        (I.GOAL_ACCELERATION, 73, 1, "RW", 0, False),
    ]
    if torque_control:  # MX-64
        rows += [(I.CONSUMING_CURRENT, 68, 2, "RW", 2048, False),  # idle: 2048 = no current
                 (I.TORQUE_CONTROL_MODE_ENABLE, 70, 1, "RW", 0, False),
                 (I.GOAL_TORQUE, 71, 2, "RW", 0, False)]
    return rows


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
    (I.POSITION_D_GAIN, 27, 1, "RW", 0, False),
    (I.POSITION_I_GAIN, 28, 1, "RW", 0, False),
    (I.POSITION_P_GAIN, 29, 1, "RW", 32, False),
    (I.GOAL_POSITION, 30, 2, "RW", 512, False),  # idle
    (I.MOVING_SPEED, 32, 2, "RW", 0, False),  # idle
    (I.TORQUE_LIMIT, 35, 2, "RW", 1023, False),  # idle: Max Torque
    (I.PRESENT_POSITION, 37, 2, "R", 512, False),  # idle
    (I.PRESENT_VELOCITY, 39, 2, "R", 0, False),
    (I.PRESENT_LOAD, 41, 2, "R", 0, False),
    (I.PRESENT_VOLTAGE, 45, 1, "R", 74, False),  # idle
    (I.PRESENT_TEMPERATURE, 46, 1, "R", 30, False),  # idle
    (I.REGISTERED_INSTRUCTION, 47, 1, "R", 0, False),
    (I.MOVING, 49, 1, "R", 0, False),
    (I.HARDWARE_ERROR_STATUS, 50, 1, "R", 0, False),
    (I.PUNCH, 51, 2, "RW", 32, False),
)


def _registers(rows: Iterable[tuple], *, number: int, ram_start: int) -> Mapping[Item, Register]:
    table: dict[Item, Register] = {}
    for item, address, size, access, default, signed in rows:
        if item in table:
            raise AssertionError(f"duplicate {item} in table of model {number}")
        table[item] = Register(address, size, access, address < ram_start,
                               number if default is None else default, signed, item.name)
    return MappingProxyType(dict(sorted(table.items(), key=lambda kv: kv[1].address)))


def _full_table(registers: Mapping[Item, Register], indirect: tuple[Indirect, ...]
                ) -> tuple[Register, ...]:
    """Every entry: the items (one per address; Present Load and Present Current share 126)
    and the numbered indirect addresses and data."""
    rows: dict[int, Register] = {}
    for reg in registers.values():
        rows.setdefault(reg.address, reg)
    n = 0
    for block in indirect:
        for k in range(block.count):
            n += 1
            rows[block.address + 2 * k] = Register(block.address + 2 * k, 2, "RW", False,
                                                   block.data + k, False,
                                                   f"INDIRECT_ADDRESS_{n}")
            rows[block.data + k] = Register(block.data + k, 1, "RW", False, 0, False,
                                            f"INDIRECT_DATA_{n}")
    return tuple(rows[a] for a in sorted(rows))


def _model(name, number, protocol, rows, *, resolution, range_deg, zero, unit, rpm, size,
           baud, series, ram_start, indirect=(), aliases=(), **flags):
    registers = _registers(rows, number=number, ram_start=ram_start)
    return ModelSpec(name=name, number=number, protocol=protocol, resolution=resolution,
                     range_deg=range_deg, min_position=0, max_position=resolution - 1,
                     zero_position=zero, velocity_unit_rpm=unit, max_velocity_rpm=rpm,
                     control_table_size=size, registers=registers, default_baudrate=baud,
                     series=series, aliases=tuple(aliases),
                     table=_full_table(registers, indirect), indirect=indirect, **flags)


def _x(name, number, rows, *, rpm, modes, fast_read=True):
    return _model(name, number, 2.0, rows, resolution=4096, range_deg=360.0, zero=2048,
                  unit=0.229, rpm=rpm, size=662, baud=57600, series="X", ram_start=64,
                  indirect=_X_INDIRECT, fast_read=fast_read, operating_modes=frozenset(modes))


def _p1(name, number, rows, *, resolution, range_deg, zero, unit, rpm, size, baud, series,
        bulk_read, aliases=()):
    return _model(name, number, 1.0, rows, resolution=resolution, range_deg=range_deg,
                  zero=zero, unit=unit, rpm=rpm, size=size, baud=baud, series=series,
                  ram_start=24, aliases=aliases, bulk_read=bulk_read,
                  eeprom_lock=EepromLock.LOCK_ITEM)


#: Operating Mode values (e-Manual "Operating Mode(11)"): 0 current, 1 velocity, 3 position,
#: 4 extended position, 5 current-based position, 16 PWM; models without current sensing
#: (XL430, MX-28) know 1, 3, 4, 16.
_MODES_CURRENT = (0, 1, 3, 4, 5, 16)
_MODES_NO_CURRENT = (1, 3, 4, 16)

_ALL = (
    # name, number; no-load rpm at the recommended voltage (12 V unless noted)
    _x("XM430-W350", 1020, _x_table(temp_limit=80, max_volt=160, min_volt=95,
       velocity_limit=350, velocity_i=1920, position_d=0, position_p=800, current_limit=1193,
       acceleration_limit=True), rpm=46.0, modes=_MODES_CURRENT),
    _x("XM430-W210", 1030, _x_table(temp_limit=80, max_volt=160, min_volt=95,
       velocity_limit=330, velocity_i=1920, position_d=0, position_p=800, current_limit=1193,
       startup=True, backup_ready=True), rpm=77.0, modes=_MODES_CURRENT),
    _x("XL430-W250", 1060, _x_table(temp_limit=72, max_volt=140, min_volt=60,
       velocity_limit=265, velocity_i=1000, position_d=4000, position_p=640,
       current_limit=None, startup=True, backup_ready=True), rpm=57.0,  # at 11.1 V
       modes=_MODES_NO_CURRENT),
    _x("XM540-W270", 1120, _x_table(temp_limit=80, max_volt=160, min_volt=95,
       velocity_limit=128, velocity_i=1920, position_d=0, position_p=800, current_limit=2047,
       startup=True, backup_ready=True, external_ports=True), rpm=30.0,
       modes=_MODES_CURRENT),
    _x("MX-28(2.0)", 30, _x_table(temp_limit=80, max_volt=160, min_volt=95,
       velocity_limit=380, velocity_i=1920, position_d=0, position_p=850, current_limit=None,
       acceleration_limit=True), rpm=55.0, modes=_MODES_NO_CURRENT, fast_read=False),
    _x("MX-64(2.0)", 311, _x_table(temp_limit=80, max_volt=160, min_volt=95,
       velocity_limit=435, velocity_i=1920, position_d=0, position_p=850, current_limit=1941,
       acceleration_limit=True), rpm=63.0, modes=_MODES_CURRENT, fast_read=False),
    _p1("MX-28(1.0)", 29, _mx1_table(max_volt=160, torque_control=False), resolution=4096,
        range_deg=360.0, zero=2048, unit=0.114, rpm=55.0, size=74, baud=57600, series="MX1",
        bulk_read=True),
    _p1("MX-64(1.0)", 310, _mx1_table(max_volt=240, torque_control=True), resolution=4096,
        range_deg=360.0, zero=2048, unit=0.114, rpm=63.0, size=74, baud=57600, series="MX1",
        bulk_read=True),
    _p1("AX-12A", 12, _ax_table(temp_limit=70, max_torque=1023), resolution=1024,
        range_deg=300.0, zero=512, unit=0.111, rpm=59.0, size=50, baud=1_000_000,
        series="AX", bulk_read=False, aliases=("AX-12", "AX-12+")),
    _p1("AX-18A", 18, _ax_table(temp_limit=75, max_torque=983), resolution=1024,
        range_deg=300.0, zero=512, unit=0.111, rpm=97.0, size=50, baud=1_000_000,
        series="AX", bulk_read=False, aliases=("AX-18F",)),
    _model("XL-320", 350, 2.0, list(_XL320), resolution=1024, range_deg=300.0, zero=512,
           unit=0.111, rpm=114.0, size=53, baud=1_000_000, series="XL320", ram_start=24,
           aliases=("XL320",)),  # at 7.4 V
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
