"""``biped scan``: what answers on the servo bus, as a table (id, model, firmware, config).

With an OpenCR in the config (the OP3's IMU, which switches the servos' power) the power is
switched on first, as ROBOTIS's tools do, and the scan says so; the IMU is a row of the
table, and listed as MISSING when it does not answer.

When nothing answers, the other protocol and the common baud rates are tried and the error
says which one the servos answer at (or what to check); exit 4.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
from types import SimpleNamespace

from biped import validate
from biped.commands._robot import add_robot_arguments
from biped.errors import ConfigError

NAME = "scan"
HELP = "list the servos on the bus: id, model number and name, firmware, configured joint"

DEFAULT_BAUD = 57600  # the factory baud rate of X series servos, used without a config
DEFAULT_PROTOCOL = 2.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--baud", metavar="N", help="baud rate (default: the config's)")
    parser.add_argument("--protocol", choices=("1.0", "2.0"), help="protocol (default: the config's)")
    add_robot_arguments(parser, dry_run_help="scan the emulated robot of the config (set up as "
                                             "the config says, whatever --baud and --protocol)")


def _robot_config(args: argparse.Namespace):
    """The config of the robot on the bus: the config file, or without one (and a port
    given) a bare port at the factory defaults."""
    from biped.bus import PORT_ENV
    from biped.servo.config import BusConfig, load_config

    try:
        return load_config(args.config)
    except ConfigError:
        port = args.port or os.environ.get(PORT_ENV)
        if args.config or args.dry_run or not port:
            raise
        return SimpleNamespace(
            bus=BusConfig(port=port, baudrate=DEFAULT_BAUD, protocol=DEFAULT_PROTOCOL),
            servos=(),
            imu=None,
        )


def _scan_config(args: argparse.Namespace, config):
    """``config`` with the bus settings of the command line (--baud, --protocol, --port)."""
    changes = {}
    if args.baud is not None:
        changes["baudrate"] = validate.baud_rate(args.baud)
    if args.protocol is not None:
        changes["protocol"] = float(args.protocol)
    if args.port is not None:
        changes["port"] = args.port
    if not changes:
        return config
    bus = dataclasses.replace(config.bus, **changes)
    return (dataclasses.replace(config, bus=bus) if dataclasses.is_dataclass(config)
            else SimpleNamespace(bus=bus, servos=config.servos, imu=config.imu))


def format_table(rows, config_servos, imu=None) -> list[str]:
    """The lines of the scan table; configured servos (and the config's IMU) that did not
    answer are listed after."""
    by_id = {s.id: s for s in config_servos}
    lines = [f"{'id':>3}  {'model':<14} {'number':>6}  {'firmware':>8}  config"]
    for r in rows:
        spec = by_id.get(r.id)
        if imu is not None and r.id == imu.id:
            note = ("imu" if r.model_number == imu.model.number
                    else f"imu: config says {imu.model.name}")
        elif spec is None:
            note = "not in the config"
        elif spec.model.number != r.model_number:
            note = f"{spec.joint}: config says {spec.model.name}"
        else:
            note = spec.joint
        fw = "-" if r.firmware is None else str(r.firmware)
        lines.append(f"{r.id:>3}  {r.model_name:<14} {r.model_number:>6}  {fw:>8}  {note}")
    found = {r.id for r in rows}
    for s in config_servos:
        if s.id not in found:
            lines.append(f"{s.id:>3}  {'-':<14} {'-':>6}  {'-':>8}  {s.joint}: MISSING ({s.model.name})")
    if imu is not None and imu.id not in found:
        lines.append(f"{imu.id:>3}  {'-':<14} {'-':>6}  {'-':>8}  imu: MISSING ({imu.model.name})")
    return lines


def run(args: argparse.Namespace) -> int:
    from biped.backends import Backend, backend_for, open_port
    from biped.bus import open_bus

    robot = _robot_config(args)
    config = _scan_config(args, robot)  # checked before anything is opened
    backend = backend_for(dry_run=args.dry_run)
    # the emulated robot is the config's as written; the scan uses the command line's settings
    port = open_port(robot if backend is Backend.EMULATED else config, backend, device=args.port)
    bus = open_bus(config, port, hold=True)
    where = "emulated robot" if backend is Backend.EMULATED else bus.port_name
    try:
        said = bus.power_servos()
        if said is not None:
            print(said)
        rows = bus.scan_details()
        elapsed_ms = bus.stats.last_scan_s * 1000.0
        if not rows:
            raise bus.nothing_answers([s.id for s in config.servos] or None)
    finally:
        bus.close()
    for line in format_table(rows, config.servos, getattr(config, "imu", None)):
        print(line)
    print(f"{len(rows)} device(s) answered in {elapsed_ms:.1f} ms on {where} "
          f"(Protocol {config.bus.protocol:.1f}, {config.bus.baudrate} baud)")
    return 0
