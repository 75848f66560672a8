#!/usr/bin/env python3
"""Benchmark: ``biped play`` and the emulated bus it plays on sharing this machine.

``biped virtual-bus`` (wire timing) serves the OP3 on a pseudo-terminal in its own process;
``biped play --port`` walks on it in real time, as the tests and a rehearsal on the
virtual bus do.  Two ways of waiting for a frame's deadline are compared, each with and
without ``--load N`` busy processes beside them (another job on the machine):

- ``fifo-spin``: what the player did before: real-time priority (``SCHED_FIFO``, where
  permitted: root, CAP_SYS_NICE or an rtprio limit) and a spin before each deadline that
  gives nothing away;
- ``spin``: no real-time priority, the same spin;
- ``player``: what it does now: no real-time priority toward a pseudo-terminal, and a spin
  that yields the processor at every turn.

A loaded machine is set up with ``--load N`` busy processes at this process's niceness.
Per run: reads that failed after the bus's retries, transactions retried (each a read the
emulator answered too late), overruns and the lateness of the frames (p50 / p99 / max).

    nice -n 15 python3 tools/bench_pty_share.py [--seconds 10] [--load 2] [--mood normal]
"""

from __future__ import annotations

import argparse
import io
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from biped.play.clock import RealClock, realtime_priority  # noqa: E402
from biped.play.session import PlayRequest, play  # noqa: E402

BUSY = "while True: pass"


@dataclass
class Result:
    mode: str
    load: int
    realtime: bool  # SCHED_FIFO held during the walk
    frames: int
    read_errors: int
    retried: int
    overruns: int
    late_ms: np.ndarray

    def line(self) -> str:
        p50, p99, mx = (np.percentile(self.late_ms, q) for q in (50, 99, 100))
        return (f"{self.mode:9s} load {self.load}: {'SCHED_FIFO' if self.realtime else 'normal':10s}"
                f" frames {self.frames:5d}  read errors {self.read_errors:3d}  retried "
                f"{self.retried:4d}  overruns {self.overruns:4d}  lateness p50 {p50:6.3f} "
                f"p99 {p99:7.3f} max {mx:7.3f} ms")


def walk(device: str, mode: str, seconds: float, mood: str, load: int) -> Result:
    late: list[float] = []
    held = {"rt": False}

    def hook(player, stage, index):  # noqa: ARG001
        if stage == "walk":
            late.append(player.stats.last_lateness * 1e3)
            held["rt"] = os.sched_getscheduler(0) == os.SCHED_FIFO

    req = PlayRequest(mood=mood, port=device, duration_s=seconds, gait="paper", speed=1.0)
    if mode == "fifo-spin":
        with realtime_priority(True):
            result = play(req, out=io.StringIO(), err=io.StringIO(),
                          clock=RealClock(yielding=False), on_frame=hook)
    elif mode == "spin":
        result = play(req, out=io.StringIO(), err=io.StringIO(),
                      clock=RealClock(yielding=False), on_frame=hook)
    else:
        result = play(req, out=io.StringIO(), err=io.StringIO(), on_frame=hook)
    if result.error is not None:
        print(f"  ({mode}, load {load}: the walk ended in an error: {result.error})")
    st = result.stats
    return Result(mode, load, held["rt"], st.walk_frames, st.read_errors, st.retried,
                  st.overruns, np.array(late or [0.0]))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=10.0, help="walk per run (default 10)")
    ap.add_argument("--load", type=int, default=2,
                    help="busy processes beside the loaded runs (default 2: the cores here)")
    ap.add_argument("--mood", default="normal")
    args = ap.parse_args(argv)
    server = subprocess.Popen([sys.executable, "-m", "biped", "virtual-bus", "--wire-timing"],
                              cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                              text=True)
    device = server.stdout.readline().strip()
    print(f"machine: {os.cpu_count()} CPUs, load average at start {os.getloadavg()[0]:.2f}, "
          f"nice {os.nice(0)}; virtual-bus --wire-timing on {device}; {args.seconds:g} s of "
          f"{args.mood} (the paper's walk, 125 Hz) per run")
    try:
        for load in (0, args.load):
            hogs = [subprocess.Popen([sys.executable, "-c", BUSY]) for _ in range(load)]
            try:
                time.sleep(0.5 if hogs else 0.0)
                for mode in ("fifo-spin", "spin", "player"):
                    print(walk(device, mode, args.seconds, args.mood, load).line(), flush=True)
            finally:
                for h in hogs:
                    h.kill()
                    h.wait()
    finally:
        server.send_signal(signal.SIGINT)
        server.wait(timeout=10)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
