"""How fast a robot can walk a mood: the playback speed that keeps every servo within its
speed limit.

A walk synthesised for a small robot's proportions has the human joint angles on a
Froude-scaled (shorter) cycle, so its joints turn faster than a human's; on the OP3 the
knees would need more than twice what an XM430-W350 can turn.  The slew limiter keeps the
robot safe either way, but a lagging knee scuffs the foot and flattens the mood.  Playing
the walk slower keeps its shape: joint speeds scale with the playback speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from biped.servo.mapping import ServoMap

__all__ = ["SpeedFit", "fit_speed", "peak_joint_speeds", "robot_speed"]

# Samples per cycle for the peak speed; the curves are piecewise polynomials in the phase,
# so a fine grid measures their steepest stretch closely.
_SAMPLES = 2048


@dataclass(frozen=True)
class SpeedFit:
    """``factor``: the largest playback speed (<= 1, times the mood's own tempo) at which
    no servo exceeds its speed limit; ``joint``: the servo that sets it; ``peak_dps``: what
    that joint would need at speed 1; ``limit_dps``: its limit."""

    factor: float
    joint: str
    peak_dps: float
    limit_dps: float

    @property
    def playback(self) -> float:
        """The factor to play at: ``factor`` floored to 0.01 (so the figure shown is the one
        used, and it stays within the limits), 1 when the walk already fits."""
        return 1.0 if self.factor >= 1.0 else max(0.01, math.floor(self.factor * 100) / 100)

    def __str__(self) -> str:
        if self.factor >= 1.0:
            return "every joint within its speed limit at the mood's own tempo"
        return (f"speed {self.factor:.2f}: at the mood's own tempo {self.joint} would need "
                f"{self.peak_dps:.0f} deg/s, its limit is {self.limit_dps:.0f} deg/s")


def peak_joint_speeds(walk, servo_map: ServoMap) -> np.ndarray:
    """``(S,)`` the fastest each servo turns (deg/s) over a cycle of ``walk`` at its own
    tempo, after clamping to the servo's limits (a clamped stretch does not move)."""
    phase = np.arange(_SAMPLES + 1) / _SAMPLES
    joint = servo_map.joint_degrees(walk.angles_at(phase % 1.0))
    joint = np.clip(joint, servo_map.skeleton_lower_deg, servo_map.skeleton_upper_deg)
    return np.abs(np.diff(joint, axis=0)).max(axis=0) * _SAMPLES / walk.period_s


def fit_speed(walk, servo_map: ServoMap) -> SpeedFit:
    """The playback speed factor that keeps every servo of ``servo_map`` within its speed
    limit while walking ``walk`` (1.0 when it already is)."""
    peak = peak_joint_speeds(walk, servo_map)
    with np.errstate(divide="ignore"):
        ratio = np.where(peak > 0, servo_map.speed_limit_dps / peak, np.inf)
    i = int(np.argmin(ratio))
    return SpeedFit(factor=float(min(1.0, ratio[i])), joint=servo_map.joints[i],
                    peak_dps=float(peak[i]), limit_dps=float(servo_map.speed_limit_dps[i]))


def robot_speed(config, *, interp: str = "linear") -> SpeedFit:
    """The robot's playback speed: the slowest :func:`fit_speed` over the shipped moods, so
    that every shipped mood walks on this robot without a joint lagging behind, and the
    moods keep their tempo relative to each other (tired stays slower than normal)."""
    from biped.synthesis.mood import mood_names
    from biped.synthesis.walk import build_walk

    servo_map = ServoMap(config)
    fits = [fit_speed(build_walk(name, config.proportions, interp=interp), servo_map)
            for name in mood_names()]
    return min(fits, key=lambda f: f.factor)
