"""A playable walk: a schedule of walks from standing still to standing still, tabulated
once and sampled by interpolation (microseconds a frame, the same curves at any rate).

    track = GaitTrack(body, [("normal", 3), ("tired", None)], config=config)
    fr = track.sample(np.arange(0, 2.0, 1 / 125))
    fr.command_deg        # (N, J) servo commands, body joint order, sag/lag compensated
    fr.cycles, fr.entry, fr.weight, track.label(fr.entry[i], fr.weight[i])
    stopped = track.with_stop(t)  # a new plan: ends standing at stopped.duration_s

The timeline (start, cycles, change windows, stop), how cycles are counted and where a
stop may begin: docs/gait.md#a-playable-track.  A stop is a new track, never a change in
place (:meth:`GaitTrack.with_stop`)."""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from biped.errors import InputError
from biped.gait import cache
from biped.gait.body import Body, Side
from biped.gait.errors import GaitPlanError
from biped.gait.footsteps import minimum_jerk
from biped.gait.frames import TrackFrames
from biped.gait.limits import config_limits, limit_arrays
from biped.gait.moodgait import gait_params
from biped.gait.params import GaitParams
from biped.gait.parts import Part, cached_part, table_key, window_part
from biped.gait.planner import RobotGait, plan_gait
from biped.gait.rig import SIDES
from biped.gait.servo import ServoModel
from biped.gait.steer import MAX_TURN_DEG, Steering
from biped.gait.support import support_margins
from biped.gait.table import FIELDS, STEP_S, tabulate
from biped.gait.transitions import plan_change, plan_start, plan_stop
from biped.synthesis.mood import load_mood, schedule_label

__all__ = ["GaitTrack", "TrackFrames", "TrackChecks", "TrackEntry", "STOP_NOTICE_S",
           "round_cycles"]

#: a stop never changes what was planned before its request time plus this: more than the
#: player has sampled ahead when it asks (:func:`biped.play.frames.sampled_ahead_s`, 0.1 s;
#: ``biped play`` refuses a rate at which it is not)
STOP_NOTICE_S = 0.15
_CHECK_RATE_HZ = 1000.0  # joint speeds and limits
_MARGIN_RATE_HZ = 250.0  # the ZMP's margin


def round_cycles(n: float) -> int:
    """A count of cycles as a track walks it: the nearest whole number, a half up (2.5
    walks 3).  ``biped play`` counts with the same rule
    (:func:`biped.play.robot_walk.whole_cycles`)."""
    return int(math.floor(float(n) + 0.5))


@dataclass(frozen=True)
class TrackEntry:
    """One entry of the schedule: its walk, its whole cycles (None: until stopped), the
    label shown for it (the mood's name) and its turn (degrees per cycle, + to the left;
    :mod:`biped.gait.steer`).  Its stride is its params' (a shorter step: a walk with a
    shorter ``stride_m``, 0 marks time)."""

    params: GaitParams
    cycles: int | None
    label: str
    turn_deg: float = 0.0

    def __post_init__(self) -> None:
        t = self.turn_deg
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not math.isfinite(t) \
                or abs(t) > MAX_TURN_DEG + 1e-9:
            raise InputError(f"{self.label}: a turn of {t!r} deg per cycle; valid: a number "
                             f"from -{MAX_TURN_DEG:g} to {MAX_TURN_DEG:g} (+ to the left)",
                             key="turn")


@dataclass(frozen=True)
class PreparedChange:
    """A live change planned (:meth:`GaitTrack.prepare_change`), not yet in the timeline:
    the entry, its walk's index, the walk it changes from and the change window (None:
    the same walk, nothing to blend)."""

    entry: TrackEntry
    walk: int
    source: int
    change: Any


