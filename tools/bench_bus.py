#!/usr/bin/env python3
"""Benchmark of biped.bus on the emulated servos with wire timing (bytes take 10 bits each).

For each case: the time :meth:`DynamixelBus.scan` takes to find every configured servo, and
the time of one frame (one sync write of every goal position plus one read of every present
position) against the wire time of the bytes that frame actually moved (counted at the port).
The ratio frame / wire is the figure: 1.0 would be a host that costs nothing.

    python3 tools/bench_bus.py [--frames 300] [--scans 20]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import platform
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from biped.bus import open_bus  # noqa: E402
from biped.emulator import EmulatedChain, TimedEmulatedPortHandler  # noqa: E402
from biped.servo.config import load_config  # noqa: E402
from biped.servo.models import model_by_name  # noqa: E402


def at_baud(config, baudrate: int):
    return dataclasses.replace(config, bus=dataclasses.replace(config.bus, baudrate=baudrate))


@dataclasses.dataclass(frozen=True)
class Row:
    case: str
    servos: int
    protocol: float
    baudrate: int
    read: str
    scan_ms: float
    scan_prepared_ms: float
    sdk_scan_ms: float | None
    frame_ms: float
    wire_ms: float
    retries: int

    @property
    def ratio(self) -> float:
        return self.frame_ms / self.wire_ms

    @property
    def max_hz(self) -> float:
        return 1000.0 / self.frame_ms


def bench(case: str, config, *, frames: int, scans: int, fast: bool = True,
          read_wait_ms: float = 0.0) -> Row:
    emulated = EmulatedChain.from_config(config, wire_timing=True)
    bus = open_bus(config, TimedEmulatedPortHandler(emulated))
    port = bus.port
    # 0: reads poll as the SDK's own do, so the figures are the bus's transactions alone;
    # a waiting read adds the in-process emulator's sleep overshoot (tens of microseconds
    # per read, far more than a real port's select wake-up)
    port.set_read_wait(read_wait_ms / 1000.0)
    if not fast:
        bus._fast = False  # measure the normal sync read on the same servos
    try:
        scan_times = []
        for _ in range(scans):
            t0 = time.perf_counter()
            found = bus.scan(expected=bus.ids)
            scan_times.append(time.perf_counter() - t0)
            if set(found) != set(bus.ids):
                raise SystemExit(f"{case}: scan found {sorted(found)}, expected {bus.ids}")
        sdk_ms = None
        if config.bus.protocol == 2.0:  # the SDK's own broadcastPing, for comparison
            t0 = time.perf_counter()
            sdk_found, _ = bus.ph.broadcastPing(port)
            sdk_ms = (time.perf_counter() - t0) * 1000.0
            if set(sdk_found) != set(bus.ids):
                raise SystemExit(f"{case}: SDK broadcastPing found {sorted(sdk_found)}")
        bus.prepare()  # return delay time 0 from here on
        prepared = []
        for _ in range(scans):
            t0 = time.perf_counter()
            bus.scan(expected=bus.ids)
            prepared.append(time.perf_counter() - t0)
        bus.set_torque(True)
        rest = bus.read_positions()
        tx0, rx0 = port.tx_bytes, port.rx_bytes
        t0 = time.perf_counter()
        for k in range(frames):
            bus.write_goals(rest + int(round(8 * math.sin(k / 10.0))))
            bus.read_positions()
        elapsed = time.perf_counter() - t0
        moved = (port.tx_bytes - tx0) + (port.rx_bytes - rx0)
        wire_s = moved * 10.0 / config.bus.baudrate
        if config.bus.protocol == 1.0:
            read = "bulk" if all(s.model.name.startswith("MX") for s in config.servos) else "per servo"
        else:
            read = "fast sync" if bus.stats.fast_sync_read else "sync"
        return Row(case, len(bus.ids), config.bus.protocol, config.bus.baudrate, read,
                   statistics.median(scan_times) * 1000.0, statistics.median(prepared) * 1000.0,
                   sdk_ms, elapsed / frames * 1000.0,
                   wire_s / frames * 1000.0, bus.stats.retries)
    finally:
        bus.close()


def cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0], allow_abbrev=False)
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--scans", type=int, default=20)
    parser.add_argument("--config", default=str(ROOT / "config" / "servos.yaml"))
    parser.add_argument("--ax-config", default=str(ROOT / "config" / "examples" / "bioloid-ax12.yaml"))
    parser.add_argument("--mx", action="store_true", help="also MX-28 on Protocol 1.0 (bulk read)")
    parser.add_argument("--read-wait-ms", type=float, default=0.0,
                        help="let each read wait for its bytes, as biped's ports do by default "
                             "(default 0: poll, the bus's own cost without the emulator's sleeps)")
    args = parser.parse_args(argv)

    op3 = load_config(args.config)
    cases = [
        (f"{len(op3.servos)} x {op3.servos[0].model.name}", op3),
        (f"{len(op3.servos)} x {op3.servos[0].model.name}", at_baud(op3, 1_000_000)),
    ]
    if Path(args.ax_config).exists():
        ax = load_config(args.ax_config)
        cases.append((f"{len(ax.servos)} x {ax.servos[0].model.name}", at_baud(ax, 1_000_000)))
    else:
        print(f"(skipping the AX-12A case: {args.ax_config} not found)")
    if args.mx:  # MX-28 on Protocol 1.0: the bulk read the SDK's GroupBulkRead cannot do there
        mx = model_by_name("MX-28(1.0)")
        cfg = at_baud(op3, 1_000_000)
        cfg = dataclasses.replace(cfg, bus=dataclasses.replace(cfg.bus, protocol=1.0),
                                  servos=tuple(dataclasses.replace(s, model=mx) for s in cfg.servos))
        cases.append((f"{len(cfg.servos)} x {mx.name}", cfg))

    kw = dict(frames=args.frames, scans=args.scans, read_wait_ms=args.read_wait_ms)
    rows = [bench(name, cfg, **kw) for name, cfg in cases]
    rows.insert(1, bench(cases[0][0], cases[0][1], fast=False, **kw))
    print(f"machine: {os.cpu_count()} CPUs, {cpu_name()}, Python {platform.python_version()}")
    print(f"emulated bus with wire timing; {args.frames} frames, scan = median of {args.scans} "
          "(first at the factory return delay of 0.5 ms, then after prepare); reads "
          + (f"wait up to {args.read_wait_ms:g} ms" if args.read_wait_ms > 0 else "poll (as the SDK's)"))
    head = (f"| {'case':<18} | proto | {'baud':>9} | {'read':<9} | scan ms | scan ms, delay 0 "
            f"| SDK broadcastPing ms | frame ms | wire ms | frame/wire | max Hz | retries |")
    print(head)
    print("|" + "|".join("-" * (len(c)) for c in head.split("|")[1:-1]) + "|")
    for r in rows:
        sdk = "-" if r.sdk_scan_ms is None else f"{r.sdk_scan_ms:.1f}"
        print(f"| {r.case:<18} | {r.protocol:>5.1f} | {r.baudrate:>9} | {r.read:<9} | {r.scan_ms:>7.2f} "
              f"| {r.scan_prepared_ms:>16.2f} | {sdk:>20} | {r.frame_ms:>8.3f} | {r.wire_ms:>7.3f} | {r.ratio:>10.2f} | {r.max_hz:>6.0f} | {r.retries:>7} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
