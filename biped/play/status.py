"""The running status line (terminals only) and the end summary of ``biped play``."""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from typing import Mapping, Sequence, TextIO

import numpy as np

from biped.servo.mapping import LimitReport


_LATE_BIN_S = 1e-6
_LATE_BINS = 50_000


@dataclass
class PlayStats:
    """Everything the player counts while it runs; the summary is computed from it."""

    joints: Sequence[str]
    rate_hz: float
    frames: int = 0  # frames sent, all stages
    walk_frames: int = 0
    ramp_in_frames: int = 0
    ramp_out_frames: int = 0
    overruns: int = 0
    read_errors: int = 0
    reads: int = 0
    imu_reads: int = 0  # IMU readings received
    imu_errors: int = 0  # IMU reads that failed
    retried: int = 0  # transactions the bus retried after a transient failure
    first_walk_due: float | None = None
    last_walk_due: float | None = None
    cycles: float = 0.0  # cycles walked (continuous; 1.5: half-way through the second)
    clamped_frames: int = 0  # walking frames sent with at least one servo clamped
    mood: str = ""
    hottest: tuple[int, str, float] | None = None  # (id, joint, degC)
    #: after Ctrl-C or SIGTERM: what the player does until it stands, and about how many
    #: seconds that takes (the status line counts it down)
    stopping: str | None = None
    stopping_s: float = 0.0
    # Lateness as a histogram of 1 us bins (the last bin takes everything from 50 ms up)
    # plus the exact maximum: memory and the status line's cost stay flat however long the
    # walk, and p50/p99 are exact to one bin.
    lateness_bins: np.ndarray = field(
        default_factory=lambda: np.zeros(_LATE_BINS + 1, dtype=np.int64))
    last_lateness: float = 0.0
    max_lateness: float = 0.0
    _track_sq: np.ndarray | None = None
    _track_max: np.ndarray | None = None
    _track_n: np.ndarray | None = None

    def add_lateness(self, seconds: float) -> None:
        self.last_lateness = seconds
        if seconds > self.max_lateness:
            self.max_lateness = seconds
        self.lateness_bins[min(max(int(seconds / _LATE_BIN_S), 0), _LATE_BINS)] += 1

    def add_tracking(self, commanded_deg: np.ndarray, present_deg: np.ndarray) -> None:
        err = np.abs(np.asarray(present_deg, float) - np.asarray(commanded_deg, float))
        if self._track_sq is None:
            s = len(err)
            self._track_sq, self._track_max, self._track_n = np.zeros(s), np.zeros(s), np.zeros(s)
        ok = np.isfinite(err)
        self._track_sq[ok] += err[ok] ** 2  # type: ignore[index]
        self._track_max[ok] = np.maximum(self._track_max[ok], err[ok])  # type: ignore[index]
        self._track_n[ok] += 1  # type: ignore[index]

    def tracking(self) -> dict[str, tuple[float, float]]:
        """Per joint: (RMS, max) of |present - commanded| in degrees over the walk."""
        if self._track_sq is None:
            return {}
        n = np.maximum(self._track_n, 1)  # type: ignore[arg-type]
        rms = np.sqrt(self._track_sq / n)
        return {j: (float(r), float(m)) for j, r, m in zip(self.joints, rms, self._track_max)}

    def achieved_rate(self) -> float:
        if self.walk_frames < 2 or self.first_walk_due is None or self.last_walk_due is None:
            return float("nan")
        span = self.last_walk_due - self.first_walk_due
        return (self.walk_frames - 1) / span if span > 0 else float("nan")

    def lateness_ms(self) -> tuple[float, float, float]:
        """(p50, p99, max) lateness in milliseconds over every frame sent; the percentiles
        are the upper edge of their 1 us bin (never above the maximum)."""
        cum = np.cumsum(self.lateness_bins)
        if not cum[-1]:
            return (0.0, 0.0, 0.0)

        def pct(q: float) -> float:
            edge = (int(np.searchsorted(cum, q * cum[-1])) + 1) * _LATE_BIN_S
            return min(edge, self.max_lateness) * 1e3

        return (pct(0.50), pct(0.99), self.max_lateness * 1e3)

    def worst_lateness_ms(self) -> float:
        return self.max_lateness * 1e3

    @property
    def cycle(self) -> int:
        """The cycle in progress, counted from 0."""
        return int(math.floor(self.cycles + 1e-9))


