"""The robot gait as the player plays it: a :class:`~biped.gait.track.GaitTrack` (a schedule
of balanced walks on the config's body, from standing still to standing still) handed out as
frames in servo space, and the rule of where it ends.

The player asks the same of it as of the paper's :class:`~biped.play.schedule.ScheduledWalk`
(frames at times, a mood label, where the walk ends); the frames' ``angles`` are servo
commands in degrees in config order (the track's compensated commands), so the servo map only
clamps, slews and converts them (:meth:`~biped.servo.mapping.ServoMap.map_joints`).
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from biped.play.schedule import ScheduledFrame
from biped.play.stop import StopControl

__all__ = ["RobotWalk", "TrackEnd"]


class RobotWalk:
    """``track``'s frames for ``config``'s servos (each servo's joint is a joint of the
    track's body: the config checks it)."""

    #: frames are servo angles, not skeleton angles
    joint_space = True

    def __init__(self, track, config, *, labels: Sequence[str] | None = None) -> None:
        self.track = track
        names = list(track.joint_names)
        self.columns = np.array([names.index(s.joint) for s in config.servos], dtype=np.intp)
        self.labels = list(labels) if labels is not None else [e.label for e in track.entries]
        self.periods = [e.params.period_s for e in track.entries]

    def at_many(self, times: Sequence[float]) -> list[ScheduledFrame]:
        t = np.asarray(list(times), dtype=float)
        fr = self.track.sample(t)
        angles = fr.command_deg[:, self.columns]
        return [ScheduledFrame(time_s=float(t[i]), cycles=float(fr.cycles[i]),
                               entry=int(fr.entry[i]), weight=float(fr.weight[i]),
                               angles=angles[i]) for i in range(len(t))]

    def mood_label(self, entry: int, weight: float) -> str:
        if entry == 0 or weight >= 1.0:
            return self.labels[entry]
        return f"{self.labels[entry - 1]}->{self.labels[entry]} {weight:.0%}"

    def end(self, stop: StopControl, rate_hz: float, *, cycles: float | None,
            duration_s: float | None) -> "TrackEnd":
        return TrackEnd(self.track, stop, rate_hz, cycles=cycles, duration_s=duration_s)

    def planned_advance_m(self, *, cycles: float, walking_s: float) -> float:
        """How far the plan carries the body in the first ``walking_s`` of the walk."""
        return float(self.track.planned_advance_m(walking_s))


class TrackEnd:
    """Where a robot walk ends, frame by frame (the player's :class:`~biped.play.stop.WalkEnd`
    for a track): the track's own end when it has one; once a stop is asked for (a signal,
    ``--duration`` reached, ``cycles`` walked), the end of the stop the track plans from
    there (to the end of the step in progress, then standing still)."""

    EPS = 1e-9

    def __init__(self, track, stop: StopControl, rate_hz: float, *, cycles: float | None,
                 duration_s: float | None) -> None:
        self.track = track
        self.stop = stop
        self.rate_hz = float(rate_hz)
        self.cycles = cycles
        self.duration_s = duration_s
        self._asked = False
        self._walked = 0.0

    def is_last(self, k: int, cycles: float, next_cycles: float) -> bool:
        """Frame ``k`` (0-based walking frame) at ``cycles``: is it the last one?"""
        t_next = (k + 1) / self.rate_hz
        if self.duration_s is not None and t_next > self.duration_s + self.EPS:
            self.stop.request("duration")
        if self.cycles is not None and self.track.duration_s is None \
                and next_cycles > self.cycles + self.EPS:
            self.stop.request("cycles done")
        if self.stop.reason is not None and not self._asked:
            self._asked = True
            self.track.request_stop(k / self.rate_hz)
        self._walked = cycles
        end = self.track.duration_s
        return end is not None and t_next > end + self.EPS

    def walked(self, next_cycles: float) -> float:
        """Cycles walked once the last frame has had its time."""
        return self._walked if math.isfinite(self._walked) else 0.0

    @property
    def reason(self) -> str:
        return self.stop.reason or "cycles done"
