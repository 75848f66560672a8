"""One ``biped play`` from its request to its result: config, walks, bus, checks, player.

:func:`play` is what the command calls and what the tests call in-process (with their own
emulated servos, virtual clock and per-frame hook).  It reads as its steps: check the
request (once, :func:`check_request`: the walk, the robot and bus, the simulation, the
outputs), build the walks, open the bus, find the servos to drive, play, report.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, TextIO

import numpy as np

from biped import defaults, validate
from biped.errors import ServoMismatchError, UsageError
from biped.play.clock import Clock, RealClock, VirtualClock, realtime_priority
from biped.play.runner import FrameHook, PlayOptions, Player, PlayResult
from biped.play.schedule import Schedule, ScheduledWalk, parse_schedule, single_mood
from biped.play.status import StatusLine
from biped.play.stop import StopControl, stop_signals

__all__ = ["PlayRequest", "Play", "WalkPart", "RobotPart", "SimPart", "OutputsPart",
           "check_request", "play", "build_schedule", "check_servos"]

Warn = Callable[[str], None]


@dataclass(frozen=True)
class PlayRequest:
    """The options of ``biped play`` as given (see its ``--help``), with the same defaults;
    :func:`check_request` checks them once and groups them (:class:`Play`)."""

    mood: str | None = None
    schedule: str | None = None
    config: str | Path | None = None
    port: str | None = None
    dry_run: bool = False
    rate_hz: float = defaults.RATE_HZ
    cycles: float | None = None
    duration_s: float | None = None
    speed: defaults.Speed = defaults.SPEED  # a factor, or "auto": the robot's speed
    interp: str = "linear"
    telemetry: str | Path | None = None
    hold: bool = False
    fast: bool = False
    read_every: int = 1
    ignore_missing: bool = False
    wire_timing: bool = False  # dry run: bytes take their time on the wire
    realtime: bool = True  # SCHED_FIFO for the loop where permitted (not with --fast)
    sim: bool = False  # the simulated robot (MuJoCo) behind the emulated servos
    sim_report: str | Path | None = None  # --sim: the report as JSON
    video: str | Path | None = None  # --sim: a video from the side (.mp4 or .gif)
    viewer: bool = False  # --sim: MuJoCo's interactive viewer
    floor_friction: float = 1.0  # --sim: the floor's sliding friction
    torso_mass_scale: float = 1.0  # --sim: the torso's mass and inertia, scaled
    world: str | None = None  # --sim: KEY=VALUE,... (biped.sim.worlds.WorldOptions)
    gait: defaults.Gait | str = defaults.GAIT  # the balanced robot walk, or the paper's
    turn_deg: float | None = None  # --turn: degrees per cycle (+ left) for every entry
    stride: float | None = None  # --stride: 0 to 1 of each mood's stride
    balance: str | None = None  # "on", "off"; None: on when the config has an IMU
    pushes: tuple[str, ...] = ()  # --sim: T:FX:FY each (biped.sim.worlds.parse_push)


@dataclass(frozen=True)
class WalkPart:
    """The walk: its schedule, how long (``cycles``: the request's, else the schedule's
    total without a duration; None: until stopped), how fast, which gait, its steering."""

    schedule: Schedule
    cycles: float | None
    asked_cycles: float | None  # --cycles as given
    duration_s: float | None
    rate_hz: float
    speed: defaults.Speed
    gait: defaults.Gait
    interp: str
    turn_deg: float | None
    stride: float | None

    @property
    def robot(self) -> bool:
        """The robot gait (balanced, planned on the config's body), not the paper's walk."""
        return self.gait is defaults.Gait.ROBOT


@dataclass(frozen=True)
class RobotPart:
    """The robot and its bus: the config, which robot (a serial device, the emulated one of
    a dry run, the simulated one), how the bus is driven, and the balance."""

    config: str | Path | None
    port: str | None
    dry_run: bool
    sim: bool
    fast: bool
    hold: bool
    read_every: int
    ignore_missing: bool
    wire_timing: bool
    realtime: bool
    balance: str | None


@dataclass(frozen=True)
class SimPart:
    """The simulated robot (``--sim``): its world and pushes, parsed, and the viewer."""

    world: Any  # biped.sim.worlds.WorldOptions
    pushes: tuple
    viewer: bool


@dataclass(frozen=True)
class OutputsPart:
    """What the play writes besides its lines: telemetry, the sim's report, a video."""

    telemetry: Path | None
    sim_report: str | Path | None
    video: str | Path | None


@dataclass(frozen=True)
class Play:
    """A :class:`PlayRequest` checked, once (:func:`check_request`), in its four parts;
    ``sim`` is None without ``--sim``."""

    walk: WalkPart
    robot: RobotPart
    sim: SimPart | None
    outputs: OutputsPart


def walk_part(request: PlayRequest, schedule: Schedule, cycles: float | None) -> WalkPart:
    """The request's walk options with its schedule and cycles, grouped (not checked)."""
    return WalkPart(schedule=schedule, cycles=cycles, asked_cycles=request.cycles,
                    duration_s=request.duration_s, rate_hz=request.rate_hz,
                    speed=request.speed, gait=defaults.Gait(request.gait),
                    interp=request.interp, turn_deg=request.turn_deg, stride=request.stride)


def robot_part(request: PlayRequest) -> RobotPart:
    """The request's robot and bus options, grouped (not checked)."""
    return RobotPart(config=request.config, port=request.port, dry_run=request.dry_run,
                     sim=request.sim, fast=request.fast, hold=request.hold,
                     read_every=request.read_every, ignore_missing=request.ignore_missing,
                     wire_timing=request.wire_timing, realtime=request.realtime,
                     balance=request.balance)


def check_request(request: PlayRequest, *, emulated: bool = False) -> Play:
    """The request checked in one place, once, before anything is built or opened: its
    numbers (:mod:`biped.validate`), ``fast`` only on the emulated or simulated robot,
    the options of the other gait or of ``--sim`` refused without it, the simulation's
    world and pushes, the steering, the balance, the files it writes, the schedule, and an
    end with ``fast``.  Each refusal is one line naming the option (UsageError, exit 2)."""
    validate.positive(request.rate_hz, "--rate", at_most=defaults.MAX_RATE_HZ)
    gait = defaults.Gait(request.gait)
    if gait is defaults.Gait.ROBOT:
        check_stop_notice(request.rate_hz)
    if request.cycles is not None:
        validate.positive(request.cycles, "--cycles")
    if request.duration_s is not None:
        validate.positive(request.duration_s, "--duration")
    validate.speed(request.speed)
    validate.whole(request.read_every, "--read-every")
    if request.fast and not (request.dry_run or request.sim or emulated):
        raise UsageError("drops the waiting between frames and is only allowed on the emulated "
                         "or simulated robot; valid: --fast with --dry-run or --sim", key="--fast")
    if gait is defaults.Gait.ROBOT and request.interp != "linear":
        raise UsageError("shapes the paper's walk between keyframes; the robot gait plans "
                         "curves of its own; valid: --interp with --gait paper", key="--interp")
    sim = check_sim_options(request)
    parsed = check_steering(request, gait)
    check_balance(request, gait)
    if request.telemetry is not None:
        from biped.files.atomic import check_writable

        check_writable(request.telemetry, key="--telemetry", probe=True)
    schedule, cycles = request_schedule(request, parsed)
    if request.fast and cycles is None and request.duration_s is None:
        raise UsageError("with --fast the walk needs an end (nothing waits, so it would run "
                         "at full speed until killed): give --cycles N or --duration S, or a "
                         "count to the schedule's last entry", key="--fast")
    walk = walk_part(request, schedule, cycles)
    telemetry = None if request.telemetry is None else Path(request.telemetry)
    outputs = OutputsPart(telemetry=telemetry, sim_report=request.sim_report,
                          video=request.video)
    return Play(walk=walk, robot=robot_part(request), sim=sim, outputs=outputs)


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
    on_walk: Callable[[object], None] | None = None,
) -> PlayResult:
    """Run one play; BipedErrors of the setup (request, config, moods, servo check) are
    raised, those of the walk come back in ``PlayResult.error`` after the summary was
    printed to ``out``.  ``emulated``: an :class:`biped.emulator.EmulatedChain` to play on.
    ``on_walk``: given the built walk before the bus opens (``biped drive`` steers it)."""
    from biped.servo.config import load_config
    from biped.servo.mapping import ServoMap

    out = out if out is not None else sys.stdout
    err = err if err is not None else sys.stderr

    def warn(text: str) -> None:
        print(f"biped play: warning: {text}", file=err)

    asked = check_request(request, emulated=emulated is not None)
    walk, robot = asked.walk, asked.robot
    # the config, the moods, the port and the servos are checked before the walk is built:
    # the robot gait's first derivation on a fresh install takes about a minute
    config = load_config(robot.config)
    servomap = ServoMap(config)
    legs = robot_leg_joints(config) if walk.robot else ()
    check_moods(walk.schedule)
    own_clock = clock is None  # a caller's clock (tests, benchmarks) waits as it was made to
    clock = clock if clock is not None else (
        VirtualClock(time.monotonic()) if robot.fast else RealClock())
    sim = (open_sim(asked.sim, asked.outputs, config, clock, wire_timing=robot.wire_timing)
           if asked.sim is not None and emulated is None else None)
    if sim is not None:
        print(f"sim: {sim.describe()}", file=out)
    bus = open_play_bus(robot, config, clock, emulated if sim is None else sim.chain)
    try:
        bus, active = check_servos(bus, list(config.servos), ignore_missing=robot.ignore_missing,
                                   warn=warn, note=lambda text: print(text, file=out),
                                   needed=legs)
        if walk.robot:
            swalk = build_robot_walk(walk, config, out, fast=robot.fast)
        else:
            speed = resolve_speed(walk.speed, config, walk.interp, out)
            swalk = build_walks(walk, config.proportions, speed)
            if robot.fast:
                check_fast_walk(walk, swalk.longest_walk_s(walk.cycles, walk.duration_s))
            warn_lagging_joints(swalk, servomap, speed, warn)
        if walk.robot:
            attach_balance(robot, swalk, config, bus)
        if on_walk is not None:
            on_walk(swalk)
        bus.prepare()
        player = Player(bus, servomap, swalk, play_options(asked), clock,
                        stop=stop or StopControl(), status=status or StatusLine(err),
                        on_frame=sim_hook(sim, on_frame, asked), active=active, log=err)
        with stop_signals(player.stop), realtime_priority(
                wants_realtime(robot, clock, bus, emulated=emulated is not None)) as granted:
            if own_clock and isinstance(clock, RealClock):
                clock.yielding = not granted  # a real-time spin is alone; else it yields
            result = player.run()
        if sim is not None:
            result.sim_report, result.sim_measures = simulation_report(sim, result, swalk,
                                                                       walk.rate_hz)
            balance_report(result, swalk, sim)
            fell(result)
    finally:
        bus.close()
        video = sim.close() if sim is not None else None
    print(result.summary, file=out)
    if result.telemetry is not None:
        print(f"telemetry: {result.telemetry}", file=out)
    if result.sim_report is not None:
        for line in result.sim_report.lines():
            print(line, file=out)
        if result.sim_measures is not None and not result.sim_report.fell:
            print(result.sim_measures.line(), file=out)  # a falling robot's gait is no gait
        if asked.outputs.sim_report is not None:
            path = result.sim_report.write_json(asked.outputs.sim_report)
            print(f"sim report: {path}", file=out)
    if video is not None:
        print(f"video: {video}", file=out)
    elif sim is not None and sim.video_failure is not None and not sim.video_said:
        # at the end (a GIF's writing)
        warn(video_stopped(asked.outputs.video, *sim.video_failure))
    return result


