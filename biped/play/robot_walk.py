"""The robot gait as the player plays it: a :class:`~biped.gait.track.GaitTrack` (a schedule
of balanced walks on the config's body, from standing still to standing still) handed out as
frames in servo space, and the rule of where it ends.

The player asks the same of it as of the paper's :class:`~biped.play.schedule.ScheduledWalk`
(frames at times, a mood label, where the walk ends); the frames' ``angles`` are servo
commands in degrees in config order (the track's compensated commands), so the servo map only
clamps, slews and converts them (:meth:`~biped.servo.mapping.ServoMap.map_joints`).

:func:`build_robot_walk` is the one place a robot walk is made, for ``biped play``,
``biped dump --space servo`` and ``biped plot``.  ``biped dump`` samples it as it samples the
paper's walk (:meth:`RobotWalk.frame_count`, :meth:`RobotWalk.sample_rate`): frame k at
k / rate from the first walking frame to the last one the player sends, which it finds by
running the player's own end rule (:class:`TrackEnd`) over the frames.
"""

from __future__ import annotations

import dataclasses
import math
import threading
from dataclasses import dataclass
from typing import Callable, Iterator, Sequence

import numpy as np

from biped import defaults
from biped.errors import UsageError
from biped.play.schedule import ScheduledFrame
from biped.play.stop import StopControl

__all__ = ["RobotWalk", "ServoFrames", "TrackEnd", "build_robot_walk", "require_body",
           "whole_cycles"]


def require_body(config) -> None:
    """The robot gait needs the config's body (its MJCF model); UsageError keyed --gait."""
    if config.body is None:
        where = "" if config.path is None else f"{config.path}: "
        raise UsageError(f"{where}the config has no body (its key body: names the robot's "
                         "MJCF model), so biped cannot plan a walk that balances it; give it "
                         "one, or play the paper's walk with --gait paper (a robot on a stand)",
                         key="--gait")


def build_robot_walk(config, entries: Sequence[tuple], *,
                     speed: defaults.Speed = defaults.SPEED,
                     check: Callable[[list], None] | None = None,
                     say: Callable[[str], None] | None = None,
                     key: str = "--schedule") -> "RobotWalk":
    """The robot gait of ``config``'s body for ``entries`` (mood spec, whole cycles or None:
    until stopped; only the last may be None): balanced walks from standing still to
    standing still, at the body's :func:`~biped.gait.moodgait.robot_factors`, the tempo
    factor replaced by ``speed`` unless it is "auto".  ``check`` is given the entries'
    :class:`~biped.gait.params.GaitParams` before the (longer) planning of the track;
    ``say`` is given a line before a long first derivation.  An entry may carry two more
    items, its turn (degrees in all over its cycles, per cycle without a count; None:
    straight) and its stride (0 to 1 of the mood's; None: 1); a turn beyond
    :data:`~biped.gait.steer.MAX_TURN_DEG` a cycle is refused (UsageError ``key``)."""
    from biped.gait import GaitPlanError, GaitTrack, TrackEntry, load_body
    from biped.gait.cache import cache_dir
    from biped.gait.moodgait import DUTY_SHARE, mood_figures, params_from, robot_factors
    from biped.synthesis.mood import load_mood

    require_body(config)
    body = load_body(config.body)
    factors = robot_factors(body, config, on_derive=None if say is None else lambda: say(
        f"gait: deriving the walk's factors for {config.body.name} (once for this body and "
        f"config, kept in {cache_dir() or 'this process'}; about half a minute)"))
    if speed != defaults.AUTO:
        factors = dataclasses.replace(factors, tempo=float(speed), tempo_by="--speed")
    full = [tuple(e) + (None,) * (4 - len(e)) for e in entries]
    figs = [mood_figures(load_mood(e[0]), body, config) for e in full]
    params = [scaled_stride(params_from(fig, body, factors), e[3]) for fig, e in zip(figs, full)]
    # the arm and head curves the plan moved into the joints' limits (a head tilt beyond the
    # OP3's range): said, since nothing is clamped when the frames are sent
    limit_notes = [f"{e[0]}: {note}" for e, fig in zip(full, figs) for note in fig.notes]
    if check is not None:
        check(params)
    counts, notes = whole_cycles([e[:2] for e in full])
    turns = turn_rates(full, counts, key=key)
    try:
        track = GaitTrack(body, [TrackEntry(p, n, e[0], r) for p, e, n, r
                                 in zip(params, full, counts, turns)], config=config)
    except GaitPlanError as err:
        if speed == defaults.AUTO:  # said in the mood file's keys, as `biped moods --check`
            from biped.play.playable import refuse_schedule

            raise refuse_schedule([e[:2] for e in full], body, config, factors, err,
                                  say=say) from None
        # the tempo the user asked for is what broke the plan: say so, with the one that works
        auto = robot_factors(body, config).tempo
        raise UsageError(f"{speed}: the robot gait at this tempo cannot be played ({err}); "
                         f"valid: auto ({auto:.3f} on this body) or a factor at which the walk "
                         "balances within the joints' limits", key="--speed") from None
    c = track.checks
    j, share = c.saturated()
    if speed != defaults.AUTO and share > DUTY_SHARE:
        # a servo whose drive cannot give what the plan needs lags the balance it plans
        raise UsageError(f"{speed}: the robot gait at this tempo asks more of "
                         f"{c.joints[j]}'s drive than it gives {100 * share:.0f} % of the walk "
                         f"(at most {100 * DUTY_SHARE:.0f} %): the servos would lag behind the "
                         f"balance it plans; valid: auto ({robot_factors(body, config).tempo:.3f}"
                         " on this body) or a slower factor", key="--speed")
    return RobotWalk(track, config, factors=factors, notes=notes, limit_notes=limit_notes)


