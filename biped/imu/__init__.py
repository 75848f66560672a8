"""The robot's IMU on the servo bus: the OP3's OpenCR board (ID 200, model 0x7400).

- :mod:`biped.imu.opencr`: the OpenCR's control table as data (:data:`OPENCR`), the
  addresses of its dynamixel power switch and of its gyro and accelerometer;
- :mod:`biped.imu.reading`: :class:`ImuReading` (SI units, the robot's axes) and ROBOTIS's
  conversion between it and the board's raw registers.
"""

from biped.imu.opencr import IMU_MODELS, OPENCR, DeviceSpec, device_name, imu_model_by_name
from biped.imu.reading import ImuReading

__all__ = ["DeviceSpec", "IMU_MODELS", "ImuReading", "OPENCR", "device_name",
           "imu_model_by_name"]
