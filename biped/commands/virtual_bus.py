"""``biped virtual-bus``: the emulated robot of a config on a pseudo-terminal.

Prints the device path (e.g. ``/dev/pts/5``) on stdout, then serves until SIGINT (exit 130,
as ``biped play``) or SIGTERM (exit 0); ``biped play --port /dev/pts/5`` or any Dynamixel
program can open that device.  Bytes take their time on the wire and each servo answers
after its Return Delay Time, as on a robot, unless ``--no-wire-timing``.

A config with an IMU (the OP3's OpenCR, id 200) serves it too: its gyro and accelerometer
read a robot standing still (with ``--sim``: the simulated torso).  ``--power off`` starts
with the servos' power off, as a real OpenCR may: only the OpenCR answers until a write of 1
to its address 24 (what ROBOTIS's tools and biped do first); by default the servos answer at
once, for programs that do not know the OpenCR.
"""

from __future__ import annotations

import argparse
import signal
import sys

NAME = "virtual-bus"
HELP = "serve the config's robot as emulated servos on a pseudo-terminal, print its path"

EXIT_INTERRUPTED = 130


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", metavar="FILE",
                        help="servo config (default: $BIPED_CONFIG or config/servos.yaml)")
    timing = parser.add_mutually_exclusive_group()
    timing.add_argument("--wire-timing", dest="wire_timing", action="store_true", default=True,
                        help="bytes take 10 bits at the baud rate and servos answer after "
                             "their return delay time, as on a real bus (the default)")
    timing.add_argument("--no-wire-timing", dest="wire_timing", action="store_false",
                        help="answer at once, as fast as the machine can")
    parser.add_argument("--pose", choices=("rest", "home", "calibration", "zero"),
                        default="rest",
                        help="where the servos stand at start: rest (default: the config's "
                             "rest pose), home (the T pose, every servo at its zero position: "
                             "ROBOTIS's zero pose; zero says the same) or calibration "
                             "(standing straight, arms hanging: what biped calibrate reads)")
    parser.add_argument("--power", choices=("on", "off"), default="on",
                        help="the servos' power at start, with an OpenCR in the config (its "
                             "address 24): off keeps every servo silent until 1 is written "
                             "there (default: on, the servos answer at once)")
    parser.add_argument("--sim", action="store_true",
                        help="the servos move a simulated robot (MuJoCo, extra sim): it stands "
                             "on a floor in its rest pose, held until a servo's torque goes on, "
                             "and falls if what it is sent would fell it")


def run(args: argparse.Namespace) -> int:
    from biped.emulator import EmulatedChain
    from biped.emulator.pty import serve_pty
    from biped.servo.config import load_config

    config = load_config(args.config)
    power = args.power == "on"
    if not power and config.imu is None:
        from biped.errors import UsageError

        raise UsageError("off needs an IMU that switches the servos' power in the config "
                         "(imu: {id: 200, model: OpenCR}); valid: --power on",
                         key="--power")
    if args.sim:
        import time

        from biped.servo.poses import Pose
        from biped.sim.robot import SimRobot

        pose = {Pose.REST: None, Pose.HOME: [0.0] * len(config.servos),
                Pose.CALIBRATION: [s.offset_deg for s in config.servos]}[Pose.parse(args.pose)]
        bus = SimRobot.from_config(config, clock=time.monotonic, wire_timing=args.wire_timing,
                                   pose=pose, power=power).chain
    else:
        # nothing reads a goal history here: keep none, so a day of serving keeps its memory
        bus = EmulatedChain.from_config(config, wire_timing=args.wire_timing, pose=args.pose,
                                        history=0, power=power)

    def note(text: str) -> None:
        print(f"biped virtual-bus: note: {text}", file=sys.stderr, flush=True)

    path, stop = serve_pty(bus, thread=False, note=note)
    server = stop.server  # type: ignore[attr-defined]
    signals: list[int] = []

    def on_signal(signum, frame):  # noqa: ARG001
        signals.append(signum)
        stop()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    ids = ", ".join(str(i) for i in bus.ids)
    models = sorted({s.model.name for s in bus.servos})
    print(path, flush=True)
    print(f"biped virtual-bus: {config.name}: {len(bus.servos)} servo(s) "
          f"({', '.join(models)}), ids {ids}, Protocol {bus.protocol}, {bus.baudrate} baud"
          f"{', wire timing' if bus.wire_timing else ', no wire timing'}"
          + "".join(f"; {d.model.name} at id {d.id}, servo power "
                    f"{'on' if d.power else 'off until its address 24 is set to 1'}"
                    for d in bus.devices)
          + "; stop with Ctrl-C",
          file=sys.stderr, flush=True)
    server.serve()
    return EXIT_INTERRUPTED if signal.SIGINT in signals else 0
