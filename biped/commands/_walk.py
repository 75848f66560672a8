"""Which body and which walk ``biped dump`` and ``biped plot`` draw: one rule for both,
said once here.

The proportions are ``--proportions NAME`` if given; else those of the robot config
whenever a robot config is used -- ``--config FILE``, ``--space servo`` (the servos' view)
or ``--speed auto`` (the robot's tempo), the default config then being ``$BIPED_CONFIG``,
else ``./config/servos.yaml``, else the packaged OP3 config; else human.
"""

from __future__ import annotations

import argparse
from typing import Any

from biped import defaults
from biped.errors import UsageError

Gait = defaults.Gait

#: what --gait says in dump (plot says it with its "both" and --zmp)
GAIT_HELP = ("robot: the balanced walk `biped play` sends by default, planned for the "
             "config's body (servo space only); paper: exactly the paper's walk (default: "
             "robot with --space servo, else paper)")

#: options that shape the paper's walk only: refused with --gait robot, whose walk is
#: planned for the config's body at the robot's tempo (--speed replaces the tempo factor)
PAPER_ONLY = ("--proportions", "--period", "--interp", "--nearest-reach")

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


def default_gait(args: Any) -> str:
    """--gait as given, else robot in servo space (what ``biped play`` sends) and paper
    otherwise."""
    gait = getattr(args, "gait", None)
    if gait is not None:
        return gait
    return Gait.ROBOT.value if getattr(args, "space", "joint") == "servo" else Gait.PAPER.value


def check_robot_options(args: Any) -> None:
    """With the robot gait, an option that only shapes the paper's walk is refused, one
    line naming it."""
    given = {"--proportions": getattr(args, "proportions", None) is not None,
             "--period": getattr(args, "period", None) is not None,
             "--interp": getattr(args, "interp", "linear") != "linear",
             "--nearest-reach": bool(getattr(args, "nearest_reach", False))}
    for key in PAPER_ONLY:
        if given[key]:
            raise UsageError("shapes the paper's walk; the robot gait is planned for the "
                             "config's body at the robot's tempo (--speed sets its tempo "
                             "factor); valid: with --gait paper", key=key)


def robot_speed_option(args: Any) -> defaults.Speed:
    """--speed for the robot gait: "auto" (the default, the body's tempo factor) or the
    tempo factor itself, as ``biped play --gait robot`` takes it."""
    from biped.validate import speed

    value = getattr(args, "speed", None)
    return speed(defaults.SPEED if value is None else value)
