#!/usr/bin/env python3
"""Benchmark of the simulated OP3: the world alone, and the whole driver path on it.

World alone (biped.sim.SimWorld): the OP3 (20 position servos, 2 ms physics step) in a
slight crouch; every 8 ms (125 Hz, the ROBOTIS control period) the targets are set again and
the world is stepped to the next tick.  Cases:
  stand   targets held, the robot standing on its soles;
  sway    targets moving (hip and ankle roll +-5 deg at 1 Hz), the robot rocking side to side;
  fallen  torque off, the robot lying on the floor (more contacts).
The figure is sim seconds / wall seconds (the median of --repeats runs).

Driver path (biped.sim.robot.SimRobot): the config's 20 servos as emulated Dynamixels on the
simulated robot, driven through the real dynamixel SDK and biped's bus on a VirtualClock (as
``biped play --sim --fast``): per frame at 125 Hz one sync write of every goal (the rest pose
with the hips and ankles swaying +-5 deg at 1 Hz) and one fast sync read of every present
position.  The figure is the wall time of --driver-seconds of robot time (target: 60 s in
under 6 s, 10x real time; the median and the range of --driver-repeats runs), with the
per-frame cost of the median run split into physics (SimRobot stepping the world), the
emulated servos (packets in, status packets out, registers and motions, less the physics)
and the rest (the SDK and biped's bus, with the in-process serial port).

Dry-run path: the same frames on the emulated servos alone (their ideal joints, no physics),
as ``biped play --dry-run --fast``.

    python3 tools/bench_sim.py [--seconds 20] [--repeats 3] [--driver-seconds 60]
                               [--driver-repeats 5] [--no-world] [--no-dry-run]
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

from biped.backends import Backend, open_port  # noqa: E402
from biped.bus import open_bus  # noqa: E402
from biped.play.clock import VirtualClock  # noqa: E402
from biped.servo.config import load_config  # noqa: E402
from biped.servo.mapping import ServoMap  # noqa: E402
from biped.sim.robot import SimRobot  # noqa: E402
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


class _Timed:
    """Wall seconds spent inside a callable (wrapped on one instance, for this benchmark)."""

    def __init__(self, fn) -> None:
        self.fn, self.seconds, self.calls = fn, 0.0, 0

    def __call__(self, *args, **kw):
        t0 = time.perf_counter()
        try:
            return self.fn(*args, **kw)
        finally:
            self.seconds += time.perf_counter() - t0
            self.calls += 1


def run_driver(seconds: float, rate_hz: float = 125.0, *, physics: bool = True) -> dict:
    """The driver path for ``seconds`` of robot time; wall and CPU time and their parts.
    Without ``physics`` the servos are the emulator's ideal joints (the dry-run path)."""
    config = load_config(ROOT / "config" / "servos.yaml")
    clock = VirtualClock(0.0)
    robot = SimRobot.from_config(config, clock=clock) if physics else None
    port = open_port(config, Backend.EMULATED, chain=robot.chain if robot else None,
                     clock=clock)
    chain = port.bus
    bus = open_bus(config, port)
    bus.prepare()
    bus.set_torque(True)
    servomap = ServoMap(config)
    rest = servomap.rest_deg
    sway = np.zeros(len(rest))
    for joint, sign in (("r_hip_roll", 1), ("l_hip_roll", 1), ("r_ank_roll", -1),
                        ("l_ank_roll", -1)):
        sway[servomap.joints.index(joint)] = sign * 5.0
    frames = round(seconds * rate_hz)
    t = np.arange(1, frames + 1) / rate_hz
    goals = servomap.degrees_to_positions(rest + np.outer(np.sin(2 * math.pi * t), sway))
    physics = _Timed(robot._step if robot else None)
    if robot:
        robot._step = physics
    servos = _Timed(chain.transmit)
    chain.transmit = servos
    start = clock()
    per_second = []  # wall time of each second of robot time
    wall0, cpu0 = time.perf_counter(), time.process_time()
    mark = wall0
    for k in range(frames):
        bus.write_goals(goals[k])
        bus.read_positions()
        clock.sleep_until(start + (k + 1) / rate_hz)
        if (k + 1) % round(rate_hz) == 0:
            now = time.perf_counter()
            per_second.append(now - mark)
            mark = now
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    bus.close()
    return dict(frames=frames, wall=wall, cpu=cpu, physics=physics.seconds,
                servos=servos.seconds - physics.seconds, steps=robot.steps if robot else 0,
                upright=not robot.world.fallen() if robot else True,
                fastest_second=min(per_second) if per_second else wall)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0], allow_abbrev=False)
    ap.add_argument("--seconds", type=float, default=20.0, help="sim seconds per run")
    ap.add_argument("--repeats", type=int, default=3, help="runs per case (median reported)")
    ap.add_argument("--driver-seconds", type=float, default=60.0,
                    help="robot seconds of the driver-path run (0: skip it)")
    ap.add_argument("--driver-repeats", type=int, default=5,
                    help="driver-path runs (median, best and range reported)")
    ap.add_argument("--world", action=argparse.BooleanOptionalAction, default=True,
                    help="run the world-alone cases")
    ap.add_argument("--dry-run", action=argparse.BooleanOptionalAction, default=True,
                    help="run the dry-run path too (as many runs, no physics)")
    args = ap.parse_args(argv)

    import mujoco

    print(f"cpu: {cpu_model()}, {os.cpu_count()} logical cores")
    print(f"python {platform.python_version()}, mujoco {mujoco.__version__}, "
          f"numpy {np.__version__}, {platform.system()} {platform.release()}")
    if args.world:
        world_cases(args)
    if args.driver_seconds > 0:
        driver_runs(args, physics=True)
        if args.dry_run:
            driver_runs(args, physics=False)
    return 0