def scaled_stride(params, stride: float | None):
    """``params`` stepping ``stride`` (0 to 1) of their stride (None: as they are)."""
    if stride is None or stride == 1.0:
        return params
    return dataclasses.replace(params, stride_m=params.stride_m * float(stride))


def turn_rates(entries: Sequence[tuple], counts: Sequence[int | None], *,
               key: str) -> list[float]:
    """Each entry's turn in degrees per cycle: its turn over its whole cycles (as walked),
    or per cycle without a count; one line naming the entry when beyond the most."""
    from biped.gait.steer import MAX_TURN_DEG

    out = []
    for e, n in zip(entries, counts):
        turn = e[2]
        rate = 0.0 if turn is None else float(turn) / (1 if n is None else n)
        if abs(rate) > MAX_TURN_DEG + 1e-9:
            per = "" if n is None else f" over {n} cycles"
            raise UsageError(f"{e[0]}: a turn of {float(turn):g} deg{per} is {rate:g} deg a "
                             f"cycle; valid: at most {MAX_TURN_DEG:g} deg a cycle (+ left, "
                             "- right)", key=key)
        out.append(rate)
    return out


def whole_cycles(entries: Sequence[tuple[str, float | None]]) -> tuple[list[int | None], list[str]]:
    """The cycles the track walks for each entry, and a line for each count it changes.  A
    track walks whole cycles; the start counts as the first entry's first cycle, a change
    window as its entry's first, and the stop as the last entry's last, so the last entry
    walks at least two (its first and its stop) and every other at least one; a count is
    rounded as the track rounds it (:func:`~biped.gait.track.round_cycles`: 2.5 walks 3)."""
    from biped.gait.track import round_cycles

    counts: list[int | None] = []
    notes: list[str] = []
    for i, (spec, n) in enumerate(entries):
        if n is None:
            counts.append(None)
            continue
        least = 2 if i == len(entries) - 1 else 1
        k = max(least, round_cycles(n))
        counts.append(k)
        if k != n:
            if round_cycles(n) >= least:
                why = "whole cycles"
            elif len(entries) == 1:
                why = f"at least {least}: the start and the stop take a cycle each"
            else:
                why = f"at least {least}: the change of walk and the stop take a cycle each"
            asked = "1 cycle is" if n == 1 else f"{n:g} cycles are"
            notes.append(f"{spec}: {asked} walked as {k} ({why})")
    return counts, notes