def stopping_text(stats: PlayStats) -> str:
    """The line said when a stop is asked for, and the status line until the robot stands."""
    from biped.play.stop import AGAIN

    return f"stopping: {stats.stopping} ({max(stats.stopping_s, 0.0):.1f} s); {AGAIN}"


def status_text(stats: PlayStats, clamps: int) -> str:
    if stats.stopping is not None:
        return stopping_text(stats)
    rate = stats.achieved_rate()
    rate_s = "-" if rate != rate else f"{rate:.1f} Hz"
    hot = "-" if stats.hottest is None else f"{stats.hottest[1]} {stats.hottest[2]:.0f}°C"
    return (
        f"{stats.mood}  cycle {stats.cycle}  {rate_s}  worst late {stats.worst_lateness_ms():.2f} ms"
        f"  clamps {clamps}  read errors {stats.read_errors}+{stats.retried} retried  hottest {hot}"
    )


class StatusLine:
    """One line, rewritten in place a few times a second, only when ``stream`` is a TTY."""

    def __init__(self, stream: TextIO | None = None, *, interval_s: float = 0.25,
                 enabled: bool | None = None) -> None:
        self.stream = stream if stream is not None else sys.stderr
        isatty = getattr(self.stream, "isatty", lambda: False)
        self.enabled = bool(isatty()) if enabled is None else enabled
        self.interval_s = interval_s
        self._last = float("-inf")
        self._shown = False

    def due(self, now: float) -> bool:
        return self.enabled and now - self._last >= self.interval_s

    def show(self, text: str, now: float) -> None:
        if not self.enabled:
            return
        self._last = now
        width = 119
        self.stream.write("\r" + text[:width].ljust(width))
        self.stream.flush()
        self._shown = True

    def clear(self) -> None:
        if self._shown:
            self.stream.write("\r" + " " * 119 + "\r")
            self.stream.flush()
            self._shown = False


def summary_text(stats: PlayStats, limits: Mapping[str, LimitReport], *,
                 ending: str = "", torque: str = "", planned: Sequence[str] = ()) -> str:
    """The end summary, several lines: ``limits`` holds the clamps and slow-downs of the
    frames sent (:attr:`LimitTally.report`), ``planned`` what the plan itself moved into the
    limits (the robot gait's arm and head curves), ``torque`` the line on how torque was
    left."""
    if stats.frames == 0 and stats.walk_frames == 0:  # refused before anything moved
        return "\n".join(x for x in (f"ending: {ending}" if ending else None,
                                      "nothing was sent to the servos: no frame, no move",
                                      torque or None) if x is not None)
    p50, p99, mx = stats.lateness_ms()
    rate = stats.achieved_rate()
    lines = [
        f"ending: {ending}" if ending else None,
        f"frames: {stats.frames} sent ({stats.ramp_in_frames} ramp in, {stats.walk_frames} walking,"
        f" {stats.ramp_out_frames} ramp out); cycles walked: {stats.cycles:.2f}",
        f"rate: {'-' if rate != rate else f'{rate:.2f}'} Hz achieved of {stats.rate_hz:g} Hz",
        f"lateness: p50 {p50:.3f} ms, p99 {p99:.3f} ms, max {mx:.3f} ms; overruns: {stats.overruns}",
        f"read errors: {stats.read_errors} of {stats.reads} reads failed after retries; "
        f"{stats.retried} transactions retried",
        (f"imu: {stats.imu_reads} readings, {stats.imu_errors} reads failed"
         if stats.imu_reads or stats.imu_errors else None),
    ]
    hit = [r for r in limits.values() if r.clamped_frames > 0]
    if hit:
        lines.append("clamps per joint: " + ", ".join(
            f"{r.joint} {r.clamped_frames} (largest {r.largest_excess_deg:.1f}°)" for r in hit))
    else:
        lines.append("clamps per joint: none" + (" while sending" if planned else ""))
    if planned:
        lines.append("moved into the limits while planning: " + "; ".join(planned))
    slow = [r for r in limits.values() if r.slewed_frames > 0]
    if slow:
        lines.append("frames slowed to the speed limit, per joint: "
                     + ", ".join(f"{r.joint} {r.slewed_frames}" for r in slow))
    track = stats.tracking()
    if track:
        lines.append("tracking error per joint (RMS / max, degrees):")
        items = [f"{j} {r:.2f}/{m:.2f}" for j, (r, m) in track.items()]
        for i in range(0, len(items), 5):
            lines.append("  " + ", ".join(items[i:i + 5]))
    if torque:
        lines.append(torque)
    return "\n".join(x for x in lines if x is not None)
