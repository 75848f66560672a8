"""One frame of ``biped play``: wait for its deadline, send the goals, read, record, and the
housekeeping after it (garbage collection in the slack, the per-frame hook, the status line
and the servos' temperatures)."""

from __future__ import annotations

import gc
from typing import Callable

import numpy as np

from biped.errors import ServoError
from biped.imu.reading import ImuReading
from biped.play.clock import Clock, FrameScheduler
from biped.play.reads import PresentReader, Reading
from biped.play.recorder import Recorder, WalkInfo
from biped.play.status import StatusLine, status_text
from biped.play.stop import StopControl

__all__ = ["GC_EVERY_FRAMES", "FrameLoop", "TemperatureWatch"]

#: the young generations are collected every this many frames, in the frame's slack
GC_EVERY_FRAMES = 64


class TemperatureWatch:
    """The hottest servo, read at most once every ``every_s`` seconds."""

    def __init__(self, bus, joint_of: Callable[[int], str], *, every_s: float = 1.0) -> None:
        self.bus = bus
        self.joint_of = joint_of
        self.every_s = every_s
        self._last = float("-inf")
        self.hottest: tuple[int, str, float] | None = None  # (id, joint, degC)

    def update(self, now: float) -> None:
        if now - self._last < self.every_s:
            return
        self._last = now
        try:
            temps = self.bus.read_temperatures()
        except ServoError:  # a hardware error shows in the next frame's read of positions
            return
        if temps:
            sid, deg = max(temps.items(), key=lambda item: item[1])
            self.hottest = (int(sid), self.joint_of(sid), float(deg))


#: what the walk side is handed each frame the IMU was read in
ImuObserver = Callable[[ImuReading], None]


class FrameLoop:
    """Frames on the deadline scheduler (created at the first frame).  ``on_frame(stage,
    index)`` runs after each frame is recorded.  Each IMU reading is kept as
    :attr:`latest_imu` and handed to every one of ``imu_observers`` (the walk side's
    balance, when it has one), right after the read."""

    def __init__(self, bus, clock: Clock, rate_hz: float, *, reader: PresentReader,
                 recorder: Recorder, stop: StopControl, status: StatusLine,
                 temperatures: TemperatureWatch,
                 on_frame: Callable[[str, int], None] | None = None,
                 imu_observers: list[ImuObserver] | None = None) -> None:
        self.bus = bus
        self.clock = clock
        self.rate_hz = float(rate_hz)
        self.reader = reader
        self.recorder = recorder
        self.stop = stop
        self.status = status
        self.temperatures = temperatures
        self.on_frame = on_frame
        self.scheduler: FrameScheduler | None = None
        self.imu_observers: list[ImuObserver] = list(imu_observers or ())
        self.latest_imu: ImuReading | None = None

    def frame(self, stage: str, goals: np.ndarray, *, read: bool = True,
              walk: WalkInfo | None = None, prepare: Callable[[], None] | None = None) -> int:
        """Send ``goals`` (steps of the driven servos) at the next deadline, read, record;
        ``prepare`` runs while the goals are on the wire (the next frame's work).  Returns
        the frame's index; raises the read's fatal error after recording the frame."""
        self.stop.check()
        if self.scheduler is None:
            self.scheduler = FrameScheduler(self.clock, self.rate_hz)
        slot = self.scheduler.next_slot()
        stats = self.recorder.stats
        stats.overruns = self.scheduler.overruns
        self.bus.write_goals(goals)
        if prepare is not None:
            prepare()
        reading: Reading = self.reader.read(slot.index, enabled=read, t=self.clock())
        if reading.imu is not None:
            self.latest_imu = reading.imu
            for observe in self.imu_observers:
                observe(reading.imu)
        self.recorder.frame(stage, slot, slot.due - self.scheduler.start, goals, reading, walk)
        if reading.fatal is not None:
            raise reading.fatal
        self._after(stage, slot.index)
        return slot.index

    def _after(self, stage: str, index: int) -> None:
        if index % GC_EVERY_FRAMES == 0:
            gc.collect(1)
        stats = self.recorder.stats
        stats.retried = self.bus.stats.retries
        if self.on_frame is not None:
            self.on_frame(stage, index)
        self.stop.check()
        now = self.clock()
        if self.status.due(now):
            self.temperatures.update(now)
            stats.hottest = self.temperatures.hottest
            self.status.show(status_text(stats, self.recorder.tally.clamped_total), now)