@dataclass(frozen=True)
class ServoFrames:
    """N frames of a robot walk as ``biped dump`` writes them: ``time_s``; ``cycle`` (int)
    and ``phase`` in [0, 1), whose sum is the cycles walked (the player's count: 0 while
    standing and shifting the weight, constant while the stop settles); ``angles`` (N, S)
    the servo commands in degrees, config order, before clamping and slew limiting."""

    time_s: np.ndarray
    cycle: np.ndarray
    phase: np.ndarray
    angles: np.ndarray


class RobotWalk:
    """``track``'s frames for ``config``'s servos (each servo's joint is a joint of the
    track's body: the config checks it)."""

    #: frames are servo angles, not skeleton angles
    joint_space = True

    def __init__(self, track, config, *, factors=None, notes: Sequence[str] = (),
                 limit_notes: Sequence[str] = ()) -> None:
        self.track = track
        self.factors = factors
        #: what the track changed of the counts asked for (whole cycles, the least it walks)
        self.notes = list(notes)
        #: the mood curves moved into the joints' limits while planning ("sad: head_tilt:
        #: moved +4.1 deg into -33..23 deg"), which no clamp count shows
        self.limit_notes = list(limit_notes)
        names = list(track.joint_names)
        self.columns = np.array([names.index(s.joint) for s in config.servos], dtype=np.intp)
        self.labels = [e.label for e in track.entries]
        self.periods = [e.params.period_s for e in track.entries]
        self._end: tuple[tuple, int] | None = None  # (the request, the frames) once known
        #: the balance feedback (None: the track's commands as planned), see attach_balance
        self.balance = None
        #: walking time the player samples and maps ahead (None: its own default); with
        #: balance, one frame, so that each frame carries the latest correction
        self.lookahead_s: float | None = None
        self._planned_rpy: list[np.ndarray] = []  # the last two frames' planned torso
        self._walking = False
        self._stopping = threading.Lock()  # a signal and a key may stop it at once
        #: the heading feedback (None: the plan's turns open loop), see attach_balance
        self.heading = None
        # the last two frames': heading, the trims' part (deg), in a double support
        self._planned_heading: list[tuple[float, float, bool]] = []

    def attach_balance(self, balance) -> None:
        """Feed the IMU's readings to ``balance`` (a :class:`~biped.play.balance.Balance`) and
        add its corrections to every frame from then on."""
        self.balance = balance
        self.lookahead_s = 0.0
        if balance.enabled:  # --balance off stays open loop
            from biped.gait.track import STOP_NOTICE_S
            from biped.play.heading import HeadingHold

            self.heading = HeadingHold(self.track.steering, notice_s=STOP_NOTICE_S)
        balance.bind_track(self.track)

    @property
    def telemetry_columns(self) -> tuple[str, ...]:
        """The telemetry's columns of the feedback (the balance's, the heading's)."""
        from biped.play.balance import BALANCE_COLUMNS
        from biped.play.heading import HEADING_COLUMNS

        return (() if self.balance is None else BALANCE_COLUMNS) + \
            (() if self.heading is None else HEADING_COLUMNS)

    def telemetry_row(self) -> list[str]:
        return (self.balance.row() if self.balance is not None else []) + \
            (self.heading.row() if self.heading is not None else [])

    def observe_imu(self, reading) -> None:
        """The player's hook: one IMU reading, the frame after the one it was read in was
        prepared (so the frame read in is the older of the last two sampled)."""
        bal = self.balance
        if bal is None:
            return
        if self._walking and not bal.filter.moving:
            bal.start_walk(reading.t)
        planned = self._planned_rpy[0] if self._planned_rpy else np.zeros(3)
        bal.observe(reading, planned)
        if self.heading is not None:
            # the bias is learnt while the robot stands still, in the ramp to the first frame
            plan, trim, both = (self._planned_heading[0] if self._planned_heading
                                else (0.0, 0.0, False))
            self.heading.observe(reading, bal.filter.roll, bal.filter.pitch, plan, trim,
                                 standing=not bal.filter.moving, both_down=both)

    @property
    def period_s(self) -> float:
        """The first entry's cycle (what ``--frames-per-cycle`` counts frames of)."""
        return float(self.periods[0])

    def describe(self) -> str:
        """The line said before a dump: the moods, their cycles and the factors."""
        moods = ", ".join(f"{label} (cycle {p:.3f} s)" for label, p in zip(self.labels,
                                                                          self.periods))
        moved = ([f"moved into the limits while planning: {'; '.join(self.limit_notes)}"]
                 if self.limit_notes else [])
        return "; ".join([f"robot gait: {moods}", str(self.factors), *self.notes, *moved])

    # --- sampled as biped dump samples a walk -------------------------------------------

    def frame_count(self, rate_hz: float, *, cycles: float | None = None,
                    duration_s: float | None = None) -> int:
        """How many walking frames ``biped play`` sends at ``rate_hz`` with these
        ``cycles`` / ``duration_s`` (its own end rule, :class:`TrackEnd`, run over the
        frames).  The rule may ask the track's stop, which is asked once: asked again with
        another request it raises."""
        request = (float(rate_hz), cycles, duration_s)
        if self._end is not None:
            if self._end[0] != request:
                raise ValueError(f"this walk's end was found for {self._end[0]}, not {request}")
            return self._end[1]
        if cycles is None and duration_s is None and self.track.duration_s is None:
            raise UsageError("the walk goes on until stopped; give it an end", key="--cycles")
        end = self.end(StopControl(), rate_hz, cycles=cycles, duration_s=duration_s)
        chunk, k = 4096, 0
        while True:
            # the cycles of frames k .. k + chunk (the last one's is the next frame's)
            walked = self.track.sample((k + np.arange(chunk + 1)) / float(rate_hz)).cycles
            for i in range(chunk):
                if end.is_last(k + i, float(walked[i]), float(walked[i + 1])):
                    self._end = (request, k + i + 1)
                    return k + i + 1
            k += chunk

    def sample(self, times: Sequence[float] | np.ndarray) -> ServoFrames:
        """Frames at ``times`` (seconds from the first walking frame)."""
        t = np.atleast_1d(np.asarray(times, dtype=float))
        fr = self.track.sample(t)
        cycle = np.floor(fr.cycles).astype(np.int64)
        return ServoFrames(time_s=t, cycle=cycle, phase=fr.cycles - cycle,
                           angles=fr.command_deg[:, self.columns])

    def sample_rate(self, rate_hz: float, *, cycles: float | None = None,
                    duration_s: float | None = None, chunk: int = 65536
                    ) -> Iterator[ServoFrames]:
        """Frames at k / rate_hz for every frame :meth:`frame_count` counts, in chunks of
        at most ``chunk`` frames."""
        n = self.frame_count(rate_hz, cycles=cycles, duration_s=duration_s)
        for start in range(0, n, chunk):
            yield self.sample(np.arange(start, min(start + chunk, n)) / float(rate_hz))

    def at_many(self, times: Sequence[float]) -> list[ScheduledFrame]:
        t = np.asarray(list(times), dtype=float)
        if self.heading is not None and len(t):
            self.heading.before(float(t.min()))
        fr = self.track.sample(t)
        angles = fr.command_deg[:, self.columns]
        if self.heading is not None and len(t):
            plan = 0.0 if fr.heading_deg is None else float(fr.heading_deg[-1])
            trim = float(self.heading.steering.trim_deg(t[-1:])[0])
            both = bool(np.all(fr.contact[-1]))
            self._planned_heading = (self._planned_heading + [(plan, trim, both)])[-2:]
        if self.balance is not None:
            # frame 1 is sampled while frame 0 is on the wire: from its reading on, walking
            self._walking = self._walking or bool(np.any(t > 0))
            self._planned_rpy = (self._planned_rpy + [fr.torso_rpy_deg[-1]])[-2:]
            if self.balance.filter.moving:
                stance = np.asarray(fr.contact, dtype=np.float64)
                step = self.balance.stepping
                if step is not None:  # the capture step's legs, and its feet on the floor
                    for i in range(len(t)):
                        delta, stance[i] = step.frame(fr, i, self.balance.capture_m,
                                                        self.balance.error_deg)
                        angles[i] += delta[self.columns]
                angles = angles + np.stack([self.balance.corrections(c) for c in stance])
        return [ScheduledFrame(time_s=float(t[i]), cycles=float(fr.cycles[i]),
                               entry=int(fr.entry[i]), weight=float(fr.weight[i]),
                               angles=angles[i]) for i in range(len(t))]

    #: the status line's mood instead of the track's label (``biped drive`` shows the steering)
    live_label: Callable[[], str] | None = None

    def mood_label(self, entry: int, weight: float) -> str:
        if self.live_label is not None:
            return self.live_label()
        return self.track.label(entry, weight)

    def params_for(self, spec: str, stride: float = 1.0):
        """The walk's :class:`~biped.gait.params.GaitParams` for mood ``spec`` at ``stride``
        (0 to 1) of its stride, at this walk's factors (what a live change plans)."""
        from biped.gait.moodgait import gait_params
        from biped.synthesis.mood import load_mood

        return scaled_stride(gait_params(load_mood(spec), self.track.body, self.track.config,
                                         self.factors), stride)

    def end(self, stop: StopControl, rate_hz: float, *, cycles: float | None,
            duration_s: float | None) -> "TrackEnd":
        return TrackEnd(self, stop, rate_hz, cycles=cycles, duration_s=duration_s)

    def stop_at(self, t_s: float) -> float:
        """Stop the walk at ``t_s``: its frames are from now on those of the stopped plan
        (:meth:`~biped.gait.track.GaitTrack.with_stop`, the same until its notice after
        ``t_s``); asked again, the first stop holds.  Returns when it stands still."""
        with self._stopping:
            self.track = self.track.with_stop(t_s)
            # the feedback steers and steps the plan that is walked from now on
            if self.heading is not None:
                self.heading.steering = self.track.steering
            if self.balance is not None and self.balance.stepping is not None:
                self.balance.stepping.track = self.track
            return float(self.track.duration_s)

    def planned_advance_m(self, *, cycles: float, walking_s: float) -> float:
        """How far the plan carries the body in the first ``walking_s`` of the walk."""
        return float(self.track.planned_advance_m(walking_s))

    def steady_s(self) -> tuple[float, float]:
        """Walk time of its steady part: from the end of the start to the stop."""
        return self.track.steady_s()

    def end_pose_deg(self, end, entry: int, servomap) -> np.ndarray:
        """(S,) the servo commands (degrees, config order) the walk stands still in at the
        end of its plan (``end`` and ``entry``: the player's, the same for any end here)."""
        track = self.track
        return track.sample(np.array([track.duration_s])).command_deg[0, self.columns]


