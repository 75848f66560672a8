"""The read-failure policy: a failed read of the present positions is counted and the walk
goes on; a servo silent for ``silent_s`` in a row, or a hardware error, ends it.

With an IMU on the bus (``bus.imu``) every read of the positions is followed by one of the
IMU (:meth:`biped.bus.DynamixelBus.read_imu`); a failed IMU read is counted and said, and
never ends the walk (the balance is the walk side's business, the positions are the
safety's)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from biped.errors import BipedError, HardwareError, PortError, ServoError, ServoTimeoutError
from biped.imu.reading import ImuReading

__all__ = ["PresentReader", "Reading", "ServoSilent"]


class ServoSilent(ServoTimeoutError):
    """A servo's reads failed for ``silent_s`` in a row."""


@dataclass(frozen=True)
class Reading:
    """One frame's read: ``present`` (steps of the driven servos) or None (not read this
    frame, or it failed); ``attempted``: a read was made; ``message``: what went wrong;
    ``fatal``: the error that ends the walk (after the frame is recorded); ``imu``: the
    IMU's reading of this frame (None: no IMU, not read, or its read failed, then
    ``imu_failed``)."""

    present: np.ndarray | None = None
    attempted: bool = False
    message: str = ""
    fatal: BipedError | None = None
    imu: ImuReading | None = None
    imu_failed: bool = False

    @property
    def failed(self) -> bool:
        return self.attempted and self.present is None


NOT_READ = Reading()


class PresentReader:
    """Reads every ``read_every``-th frame; a lost port raises at once (PortError)."""

    def __init__(self, bus, *, rate_hz: float, read_every: int = 1, silent_s: float = 0.5) -> None:
        self.bus = bus
        self.read_every = max(1, int(read_every))
        #: failed reads in a row that mean a servo is silent (at least 3)
        self.silent_limit = max(3, int(math.ceil(silent_s * rate_hz / self.read_every)))
        self.failed_in_a_row = 0
        self.imu_errors = 0  # failed IMU reads, in all

    def read(self, index: int, *, enabled: bool = True, t: float = 0.0) -> Reading:
        """The read of frame ``index`` (and of the IMU, stamped ``t``); ``enabled=False``:
        none (a fault ramp, where the bus is already in trouble)."""
        if not enabled or index % self.read_every != 0:
            return NOT_READ
        try:
            present = np.asarray(self.bus.read_positions(), dtype=np.int64)
        except PortError:
            raise
        except HardwareError as err:
            return Reading(attempted=True, message=f"hardware error: {err}", fatal=err)
        except ServoError as err:
            return self._failed(err)
        self.failed_in_a_row = 0
        if getattr(self.bus, "imu", None) is None:
            return Reading(present=present, attempted=True)
        try:
            imu = self.bus.read_imu(t)
        except PortError:
            raise
        except ServoError as err:
            self.imu_errors += 1
            return Reading(present=present, attempted=True, message=f"imu: {err}",
                           imu_failed=True)
        return Reading(present=present, attempted=True, imu=imu)

    def _failed(self, err: ServoError) -> Reading:
        self.failed_in_a_row += 1
        fatal = None
        if self.failed_in_a_row >= self.silent_limit:
            fatal = ServoSilent(err.servo_id, f"{err.reason}; {self.failed_in_a_row} reads "
                                              "in a row failed")
        return Reading(attempted=True, message=f"read: {err}", fatal=fatal)
