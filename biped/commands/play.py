"""``biped play``: walk the robot (or its emulation) in a mood, or a schedule of moods."""

from __future__ import annotations

import argparse
import sys

from biped import defaults, validate
from biped.commands._robot import add_robot_arguments

NAME = "play"
HELP = "walk the robot in a mood (or a schedule of moods), streamed to the servos at frame rate"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    what = parser.add_mutually_exclusive_group(required=True)
    what.add_argument("--mood", metavar="NAME", help="a mood: a name, a blend (tired:0.5) or a mood file")
    what.add_argument("--schedule", metavar="LIST",
                      help="moods in turn, e.g. normal=2,tired:0.5=3,bored (=N: cycles; crossfade "
                           "over one cycle at each change; the last may go on until the end)")
    add_robot_arguments(parser, dry_run_help="play on the emulated robot built from the config "
                                             "(real time)",
                        sim_help="play on the simulated robot: the same emulated servos, moved "
                                 "by a physics model of the config's body (MuJoCo, extra sim); "
                                 "says at the end whether it stayed up and how far it walked")
    parser.add_argument("--rate", metavar="HZ", type=float, default=defaults.RATE_HZ,
                        help=f"frames per second (default {defaults.RATE_HZ:g}: an 8 ms cycle; "
                             f"at most {defaults.MAX_RATE_HZ:g})")
    howlong = parser.add_mutually_exclusive_group()
    howlong.add_argument("--cycles", metavar="N", type=float,
                         help="walk N cycles (default: the schedule's total, else until stopped)")
    howlong.add_argument("--duration", metavar="S", type=float,
                         help="walk S seconds, then on to the end of the step")
    parser.add_argument("--speed", metavar="FACTOR", default=defaults.SPEED,
                        help="scale the walk's tempo: 2 walks each cycle in half the time "
                             f"(at most {defaults.MAX_SPEED:g}); auto (default): as fast as the "
                             "servos' speed limits let every shipped mood walk without a joint "
                             "lagging")
    steer = parser.add_argument_group("steering (the robot gait)")
    steer.add_argument("--turn", metavar="DEG", type=float, default=None,
                       help="turn DEG degrees every cycle, + to the left (at most 30; the start "
                            "and the stop count as cycles: --cycles 4 --turn 22.5 turns 90); a "
                            "schedule entry's own: MOOD=CYCLES@TURN, TURN in all over its cycles")
    steer.add_argument("--stride", metavar="SCALE", type=float, default=None,
                       help="step SCALE (0 to 1) of the mood's stride; 0 marks time on the spot "
                            "with the mood's cadence and posture (an entry's own: MOOD*SCALE)")
    parser.add_argument("--gait", choices=[g.value for g in defaults.Gait],
                        default=defaults.GAIT.value,
                        help="robot: the walk planned to balance the config's body (flat "
                             "soles, double support, the zero-moment point kept inside the "
                             "feet); paper: exactly the paper's walk, for a robot on a stand "
                             f"(default {defaults.GAIT.value})")
    parser.add_argument("--interp", choices=("linear", "smooth"), default="linear",
                        help="the paper's walk between its keyframes: linear (default, as in the "
                             "paper) or smooth (shape-preserving periodic cubic); only with "
                             "--gait paper: the robot gait plans curves of its own")
    parser.add_argument("--telemetry", metavar="FILE.csv",
                        help="write one CSV row per frame: commanded and present positions, lateness, errors")
    parser.add_argument("--hold", action="store_true", help="leave torque on at the end")
    parser.add_argument("--fast", action="store_true",
                        help="with --dry-run or --sim: no waiting, the emulated (or simulated) "
                             "robot runs on virtual time (the walk needs an end, of at most "
                             f"{defaults.FAST_MAX_WALK_S:g} s)")
    sim = parser.add_argument_group("the simulated robot (with --sim)")
    sim.add_argument("--sim-report", metavar="FILE.json",
                     help="write the simulation's report: fell, fell_at_s, upright_s, duration_s, "
                          "forward_m, lateral_m, yaw_deg, max_tilt_deg, planned_m, clamped_frames, "
                          "and the steady walk: speed_mps, cadence_spm, stride_m, swing_height_m, "
                          "lean_deg, torque_limited_pct, torque (per joint)")
    sim.add_argument("--video", metavar="FILE.mp4|FILE.gif",
                     help="record the robot from the side (off-screen rendering: EGL or "
                          "OSMesa): .mp4 (recommended: 30 fps, 640x480) or .gif (10 fps, "
                          "320x240; a GIF stores every frame whole, several MB for a short "
                          "walk)")
    sim.add_argument("--viewer", action="store_true",
                     help="watch in MuJoCo's interactive viewer (needs a display)")
    sim.add_argument("--floor-friction", metavar="MU", type=float, default=1.0,
                     help="the floor's sliding friction (default 1.0)")
    sim.add_argument("--torso-mass", metavar="SCALE", type=float, default=1.0,
                     help="scale the torso's mass and inertia (default 1.0)")
    sim.add_argument("--push", metavar="T:FX:FY", action="append", default=[],
                     help="push the torso with FX, FY newtons (x forward, y left) for 0.1 s, "
                          "T s after the walk's first frame (repeatable)")
    sim.add_argument("--world", metavar="KEY=VALUE[,...]",
                     help="the world to walk in: friction, torso_mass (scale), slope_deg (+ "
                          "uphill), kp_scale (servo stiffness), latency_ms (command to servo); "
                          "e.g. slope_deg=-3,latency_ms=8 (default: the nominal world)")
    parser.add_argument("--balance", choices=("on", "off"), default=None,
                        help="correct the robot gait's legs and heading from the IMU "
                             "(default: on when "
                             "the config has an IMU, off with --dry-run, whose emulated IMU "
                             "stands still); a fall told by the IMU ends the walk limp either "
                             "way (exit 6)")
    parser.add_argument("--read-every", metavar="N", type=int, default=1,
                        help="read present positions every N-th frame (default 1: every frame)")
    parser.add_argument("--ignore-missing", action="store_true",
                        help="walk with the servos that answer when some of the config's are missing")
    parser.add_argument("--no-realtime", action="store_true",
                        help="do not ask for real-time scheduling (by default SCHED_FIFO is used where "
                             "permitted, for steadier frame times)")


