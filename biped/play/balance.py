"""Balance feedback for the robot gait: the torso's tilt from the IMU, corrections of the
legs' joints on top of the track's commands, and a fall told from the IMU.

    bal = Balance.for_joints(joint_names, axes)        # the config's servo joints, in order
    bal.observe(reading, planned_rpy_deg)              # each IMU reading (one frame late)
    deg = commands + bal.corrections(stance)           # stance: (2,) weights, left, right
    bal.bind_track(track)                              # the capture step over a walk's track

- :class:`TiltFilter`: a complementary filter, the gyro integrated for the short term and
  the accelerometer's gravity for the long term (``tau_s``), gives roll and pitch (rad);
  the gyro's bias is learnt from the same difference (a PI filter).
- the ankle strategy (on by default): PD on the tilt error (measured minus the track's planned torso
  orientation) into the stance ankles' pitch and roll, which moves the centre of pressure
  under the sole toward the side the body falls to;
- the hip strategy (gain 0 by default: measured, it fells more pushes than it saves): PD
  on the same error into the hips' pitch and roll, keeping the torso (most of the mass
  above the hips) upright against a push, and growing with the capture point's distance
  (x + v / omega, omega = sqrt(g / z_com)) once it leaves the sole.
- the capture step (on by default, :mod:`biped.play.stepping`): once the capture point's
  deviation leaves what the ankles were measured to catch, the swinging foot lands sooner
  and further toward it, and the walk's later footsteps and the body follow that landing;
- :class:`FallDetector`: a fall is a tilt beyond :data:`FALL_TILT_DEG`, or a tilt beyond
  :data:`FALL_EARLY_DEG` that grows fast enough to get there within
  :data:`FALL_HORIZON_S`.

A correction of a joint is ``sign * gain * error`` with the sign the joint's axis along the
error's (a joint turning the body about the torso's y when the foot stands still), so the
module needs only each joint's axis in its parent's frame, which the robot file gives.
Every correction is bounded (:attr:`BalanceGains.max_deg`) and rate-limited
(:attr:`BalanceGains.max_rate_dps`): no jump; the servo map clamps into the joints' limits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from biped.errors import FallError
from biped.imu.reading import GRAVITY, ImuReading

__all__ = ["Balance", "BalanceGains", "FallDetector", "TiltFilter", "BALANCE_COLUMNS",
           "FALL_TILT_DEG", "FALL_EARLY_DEG", "FALL_HORIZON_S", "joint_axes"]

#: a torso tilted this far is falling, whatever its rate
FALL_TILT_DEG = 40.0
#: ... and beyond this, falling if its rate takes it past FALL_TILT_DEG within the horizon
FALL_EARLY_DEG = 20.0
FALL_HORIZON_S = 0.1

#: the telemetry's balance columns (estimate, its rates, the capture point, the corrections)
BALANCE_COLUMNS = ("balance.roll.deg", "balance.pitch.deg", "balance.roll_rate.deg_s",
                   "balance.pitch_rate.deg_s", "balance.capture_x.mm", "balance.capture_y.mm",
                   "balance.ankle_pitch.deg", "balance.ankle_roll.deg", "balance.hip_pitch.deg",
                   "balance.hip_roll.deg", "balance.l_step_x.mm", "balance.l_step_y.mm",
                   "balance.r_step_x.mm", "balance.r_step_y.mm")


@dataclass(frozen=True)
class BalanceGains:
    """Degrees of correction per degree of tilt error (``*_kp``) and per degree/s of its
    rate (``*_kd``, s); ``com_height_m``: the centre of mass's height for the capture point;
    ``sole_half_m``: (x, y) half length and width of the support, beyond which the capture
    point turns up the hip strategy by ``capture_gain`` per metre outside it."""

    ankle_kp: float = 0.6
    ankle_kd: float = 0.08
    # the hip and stepping strategies are off by default: measured on the simulated OP3
    # (normal, pushes at 2 s) each made more pushes fell than the ankles alone
    hip_kp: float = 0.0
    hip_kd: float = 0.0
    max_deg: float = 12.0
    max_rate_dps: float = 300.0
    tau_s: float = 2.0
    com_height_m: float = 0.23
    sole_half_m: tuple[float, float] = (0.06, 0.07)
    capture_gain: float = 20.0
    # the capture step (biped.play.stepping): a swinging foot's landing moves toward where
    # the capture point's deviation will be when it lands (growing beyond step_hold_m),
    # times step_gain (the IMU's estimate, from the torso's tilt, overshoots the centre of
    # mass's own), once the deviation is beyond step_from_m (x, y: what the ankles were
    # measured to catch); at most step_max_m (x, y) from the walk's shift, moved at most
    # step_rate_m_s; it lands within step_soonest_s (the rest of its swing at most
    # step_speedup times faster), is not started within step_latest_s of the planned strike
    # and is aimed while the first step_retarget of its swing lasts; step_gap_m: the least
    # distance across between the soles' centres; step_body_s: the body's move onto a new
    # footprint; step_tilt: the share of the torso's tilt the swing leg is aimed from
    step_gain: float = 0.5
    step_from_m: tuple[float, float] = (0.09, 0.07)
    step_hold_m: tuple[float, float] = (0.03, 0.03)
    step_max_m: tuple[float, float] = (0.10, 0.08)
    step_rate_m_s: float = 2.0
    step_soonest_s: float = 0.2
    step_speedup: float = 2.0
    step_latest_s: float = 0.05
    step_retarget: float = 0.6
    step_gap_m: float = 0.09
    step_body_s: float = 0.3
    step_tilt: float = 1.0


class TiltFilter:
    """Roll and pitch of the torso (rad, about x forward and y left, ZYX angles) from gyro
    and accelerometer readings: the gyro integrated, pulled toward the accelerometer's
    gravity at ``1 / tau_s`` and its bias learnt from the same difference (a PI
    complementary filter, critically damped: the bias settles in a few ``tau_s``)."""

    def __init__(self, tau_s: float = 1.0) -> None:
        self.tau_s = float(tau_s)
        self.roll = self.pitch = 0.0
        self.roll_rate = self.pitch_rate = 0.0
        self.bias = np.zeros(3)  # rad/s, body x, y, z (z is not observable: kept 0)
        self._t: float | None = None
        #: the walk has begun (the fall detector and the corrections act)
        self.moving = False

    @staticmethod
    def gravity_angles(acc) -> tuple[float, float]:
        ax, ay, az = acc
        return math.atan2(ay, az), math.atan2(-ax, math.hypot(ay, az))

    def start(self) -> None:
        self.moving = True

    def update(self, reading: ImuReading) -> None:
        r_acc, p_acc = self.gravity_angles(reading.acc)
        if self._t is None:
            self._t = reading.t
            self.roll, self.pitch = r_acc, p_acc
            return
        dt = max(0.0, reading.t - self._t)
        self._t = reading.t
        wx, wy, wz = np.asarray(reading.gyro, dtype=np.float64) - self.bias
        # body rates to the ZYX angles' rates
        sr, cr = math.sin(self.roll), math.cos(self.roll)
        self.roll_rate = wx + math.tan(self.pitch) * (sr * wy + cr * wz)
        self.pitch_rate = cr * wy - sr * wz
        roll = self.roll + self.roll_rate * dt
        pitch = self.pitch + self.pitch_rate * dt
        # the accelerometer only where it reads about 1 g (not while hit or in free fall)
        norm = math.sqrt(sum(v * v for v in reading.acc))
        if 0.7 * GRAVITY < norm < 1.3 * GRAVITY and dt > 0:
            er, ep = r_acc - roll, p_acc - pitch
            kp, ki = 2.0 / self.tau_s, 1.0 / self.tau_s ** 2
            roll += kp * er * dt
            pitch += kp * ep * dt
            self.bias[0] -= ki * er * dt
            self.bias[1] -= ki * ep * dt
        self.roll, self.pitch = roll, pitch

    @property
    def tilt_deg(self) -> float:
        """The angle between the torso's up axis and the vertical, degrees."""
        c = math.cos(self.roll) * math.cos(self.pitch)
        return math.degrees(math.acos(max(-1.0, min(1.0, c))))

    @property
    def tilt_rate_dps(self) -> float:
        """How fast :attr:`tilt_deg` grows, deg/s (negative: it shrinks)."""
        t = math.hypot(self.roll, self.pitch)
        if t < 1e-9:
            return math.degrees(math.hypot(self.roll_rate, self.pitch_rate))
        return math.degrees((self.roll * self.roll_rate + self.pitch * self.pitch_rate) / t)


