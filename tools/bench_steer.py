#!/usr/bin/env python3
"""Does the steered robot gait go where it is steered, on the simulated OP3?

Each walk is a whole ``biped play --sim --fast`` in-process (the real SDK, biped's bus, the
emulated servos on the MuJoCo OP3), measured on the simulation, not the plan:

- turn: every shipped mood, ``--cycles 4 --turn 22.5`` (90 deg in all, the start and
  the stop counted): passes when it did not fall and its heading ends within 10 deg of 90;
- turn30: the same at the most a cycle turns, ``--cycles 4 --turn 30`` (120 deg);
- square: ``normal`` walks a 1 m square, four legs of 1 m (the stride's whole cycles
  nearest) each followed by a quarter turn left in 4 cycles: passes when it did not fall
  and ends within 10 cm of where it started, its heading within 10 deg of 360;
- mark time: ``normal --stride 0 --cycles 10``: passes when it did not fall and the torso
  ended less than 3 cm from where it stood.

    python3 tools/bench_steer.py [--goals 'turn;turn30;square;mark'] [--moods 'normal;tired']
                                 [--balance on|off] [--json FILE]

(the balance feedback, the heading's with it, on by default as ``biped play`` has it on the
simulated OP3)

(also ``tools/bench_gait.py --steer``).  Exit status 1 if any goal fails.
"""

from __future__ import annotations

import argparse
import io
import json
import math
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from biped.play.session import PlayRequest, play  # noqa: E402

MOODS = ("normal", "tired", "bored", "brisk", "sad")
GOALS = ("turn", "turn30", "square", "mark")


@dataclass(frozen=True)
class SteerRun:
    goal: str
    walk: str
    fell: bool
    heading_deg: float
    want_heading_deg: float
    end_m: tuple[float, float]  # where the torso ended, in its starting frame
    distance_m: float  # how far that is from where it started
    planned_m: float
    max_tilt_deg: float
    wall_s: float

    @property
    def failures(self) -> list[str]:
        out = []
        if self.fell:
            out.append("fell")
        if self.goal in ("turn", "turn30", "square") \
                and abs(self.heading_deg - self.want_heading_deg) > 10:
            out.append(f"heading {self.heading_deg:+.1f} deg, not "
                       f"{self.want_heading_deg:+.0f} +- 10")
        if self.goal == "square" and self.distance_m > 0.10:
            out.append(f"ends {self.distance_m * 100:.1f} cm from its start (at most 10)")
        if self.goal == "mark" and self.distance_m >= 0.03:
            out.append(f"drifted {self.distance_m * 100:.1f} cm (less than 3)")
        return out


def _run(goal: str, walk: str, want: float, request: PlayRequest) -> SteerRun:
    t0 = time.perf_counter()
    result = play(request, out=io.StringIO(), err=io.StringIO())
    wall = time.perf_counter() - t0
    if result.error is not None:
        raise SystemExit(f"{goal} {walk}: {result.error}")
    r = result.sim_report
    end = r.path[-1] if r.path else (0.0, 0.0)
    return SteerRun(goal, walk, r.fell, r.heading_deg, want, tuple(end), math.hypot(*end),
                    r.planned_m, r.max_tilt_deg, wall)


def square_schedule() -> str:
    """normal: four legs of 1 m, each with a quarter turn left in 4 cycles after it."""
    from biped.play.robot_walk import build_robot_walk
    from biped.servo.config import load_config

    stride = build_robot_walk(load_config(), [("normal", 2)]).track.entries[0].params.stride_m
    legs = max(1, round(1.0 / stride))
    return ",".join([f"normal={legs},normal=4@90"] * 4)


def runs(goals: list[str], moods: list[str], balance: str | None = None):
    for goal, per_cycle in (("turn", 22.5), ("turn30", 30.0)):
        if goal in goals:
            for mood in moods:
                yield _run(goal, mood, 4 * per_cycle,
                           PlayRequest(mood=mood, cycles=4, turn_deg=per_cycle, sim=True,
                                       fast=True, balance=balance))
    if "square" in goals:
        sched = square_schedule()
        yield _run("square", sched, 360.0, PlayRequest(schedule=sched, sim=True, fast=True,
                                                       balance=balance))
    if "mark" in goals:
        yield _run("mark", "normal --stride 0", 0.0,
                   PlayRequest(mood="normal", cycles=10, stride=0.0, sim=True, fast=True,
                               balance=balance))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--goals", default=";".join(GOALS), help="turn;square;mark")
    ap.add_argument("--moods", default=";".join(MOODS), help="the moods the turn goal walks")
    ap.add_argument("--balance", choices=("on", "off"), default=None,
                    help="the IMU's balance and heading feedback (default: on, as biped play)")
    ap.add_argument("--json", metavar="FILE", help="also write every run as JSON")
    args = ap.parse_args(argv)
    from bench_gait import machine  # noqa: E402  (the same directory)

    print(f"machine: {machine()}")
    done: list[SteerRun] = []
    for run in runs(args.goals.split(";"), args.moods.split(";"), args.balance):
        done.append(run)
        verdict = "pass" if not run.failures else "FAIL: " + "; ".join(run.failures)
        print(f"{run.goal:6s} {run.walk[:40]:40s} heading {run.heading_deg:+7.1f} deg, ends at "
              f"({run.end_m[0]:+.3f}, {run.end_m[1]:+.3f}) m ({run.distance_m * 100:.1f} cm "
              f"from its start), tilt {run.max_tilt_deg:4.1f} deg, {run.wall_s:5.0f} s wall: "
              f"{verdict}", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps([asdict(r) | {"failures": r.failures}
                                               for r in done], indent=2))
    failed = [r for r in done if r.failures]
    print(f"{len(done) - len(failed)} of {len(done)} steering goals pass")
    return 1 if failed else 0


sys.path.insert(0, str(Path(__file__).resolve().parent))

if __name__ == "__main__":
    sys.exit(main())