def run(args: argparse.Namespace) -> int:
    from biped.play.session import PlayRequest, play
    from biped.play.stop import EXIT_INTERRUPTED

    request = PlayRequest(
        mood=args.mood,
        schedule=args.schedule,
        config=args.config,
        port=args.port,
        dry_run=args.dry_run,
        rate_hz=args.rate,
        cycles=args.cycles,
        duration_s=args.duration,
        speed=validate.speed(args.speed),
        interp=args.interp,
        telemetry=args.telemetry,
        hold=args.hold,
        fast=args.fast,
        read_every=args.read_every,
        ignore_missing=args.ignore_missing,
        realtime=not args.no_realtime,
        # a rehearsal takes the wire's real time
        wire_timing=(args.dry_run or args.sim) and not args.fast,
        gait=defaults.Gait(args.gait),
        sim=args.sim,
        sim_report=args.sim_report,
        video=args.video,
        viewer=args.viewer,
        floor_friction=args.floor_friction,
        torso_mass_scale=args.torso_mass,
        world=args.world,
        turn_deg=args.turn,
        stride=args.stride,
        balance=args.balance,
        pushes=tuple(args.push),
    )
    result = play(request, out=sys.stdout, err=sys.stderr)  # checks the rest of the request
    if result.error is not None:
        raise result.error
    if result.exit_code == EXIT_INTERRUPTED:
        print("biped play: interrupted", file=sys.stderr)
    return result.exit_code