# --- the steps ----------------------------------------------------------------------------


def request_schedule(request: PlayRequest, parsed: Schedule | None = None
                     ) -> tuple[Schedule, float | None]:
    """The schedule (``--schedule``, else the one ``--mood``; ``parsed``: ``--schedule``
    already parsed) and the cycles to walk: the request's, else the schedule's total when
    it has one and no duration is given (None: until stopped)."""
    if request.schedule is not None:
        sched = parsed if parsed is not None else parse_schedule(request.schedule)
    else:
        sched = single_mood(request.mood or "normal")
    cycles = request.cycles
    if cycles is None and request.duration_s is None:
        cycles = sched.total_cycles
    return sched, cycles


def check_stop_notice(rate_hz: float) -> None:
    """The robot gait's stop leaves the plan as it was for its notice after the frame it is
    asked at; the player has sampled further than that at rates below about 6.7 Hz (one
    frame is longer than the notice), so those are refused."""
    from biped.gait.track import STOP_NOTICE_S
    from biped.play.frames import LOOKAHEAD_S, sampled_ahead_s

    ahead = max(sampled_ahead_s(rate_hz, LOOKAHEAD_S), sampled_ahead_s(rate_hz, 0.0))
    if ahead >= STOP_NOTICE_S:
        raise UsageError(f"{rate_hz:g} Hz: the player samples the walk {ahead:.3f} s ahead "
                         f"at this rate, and a stop of the robot gait changes its plan from "
                         f"{STOP_NOTICE_S:g} s after it is asked; valid: more than "
                         f"{1 / STOP_NOTICE_S:.3g} Hz with the robot gait (or --gait paper)",
                         key="--rate")