def driver_runs(args, *, physics: bool) -> None:
    seconds = args.driver_seconds
    load0 = os.getloadavg()[0]
    runs = sorted((run_driver(seconds, physics=physics) for _ in range(args.driver_repeats)),
                  key=lambda r: r["wall"])
    name = "driver path" if physics else "dry-run path (ideal joints, no physics)"
    print(f"{name}: {seconds:g} s of robot time, 20 servos, sync write + fast sync read at "
          f"125 Hz, VirtualClock; {len(runs)} runs (load average {load0:.1f} before, "
          f"{os.getloadavg()[0]:.1f} after, on {os.cpu_count()} cores)")
    walls = [r["wall"] for r in runs]
    median = statistics.median(walls)
    r = runs[(len(runs) - 1) // 2]  # the median run (the lower one of an even count)
    n = r["frames"]
    rest = r["wall"] - r["physics"] - r["servos"]
    print(f"  wall median {median:.2f} s ({seconds / median:.1f}x real time), best "
          f"{walls[0]:.2f} s ({seconds / walls[0]:.1f}x), all runs "
          f"{', '.join(f'{w:.2f}' for w in walls)} s; cpu {r['cpu']:.2f} s"
          + (f"; {r['steps']} physics steps; {'upright' if r['upright'] else 'FELL'} at the end"
             if physics else ""))
    parts = (f"physics {1e6 * r['physics'] / n:.0f}, " if physics else "")
    print(f"  per frame (median run) {1e6 * r['wall'] / n:.0f} us: {parts}"
          f"emulated servos {1e6 * r['servos'] / n:.0f}, SDK + bus {1e6 * rest / n:.0f}")
    fastest = min(x["fastest_second"] for x in runs)
    print(f"  the least disturbed second of robot time took {fastest:.3f} s of wall "
          f"({1e6 * fastest / 125:.0f} us per frame; {seconds:g} s at that pace: "
          f"{fastest * seconds:.2f} s)")


def world_cases(args) -> None:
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


if __name__ == "__main__":
    raise SystemExit(main())
