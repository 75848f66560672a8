"""Fault injection for the emulated bus, each switchable per test, seeded.

Times (``at_s``) are seconds after the bus was created (:attr:`EmulatedChain.start`).
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field

from biped.emulator.servo import HARDWARE_KINDS

__all__ = ["Faults"]


@dataclass
class Faults:
    """What goes wrong on the emulated bus.

    - ``drop_reply_fraction``: this fraction of status packets is never sent (the servo did
      the work, the answer is lost), so the host times out.
    - ``corrupt_crc_fraction``: this fraction of status packets arrives with a wrong CRC
      (1.0: checksum), so the host sees a corrupt packet.
    - ``absent``: ids that are not on the bus at all (never answer, never act).
    - :meth:`stop_answering`: a servo goes silent (and deaf) from ``at_s`` on.
    - :meth:`hardware_error`: a servo raises overload / overheating / voltage (also
      ``electrical_shock``, ``encoder`` on 2.0) at ``at_s``; it drops torque if its Shutdown
      mask says so, as the real firmware does, and reports it in every status packet.
    - ``port_vanish_after_packets``: after that many instruction packets the port is gone,
      failing as an unplugged USB adapter does under pyserial on POSIX: ``termios.error``
      from ``reset_input_buffer`` (the SDK's ``clearPort`` before every packet),
      ``serial.SerialException`` from ``write`` / ``read``, ``OSError`` from ``in_waiting``.
    - :meth:`imu_bias`: the IMU (an emulated OpenCR) reads this much more than the truth:
      gyro rad/s, accelerometer m/s^2, the robot's x, y, z (``imu_gyro_bias``,
      ``imu_acc_bias``);
    - :meth:`imu_noise`: and white noise of these standard deviations on each axis, each
      reading (``imu_gyro_noise`` rad/s, ``imu_acc_noise`` m/s^2);
    - ``seed``: the random choices of the fractions and the noise are reproducible.
    """

    drop_reply_fraction: float = 0.0
    corrupt_crc_fraction: float = 0.0
    absent: set[int] = field(default_factory=set)
    port_vanish_after_packets: int | None = None
    seed: int = 0
    stops: dict[int, float] = field(default_factory=dict)
    hardware: list[tuple[int, float, str]] = field(default_factory=list)
    imu_gyro_bias: tuple[float, float, float] = (0.0, 0.0, 0.0)
    imu_acc_bias: tuple[float, float, float] = (0.0, 0.0, 0.0)
    imu_gyro_noise: float = 0.0
    imu_acc_noise: float = 0.0

    def __post_init__(self) -> None:
        for name in ("drop_reply_fraction", "corrupt_crc_fraction"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{name} = {value}; valid: 0..1")
        if self.port_vanish_after_packets is not None and self.port_vanish_after_packets < 0:
            raise ValueError("port_vanish_after_packets must be >= 0")
        self.absent = set(self.absent)
        self._rng = random.Random(self.seed)
        self._check_imu()

    def _check_imu(self) -> None:
        for name in ("imu_gyro_bias", "imu_acc_bias"):
            value = tuple(float(v) for v in getattr(self, name))
            if len(value) != 3 or not all(math.isfinite(v) for v in value):
                raise ValueError(f"{name} = {getattr(self, name)!r}; valid: 3 finite numbers")
            setattr(self, name, value)
        for name in ("imu_gyro_noise", "imu_acc_noise"):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} = {value}; valid: a standard deviation >= 0")
            setattr(self, name, value)

    def imu_bias(self, gyro=(0.0, 0.0, 0.0), acc=(0.0, 0.0, 0.0)) -> "Faults":
        """The IMU reads ``gyro`` rad/s and ``acc`` m/s^2 (robot x, y, z) above the truth."""
        self.imu_gyro_bias, self.imu_acc_bias = tuple(gyro), tuple(acc)
        self._check_imu()
        return self

    def imu_noise(self, gyro_std: float = 0.0, acc_std: float = 0.0) -> "Faults":
        """White noise on every IMU reading: ``gyro_std`` rad/s, ``acc_std`` m/s^2 per axis."""
        self.imu_gyro_noise, self.imu_acc_noise = gyro_std, acc_std
        self._check_imu()
        return self

    def imu_noise_sample(self) -> tuple[list[float], list[float]]:
        """One reading's noise: (gyro x, y, z), (acc x, y, z)."""
        g, a, rng = self.imu_gyro_noise, self.imu_acc_noise, self._rng
        return [rng.gauss(0.0, g) for _ in range(3)], [rng.gauss(0.0, a) for _ in range(3)]

    def stop_answering(self, servo_id: int, at_s: float) -> "Faults":
        """Servo ``servo_id`` stops answering (and acting) at ``at_s``."""
        self.stops[int(servo_id)] = float(at_s)
        return self

    def hardware_error(self, servo_id: int, at_s: float, kind: str) -> "Faults":
        """Servo ``servo_id`` raises hardware error ``kind`` at ``at_s``."""
        if kind not in HARDWARE_KINDS:
            raise ValueError(f"hardware error kind {kind!r}; valid: {', '.join(HARDWARE_KINDS)}")
        self.hardware.append((int(servo_id), float(at_s), kind))
        return self

    def drop(self) -> bool:
        return self.drop_reply_fraction > 0 and self._rng.random() < self.drop_reply_fraction

    def corrupt(self) -> bool:
        return self.corrupt_crc_fraction > 0 and self._rng.random() < self.corrupt_crc_fraction
