"""Which body ``biped dump`` and ``biped plot`` walk: one rule for both, said once here.

The proportions are ``--proportions NAME`` if given; else those of the robot config
whenever a robot config is used -- ``--config FILE``, ``--space servo`` (the servos' view)
or ``--speed auto`` (the robot's tempo), the default config then being ``$BIPED_CONFIG``,
else ``./config/servos.yaml``, else the packaged OP3 config; else human.
"""

from __future__ import annotations

import argparse
from typing import Any

PROPORTIONS_HELP = ("body proportions: human, op3 or another known name (default: the robot "
                    "config's when one is used -- --config, --space servo or --speed auto "
                    "-- else human)")
CONFIG_HELP = ("robot config: its servos for --space servo, its tempo for --speed auto and, "
               "unless --proportions is given, its proportions (default: $BIPED_CONFIG, else "
               "./config/servos.yaml, else the packaged OP3 config)")


def add_body_arguments(parser: argparse.ArgumentParser) -> None:
    """``--proportions NAME`` and ``--config FILE``, with the rule in their help."""
    parser.add_argument("--proportions", default=None, metavar="NAME", help=PROPORTIONS_HELP)
    parser.add_argument("--config", default=None, metavar="FILE", help=CONFIG_HELP)


def uses_robot(args: Any) -> bool:
    """Whether the options call for a robot config (see the module's rule)."""
    return (getattr(args, "config", None) is not None
            or getattr(args, "space", "joint") == "servo"
            or getattr(args, "speed", None) == "auto")


def resolve_proportions(args: Any):
    """The :class:`~biped.synthesis.proportions.Proportions` the rule gives."""
    from biped.synthesis.proportions import load_proportions

    if getattr(args, "proportions", None):
        return load_proportions(args.proportions)
    if uses_robot(args):
        from biped.servo.config import load_config

        return load_config(args.config).proportions
    return load_proportions("human")
