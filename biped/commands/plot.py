"""``biped plot``: pictures of a mood's walk (joint curves, keyframe poses, servo commands,
the robot gait's zero-moment point from above).

``--space servo`` draws by default the robot gait (what ``biped play`` sends), ``--gait
both`` the robot gait and the paper's walk one over the other, ``--gait paper`` the paper's
walk as before; joint curves and keyframes are the paper's walk.  ``--zmp``: the robot
gait from above, its ZMP inside the support polygons.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from biped import defaults
from biped.commands._walk import (add_body_arguments, check_robot_options,
                                  default_gait, resolve_proportions, robot_speed_option)
from biped.commands.dump import speed_factor
from biped.errors import MoodError, UsageError
from biped.files.atomic import check_writable
from biped.validate import positive, speed as checked_speed

NAME = "plot"
HELP = ("draw a mood's joint curves, keyframe poses, servo commands or the robot gait's "
        "zero-moment point to a PNG (needs matplotlib)")
BOTH = "both"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--mood", required=True, metavar="NAME",
                        help="mood to draw: a name, NAME:AMOUNT (blend with normal) or a mood file")
    parser.add_argument("--compare", metavar="MOOD", default=None,
                        help="another mood drawn faintly behind (curves) or beside (keyframes)")
    parser.add_argument("--keyframes", action="store_true",
                        help="side view of the skeleton at the four keyframes instead of curves")
    parser.add_argument("--space", choices=("joint", "servo"), default="joint",
                        help="joint: the skeleton's angles (default); servo: what the servos "
                             "are told (the robot gait by default: see --gait)")
    parser.add_argument("--gait", choices=[g.value for g in defaults.Gait] + [BOTH],
                        default=None,
                        help="robot: the balanced walk `biped play` sends by default, "
                             "planned for the config's body (--space servo or --zmp); paper: "
                             "exactly the paper's walk; both (--space servo): the two one "
                             "over the other in each servo's panel (default: robot with "
                             "--space servo or --zmp, else paper)")
    parser.add_argument("--zmp", action="store_true",
                        help="the robot gait from above instead: its zero-moment point over "
                             "the walk (start, a steady cycle, stop) inside the support "
                             "polygons, and its margin over time")
    add_body_arguments(parser)
    parser.add_argument("--interp", choices=("linear", "smooth"), default="linear",
                        help="the paper's walk between its keyframes: linear (default, as in the "
                             "paper) or smooth (shape-preserving periodic cubic); only with "
                             "--gait paper: the robot gait plans curves of its own")
    parser.add_argument("--speed", default=None, metavar="FACTOR",
                        help="play the cycle this much faster (0.5: twice as long); auto: the "
                             "robot's speed, as `biped play` (default: auto with --space servo, "
                             "else 1)")
    parser.add_argument("--rate", default=None, metavar="HZ",
                        help="command rate for --space servo (slew limits depend on it; "
                             f"default {defaults.RATE_HZ:g}, play's, for the robot gait, 50 "
                             "for --gait paper)")
    parser.add_argument("--out", required=True, metavar="FILE.png", help="PNG file to write")


def check_gait(args: argparse.Namespace) -> str:
    """The walk to draw (robot, paper or both), the combinations that cannot be drawn
    refused in one line."""
    gait = default_gait(args)
    if args.zmp:
        if args.gait not in (None, defaults.Gait.ROBOT.value):
            raise UsageError("draws the robot gait's zero-moment point; valid: --zmp with "
                             "--gait robot (or no --gait)", key="--zmp")
        for given, key in ((args.keyframes, "--keyframes"), (args.compare is not None,
                                                              "--compare")):
            if given:
                raise UsageError("one mood's robot gait from above; valid: --zmp without "
                                 f"{key}", key="--zmp")
        gait = defaults.Gait.ROBOT.value
    elif gait != defaults.Gait.PAPER.value and (args.keyframes or args.space != "servo"):
        raise UsageError("the robot gait is drawn as servo commands or from above; valid: "
                         f"--gait {gait} with --space servo or --zmp, --gait paper for "
                         "joint curves and keyframes", key="--gait")
    if gait == BOTH and args.compare is not None:
        raise UsageError("with --gait both a panel holds the two walks already; valid: "
                         "--compare with --gait robot or --gait paper", key="--compare")
    if gait != defaults.Gait.PAPER.value:
        check_robot_options(args)
    return gait


def run(args: argparse.Namespace) -> int:
    from biped.viz import plot

    if Path(args.out).suffix.lower() != ".png":
        raise UsageError("must be a .png file", file=args.out, key="--out")
    out = check_writable(args.out)
    if args.keyframes and args.space == "servo":
        raise UsageError("--keyframes draws poses; it cannot be combined with --space servo",
                         key="--keyframes")
    gait = check_gait(args)
    paper_rate = defaults.Gait.PAPER.value == gait
    rate = positive(args.rate if args.rate is not None else
                    (50.0 if paper_rate else defaults.RATE_HZ), "--rate")
    check_inputs(args, gait)
    plot.require_matplotlib()  # after the input, refused in the same words with or without it
    if gait == defaults.Gait.PAPER.value:
        fig = paper_figure(args, rate)
    else:
        fig = robot_figure(args, gait, rate)
    plot.save_png(fig, out)
    print(f"wrote {out}")
    return 0


def check_inputs(args: argparse.Namespace, gait: str) -> None:
    """What the options name, checked as building the walk would (the speed's rule, the
    config, the proportions, the moods), before anything is built: a bad input is refused
    in the same words whether matplotlib is installed or not."""
    from biped.synthesis.mood import load_mood

    if args.speed is not None:
        checked_speed(args.speed)  # the rule of play and dump
    if gait != defaults.Gait.PAPER.value or args.space == "servo":
        from biped.servo.config import load_config

        load_config(args.config)
    if gait != defaults.Gait.ROBOT.value:
        resolve_proportions(args)
    _walk_of(load_mood, args.mood, "mood")
    if args.compare is not None:
        _walk_of(load_mood, args.compare, "--compare")


def _walk_of(build, mood: str, option: str):
    """``build(mood)``, a mood error of ``--compare`` keyed by it ("mood: unknown mood"
    would blame --mood)."""
    try:
        return build(mood)
    except MoodError as err:
        if err.key != "mood" or err.file is not None or option == "mood":
            raise
        raise MoodError(err.message, key=option) from None


def robot_figure(args: argparse.Namespace, gait: str, rate: float):
    """The robot gait's servo commands (with the paper's walk over them for ``both``), or
    with ``--zmp`` its zero-moment point from above."""
    from biped.play.robot_walk import build_robot_walk
    from biped.servo.config import load_config
    from biped.servo.mapping import ServoMap
    from biped.viz import gait_plot

    speed = robot_speed_option(args)
    config = load_config(args.config)

    def robot_of(mood: str):
        return build_robot_walk(config, [(mood, gait_plot.STEADY_CYCLES)], speed=speed,
                                say=lambda line: print(line, file=sys.stderr, flush=True))

    walk = robot_of(args.mood)
    caption = (f"{config.body.stem} body, tempo factor {walk.factors.tempo:.3g} "
               f"({walk.factors.tempo_by})")
    if args.zmp:
        return gait_plot.zmp_figure(walk, caption=caption)
    servo_map = ServoMap(config)
    robot = gait_plot.robot_servo_cycle(walk, servo_map, rate_hz=rate)
    paper = compare = None
    if gait == BOTH:
        paper = gait_plot.paper_servo_cycle(paper_walk(args, args.mood, speed_factor(args)),
                                            servo_map, rate_hz=rate)
    if args.compare is not None:
        compare = gait_plot.robot_servo_cycle(_walk_of(robot_of, args.compare, "--compare"),
                                              servo_map, rate_hz=rate)
    return gait_plot.gait_servo_figure(robot, servo_map, rate_hz=rate, caption=caption,
                                       paper=paper, compare=compare)


def paper_walk(args: argparse.Namespace, mood: str, speed: float, option: str = "mood"):
    """The paper's walk of ``mood`` on the proportions the options give, at ``speed``."""
    from biped.synthesis.walk import build_walk

    proportions = resolve_proportions(args)

    def build(m: str):
        w = build_walk(m, proportions, interp=args.interp)
        if speed != 1.0:
            w = build_walk(m, proportions, interp=args.interp, period_s=w.period_s / speed)
        return w

    return _walk_of(build, mood, option)


def paper_figure(args: argparse.Namespace, rate: float):
    """The paper's walk: joint curves, keyframes or servo commands, as always."""
    from biped.viz import plot

    speed = speed_factor(args)  # servo space: the tempo `biped play` sends by default
    walk = paper_walk(args, args.mood, speed)
    compare = (None if args.compare is None
               else paper_walk(args, args.compare, speed, "--compare"))
    if args.keyframes:
        return plot.keyframes_figure(walk, compare, speed=speed)
    if args.space == "servo":
        from biped.servo.config import load_config
        from biped.servo.mapping import ServoMap

        return plot.servo_curves_figure(walk, ServoMap(load_config(args.config)), rate_hz=rate,
                                        compare=compare, speed=speed)
    return plot.joint_curves_figure(walk, compare, speed=speed)
