"""``biped fit-mood RECORDING --out MOOD.yaml``: a mood fitted to a recorded walk.

The recording is a CSV of ``biped dump``'s columns or a BVH motion capture
(:mod:`biped.files.recording`); the fit is :func:`biped.synthesis.fit.fit_mood`; the file
is written whole or not at all, and says per joint how well its walk follows the recording.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

NAME = "fit-mood"
HELP = "fit a mood's keyframe values to a recorded walk (a CSV of joint curves or a BVH)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("recording", metavar="RECORDING",
                        help="joint curves over one gait cycle or more: a .csv with biped "
                             "dump's columns (phase or time_s, any <dof>.deg) or a .bvh walk")
    parser.add_argument("--out", required=True, metavar="MOOD.yaml",
                        help="the mood file to write")
    parser.add_argument("--base", default="normal",
                        help="the mood whose values the recording does not decide (hands, "
                             "unrecorded dofs): a name or a .yaml file (default: normal)")
    parser.add_argument("--interp", choices=("linear", "smooth"), default="linear",
                        help="the interpolation the mood is fitted for: linear (the paper, "
                             "default) or smooth")


def _base_reference(spec: str, out: Path) -> str:
    """``base:`` as the written file must say it: a name stays a name; a path is made
    relative to the file that names it."""
    if "/" in spec or "\\" in spec or spec.endswith((".yaml", ".yml")):
        return os.path.relpath(Path(spec).expanduser().resolve(), out.resolve().parent)
    return spec


def run(args: argparse.Namespace) -> int:
    from biped.errors import UsageError
    from biped.files.atomic import atomic_open, check_writable
    from biped.files.reading import read_recording
    from biped.synthesis.fit import fit_mood, mood_text, report_lines
    from biped.synthesis.mood import load_mood

    out = Path(args.out)
    if out.suffix.lower() not in (".yaml", ".yml"):
        raise UsageError(f"{args.out!r} is not a mood file name; valid: a name ending in "
                         ".yaml", key="--out")
    check_writable(out)
    base = load_mood(args.base)
    rec = read_recording(args.recording)
    fit = fit_mood(rec, base, interp=args.interp, name=out.stem)
    text = mood_text(fit, base=_base_reference(args.base, out),
                     description=f"fitted to {Path(args.recording).name}")
    with atomic_open(out) as fh:
        fh.write(text)
    print(f"{out}: fitted to {args.recording} ({len(rec.phase)} samples, {args.interp} "
          "interpolation); per joint, the walk against the recording:")
    for line in report_lines(fit):
        print("  " + line[4:])
    return 0
