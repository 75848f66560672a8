"""The whole of ``biped play`` on an open bus: the sequence, the faults, the result.

Sequence::

    start guard: read the present pose, check it against the limits   (start.py)
    goals := present; torque on                                       (torque.py)
    ramp from the present pose to the walk's first frame              (ramp.py)
    per frame on the deadline scheduler: sample -> map -> sync write -> read -> record
                                                   (frames.py, loop.py, reads.py, recorder.py)
    ending requested (cycles done, --duration, SIGINT, SIGTERM): on to the end of the step
                                                                      (stop.py)
    ramp to the rest pose; torque off unless --hold

Faults: a failed read is counted and the walk goes on (a servo silent for ``silent_s`` in a
row stops it, exit 4); a hardware error stops the walk at once, the others ramp to rest
(without reads: the bus is in trouble) and torque goes off, exit 3; the port lost, exit 4.
Torque goes off in a ``finally`` in every case unless ``hold``; a second Ctrl-C switches it
off at once.
"""

from __future__ import annotations

import gc
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence, TextIO

import numpy as np

from biped import defaults
from biped.errors import BipedError, HardwareError, PortError, ServoTimeoutError
from biped.play.clock import Clock
from biped.play.frames import WalkFrames
from biped.play.loop import FrameLoop, TemperatureWatch
from biped.play.ramp import ramp_frames
from biped.play.reads import PresentReader, ServoSilent
from biped.play.recorder import Recorder, WalkInfo
from biped.play.protocols import PlayableWalk, ServoBus
from biped.play.servos import DrivenServos
from biped.play.start import START_LIMIT_SLACK_DEG, StartGuard
from biped.play.status import PlayStats, StatusLine, stopping_text, summary_text
from biped.play.stop import (ENDINGS, EXIT_INTERRUPTED, SIGNAL_ENDINGS, Aborted, StopControl,
                             stop_signals)
from biped.play.telemetry import Telemetry
from biped.play.torque import TorqueControl, TorqueState

__all__ = ["EXIT_INTERRUPTED", "FrameHook", "PlayOptions", "PlayResult", "Player",
           "START_LIMIT_SLACK_DEG", "StopControl", "stop_signals"]


@dataclass(frozen=True)
class PlayOptions:
    """What ``biped play`` was asked to do (all but the moods and the bus)."""

    rate_hz: float = defaults.RATE_HZ
    cycles: float | None = None
    duration_s: float | None = None
    hold: bool = False
    read_every: int = 1
    ramp_fraction: float = defaults.RAMP_FRACTION
    silent_s: float = defaults.SILENT_S
    telemetry: Path | None = None


@dataclass
class PlayResult:
    """How a play ended.  ``torque_on``: torque was left on (``--hold``, or it could not be
    switched off)."""

    exit_code: int
    ending: str
    stats: PlayStats
    error: BipedError | None = None
    telemetry: Path | None = None
    summary: str = ""
    warnings: list[str] = field(default_factory=list)
    torque_on: bool = False
    sim_report: object | None = None  # a biped.sim.report.SimReport after --sim
    sim_measures: object | None = None  # biped.sim.report.GaitMeasures of the walk, --sim


FrameHook = Callable[["Player", str, int], None]


