"""One ``biped play`` from its request to its result: config, walks, bus, checks, player.

:func:`play` is what the command calls and what the tests call in-process (with their own
emulated bus, virtual clock and per-frame hook).
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from biped.errors import ServoMismatchError, UsageError
from biped.play.clock import Clock, RealClock, VirtualClock, realtime_priority
from biped.play.runner import FrameHook, PlayOptions, Player, PlayResult, StopControl, stop_signals
from biped.play.schedule import ScheduledWalk, parse_schedule, single_mood
from biped.play.status import StatusLine
from biped.gait.tempo import fit_speed, robot_speed


@dataclass(frozen=True)
class PlayRequest:
    """The options of ``biped play`` (see its ``--help``)."""

    mood: str | None = None
    schedule: str | None = None
    config: str | Path | None = None
    port: str | None = None
    dry_run: bool = False
    rate_hz: float = 125.0
    cycles: float | None = None
    duration_s: float | None = None
    speed: float | str = 1.0  # a factor, or "auto": the robot's speed (biped.gait.tempo)
    interp: str = "linear"
    telemetry: str | Path | None = None
    hold: bool = False
    fast: bool = False
    read_every: int = 1
    ignore_missing: bool = False
    wire_timing: bool = False  # dry run: bytes take their time on the wire
    realtime: bool = True  # SCHED_FIFO for the loop where permitted (not with --fast)


def build_schedule(request: PlayRequest, proportions,
                   speed: float | None = None) -> tuple[ScheduledWalk, float | None]:
    """The scheduled walk and the number of cycles to walk (None: until stopped); ``speed``
    (default ``request.speed``) is the playback speed factor."""
    from biped.synthesis.mood import load_mood
    from biped.synthesis.walk import build_walk

    sched = parse_schedule(request.schedule) if request.schedule is not None else single_mood(
        request.mood or "normal")
    walks = [build_walk(load_mood(e.spec), proportions, interp=request.interp) for e in sched.entries]
    swalk = ScheduledWalk(walks, [e.cycles for e in sched.entries],
                          speed=request.speed if speed is None else speed,
                          labels=[e.spec for e in sched.entries])
    cycles = request.cycles
    if cycles is None and request.duration_s is None:
        cycles = sched.total_cycles
    return swalk, cycles


def resolve_speed(speed: float | str, config, interp: str, out: TextIO) -> float:
    """A speed factor as given, or for "auto" the robot's speed (:func:`robot_speed`)."""
    if speed != "auto":
        return float(speed)
    fit = robot_speed(config, interp=interp)
    if fit.playback < 1:
        print(f"speed {fit.playback:.2f} (auto): the walks are slowed to what the servos can "
              f"do; at speed 1 {fit.joint} would need {fit.peak_dps:.0f} deg/s, its limit is "
              f"{fit.limit_dps:.0f} deg/s", file=out)
    return fit.playback




def check_servos(bus, servos, *, ignore_missing: bool, warn) -> list[int]:
    """Indexes (into ``servos``) of the servos to drive; refuses on any difference, or, with
    ``ignore_missing``, only on servos of the wrong model."""
    try:
        bus.check(servos)
        return list(range(len(servos)))
    except ServoMismatchError:
        if not ignore_missing:
            raise
    found = bus.scan(expected=[s.id for s in servos])
    wrong = [s for s in servos if s.id in found and found[s.id] != s.model.number]
    if wrong:
        raise ServoMismatchError([f"servo {s.id} ({s.joint}) is model {found[s.id]}, the config says "
                                  f"{s.model.name} (model {s.model.number})" for s in wrong])
    missing = [s for s in servos if s.id not in found]
    if len(missing) == len(servos):
        raise ServoMismatchError(["no servo of the config answers"])
    for s in missing:
        warn(f"servo {s.id} ({s.joint}) does not answer; walking without it (--ignore-missing)")
    return [i for i, s in enumerate(servos) if s.id in found]


def play(
    request: PlayRequest,
    *,
    out: TextIO | None = None,
    err: TextIO | None = None,
    emulated=None,
    clock: Clock | None = None,
    on_frame: FrameHook | None = None,
    stop: StopControl | None = None,
    status: StatusLine | None = None,
) -> PlayResult:
    """Run one play; BipedErrors of the setup (config, moods, servo check) are raised, those of
    the walk come back in ``PlayResult.error`` after the summary was printed to ``out``."""
    from biped.backends import Backend, open_robot_bus
    from biped.bus import DynamixelBus
    from biped.servo.config import load_config
    from biped.servo.mapping import ServoMap

    out = out if out is not None else sys.stdout
    err = err if err is not None else sys.stderr

    def warn(text: str) -> None:
        print(f"biped play: warning: {text}", file=err)

    if request.telemetry is not None:
        parent = Path(request.telemetry).resolve().parent
        if not parent.is_dir() or not os.access(parent, os.W_OK):
            raise UsageError(f"cannot write {request.telemetry}: {parent} is not a writable directory",
                             key="--telemetry")
    config = load_config(request.config if request.config is not None else None)
    servomap = ServoMap(config)
    speed = resolve_speed(request.speed, config, request.interp, out)
    swalk, cycles = build_schedule(request, config.proportions, speed)
    for walk, label in zip(swalk.walks, swalk.labels):
        fit = fit_speed(walk, servomap)
        if fit.factor < speed:
            warn(f"{label} at speed {speed:.2f}: {fit.joint} would need "
                 f"{fit.peak_dps * speed:.0f} deg/s, above its limit of "
                 f"{fit.limit_dps:.0f} deg/s, and will lag (slowed to its limit); "
                 f"--speed {fit.playback:.2f} or less keeps it within")
    if clock is None:
        clock = VirtualClock(time.monotonic()) if request.fast else RealClock()
    if request.dry_run or emulated is not None:
        bus = open_robot_bus(config, Backend.EMULATED, chain=emulated, clock=clock,
                             wire_timing=request.wire_timing, hold=request.hold)
    else:
        bus = open_robot_bus(config, Backend.SERIAL, device=request.port, hold=request.hold)
    try:
        servos = list(config.servos)
        active = check_servos(bus, servos, ignore_missing=request.ignore_missing, warn=warn)
        if len(active) != len(servos):
            # a bus addressing only the servos present, on the same open port
            bus = DynamixelBus(bus.port, protocol=bus.protocol, baudrate=bus.baudrate,
                               servos=[servos[i] for i in active], hold=request.hold,
                               retries=bus.retries)
        bus.prepare()
        options = PlayOptions(
            rate_hz=request.rate_hz,
            cycles=cycles,
            duration_s=request.duration_s,
            hold=request.hold,
            read_every=request.read_every,
            telemetry=None if request.telemetry is None else Path(request.telemetry),
        )
        stop = stop or StopControl()
        player = Player(config, bus, servomap, swalk, options, clock, stop=stop,
                        status=status or StatusLine(err), on_frame=on_frame, active=active, log=err)
        with stop_signals(stop), realtime_priority(request.realtime and isinstance(clock, RealClock)):
            result = player.run()
    finally:
        bus.close()
    print(result.summary, file=out)
    if result.telemetry is not None:
        print(f"telemetry: {result.telemetry}", file=out)
    return result


__all__ = ["PlayRequest", "play", "build_schedule", "check_servos"]
