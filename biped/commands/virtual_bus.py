"""``biped virtual-bus``: the emulated robot of a config on a pseudo-terminal.

Prints the device path (e.g. ``/dev/pts/5``) on stdout, then serves until SIGINT/SIGTERM;
``biped play --port /dev/pts/5`` or any Dynamixel program can open that device.
"""

from __future__ import annotations

import argparse
import signal
import sys

NAME = "virtual-bus"
HELP = "serve the config's robot as emulated servos on a pseudo-terminal, print its path"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", metavar="FILE",
                        help="servo config (default: $BIPED_CONFIG or config/servos.yaml)")
    parser.add_argument("--wire-timing", action="store_true",
                        help="bytes take 10 bits at the baud rate and servos answer after "
                             "their return delay time, as on a real bus")
    parser.add_argument("--pose", choices=("rest", "zero"), default="rest",
                        help="where the servos stand at start (default: rest)")


def run(args: argparse.Namespace) -> int:
    from biped.emulator import EmulatedChain
    from biped.emulator.pty import serve_pty
    from biped.servo.config import load_config

    config = load_config(args.config)
    bus = EmulatedChain.from_config(config, wire_timing=args.wire_timing, pose=args.pose)
    path, stop = serve_pty(bus, thread=False)
    server = stop.server  # type: ignore[attr-defined]

    def on_signal(signum, frame):  # noqa: ARG001
        stop()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    ids = ", ".join(str(i) for i in bus.ids)
    models = sorted({s.model.name for s in bus.servos})
    print(path, flush=True)
    print(f"biped virtual-bus: {config.name}: {len(bus.servos)} servo(s) "
          f"({', '.join(models)}), ids {ids}, Protocol {bus.protocol}, {bus.baudrate} baud"
          f"{', wire timing' if bus.wire_timing else ''}; stop with Ctrl-C",
          file=sys.stderr, flush=True)
    server.serve()
    return 0
