#!/usr/bin/env python3
"""The balanced walk in physics, straight from the track: every shipped mood, a blend and
a schedule on biped's MuJoCo OP3, in three worlds; pass/fail per walk and world, and the
moods' figures as measured in the simulation.  (tools/bench_gait.py runs the same walks
through the whole driver path, ``biped play --sim``; this one sends the track's commands
to the simulated servos directly, to tell the gait from the path.)

What is sent: the track's servo commands (biped.gait.track.GaitTrack, sag and lag
compensated for the robot file's servos), 125 Hz, held between frames, each servo's
change per frame limited to its config speed limit (240 deg/s on the OP3); the actuators
are the robot file's (kp 21.1 N*m/rad, at most 4.1 N*m).  The robot starts standing in the
track's start pose (torso turned as planned), held 0.5 s.  Worlds: nominal; floor
friction 0.6 instead of 1.0; the torso 15 % heavier; servos 30 % softer (kp x 0.7); a 3 deg
slope up and one down; 8 ms from each command to the servos -- the gait was planned for
none of them but the nominal one.

A walk passes when the robot does not fall (torso below 60 % of its height or tilted past
45 deg), walks at least 80 % of the planned distance, drifts sideways at most 10 % of the
distance forward, turns at most 10 deg and no command is beyond a joint limit.  Figures
per mood (median over the strides between the second cycle and the last two): speed,
cadence (steps a minute), cycle, stride (from the right sole's strikes, a strike being
its lowest corner back under 0.3 mm after rising over 1 mm), swing-foot height (the
lowest sole corner's highest point in a swing) and torso lean (its pitch).

    python3 tools/bench_track_sim.py [--cycles 30] [--walks normal,tired,...] [--worlds ...]
    python3 tools/bench_track_sim.py --fast        # 4 cycles of normal and tired, nominal world
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from biped.gait.body import load_body  # noqa: E402
from biped.gait.track import GaitTrack  # noqa: E402
from biped.servo.config import load_config  # noqa: E402
from biped.servo.mapping import ServoMap  # noqa: E402

RATE_HZ = 125.0
HOLD_S = 0.5
WORLDS = {"nominal": {}, "friction0.6": {"floor_friction": 0.6},
          "torso1.15": {"torso_mass_scale": 1.15}, "kp0.7": {"kp_scale": 0.7},
          "slope+3": {"slope_deg": 3.0}, "slope-3": {"slope_deg": -3.0},
          "latency8ms": {"latency_ms": 8.0}}
WALKS = ("normal", "tired", "bored", "brisk", "sad", "tired:0.5", "normal=3,tired=3,brisk=3")
OP3_XML = ROOT / "biped" / "robots" / "op3.xml"
OP3_YAML = ROOT / "biped" / "robots" / "op3.yaml"


@dataclass
class Result:
    walk: str
    world: str
    fell_at_s: float | None
    forward_m: float
    planned_m: float
    drift_m: float
    turn_deg: float
    beyond_limits: int  # commanded joint-frames beyond a joint limit
    slowed: int  # joint-frames the speed limit cut
    speed_mps: float = math.nan
    cadence_spm: float = math.nan
    cycle_s: float = math.nan
    stride_m: float = math.nan
    swing_height_m: float = math.nan
    lean_deg: float = math.nan

    @property
    def passed(self) -> bool:
        return (self.fell_at_s is None and self.forward_m >= 0.8 * self.planned_m
                and abs(self.drift_m) <= 0.1 * abs(self.forward_m)
                and abs(self.turn_deg) <= 10.0 and self.beyond_limits == 0)


def entries(walk: str, cycles: int) -> list[tuple[str, float | None]]:
    """A schedule ``a=3,b=2`` or one mood for ``cycles`` cycles."""
    if "=" not in walk:
        return [(walk, cycles)]
    out = []
    for item in walk.split(","):
        mood, _, count = item.partition("=")
        out.append((mood, float(count)))
    return out


def _place(world, rpy_deg) -> None:
    """The robot as the plan stands at t = 0: the torso turned as planned (the world
    places it upright), the lowest sole corner on the floor, then HOLD_S of the pose."""
    import mujoco

    m, d = world.model, world.data
    r, p, y = np.radians(rpy_deg) / 2
    cr, sr, cp, sp, cy, sy = (math.cos(r), math.sin(r), math.cos(p), math.sin(p),
                              math.cos(y), math.sin(y))
    q = np.array([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                  cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy])
    a = int(m.jnt_qposadr[m.body("body_link").jntadr[0]])
    d.qpos[a + 3:a + 7] = q
    d.qvel[:] = 0.0
    mujoco.mj_kinematics(m, d)
    d.qpos[a + 2] -= float(world.sole_corners()[:, 2].min())
    mujoco.mj_forward(m, d)
    world.step_to(HOLD_S)
    d.time = 0.0
    world.standing_height = float(world.torso_position()[2])


def simulate(track: GaitTrack, walk: str, world: str, config) -> Result:
    """Play ``track`` open-loop in ``world`` and measure it (see the module)."""
    from biped.sim.world import SimWorld

    body = track.body
    smap = ServoMap(config)
    n = int(math.ceil((track.duration_s + 1.0) * RATE_HZ))
    t = np.arange(n) / RATE_HZ
    fr = track.sample(t)
    names = body.joint_names
    cols = [smap.joints.index(j) for j in names]
    lo, hi = smap.lower_deg[cols], smap.upper_deg[cols]
    beyond = int(((fr.command_deg < lo - 1e-9) | (fr.command_deg > hi + 1e-9)).sum())
    opts = dict(WORLDS[world])
    latency = opts.pop("latency_ms", 0.0) / 1000.0  # from the command to the servo
    w = SimWorld(pose={j: math.radians(a) for j, a in zip(names, fr.command_deg[0])},
                 settle=0.0, **opts)
    _place(w, fr.torso_rpy_deg[0])
    order = [names.index(j) for j in w.joint_names]
    target = np.radians(fr.command_deg[:, order])
    step = np.radians(smap.speed_limit_dps[[smap.joints.index(j) for j in w.joint_names]]) \
        / RATE_HZ
    sent = target[0].copy()
    p0, yaw0 = w.torso_position(), w.torso_yaw()
    fell = None
    low = np.full((n, 2), np.nan)
    heel_x = np.full(n, np.nan)
    pitch = np.full(n, np.nan)
    slowed = 0
    for k in range(n):
        delta = target[k] - sent
        slowed += int((np.abs(delta) > step + 1e-12).sum())
        sent = sent + np.clip(delta, -step, step)
        w.step_to(k / RATE_HZ + latency)
        w.set_targets(sent)
        w.step_to((k + 1) / RATE_HZ)
        if w.fallen():
            fell = float(t[k])
            break
        corners = w.sole_corners().reshape(4, 8, 3)  # l_sole, l_sole_wide, r_sole, r_sole_wide
        low[k] = corners[:2, :, 2].min(), corners[2:, :, 2].min()
        heel_x[k] = corners[2:, :, 0].mean()
        r = w.torso_rotation()
        pitch[k] = math.degrees(math.atan2(-r[2, 0], math.hypot(r[0, 0], r[1, 0])))
    p1 = w.torso_position()
    res = Result(walk=walk, world=world, fell_at_s=fell, forward_m=float(p1[0] - p0[0]),
                 planned_m=track.planned_advance_m(), drift_m=float(p1[1] - p0[1]),
                 turn_deg=math.degrees(w.torso_yaw() - yaw0), beyond_limits=beyond,
                 slowed=slowed)
    if fell is None:
        _figures(res, t, low, heel_x, pitch, track)
    return res


def _figures(res: Result, t, low, heel_x, pitch, track: GaitTrack) -> None:
    t_lo = track.timeline[0].t1 + 1.0
    t_hi = track.duration_s - 2.5
    strikes, peaks = {0: [], 1: []}, []
    for s in (0, 1):
        up, air, peak = False, 0, 0.0
        for k in range(len(t)):
            z = low[k, s]
            if not up and z > 1.0e-3:
                up, air, peak = True, 0, 0.0
            if up:
                air += 1
                peak = max(peak, z)
                if z < 0.3e-3 and air >= 8:
                    strikes[s].append(k)
                    if t_lo <= t[k] <= t_hi:
                        peaks.append(peak)
                    up = False
    right = [k for k in strikes[1] if t_lo <= t[k] <= t_hi]
    if len(right) >= 3:
        cycle = float(np.median(np.diff(t[right])))
        stride = float(np.median(np.diff(heel_x[right])))
        res.cycle_s, res.stride_m = cycle, stride
        res.cadence_spm, res.speed_mps = 120.0 / cycle, stride / cycle
    if peaks:
        res.swing_height_m = float(np.median(peaks))
    m = (t >= t_lo) & (t <= t_hi)
    res.lean_deg = float(np.nanmean(pitch[m]))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=30)
    ap.add_argument("--walks", default=",".join(w for w in WALKS if "=" not in w))
    ap.add_argument("--schedule", action="append", default=None,
                    help="a schedule to walk too (default: normal=3,tired=3,brisk=3)")
    ap.add_argument("--worlds", default=",".join(WORLDS))
    ap.add_argument("--fast", action="store_true", help="4 cycles of normal and tired, nominal")
    ap.add_argument("--json", action="store_true", help="one JSON line per walk and world")
    a = ap.parse_args(argv)
    walks = a.walks.split(",")
    schedules = a.schedule if a.schedule is not None else ["normal=3,tired=3,brisk=3"]
    worlds = a.worlds.split(",")
    cycles = a.cycles
    if a.fast:
        walks, schedules, worlds, cycles = ["normal", "tired"], [], ["nominal"], 4
    body, config = load_body(OP3_XML), load_config(OP3_YAML)
    results = []
    for walk in walks + schedules:
        t0 = time.perf_counter()
        track = GaitTrack(body, entries(walk, cycles), config=config)
        built = time.perf_counter() - t0
        for world in worlds:
            r = simulate(track, walk, world, config)
            results.append(r)
            if a.json:
                print(json.dumps({**asdict(r), "passed": r.passed, "track_s": round(built, 2)}),
                      flush=True)
    if not a.json:
        print("| walk | world | fell | forward / planned | drift | turn | beyond limits | pass |")
        print("|---|---|---|---|---|---|---|---|")
        for r in results:
            fell = "no" if r.fell_at_s is None else f"at {r.fell_at_s:.1f} s"
            print(f"| {r.walk} | {r.world} | {fell} | {r.forward_m:.3f} / {r.planned_m:.3f} m "
                  f"({100 * r.forward_m / r.planned_m:.0f} %) | {100 * r.drift_m:+.1f} cm | "
                  f"{r.turn_deg:+.1f}° | {r.beyond_limits} | {'yes' if r.passed else 'NO'} |")
        print()
        print("| mood | speed m/s | cadence steps/min | cycle s | stride m | swing height mm "
              "| torso lean ° |")
        print("|---|---|---|---|---|---|---|")
        for r in results:
            if r.world == worlds[0] and "=" not in r.walk:
                print(f"| {r.walk} | {r.speed_mps:.3f} | {r.cadence_spm:.0f} | {r.cycle_s:.3f} | "
                      f"{r.stride_m:.4f} | {1000 * r.swing_height_m:.1f} | {r.lean_deg:.1f} |")
    return 0 if all(r.passed for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