def check_steering(request: PlayRequest, gait: defaults.Gait) -> Schedule | None:
    """``--turn`` a number within the most a cycle turns, ``--stride`` 0 to 1, both (and a
    schedule's @TURN / *STRIDE) only with the robot gait; returns ``--schedule`` where it
    parsed it (the paper's walk: to see if it steers)."""
    from biped.gait.steer import MAX_TURN_DEG

    if request.turn_deg is not None:
        t = request.turn_deg
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not abs(t) <= MAX_TURN_DEG:
            raise UsageError(f"{t!r} deg a cycle; valid: -{MAX_TURN_DEG:g} to {MAX_TURN_DEG:g} "
                             "(+ to the left)", key="--turn")
    if request.stride is not None:
        s = request.stride
        if isinstance(s, bool) or not isinstance(s, (int, float)) or not 0.0 <= s <= 1.0:
            raise UsageError(f"{s!r}; valid: 0 to 1 of the mood's stride (0 marks time)",
                             key="--stride")
    if gait is defaults.Gait.ROBOT:
        return None
    parsed = parse_schedule(request.schedule) if request.schedule is not None else None
    steered = parsed is not None and any(e.steered for e in parsed.entries)
    for given, key in ((request.turn_deg is not None, "--turn"),
                       (request.stride is not None, "--stride"), (steered, "--schedule")):
        if given:
            raise UsageError("steers the robot gait (its footsteps turn and shorten); the "
                             "paper's walk goes straight; valid: with --gait robot", key=key)
    return parsed


