"""Heading feedback for the robot gait: the torso's heading from the IMU's gyro, compared
with the heading the plan walks, and the difference taken back through the steering's
per-step turn (:meth:`biped.gait.steer.Steering.set_trim`).

    hold = HeadingHold(track.steering)
    hold.observe(reading, roll, pitch, plan_deg, trim_deg, standing)   # each IMU reading
    hold.before(t)                   # before the frames from walk time t are sampled

- :class:`GyroHeading`: the yaw rate about the vertical from the gyro (its body rates
  through the torso's roll and pitch, which the balance's tilt filter gives), less the
  gyro's bias about it; the bias is the mean rate read while the robot stands before the
  walk (the ramp to its first frame; the weight shift after it twists the torso), then
  held; the heading is that rate integrated from the walk's first frame on.  The
  accelerometer tells nothing about the heading, so a bias that changed after the start
  would drift it (the sensor's ``gyro_bias_dps`` is a constant one).
- :class:`HeadingHold`: the feet slip round less (or more) than the plan turns them; the
  slip is the plan's heading (as steered, the feedback's own turn in it) less the
  measured one, averaged over the last two double supports, a left and a right one (in a
  single support the torso twists about the stance hip, ahead of or behind the feet).
  Before each step lifts off (``STOP_NOTICE_S`` ahead of it, so that nothing already sent
  changes) the step is given a turn of ``gain`` times the slip the trims of the steps
  before it do not already make up (``turning_gain`` on a step the plan turns: 0 by
  default, see :class:`HeadingGains`), plus ``feed`` times the slip each degree the plan
  turned has caused so far on this walk times the step's own planned turn (0 by default),
  bounded per step and in its change from the step before: the soles' turn is blended over
  the step as every turn, so no joint jumps.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from biped.imu.reading import ImuReading

if TYPE_CHECKING:
    from biped.gait.steer import Steering

__all__ = ["GyroHeading", "HeadingGains", "HeadingHold", "HEADING_COLUMNS"]

#: the telemetry's heading columns: the estimate, the plan's heading without the feedback,
#: the feedback's turn in the plan so far, the last step's trim, the gyro's bias learnt
HEADING_COLUMNS = ("heading.deg", "heading.plan.deg", "heading.trim.deg",
                   "heading.step_trim.deg", "heading.gyro_bias.deg_s")
_EARLY_S = 0.005
_SAME_S = 0.05  # lift-offs this near are one (steps are longer)


@dataclass(frozen=True)
class HeadingGains:
    """``gain``: the share of the slip not yet made up given to the next step;
    ``feed``: the share of the slip per degree turned that each step's planned turn adds
    ahead of it; ``max_step_deg``: the most a step is trimmed; ``max_change_deg``: the most
    a trim changes from one step to the next."""

    gain: float = 0.6
    #: ... on a step the plan turns: measured on the simulated OP3, the torso's heading
    #: leads the feet's through a turn (the hips twist, and the robot yaws back 3-8 deg as
    #: it stops), so feedback within a turn took turn away that the stop then lost; a turn
    #: is played as planned and what it missed is taken back on the straight steps after it
    turning_gain: float = 0.0
    #: (0 by default, for the same reason)
    feed: float = 0.0
    #: a step turning less than this (deg) is straight
    straight_deg: float = 0.5
    max_step_deg: float = 6.0
    max_change_deg: float = 3.0
    #: the feed-forward's share is learnt only after the plan turned this much (deg)
    feed_from_deg: float = 5.0
    #: ... and it is at most this (the feet slip round at most half what they are turned)
    max_feed_share: float = 0.5


class GyroHeading:
    """The torso's heading (rad, + left) from gyro readings; see the module."""

    def __init__(self) -> None:
        self.heading = 0.0
        self.bias = 0.0  # rad/s about the vertical
        self.rate = 0.0  # rad/s, bias removed
        self._sum = 0.0
        self._n = 0
        self._t: float | None = None

    @staticmethod
    def yaw_rate(gyro, roll: float, pitch: float) -> float:
        """The ZYX yaw angle's rate from body rates ``gyro`` (rad/s) at ``roll``, ``pitch``."""
        _, wy, wz = gyro
        return (math.sin(roll) * wy + math.cos(roll) * wz) / max(math.cos(pitch), 0.1)

    def update(self, reading: ImuReading, roll: float, pitch: float, standing: bool) -> None:
        raw = self.yaw_rate(reading.gyro, roll, pitch)
        dt = 0.0 if self._t is None else max(0.0, reading.t - self._t)
        self._t = reading.t
        if standing:
            self._n += 1
            self._sum += raw
            self.bias = self._sum / self._n
            self.rate = 0.0
            return
        self.rate = raw - self.bias
        self.heading += self.rate * dt


