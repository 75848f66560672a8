"""The recorder: every frame sent, once, into the statistics, the tally of clamps and
slow-downs, and the telemetry file.  What the summary says is what was sent."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from biped.play.clock import Slot
from biped.play.reads import Reading
from biped.play.servos import DrivenServos
from biped.play.status import PlayStats
from biped.play.telemetry import Telemetry
from biped.servo.mapping import LimitTally, Mapped

__all__ = ["Recorder", "WalkInfo"]


@dataclass(frozen=True)
class WalkInfo:
    """What a walking frame adds to a ramp frame: its cycle count, mood label and mapping
    (one frame, every config servo)."""

    cycles: float
    mood: str
    mapped: Mapped


class Recorder:
    """Counts and writes each frame sent."""

    def __init__(self, servos: DrivenServos, stats: PlayStats, *,
                 telemetry: Telemetry | None = None) -> None:
        self.servos = servos
        self.stats = stats
        self.telemetry = telemetry
        #: the telemetry's extra cells of each frame (the balance's), when it has columns
        self.extra = None
        self.tally = LimitTally(servos.joints, servos.speed_limit_dps_all[servos.active])

    def frame(self, stage: str, slot: Slot, time_s: float, commanded: np.ndarray,
              reading: Reading, walk: WalkInfo | None = None) -> None:
        """One frame sent at ``slot`` (``time_s`` after the first frame's deadline):
        ``commanded`` steps of the driven servos."""
        st = self.stats
        st.frames += 1
        st.add_lateness(slot.lateness_s)
        st.reads += int(reading.attempted)
        st.read_errors += int(reading.failed)
        st.imu_reads += reading.imu is not None
        st.imu_errors += int(reading.imu_failed)
        clamped = slewed = ""
        if walk is None:
            if stage == "ramp_in":
                st.ramp_in_frames += 1
            else:
                st.ramp_out_frames += 1
        else:
            self._walk_frame(slot, walk, reading)
            active = self.servos.active
            one = Mapped(*(np.asarray(a)[active] for a in (
                walk.mapped.deg, walk.mapped.position, walk.mapped.clamped, walk.mapped.slewed,
                walk.mapped.excess_deg, walk.mapped.lag_deg)))
            self.tally.add(one)
            self.stats.clamped_frames += bool(np.any(one.clamped))
            clamped = self._names(one.clamped)
            slewed = self._names(one.slewed)
        if self.telemetry is not None:
            self.telemetry.row(
                stage=stage, time_s=time_s, lateness_s=slot.lateness_s,
                mood="" if walk is None else walk.mood,
                cycles=None if walk is None else walk.cycles,
                commanded=commanded, present=reading.present, clamped=clamped, slewed=slewed,
                read_errors=int(reading.failed), error=reading.message, imu=reading.imu,
                imu_errors=int(reading.imu_failed),
                extra=None if self.extra is None else self.extra())

    def _walk_frame(self, slot: Slot, walk: WalkInfo, reading: Reading) -> None:
        st = self.stats
        st.walk_frames += 1
        if st.first_walk_due is None:
            st.first_walk_due = slot.due
        st.last_walk_due = slot.due
        st.cycles, st.mood = walk.cycles, walk.mood
        if reading.present is not None:
            sv = self.servos
            st.add_tracking(np.asarray(walk.mapped.deg)[sv.active], sv.present_deg(reading.present))

    def _names(self, mask: np.ndarray) -> str:
        """The joints where ``mask`` (driven servos) is set, space separated."""
        return " ".join(j for j, m in zip(self.servos.joints, mask) if m)

    def close_telemetry(self) -> str | None:
        """Publish the telemetry file whole; returns what went wrong (a full disk), or None."""
        if self.telemetry is None:
            return None
        try:
            self.telemetry.close()
        except OSError as err:
            return f"telemetry: {err}"
        return None