class Player:
    """Plays a walk (the paper's schedule or the robot gait: anything that is a
    :class:`~biped.play.protocols.PlayableWalk`) on an open bus (a
    :class:`~biped.play.protocols.ServoBus`).  ``run()`` never raises a BipedError: it
    returns a :class:`PlayResult` whose ``error`` says what stopped it.  ``active``: the
    indexes (config order) of the servos the bus drives (default: all)."""

    def __init__(
        self,
        bus: ServoBus,
        servomap,
        walk: PlayableWalk,
        options: PlayOptions,
        clock: Clock,
        *,
        stop: StopControl | None = None,
        status: StatusLine | None = None,
        on_frame: FrameHook | None = None,
        active: Sequence[int] | None = None,
        log: TextIO | None = None,
    ) -> None:
        self.bus = bus
        self.walk = walk
        self.opts = options
        self.stop = stop or StopControl()
        self.status = status or StatusLine(enabled=False)
        self.log = log if log is not None else sys.stderr
        self.servos = DrivenServos(servomap, active)
        self.stats = PlayStats(self.servos.joints, options.rate_hz)
        self.warnings: list[str] = []
        self.torque = TorqueControl(bus)
        ahead = getattr(walk, "lookahead_s", None)
        self.frames = WalkFrames(walk, servomap, options.rate_hz,
                                 **({} if ahead is None else {"lookahead_s": ahead}))
        self.recorder = Recorder(self.servos, self.stats)
        hook = None if on_frame is None else (lambda stage, index: on_frame(self, stage, index))
        self.loop = FrameLoop(
            bus, clock, options.rate_hz,
            reader=PresentReader(bus, rate_hz=options.rate_hz, read_every=options.read_every,
                                 silent_s=options.silent_s),
            recorder=self.recorder, stop=self.stop, status=self.status,
            temperatures=TemperatureWatch(bus, self.servos.joint_of), on_frame=hook,
            imu_observers=[walk.observe_imu] if hasattr(walk, "observe_imu") else None)
        self.last_deg: np.ndarray | None = None  # (S,) the last commanded joint degrees
        self._ramp_out_s: float | None = None  # after a signal: the ramp to rest, estimated

    @property
    def imu(self):
        """The latest IMU reading (a :class:`biped.imu.ImuReading`; None: none yet, or no
        IMU).  The walk side gets each one as it comes through ``walk.observe_imu(reading)``
        when the walk has that method, or through :meth:`add_imu_observer`."""
        return self.loop.latest_imu

    def add_imu_observer(self, observe) -> None:
        """``observe(reading)`` is called with every IMU reading, right after its read."""
        self.loop.imu_observers.append(observe)

    # --- the sequence -----------------------------------------------------------------

    def run(self) -> PlayResult:
        # Python's cyclic collector can pause for milliseconds at any allocation; while
        # streaming it runs only right after a frame was sent (see FrameLoop).
        gc_was_on = gc.isenabled()
        gc.disable()
        try:
            return self._run()
        finally:
            if gc_was_on:
                gc.enable()

    def _run(self) -> PlayResult:
        ending, error = "done", None
        try:
            if self.opts.telemetry is not None:
                columns = tuple(getattr(self.walk, "telemetry_columns", ()))
                self.recorder.telemetry = Telemetry(
                    self.opts.telemetry, self.servos.joints,
                    imu=getattr(self.bus, "imu", None) is not None, extra=columns)
                self.recorder.extra = self.walk.telemetry_row if columns else None
            ending = ENDINGS.get(reason := self._play(), reason)
        except Aborted:
            ending = "second Ctrl-C: torque off at once"
        except HardwareError as err:
            error, ending = self._hardware_fault(err), "hardware error"
        except ServoSilent as err:
            error, ending = self._silent_fault(err), "servo silent"
        except PortError as err:
            error, ending = err, "port lost"
        except BipedError as err:
            error, ending = err, "error"
        except Exception as err:  # noqa: BLE001 - a bug must still end in torque off, one line
            error = BipedError(f"unexpected {type(err).__name__}: {err}; the walk was stopped and "
                               "torque switched off")
            ending = "unexpected error"
        finally:
            self._secure(failed=error is not None)
        return self._result(ending, error)

    def _play(self) -> str:
        """Start, walk, rest; returns why the walk ended."""
        start = StartGuard(self.bus, self.servos).check()
        for text in start.warnings:
            self._warn(text)
        # goals := present (clipped to the limits by the bus) before torque on, so enabling
        # torque moves nothing, or only a joint that stood outside its limits
        self.bus.write_goals(start.present)
        self.torque.on()
        _, first = self.frames.get(0, None)
        self.last_deg = start.deg
        self._ramp(start.deg, np.asarray(first.deg, float), "ramp_in")
        reason = self._walk() if self.stop.reason is None else self.stop.reason
        self._ramp(self.last_deg, self.servos.rest_deg_all, "ramp_out")
        if not self.opts.hold:
            self._switch_off()
        return reason

    def _ramp(self, start_deg: np.ndarray, end_deg: np.ndarray, stage: str, *,
              read: bool = True) -> None:
        """From ``start_deg`` to ``end_deg`` (joint degrees, every config servo) at a safe
        speed; a ramp in stops early when a stop is asked for (the ramp out starts there)."""
        frames = ramp_frames(start_deg, end_deg, self.servos.speed_limit_dps_all,
                             self.opts.rate_hz, fraction=self.opts.ramp_fraction)
        goals = self.servos.steps(frames)
        self.stats.mood = stage.replace("_", " ")
        for i, (deg, pos) in enumerate(zip(frames, goals)):
            if stage == "ramp_in" and self.stop.reason is not None:
                return
            if stage == "ramp_out":
                self._stopping("back to the rest pose", (len(frames) - i) / self.opts.rate_hz)
            self.loop.frame(stage, pos, read=read)
            self.last_deg = deg
        if stage == "ramp_out" and self.stats.stopping is not None:
            self.stats.stopping_s = 0.0

    def _walk(self) -> str:
        """Walk until the cycles are done or an ending is asked for, then to the step's end."""
        end = self.walk.end(self.stop, self.opts.rate_hz, cycles=self.opts.cycles,
                            duration_s=self.opts.duration_s)
        active = self.servos.active
        k, previous = 0, None
        while True:
            frame, mapped = self.frames.get(k, previous)
            previous = mapped.deg
            upcoming = []
            # the next frame (a chunk of them now and then) is prepared while these goals
            # are still on the wire
            self.loop.frame(
                "walk", mapped.position[active],
                walk=WalkInfo(frame.cycles, self.walk.mood_label(frame.entry, frame.weight), mapped),
                prepare=lambda: upcoming.append(self.frames.get(k + 1, previous)[0]))
            self.last_deg = mapped.deg
            if end.is_last(k, frame.cycles, upcoming[0].cycles):
                self.stats.cycles = end.walked(upcoming[0].cycles)
                return end.reason
            if self.stop.reason in SIGNAL_ENDINGS:
                left = end.seconds_left(k, frame.cycles, upcoming[0].cycles)
                if left is not None:
                    self._stopping("finishing the step, then standing",
                                   left + self._ramp_out_estimate(end, frame.entry))
            k += 1

    # --- a stop asked for by a signal ---------------------------------------------------

    def _ramp_out_estimate(self, walk_end, entry: int) -> float:
        """Seconds the ramp to rest takes from the pose where the walk will end (worked out
        once; the walk's own sampling only goes forward, so the pose is sampled aside)."""
        if self._ramp_out_s is None:
            smap = self.servos.map
            end = self.walk.end_pose_deg(walk_end, entry, smap)
            end = np.clip(np.asarray(end, float), smap.lower_deg, smap.upper_deg)
            frames = ramp_frames(end, self.servos.rest_deg_all,
                                 self.servos.speed_limit_dps_all, self.opts.rate_hz,
                                 fraction=self.opts.ramp_fraction)
            self._ramp_out_s = len(frames) / self.opts.rate_hz
        return self._ramp_out_s

    def _stopping(self, doing: str, seconds: float) -> None:
        """After Ctrl-C or SIGTERM: say at once what happens until the robot stands and
        what a second Ctrl-C does; then count it down on the status line."""
        if self.stop.reason not in SIGNAL_ENDINGS:
            return
        st = self.stats
        first = st.stopping is None
        if first or doing != st.stopping:
            st.stopping = doing
        st.stopping_s = seconds
        if first:
            self.status.clear()
            print(f"biped play: {stopping_text(st)}", file=self.log, flush=True)

    # --- torque and faults ------------------------------------------------------------

    def _switch_off(self) -> None:
        problem = self.torque.off()
        if problem is not None:
            self._warn(problem)

    def _secure(self, *, failed: bool) -> None:
        """Whatever happened: the status line cleared, torque off (unless held), the
        telemetry published."""
        self.status.clear()
        if (self.torque.must_switch_off(hold=self.opts.hold, failed=failed,
                                        aborted=self.stop.aborted)
                and (self.torque.state is not TorqueState.OFF or failed or self.stop.aborted)):
            self._switch_off()
        problem = self.recorder.close_telemetry()
        if problem is not None:  # a full disk must not hide the walk's own ending
            self._warn(problem)

    def _warn(self, text: str) -> None:
        """Say it now (on its own line, above the status line) and keep it for the result."""
        self.warnings.append(text)
        self.status.clear()
        print(f"biped play: warning: {text}", file=self.log, flush=True)

    def _stop_others(self) -> None:
        """After a fault: ramp the others to rest (best effort, without reads: the bus is in
        trouble), errors of the ramp ignored."""
        if self.last_deg is None or self.torque.state is not TorqueState.ON:
            return
        try:
            self._ramp(self.last_deg, self.servos.rest_deg_all, "fault_ramp_out", read=False)
        except Aborted:
            pass
        except (BipedError, OSError) as err:
            self._warn(f"ramp to rest after the fault stopped: {err}")

    def _hardware_fault(self, err: HardwareError) -> HardwareError:
        self._stop_others()
        joint = self.servos.joint_of(err.servo_id)
        reason = err.reason if "hardware error" in err.reason else f"hardware error: {err.reason}"
        return HardwareError(
            err.servo_id,
            f"joint {joint}: {reason}; the walk was stopped, the other servos ramped to rest and "
            f"torque is off",
            err.status,
        )

    def _silent_fault(self, err: ServoTimeoutError) -> ServoTimeoutError:
        self._stop_others()
        joint = self.servos.joint_of(err.servo_id)
        return ServoTimeoutError(
            err.servo_id,
            f"joint {joint}: stopped answering ({err.reason}); the walk was stopped, the others "
            f"ramped to rest and torque is off",
        )

    # --- the result -------------------------------------------------------------------

    def _result(self, ending: str, error: BipedError | None) -> PlayResult:
        torque_on = self.torque.state is TorqueState.ON
        if isinstance(error, PortError):
            still = ("; torque could not be switched off: the servos hold their last goals "
                     "until their power is cut" if torque_on else "")
            error = PortError(f"the port was lost ({error}); check the USB adapter and its "
                              f"cable{still}")
        if error is not None:
            code = error.exit_code
        elif self.stop.interrupted:
            code = EXIT_INTERRUPTED
            if not self.stop.aborted:
                ending = ENDINGS["Ctrl-C"]
        else:
            code = 0
        held = torque_on and error is None and self.opts.hold and not self.stop.aborted
        telemetry = self.recorder.telemetry
        return PlayResult(
            exit_code=code,
            ending=ending,
            stats=self.stats,
            error=error,
            telemetry=None if telemetry is None else telemetry.path,
            summary=summary_text(self.stats, self.recorder.tally.report, ending=ending,
                                 torque=self.torque.summary(held=held),
                                 planned=getattr(self.walk, "limit_notes", ())),
            warnings=self.warnings,
            torque_on=torque_on,
        )
