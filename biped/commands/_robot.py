"""The options every command that talks to the robot shares: which config, and which bus
(a serial device, or the emulated robot of the config)."""

from __future__ import annotations

import argparse

CONFIG_HELP = ("robot config (default: $BIPED_CONFIG, else ./config/servos.yaml, else the "
               "shipped OP3 config)")
PORT_HELP = "serial device (default: $BIPED_PORT, else the config's bus.port)"


def add_robot_arguments(parser: argparse.ArgumentParser, *, config_help: str = CONFIG_HELP,
                        dry_run_help: str, sim_help: str | None = None) -> None:
    """``--config FILE`` and one of ``--port DEVICE`` / ``--dry-run``."""
    parser.add_argument("--config", metavar="FILE", help=config_help)
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--port", metavar="DEVICE", help=PORT_HELP)
    where.add_argument("--dry-run", action="store_true", help=dry_run_help)
    if sim_help is not None:
        where.add_argument("--sim", action="store_true", help=sim_help)
