#!/usr/bin/env python3
"""A picture strip of the simulated OP3 walking in each mood (the README's picture).

Each mood is a whole ``biped play --sim --fast`` (the robot gait, the real SDK and bus, the
emulated servos on the MuJoCo OP3); once the walk is settled (in its --cycle-th cycle) the
side camera is rendered at four instants of one cycle: the right foot's strike, its mid
stance, the left foot's strike, its mid stance.  One row per mood, labelled.

    MUJOCO_GL=egl python3 tools/mood_strip.py [--out docs/moods.png] [--moods normal,tired]
"""

from __future__ import annotations

import argparse
import io
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from biped.play.clock import VirtualClock  # noqa: E402
from biped.play.session import PlayRequest, play  # noqa: E402
from biped.servo.config import load_config  # noqa: E402
from biped.sim.robot import SimRobot  # noqa: E402
from biped.sim.video import offscreen_gl  # noqa: E402
from biped.sim.world import CAMERA  # noqa: E402

MOODS = ("normal", "tired", "bored", "brisk", "sad")
PHASES = (0.0, 0.25, 0.5, 0.75)


def frames_of(mood: str, cycle: int, width: int, height: int) -> list[np.ndarray]:
    import mujoco

    config = load_config()
    clock = VirtualClock(0.0)
    robot = SimRobot.from_config(config, clock=clock)
    renderer = mujoco.Renderer(robot.world.model, height, width)
    wanted = [cycle + p for p in PHASES]
    shots: list[np.ndarray] = []

    def hook(player, stage: str, index: int) -> None:
        if stage != "walk" or len(shots) == len(wanted):
            return
        if player.stats.cycles >= wanted[len(shots)]:
            robot.advance(clock())
            w = robot.world
            mujoco.mj_forward(w.model, w.data)
            renderer.update_scene(w.data, camera=CAMERA)
            shots.append(renderer.render().copy())

    play(PlayRequest(mood=mood, fast=True, cycles=cycle + 1), emulated=robot.chain,
         clock=clock, on_frame=hook, out=io.StringIO(), err=io.StringIO())
    renderer.close()
    if len(shots) != len(wanted):
        raise SystemExit(f"{mood}: the walk ended before cycle {cycle + 1}")
    return shots


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], allow_abbrev=False)
    ap.add_argument("--out", default=str(ROOT / "docs" / "moods.png"))
    ap.add_argument("--moods", default=",".join(MOODS))
    ap.add_argument("--cycle", type=int, default=2, help="the cycle shown (default 2)")
    ap.add_argument("--size", default="320x320", help="each picture, WIDTHxHEIGHT pixels")
    args = ap.parse_args(argv)
    offscreen_gl()
    width, height = (int(v) for v in args.size.split("x"))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    moods = args.moods.split(",")
    fig, axes = plt.subplots(len(moods), len(PHASES), figsize=(2.2 * len(PHASES),
                                                               2.3 * len(moods)), squeeze=False)
    for row, mood in enumerate(moods):
        for col, image in enumerate(frames_of(mood, args.cycle, width, height)):
            ax = axes[row][col]
            ax.imshow(image)
            ax.set_xticks([])
            ax.set_yticks([])
            if col == 0:
                ax.set_ylabel(mood, fontsize=12)
            if row == 0:
                ax.set_title(f"{PHASES[col]:.0%} of the cycle", fontsize=9)
    fig.suptitle("biped play --sim: the simulated OP3 in each mood (side view)", fontsize=11)
    fig.tight_layout()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
