"""``biped dump``: write a mood's walk as CSV (joint or servo space) or BVH, to standard
output by default."""

from __future__ import annotations

import argparse
import sys
import warnings
from typing import Any, Callable

from biped.errors import UsageError
from biped.files.atomic import atomic_open, check_writable
from biped.validate import positive

NAME = "dump"
HELP = "write a mood's walk as CSV (joint angles or servo positions) or BVH"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--mood", default="normal",
                        help="mood name, blend NAME:W (0..1 of the way from normal) or a "
                             ".yaml file (default: normal)")
    span = parser.add_mutually_exclusive_group()
    span.add_argument("--cycles", type=float, default=None, help="number of cycles (default 1)")
    span.add_argument("--duration", type=float, default=None, help="seconds of walk instead")
    rate = parser.add_mutually_exclusive_group()
    rate.add_argument("--frames-per-cycle", type=int, default=None, metavar="N",
                      help="frames per cycle (default 32, the paper's)")
    rate.add_argument("--rate", type=float, default=None, metavar="HZ",
                      help="frames per second instead")
    parser.add_argument("--interp", choices=("linear", "smooth"), default="linear",
                        help="between keyframes: linear (the paper) or smooth (shape-"
                             "preserving periodic cubic)")
    parser.add_argument("--period", type=float, default=None, metavar="S",
                        help="cycle duration in seconds (default: the mood's, Froude-scaled "
                             "to the proportions)")
    parser.add_argument("--speed", default=None, metavar="FACTOR",
                        help="play the cycle this much faster (0.5: twice as long); auto: the "
                             "robot's speed, as `biped play` (default: auto with --space servo, "
                             "else 1)")
    parser.add_argument("--proportions", default=None, metavar="NAME",
                        help="body proportions: human (default) or op3")
    parser.add_argument("--config", default=None, metavar="FILE",
                        help="servo config: its proportions, and its servos for --space servo "
                             "(default: $BIPED_CONFIG, else config/servos.yaml)")
    parser.add_argument("--nearest-reach", action="store_true",
                        help="hand targets out of reach: use the nearest reachable point "
                             "(with a warning) instead of refusing")
    parser.add_argument("--format", choices=("csv", "bvh"), default="csv",
                        help="csv (default) or bvh (for Blender; see the README)")
    parser.add_argument("--space", choices=("joint", "servo"), default="joint",
                        help="csv columns: joint (skeleton angles, pelvis, contacts, foot "
                             "points; default) or servo (what each servo of --config is told)")
    parser.add_argument("--out", default=None, metavar="FILE",
                        help="output file, written whole or not at all (default: stdout)")


def resolve_proportions(args: Any):
    """--proportions NAME, else the proportions of the servo config (--config FILE, or the
    default config when the servo space is asked for), else "human"."""
    from biped.synthesis.proportions import load_proportions

    if getattr(args, "proportions", None):
        return load_proportions(args.proportions)
    if getattr(args, "config", None) or getattr(args, "space", "joint") == "servo":
        from biped.servo.config import load_config

        return load_proportions(load_config(args.config).proportions)
    return load_proportions("human")


def speed_factor(args: Any) -> float:
    """--speed as a factor; "auto" (the default in servo space) is the robot's speed, the
    tempo ``biped play`` walks at by default.  Shared with ``biped plot``."""
    speed = getattr(args, "speed", None)
    if speed is None:
        speed = "auto" if getattr(args, "space", "joint") == "servo" else "1"
    from biped.validate import speed as checked_speed  # the one rule, for play, dump, plot

    speed = checked_speed(speed)
    if speed == "auto":
        from biped.servo.config import load_config
        from biped.gait.tempo import robot_speed

        return robot_speed(load_config(args.config), interp=args.interp).playback
    return speed


def build(args: Any):
    """The walk and the sampling (rate_hz, cycles, duration_s) the options ask for."""
    from biped.synthesis.walk import build_walk

    for key in ("cycles", "duration", "rate", "period"):
        if getattr(args, key, None) is not None:
            positive(getattr(args, key), f"--{key}")
    fpc = getattr(args, "frames_per_cycle", None)
    if fpc is not None and fpc <= 0:
        raise UsageError(f"{fpc} must be a whole number > 0", key="--frames-per-cycle")
    kw = {} if getattr(args, "period", None) is None else {"period_s": args.period}
    walk = build_walk(args.mood, resolve_proportions(args), interp=args.interp,
                      nearest_reach=getattr(args, "nearest_reach", False), **kw)
    speed = speed_factor(args)
    if speed != 1.0:
        walk = build_walk(args.mood, walk.proportions, interp=args.interp,
                          nearest_reach=getattr(args, "nearest_reach", False),
                          period_s=walk.period_s / speed)
    rate = args.rate if args.rate is not None else (fpc or 32) / walk.period_s
    cycles = args.cycles
    if cycles is None and args.duration is None:
        cycles = 1.0
    return walk, rate, cycles, args.duration


def _write_csv(args: Any, walk, rate: float, cycles, duration) -> int:
    from biped.files.walk_csv import write_csv, write_csv_file

    chunks = walk.sample_rate(rate, cycles=cycles, duration_s=duration)
    if args.out in (None, "-"):
        write_csv(chunks, sys.stdout)
        sys.stdout.flush()
    else:
        write_csv_file(chunks, args.out)
    return 0


def _write_servo_csv(args: Any, walk, rate: float, cycles, duration) -> int:
    from biped.servo.config import load_config
    from biped.servo.mapping import ServoMap
    from biped.files.servo_csv import mapped_chunks, write_servo_csv

    servo_map = ServoMap(load_config(args.config))
    chunks = mapped_chunks(walk, servo_map, rate, cycles=cycles, duration_s=duration)
    if args.out in (None, "-"):
        write_servo_csv(chunks, servo_map, sys.stdout)
        sys.stdout.flush()
    else:
        with atomic_open(args.out) as fh:
            write_servo_csv(chunks, servo_map, fh)
    for line in servo_map.report_lines():  # which joints the mood pushes against a stop
        print(f"biped dump: {line}", file=sys.stderr)
    return 0


def _write_bvh(args: Any, walk, rate: float, cycles, duration) -> int:
    from biped.viz.bvh import dump_writer

    return dump_writer(args, walk, rate, cycles, duration)


WRITERS: dict[str, Callable[..., int]] = {
    "csv": _write_csv, "servo": _write_servo_csv, "bvh": _write_bvh}


def run(args: argparse.Namespace) -> int:
    if args.out not in (None, "-"):
        check_writable(args.out)  # before the walk is built, so a bad --out costs nothing
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        walk, rate, cycles, duration = build(args)
    for w in caught:  # e.g. a hand target replaced by the nearest reachable point
        print(f"biped dump: warning: {w.message}", file=sys.stderr)
    fmt = getattr(args, "format", "csv") or "csv"
    if getattr(args, "space", "joint") == "servo":
        if fmt != "csv":
            raise UsageError("servo space is written as csv only", key="--space")
        fmt = "servo"
    print(walk.describe(), file=sys.stderr)
    return WRITERS[fmt](args, walk, rate, cycles, duration)
