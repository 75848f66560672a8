"""``biped calibrate``: set the config's offsets from the robot posed in its calibration pose
(standing straight, arms hanging; not ROBOTIS's zero pose, the T pose)."""

from __future__ import annotations

import argparse
import sys

from biped.commands._robot import add_robot_arguments

NAME = "calibrate"
HELP = ("torque off, pose the robot in its calibration pose (standing straight, arms hanging; "
        "not the T pose), press Enter: the offsets go into the config")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_arguments(
        parser,
        config_help="robot config to update in place (default: $BIPED_CONFIG, else "
                    "./config/servos.yaml, else the shipped one)",
        dry_run_help="read the emulated robot standing in the calibration pose instead and "
                     "show the offsets it would give; the config is not written")


def run(args: argparse.Namespace) -> int:
    from biped.backends import backend_for, open_robot_bus
    from biped.emulator import EmulatedChain
    from biped.servo.poses import Pose
    from biped.play.calibration import calibrate
    from biped.errors import UsageError
    from biped.servo.config import ConfigSource, load_config

    config = load_config(args.config)
    if config.source is ConfigSource.PACKAGED and not args.dry_run:  # inside the install
        raise UsageError("is the packaged config, not one to calibrate in place; valid: a "
                         "copy of your own (biped check-config --example op3 > my-robot.yaml, "
                         "then --config my-robot.yaml)", file=str(config.path), key="--config")
    # the emulated robot stands in the calibration pose (its servos at the config's offsets)
    chain = EmulatedChain.from_config(config, pose=Pose.CALIBRATION) if args.dry_run else None
    bus = open_robot_bus(config, backend_for(dry_run=args.dry_run), chain=chain,
                         device=args.port)  # else $BIPED_PORT, the config's
    with bus:
        calibrate(config, bus, stdin=sys.stdin, out=sys.stdout, err=sys.stderr,
                  write=not args.dry_run)
    return 0
