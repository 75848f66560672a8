"""``biped dump``: write a mood's walk as CSV (joint or servo space) or BVH, to standard
output by default.

In servo space the walk is by default the robot gait (``--gait robot``): the frames
``biped play`` sends while walking, from standing still to standing still; ``--gait paper``
is the paper's walk, as it always was.  The joint space and BVH are the paper's walk only.

Before the first row the size is estimated and checked against the free space where the
file goes; on a terminal a progress bar shows the rows, bytes and time left of a long dump.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from typing import Any, Callable

from biped import defaults
from biped.commands._walk import (GAIT_HELP, add_body_arguments, check_robot_options,
                                  default_gait, resolve_proportions, robot_speed_option)
from biped.errors import UsageError
from biped.files.atomic import atomic_open, check_writable
from biped.files.progress import CHUNK_ROWS, Progress, terminal_progress
from biped.files.space import check_room
from biped.validate import positive, whole

NAME = "dump"
HELP = "write a mood's walk as CSV (joint angles or servo positions) or BVH"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--mood", default="normal",
                        help="mood name, blend NAME:W (0..1 of the way from normal) or a "
                             ".yaml file (default: normal)")
    span = parser.add_mutually_exclusive_group()
    # numbers are read by build(), so that every bad one gets the same kind of message
    span.add_argument("--cycles", default=None, metavar="N",
                      help="number of cycles (default 1; the robot gait: whole cycles, the "
                           "start and the stop counted, as `biped play --cycles N`)")
    span.add_argument("--duration", default=None, metavar="S",
                      help="seconds of walk instead (the robot gait: then on to the end of "
                           "the step and standing still, as `biped play --duration S`)")
    rate = parser.add_mutually_exclusive_group()
    rate.add_argument("--frames-per-cycle", default=None, metavar="N",
                      help="frames per cycle (default 32, the paper's; the robot gait: "
                           f"{defaults.RATE_HZ:g} frames per second, play's rate)")
    rate.add_argument("--rate", default=None, metavar="HZ", help="frames per second instead")
    parser.add_argument("--interp", choices=("linear", "smooth"), default="linear",
                        help="the paper's walk between its keyframes: linear (default, as in the "
                             "paper) or smooth (shape-preserving periodic cubic); only with "
                             "--gait paper: the robot gait plans curves of its own")
    parser.add_argument("--period", default=None, metavar="S",
                        help="cycle duration in seconds (default: the mood's, Froude-scaled "
                             "to the proportions)")
    parser.add_argument("--speed", default=None, metavar="FACTOR",
                        help="play the cycle this much faster (0.5: twice as long); auto: the "
                             "robot's speed, as `biped play` (default: auto with --space servo, "
                             "else 1); the robot gait: its tempo factor, as `biped play`")
    parser.add_argument("--gait", choices=[g.value for g in defaults.Gait], default=None,
                        help=GAIT_HELP)
    add_body_arguments(parser)
    parser.add_argument("--nearest-reach", action="store_true",
                        help="hand targets out of reach: use the nearest reachable point "
                             "(with a warning) instead of refusing")
    parser.add_argument("--format", choices=("csv", "bvh"), default="csv",
                        help="csv (default) or bvh (for Blender; see the README)")
    parser.add_argument("--space", choices=("joint", "servo"), default="joint",
                        help="csv columns: joint (skeleton angles, pelvis, contacts, foot "
                             "points; default) or servo (what each servo of --config is told; "
                             "by default the robot gait, what `biped play` sends: see --gait)")
    parser.add_argument("--out", default=None, metavar="FILE",
                        help="output file, written whole or not at all (default: stdout)")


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

    cycles, duration, rate, period = (_positive(args, key) for key in
                                      ("cycles", "duration", "rate", "period"))
    fpc = getattr(args, "frames_per_cycle", None)
    fpc = None if fpc is None else whole(fpc, "--frames-per-cycle")
    if default_gait(args) == defaults.Gait.ROBOT.value:
        return build_robot(args, cycles, duration, rate, fpc)
    kw = {} if period is None else {"period_s": period}
    speed = speed_factor(args)  # first: a bad factor costs no walk
    walk = build_walk(args.mood, resolve_proportions(args), interp=args.interp,
                      nearest_reach=getattr(args, "nearest_reach", False), **kw)
    if speed != 1.0:
        walk = build_walk(args.mood, walk.proportions, interp=args.interp,
                          nearest_reach=getattr(args, "nearest_reach", False),
                          period_s=walk.period_s / speed)
    if rate is None:
        rate = (fpc or 32) / walk.period_s
    if cycles is None and duration is None:
        cycles = 1.0
    return walk, rate, cycles, duration


def build_robot(args: Any, cycles: float | None, duration: float | None, rate: float | None,
                fpc: int | None):
    """The robot gait of ``--mood`` on the config's body, sampled as ``biped play`` sends
    it: ``--cycles N`` whole cycles (default 1) or ``--duration S`` then the stop, at
    ``--rate`` (default play's) or ``--frames-per-cycle`` of the mood's robot cycle."""
    from biped.play.robot_walk import build_robot_walk
    from biped.servo.config import load_config

    check_robot_options(args)
    speed = robot_speed_option(args)  # first: a bad factor costs no walk
    if cycles is None and duration is None:
        cycles = 1.0
    walk = build_robot_walk(load_config(args.config),
                            [(args.mood, None if duration is not None else cycles)], speed=speed,
                            say=lambda line: print(line, file=sys.stderr, flush=True))
    if rate is None:
        rate = defaults.RATE_HZ if fpc is None else fpc / walk.period_s
    return walk, rate, cycles, duration


def _positive(args: Any, key: str) -> float | None:
    """Option ``--key`` as a finite number > 0 (None if not given); UsageError otherwise."""
    value = getattr(args, key, None)
    return None if value is None else positive(value, f"--{key}")


def _chunk(progress: Progress | None) -> dict[str, int]:
    """Smaller chunks while a progress bar is shown, so that it moves."""
    return {} if progress is None else {"chunk": CHUNK_ROWS}


# Each writer writes the walk where --out says and returns the lines to say on stderr
# after it; each estimator gives the size of what its writer will write.


def _write_csv(args: Any, walk, rate: float, cycles, duration,
               progress: Progress | None) -> list[str]:
    from biped.files.walk_csv import write_csv, write_csv_file

    chunks = walk.sample_rate(rate, cycles=cycles, duration_s=duration, **_chunk(progress))
    if args.out in (None, "-"):
        write_csv(chunks, sys.stdout, progress)
        sys.stdout.flush()
    else:
        write_csv_file(chunks, args.out, progress)
    return []


def _write_servo_csv(args: Any, walk, rate: float, cycles, duration,
                     progress: Progress | None) -> list[str]:
    from biped.servo.config import load_config
    from biped.servo.mapping import ServoMap
    from biped.files.servo_csv import mapped_chunks, write_servo_csv

    servo_map = ServoMap(load_config(args.config))
    chunks = mapped_chunks(walk, servo_map, rate, cycles=cycles, duration_s=duration,
                           **_chunk(progress))
    if args.out in (None, "-"):
        write_servo_csv(chunks, servo_map, sys.stdout, progress)
        sys.stdout.flush()
    else:
        with atomic_open(args.out) as fh:
            write_servo_csv(chunks, servo_map, fh, progress)
    return servo_map.report_lines()  # which joints the mood pushes against a stop


def _write_bvh(args: Any, walk, rate: float, cycles, duration,
               progress: Progress | None) -> list[str]:
    from biped.viz.bvh import dump_writer

    dump_writer(args, walk, rate, cycles, duration, progress)
    return []


def _csv_bytes(args: Any, walk, rate: float, rows: int) -> int:
    from biped.files.walk_csv import estimate_bytes

    return estimate_bytes(walk, rate, rows)


def _servo_csv_bytes(args: Any, walk, rate: float, rows: int) -> int:
    from biped.files.servo_csv import estimate_bytes
    from biped.servo.config import load_config

    return estimate_bytes(walk, load_config(args.config), rate, rows)


def _bvh_bytes(args: Any, walk, rate: float, rows: int) -> int:
    from biped.viz.bvh import estimate_bytes

    return estimate_bytes(walk, rate, rows)


WRITERS: dict[str, Callable[..., list[str]]] = {
    "csv": _write_csv, "servo": _write_servo_csv, "bvh": _write_bvh}
ESTIMATORS: dict[str, Callable[..., int]] = {
    "csv": _csv_bytes, "servo": _servo_csv_bytes, "bvh": _bvh_bytes}


def run(args: argparse.Namespace) -> int:
    target = None if args.out in (None, "-") else args.out
    if target is not None:
        check_writable(target)  # before the walk is built, so a bad --out costs nothing
    fmt = getattr(args, "format", "csv") or "csv"
    if default_gait(args) == defaults.Gait.ROBOT.value and getattr(args, "space",
                                                                   "joint") != "servo":
        raise UsageError("the robot gait is planned as servo commands; valid: --gait robot "
                         "with --space servo, --gait paper for the joint space and BVH",
                         key="--gait")
    if getattr(args, "space", "joint") == "servo":
        if fmt != "csv":
            raise UsageError("servo space is written as csv only", key="--space")
        fmt = "servo"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        walk, rate, cycles, duration = build(args)
    for w in caught:  # e.g. a hand target replaced by the nearest reachable point
        print(f"biped dump: warning: {w.message}", file=sys.stderr)
    rows = walk.frame_count(rate, cycles=cycles, duration_s=duration)
    size = ESTIMATORS[fmt](args, walk, rate, rows)
    check_room(size, rows, target, temporary_copy=fmt == "bvh")
    print(walk.describe(), file=sys.stderr)
    progress = terminal_progress(rows, size)
    try:
        notes = WRITERS[fmt](args, walk, rate, cycles, duration, progress)
    except BaseException:
        if progress is not None:
            progress.close(ok=False)  # the error's line starts on a line of its own
        raise
    if progress is not None:
        progress.close()
    for line in notes:
        print(f"biped dump: {line}", file=sys.stderr)
    return 0
