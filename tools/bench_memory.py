#!/usr/bin/env python3
"""Benchmark: the memory (RSS) of ``biped virtual-bus`` and of ``biped play --dry-run`` over a
long walk, sampled, to show it stays flat (a stand-in for a robot must run for a day).

- ``play``: ``biped play --dry-run --duration S`` on the default robot (20 XM430-W350).
  With ``--fast`` it runs ``--fast`` (the walk and the emulated servos on a virtual clock:
  every frame of the hour is computed, mapped, written and read, with no waiting).
- ``virtual-bus``: ``biped virtual-bus`` serving the default robot; this process is the
  client, the plain SDK doing what ``biped play`` does each frame: one sync write of 20 goals
  (a walk-like sweep) and one sync read of 20 present positions.  At 125 Hz on the real clock;
  with ``--fast`` the hour's 450 000 frames go back to back and the server runs with
  ``--no-wire-timing`` (the bytes of a frame are the same; only the waiting goes).

The RSS (``VmRSS`` of ``/proc/PID/status``) is sampled every ``--sample-s`` seconds of wall
time.  Growth is the last sample minus the first one taken after the warm-up (the first
5 % of the run: imports, first allocations, the ring of goals filling).

    python3 tools/bench_memory.py [--minutes 60] [--fast] [--sample-s 10]
                                  [--only play|virtual-bus] [--root DIR]
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import select
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RATE_HZ = 125


def rss_kb(pid: int) -> int | None:
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        return None
    return None


class Sampler:
    def __init__(self, pid: int, every_s: float, name: str = "") -> None:
        self.pid, self.every_s, self.name = pid, every_s, name
        self.t0 = time.monotonic()
        self.next = self.t0
        self.samples: list[tuple[float, float, int]] = []  # (wall s, walk s, kB)

    def maybe(self, walk_s: float) -> None:
        now = time.monotonic()
        if now >= self.next:
            kb = rss_kb(self.pid)
            if kb is not None:
                self.samples.append((now - self.t0, walk_s, kb))
                print(f"  [{self.name}] wall {now - self.t0:7.0f} s  RSS {kb / 1024:7.1f} MB",
                      flush=True)  # as it goes, so a cut run still says something
            self.next = now + self.every_s


def report(name: str, samples: list[tuple[float, float, int]], walk_total_s: float) -> None:
    print(f"\n{name}: {len(samples)} samples of RSS")
    print(f"  {'wall s':>8} {'walk s':>8} {'RSS MB':>8}")
    step = max(1, len(samples) // 12)
    for wall, walk, kb in samples[::step] + ([samples[-1]] if len(samples) % step != 1 else []):
        print(f"  {wall:8.0f} {walk:8.0f} {kb / 1024:8.1f}")
    warm = [s for s in samples if s[1] >= 0.05 * walk_total_s] or samples
    first, last = warm[0][2], samples[-1][2]
    peak = max(kb for _, _, kb in warm)
    print(f"  after warm-up: {first / 1024:.1f} MB; end: {last / 1024:.1f} MB; "
          f"peak {peak / 1024:.1f} MB; growth {(last - first) / 1024:+.2f} MB over "
          f"{walk_total_s / 60:.0f} min of walking")


def bench_play(root: Path, seconds: float, fast: bool, sample_s: float) -> None:
    cmd = [sys.executable, "-m", "biped", "play", "--dry-run", "--mood", "normal",
           "--duration", str(seconds), "--no-realtime"] + (["--fast"] if fast else [])
    env = {k: v for k, v in os.environ.items() if k != "BIPED_CONFIG"}
    proc = subprocess.Popen(cmd, cwd=root, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    sampler = Sampler(proc.pid, sample_s, "play")
    while proc.poll() is None:
        # the walk time is not visible from outside: spread it over the wall time afterwards
        sampler.maybe(float("nan"))
        time.sleep(min(sample_s, 1.0))
    err = proc.stderr.read()
    wall = time.monotonic() - sampler.t0
    samples = [(w, seconds * w / wall, kb) for w, _, kb in sampler.samples]
    print(f"\nplay: {' '.join(cmd[1:])}\n  exit {proc.returncode}, {wall:.0f} s wall; "
          + (err.strip().splitlines() or [""])[-1][:160])
    report("play --dry-run" + (" --fast" if fast else ""), samples, seconds)


def bench_virtual_bus(root: Path, seconds: float, fast: bool, sample_s: float) -> None:
    import dynamixel_sdk as sdk

    cmd = [sys.executable, "-m", "biped", "virtual-bus"] + (["--no-wire-timing"] if fast else [])
    env = {k: v for k, v in os.environ.items() if k != "BIPED_CONFIG"}
    proc = subprocess.Popen(cmd, cwd=root, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    ready, _, _ = select.select([proc.stdout], [], [], 30)
    path = proc.stdout.readline().strip()
    port = sdk.PortHandler(path)
    assert port.openPort() and port.setBaudRate(2_000_000)
    ph = sdk.PacketHandler(2.0)
    ids = range(1, 21)
    for sid in ids:
        ph.write1ByteTxRx(port, sid, 64, 1)
    write = sdk.GroupSyncWrite(port, ph, 116, 4)
    read = sdk.GroupSyncRead(port, ph, 132, 4)
    for sid in ids:
        read.addParam(sid)
    frames = int(seconds * RATE_HZ)
    sampler = Sampler(proc.pid, sample_s, "virtual-bus")
    failures = 0
    t_next = time.monotonic()
    for k in range(frames):
        phase = 2 * math.pi * k / RATE_HZ  # a 1 s gait cycle
        write.clearParam()
        for sid in ids:
            goal = 2048 + int(300 * math.sin(phase + sid))
            write.addParam(sid, list(goal.to_bytes(4, "little")))
        write.txPacket()
        if read.txRxPacket() != sdk.COMM_SUCCESS:
            failures += 1
        sampler.maybe(k / RATE_HZ)
        if not fast:
            t_next += 1.0 / RATE_HZ
            pause = t_next - time.monotonic()
            if pause > 0:
                time.sleep(pause)
    sampler.maybe(frames / RATE_HZ)
    sampler.next = 0.0
    sampler.maybe(frames / RATE_HZ)
    port.closePort()
    proc.terminate()
    proc.wait(timeout=10)
    wall = time.monotonic() - sampler.t0
    print(f"\nvirtual-bus: {' '.join(cmd[1:])}; client: the SDK, {frames} frames "
          f"(sync write + sync read of 20), {failures} failed reads, {wall:.0f} s wall")
    report("virtual-bus" + (" --no-wire-timing, frames back to back" if fast else ""),
           sampler.samples, seconds)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0], allow_abbrev=False)
    ap.add_argument("--minutes", type=float, default=60.0, help="minutes of walking")
    ap.add_argument("--fast", action="store_true", help="the hour on a virtual clock / back "
                    "to back (see the module text)")
    ap.add_argument("--sample-s", type=float, default=10.0, help="wall seconds between samples")
    ap.add_argument("--only", choices=("play", "virtual-bus"))
    ap.add_argument("--root", type=Path, default=ROOT,
                    help="checkout to run (to compare with another version)")
    args = ap.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Linux {platform.release()}, Python {platform.python_version()}; root {args.root}")
    seconds = args.minutes * 60.0
    if args.only in (None, "play"):
        bench_play(args.root, seconds, args.fast, args.sample_s)
    if args.only in (None, "virtual-bus"):
        bench_virtual_bus(args.root, seconds, args.fast, args.sample_s)


if __name__ == "__main__":
    main()
