"""Steering a robot walk live: :class:`Driver` takes commands (turn, stride, mood, stand)
while the walk plays, and :class:`KeyReader` turns a terminal's keys into them.

A command changes the walk from its next step on, through the track's own windows
(:mod:`biped.gait.track`), with no jump:

- a turn (degrees per cycle, + left) is in force for the first step that lifts off after
  the track's notice (:data:`~biped.gait.track.STOP_NOTICE_S`); a second turn before
  that step has lifted is refused;
- a stride or a mood is a new walk: it is planned beside the walk (a worker thread; a
  walk met before comes from the cache at once), then spliced in at the next right
  strike after the notice through a change window, as a schedule changes mood; another
  stride or mood before that window has begun is refused;
- stand: the track's stop (to the end of the step in progress, then standing); nothing
  is accepted after it.

Whatever is refused comes back as a :class:`Reply` with one line saying why.  Other
programs (a ROS node, a web page, a gamepad script) steer through the same object:
call :meth:`Driver.poll` with the walk's time as it plays (the player's frame hook does)
so prepared changes are spliced in from the thread that samples the track.
"""

from __future__ import annotations

import os
import select
import threading
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from typing import Callable, Sequence

from biped.errors import BipedError

__all__ = ["Driver", "Reply", "DriveState", "KeyReader", "Key", "TURN_STEP_DEG", "STRIDE_STEP"]

TURN_STEP_DEG = 7.5  # what a left / right key changes (deg per cycle)
STRIDE_STEP = 0.25  # what an up / down key changes (share of the mood's stride)


@dataclass(frozen=True)
class DriveState:
    """What the walk is asked to be: a mood, a stride (0 to 1 of the mood's) and a turn
    (deg per cycle, + left)."""

    mood: str
    stride: float
    turn_deg: float


@dataclass(frozen=True)
class Reply:
    """A command's answer: accepted or not, and one line."""

    accepted: bool
    text: str


class Driver:
    """Steers ``walk`` (a :class:`~biped.play.robot_walk.RobotWalk` of an open-ended
    :class:`~biped.gait.track.GaitTrack`) live: a turn or a change goes into its track, a
    stand makes it the stopped plan (:meth:`~biped.play.robot_walk.RobotWalk.stop_at`).
    ``make_params(mood, stride)``: the walk's :class:`~biped.gait.params.GaitParams` for a
    mood at a stride scale; ``state``: what the track walks now."""

    def __init__(self, walk, make_params: Callable[[str, float], object], state: DriveState,
                 *, moods: Sequence[str] = ()) -> None:
        from biped.gait.steer import MAX_TURN_DEG

        track = walk.track
        if track.duration_s is not None:
            raise BipedError("a driven walk goes on until stopped: give it an open-ended track")
        self.walk = walk
        self.make_params = make_params
        self.moods = tuple(moods)
        self.max_turn_deg = MAX_TURN_DEG
        self.state = state  # what was asked last
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="biped-drive")
        self._job: tuple[DriveState, Future] | None = None  # a walk being planned
        self._change_at: float | None = None  # the strike a committed change begins at
        self._turn_from: float | None = None  # a turn's notice, until its step lifts
        self._standing = False
        self._lock = threading.Lock()
        self.messages: list[str] = []  # what poll() spliced in or failed at
        if state.turn_deg:
            track.set_turn(-1.0, state.turn_deg)

    @property
    def track(self):
        """The walk's plan now (a stand replaces it with its stop)."""
        return self.walk.track

    # ---------------------------------------------------------------- commands

    def turn(self, t_s: float, deg_per_cycle: float) -> Reply:
        """Turn ``deg_per_cycle`` (+ left, clipped to the most) from the next step."""
        deg = max(-self.max_turn_deg, min(self.max_turn_deg, float(deg_per_cycle)))
        with self._lock:
            busy = self._busy(t_s)
            if busy:
                return Reply(False, busy)
            if self._turn_from is not None and self._turn_lifted(t_s) is False:
                return Reply(False, f"refused: turn {deg:+.1f}: the last turn "
                                    f"({self.state.turn_deg:+.1f} deg/cycle) is not in force "
                                    "yet (one turn a step)")
            if deg == self.state.turn_deg:
                return Reply(True, f"turn {deg:+.1f} deg/cycle (as it is)")
            self._turn_from = self.track.set_turn(t_s, deg)
            self.state = DriveState(self.state.mood, self.state.stride, deg)
            return Reply(True, f"turn {deg:+.1f} deg/cycle from the next step")

    def stride(self, t_s: float, scale: float) -> Reply:
        """Step ``scale`` (clipped to 0 .. 1) of the mood's stride, from the next cycle."""
        return self._walk(t_s, self.state.mood, max(0.0, min(1.0, float(scale))))

    def mood(self, t_s: float, name: str) -> Reply:
        """Walk in mood ``name`` (the stride scale kept), from the next cycle."""
        return self._walk(t_s, name, self.state.stride)

    def stand(self, t_s: float) -> Reply:
        """Step to standing: the walk ends at the end of the step in progress."""
        with self._lock:
            if self._standing:
                return Reply(False, "refused: already stepping to standing")
            self._standing = True
            end = self.walk.stop_at(t_s)
            return Reply(True, f"stepping to standing (still at {end:.2f} s)")

    def poll(self, t_s: float) -> list[str]:
        """Splice in a walk that finished planning (call it as the walk plays, from the
        thread that samples the track); returns what happened, one line each."""
        out: list[str] = []
        with self._lock:
            if self._job is not None and self._job[1].done():
                want, job = self._job
                self._job = None
                try:
                    prepared = job.result()
                    if self._standing:
                        raise BipedError("the walk is stepping to standing")
                    at = self.track.commit_change(t_s, prepared)
                    self._change_at = at
                    out.append(f"{want.mood} stride {want.stride:.2f} from {at:.2f} s")
                except BipedError as err:
                    self.state = self._in_force()
                    out.append(f"refused: {want.mood} stride {want.stride:.2f}: {err}")
            if self._change_at is not None and t_s >= self._change_at:
                self._change_at = None
        self.messages += out
        return out

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)

    # ---------------------------------------------------------------- what it shows

    def status(self, t_s: float) -> str:
        """The mood, stride, turn and where the walk is heading at ``t_s``."""
        fr = self.track.sample([float(t_s)])
        heading = 0.0 if fr.heading_deg is None else float(fr.heading_deg[0])
        mid = fr.foot_pos[0, :, :2].mean(axis=0)
        s = self.state
        return (f"{s.mood} stride {s.stride:.2f} turn {s.turn_deg:+.1f} deg/cycle, heading "
                f"{heading:+.0f} deg at ({mid[0]:+.2f}, {mid[1]:+.2f}) m")

    # ---------------------------------------------------------------- inside

    def _in_force(self) -> DriveState:
        e = self.track.entries[-1]
        return DriveState(e.label, self._stride_of(e), self.state.turn_deg)

    def _stride_of(self, e) -> float:
        full = self.make_params(e.label, 1.0)
        return 0.0 if full.stride_m == 0 else round(e.params.stride_m / full.stride_m, 6)

    def _busy(self, t_s: float) -> str | None:
        if self._standing:
            return "refused: stepping to standing"
        return None

    def _turn_lifted(self, t_s: float) -> bool:
        """Has the step the last turn is for lifted off by ``t_s``?"""
        lift = self.track.steering.first_lift(self._turn_from)
        return lift is not None and t_s >= lift

    def _walk(self, t_s: float, mood: str, stride: float) -> Reply:
        with self._lock:
            busy = self._busy(t_s)
            if busy:
                return Reply(False, busy)
            if self._job is not None or (self._change_at is not None and t_s < self._change_at):
                return Reply(False, f"refused: {mood} stride {stride:.2f}: still changing to "
                                    f"{self.state.mood} stride {self.state.stride:.2f} (one "
                                    "change a cycle)")
            if mood == self.state.mood and stride == self.state.stride:
                return Reply(True, f"{mood} stride {stride:.2f} (as it is)")
            try:
                params = self.make_params(mood, stride)
            except BipedError as err:
                return Reply(False, f"refused: {mood}: {err}")
            from biped.gait.track import TrackEntry

            entry = TrackEntry(params, None, mood, 0.0)
            want = DriveState(mood, stride, self.state.turn_deg)
            self._job = (want, self._pool.submit(self.track.prepare_change, entry))
            self.state = want
            return Reply(True, f"{mood} stride {stride:.2f} from the next cycle")