def check_sim_options(request: PlayRequest) -> SimPart | None:
    """``--sim-report``, ``--video``, ``--viewer`` and the changed physics only with
    ``--sim``; MuJoCo installed; the files writable, the video's GL working, before
    anything is built.  The simulation's part of the request (None without ``--sim``)."""
    asked = [(request.sim_report is not None, "--sim-report"), (request.video is not None,
             "--video"), (request.viewer, "--viewer"), (request.floor_friction != 1.0,
             "--floor-friction"), (request.torso_mass_scale != 1.0, "--torso-mass"),
             (request.world is not None, "--world"), (bool(request.pushes), "--push")]
    if not request.sim:
        for given, key in asked:
            if given:
                raise UsageError("is about the simulated robot; valid: with --sim", key=key)
        return None
    # the input first, in the same words with or without the extra; then MuJoCo
    validate.positive(request.floor_friction, "--floor-friction")
    validate.positive(request.torso_mass_scale, "--torso-mass")
    part = SimPart(world=sim_world(request), pushes=tuple(sim_pushes(request)),
                   viewer=request.viewer)
    from biped.sim import require_mujoco

    require_mujoco()
    from biped.files.atomic import check_writable

    if request.sim_report is not None:
        check_writable(request.sim_report, key="--sim-report", probe=True)
    if request.video is not None:
        from biped.sim.video import offscreen_gl

        check_writable(request.video, key="--video", probe=True)
        if Path(request.video).suffix.lower() not in (".mp4", ".gif"):
            raise UsageError(f"{request.video}: valid: a .mp4 or .gif file", key="--video")
        offscreen_gl()  # one line naming what is missing where no off-screen GL works
    return part


def build_walks(walk: WalkPart, proportions, speed: float) -> ScheduledWalk:
    """The schedule's walks (the paper's) for ``proportions``, played at ``speed``."""
    from biped.synthesis.mood import load_mood
    from biped.synthesis.walk import build_walk

    entries = walk.schedule.entries
    walks = [build_walk(load_mood(e.spec), proportions, interp=walk.interp) for e in entries]
    return ScheduledWalk(walks, [e.cycles for e in entries], speed=speed,
                         labels=[e.spec for e in entries])


