#!/usr/bin/env python3
"""Benchmark of biped.sim.SimWorld alone: simulated seconds per wall-clock second.

The OP3 (20 position servos, 2 ms physics step) in a slight crouch; every 8 ms (125 Hz, the
ROBOTIS control period) the targets are set again and the world is stepped to the next tick,
as the emulated servos will drive it.  Cases:
  stand   targets held, the robot standing on its soles;
  sway    targets moving (hip and ankle roll +-5 deg at 1 Hz), the robot rocking side to side;
  fallen  torque off, the robot lying on the floor (more contacts).
The figure is sim seconds / wall seconds (the median of --repeats runs); the whole driver
path later must reach 10x real time, so the world alone must be far above it.

    python3 tools/bench_sim.py [--seconds 20] [--repeats 3]
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from biped.sim.world import SimWorld  # noqa: E402

TICK = 0.008
D = math.radians
CROUCH = dict(r_hip_pitch=D(15), r_knee=D(-30), r_ank_pitch=D(-15),
              l_hip_pitch=D(-15), l_knee=D(30), l_ank_pitch=D(15),
              r_sho_roll=D(-90), l_sho_roll=D(90))


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def run(case: str, seconds: float) -> tuple[float, bool]:
    """Wall seconds to simulate ``seconds`` of ``case``; and whether the robot was up at the end."""
    world = SimWorld(CROUCH)
    q0 = world.targets()
    names = world.joint_names
    sway = np.zeros(len(names))
    for name, sign in (("r_hip_roll", 1), ("l_hip_roll", 1), ("r_ank_roll", -1),
                       ("l_ank_roll", -1)):
        sway[names.index(name)] = sign * D(5)
    if case == "fallen":
        world.set_torque_enabled(np.ones(len(names), dtype=bool), False)
        world.step_to(2.0)
    t0 = world.time
    ticks = round(seconds / TICK)
    start = time.perf_counter()
    for k in range(1, ticks + 1):
        t = t0 + k * TICK
        if case == "sway":
            world.set_targets(q0 + sway * math.sin(2 * math.pi * t))
        else:
            world.set_targets(q0)
        world.step_to(t)
    return time.perf_counter() - start, not world.fallen()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="sim seconds per run")
    ap.add_argument("--repeats", type=int, default=3, help="runs per case (median reported)")
    args = ap.parse_args(argv)

    import mujoco

    print(f"cpu: {cpu_model()}, {os.cpu_count()} logical cores")
    print(f"python {platform.python_version()}, mujoco {mujoco.__version__}, "
          f"numpy {np.__version__}, {platform.system()} {platform.release()}")
    print(f"{args.seconds:g} sim s per run, physics step 2 ms, targets set at 125 Hz, "
          f"median of {args.repeats}")
    print(f"{'case':<8} {'sim s / wall s':>15} {'us / step':>10} {'upright':>8}")
    steps = args.seconds / 0.002
    for case in ("stand", "sway", "fallen"):
        walls, up = [], True
        for _ in range(args.repeats):
            wall, up = run(case, args.seconds)
            walls.append(wall)
        wall = statistics.median(walls)
        print(f"{case:<8} {args.seconds / wall:15.1f} {1e6 * wall / steps:10.1f} "
              f"{'yes' if up else 'no':>8}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
