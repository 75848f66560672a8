"""An emulated OpenCR board (the OP3's, ID 200): its control table from
:data:`biped.imu.opencr.OPENCR`, an IMU that reads what a source says the torso does, and
the switch of the servo chain's power (address 24).

The chain (:class:`biped.emulator.engine.chain.EmulatedChain`) talks to it as to a servo:
ping, read, write, reboot, factory reset.  The IMU values are computed when a read covers
them: ``source(now)`` gives the torso's angular velocity (rad/s) and specific force
(m/s^2) in the robot's axes (default: standing still, 0 and +1 g up), the chain's
:class:`~biped.emulator.faults.Faults` add a bias and noise, and ROBOTIS's conversion
(:func:`biped.imu.reading.raw_from_si`) turns them into the board's registers.  The board's
own orientation estimate (roll, pitch, yaw) is not emulated and reads 0.
"""

from __future__ import annotations

import itertools
from typing import Callable

import numpy as np

from biped.emulator.faults import Faults
from biped.imu.opencr import ACC_ADDRESS, GYRO_ADDRESS, OPENCR, POWER_ADDRESS, DeviceSpec
from biped.imu.reading import GRAVITY, raw_from_si
from biped.protocol.packets import Error2

__all__ = ["EmulatedOpenCR", "ImuSource", "at_rest"]

#: now (bus clock, s) -> (angular velocity rad/s, specific force m/s^2), robot axes
ImuSource = Callable[[float], tuple[np.ndarray, np.ndarray]]
_VERSIONS = itertools.count(-1, -1)  # EmulatedServo.version counts up; these down: never equal
_IMU_START, _IMU_END = GYRO_ADDRESS, ACC_ADDRESS + 6
_REST = (np.zeros(3), np.array([0.0, 0.0, GRAVITY]))


def at_rest(now: float) -> tuple[np.ndarray, np.ndarray]:  # noqa: ARG001
    """A board standing still and level: no rotation, +1 g up."""
    return _REST