@dataclass
class FallDetector:
    """Says a fall once: :meth:`check` raises :class:`FallError` (exit 6)."""

    tilt_deg: float = FALL_TILT_DEG
    early_deg: float = FALL_EARLY_DEG
    horizon_s: float = FALL_HORIZON_S
    #: the reading's time of the fall (None: none)
    detected_t: float | None = None
    detected_tilt_deg: float = 0.0

    def falling(self, tilt_deg: float, rate_dps: float) -> bool:
        return tilt_deg >= self.tilt_deg or (
            tilt_deg >= self.early_deg and tilt_deg + rate_dps * self.horizon_s >= self.tilt_deg)

    def check(self, t: float, tilt_deg: float, rate_dps: float, walk_start_t: float | None) -> None:
        if self.detected_t is not None or not self.falling(tilt_deg, rate_dps):
            return
        self.detected_t, self.detected_tilt_deg = float(t), float(tilt_deg)
        at = None if walk_start_t is None else t - walk_start_t
        when = "" if at is None else (f" {at:.2f} s into the walk" if at >= 0
                                      else " during the ramp to the walk's first frame")
        raise FallError(f"the robot is falling{when} (the IMU: torso tilted {tilt_deg:.0f} deg, "
                        f"{rate_dps:+.0f} deg/s): the walk was stopped and torque switched off, "
                        "the servos limp", fell_at_s=at)


