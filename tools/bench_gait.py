#!/usr/bin/env python3
"""Does the robot gait keep the simulated OP3 up, in every mood, and do the moods stay apart?

Each walk is a whole ``biped play --sim --fast`` in-process (the real SDK, biped's bus, the
emulated servos on the MuJoCo OP3): every shipped mood, the blend ``tired:0.5`` and the
schedule ``normal=3,tired=3,brisk=3``, each for --cycles cycles (a schedule for its own
count), in seven worlds (``biped play --world``): the nominal one, a floor of friction 0.6
instead of 1.0, a torso 15 % heavier, servos 30 % softer, a 3 deg slope up and one down,
and 8 ms from each command to the servos (physics the gait was not tuned on).

A walk passes when, in the simulation: it did not fall; it went forward at least 80 % of
what the plan walks (``planned_m``); its sideways drift is at most 10 % of its forward
distance; it turned at most 10 deg; no frame was clamped.  Then, per mood on the nominal
world, what the simulation measured (speed, cadence, stride, swing-foot height, torso lean)
beside the paper walk's own figures for the mood (the synthesis, human proportions): the
steady speed (the start and the stop left out), its ratio to the 0.33 m/s ROBOTIS's own
walking engine reaches on the same model and to normal's, beside the human walk's ratio
to normal; and the servos' effort: the worst joint's share of the walk at its drive's
limit, and the knees' RMS torque.

    python3 tools/bench_gait.py [--cycles 30] [--walks 'normal;tired'] [--worlds nominal]
                                [--json FILE]

Exit status 1 if any walk fails.  ``--steer``: the steering goals instead (turning 90 deg
in every mood, a 1 m square, marking time: ``tools/bench_steer.py``).
"""

from __future__ import annotations

import argparse
import io
import json
import math
import os
import platform
import sys
import time
import dataclasses
from dataclasses import asdict, dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from biped.play.session import PlayRequest, play  # noqa: E402

MOODS = ("normal", "tired", "bored", "brisk", "sad")
WALKS = MOODS + ("tired:0.5", "normal=3,tired=3,brisk=3")
WORLDS = {  # name -> biped play --world
    "nominal": "",
    "friction 0.6": "friction=0.6",
    "torso +15%": "torso_mass=1.15",
    "servos -30%": "kp_scale=0.7",
    "slope +3": "slope_deg=3",
    "slope -3": "slope_deg=-3",
    "latency 8ms": "latency_ms=8",
}
ROBOTIS_MPS = 0.33  # ROBOTIS's op3_walking_module on the same model, open loop


@dataclass(frozen=True)
class Run:
    walk: str
    world: str
    fell: bool
    fell_at_s: float | None
    forward_m: float
    planned_m: float
    lateral_m: float
    yaw_deg: float
    max_tilt_deg: float
    clamped_frames: int
    speed_mps: float
    cadence_steps_min: float
    stride_m: float
    swing_height_m: float
    lean_deg: float
    torque_limited_pct: float
    knee_rms_nm: float
    wall_s: float

    @property
    def failures(self) -> list[str]:
        out = []
        if self.fell:
            out.append(f"fell at {self.fell_at_s:.1f} s")
        if self.forward_m < 0.8 * self.planned_m:
            out.append(f"forward {self.forward_m / max(self.planned_m, 1e-9):.0%} of the plan")
        if abs(self.lateral_m) > 0.1 * max(self.forward_m, 0.0):
            out.append(f"drift {self.lateral_m:+.3f} m")
        if abs(self.yaw_deg) > 10.0:
            out.append(f"turn {self.yaw_deg:+.1f} deg")
        if self.clamped_frames:
            out.append(f"{self.clamped_frames} clamped frames")
        return out


def run_walk(walk: str, world: str, cycles: float, balance: str = "off") -> Run:
    schedule = "=" in walk
    request = PlayRequest(mood=None if schedule else walk, schedule=walk if schedule else None,
                          cycles=None if schedule else cycles, sim=True, fast=True,
                          world=WORLDS[world] or None, balance=balance)
    t0 = time.perf_counter()
    result = play(request, out=io.StringIO(), err=io.StringIO())
    wall = time.perf_counter() - t0
    from biped.errors import FallError

    r = result.sim_report
    # a fall the IMU told ends the walk (torque off): a failed walk, not a failed bench
    if result.error is not None and not (isinstance(result.error, FallError) and r is not None):
        raise SystemExit(f"{walk} on {world}: {result.error}")
    if r.fall_detected_s is not None and not r.fell:
        r = dataclasses.replace(r, fell=True, fell_at_s=r.fall_detected_s)
    knee = max((r.torque[k]["rms_nm"] for k in ("r_knee", "l_knee") if k in r.torque),
               default=math.nan)
    return Run(walk, world, r.fell, r.fell_at_s, r.forward_m, r.planned_m, r.lateral_m,
               r.yaw_deg, r.max_tilt_deg, r.clamped_frames, r.speed_mps, r.cadence_spm,
               r.stride_m, r.swing_height_m, r.lean_deg, r.torque_limited_pct, knee, wall)