def build_robot_walk(walk: WalkPart, config, out: TextIO, *, fast: bool = False):
    """The schedule as the robot gait of ``config``'s body
    (:func:`biped.play.robot_walk.build_robot_walk`).  The last entry is open (until
    stopped) when the request ends the walk itself (``--cycles`` over a schedule,
    ``--duration``), or walks ``--cycles`` whole cycles for a single mood; with ``fast``
    its walking time is bounded before the track is planned."""
    from biped.play.robot_walk import build_robot_walk as robot_walk

    schedule, cycles = walk.schedule, walk.cycles
    entries = [(e.spec, e.cycles) for e in schedule.entries]
    single = len(entries) == 1
    if walk.duration_s is not None or (walk.asked_cycles is not None and not single):
        entries[-1] = (entries[-1][0], None)
    elif walk.asked_cycles is not None:
        entries[-1] = (entries[-1][0], walk.asked_cycles)
    # --turn is per cycle; an entry's own @TURN is over its cycles (per cycle without a count)
    from biped.play.robot_walk import whole_cycles

    def turn(e, walked: int | None) -> float | None:
        if e.turn_deg is not None:
            return e.turn_deg
        if walk.turn_deg is None:
            return None
        return walk.turn_deg * (1 if walked is None else walked)

    counts = whole_cycles(entries)[0]
    entries = [(spec, n, turn(e, c), e.stride if e.stride is not None else walk.stride)
               for (spec, n), e, c in zip(entries, schedule.entries, counts)]

    def bound(params) -> None:  # with --fast, bounded before the track is planned
        slowest = max(p.period_s for p in params)
        walking_s = (float(walk.duration_s) if walk.duration_s is not None
                     else (cycles or 0.0) * slowest) + 2 * slowest  # and its start and stop
        check_fast_walk(walk, walking_s)

    played = robot_walk(config, entries, speed=walk.speed, check=bound if fast else None,
                        say=lambda line: print(line, file=out, flush=True),
                        key="--turn" if walk.turn_deg is not None and not any(
                            e.turn_deg is not None for e in schedule.entries) else "--schedule")
    print(f"gait: the robot's own, balanced ({played.factors})", file=out)
    for note in played.notes:
        print(f"gait: {note}", file=out)
    for note in played.limit_notes:
        print(f"gait: moved into the limits: {note}", file=out)
    return played


def build_schedule(request: PlayRequest, proportions,
                   speed: float | None = None) -> tuple[ScheduledWalk, float | None]:
    """The scheduled walk and the number of cycles to walk (None: until stopped); ``speed``
    (default ``request.speed``, a factor) is the playback speed factor."""
    walk = walk_part(request, *request_schedule(request))
    return build_walks(walk, proportions,
                       float(request.speed if speed is None else speed)), walk.cycles


def check_fast_walk(walk: WalkPart, walking_s: float) -> None:
    """With ``fast``, at most :data:`biped.defaults.FAST_MAX_WALK_S` of walking time
    (``walking_s``: the most the walk can take; known once its walks are built)."""
    limit = defaults.FAST_MAX_WALK_S
    if walk.duration_s is not None:
        key, asked = "--duration", f"{float(walk.duration_s):g} s of walking"
    else:
        assert walk.cycles is not None  # check_request refused a fast walk without an end
        key = "--cycles" if walk.asked_cycles is not None else "--schedule"
        asked = f"{walk.cycles:g} cycles are up to {walking_s:.3g} s of walking"
    if walking_s > limit:
        raise UsageError(f"{asked}; with --fast a walk is at most {limit:g} s ({limit / 60:g} "
                         f"min, {limit * walk.rate_hz:,.0f} frames at {walk.rate_hz:g} Hz): "
                         "ask for less, or play it in real time without --fast", key=key)


def resolve_speed(speed: defaults.Speed, config, interp: str, out: TextIO) -> float:
    """A speed factor as given, or for "auto" the robot's speed (:func:`robot_speed`)."""
    from biped.gait.tempo import robot_speed

    if speed != defaults.AUTO:
        return float(speed)
    fit = robot_speed(config, interp=interp)
    if fit.playback < 1:
        print(f"speed {fit.playback:.2f} (auto): the walks are slowed to what the servos can "
              f"do; at speed 1 {fit.joint} would need {fit.peak_dps:.0f} deg/s, its limit is "
              f"{fit.limit_dps:.0f} deg/s", file=out)
    return fit.playback


def warn_lagging_joints(swalk: ScheduledWalk, servomap, speed: float, warn: Warn) -> None:
    """A warning for each walk in which a joint would lag behind at ``speed``."""
    from biped.gait.tempo import fit_speed

    for walk, label in zip(swalk.walks, swalk.labels):
        fit = fit_speed(walk, servomap)
        if fit.factor < speed:
            warn(f"{label} at speed {speed:.2f}: {fit.joint} would need "
                 f"{fit.peak_dps * speed:.0f} deg/s, above its limit of "
                 f"{fit.limit_dps:.0f} deg/s, and will lag (slowed to its limit); "
                 f"--speed {fit.playback:.2f} or less keeps it within")


