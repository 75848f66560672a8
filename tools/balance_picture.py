#!/usr/bin/env python3
"""docs/balance-push.png: a push survived, as the IMU and the corrections saw it.

One ``biped play --sim --fast --mood normal --cycles 4 --push 2:12:0`` with ``--balance on``
and its telemetry; plotted: the torso's pitch and roll as the filter estimates them, the
gyro's pitch rate, and the ankle strategy's corrections, against the walk's time; the push
shaded.  (The same push with ``--balance off`` fells the robot: tests/test_play_balance.py.)

    python3 tools/balance_picture.py [OUT.png]
"""

from __future__ import annotations

import csv
import io
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from biped.play.session import PlayRequest, play  # noqa: E402

PUSH = "2:12:0"


def main() -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "docs" / "balance-push.png"
    with tempfile.TemporaryDirectory() as tmp:
        tel = Path(tmp) / "t.csv"
        r = play(PlayRequest(mood="normal", cycles=4, sim=True, fast=True, balance="on",
                             pushes=(PUSH,), telemetry=tel), out=io.StringIO(),
                 err=io.StringIO())
        rows = [x for x in csv.DictReader(tel.open()) if x["stage"] == "walk"]
    assert r.exit_code == 0 and r.sim_report.pushes[0]["survived"], "the push was not survived"
    t = np.array([float(x["time_s"]) for x in rows])
    t -= t[0]
    col = lambda name: np.array([float(x[name]) for x in rows])  # noqa: E731
    fig, ax = plt.subplots(3, 1, figsize=(7, 6), sharex=True)
    ax[0].plot(t, col("balance.pitch.deg"), label="pitch (forward +)")
    ax[0].plot(t, col("balance.roll.deg"), label="roll")
    ax[0].set_ylabel("torso tilt, deg")
    ax[1].plot(t, np.degrees(col("imu.gyro_y.rad_s")), color="tab:green", label="gyro y")
    ax[1].set_ylabel("deg/s")
    ax[2].plot(t, col("balance.ankle_pitch.deg"), label="ankle pitch")
    ax[2].plot(t, col("balance.ankle_roll.deg"), label="ankle roll")
    ax[2].set_ylabel("correction, deg")
    ax[2].set_xlabel("walk time, s")
    t0, fx, _ = (float(v) for v in PUSH.split(":"))
    for a in ax:
        a.axvspan(t0, t0 + 0.1, color="tab:red", alpha=0.25)
        a.legend(loc="upper right", fontsize=8)
        a.grid(alpha=0.3)
    ax[0].set_title(f"normal, {fx:g} N forward for 0.1 s at {t0:g} s (shaded), --balance on: "
                    "stayed up", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=80)
    print(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
