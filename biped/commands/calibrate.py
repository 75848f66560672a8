"""``biped calibrate``: set the config's offsets from the robot posed in its zero pose."""

from __future__ import annotations

import argparse
import sys

from biped.commands._robot import add_robot_arguments

NAME = "calibrate"
HELP = "torque off, pose the robot in its zero pose, press Enter: the offsets go into the config"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_arguments(
        parser,
        config_help="robot config to update in place (default: $BIPED_CONFIG, else "
                    "./config/servos.yaml, else the shipped one)",
        dry_run_help="read the emulated robot (every servo at its rest pose) instead and show "
                     "the offsets it would give; the config is not written")


def run(args: argparse.Namespace) -> int:
    from biped.backends import backend_for, open_robot_bus
    from biped.play.calibration import calibrate
    from biped.errors import UsageError
    from biped.servo.config import ConfigSource, load_config

    config = load_config(args.config)
    if config.source is ConfigSource.PACKAGED and not args.dry_run:  # inside the install
        raise UsageError("is the packaged config, not one to calibrate in place; valid: a "
                         "copy of your own (biped check-config --example op3 > my-robot.yaml, "
                         "then --config my-robot.yaml)", file=str(config.path), key="--config")
    bus = open_robot_bus(config, backend_for(dry_run=args.dry_run),
                         device=args.port)  # else $BIPED_PORT, the config's
    with bus:
        # the emulated robot stands at its rest pose, not the zero pose: its "offsets"
        # would overwrite the config's real ones
        calibrate(config, bus, stdin=sys.stdin, out=sys.stdout, err=sys.stderr,
                  write=not args.dry_run)
    return 0
