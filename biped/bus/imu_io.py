"""The IMU on the servo bus (the OP3's OpenCR board): the servos' power switch and the
per-frame read of its gyro and accelerometer.  A mixin of :class:`biped.bus.DynamixelBus`.

On the OP3 the servos get their power through the OpenCR: ROBOTIS's op3_manager, offset
tuner and action editor first write 1 to the board's address 24 (dynamixel power), then
wait for the servos; :meth:`ImuMixin.power_servos` does the same.
"""

from __future__ import annotations

import time

from biped.errors import BusError, CorruptPacketError, ServoTimeoutError
from biped.imu.opencr import IMU_BLOCK, POWER_ADDRESS
from biped.imu.reading import ImuReading

__all__ = ["ImuMixin", "POWER_WAIT_S"]

#: how long the servos are waited for after their power was switched on
POWER_WAIT_S = 2.0
_POLL_S = 0.05


class ImuMixin:
    """power_servos / read_imu for :class:`biped.bus.DynamixelBus` (``self.imu``: the
    config's :class:`~biped.servo.config.ImuSpec`, or None)."""

    imu = None

    def power_servos(self, *, wait_s: float = POWER_WAIT_S) -> str | None:
        """With an IMU that switches the servos' power (an OpenCR): write 1 to its address
        24, and when it was off wait up to ``wait_s`` for a configured servo to answer.
        Returns what was done, to be said (None: no such IMU, or it does not answer, which
        the check against the config then reports)."""
        imu = self.imu
        if imu is None or not imu.switches_power or self.protocol != 2.0:
            return None
        where = f"the {imu.model.name} (id {imu.id}, address {POWER_ADDRESS})"

        def read_power() -> int:
            self.port.replies = 1
            model, result, error = self.ph.ping(self.port, imu.id)
            self._check(result, error, imu.id, "ping", strict=False)
            if model != imu.model.number:
                return -1  # not the board: written to never (the check names it)
            self.port.replies = 1
            value, result, error = self.ph.read1ByteTxRx(self.port, imu.id, POWER_ADDRESS)
            self._check(result, error, imu.id, "read dynamixel power", strict=False)
            return int(value)

        def switch_on() -> None:
            self.port.replies = 1
            result, error = self.ph.write1ByteTxRx(self.port, imu.id, POWER_ADDRESS, 1)
            self._check(result, error, imu.id, "write dynamixel power = 1", strict=False)

        try:
            was = self._retry(read_power)
            if was < 0:
                return None
            was_on = bool(was)
            self._retry(switch_on)
        except (ServoTimeoutError, CorruptPacketError):
            self.stats.failures -= 1  # reported by the check as a missing IMU
            return None
        if was_on:
            return f"servo power: on ({where} reads 1)"
        waited = self._wait_for_servos(wait_s)
        return (f"servo power: switched on through {where}" +
                (f"; the servos answered after {waited * 1000:.0f} ms" if waited is not None
                 else f"; no servo answered within {wait_s:g} s"))

    def _wait_for_servos(self, wait_s: float) -> float | None:
        """Seconds until the first configured servo answered a ping (None: none did)."""
        if not self.ids:
            return 0.0
        start = time.monotonic()
        sid = self.ids[0]
        while True:
            if self._ping2(sid) is not None:
                return time.monotonic() - start
            if time.monotonic() - start > wait_s:
                return None
            time.sleep(_POLL_S)

    def read_imu(self, t: float = 0.0, *, retries: int | None = None) -> ImuReading:
        """One read of the IMU's gyro and accelerometer (12 bytes from address 32), in
        ROBOTIS's conversion; ``t`` is stamped on the reading.  Timeouts and corrupt replies
        are retried and raise as for the servos (``retries``: default the bus's)."""
        imu = self.imu
        if imu is None:
            raise BusError("the config names no IMU")
        address, length = IMU_BLOCK

        def once() -> ImuReading:
            self.port.replies = 1
            data, result, error = self.ph.readTxRx(self.port, imu.id, address, length)
            self._check(result, error, imu.id, "read imu")
            if len(data) < length:
                self.stats.corrupt += 1
                raise CorruptPacketError(imu.id, f"read imu: {len(data)} data bytes, "
                                                 f"expected {length}")
            return ImuReading.from_bytes(bytes(data), t)

        return self._retry(once, retries)
