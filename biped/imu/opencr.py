"""The OpenCR board of the ROBOTIS OP3 as a bus device: its control table as data.

The table is ROBOTIS's own device file for it (``robotis_device/devices/sensor/OPEN-CR.device``
of the ROBOTIS framework): Protocol 2.0, model number 0x7400 (29696), an AX-like layout with
its RAM from 24.  On the OP3 address 24 ("torque enable" in the file) switches the power of
the servo chain: ROBOTIS's op3_manager, offset tuner and action editor write 1 there, then
wait for the servos, before anything else.  Values the file gives no initial value for are
what an idle board reads, marked ``# idle`` (as in :mod:`biped.servo.models`).
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

from biped.servo.models import BAUD_CODES, Register, model_by_number

__all__ = ["ACC_ADDRESS", "DeviceSpec", "GYRO_ADDRESS", "IMU_BLOCK", "IMU_MODELS", "OPENCR",
           "OPENCR_ID", "POWER_ADDRESS", "device_name", "imu_model_by_name"]


@dataclass(frozen=True)
class DeviceSpec:
    """A device on the servo bus that is no servo: its control table by item name."""

    name: str
    number: int
    protocol: float
    control_table_size: int
    registers: Mapping[str, Register] = field(repr=False)
    ram_start: int
    default_id: int
    series: str = "X"  # key into BAUD_CODES (the Protocol 2.0 codes)
    bulk_read: bool = True
    fast_read: bool = False

    def reg(self, name: str) -> Register:
        try:
            return self.registers[name]
        except KeyError:
            raise KeyError(f"{self.name} (model {self.number}) has no {name}") from None

    @property
    def table(self) -> tuple[Register, ...]:
        return tuple(sorted(self.registers.values(), key=lambda r: r.address))

    def baud_code(self, baudrate: int) -> int | None:
        return BAUD_CODES[self.series].get(int(baudrate))


# name, address, size, access, initial value, signed
_OPENCR_ROWS = (
    ("model_number", 0, 2, "R", 0x7400, False),
    ("firmware_version", 2, 1, "R", 1, False),  # idle
    ("id", 3, 1, "RW", 200, False),
    ("baud_rate", 4, 1, "RW", 4, False),  # idle: 2 Mbaud, the OP3's bus
    ("return_delay_time", 5, 1, "RW", 0, False),  # idle
    ("status_return_level", 16, 1, "RW", 2, False),
    ("dynamixel_power", 24, 1, "RW", 1, False),  # "torque_enable" in the device file
    ("led", 25, 1, "RW", 0, False),
    ("led_rgb", 26, 2, "RW", 0, False),
    ("buzzer", 28, 2, "RW", 0, False),
    ("button", 30, 1, "R", 0, False),
    ("present_voltage", 31, 1, "R", 120, False),  # 0.1 V; idle: 12 V
    ("gyro_x", 32, 2, "R", 0, True),
    ("gyro_y", 34, 2, "R", 0, True),
    ("gyro_z", 36, 2, "R", 0, True),
    ("acc_x", 38, 2, "R", 0, True),
    ("acc_y", 40, 2, "R", 0, True),
    ("acc_z", 42, 2, "R", 0, True),
    ("roll", 44, 2, "R", 0, False),
    ("pitch", 46, 2, "R", 0, False),
    ("yaw", 48, 2, "R", 0, False),
    ("imu_control", 50, 1, "RW", 0, False),
)

OPENCR = DeviceSpec(
    name="OpenCR", number=0x7400, protocol=2.0, control_table_size=51,
    registers=MappingProxyType({name: Register(a, s, acc, a < 24, d, sg, name)
                                for name, a, s, acc, d, sg in _OPENCR_ROWS}),
    ram_start=24, default_id=200)

OPENCR_ID = OPENCR.default_id
POWER_ADDRESS = OPENCR.reg("dynamixel_power").address
GYRO_ADDRESS = OPENCR.reg("gyro_x").address
ACC_ADDRESS = OPENCR.reg("acc_x").address
#: gyro x, y, z then acc x, y, z: one 12-byte read
IMU_BLOCK = (GYRO_ADDRESS, ACC_ADDRESS + 6 - GYRO_ADDRESS)

#: the IMU models a config may name (``imu: {model: ...}``), by name
IMU_MODELS: Mapping[str, DeviceSpec] = MappingProxyType({OPENCR.name: OPENCR})
_KNOWN = {d.number: d for d in IMU_MODELS.values()}


def imu_model_by_name(name: str) -> DeviceSpec | None:
    """The IMU model called ``name`` (case and spaces ignored; "OpenCR", "open-cr"), or None."""
    def norm(s: str) -> str:
        return "".join(ch for ch in str(s).upper() if ch.isalnum())

    for key, spec in IMU_MODELS.items():
        if norm(key) == norm(name):
            return spec
    return None


def imu_model_hint(name: str) -> str:
    near = difflib.get_close_matches(str(name), list(IMU_MODELS), n=1, cutoff=0.4)
    return f"did you mean {near[0]!r}? " if near else ""


def device_name(number: int) -> str | None:
    """The name of the device with this model number, servo or not (None: unknown)."""
    if number in _KNOWN:
        return _KNOWN[number].name
    try:
        return model_by_number(number).name
    except Exception:  # noqa: BLE001 - an unknown model is a None, not an error
        return None
