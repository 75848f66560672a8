"""``biped moods``: list the shipped moods with a one-line description each."""

from __future__ import annotations

import argparse

NAME = "moods"
HELP = "list the moods (use one with --mood NAME, blend with NAME:0.5, or give a .yaml file)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--details", action="store_true",
                        help="also build each walk (human proportions) and show its cycle, "
                             "stride and speed")


def run(args: argparse.Namespace) -> int:
    from biped.synthesis.mood import list_moods

    moods = list_moods()
    width = max(len(n) for n, _ in moods)
    for name, desc in moods:
        line = f"{name:<{width}}  {desc}"
        if args.details:
            from biped.synthesis.walk import build_walk

            w = build_walk(name)
            line += (f"  [cycle {w.period_s:.2f} s, stride {w.stride_m:.2f} m, "
                     f"{w.speed_mps:.2f} m/s]")
        print(line)
    return 0
