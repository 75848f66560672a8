"""How a walk ends: stop requests (signals, a hook, the walk's own end) and the frame after
which the walking stops (:class:`WalkEnd`: the cycles done, or on to the end of the step).
"""

from __future__ import annotations

import math
import signal
import threading
from contextlib import contextmanager
from typing import Iterator

__all__ = ["AGAIN", "ENDINGS", "EXIT_INTERRUPTED", "SIGNAL_ENDINGS", "Aborted", "StopControl",
           "WalkEnd", "stop_signals"]

#: exit status after an interruption by Ctrl-C
EXIT_INTERRUPTED = 130

#: what each reason to end says in the summary
ENDINGS = {
    "cycles done": "the cycles are done",
    "duration": "--duration reached: walked to the end of the step, rested",
    "SIGTERM": "SIGTERM: walked to the end of the step, rested",
    "Ctrl-C": "Ctrl-C: walked to the end of the step, rested",
    "q": "q: walked to the end of the step, rested",
    "standing": "space: stepped to standing, rested",
}


#: the endings asked for by a signal: the player says at once what it does about them
SIGNAL_ENDINGS = ("Ctrl-C", "SIGTERM")

#: what a second Ctrl-C does, said when the first one comes
AGAIN = "Ctrl-C again cuts torque at once and the robot falls"


class Aborted(Exception):
    """The second Ctrl-C: unwind to the torque-off at once."""


class StopControl:
    """Stop requests, from signals, a callback or the walk's own end."""

    def __init__(self) -> None:
        self.reason: str | None = None  # set once: why the walk is ending
        self.interrupted = False  # a Ctrl-C was seen (exit 130)
        self.aborted = False  # a second Ctrl-C: torque off at once

    def request(self, reason: str) -> None:
        if self.reason is None:
            self.reason = reason

    def on_sigint(self, *_: object) -> None:
        if self.interrupted or self.reason is not None and self.reason.startswith("SIG"):
            self.aborted = True
        self.interrupted = True
        self.request("Ctrl-C")

    def on_sigterm(self, *_: object) -> None:
        if self.reason is not None and self.reason != "SIGTERM":
            self.aborted = self.aborted or self.interrupted
        self.request("SIGTERM")

    def check(self) -> None:
        """Raise :class:`Aborted` once a second Ctrl-C came."""
        if self.aborted:
            raise Aborted()


@contextmanager
def stop_signals(stop: StopControl) -> Iterator[StopControl]:
    """Route SIGINT and SIGTERM to ``stop`` while the block runs (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return
    old_int = signal.signal(signal.SIGINT, stop.on_sigint)
    old_term = signal.signal(signal.SIGTERM, stop.on_sigterm)
    try:
        yield stop
    finally:
        signal.signal(signal.SIGINT, old_int)
        signal.signal(signal.SIGTERM, old_term)


class WalkEnd:
    """Decides, frame by frame, whether the walk has reached its end.

    The end is the cycle count asked for (``cycles``), else, once a stop is requested (a
    signal, ``--duration`` reached), the end of the step in progress (a step is half a
    cycle), whichever comes first.  The frame that is the last one is the last whose cycle
    count is within the end: the next would pass it.
    """

    EPS = 1e-9

    def __init__(self, stop: StopControl, rate_hz: float, *, cycles: float | None = None,
                 duration_s: float | None = None) -> None:
        self.stop = stop
        self.rate_hz = float(rate_hz)
        self.duration_s = duration_s
        self.end: float | None = cycles  # cycles walked at which walking stops
        self._step_end_set = False

    def is_last(self, k: int, cycles: float, next_cycles: float) -> bool:
        """Frame ``k`` (0-based walking frame) is at ``cycles``, the next would be at
        ``next_cycles``: is frame ``k`` the last one?"""
        eps = self.EPS
        if self.duration_s is not None and (k + 1) / self.rate_hz > self.duration_s + eps:
            self.stop.request("duration")
        if self.stop.reason is not None and not self._step_end_set:
            self._step_end_set = True  # walk on to the end of the step (a half cycle)
            step_end = math.ceil(cycles * 2.0 - eps) / 2.0
            self.end = step_end if self.end is None else min(self.end, step_end)
        return self.end is not None and next_cycles > self.end + eps

    def seconds_left(self, k: int, cycles: float, next_cycles: float) -> float | None:
        """After frame ``k`` (at ``cycles``, the next at ``next_cycles``): about how many
        seconds of walking are left before the end (None: no end yet)."""
        if self.end is None:
            return None
        per_frame = max(next_cycles - cycles, self.EPS)
        return max(0.0, (self.end - next_cycles) / per_frame) / self.rate_hz

    def walked(self, next_cycles: float) -> float:
        """Cycles walked once the last frame has had its time: up to where the next frame
        would have been, never past the end."""
        return next_cycles if self.end is None else min(next_cycles, self.end)

    @property
    def reason(self) -> str:
        return self.stop.reason or "cycles done"
