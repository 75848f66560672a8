#!/usr/bin/env python3
"""The picture of the calibration pose beside the home pose (docs/calibration-pose.png).

``biped calibrate`` reads the robot standing straight with its arms hanging (the
calibration pose: every servo at the config's offset); ROBOTIS's "zero pose" is the home
pose, the T pose, every servo at its zero position, arms out sideways.  Both are rendered
from the front with the simulation (the config's robot standing on its floor, held still),
side by side, the one to calibrate in on the left.

    MUJOCO_GL=egl python3 tools/pose_picture.py [--out docs/calibration-pose.png]
"""

from __future__ import annotations

import argparse
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from biped.servo.config import load_config  # noqa: E402
from biped.servo.poses import CALIBRATION_POSE, HOME_POSE  # noqa: E402
from biped.sim.robot import SimRobot  # noqa: E402
from biped.sim.video import offscreen_gl  # noqa: E402


def render(pose_deg: list[float], width: int, height: int, azimuth: float) -> np.ndarray:
    """The config's robot standing in ``pose_deg`` (servo angles, config order), seen from
    ``azimuth`` degrees (180: from the front)."""
    import mujoco

    robot = SimRobot.from_config(load_config(), clock=lambda: 0.0, pose=pose_deg)
    w = robot.world
    mujoco.mj_forward(w.model, w.data)
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.lookat[:] = w.torso_position() - np.array([0.0, 0.0, 0.08])
    camera.distance, camera.azimuth, camera.elevation = 0.85, azimuth, -8.0
    renderer = mujoco.Renderer(w.model, height, width)
    renderer.update_scene(w.data, camera=camera)
    image = renderer.render().copy()
    renderer.close()
    return image


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], allow_abbrev=False)
    ap.add_argument("--out", default=str(ROOT / "docs" / "calibration-pose.png"))
    ap.add_argument("--size", default="360x420", help="each picture, WIDTHxHEIGHT pixels")
    args = ap.parse_args(argv)
    offscreen_gl()
    width, height = (int(v) for v in args.size.split("x"))
    config = load_config()
    calibration = [s.offset_deg for s in config.servos]
    home = [0.0] * len(config.servos)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(2 * width / 100, height / 100 + 1.0))
    panels = ((axes[0], calibration, "calibrate in this pose: the " + CALIBRATION_POSE),
              (axes[1], home, "not in this one: the " + HOME_POSE))
    for ax, pose, title in panels:
        ax.imshow(render(pose, width, height, azimuth=180.0))
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title("\n".join(textwrap.wrap(title, 40)), fontsize=8)
    fig.tight_layout()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
