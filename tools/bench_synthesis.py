#!/usr/bin/env python3
"""Benchmark the walk synthesis: build and sample a one-hour walk at 100 Hz (360,000
frames, all 55 dofs, ground and no-slip constraints included), then write it as CSV.

    python3 tools/bench_synthesis.py [--mood tired] [--interp smooth] [--hours 1]

Targets (issue 2): the hour built in under 0.5 s, written in under 10 s, memory flat in the
walk's length (the peak for 1 h is compared with the peak for 30 min).
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
import tracemalloc

from biped.files.walk_csv import write_csv_file
from biped.synthesis.walk import build_walk


def sample_all(walk, rate: float, duration: float) -> tuple[int, float]:
    t0 = time.perf_counter()
    n = 0
    for chunk in walk.sample_rate(rate, duration_s=duration):
        n += len(chunk)
    return n, time.perf_counter() - t0


def peak_bytes(fn) -> int:
    tracemalloc.start()
    fn()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0], allow_abbrev=False)
    ap.add_argument("--mood", default="normal")
    ap.add_argument("--proportions", default="human")
    ap.add_argument("--interp", default="linear", choices=("linear", "smooth"))
    ap.add_argument("--rate", type=float, default=100.0)
    ap.add_argument("--hours", type=float, default=1.0)
    ap.add_argument("--no-csv", action="store_true")
    a = ap.parse_args()
    duration = a.hours * 3600.0

    t0 = time.perf_counter()
    walk = build_walk(a.mood, a.proportions, interp=a.interp)
    t_build = time.perf_counter() - t0
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cpu, "
          f"python {platform.python_version()}")
    print(walk.describe())
    print(f"build_walk (keyframes, rules, clearance check): {t_build * 1000:.1f} ms")

    n, t_sample = sample_all(walk, a.rate, duration)
    print(f"sample {n} frames ({a.hours:g} h at {a.rate:g} Hz, 55 dofs + pelvis + contacts + "
          f"foot points): {t_sample:.3f} s = {n / t_sample:,.0f} frames/s"
          f"   [target < 0.5 s: {'ok' if t_sample + t_build < 0.5 else 'MISSED'}]")

    # a rate whose sample phases never repeat exactly: the general path
    odd = build_walk(a.mood, a.proportions, interp=a.interp, period_s=walk.period_s * 1.000123457)
    m, t_odd = sample_all(odd, a.rate, 600.0)
    print(f"general path (phases not periodic on the sample grid): {m / t_odd:,.0f} frames/s")

    short = peak_bytes(lambda: sample_all(walk, a.rate, duration / 2))
    long = peak_bytes(lambda: sample_all(walk, a.rate, duration))
    print(f"peak memory while sampling: {short / 2**20:.1f} MiB for {a.hours * 30:g} min, "
          f"{long / 2**20:.1f} MiB for {a.hours:g} h (flat: chunks of 65,536 frames)")

    if not a.no_csv:
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "walk.csv")
            t0 = time.perf_counter()
            rows = write_csv_file(walk.sample_rate(a.rate, duration_s=duration), path)
            t_csv = time.perf_counter() - t0
            size = os.path.getsize(path)
        print(f"CSV of {rows} rows ({size / 2**20:.0f} MiB): {t_csv:.2f} s = {rows / t_csv:,.0f} "
              f"rows/s   [target < 10 s: {'ok' if t_csv < 10 else 'MISSED'}]")
        tmp = os.path.join(tempfile.gettempdir(), "bench-walk.csv")
        peaks = [peak_bytes(lambda f=f: write_csv_file(walk.sample_rate(a.rate, duration_s=duration * f), tmp))
                 for f in (0.5, 1.0)]
        os.unlink(tmp)
        print(f"peak memory while writing CSV: {peaks[0] / 2**20:.1f} MiB for {a.hours * 30:g} min, "
              f"{peaks[1] / 2**20:.1f} MiB for {a.hours:g} h")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
