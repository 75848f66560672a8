#!/usr/bin/env python3
"""What the servos' drive is asked for, per leg joint, when a mood is planned faster: the
plan's duty (:meth:`biped.gait.servo.ServoModel.duty`) split into its terms.

For each mood and tempo multiple (of the body's derived tempo factor) the steady cycle is
planned and, per right-leg joint: the share of the cycle its drive saturates (|duty| > 1),
its largest |duty| and at which phase, the terms there -- the rigid bodies' torque tau
(gravity and the links' inertia, the ground's reaction), the back-EMF b*q' and the rotor's
J*q'' (N*m, of the drive's 4.1 on the OP3) -- the joint's peak speed and RMS torque.  The
right foot swings from phase 0.5 + double_support / 2 to 1.  A plan only: what the
simulated robot does at those tempos is ``biped play --sim --speed F`` (docs/gait.md).

    python3 tools/bench_duty.py [--moods brisk,normal] [--tempo 1,1.2,1.4,1.55] [--lift F]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from biped.gait import load_body  # noqa: E402
from biped.gait.moodgait import figures, params_from, robot_factors  # noqa: E402
from biped.gait.planner import plan_gait  # noqa: E402
from biped.gait.servo import ServoModel  # noqa: E402
from biped.servo.config import load_config, packaged_config  # noqa: E402

SAMPLES = 400  # a cycle
H_S = 1e-3  # the angles' central differences


def report(mood: str, multiple: float, body, config, lift: float | None) -> list[str]:
    base = robot_factors(body, config)
    f = dataclasses.replace(base, tempo=base.tempo * multiple,
                            lift=base.lift if lift is None else lift)
    p = params_from(figures(mood, body, config), body, f)
    g = plan_gait(body, p, strict=False)
    servo = ServoModel.from_body(body)
    b, J, drive = (np.asarray(v, dtype=float) for v in (servo.damping_nms_per_rad,
                                                         servo.armature_kgm2, servo.drive_nm))
    t = np.arange(SAMPLES) * p.period_s / SAMPLES
    fr = g.sample(t, servo=servo)
    q = np.radians(fr.angles_deg)
    q1 = np.radians(g.sample(t + H_S, with_zmp=False).angles_deg)
    q0 = np.radians(g.sample(t - H_S, with_zmp=False).angles_deg)
    qd, qdd = (q1 - q0) / (2 * H_S), (q1 - 2 * q + q0) / H_S ** 2
    tau = fr.torque_nm
    duty = (tau + b * qd + J * qdd) / drive
    out = [f"{mood} tempo x{multiple:g} ({f.tempo:.3f}): {120 / p.period_s:.0f} steps/min, "
           f"{p.stride_m / p.period_s:.3f} m/s, clearance {1000 * p.step_height_m:.1f} mm, "
           f"double support {p.double_support:.3f}",
           "| joint | saturated | largest duty (phase) | tau, b*q', J*q'' there (N*m) | "
           "peak speed deg/s | RMS torque N*m |", "|---|---|---|---|---|---|"]
    for name in body.joint_names:
        if not name.startswith("r_") or not any(k in name for k in ("hip", "knee", "ank")):
            continue
        j = body.joint_index[name]
        i = int(np.argmax(np.abs(duty[:, j])))
        out.append(f"| {name} | {100 * (np.abs(duty[:, j]) > 1).mean():.1f} % | "
                   f"{abs(duty[i, j]):.2f} ({fr.phase[i]:.2f}) | {tau[i, j]:+.2f}, "
                   f"{b[j] * qd[i, j]:+.2f}, {J[j] * qdd[i, j]:+.2f} | "
                   f"{np.degrees(np.abs(qd[:, j]).max()):.0f} | "
                   f"{np.sqrt(np.mean(tau[:, j] ** 2)):.2f} |")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--moods", default="brisk,normal")
    ap.add_argument("--tempo", default="1,1.2,1.4,1.55",
                    help="multiples of the derived tempo factor, comma separated")
    ap.add_argument("--lift", type=float, default=None,
                    help="the clearance's factor instead of the derived one")
    args = ap.parse_args(argv)
    config = load_config(packaged_config("op3"))
    body = load_body(config.body)
    for mood in args.moods.split(","):
        for m in args.tempo.split(","):
            print("\n".join(report(mood, float(m), body, config, args.lift)) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