@dataclass
class HeadingHold:
    """The feedback over ``steering`` (a :class:`~biped.gait.steer.Steering`); see the
    module."""

    steering: "Steering"
    gains: HeadingGains = field(default_factory=HeadingGains)
    notice_s: float = 0.15

    def __post_init__(self) -> None:
        self.gyro = GyroHeading()
        self.plan_deg = 0.0  # the plan's heading without the feedback, at the last reading
        self.trim_deg = 0.0  # the feedback's part of the plan's heading there
        self.step_trim_deg = 0.0  # the trim given to the last step decided
        # the last two double supports' slip and plan's heading (sums, readings): a left
        # and a right one
        self._supports: deque[list] = deque(maxlen=2)
        self._in_double = False
        self._decided: float | None = None  # the lift-off last decided

    @property
    def heading_deg(self) -> float:
        return math.degrees(self.gyro.heading)

    def observe(self, reading: ImuReading, roll: float, pitch: float, plan_deg: float,
                trim_deg: float, standing: bool, both_down: bool = False) -> None:
        """One reading; ``plan_deg``: the plan's heading (as steered, trims in) and
        ``trim_deg``: the trims' part of it, at the frame it was read in; ``standing``:
        the reading is from before the walk's first frame (the robot stands still);
        ``both_down``: that frame is in a double support (where the slip is measured)."""
        self.gyro.update(reading, roll, pitch, standing)
        self.plan_deg, self.trim_deg = plan_deg - trim_deg, trim_deg
        if standing:
            return
        if both_down:
            slip = plan_deg - self.heading_deg
            if not self._in_double:
                self._supports.append([0.0, 0.0, 0])
                self._in_double = True
            self._supports[-1][0] += slip
            self._supports[-1][1] += plan_deg
            self._supports[-1][2] += 1
        else:
            self._in_double = False

    @property
    def slip_share(self) -> float:
        """The slip so far per degree the plan turned (its heading, trims in, over the same
        double supports; 0 before it turned ``feed_from_deg``)."""
        done = [p / n for _, p, n in self._supports if n]
        turned = float(np.mean(done)) if done else 0.0
        if abs(turned) < self.gains.feed_from_deg:
            return 0.0
        return float(np.clip(self.slip_deg / turned, -self.gains.max_feed_share,
                             self.gains.max_feed_share))

    @property
    def slip_deg(self) -> float:
        """The slip over the last two double supports (0 before the walk's first)."""
        done = [a / n for a, _, n in self._supports if n]
        return float(np.mean(done)) if done else 0.0

    def before(self, t_s: float) -> None:
        """Walk time ``t_s`` is about to be sampled: the next step lifting off beyond the
        notice gets its trim if it has none yet."""
        st = self.steering
        # a trim is set a little before its lift-off (found again, a lift-off may move by
        # microseconds), and still beyond the notice
        lift = st.first_lift(t_s + self.notice_s + _EARLY_S)
        if lift is None or (self._decided is not None and lift <= self._decided + _SAME_S):
            return
        self._decided = lift
        g = self.gains
        owed = self.slip_deg - st.trimmed_deg(lift - _EARLY_S)
        share = self.slip_share
        planned = st.planned_turn_deg(lift)
        gain = g.gain if abs(planned) < g.straight_deg else g.turning_gain
        want = gain * owed + g.feed * share * planned / max(1e-9, 1.0 - share)
        prev = self.step_trim_deg
        step = float(np.clip(want, prev - g.max_change_deg, prev + g.max_change_deg))
        step = float(np.clip(step, -g.max_step_deg, g.max_step_deg))
        if step != prev:
            cycles = st.step_cycles(lift)
            st.set_trim(lift - _EARLY_S, step / cycles if cycles > 1e-6 else 0.0)
        self.step_trim_deg = step

    def row(self) -> list[str]:
        """The telemetry's :data:`HEADING_COLUMNS` now."""
        vals = [self.heading_deg, self.plan_deg, self.trim_deg, self.step_trim_deg,
                math.degrees(self.gyro.bias)]
        return [f"{v:.4g}" for v in vals]