def wants_realtime(robot: RobotPart, clock: Clock, bus, *, emulated: bool) -> bool:
    """Whether to ask for real-time priority: on the real clock, unless ``--no-realtime``,
    toward a serial adapter only.  The emulated or simulated robot (``--dry-run``, ``--sim``)
    runs in this process and a pseudo-terminal's (``biped virtual-bus``) on this machine:
    a ``SCHED_FIFO`` player would only take the processor from it and from the rest."""
    from biped.bus.port import is_pseudo_terminal

    if not robot.realtime or not isinstance(clock, RealClock):
        return False
    if emulated or robot.dry_run or robot.sim:
        return False
    return not is_pseudo_terminal(bus.port_name)


def open_play_bus(robot: RobotPart, config, clock: Clock, emulated=None):
    """The bus the request asks for: the emulated robot (``--dry-run``, or ``emulated``
    given) on ``clock``, else the serial device (``--port``, ``$BIPED_PORT``, the config's)."""
    from biped.backends import Backend, backend_for, open_robot_bus

    backend = Backend.EMULATED if emulated is not None else backend_for(dry_run=robot.dry_run,
                                                                        sim=robot.sim)
    if backend in (Backend.EMULATED, Backend.SIM):
        return open_robot_bus(config, backend, chain=emulated, clock=clock,
                              wire_timing=robot.wire_timing, hold=robot.hold)
    return open_robot_bus(config, backend, device=robot.port, hold=robot.hold)


def sim_world(request: PlayRequest):
    """The simulated world the request asks for: ``--world`` over ``--floor-friction`` and
    ``--torso-mass`` (one key given both ways is refused)."""
    from biped.sim.worlds import WorldOptions

    base = WorldOptions(friction=request.floor_friction, torso_mass=request.torso_mass_scale)
    if request.world is None:
        return base
    world = WorldOptions.parse(request.world, base)
    for key, flag, given in (("friction", "--floor-friction", request.floor_friction != 1.0),
                             ("torso_mass", "--torso-mass", request.torso_mass_scale != 1.0)):
        if given and f"{key}=" in request.world.replace(" ", ""):
            raise UsageError(f"{key} is given by {flag} too; valid: one of the two",
                             key="--world")
    return world


def sim_pushes(request: PlayRequest) -> list:
    """The pushes of ``--push`` (each T:FX:FY), in the order given."""
    from biped.sim.worlds import parse_push

    return [parse_push(p) for p in request.pushes]


def check_balance(request: PlayRequest, gait: defaults.Gait) -> None:
    """``--balance`` is on or off, and about the robot gait."""
    if request.balance is None:
        return
    if request.balance not in ("on", "off"):
        raise UsageError(f"{request.balance!r}; valid: on, off", key="--balance")
    if request.balance == "on" and gait is not defaults.Gait.ROBOT:
        raise UsageError("corrects the robot gait's legs from the IMU; the paper's walk has "
                         "no balance to keep; valid: --balance on with --gait robot",
                         key="--balance")


def attach_balance(robot: RobotPart, walk, config, bus) -> None:
    """With an IMU on the bus the walk watches for a fall, and (``--balance on``, the
    default) corrects its legs; ``--balance on`` without an IMU is refused."""
    from biped.play.balance import Balance, BalanceGains

    if getattr(bus, "imu", None) is None:
        if robot.balance == "on":
            where = "" if config.path is None else f"{config.path}: "
            raise UsageError(f"needs the robot's IMU, and {where}the config has none (its key "
                             "imu:) or it does not answer; valid: --balance off",
                             key="--balance")
        return
    track = walk.track
    com_z = float(track.sample(np.zeros(1)).com[0, 2])
    # the emulated board of a dry run stands still whatever the walk does: correcting
    # against it would steer the rehearsal away from the plan (tired's 16 deg lean read as
    # a fall forward), so there the default is off
    rehearsal = robot.dry_run and not robot.sim
    on = robot.balance == "on" or (robot.balance is None and not rehearsal)
    walk.attach_balance(Balance.for_config(config, enabled=on,
                                           gains=BalanceGains(com_height_m=com_z)))


