"""``biped check-config [FILE]``: validate a servo config and print its servos;
``biped check-config --example NAME``: print a packaged config to start a robot's own from."""

from __future__ import annotations

import argparse
import sys

from biped.servo.config import (ConfigSource, RobotConfig, load_config, packaged_config,
                                packaged_config_names)
from biped.servo.mapping import ServoMap

NAME = "check-config"
HELP = "validate a servo config and print its servos, or print a packaged one to start from"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    what = parser.add_mutually_exclusive_group()
    what.add_argument("file", nargs="?", metavar="FILE",
                      help="the config to check (default: $BIPED_CONFIG, else "
                           "./config/servos.yaml, else the packaged OP3 config)")
    what.add_argument("--example", metavar="NAME", choices=packaged_config_names(),
                      help="print the packaged config NAME (" + ", ".join(packaged_config_names())
                           + ") to copy and edit: biped check-config --example op3 > my-robot.yaml")


def run(args: argparse.Namespace) -> int:
    if args.example:
        sys.stdout.write(packaged_config(args.example).read_text(encoding="utf-8"))
        return 0
    config = load_config(args.file or None)
    smap = ServoMap(config)
    sys.stdout.write(format_table(config, smap))
    return 0


def format_table(config: RobotConfig, smap: ServoMap) -> str:
    """The servo table printed by check-config."""
    b = config.bus
    head = [f"{config.path}: valid" + _source_note(config.source),
            f"robot {config.name}: {len(config.servos)} servos on {b.port}, "
            f"Protocol {b.protocol:.1f}, {b.baudrate} baud",
            f"proportions: {config.proportions.name}",
            f"not driven: {len(config.not_driven)} skeleton dofs",
            imu_line(config),
            ""]
    cols = ("joint", "id", "model", "follows", "sign", "offset", "limits deg",
            "limits steps", "in use deg", "rest", "speed")
    rows = []
    for i, s in enumerate(config.servos):
        rows.append((
            s.joint, str(s.id), s.model.name, s.dof or "(holds offset)",
            "+1" if s.sign > 0 else "-1", f"{s.offset_deg:g}",
            f"{s.min_deg:g}..{s.max_deg:g}", f"{s.min_position}..{s.max_position}",
            f"{smap.lower_deg[i]:g}..{smap.upper_deg[i]:g}",
            f"{s.rest_deg:g}", f"{s.speed_limit_dps:g}/s"))
    widths = [max(len(c), *(len(r[k]) for r in rows)) for k, c in enumerate(cols)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(cols, widths)).rstrip(),
             "  ".join("-" * w for w in widths)]
    lines += ["  ".join(v.ljust(w) for v, w in zip(r, widths)).rstrip() for r in rows]
    foot = ["", "limits deg: the servo's angle from its zero position (XM430 2048, AX-12A 512); "
            "in use: also within the model's range and the skeleton's range of the dof."]
    return "\n".join(head + lines + foot) + "\n"


def imu_line(config: RobotConfig) -> str:
    """What the config says of the IMU on the bus."""
    imu = config.imu
    if imu is None:
        return "imu: none"
    power = (f"; it switches the servos' power (address 24), switched on before scan, play "
             "and calibrate" if imu.switches_power else "")
    return (f"imu: {imu.model.name} (model {imu.model.number}) at id {imu.id}, read every "
            f"frame{power}")


def _source_note(source: ConfigSource | None) -> str:
    if source is ConfigSource.ENV:
        return " (named by $BIPED_CONFIG)"
    if source is ConfigSource.PACKAGED:
        return (" (the packaged OP3 config; to make your own: "
                "biped check-config --example op3 > my-robot.yaml)")
    return ""