@dataclass(frozen=True)
class TrackChecks:
    """Figures over everything the track planned (every table, sampled at 1 kHz): the
    least ZMP margin (m), where (``part``, its time), and per joint the fastest command
    and planned angle (deg/s) and how far the commands and angles go beyond the joint's
    limits (deg, 0 within)."""

    min_zmp_margin_m: float
    where: str
    joints: tuple[str, ...]
    max_command_speed_dps: np.ndarray
    max_angle_speed_dps: np.ndarray
    command_excess_deg: np.ndarray
    angle_excess_deg: np.ndarray
    speed_limit_dps: np.ndarray | None
    duty_share: np.ndarray | None = None  # per joint: share of the time its drive saturates
    peak_duty: np.ndarray | None = None  # per joint: the largest |duty| the plan asks

    @property
    def within_limits(self) -> bool:
        return bool((self.command_excess_deg <= 0).all() and (self.angle_excess_deg <= 0).all())

    def speed_ratio(self) -> float:
        """The fastest command as a share of its joint's speed limit (nan: no limits)."""
        if self.speed_limit_dps is None:
            return math.nan
        return float(np.max(self.max_command_speed_dps / self.speed_limit_dps))

    def saturated(self) -> tuple[int, float]:
        """The joint (index) whose drive the plan saturates longest, and that share of the
        time (:meth:`biped.gait.servo.ServoModel.duty` beyond 1)."""
        if self.duty_share is None:
            return 0, 0.0
        j = int(np.argmax(self.duty_share))
        return j, float(self.duty_share[j])

    def fastest(self) -> int:
        """The joint (index) whose command comes nearest its speed limit (without limits:
        the fastest command)."""
        return int(np.argmax(self.max_command_speed_dps if self.speed_limit_dps is None else
                             self.max_command_speed_dps / self.speed_limit_dps))

    def __str__(self) -> str:
        j = self.fastest()
        over = [f"{n} {max(c, a):.2f} deg" for n, c, a in
                zip(self.joints, self.command_excess_deg, self.angle_excess_deg)
                if max(c, a) > 0]
        return (f"least ZMP margin {self.min_zmp_margin_m * 1000:.1f} mm ({self.where}); "
                f"fastest command {self.joints[j]} {self.max_command_speed_dps[j]:.0f} deg/s"
                + (f" of {self.speed_limit_dps[j]:.0f}" if self.speed_limit_dps is not None
                   else "")
                + ("; beyond the limits: " + ", ".join(over) if over else "; within the limits"))


@dataclass(frozen=True)
class _Walk:
    """One entry's walk: its plan (None when everything came from the cache), its cycle
    and its two stops."""

    params: GaitParams
    gait: RobotGait | None
    cycle: Part
    stops: dict[Side, Part]



# ------------------------------------------------------------------------------ timeline