def balance_report(result: PlayResult, walk, sim) -> None:
    """The sim report's ``fall_detected_s`` (the IMU's, seconds into the walk) and its
    ``pushes``, each with whether the robot stayed up after it."""
    from biped.errors import FallError

    report = result.sim_report
    if isinstance(result.error, FallError) and getattr(walk, "balance", None) is not None \
            and walk.balance.detector.detected_t is not None:
        report = dataclasses.replace(report, fall_detected_s=result.error.fell_at_s)
    st = result.stats
    start = None if st.first_walk_due is None else sim.sim_time(st.first_walk_due)
    down = [t for t in (report.fell_at_s if report.fell else None,
                        report.fall_detected_s) if t is not None]
    fell_at = min(down) if down else None
    ats = [None if t0 is None or start is None else t0 - start
           for t0 in (sim.push_starts or [None] * len(sim.pushes))]
    pushes = []
    for i, (p, at) in enumerate(zip(sim.pushes, ats)):
        applied = at is not None and at <= report.duration_s
        later = [a for a in ats[i + 1:] if a is not None]
        until = min(later) if later else float("inf")  # the next push's: its own outcome
        pushes.append({"t_s": p.t_s, "fx_n": p.fx, "fy_n": p.fy, "duration_s": p.duration_s,
                       "applied": applied,
                       "survived": applied and (fell_at is None or fell_at >= until)})
    result.sim_report = dataclasses.replace(report, pushes=pushes)


def open_sim(part: SimPart, outputs: OutputsPart, config, clock: Clock, *,
             wire_timing: bool):
    """The simulated robot of ``config`` standing on its floor in the rest pose, on
    ``clock``, with the video attached if one is asked for."""
    from biped.sim.robot import SimRobot

    sim = SimRobot.from_config(config, clock=clock, world=part.world, wire_timing=wire_timing)
    sim.pushes = list(part.pushes)
    if outputs.video is not None:
        from biped.sim.video import video_settings

        fps, width, height = video_settings(outputs.video)
        sim.attach_video(outputs.video, fps, width=width, height=height)
    return sim


def fell(result: PlayResult) -> None:
    """A simulated robot that fell ends the play with exit 6 (:class:`FallError`), unless
    the walk already ended in an error of its own (which is what the user must see first)."""
    from biped.errors import FallError

    report = result.sim_report
    if report is None or not report.fell or result.error is not None:
        return
    at = report.fell_at_s
    when = ("during the ramp to the walk's first frame" if at is not None and at < 0
            else f"{at:.2f} s into the {report.duration_s:.2f} s walk" if at is not None
            else "during the walk")
    result.error = FallError(f"the simulated robot fell {when} (see the sim: lines above)",
                             fell_at_s=at)
    # the summary's first line says how the walk ended: the fall is part of it
    first = f"ending: {result.ending}"
    if result.summary.startswith(first):
        result.summary = f"{first}; the robot fell {when}" + result.summary[len(first):]
    result.exit_code = FallError.exit_code


def sim_hook(sim, on_frame: FrameHook | None, asked: Play) -> FrameHook | None:
    """The per-frame hook: the caller's; with ``--video``, a recording that stopped said at
    once (as a warning above the status line); with ``--viewer`` the viewer brought up to
    date (at most 60 times a second of wall time)."""
    viewing = asked.sim is not None and asked.sim.viewer
    if sim is None or not (viewing or asked.outputs.video is not None or sim.pushes):
        return on_frame
    viewer = None
    if viewing:
        from biped.sim.video import open_viewer

        viewer = open_viewer(sim.world)
    last = [0.0]
    video = sim.video

    def hook(player, stage: str, index: int) -> None:
        if sim.pushes and not sim.push_starts and player.stats.first_walk_due is not None:
            sim.schedule_pushes(sim.pushes, player.stats.first_walk_due)
        if video is not None and video.failure is not None and not sim.video_said:
            sim.video_said = True
            player._warn(video_stopped(asked.outputs.video, video.failure, video.failed_at_s))
        if viewer is not None:
            now = time.monotonic()
            if now - last[0] >= 1.0 / 60.0 and viewer.is_running():
                last[0] = now
                viewer.sync()
        if on_frame is not None:
            on_frame(player, stage, index)

    return hook


def video_stopped(path, why: str, at: float | None) -> str:
    """The warning for a video whose recording stopped before its end."""
    when = "" if at is None else f" at {at:.1f} s"
    return (f"--video {path}: the recording stopped{when} ({why}); no video is written, the "
            "walk goes on")


