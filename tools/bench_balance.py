#!/usr/bin/env python3
"""How much does balance feedback (``biped play --balance on``) keep the simulated OP3 up?

Each walk is a whole ``biped play --sim --fast`` in-process (the real SDK, biped's bus, the
emulated servos and OpenCR on the MuJoCo OP3), with the fall told by the IMU ending it.

- pushes: per mood, a push of F newtons for 0.1 s from the front, the back, the left and
  the right, at 8 phases of the cycle (the second cycle after the start), one push a walk;
  a push is survived when the robot stayed up to the walk's end.  With ``--balance on``
  beside ``--balance off``.
- terrain: slopes of +-5 deg and a 5 mm board across the floor, ``--cycles`` cycles each.
- each of those also in the hard world: servos 30 % softer, 8 ms of latency, the gyro's
  noise (0.2 deg/s RMS) and bias (1 deg/s on each axis).
- without pushes, on the flat: steady speed and sideways drift, balance on against off.

    python3 tools/bench_balance.py [--moods normal,sad] [--forces 20,30] [--phases 8]
                                   [--cycles 30] [--hard] [--json FILE]
                                   [--push-cycles 6] [--balance off,on] [--gains step_gain=0]
                                   [--no-terrain] [--no-flat]

``--gains`` sets :class:`~biped.play.balance.BalanceGains` fields for the walks with balance
(``step_gain=0``: the ankles alone, without the capture step; a pair as ``a/b``).
"""

from __future__ import annotations

import argparse
import io
import json
import os
import platform
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from biped.play.session import PlayRequest, play  # noqa: E402

MOODS = ("normal", "tired", "bored", "brisk", "sad")
DIRECTIONS = {"front": (-1, 0), "back": (1, 0), "left": (0, -1), "right": (0, 1)}  # pushed from
HARD = "kp_scale=0.7,latency_ms=8,gyro_noise_dps=0.2,gyro_bias_dps=1"
CONFIG = ROOT / "config" / "servos.yaml"


def set_gains(spec: str) -> None:
    """``k=v,...`` over the shipped :class:`BalanceGains` for every walk from here on."""
    import biped.play.balance as balance

    over = {}
    for kv in filter(None, spec.split(",")):
        k, v = kv.split("=")
        over[k] = tuple(float(x) for x in v.split("/")) if "/" in v else float(v)
    shipped = balance.BalanceGains
    balance.BalanceGains = lambda **k: shipped(**{**k, **over})


def walk(mood: str, balance: str, *, cycles: float, world: str = "", pushes=()) -> dict:
    out = io.StringIO()
    req = PlayRequest(mood=mood, cycles=cycles, sim=True, fast=True, config=str(CONFIG),
                      balance=balance, pushes=tuple(pushes), world=world or None)
    r = play(req, out=out, err=out)
    rep = r.sim_report
    return {"fell": rep.fell or rep.fall_detected_s is not None, "exit": r.exit_code,
            "speed": rep.speed_mps, "lateral": rep.lateral_m, "yaw": rep.yaw_deg,
            "forward": rep.forward_m, "pushes": rep.pushes}


