"""Mood schedules: ``--schedule normal=2,tired:0.5=3,bored`` and the crossfade between moods.

A schedule is a list of entries ``MOOD[=CYCLES][@TURN][*STRIDE]``; ``MOOD`` is anything
``load_mood`` takes (a name, a blend ``tired:0.5``, a path).  Every entry but the last
needs its number of cycles; the last one without a count walks on until the play ends.
The robot gait also steers: ``@TURN`` turns the entry TURN degrees in all over its cycles
(+ to the left; an entry without a count turns TURN degrees per cycle), ``*STRIDE``
steps STRIDE (0 to 1) of the mood's stride (0: marking time), e.g. ``normal=4@90`` (a
quarter turn left in four cycles), ``normal=4*0.5@-45``, ``happy*0``.

Time is counted in *cycles walked* (continuous: 1.5 is half-way through the second cycle),
one count for the whole schedule; each walk is sampled at its fraction ``cycles mod 1``.

Crossfade: at each change the walk blends, in joint space, from the old mood to the new
one over the first cycle of the new entry (or the whole entry if it is shorter).  Both
walks are sampled at the same cycle count; an accumulator advances that count at a rate
that blends the two periods with the same weight, so the cycle stretches smoothly from one
period to the other.  The weight is a smoothstep of the count (zero slope at both ends),
so neither the angles nor their speed jump.

Outside a crossfade the count is not accumulated but computed from an anchor, so a single
mood is sampled at exactly ``speed * t``: the same times ``biped dump`` uses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from biped.errors import UsageError
from biped.play.ramp import smoothstep


@dataclass(frozen=True)
class ScheduleEntry:
    """One mood of a schedule and how many cycles it lasts (None: until the end)."""

    spec: str
    cycles: float | None = None
    turn_deg: float | None = None  # @TURN: in all over the cycles (per cycle without a count)
    stride: float | None = None  # *STRIDE: the share of the mood's stride

    @property
    def steered(self) -> bool:
        return self.turn_deg is not None or self.stride is not None


@dataclass(frozen=True)
class Schedule:
    """The parsed ``--schedule`` (or a single ``--mood``)."""

    entries: tuple[ScheduleEntry, ...]

    @property
    def total_cycles(self) -> float | None:
        """Cycles of the whole schedule when every entry has a count, else None."""
        if any(e.cycles is None for e in self.entries):
            return None
        return float(sum(e.cycles for e in self.entries))  # type: ignore[misc]

    @property
    def label(self) -> str:
        return ",".join(e.spec + ("" if e.cycles is None else f"={e.cycles:g}")
                        + ("" if e.turn_deg is None else f"@{e.turn_deg:g}")
                        + ("" if e.stride is None else f"*{e.stride:g}") for e in self.entries)


_MARKS = {"=": "cycles", "@": "turn", "*": "stride"}


def _suffixes(item: str) -> tuple[str, dict[str, str]]:
    """``normal=4@90*0.5`` -> ("normal", {"=": "4", "@": "90", "*": "0.5"}): the marks
    taken from the right, each at most once (what is left is the mood)."""
    found: dict[str, str] = {}
    rest = item
    while True:
        i = max(rest.rfind(m) for m in _MARKS)
        if i < 0 or rest[i] in found:
            return rest, found
        found[rest[i]] = rest[i + 1:].strip()
        rest = rest[:i]


def parse_schedule(text: str, *, key: str = "--schedule") -> Schedule:
    """Parse ``normal=2,tired:0.5=3,bored`` into a :class:`Schedule` (UsageError on bad text)."""
    valid = ("valid: MOOD[=CYCLES][@TURN][*STRIDE],... e.g. normal=2,tired:0.5=3,bored or "
             "normal=4@90")
    items = [s.strip() for s in str(text).split(",")]
    if not text or not text.strip() or any(not s for s in items):
        raise UsageError(f"{text!r} has an empty entry; {valid}", key=key)
    entries = []
    for n, item in enumerate(items):
        spec, marks = _suffixes(item)
        eq, count = "=" in marks, marks.get("=", "")
        spec = spec.strip()
        if not spec:
            raise UsageError(f"entry {n + 1} {item!r} has no mood; {valid}", key=key)
        cycles: float | None = None
        if eq:
            try:
                cycles = float(count)
            except ValueError:
                raise UsageError(
                    f"entry {n + 1} {item!r}: cycles {count!r} is not a number; {valid}", key=key
                ) from None
            if not (cycles > 0 and math.isfinite(cycles)):
                raise UsageError(
                    f"entry {n + 1} {item!r}: cycles must be a positive number, not {count}", key=key
                )
        elif n < len(items) - 1:
            raise UsageError(
                f"entry {n + 1} {item!r} needs a number of cycles (only the last may go on "
                f"until the end); {valid}",
                key=key,
            )
        turn = _number(marks, "@", n, item, key, "turn (degrees, + to the left)")
        stride = _number(marks, "*", n, item, key, "stride (0 to 1 of the mood's)")
        if stride is not None and not 0.0 <= stride <= 1.0:
            raise UsageError(f"entry {n + 1} {item!r}: stride {stride:g}; valid: 0 to 1 of "
                             "the mood's stride (0 marks time)", key=key)
        entries.append(ScheduleEntry(spec, cycles, turn, stride))
    return Schedule(tuple(entries))


def _number(marks: dict[str, str], mark: str, n: int, item: str, key: str,
            what: str) -> float | None:
    if mark not in marks:
        return None
    try:
        value = float(marks[mark])
    except ValueError:
        raise UsageError(f"entry {n + 1} {item!r}: {mark}{marks[mark]}: the {what} is not a "
                         "number", key=key) from None
    if not math.isfinite(value):
        raise UsageError(f"entry {n + 1} {item!r}: the {what} must be finite", key=key)
    return value


def single_mood(spec: str) -> Schedule:
    """The schedule of ``--mood NAME``: that mood until the end."""
    return Schedule((ScheduleEntry(spec, None),))


@dataclass(frozen=True)
class ScheduledFrame:
    """The pose of the scheduled walk at one instant."""

    time_s: float  # wall (walking) time since the walk began
    cycles: float  # cycles walked so far (the schedule's common count, continuous)
    entry: int  # index of the schedule entry in force
    weight: float  # crossfade weight of that entry against the previous one (1 = settled)
    angles: np.ndarray  # (55,) degrees in skeleton.DOFS order

    @property
    def cycle(self) -> int:
        """The cycle in progress, counted from 0."""
        return int(math.floor(self.cycles + 1e-9))


class ScheduledWalk:
    """Samples a schedule of walks at increasing times, crossfading at each change.

    ``walks[i]`` is the built walk of entry ``i`` (anything with ``period_s`` and
    ``sample(times) -> Frames``); ``speed`` scales every cycle's duration (2 = twice as fast).
    Call :meth:`at` with non-decreasing times.
    """

    #: frames are skeleton angles (the servo map turns them into servo angles)
    joint_space = False

    def __init__(self, walks: Sequence, cycles: Sequence[float | None], *, speed: float = 1.0,
                 labels: Sequence[str] | None = None) -> None:
        if len(walks) != len(cycles) or not walks:
            raise ValueError("one walk per schedule entry")
        if not (speed > 0 and math.isfinite(speed)):
            raise ValueError(f"speed must be positive, not {speed}")
        self.walks = list(walks)
        self.periods = [float(w.period_s) for w in walks]
        self.speed = float(speed)
        self.labels = list(labels) if labels is not None else [str(i) for i in range(len(walks))]
        # cycles walked where each entry begins; the last one never ends
        starts = [0.0]
        for c in cycles[:-1]:
            if c is None:
                raise ValueError("only the last entry may have no number of cycles")
            starts.append(starts[-1] + float(c))
        self.starts = starts
        self.fade = [0.0] + [min(1.0, float(c)) if c is not None else 1.0 for c in cycles[1:]]
        self._t = 0.0
        self._cycles = 0.0
        self._anchor: tuple[float, float] | None = (0.0, 0.0)  # (t, cycles) of a settled stretch
        self._anchor_entry = 0

    def entry_at(self, cycles: float) -> int:
        i = 0
        for j, s in enumerate(self.starts):
            if cycles + 1e-12 >= s:
                i = j
        return i

    def weight_at(self, cycles: float) -> tuple[int, float]:
        i = self.entry_at(cycles)
        if i == 0:
            return 0, 1.0
        return i, float(smoothstep((cycles - self.starts[i]) / self.fade[i]))

    def _rate(self, cycles: float) -> float:
        """d(cycles)/dt at a cycle count: the blend of the two periods' frequencies."""
        i, w = self.weight_at(cycles)
        if i == 0 or w >= 1.0:
            return self.speed / self.periods[i]
        return self.speed * ((1.0 - w) / self.periods[i - 1] + w / self.periods[i])

    def _advance(self, t: float) -> float:
        dt = t - self._t
        if dt < 0:
            raise ValueError("times must not decrease")
        cycles = self._cycles
        i, w = self.weight_at(cycles)
        if w >= 1.0:  # settled: the exact count from the anchor
            if self._anchor is None or self._anchor_entry != i:
                self._anchor, self._anchor_entry = (self._t, cycles), i
            t0, c0 = self._anchor
            return c0 + self.speed * (t - t0) / self.periods[i]
        self._anchor = None
        # inside a crossfade: midpoint step of the accumulator
        mid = cycles + 0.5 * dt * self._rate(cycles)
        return cycles + dt * self._rate(mid)

    def at(self, t: float) -> ScheduledFrame:
        """The pose at walking time ``t`` (seconds since the walk began)."""
        return self.at_many([t])[0]

    def at_many(self, times) -> list[ScheduledFrame]:
        """The poses at increasing walking times, each walk sampled once for all of them."""
        plans = []  # (t, cycles, entry, weight, [(walk, tau, weight), ...])
        for t in times:
            t = float(t)
            cycles = self._advance(t)
            self._t, self._cycles = t, cycles
            i, w = self.weight_at(cycles)
            if w >= 1.0 and self._anchor is not None and self._anchor_entry == i:
                t0, c0 = self._anchor
                tau = c0 * self.periods[i] + self.speed * (t - t0)  # == speed * t for the first mood
                parts = [(i, tau, 1.0)]
            else:
                parts = [(i - 1, cycles * self.periods[i - 1], 1.0 - w),
                         (i, cycles * self.periods[i], w)]
            plans.append((t, cycles, i, w, parts))
        wanted: dict[int, list[float]] = {}
        for *_, parts in plans:
            for walk, tau, _ in parts:
                wanted.setdefault(walk, []).append(tau)
        sampled = {walk: np.asarray(self.walks[walk].sample(np.array(taus, dtype=float)).angles, dtype=float)
                   for walk, taus in wanted.items()}
        used = {walk: 0 for walk in wanted}
        out = []
        for t, cycles, i, w, parts in plans:
            angles = None
            for walk, _, weight in parts:
                row = sampled[walk][used[walk]]
                used[walk] += 1
                if len(parts) == 1:
                    angles = row.copy()
                else:
                    angles = weight * row if angles is None else angles + weight * row
            out.append(ScheduledFrame(time_s=t, cycles=cycles, entry=i, weight=w, angles=angles))
        return out

    def end(self, stop, rate_hz: float, *, cycles: float | None, duration_s: float | None):
        """Where the walk ends: :class:`~biped.play.stop.WalkEnd`."""
        from biped.play.stop import WalkEnd

        return WalkEnd(stop, rate_hz, cycles=cycles, duration_s=duration_s)

    def end_pose_deg(self, end, entry: int, servomap) -> np.ndarray:
        """(S,) the servo angles (degrees, config order) of entry ``entry``'s walk at the
        end's cycle count (``end``: this walk's :class:`~biped.play.stop.WalkEnd`)."""
        at = np.array([end.end * self.periods[entry]])
        return servomap.joint_degrees(np.asarray(self.walks[entry].sample(at).angles, float)[0])

    def longest_walk_s(self, cycles: float | None, duration_s: float | None) -> float:
        """The walking time, at most: ``duration_s``, else ``cycles`` of the slowest walk."""
        if duration_s is not None:
            return float(duration_s)
        assert cycles is not None
        return cycles * max(self.periods) / self.speed

    def planned_advance_m(self, *, cycles: float, walking_s: float = 0.0) -> float:
        """How far the walks themselves carry the body in ``cycles`` (each cycle advances
        by its walk's stride; in a crossfade by the blend of the two, with its weight)."""
        n = max(2, int(math.ceil(cycles * 200)) + 1)
        c = np.linspace(0.0, max(0.0, float(cycles)), n)
        strides = np.array([float(getattr(w, "stride_m", 0.0)) for w in self.walks])
        per = np.empty(n)
        for k, ck in enumerate(c):
            i, w = self.weight_at(float(ck))
            per[k] = strides[i] if i == 0 or w >= 1.0 else (1 - w) * strides[i - 1] + w * strides[i]
        return float(np.sum(0.5 * (per[1:] + per[:-1]) * np.diff(c)))

    def mood_label(self, entry: int, weight: float) -> str:
        from biped.synthesis.mood import schedule_label

        return schedule_label(self.labels, entry, weight)
