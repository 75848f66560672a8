#!/usr/bin/env python3
"""Benchmark of ``biped play``'s streaming loop on the emulated bus with wire timing.

The default robot (20 XM430-W350 and its OpenCR at id 200, Protocol 2.0, 2 Mbaud); each
frame is the whole loop of ``biped play``: sample the walk, map it, one sync write of every
goal, one read of every present position and one of the IMU (gyro and accelerometer, 12
bytes from the OpenCR), telemetry off, on the real clock (sleep, then spin to the deadline).
The bus time of a frame (the sync write, the reads, from the first byte out to the last
byte in, as the player waits for them) is measured per frame and compared with the cycle.

1. Highest rate held: short runs at rising rates (then a bisection) until frames overrun;
   compared with the rate the wire allows for the bytes one frame moves (counted at the port).
2. At 125 Hz (the ROBOTIS framework's 8 ms cycle) for ``--seconds`` (60 by default):
   lateness p50 / p99 / max, overruns, and CPU time per second of walking (this process:
   player, SDK and the in-process emulator; the emulator's own share is measured apart).

    python3 tools/bench_stream.py [--seconds 60] [--rate 125] [--sweep-seconds 2] [--mood normal]
"""

from __future__ import annotations

import argparse
import io
import os
import platform
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from biped.emulator import EmulatedChain  # noqa: E402
from biped.play.clock import RealClock, realtime_priority  # noqa: E402
from biped.play.session import PlayRequest, play  # noqa: E402
from biped.servo.config import load_config  # noqa: E402


@dataclass
class Run:
    rate_hz: float
    walk_frames: int
    overruns: int
    late_ms: np.ndarray  # lateness of every walk frame
    cpu_per_s: float  # process CPU seconds per second of walking
    emulator_cpu_per_s: float
    bytes_per_frame: float
    achieved_hz: float
    read_errors: int
    bus_ms: np.ndarray  # per walk frame: time in the sync write and the reads
    imu_ms: np.ndarray  # per walk frame: time in the IMU's read
    imu_errors: int


def _time_bus(bus, times: dict) -> None:
    """Add the time each frame spends in the bus's per-frame calls to ``times``."""
    for name in ("write_goals", "read_positions", "read_imu"):
        inner = getattr(bus, name)

        def timed(*a, _inner=inner, _name=name, **kw):
            t = time.perf_counter()
            try:
                return _inner(*a, **kw)
            finally:
                dt = time.perf_counter() - t
                times["bus"] += dt
                if _name == "read_imu":
                    times["imu"] += dt

        setattr(bus, name, timed)


def _instrument(emu: EmulatedChain) -> dict:
    """Count the CPU time the emulator spends computing answers (EmulatedChain.transmit)."""
    acc = {"cpu": 0.0}
    inner = emu.transmit

    def transmit(*a, **kw):
        t = time.process_time()
        try:
            return inner(*a, **kw)
        finally:
            acc["cpu"] += time.process_time() - t

    emu.transmit = transmit  # type: ignore[method-assign]
    return acc


REALTIME = True  # --no-realtime: as an ordinary user without the permission would run


