"""Clocks and the frame deadline scheduler of ``biped play``.

Frame ``k`` is due at ``start + k / rate`` on the monotonic clock, so the schedule never
drifts however long the walk runs.  The scheduler sleeps until shortly before a deadline
and spins the last fraction of a millisecond, because ``time.sleep`` on Linux overshoots
by tens to hundreds of microseconds; without real-time priority the spin yields the
processor at every turn, so what shares the machine (an emulated bus on a
pseudo-terminal, another program) runs in it.  A frame that is reached late is sent once, late;
frames whose slot has entirely passed are skipped (counted as overruns), never sent as a
burst of catch-up frames.

:class:`VirtualClock` replaces waiting by jumping time forward (``--fast``).  It is a
callable returning the present time, so the emulated bus can take it as its ``clock`` and
its motion model sees walking time, not wall time.
"""

from __future__ import annotations

import math
import os
import time
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Iterator, Protocol


class Clock(Protocol):
    """What the player needs of a clock."""

    def __call__(self) -> float:
        """The present time in seconds (monotonic)."""

    def sleep_until(self, deadline: float) -> None:
        """Return at (not before) ``deadline``, or at once if it has passed."""


_YIELD = getattr(os, "sched_yield", None)


class RealClock:
    """``time.monotonic`` with a precise wait: sleep, then spin the last stretch.

    The spin is as long as ``time.sleep`` tends to oversleep here: an estimate of its high
    quantile, learnt as the clock is used (it jumps up on a long oversleep and decays
    slowly), kept within ``min_spin_s .. max_spin_s``.  A fixed ``spin_s`` disables it.
    ``yielding`` (the default): the spin calls ``sched_yield`` at every turn, so anything
    ready to run on this processor runs first; a real-time player (``SCHED_FIFO``, which
    nothing ordinary can preempt) sets it off and spins alone.
    """

    def __init__(self, spin_s: float | None = None, *, min_spin_s: float = 0.00005,
                 max_spin_s: float = 0.001, yielding: bool = True) -> None:
        self.fixed = spin_s is not None
        self.yielding = yielding
        self.min_spin_s, self.max_spin_s = min_spin_s, max_spin_s
        self.spin_s = float(spin_s) if spin_s is not None else 0.0004
        self._oversleep = self.spin_s / 1.5

    def __call__(self) -> float:
        return time.monotonic()

    def sleep_until(self, deadline: float) -> None:
        rest = deadline - time.monotonic()
        if rest > self.spin_s:
            wake = deadline - self.spin_s
            time.sleep(rest - self.spin_s)
            if not self.fixed:
                self._learn(time.monotonic() - wake)
        if self.yielding and _YIELD is not None:
            while time.monotonic() < deadline:
                _YIELD()
        else:
            while time.monotonic() < deadline:
                pass

    def _learn(self, oversleep: float) -> None:
        # a stochastic quantile estimate: it settles where 98 % of the oversleeps are below
        step = 0.00002
        self._oversleep += step * 0.98 if oversleep > self._oversleep else -step * 0.02
        self._oversleep = min(self.max_spin_s, max(self.min_spin_s, self._oversleep))
        self.spin_s = min(self.max_spin_s, max(self.min_spin_s, 1.2 * self._oversleep))


class VirtualClock:
    """Time that only moves when someone waits (or calls :meth:`advance`).

    Used by ``--fast`` and the tests: the walk and the emulated servos see the times of a
    real run while nothing actually waits.
    """

    def __init__(self, start: float = 0.0) -> None:
        self._now = float(start)

    def __call__(self) -> float:
        return self._now

    def sleep_until(self, deadline: float) -> None:
        if deadline > self._now:
            self._now = float(deadline)

    def advance(self, seconds: float) -> None:
        """Let ``seconds`` pass (e.g. to model the time a transaction takes)."""
        if seconds > 0:
            self._now += float(seconds)


@dataclass(frozen=True)
class Slot:
    """One frame the scheduler hands out."""

    index: int  # frame number k: due at start + k / rate
    due: float  # its deadline on the clock
    lateness_s: float  # how late it was handed out (>= 0)
    skipped: int  # frames whose slot passed before this one (overruns just counted)


class FrameScheduler:
    """Deadline scheduler: ``next_slot()`` waits for the next frame's deadline.

    ``overruns`` counts the frames dropped because their slot had passed entirely; a frame
    only late by less than a period is sent (once) and its lateness recorded by the caller.
    """

    def __init__(self, clock: Clock, rate_hz: float, *, start: float | None = None) -> None:
        if not rate_hz > 0 or not math.isfinite(rate_hz):
            raise ValueError(f"rate must be a positive number of frames per second, not {rate_hz}")
        self.clock = clock
        self.rate_hz = float(rate_hz)
        self.period_s = 1.0 / self.rate_hz
        self.start = clock() if start is None else float(start)
        self._next = 0
        self.overruns = 0

    def due(self, index: int) -> float:
        """The deadline of frame ``index``."""
        return self.start + index / self.rate_hz

    def next_slot(self) -> Slot:
        """Wait for the next frame's deadline and return it.

        If the present time is already past the deadline of the frame after it, the frames
        in between are skipped: the walk stays on time and nothing is sent in a burst.
        """
        k = self._next
        now = self.clock()
        skipped = 0
        behind = (now - self.start) * self.rate_hz - k  # frames of delay
        if behind >= 1.0:
            skipped = int(math.floor(behind))
            k += skipped
            self.overruns += skipped
        due = self.due(k)
        if now < due:
            self.clock.sleep_until(due)
            now = self.clock()
        self._next = k + 1
        return Slot(index=k, due=due, lateness_s=max(0.0, now - due), skipped=skipped)


@contextmanager
def realtime_priority(enabled: bool = True, priority: int = 20) -> Iterator[bool]:
    """Run the block with real-time scheduling (Linux ``SCHED_FIFO``) when permitted.

    Yields whether it was granted; without the permission (an ordinary user without
    ``CAP_SYS_NICE`` or an rtprio limit) nothing changes.  The kernel's real-time throttling
    still leaves the rest of the system 5 % of every second, and the loop sleeps between
    frames anyway.  The previous policy is restored afterwards.
    """
    if not enabled or not hasattr(os, "sched_setscheduler"):
        yield False
        return
    try:
        old_policy = os.sched_getscheduler(0)
        old_param = os.sched_getparam(0)
        top = os.sched_get_priority_max(os.SCHED_FIFO)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(min(priority, top)))
    except (OSError, AttributeError):
        yield False
        return
    try:
        yield True
    finally:
        try:
            os.sched_setscheduler(0, old_policy, old_param)
        except OSError:
            pass
