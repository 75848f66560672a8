"""The servo-space CSV of ``biped dump --space servo``: what each servo is told, frame by
frame -- ``time_s, cycle, phase``, then per servo in config order ``<joint>.deg`` (after
clamping and slew limiting) and ``<joint>.position`` (the whole steps sent).

The frames are those of ``walk.sample_rate``; the slew limiter's state is carried from
chunk to chunk, so the result is the same as mapping the whole walk at once -- and the same
as what ``biped play`` sends at that rate once its soft start has reached the first frame.
"""

from __future__ import annotations

from typing import IO, Any, Iterator

import numpy as np

from biped.servo.mapping import Mapped, ServoMap, servo_csv_header

__all__ = ["mapped_chunks", "write_servo_csv"]


def mapped_chunks(walk: Any, servo_map: ServoMap, rate_hz: float, *,
                  cycles: float | None = None,
                  duration_s: float | None = None) -> Iterator[tuple[Any, Mapped]]:
    """``(frames, mapped)`` per chunk of ``walk.sample_rate(rate_hz, ...)``."""
    previous = None
    for frames in walk.sample_rate(rate_hz, cycles=cycles, duration_s=duration_s):
        mapped = servo_map.map(frames.angles, rate_hz=rate_hz, previous_deg=previous)
        previous = mapped.last_deg
        yield frames, mapped


def write_servo_csv(chunks: Iterator[tuple[Any, Mapped]], servo_map: ServoMap,
                    out: IO[str]) -> int:
    """Write the header and every ``(frames, mapped)`` chunk to ``out``; returns the rows."""
    out.write(",".join(servo_csv_header(servo_map.servos)) + "\n")
    n_servos = len(servo_map.servos)
    fmt = ",".join(["%.6f", "%d", "%.9f"] + ["%.4f", "%d"] * n_servos) + "\n"
    rows = 0
    for frames, mapped in chunks:
        n = len(frames.time_s)
        data = np.empty((n, 3 + 2 * n_servos))
        data[:, 0] = frames.time_s
        data[:, 1] = frames.cycle
        data[:, 2] = np.floor(np.asarray(frames.phase) * 1e9) / 1e9  # never prints as 1.0
        data[:, 3::2] = mapped.deg
        data[:, 4::2] = mapped.position
        data[:, 3::2][np.abs(data[:, 3::2]) < 5e-5] = 0.0  # no "-0.0000"
        out.write("".join([fmt % tuple(row) for row in data.tolist()]))
        rows += n
    return rows