def joint_axes(body_xml) -> dict[str, np.ndarray]:
    """Each hinge's axis in its parent body's frame (unit vectors), from the robot file."""
    import xml.etree.ElementTree as ET

    out: dict[str, np.ndarray] = {}
    for j in ET.parse(str(body_xml)).getroot().iter("joint"):
        if j.get("name") and j.get("axis"):
            a = np.array([float(v) for v in j.get("axis").split()])
            out[j.get("name")] = a / np.linalg.norm(a)
    return out


# what each corrected joint is: strategy (ankle/hip), about which torso axis (0 roll, 1
# pitch), the leg (0 left, 1 right)
_ROLES = {"l_ank_pitch": ("ankle", 1, 0), "r_ank_pitch": ("ankle", 1, 1),
          "l_ank_roll": ("ankle", 0, 0), "r_ank_roll": ("ankle", 0, 1),
          "l_hip_pitch": ("hip", 1, 0), "r_hip_pitch": ("hip", 1, 1),
          "l_hip_roll": ("hip", 0, 0), "r_hip_roll": ("hip", 0, 1)}


@dataclass
class Balance:
    """The feedback over the servos ``joints`` (config order); see the module's docstring."""

    joints: Sequence[str]
    axes: dict[str, np.ndarray]
    gains: BalanceGains = field(default_factory=BalanceGains)
    enabled: bool = True

    def __post_init__(self) -> None:
        n = len(self.joints)
        self.filter = TiltFilter(self.gains.tau_s)
        self.detector = FallDetector()
        #: per servo: (strategy index 0 ankle / 1 hip, error axis, leg, sign); -1: none
        self._idx = np.array([i for i, j in enumerate(self.joints) if j in _ROLES], dtype=np.intp)
        roles = [_ROLES[self.joints[i]] for i in self._idx]
        self._hip = np.array([r[0] == "hip" for r in roles], dtype=bool)
        self._axis = np.array([r[1] for r in roles], dtype=np.intp)
        self._leg = np.array([r[2] for r in roles], dtype=np.intp)
        self._sign = np.array([float(self.axes[self.joints[i]][r[1]])
                               for i, r in zip(self._idx, roles)])
        self._n = n
        self.strategy = np.zeros((2, 2))  # [ankle, hip] x [roll, pitch], degrees, as applied
        self.capture_m = np.zeros(2)
        self.error_deg = np.zeros(2)  # the torso's roll and pitch beyond the plan's
        self.walk_start_t: float | None = None
        self._last_t: float | None = None
        #: the capture step over the walk's track (biped.play.stepping), once bound
        self.stepping = None

    @classmethod
    def for_config(cls, config, *, enabled: bool = True,
                   gains: BalanceGains | None = None) -> "Balance":
        joints = [s.joint for s in config.servos]
        return cls(joints, joint_axes(config.body), gains or BalanceGains(), enabled)

    def start_walk(self, t: float) -> None:
        self.walk_start_t = t
        self.filter.start()

    def observe(self, reading: ImuReading, planned_rpy_deg=(0.0, 0.0, 0.0)) -> None:
        """One IMU reading; ``planned_rpy_deg``: the track's torso orientation at the frame
        it was read in.  Raises FallError on a fall."""
        f = self.filter
        f.update(reading)
        if not f.moving:
            return
        self.detector.check(reading.t, f.tilt_deg, f.tilt_rate_dps, self.walk_start_t)
        g = self.gains
        err = np.degrees([f.roll, f.pitch]) - np.asarray(planned_rpy_deg[:2], dtype=np.float64)
        self.error_deg = err
        rate = np.degrees([f.roll_rate, f.pitch_rate])
        # the capture point's lead over the torso, from its tilt about the feet
        omega = math.sqrt(GRAVITY / g.com_height_m)
        # (a pitch forward leans the torso forward, a roll about x leans it right)
        x = g.com_height_m * np.radians([err[1], -err[0]])  # forward, left of the support
        v = g.com_height_m * np.radians([rate[1], -rate[0]])
        self.capture_m = x + v / omega
        out = np.abs(self.capture_m) - np.asarray(g.sole_half_m)
        boost = 1.0 + g.capture_gain * float(np.max(np.maximum(out, 0.0)))
        target = np.array([g.ankle_kp * err + g.ankle_kd * rate,
                           boost * (g.hip_kp * err + g.hip_kd * rate)])
        target = np.clip(target, -g.max_deg, g.max_deg) if self.enabled else 0.0 * target
        dt = 0.0 if self._last_t is None else max(0.0, reading.t - self._last_t)
        self._last_t = reading.t
        step = g.max_rate_dps * dt
        self.strategy = self.strategy + np.clip(target - self.strategy, -step, step)

    def corrections(self, stance=(1.0, 1.0)) -> np.ndarray:
        """Degrees to add to each servo's command (config order): the ankles' share by
        ``stance`` (left, right: 1 on the floor, 0 swinging), the hips' on both."""
        out = np.zeros(self._n)
        if not self._idx.size:
            return out
        s = np.asarray(stance, dtype=np.float64)
        amount = self.strategy[self._hip.astype(np.intp), self._axis]
        weight = np.where(self._hip, 1.0, s[self._leg])
        out[self._idx] = self._sign * amount * weight
        return out

    def bind_track(self, track) -> None:
        """The capture step over ``track`` (when its gain is on and the feedback is)."""
        from biped.play.stepping import CaptureStep

        self.stepping = CaptureStep(track, self.gains) if self.enabled and \
            self.gains.step_gain > 0 else None

    @property
    def placement(self) -> np.ndarray:
        """Each foot's shift of its footstep (left, right; x, y in m) by the capture step."""
        return np.zeros((2, 2)) if self.stepping is None else self.stepping.shift

    def row(self) -> list[str]:
        """The telemetry's :data:`BALANCE_COLUMNS` now."""
        f = self.filter
        vals = [math.degrees(f.roll), math.degrees(f.pitch), math.degrees(f.roll_rate),
                math.degrees(f.pitch_rate), 1000 * self.capture_m[0], 1000 * self.capture_m[1],
                self.strategy[0, 1], self.strategy[0, 0], self.strategy[1, 1],
                self.strategy[1, 0], *(1000 * self.placement.reshape(-1))]
        return [f"{v:.4g}" for v in vals]