def run_once(config, *, rate_hz: float, seconds: float, mood: str, read_every: int = 1,
             spin_s: float | None = None, device: str | None = None) -> Run:
    """One play of ``seconds``; on the in-process emulator, or on ``device`` (a virtual-bus)."""
    clock = RealClock() if spin_s is None else RealClock(spin_s)
    emu = None if device else EmulatedChain.from_config(config, wire_timing=True)
    acc = _instrument(emu) if emu is not None else {"cpu": 0.0}
    marks: dict = {}
    late: list[float] = []
    times = {"bus": 0.0, "imu": 0.0}
    bus_ms: list[float] = []
    imu_ms: list[float] = []

    def hook(player, stage, index):
        if "timed" not in marks:
            marks["timed"] = True
            _time_bus(player.bus, times)
        elif stage == "walk":
            bus_ms.append(times["bus"] * 1e3)
            imu_ms.append(times["imu"] * 1e3)
        times["bus"] = times["imu"] = 0.0
        if stage != "walk":
            if stage == "ramp_out" and "end" not in marks:
                marks["end"] = (time.monotonic(), time.process_time(), acc["cpu"], _bytes(player.bus))
            return
        late.append(player.stats.last_lateness)
        if "start" not in marks:
            marks["start"] = (time.monotonic(), time.process_time(), acc["cpu"], _bytes(player.bus))
            marks["frames0"] = player.stats.walk_frames
        marks["last"] = (time.monotonic(), time.process_time(), acc["cpu"], _bytes(player.bus))
        marks["frames"] = player.stats.walk_frames

    req = PlayRequest(mood=mood, dry_run=device is None, port=device, rate_hz=rate_hz,
                      speed=1.0, gait="paper",  # the figures in the README: the paper walk at its tempo
                      duration_s=seconds, read_every=read_every)
    # the loop as on a robot's adapter: `biped play` itself asks for SCHED_FIFO only there,
    # not on the emulated robot nor toward a pseudo-terminal (tools/bench_pty_share.py)
    with realtime_priority(REALTIME) as granted:
        clock.yielding = not granted
        result = play(req, out=io.StringIO(), err=io.StringIO(), emulated=emu, clock=clock,
                      on_frame=hook)
    if result.error is not None:
        raise SystemExit(f"bench: the play failed: {result.error}")
    (w0, c0, e0, b0), (w1, c1, e1, b1) = marks["start"], marks["last"]
    n = marks["frames"] - marks["frames0"]
    wall = max(w1 - w0, 1e-9)
    return Run(
        rate_hz=rate_hz,
        walk_frames=result.stats.walk_frames,
        overruns=result.stats.overruns,
        late_ms=np.array(late) * 1e3,
        cpu_per_s=(c1 - c0) / wall,
        emulator_cpu_per_s=(e1 - e0) / wall,
        bytes_per_frame=(b1 - b0) / max(n, 1),
        achieved_hz=result.stats.achieved_rate(),
        read_errors=result.stats.read_errors,
        bus_ms=np.array(bus_ms),
        imu_ms=np.array(imu_ms),
        imu_errors=result.stats.imu_errors,
    )


def _bytes(bus) -> int:
    port = bus.port
    return int(getattr(port, "tx_bytes", 0)) + int(getattr(port, "rx_bytes", 0))


def highest_rate(config, *, seconds: float, mood: str, start: float, wire_hz: float,
                 device: str | None = None) -> tuple[float, list[Run]]:
    """Highest rate with no overrun: steps up from ``start`` by 10 % of the wire rate, then bisects."""
    runs: list[Run] = []
    ok, bad = start, None
    rate = start
    while rate <= wire_hz * 1.2:
        r = run_once(config, rate_hz=rate, seconds=seconds, mood=mood, device=device)
        runs.append(r)
        if r.overruns:
            bad = rate
            break
        ok = rate
        rate = round(rate + 0.1 * wire_hz)
    if bad is not None:
        for _ in range(4):
            mid = round((ok + bad) / 2)
            if mid in (ok, bad):
                break
            r = run_once(config, rate_hz=mid, seconds=seconds, mood=mood, device=device)
            runs.append(r)
            if r.overruns:
                bad = mid
            else:
                ok = mid
    return ok, runs


