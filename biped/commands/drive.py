"""``biped drive``: walk the robot steered live from the keyboard."""

from __future__ import annotations

import argparse
import sys

from biped import defaults
from biped.commands._robot import add_robot_arguments

NAME = "drive"
HELP = ("walk the robot steered live from the keyboard: up/down the stride, left/right the "
        "turn, 1-5 the mood, space steps to standing, q stops")

#: the moods the digit keys choose, in this order
KEY_MOODS = ("normal", "bored", "brisk", "sad", "tired")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--mood", metavar="NAME", default="normal",
                        help="the mood it starts in (default normal); keys 1-5: "
                             + ", ".join(KEY_MOODS))
    add_robot_arguments(parser, dry_run_help="drive the emulated robot built from the config "
                                             "(real time)",
                        sim_help="drive the simulated robot (MuJoCo, extra sim); with --viewer "
                                 "watch it walk where you steer")
    parser.add_argument("--stride", metavar="SCALE", type=float, default=1.0,
                        help="the stride it starts with, 0 to 1 of the mood's (default 1; up / "
                             "down change it by 0.25; 0 marks time)")
    parser.add_argument("--turn", metavar="DEG", type=float, default=0.0,
                        help="the turn it starts with, deg per cycle, + left (default 0; left / "
                             "right change it by 7.5, at most 30)")
    parser.add_argument("--rate", metavar="HZ", type=float, default=defaults.RATE_HZ,
                        help=f"frames per second (default {defaults.RATE_HZ:g})")
    parser.add_argument("--viewer", action="store_true",
                        help="with --sim: watch in MuJoCo's interactive viewer (needs a display)")
    parser.add_argument("--sim-report", metavar="FILE.json",
                        help="with --sim: write the simulation's report at the end")
    parser.add_argument("--hold", action="store_true", help="leave torque on at the end")


def run(args: argparse.Namespace) -> int:
    from biped.play.drive import STRIDE_STEP, TURN_STEP_DEG, Driver, DriveState, Key, KeyReader
    from biped.play.session import PlayRequest, play
    from biped.play.status import StatusLine
    from biped.play.stop import EXIT_INTERRUPTED, StopControl

    request = PlayRequest(mood=args.mood, config=args.config, port=args.port,
                          dry_run=args.dry_run, sim=args.sim, viewer=args.viewer,
                          sim_report=args.sim_report, rate_hz=args.rate, hold=args.hold,
                          turn_deg=args.turn or None,
                          stride=None if args.stride == 1.0 else args.stride,
                          wire_timing=args.dry_run or args.sim)
    err = sys.stderr
    status = StatusLine(err)
    stop = StopControl()
    box: dict = {}

    def on_walk(walk) -> None:
        driver = Driver(walk, walk.params_for,
                        DriveState(args.mood, float(args.stride), float(args.turn)),
                        moods=KEY_MOODS)
        shown = [-1.0, ""]

        def label() -> str:  # the heading is sampled 4 times a second of walking at most
            t = box.get("t", 0.0)
            if t - shown[0] >= 0.25:
                shown[0], shown[1] = t, driver.status(t)
            return str(shown[1])

        walk.live_label = label
        box["driver"] = driver

    def say(line: str) -> None:
        status.clear()
        print(f"biped drive: {line}", file=err, flush=True)

    def on_frame(player, stage: str, index: int) -> None:
        if stage != "walk":
            return
        driver = box["driver"]
        t = index / float(args.rate)
        box["t"] = t
        for key in reader.keys():
            s = driver.state
            if key == Key.QUIT:
                stop.request("q")
                reply = None
            elif key == Key.SPACE:
                reply = driver.stand(t)
                stop.request("standing")
            elif key == Key.UP:
                reply = driver.stride(t, s.stride + STRIDE_STEP)
            elif key == Key.DOWN:
                reply = driver.stride(t, s.stride - STRIDE_STEP)
            elif key == Key.LEFT:
                reply = driver.turn(t, s.turn_deg + TURN_STEP_DEG)
            elif key == Key.RIGHT:
                reply = driver.turn(t, s.turn_deg - TURN_STEP_DEG)
            elif key.isdigit() and 1 <= int(key) <= len(KEY_MOODS):
                reply = driver.mood(t, KEY_MOODS[int(key) - 1])
            else:
                continue
            if reply is not None:
                say(reply.text)
        for line in driver.poll(t):
            say(line)

    with KeyReader(sys.stdin.fileno()) as reader:
        try:
            result = play(request, out=sys.stdout, err=err, on_frame=on_frame, stop=stop,
                          status=status, on_walk=on_walk)
        finally:
            if "driver" in box:
                box["driver"].close()
    if result.error is not None:
        raise result.error
    if result.exit_code == EXIT_INTERRUPTED:
        print("biped drive: interrupted", file=err)
    return result.exit_code