def period_and_start(mood: str) -> tuple[float, float]:
    from biped.play.robot_walk import build_robot_walk
    from biped.servo.config import load_config

    w = build_robot_walk(load_config(str(CONFIG)), [(mood, 6)])
    return w.period_s, w.steady_s()[0]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--moods", default=",".join(MOODS))
    ap.add_argument("--forces", default="20,30")
    ap.add_argument("--phases", type=int, default=8)
    ap.add_argument("--cycles", type=float, default=30)
    ap.add_argument("--hard", action="store_true", help="the hard world too")
    ap.add_argument("--no-terrain", action="store_true")
    ap.add_argument("--json")
    ap.add_argument("--push-cycles", type=float, default=6, help="each push walk's cycles")
    ap.add_argument("--balance", default="off,on", help="the push walks' --balance values")
    ap.add_argument("--gains", default="", help="BalanceGains fields, k=v,...")
    ap.add_argument("--no-flat", action="store_true")
    a = ap.parse_args()
    if a.gains:
        set_gains(a.gains)
    sides = [b for b in a.balance.split(",") if b]
    moods = [m for m in a.moods.split(",") if m]
    forces = [float(f) for f in a.forces.split(",") if f]
    worlds = {"nominal": ""} | ({"hard": HARD} if a.hard else {})
    t0 = time.time()
    print(f"# {platform.node()} {platform.machine()} {os.cpu_count()} cpu, python "
          f"{platform.python_version()}")
    results: dict = {"pushes": [], "terrain": [], "flat": []}
    print(f"\npushes (survived of 4 directions x phases), --balance {' -> '.join(sides)}"
          + (f", gains {a.gains}" if a.gains else ""))
    head = [f"{f:>5g} N: " + " ".join(f"{b:>5}" for b in sides) for f in forces]
    print(f"{'mood':8} {'world':8} " + " ".join(head))
    for mood in moods:
        period, steady = period_and_start(mood)
        for wname, world in worlds.items():
            cells = []
            for f in forces:
                n = dict.fromkeys(sides, 0)
                by_from = {(b, d): 0 for b in sides for d in DIRECTIONS}
                total = 0
                for d, (sx, sy) in DIRECTIONS.items():
                    for k in range(a.phases):
                        t = steady + period * (1 + k / a.phases)
                        push = f"{t:.3f}:{sx * f:g}:{sy * f:g}"
                        total += 1
                        for bal in sides:
                            r = walk(mood, bal, cycles=a.push_cycles, world=world, pushes=[push])
                            ok = bool(r["pushes"] and r["pushes"][0]["survived"])
                            n[bal] += ok
                            by_from[bal, d] += ok
                            results["pushes"].append({"mood": mood, "world": wname, "force": f,
                                                      "from": d, "phase": k / a.phases,
                                                      "balance": bal, "survived": ok})
                shares = " ".join(f"{100 * n[b] / total:5.0f} %" for b in sides)
                each = ", ".join(f"{b} " + "/".join(str(by_from[b, d]) for d in DIRECTIONS)
                                 for b in sides)
                cells.append(f"{shares} ({each} front/back/left/right)")
            print(f"{mood:8} {wname:8} " + " ".join(cells), flush=True)
    if not a.no_terrain:
        print(f"\nterrain ({a.cycles:g} cycles): up or fell, and the metres walked; off -> on")
        terr = {"slope +5": "slope_deg=5", "slope -5": "slope_deg=-5", "board 5 mm": "board_mm=5"}
        for mood in moods:
            for wname, world in worlds.items():
                cells = []
                for tname, t in terr.items():
                    w = ",".join(x for x in (world, t) if x)
                    up, fwd = {}, {}
                    for bal in ("off", "on"):
                        r = walk(mood, bal, cycles=a.cycles, world=w)
                        up[bal], fwd[bal] = not r["fell"], r["forward"]
                        results["terrain"].append({"mood": mood, "world": wname, "terrain": tname,
                                                   "balance": bal, "up": up[bal],
                                                   "forward_m": r["forward"]})
                    cells.append(f"{tname}: " + " -> ".join(
                        f"{'up' if up[b] else 'fell'} {fwd[b]:.2f} m" for b in ("off", "on")))
                print(f"{mood:8} {wname:8} " + "; ".join(cells), flush=True)
    print("\nflat, no push (10 cycles): steady speed m/s, sideways drift m, turn deg; off -> on")
    for mood in moods if not a.no_flat else ():
        r = {bal: walk(mood, bal, cycles=10) for bal in ("off", "on")}
        results["flat"].append({"mood": mood, **{b: r[b] for b in r}})
        print(f"{mood:8} " + "  ".join(f"{k} {r['off'][k]:+.3f} -> {r['on'][k]:+.3f}"
                                       for k in ("speed", "lateral", "yaw")), flush=True)
    print(f"\n# {time.time() - t0:.0f} s")
    if a.json:
        Path(a.json).write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
