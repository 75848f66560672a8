"""An IMU reading in SI units and the robot's axes, and the OpenCR's raw registers.

ROBOTIS's conversion (ROBOTIS-OP3 ``open_cr_module``), which this follows so that a program
reading a real board gets the same numbers:

- gyro: a raw count is 2000 / 32800 deg/s (+-2000 dps over +-32800), turned into rad/s;
- accelerometer: a raw count is 2 / 32768 g (+-2 g), 1 g = 9.80665 m/s^2;
- axes: the board lies turned half round about the vertical in the robot, so the robot's
  x and y are the board's -x and -y, and z is z (x forward, y left, z up, the axes of the
  robot's ``body_link``).  Standing still the accelerometer reads +1 g along z: what an
  accelerometer measures is the specific force, gravity's reaction included.

open_cr_module then low-pass filters each value (0.4 new, 0.6 old, once a cycle); that is
its own smoothing, not part of the conversion, and is left to whoever closes a loop on it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["ACC_G_PER_COUNT", "AXIS_SIGNS", "GRAVITY", "GYRO_DPS_PER_COUNT", "ImuReading",
           "raw_from_si"]

GRAVITY = 9.80665  # m/s^2 per g, ROBOTIS's G_ACC
GYRO_DPS_PER_COUNT = 2000.0 / 32800.0
ACC_G_PER_COUNT = 2.0 / 32768.0
#: robot axis = sign * board axis, for x, y, z
AXIS_SIGNS = np.array([-1.0, -1.0, 1.0])

_GYRO_SCALE = GYRO_DPS_PER_COUNT * math.pi / 180.0  # rad/s per count
_ACC_SCALE = ACC_G_PER_COUNT * GRAVITY  # m/s^2 per count
_INT16 = (-32768, 32767)


@dataclass(frozen=True)
class ImuReading:
    """One reading: ``gyro`` (rad/s) and ``acc`` (m/s^2, specific force) about and along
    the robot's x (forward), y (left), z (up); ``t`` the time it was read (the player's
    clock, s)."""

    gyro: tuple[float, float, float]
    acc: tuple[float, float, float]
    t: float = 0.0

    @classmethod
    def from_raw(cls, raw, t: float = 0.0) -> "ImuReading":
        """From the six signed registers gyro x, y, z, acc x, y, z (board axes)."""
        r = np.asarray(raw, dtype=np.float64)
        gyro = AXIS_SIGNS * r[:3] * _GYRO_SCALE + 0.0  # + 0.0: no -0.0
        acc = AXIS_SIGNS * r[3:6] * _ACC_SCALE + 0.0
        return cls(tuple(gyro.tolist()), tuple(acc.tolist()), float(t))

    @classmethod
    def from_bytes(cls, data: bytes, t: float = 0.0) -> "ImuReading":
        """From the 12 bytes of a read of gyro_x .. acc_z (little-endian int16 each)."""
        return cls.from_raw(np.frombuffer(bytes(data[:12]), dtype="<i2"), t)

    @property
    def tilt_rad(self) -> float:
        """The angle between the robot's up axis and the measured up (at rest: the tilt)."""
        ax, ay, az = self.acc
        norm = math.sqrt(ax * ax + ay * ay + az * az)
        return math.acos(max(-1.0, min(1.0, az / norm))) if norm > 0 else float("nan")


def raw_from_si(gyro, acc) -> np.ndarray:
    """The six int16 registers (board axes) a board reads for ``gyro`` (rad/s) and ``acc``
    (m/s^2) in the robot's axes: the inverse of :meth:`ImuReading.from_raw`, rounded and
    saturated as the sensor's range is."""
    g = AXIS_SIGNS * np.asarray(gyro, dtype=np.float64) / _GYRO_SCALE
    a = AXIS_SIGNS * np.asarray(acc, dtype=np.float64) / _ACC_SCALE
    raw = np.rint(np.concatenate([g, a]))
    return np.clip(raw, *_INT16).astype(np.int64)
