"""``biped plot``: pictures of a mood's walk (joint curves, keyframe poses, servo commands)."""

from __future__ import annotations

import argparse
from pathlib import Path

from biped.commands._walk import add_body_arguments, resolve_proportions
from biped.commands.dump import speed_factor
from biped.errors import MoodError, UsageError
from biped.files.atomic import check_writable
from biped.validate import positive

NAME = "plot"
HELP = "draw a mood's joint curves, keyframe poses or servo commands to a PNG (needs matplotlib)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--mood", required=True, metavar="NAME",
                        help="mood to draw: a name, NAME:AMOUNT (blend with normal) or a mood file")
    parser.add_argument("--compare", metavar="MOOD", default=None,
                        help="another mood drawn faintly behind (curves) or beside (keyframes)")
    parser.add_argument("--keyframes", action="store_true",
                        help="side view of the skeleton at the four keyframes instead of curves")
    parser.add_argument("--space", choices=("joint", "servo"), default="joint",
                        help="joint: the skeleton's angles (default); servo: what the servos are told")
    add_body_arguments(parser)
    parser.add_argument("--interp", choices=("linear", "smooth"), default="linear",
                        help="interpolation between keyframes (default linear, as in the paper)")
    parser.add_argument("--speed", default=None, metavar="FACTOR",
                        help="play the cycle this much faster (0.5: twice as long); auto: the "
                             "robot's speed, as `biped play` (default: auto with --space servo, "
                             "else 1)")
    parser.add_argument("--rate", default="50", metavar="HZ",
                        help="command rate for --space servo (slew limits depend on it; default 50)")
    parser.add_argument("--out", required=True, metavar="FILE.png", help="PNG file to write")


def run(args: argparse.Namespace) -> int:
    from biped.viz import plot

    plot.require_matplotlib()  # first, so a missing extra is the one thing reported
    if Path(args.out).suffix.lower() != ".png":
        raise UsageError("must be a .png file", file=args.out, key="--out")
    out = check_writable(args.out)
    rate = positive(args.rate, "--rate")
    if args.keyframes and args.space == "servo":
        raise UsageError("--keyframes draws poses; it cannot be combined with --space servo",
                         key="--keyframes")

    from biped.synthesis.walk import build_walk

    proportions = resolve_proportions(args)
    speed = speed_factor(args)  # servo space: the tempo `biped play` sends by default

    def walk_of(mood: str, option: str = "mood"):
        try:
            w = build_walk(mood, proportions, interp=args.interp)
        except MoodError as err:  # "mood: unknown mood" would blame --mood for --compare
            if err.key != "mood" or err.file is not None or option == "mood":
                raise
            raise MoodError(err.message, key=option) from None
        if speed != 1.0:
            w = build_walk(mood, proportions, interp=args.interp, period_s=w.period_s / speed)
        return w

    walk = walk_of(args.mood)
    compare = None if args.compare is None else walk_of(args.compare, "--compare")

    if args.keyframes:
        fig = plot.keyframes_figure(walk, compare, speed=speed)
    elif args.space == "servo":
        from biped.servo.config import load_config
        from biped.servo.mapping import ServoMap

        fig = plot.servo_curves_figure(walk, ServoMap(load_config(args.config)), rate_hz=rate,
                                       compare=compare, speed=speed)
    else:
        fig = plot.joint_curves_figure(walk, compare, speed=speed)
    plot.save_png(fig, out)
    print(f"wrote {out}")
    return 0