# ------------------------------------------------------------------------------ keys


class Key:
    UP, DOWN, LEFT, RIGHT, SPACE, QUIT = "up", "down", "left", "right", "space", "q"


_ESCAPES = {b"\x1b[A": Key.UP, b"\x1b[B": Key.DOWN, b"\x1b[C": Key.RIGHT, b"\x1b[D": Key.LEFT,
            b"\x1bOA": Key.UP, b"\x1bOB": Key.DOWN, b"\x1bOC": Key.RIGHT, b"\x1bOD": Key.LEFT}


class KeyReader:
    """Keys from a terminal's file descriptor, without waiting: the arrows, space, q and
    the digits (anything else is ignored).  As a context manager it puts the terminal in
    cbreak mode (no echo, no line buffering; Ctrl-C still signals) and restores it."""

    def __init__(self, fd: int) -> None:
        self.fd = fd
        self._saved = None
        self._buf = b""

    def __enter__(self) -> "KeyReader":
        import termios
        import tty

        if os.isatty(self.fd):
            self._saved = termios.tcgetattr(self.fd)
            tty.setcbreak(self.fd)
        return self

    def __exit__(self, *exc) -> None:
        import termios

        if self._saved is not None:
            termios.tcsetattr(self.fd, termios.TCSADRAIN, self._saved)
            self._saved = None

    def keys(self) -> list[str]:
        """The keys typed since the last call (never waits)."""
        while select.select([self.fd], [], [], 0)[0]:
            chunk = os.read(self.fd, 64)
            if not chunk:
                break
            self._buf += chunk
        out = []
        b = self._buf
        while b:
            if b[:1] == b"\x1b":
                if len(b) < 3:
                    break  # the rest of an escape still on its way
                out.append(_ESCAPES.get(b[:3], ""))
                b = b[3:]
                continue
            c = b[:1]
            b = b[1:]
            if c == b" ":
                out.append(Key.SPACE)
            elif c in (b"q", b"Q"):
                out.append(Key.QUIT)
            elif c.isdigit():
                out.append(c.decode())
        self._buf = b
        return [k for k in out if k]