def machine() -> str:
    cpu = "?"
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=False).stdout
        cpu = next((line.split(":", 1)[1].strip() for line in out.splitlines()
                    if line.startswith("Model name")), "?")
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} CPUs (nproc), Python {platform.python_version()}, {platform.system()}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, allow_abbrev=False,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=60.0, help="length of the 125 Hz hold run (default 60)")
    ap.add_argument("--rate", type=float, default=125.0, help="rate of the hold run (default 125)")
    ap.add_argument("--sweep-seconds", type=float, default=2.0, help="length of each sweep run (default 2)")
    ap.add_argument("--mood", default="normal")
    ap.add_argument("--no-sweep", action="store_true", help="only the hold run")
    ap.add_argument("--spin-ms", type=float, default=None, help="spin before each deadline (default: the player's)")
    ap.add_argument("--pty", action="store_true",
                    help="the emulated robot in its own process (biped virtual-bus --wire-timing) on a "
                         "pseudo-terminal, so this process's CPU is the player's alone")
    ap.add_argument("--no-realtime", action="store_true", help="do not ask for SCHED_FIFO")
    args = ap.parse_args(argv)
    global REALTIME
    REALTIME = not args.no_realtime
    config = load_config()
    server = None
    device = None
    if args.pty:
        server = subprocess.Popen([sys.executable, "-m", "biped", "virtual-bus", "--wire-timing"],
                                  cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        device = server.stdout.readline().strip()
    try:
        return _bench(args, config, device)
    finally:
        if server is not None:
            server.send_signal(signal.SIGINT)
            server.wait(timeout=10)


def _bench(args, config, device) -> int:
    print(f"machine: {machine()}")
    print(f"scheduling: {'SCHED_FIFO where permitted' if REALTIME else 'normal (--no-realtime)'}; "
          f"load average at start {os.getloadavg()[0]:.2f}")
    if device:
        print(f"emulated robot: biped virtual-bus --wire-timing on {device} (its own process)")
    else:
        print("emulated robot: in this process")
    imu = (f" and its {config.imu.model.name} IMU (id {config.imu.id}, read every frame)"
           if config.imu is not None else "")
    print(f"robot: {config.name}, {len(config.servos)} servos{imu}, Protocol "
          f"{config.bus.protocol:g}, {config.bus.baudrate} baud, wire timing on")

    spin = None if args.spin_ms is None else args.spin_ms / 1e3
    hold = run_once(config, rate_hz=args.rate, seconds=args.seconds, mood=args.mood, spin_s=spin,
                    device=device)
    byte_s = 10.0 / config.bus.baudrate
    wire_hz = 1.0 / (hold.bytes_per_frame * byte_s)
    p50, p99, mx = np.percentile(hold.late_ms, 50), np.percentile(hold.late_ms, 99), hold.late_ms.max()
    print(f"\nhold at {args.rate:g} Hz for {args.seconds:g} s: {hold.walk_frames} walk frames, "
          f"achieved {hold.achieved_hz:.2f} Hz")
    print(f"  lateness p50 {p50:.3f} ms, p99 {p99:.3f} ms, max {mx:.3f} ms; overruns {hold.overruns}; "
          f"read errors {hold.read_errors}, IMU read errors {hold.imu_errors}")
    cycle_ms = 1e3 / args.rate
    b50, b99, bmx = (np.percentile(hold.bus_ms, 50), np.percentile(hold.bus_ms, 99),
                     hold.bus_ms.max())
    print(f"  bus time per frame (sync write + reads): p50 {b50:.3f} ms, p99 {b99:.3f} ms, "
          f"max {bmx:.3f} ms = {100 * b99 / cycle_ms:.0f} % (p99) of the {cycle_ms:g} ms cycle; "
          f"of it the IMU's read p50 {np.percentile(hold.imu_ms, 50):.3f} ms")
    print(f"  CPU per second of walking: {hold.cpu_per_s * 100:.1f} % of one core "
          f"(of which the in-process emulator {hold.emulator_cpu_per_s * 100:.1f} %; "
          f"without it {100 * (hold.cpu_per_s - hold.emulator_cpu_per_s):.1f} %)")
    print(f"  bytes per frame on the wire: {hold.bytes_per_frame:.0f} "
          f"({hold.bytes_per_frame * byte_s * 1e3:.3f} ms at {config.bus.baudrate} baud): "
          f"the wire allows {wire_hz:.0f} Hz")
    if not args.no_sweep:
        best, runs = highest_rate(config, seconds=args.sweep_seconds, mood=args.mood,
                                  start=args.rate, wire_hz=wire_hz, device=device)
        print(f"\nsweep ({args.sweep_seconds:g} s per rate):")
        for r in sorted(runs, key=lambda r: r.rate_hz):
            print(f"  {r.rate_hz:6.0f} Hz: overruns {r.overruns:4d}, lateness p99 "
                  f"{np.percentile(r.late_ms, 99):.3f} ms, max {r.late_ms.max():.3f} ms, "
                  f"CPU {r.cpu_per_s * 100:.0f} %")
        print(f"highest rate held without overruns: {best:.0f} Hz = {100 * best / wire_hz:.0f} % "
              f"of the {wire_hz:.0f} Hz the wire allows")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