class TrackEnd:
    """Where a robot walk ends, frame by frame (the player's :class:`~biped.play.stop.WalkEnd`
    for a track): the track's own end when it has one; once a stop is asked for (a signal,
    ``--duration`` reached, ``cycles`` walked), the end of the stop the walk's plan makes
    from there (:meth:`RobotWalk.stop_at`: to the end of the step in progress, then
    standing still)."""

    EPS = 1e-9

    def __init__(self, walk: RobotWalk, stop: StopControl, rate_hz: float, *,
                 cycles: float | None, duration_s: float | None) -> None:
        self.walk = walk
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
            self.walk.stop_at(k / self.rate_hz)
        self._walked = cycles
        end = self.track.duration_s
        return end is not None and t_next > end + self.EPS

    def seconds_left(self, k: int, cycles: float, next_cycles: float) -> float | None:
        """After frame ``k``: the seconds of walking left before the track stands still
        (None: it has no end yet)."""
        end = self.track.duration_s
        return None if end is None else max(0.0, end - (k + 1) / self.rate_hz)

    def walked(self, next_cycles: float) -> float:
        """Cycles walked once the last frame has had its time."""
        return self._walked if math.isfinite(self._walked) else 0.0

    @property
    def track(self):
        """The walk's plan now (a stop replaces it)."""
        return self.walk.track

    @property
    def reason(self) -> str:
        return self.stop.reason or "cycles done"
