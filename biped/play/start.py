"""The start guard: where the robot stands before torque goes on, and whether it may.

Without the present pose there is no ramp from it (a ramp from a guessed pose would be a
jump), so torque never goes on.  A joint found a little outside its limits is moved to the
limit when torque goes on, at the servo's own profile speed; one far outside refuses the
start, as that move would be a jump (the robot was posed by hand, fell, or its offset is
wrong).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from biped.errors import BusError, HardwareError, ServoError, StartPoseError
from biped.play.servos import DrivenServos

__all__ = ["START_LIMIT_SLACK_DEG", "START_READ_ATTEMPTS", "StartGuard", "StartPose"]

#: reads of the present pose before the start (each with the bus's own retries)
START_READ_ATTEMPTS = 5
#: a joint found this far (degrees) or less outside its limits is moved to the limit when
#: torque goes on; one farther out refuses the start
START_LIMIT_SLACK_DEG = 5.0


@dataclass(frozen=True)
class StartPose:
    """Where the robot stands: ``present`` (steps, driven servos) as read, ``deg`` (joint
    degrees, every config servo: the present pose clipped to the limits, the rest pose for a
    servo not driven), ``warnings`` for each joint that torque-on will move to its limit."""

    present: np.ndarray
    deg: np.ndarray
    warnings: tuple[str, ...]


class StartGuard:
    """Reads the present pose and checks it against the limits (see the module)."""

    def __init__(self, bus, servos: DrivenServos, *, attempts: int = START_READ_ATTEMPTS,
                 slack_deg: float = START_LIMIT_SLACK_DEG) -> None:
        self.bus = bus
        self.servos = servos
        self.attempts = attempts
        self.slack_deg = slack_deg

    def check(self) -> StartPose:
        """The start pose; raises BusError when it cannot be read and StartPoseError when a
        joint stands too far outside its limits."""
        present = self.read_present()
        sv = self.servos
        full = np.array(sv.rest_deg_all, copy=True)
        full[sv.active] = sv.present_deg(present)
        lo = np.asarray(sv.map.lower_deg, float)
        hi = np.asarray(sv.map.upper_deg, float)
        clipped = np.clip(full, lo, hi)
        off = np.abs(clipped - full)
        outside = [int(i) for i in sv.active if off[i] > 1e-9]

        def where(i: int) -> str:
            s = sv.all[i]
            return f"{s.joint} (id {s.id}) is at {full[i]:.1f}°"

        far = [i for i in outside if off[i] > self.slack_deg]
        if far:
            raise StartPoseError("; ".join(
                f"{where(i)}, {off[i]:.1f}° outside its limits {lo[i]:.1f}..{hi[i]:.1f}°"
                for i in far) + "; torque was not switched on, as that would snap it to its "
                "limit: move it within its limits by hand, or check its offset (biped calibrate)")
        warnings = tuple(
            f"{where(i)}, outside its limits {lo[i]:.1f}..{hi[i]:.1f}°; torque on moves it to "
            "the limit at the servo's own speed limit (no goal outside the limits is ever sent)"
            for i in outside)
        return StartPose(present=present, deg=clipped, warnings=warnings)

    def read_present(self) -> np.ndarray:
        """The driven servos' present positions, read up to ``attempts`` times."""
        last: ServoError | None = None
        for _ in range(self.attempts):
            try:
                return np.asarray(self.bus.read_positions(), dtype=np.int64)
            except HardwareError:
                raise
            except ServoError as err:  # timeouts, corrupt replies (a PortError is no ServoError)
                last = err
        assert last is not None
        who = "" if last.servo_id is None else f" (joint {self.servos.joint_of(last.servo_id)})"
        raise BusError(f"cannot read the present positions before starting: {last}{who}; "
                       "torque was not switched on")