def paper_figures(mood: str) -> dict[str, float]:
    """The paper walk's own speed, cadence, stride, swing-foot height and trunk lean for
    ``mood`` (the synthesis on human proportions)."""
    from biped.synthesis import skeleton
    from biped.synthesis.mood import load_mood
    from biped.synthesis.walk import build_walk

    w = build_walk(load_mood(mood), "human")
    f = w.sample(np.linspace(0.0, w.period_s, 400, endpoint=False))
    swing = np.where(f.phase < 0.5, f.foot_points[:, 0:2, 2].min(axis=1),
                     f.foot_points[:, 2:4, 2].min(axis=1))
    i = skeleton.DOF_INDEX
    lean = f.angles[:, i["pelvis.x"]] + f.angles[:, i["abdomen.x"]] + f.angles[:, i["chest.x"]]
    return {"speed_mps": w.speed_mps, "cadence_steps_min": 120.0 / w.period_s,
            "stride_m": w.stride_m, "swing_height_m": float(swing.max()),
            "lean_deg": float(lean.mean())}


def machine() -> str:
    cpu = "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import mujoco

    return (f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"MuJoCo {mujoco.__version__}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cycles", type=float, default=30.0)
    ap.add_argument("--walks", default=";".join(WALKS),
                    help="walks, separated by ';' (default: every mood, tired:0.5 and the "
                         "schedule normal=3,tired=3,brisk=3)")
    ap.add_argument("--worlds", default=";".join(WORLDS), help="worlds, separated by ';'")
    ap.add_argument("--json", metavar="FILE", help="also write every run as JSON")
    ap.add_argument("--balance", choices=("on", "off"), default="off",
                    help="the IMU's balance feedback (default off: the walk open loop, what "
                         "the plan alone does; tools/bench_balance.py measures it on)")
    ap.add_argument("--steer", action="store_true",
                    help="the steering goals instead (tools/bench_steer.py: turn, square, "
                         "mark time)")
    args = ap.parse_args(argv)
    if args.steer:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        import bench_steer

        return bench_steer.main(["--json", args.json] if args.json else [])
    walks = args.walks.split(";")
    worlds = args.worlds.split(";")
    print(f"machine: {machine()}")
    runs: list[Run] = []
    for world in worlds:
        for walk in walks:
            run = run_walk(walk, world, args.cycles, args.balance)
            runs.append(run)
            verdict = "pass" if not run.failures else "FAIL: " + "; ".join(run.failures)
            print(f"{world:13s} {walk:26s} forward {run.forward_m:6.2f} of {run.planned_m:5.2f} m,"
                  f" drift {run.lateral_m:+.3f} m, turn {run.yaw_deg:+5.1f} deg, tilt "
                  f"{run.max_tilt_deg:4.1f} deg, {run.wall_s:5.1f} s wall: {verdict}", flush=True)
    print()
    nominal = {r.walk: r for r in runs if r.world == "nominal" and r.walk in MOODS}
    human = {m: paper_figures(m) for m in nominal}
    print("| mood | steady speed m/s | of 0.33 | of normal (human) | cadence steps/min | "
          "stride m | swing foot mm | torso lean deg | at the drive's limit | knee RMS N*m |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, run in nominal.items():
        p = human[name]
        of_normal = run.speed_mps / nominal["normal"].speed_mps if "normal" in nominal else math.nan
        human_ratio = p["speed_mps"] / human["normal"]["speed_mps"] if "normal" in human else math.nan
        print(f"| {name} | {run.speed_mps:.3f} ({p['speed_mps']:.2f}) | "
              f"{run.speed_mps / ROBOTIS_MPS:.2f} | {of_normal:.2f} ({human_ratio:.2f}) | "
              f"{run.cadence_steps_min:.0f} ({p['cadence_steps_min']:.0f}) | "
              f"{run.stride_m:.3f} ({p['stride_m']:.2f}) | {1000 * run.swing_height_m:.0f} "
              f"({1000 * p['swing_height_m']:.0f}) | {run.lean_deg:.1f} ({p['lean_deg']:.0f}) | "
              f"{run.torque_limited_pct:.1f} % | {run.knee_rms_nm:.2f} |")
    print("(in brackets: the paper walk's own figure for the mood, human proportions)")
    if args.json:
        Path(args.json).write_text(json.dumps([asdict(r) | {"failures": r.failures}
                                               for r in runs], indent=2))
    failed = [r for r in runs if r.failures]
    print(f"{len(runs) - len(failed)} of {len(runs)} walks pass")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