@dataclass(frozen=True)
class _Segment:
    """[t0, t1) of the timeline from ``part`` (local time ``local0`` at t0; a periodic
    part repeats every ``period`` s, ``stride`` further each time), ``x0`` the part's
    frame in the world, ``cycles0`` cycles walked at t0."""

    kind: str  # "start", "cycle", "change", "stop"
    t0: float
    t1: float
    part: Part
    local0: float
    x0: float
    entry: int
    cycles0: float
    period: float = 0.0
    stride: float = 0.0
    walk: int = -1  # index of the walk (periodic parts and stops)
    blend_s: float = 0.0  # a change window's duration (its weight runs over it)

    def local(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(table time, x offset) at track times ``t``."""
        u = self.local0 + (t - self.t0)
        if self.kind != "cycle":
            return u, np.full(len(t), self.x0)
        k = np.floor(u / self.period)
        return u - k * self.period, self.x0 + k * self.stride

    def cycles(self, t: np.ndarray, u: np.ndarray) -> np.ndarray:
        p = self.part
        if self.kind == "start":
            return self.cycles0 + np.clip((u - p.first_lift_s) / (p.duration - p.first_lift_s),
                                          0.0, 1.0)
        if self.kind == "stop":
            return self.cycles0 + np.clip(u / p.last_strike_s, 0.0, 1.0)
        if self.kind == "change":
            return self.cycles0 + np.clip(u / self.blend_s, 0.0, 1.0)
        return self.cycles0 + (t - self.t0) / self.period


class GaitTrack:
    """A schedule of walks on ``body``, tabulated; see the module.

    ``entries``: a sequence of (walk, cycles): walk a :class:`GaitParams` or a mood (a
    name, ``name:weight``, a path or a :class:`~biped.synthesis.mood.Mood`; needs
    ``config``), cycles a number (rounded to whole cycles, >= 1) or None (until stopped;
    only the last); optionally two more: the turn (deg per cycle, + left; None: straight)
    and the stride (0 to 1 of the walk's; None: 1); or a :class:`TrackEntry`.
    ``config``: the robot config (joint limits and speed limits for
    :attr:`checks`, and what turns a mood into parameters:
    :func:`biped.gait.moodgait.gait_params`).
    ``servo``: the servo model the commands are for (default: the robot file's).
    """

    def __init__(self, body: Body, entries: Sequence[tuple[Any, float | None]], *,
                 config=None, servo: ServoModel | None = None, step_s: float = STEP_S,
                 strict: bool = True):
        if not entries:
            raise InputError("a track needs at least one entry", key="schedule")
        self.body = body
        self.config = config
        self.servo = servo if servo is not None else ServoModel.from_body(body)
        self.step_s = float(step_s)
        self.joint_names = body.joint_names
        self.polygons = tuple(body.legs[s].sole.polygon for s in SIDES)
        self._body_key = cache.digest(Path(body.file).read_bytes() if Path(body.file).is_file()
                                      else body.file)
        self.entries = tuple(e if isinstance(e, TrackEntry) else
                             self._entry(i, e[0], e[1], len(entries), *e[2:])
                             for i, e in enumerate(entries))
        self.limits_deg, self.speed_limits_dps = config_limits(body, config)
        self._walks: list[_Walk] = []
        index: dict[GaitParams, int] = {}
        for e in self.entries:
            if e.params not in index:
                index[e.params] = len(self._walks)
                self._walks.append(self._walk(e))
        self._walk_of = [index[e.params] for e in self.entries]
        self._start = self._start_part()
        self._changes: dict[tuple[int, int], Part] = {}
        for a, b in zip(self._walk_of[:-1], self._walk_of[1:]):
            if a != b and (a, b) not in self._changes:
                self._changes[(a, b)] = self._change_part(a, b)
        self._segments = self._timeline()
        self._ends = self._segments[-1].kind == "stop"  # the timeline ends standing
        self._stop_asked = False
        self._steering: Steering | None = (Steering(self) if any(e.turn_deg for e in self.entries)
                                           else None)
        self.checks = self._checks()
        if strict:
            self._refuse_if_unsafe()

    # ---------------------------------------------------------------- building

    def _entry(self, i: int, walk: Any, cycles: float | None, n: int,
               turn_deg: float | None = None, stride: float | None = None) -> TrackEntry:
        e = self._entry_walk(i, walk, cycles, n)
        if stride is not None:
            s = float(stride)
            if not 0.0 <= s <= 1.0:
                raise InputError(f"entry {i + 1}: stride {stride!r}; valid: 0 to 1 of the "
                                 "walk's (0 marks time)", key="stride")
            e = dataclasses.replace(e, params=dataclasses.replace(
                e.params, stride_m=e.params.stride_m * s))
        if turn_deg is not None:
            e = dataclasses.replace(e, turn_deg=float(turn_deg))
        return e

    def _entry_walk(self, i: int, walk: Any, cycles: float | None, n: int) -> TrackEntry:
        if cycles is None:
            if i < n - 1:
                raise InputError(f"entry {i + 1} needs a number of cycles (only the last may "
                                 "go on until stopped)", key="schedule")
            count = None
        else:
            c = float(cycles)
            if not (math.isfinite(c) and c > 0):
                raise InputError(f"entry {i + 1}: {cycles!r} cycles; valid: a number > 0",
                                 key="schedule")
            count = max(1, round_cycles(c))
        if isinstance(walk, GaitParams):
            return TrackEntry(walk, count, f"walk {i + 1}")
        if self.config is None:
            raise InputError(f"entry {i + 1}: a mood needs the robot config (its limits)",
                             key="schedule")
        mood = load_mood(walk)
        return TrackEntry(gait_params(mood, self.body, self.config), count, mood.name)

    def _plan(self, e: TrackEntry) -> RobotGait:
        try:
            return plan_gait(self.body, e.params)
        except GaitPlanError as err:
            raise GaitPlanError(f"{e.label}: {err.message}", key=err.key) from None

    def _walk(self, e: TrackEntry) -> _Walk:
        p = e.params
        gait: list[RobotGait] = []

        def plan() -> RobotGait:
            if not gait:
                gait.append(self._plan(e))
            return gait[0]

        T, d = p.period_s, p.double_support / 2
        ev = [0.0, d * T, 0.5 * T, (0.5 + d) * T, T]

        def cycle() -> Part:
            g = plan()
            t = tabulate(g.rig, g.source, 0.0, T, events=ev, fd_events=ev, servo=self.servo,
                         step_s=self.step_s)
            return Part(table=t, duration=T, advance_m=p.stride_m)

        key = table_key(self._body_key, self.servo, self.step_s, p)
        part = cached_part(key + "c", "cycle", cycle)
        stops = {}
        for side in SIDES:
            def stop(side=side) -> Part:
                try:
                    w = plan_stop(plan(), side)
                except GaitPlanError as err:
                    raise GaitPlanError(f"{e.label}: {err.message}", key=err.key) from None
                return window_part(w, self.servo, self.step_s, t1=w.lipm_end)
            stops[side] = cached_part(key + "s" + side.name, "stop", stop)
        return _Walk(params=p, gait=gait[0] if gait else None, cycle=part, stops=stops)

    def _gait(self, w: int) -> RobotGait:
        walk = self._walks[w]
        if walk.gait is None:
            e = next(e for e in self.entries if e.params == walk.params)
            self._walks[w] = dataclasses.replace(walk, gait=self._plan(e))
        return self._walks[w].gait  # type: ignore[return-value]

    def _start_part(self) -> Part:
        w = self._walk_of[0]
        p = self._walks[w].params
        key = table_key(self._body_key, self.servo, self.step_s, p) + "start"

        def build() -> Part:
            try:
                win = plan_start(self._gait(w))
            except GaitPlanError as err:
                raise GaitPlanError(f"{self.entries[0].label}: {err.message}",
                                    key=err.key) from None
            return window_part(win, self.servo, self.step_s)
        return cached_part(key, "start", build)

    def _change_part(self, a: int, b: int) -> Part:
        pa, pb = self._walks[a].params, self._walks[b].params
        key = table_key(self._body_key, self.servo, self.step_s, pa, pb) + "change"

        def build() -> Part:
            try:
                win = plan_change(self._gait(a), self._gait(b))
            except GaitPlanError as err:
                la = next(e.label for e in self.entries if e.params == pa)
                lb = next(e.label for e in self.entries if e.params == pb)
                raise GaitPlanError(f"{la} -> {lb}: {err.message}", key=err.key) from None
            return window_part(win, self.servo, self.step_s)
        return cached_part(key, "change", build)

    def _timeline(self) -> list[_Segment]:
        segs: list[_Segment] = []
        t, x, c = 0.0, 0.0, 0.0
        start = self._start
        segs.append(_Segment("start", 0.0, start.duration, start, 0.0, 0.0, 0, 0.0))
        t, x, c = start.duration, start.advance_m, 1.0
        n = len(self.entries)
        for i, e in enumerate(self.entries):
            w = self._walk_of[i]
            walk = self._walks[w]
            left = None if e.cycles is None else e.cycles - 1  # the first is start/change
            if i > 0 and self._walk_of[i - 1] != w:
                ch = self._changes[(self._walk_of[i - 1], w)]
                segs.append(_Segment("change", t, t + ch.duration, ch, 0.0, x, i, c,
                                     blend_s=ch.duration))
                t, x, c = t + ch.duration, x + ch.advance_m, c + 1.0
            elif i > 0 and left is not None:
                left += 1  # the same walk again: no change window, all its cycles periodic
            last = i == n - 1
            if left is None:
                segs.append(_Segment("cycle", t, math.inf, walk.cycle, 0.0, x, i, c,
                                     period=walk.params.period_s,
                                     stride=walk.params.stride_m, walk=w))
                break
            cycles = left - 1 if last and left >= 1 else left
            T, S = walk.params.period_s, walk.params.stride_m
            if cycles > 0:
                segs.append(_Segment("cycle", t, t + cycles * T, walk.cycle, 0.0, x, i, c,
                                     period=T, stride=S, walk=w))
                t, x, c = t + cycles * T, x + cycles * S, c + cycles
            if last:
                # the stop is the cycle until it leaves it: that stretch from the cycle
                if segs[-1].kind == "cycle":
                    segs[-1] = dataclasses.replace(segs[-1], t1=math.inf)
                else:
                    segs.append(_Segment("cycle", t, math.inf, walk.cycle, 0.0, x, i, c,
                                         period=T, stride=S, walk=w))
                segs = self._with_stop(segs, len(segs) - 1, t, x, c, Side.RIGHT)
        return segs

    def _with_stop(self, segs: list[_Segment], k: int, t_strike: float, x_strike: float,
                   c: float, side: Side) -> list[_Segment]:
        """``segs`` up to the cycle segment ``k``, which walks on to the stop's strike at
        ``t_strike`` (the striking foot at ``x_strike``, ``c`` cycles walked) and until
        the stop leaves the cycle; then the stop."""
        seg = segs[k]
        st = self._walks[seg.walk].stops[side]
        t0 = t_strike + st.diverge_s
        stop = _Segment("stop", t0, t_strike + st.duration, st, st.diverge_s, x_strike,
                        seg.entry, c, walk=seg.walk)
        return segs[:k] + [dataclasses.replace(seg, t1=t0), stop]

    # ---------------------------------------------------------------- the API

    @property
    def duration_s(self) -> float | None:
        """Where the walk ends standing (None while open-ended)."""
        return self._segments[-1].t1 if self._ends else None

    @property
    def timeline(self) -> tuple[_Segment, ...]:
        """The stretches of the walk in time order (start, cycles, changes, the stop)."""
        return tuple(self._segments)

    def label(self, entry: int, weight: float) -> str:
        """The status line's mood: ``tired`` or, inside a change, ``normal->tired 40%``."""
        return schedule_label([e.label for e in self.entries], entry, weight)

    def with_stop(self, t_s: float) -> "GaitTrack":
        """This walk stopped at ``t_s``, as a new track (this one stays as it is): it walks
        on to the end of the step in progress at ``t_s`` (the right or the left foot's
        strike), never changing a frame before ``t_s + STOP_NOTICE_S``, then stops to
        standing; its :attr:`duration_s` is when it stands still.  A schedule with counts
        stops there or earlier; a track that is already such a stop is returned as it is
        (the first stop holds)."""
        if self._stop_asked:
            return self
        notice = float(t_s) + STOP_NOTICE_S
        for k, seg in enumerate(self._segments):
            if seg.kind != "cycle":
                continue
            half = seg.period / 2.0
            diverge = self._walks[seg.walk].stops[Side.RIGHT].diverge_s
            # the first strike s with s + diverge >= notice: the stop is the cycle up to
            # there, so nothing planned before the notice changes -- unless the stretch
            # ends first (a change window follows), which must then be after the notice
            j = max(0, math.ceil((notice - diverge - seg.t0) / half - 1e-9))
            s = seg.t0 + j * half
            nxt = self._segments[k + 1] if k + 1 < len(self._segments) else None
            if nxt is not None and nxt.kind == "stop":  # the schedule's own stop: no later
                if s > nxt.t0 - nxt.local0 + 1e-9:
                    continue
            elif s >= seg.t1 - 1e-9:
                continue  # after this stretch: the next periodic one
            if min(s + diverge, seg.t1) < notice - 1e-9:
                continue
            side = Side.RIGHT if j % 2 == 0 else Side.LEFT
            x = seg.x0 + (j // 2) * seg.stride + (0.0 if side is Side.RIGHT else seg.stride / 2)
            segs = self._segments[:k + 1]
            segs[k] = dataclasses.replace(seg, t1=math.inf)
            return self._stopped(self._with_stop(segs, k, s, x, seg.cycles0 + 0.5 * j, side),
                                 notice)
        if self._ends:  # too late to stop before the schedule's own end
            return self._stopped(list(self._segments), None)
        raise GaitPlanError("no strike of a periodic walk is left to stop at", key="stop")

    def _stopped(self, segments: list[_Segment], notice: float | None) -> "GaitTrack":
        """A copy of this track ending in ``segments`` (its stop), what it shares with this
        one copied where this one may still grow (a live change adds walks and windows);
        its steering, if any, found again from ``notice`` on."""
        new = copy.copy(self)
        new._segments = segments
        new._ends = True
        new._stop_asked = True
        new._walks = list(self._walks)
        new._walk_of = list(self._walk_of)
        new._changes = dict(self._changes)
        if self._steering is not None:
            new._steering = self._steering.bound_to(new, notice)
        return new

    def steady_s(self) -> tuple[float, float]:
        """Track time from the end of the start to the beginning of the stop (its end
        when it has no stop yet): the walk at its own pace, without the weight shift in and
        the settling out."""
        segs = self._segments
        t0 = segs[0].t1 if segs[0].kind == "start" else segs[0].t0
        stops = [g.t0 for g in segs if g.kind == "stop"]
        t1 = stops[0] if stops else segs[-1].t1
        return float(t0), float(max(t0, t1))

    # ---------------------------------------------------------------- live changes

    def prepare_change(self, entry: TrackEntry) -> "PreparedChange":
        """Plan what a change into ``entry``'s walk needs (its cycle and stops, the change
        window from the walk the track ends in): the slow part of a live change, safe to
        run beside :meth:`sample` (it only adds tables).  :meth:`commit_change` splices it
        in.  Refused (GaitPlanError) when the track is stopping or the tables go beyond
        the joints' limits."""
        if self._ends or self._segments[-1].kind != "cycle":
            raise GaitPlanError("the walk is stopping: no change is left to make", key="change")
        a = self._segments[-1].walk
        b = next((i for i, w in enumerate(self._walks) if w.params == entry.params), None)
        if b is None:
            walk = self._walk(entry)
            self._walks.append(walk)
            b = len(self._walks) - 1
        change = None
        if a != b:
            if (a, b) in self._changes:
                change = self._changes[(a, b)]
            else:
                pa, pb = self._walks[a].params, self._walks[b].params
                key = table_key(self._body_key, self.servo, self.step_s, pa, pb) + "change"

                def build() -> Part:
                    try:
                        win = plan_change(self._gait_of(a), self._gait_of(b, entry))
                    except GaitPlanError as err:
                        raise GaitPlanError(f"-> {entry.label}: {err.message}",
                                            key=err.key) from None
                    return window_part(win, self.servo, self.step_s)
                change = cached_part(key, "change", build)
        prepared = PreparedChange(entry=entry, walk=b, source=a, change=change)
        self._check_parts(prepared)
        return prepared

    def _gait_of(self, w: int, entry: TrackEntry | None = None) -> RobotGait:
        walk = self._walks[w]
        if walk.gait is None:
            e = entry if entry is not None and entry.params == walk.params else \
                next(e for e in self.entries if e.params == walk.params)
            self._walks[w] = dataclasses.replace(walk, gait=self._plan(e))
        return self._walks[w].gait  # type: ignore[return-value]

    def _check_parts(self, prepared: "PreparedChange") -> None:
        lo, hi = limit_arrays(self.limits_deg, self.joint_names)
        walk = self._walks[prepared.walk]
        parts = [walk.cycle, *walk.stops.values()] + ([prepared.change] if prepared.change
                                                       else [])
        for part in parts:
            tab = part.table
            vals, _ = tab.sample(np.arange(tab.start_s, tab.end_s, 1.0 / _CHECK_RATE_HZ),
                                 ("command_deg",))
            arr = vals["command_deg"]
            over = np.maximum(arr.max(axis=0) - hi, lo - arr.min(axis=0))
            j = int(np.argmax(over))
            if over[j] > 0:
                raise GaitPlanError(f"{prepared.entry.label}: {self.joint_names[j]} would go "
                                    f"{over[j]:.2f} deg beyond its limits; a shorter stride",
                                    key="stride_m")

    def commit_change(self, t_s: float, prepared: "PreparedChange") -> float:
        """Splice ``prepared`` in: its change window begins at the first right strike of
        the periodic walk the track ends in that is at or after ``t_s + STOP_NOTICE_S``
        (nothing planned before that changes), and its walk goes on until stopped.
        Returns the strike's time (the change is complete one cycle later)."""
        seg = self._segments[-1]
        if self._ends or seg.kind != "cycle" or seg.walk != prepared.source:
            raise GaitPlanError("the walk changed since this change was prepared",
                                key="change")
        notice = float(t_s) + STOP_NOTICE_S
        j = max(0, math.ceil((notice - seg.t0) / seg.period - 1e-9))
        s = seg.t0 + j * seg.period
        x, c = seg.x0 + j * seg.stride, seg.cycles0 + j
        i = len(self.entries)
        self.entries = self.entries + (prepared.entry,)
        self._walk_of.append(prepared.walk)
        walk = self._walks[prepared.walk]
        p = walk.params
        segs = self._segments[:-1] + [dataclasses.replace(seg, t1=s)]
        if prepared.change is not None:
            ch = prepared.change
            self._changes[(prepared.source, prepared.walk)] = ch
            segs.append(_Segment("change", s, s + ch.duration, ch, 0.0, x, i, c,
                                 blend_s=ch.duration))
            s, x, c = s + ch.duration, x + ch.advance_m, c + 1.0
        segs.append(_Segment("cycle", s, math.inf, walk.cycle, 0.0, x, i, c,
                             period=p.period_s, stride=p.stride_m, walk=prepared.walk))
        if segs[-3 if prepared.change is not None else -2].t1 <= \
                segs[-3 if prepared.change is not None else -2].t0:
            segs.pop(-3 if prepared.change is not None else -2)  # an empty stretch
        self._segments = segs
        if self._steering is not None:
            self._steering.invalidate(notice)
        return float(seg.t0 + j * seg.period)

    @property
    def start_pose_deg(self) -> np.ndarray:
        """(J,) the planned angles standing before the start (degrees)."""
        return self.sample(np.zeros(1)).angles_deg[0]

    @property
    def end_pose_deg(self) -> np.ndarray:
        """(J,) the planned angles standing at the end (degrees): the stop's of the walk
        in force when it stops (the last entry's while open-ended)."""
        if self._ends:
            return self.sample(np.array([self._segments[-1].t1])).angles_deg[0]
        st = self._walks[self._walk_of[-1]].stops[Side.RIGHT]
        return st.table.values["angles_deg"][-1].copy()

    def planned_advance_m(self, t_s: float | None = None) -> float:
        """How far forward the middle of the soles is at ``t_s`` (default: the end) from
        where it stood at the start (m)."""
        if t_s is None:
            if not self._ends:
                raise GaitPlanError("the walk has no end yet; give a time or stop it",
                                    key="planned_advance_m")
            t_s = self._segments[-1].t1
        fr = self.sample(np.array([0.0, float(t_s)]))
        mid = fr.foot_pos[:, :, 0].mean(axis=1)
        return float(mid[1] - mid[0])

    def sample(self, times_s: Iterable[float] | np.ndarray | float) -> TrackFrames:
        """Frames at track times ``times_s`` (seconds from the start; any rate, any
        order; before 0 the start pose, after the end the end pose), turned where the
        walk turns (:mod:`biped.gait.steer`)."""
        fr = self.sample_straight(times_s)
        return fr if self._steering is None else self._steering.apply(fr)

    @property
    def steering(self) -> Steering:
        """The walk's steering (made when first asked: a walk that never turns is sampled
        straight, as planned)."""
        if self._steering is None:
            self._steering = Steering(self)
        return self._steering

    def set_turn(self, t_s: float, deg_per_cycle: float) -> float:
        """Turn ``deg_per_cycle`` (+ left) from the first step lifting off after
        ``t_s + STOP_NOTICE_S`` on (nothing planned before that changes); returns that
        time."""
        TrackEntry(self.entries[0].params, None, "--turn", float(deg_per_cycle))  # checks it
        notice = float(t_s) + STOP_NOTICE_S
        self.steering.set_rate(notice, float(deg_per_cycle))
        return notice

    def sample_straight(self, times_s: Iterable[float] | np.ndarray | float) -> TrackFrames:
        t = np.atleast_1d(np.asarray(times_s, dtype=float))
        n = len(t)
        j = len(self.joint_names)
        out = {f: np.empty((n,) + self._shape(f, j)) for f in FIELDS}
        contact = np.empty((n, 2), dtype=bool)
        cycles = np.empty(n)
        entry = np.empty(n, dtype=np.int64)
        weight = np.ones(n)
        starts = np.array([s.t0 for s in self._segments])
        which = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(starts) - 1)
        for k in np.unique(which):
            seg = self._segments[k]
            m = which == k
            u, dx = seg.local(t[m])
            vals, con = seg.part.table.sample(u)
            for f in FIELDS:
                v = vals[f]
                if f in ("com", "com_plan", "torso_pos"):
                    v[:, 0] += dx
                elif f in ("zmp", "zmp_plan"):
                    v[:, 0] += dx
                elif f == "foot_pos":
                    v[:, :, 0] += dx[:, None]
                out[f][m] = v
            contact[m] = con
            cycles[m] = seg.cycles(t[m], u)
            entry[m] = seg.entry
            if seg.kind == "change":
                weight[m] = minimum_jerk(np.clip(u / seg.blend_s, 0.0, 1.0))
        return TrackFrames(time_s=t, joint_names=self.joint_names,
                           command_deg=out["command_deg"], angles_deg=out["angles_deg"],
                           cycles=cycles, entry=entry, weight=weight,
                           phase=np.mod(out["phase"], 1.0), com=out["com"], zmp=out["zmp"],
                           zmp_plan=out["zmp_plan"], foot_pos=out["foot_pos"], contact=contact,
                           torso_pos=out["torso_pos"], torso_rpy_deg=out["torso_rpy_deg"],
                           polygons=self.polygons)

    @staticmethod
    def _shape(field: str, j: int) -> tuple[int, ...]:
        return {"command_deg": (j,), "angles_deg": (j,), "com": (3,), "com_plan": (3,),
                "zmp": (2,), "zmp_plan": (2,), "foot_pos": (2, 3), "torso_pos": (3,),
                "torso_rpy_deg": (3,), "phase": ()}[field]

    # ---------------------------------------------------------------- checks

    def parts(self) -> list[tuple[str, Part]]:
        """Every tabulated stretch, named (for checks and plots)."""
        out = [(f"start ({self.entries[0].label})", self._start)]
        for w, walk in enumerate(self._walks):
            name = next(e.label for e in self.entries if e.params == walk.params)
            out.append((f"cycle ({name})", walk.cycle))
            for side, st in walk.stops.items():
                out.append((f"stop from the {side.name.lower()} foot ({name})", st))
        for (a, b), ch in self._changes.items():
            la = next(e.label for e in self.entries if e.params == self._walks[a].params)
            lb = next(e.label for e in self.entries if e.params == self._walks[b].params)
            out.append((f"change {la}->{lb}", ch))
        return out

    def _checks(self) -> TrackChecks:
        j = len(self.joint_names)
        best = (math.inf, "")
        cmd_speed, ang_speed = np.zeros(j), np.zeros(j)
        lo, hi = limit_arrays(self.limits_deg, self.joint_names)
        cmd_ex, ang_ex = np.zeros(j), np.zeros(j)
        over, total, peak = np.zeros(j), 0, np.zeros(j)
        for name, part in self.parts():
            tab = part.table
            tm = np.arange(tab.start_s, tab.end_s, 1.0 / _MARGIN_RATE_HZ)
            vals, con = tab.sample(tm, ("zmp", "foot_pos"))
            margin = support_margins(self.polygons, vals["foot_pos"], con, vals["zmp"])[1]
            i = int(np.argmin(margin))
            if margin[i] < best[0]:
                best = (float(margin[i]), f"{name} at {tm[i]:.3f} s")
            tt = np.arange(tab.start_s, tab.end_s, 1.0 / _CHECK_RATE_HZ)
            vals, _ = tab.sample(tt, ("command_deg", "angles_deg"))
            for arr, sp, ex in ((vals["command_deg"], cmd_speed, cmd_ex),
                                (vals["angles_deg"], ang_speed, ang_ex)):
                np.maximum(sp, np.abs(np.diff(arr, axis=0)).max(axis=0) * _CHECK_RATE_HZ, out=sp)
                np.maximum(ex, np.maximum(arr.max(axis=0) - hi, lo - arr.min(axis=0)), out=ex)
            u = np.abs(self.servo.duty(vals["command_deg"], vals["angles_deg"]))
            over += (u > 1.0).sum(axis=0)
            total += len(u)
            np.maximum(peak, u.max(axis=0), out=peak)
        return TrackChecks(min_zmp_margin_m=best[0], where=best[1], joints=self.joint_names,
                           max_command_speed_dps=cmd_speed, max_angle_speed_dps=ang_speed,
                           command_excess_deg=np.maximum(cmd_ex, 0.0),
                           angle_excess_deg=np.maximum(ang_ex, 0.0),
                           speed_limit_dps=self.speed_limits_dps,
                           duty_share=over / max(total, 1), peak_duty=peak)

    def _refuse_if_unsafe(self) -> None:
        """A track whose commands go beyond a joint's limit is refused (one line naming
        the joint; every mood that walks at the default factors passes)."""
        c = self.checks

        def refuse(bad: list[tuple[str, float]], what: str, advice: str, key: str) -> None:
            n, ex = max(bad, key=lambda x: x[1])
            labels = ", ".join(e.label for e in self.entries)
            raise GaitPlanError(f"{labels}: {what}{n} would go {ex:.2f} deg beyond its limits "
                                f"{self.limits_deg[n][0]:g}..{self.limits_deg[n][1]:g}; {advice}",
                                key=key)

        bad = [(n, max(a, b)) for n, a, b in zip(c.joints, c.command_excess_deg,
                                                  c.angle_excess_deg) if max(a, b) > 0]
        if not bad and self._steering is not None and self._ends:
            # the turned legs too, over the whole walk
            fr = self.sample(np.arange(0.0, self.duration_s + 0.01, 0.01))  # type: ignore[operator]
            lo, hi = limit_arrays(self.limits_deg, c.joints)
            over = np.maximum(np.maximum(fr.command_deg.max(axis=0) - hi,
                                         lo - fr.command_deg.min(axis=0)),
                              np.maximum(fr.angles_deg.max(axis=0) - hi,
                                         lo - fr.angles_deg.min(axis=0)))
            turned = [(n, float(x)) for n, x in zip(c.joints, over) if x > 0]
            if turned:
                refuse(turned, "turning, ", "a smaller turn a cycle", "turn")
        if bad:
            refuse(bad, "", "a shorter stride or a smaller swing", "stride_m")