class EmulatedOpenCR:
    """The board at ``id`` (default 200); ``power``: whether the servos' power is on at
    start (the board's address 24).  ``on_power(on, now)`` is called when a write switches
    it (the chain powers its servos up or down)."""

    is_servo = False

    def __init__(self, id: int | None = None, *, spec: DeviceSpec = OPENCR, power: bool = True,
                 source: ImuSource = at_rest) -> None:
        self.model = spec
        self.protocol = spec.protocol
        self.fast_read = spec.fast_read
        self.mem = bytearray(spec.control_table_size)
        self._regs = {r.address: r for r in spec.table}
        self._owner: list[int | None] = [None] * spec.control_table_size
        for r in spec.table:
            for a in range(r.address, r.address + r.size):
                self._owner[a] = r.address
        self.source = source
        self.faults = Faults()
        self.on_power: Callable[[bool, float], None] | None = None
        self.version = next(_VERSIONS)
        self._reset(keep_id=False)
        if id is not None:
            self.mem[spec.reg("id").address] = int(id)
        self.mem[POWER_ADDRESS] = int(bool(power))
        self.reads = 0  # reads that covered the IMU registers

    # --- identity, as the chain asks a servo -----------------------------------------

    def _get(self, name: str) -> int:
        r = self.model.reg(name)
        return int.from_bytes(self.mem[r.address:r.address + r.size], "little", signed=r.signed)

    @property
    def id(self) -> int:
        return self._get("id")

    @property
    def power(self) -> bool:
        """Whether the servo chain has power (address 24)."""
        return bool(self.mem[POWER_ADDRESS])

    @property
    def firmware_version(self) -> int:
        return self._get("firmware_version")

    @property
    def baudrate(self) -> int | None:
        code = self._get("baud_rate")
        return next((b for b, c in self._codes().items() if c == code), None)

    def _codes(self):
        from biped.servo.models import BAUD_CODES

        return BAUD_CODES[self.model.series]

    def set_baudrate(self, baudrate: int) -> None:
        code = self.model.baud_code(baudrate)
        if code is None:
            raise ValueError(f"{self.model.name} cannot run at {baudrate} baud")
        self.mem[self.model.reg("baud_rate").address] = code
        self.version = next(_VERSIONS)

    @property
    def return_delay_s(self) -> float:
        return self._get("return_delay_time") * 2e-6

    @property
    def status_return_level(self) -> int:
        return self._get("status_return_level")

    def status_error_bits(self) -> int:
        return 0

    def update(self, now: float) -> None:  # noqa: ARG002 - nothing moves by itself
        return None

    # --- the IMU ---------------------------------------------------------------------

    def sample(self, now: float) -> np.ndarray:
        """The six raw registers (board axes) the IMU reads at ``now``."""
        gyro, acc = self.source(now)
        gyro = np.asarray(gyro, dtype=np.float64) + self.faults.imu_gyro_bias
        acc = np.asarray(acc, dtype=np.float64) + self.faults.imu_acc_bias
        if self.faults.imu_gyro_noise or self.faults.imu_acc_noise:
            g_noise, a_noise = self.faults.imu_noise_sample()
            gyro, acc = gyro + g_noise, acc + a_noise
        return raw_from_si(gyro, acc)

    # --- reads and writes ------------------------------------------------------------

    def read(self, address: int, length: int, now: float) -> tuple[int, bytes]:
        end = address + length
        if address < 0 or length < 0 or end > len(self.mem):
            return Error2.ACCESS, b""
        if address < _IMU_END and _IMU_START < end:
            self.reads += 1
            raw = self.sample(now)
            self.mem[_IMU_START:_IMU_END] = b"".join(
                int(v).to_bytes(2, "little", signed=True) for v in raw)
        return 0, bytes(self.mem[address:end])

    def check_write(self, address: int, data: bytes) -> int:
        end = address + len(data)
        if address < 0 or end > len(self.mem) or not data:
            return Error2.ACCESS
        a = address
        while a < end:
            start = self._owner[a]
            if start is None:
                return Error2.ACCESS
            reg = self._regs[start]
            if start < address or start + reg.size > end:
                return Error2.DATA_LENGTH
            if reg.access != "RW":
                return Error2.ACCESS
            value = int.from_bytes(data[start - address:start - address + reg.size], "little")
            if reg.name in ("dynamixel_power",) and value not in (0, 1):
                return Error2.DATA_RANGE
            if reg.name == "id" and value > 252:
                return Error2.DATA_RANGE
            if reg.name == "status_return_level" and value > 2:
                return Error2.DATA_RANGE
            if reg.name == "baud_rate" and value not in self._codes().values():
                return Error2.DATA_RANGE
            a = start + reg.size
        return 0

    def write(self, address: int, data: bytes, now: float) -> int:
        err = self.check_write(address, bytes(data))
        if err:
            return err
        was = self.power
        self.mem[address:address + len(data)] = bytes(data)
        self.version = next(_VERSIONS)
        if self.power != was and self.on_power is not None:
            self.on_power(self.power, now)
        return 0

    def reg_write(self, address: int, data: bytes, now: float) -> int:  # noqa: ARG002
        return Error2.INSTRUCTION

    def action(self, now: float) -> int:  # noqa: ARG002
        return Error2.INSTRUCTION

    def reboot(self, now: float) -> None:
        """RAM back to its power-on values; the servos' power as it was (the board keeps
        them powered through its own reboot, as ROBOTIS's firmware does not cut it)."""
        power = self.power
        eeprom = bytes(self.mem[:self.model.ram_start])
        self._reset(keep_id=True)
        self.mem[:self.model.ram_start] = eeprom
        self.mem[POWER_ADDRESS] = int(power)

    power_cycle = reboot

    def factory_reset(self, option: int, now: float) -> None:  # noqa: ARG002
        power = self.power
        keep_id = option in (0x01, 0x02)
        baud = self._get("baud_rate") if option == 0x02 else None
        self._reset(keep_id=keep_id)
        if baud is not None:
            self.mem[self.model.reg("baud_rate").address] = baud
        self.mem[POWER_ADDRESS] = int(power)

    def _reset(self, *, keep_id: bool) -> None:
        old_id = self.id if keep_id else None
        self.mem[:] = bytes(len(self.mem))
        for r in self.model.table:
            self.mem[r.address:r.address + r.size] = int(r.default).to_bytes(
                r.size, "little", signed=r.signed)
        if old_id is not None:
            self.mem[self.model.reg("id").address] = old_id
        self.version = next(_VERSIONS)

    def __repr__(self) -> str:
        return f"EmulatedOpenCR(id={self.id}, power={int(self.power)})"