def simulation_report(sim, result: PlayResult, swalk, rate_hz: float):
    """The simulation's report of the walking stage (from the first walking frame's
    deadline to one frame after the last's; the plan's distance for the cycles walked) and
    its measures of the walk."""
    st = result.stats
    if st.first_walk_due is None:  # never walked (a fault in the ramp in): the ramp's end
        start = end = sim.now
    else:
        start, end = st.first_walk_due, st.last_walk_due + 1.0 / rate_hz
    planned = swalk.planned_advance_m(cycles=st.cycles, walking_s=end - start)
    steady = swalk.steady_s() if hasattr(swalk, "steady_s") else (0.0, end - start)
    steady = (start + steady[0], min(end, start + steady[1]))
    report = sim.report(start, end, planned_m=planned, clamped_frames=st.clamped_frames,
                        steady=steady)
    return report, sim.monitor.measures(sim.sim_time(start), sim.sim_time(end))


def robot_leg_joints(config) -> tuple[str, ...]:
    """The joints of the robot gait's legs on ``config``'s body (the gait balances the body
    on them: none may be missing); UsageError where the config has no body."""
    from biped.gait import load_body
    from biped.play.robot_walk import require_body

    require_body(config)
    body = load_body(config.body)
    return tuple(body.joint_names[j] for leg in body.legs.values() for j in leg.joints)


def check_moods(schedule: Schedule) -> None:
    """Every mood of the schedule loads (its file, its keys): a bad one is refused before the
    port is opened and the walk is planned."""
    from biped.synthesis.mood import load_mood

    for entry in schedule.entries:
        load_mood(entry.spec)


def check_servos(bus, servos, *, ignore_missing: bool, warn: Warn, note: Warn | None = None,
                 needed=()):
    """The bus to drive and the indexes (into ``servos``) of the servos it drives.  With an
    OpenCR in the config the servos' power is switched on first (said through ``note``).
    Devices on ids the config does not name are warned about; refuses on any other
    difference, or, with ``ignore_missing``, only on devices of the wrong model and on
    missing servos of the joints in ``needed`` (the robot gait's legs) (then the bus
    returned addresses only the servos that answer, and has no IMU if it is missing)."""
    from biped.bus.scanning import device_text

    said = bus.power_servos()
    if said is not None and note is not None:
        note(said)
    try:
        for text in bus.check(servos):
            warn(text)
        return bus, list(range(len(servos)))
    except ServoMismatchError:
        if not ignore_missing:
            raise
    imu = bus.imu
    expected = [s.id for s in servos] + ([imu.id] if imu is not None else [])
    found = bus.scan(expected=expected)
    wrong = [f"servo {s.id} ({s.joint}) is model {found[s.id]}, the config says "
             f"{s.model.name} (model {s.model.number})"
             for s in servos if s.id in found and found[s.id] != s.model.number]
    if imu is not None and imu.id in found and found[imu.id] != imu.model.number:
        wrong.append(f"imu {imu.id} is model {found[imu.id]}, the config says "
                     f"{imu.model.name} (model {imu.model.number})")
    if wrong:
        raise ServoMismatchError(wrong)
    missing = [s for s in servos if s.id not in found]
    if len(missing) == len(servos):
        raise ServoMismatchError(["no servo of the config answers"])
    legs = [s for s in missing if s.joint in needed]
    if legs:
        raise ServoMismatchError([
            f"servo {s.id} ({s.joint}) does not answer" for s in legs] + [
            "the robot gait balances the robot on every leg joint: walking without "
            f"{'it' if len(legs) == 1 else 'them'} would make it fall, so --ignore-missing "
            "leaves out arm and head servos only; connect it, or play the paper's walk on a "
            "robot on a stand (--gait paper)"])
    for s in missing:
        warn(f"servo {s.id} ({s.joint}) does not answer; walking without it (--ignore-missing)")
    if imu is not None and imu.id not in found:
        warn(f"imu {imu.id} ({imu.model.name}) does not answer; walking without it "
             "(--ignore-missing)")
        bus.imu = None
    for sid in sorted(set(found) - set(expected)):
        warn(f"device {sid} ({device_text(found[sid])}) answers but is not in the config; "
             "left alone")
    active = [i for i, s in enumerate(servos) if s.id in found]
    if len(active) == len(servos):
        return bus, active
    return bus.subset(servos[i].id for i in active), active


def play_options(asked: Play) -> PlayOptions:
    return PlayOptions(
        rate_hz=asked.walk.rate_hz,
        cycles=asked.walk.cycles,
        duration_s=asked.walk.duration_s,
        hold=asked.robot.hold,
        read_every=asked.robot.read_every,
        telemetry=asked.outputs.telemetry,
    )
