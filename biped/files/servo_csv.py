"""The servo-space CSV of ``biped dump --space servo``: what each servo is told, frame by
frame -- ``time_s, cycle, phase``, then per servo in config order ``<joint>.deg`` (after
clamping and slew limiting) and ``<joint>.steps`` (the whole steps sent); the suffix of a
column names its unit.

The frames are those of ``walk.sample_rate``; the slew limiter's state is carried from
chunk to chunk, so the result is the same as mapping the whole walk at once -- and the same
as what ``biped play`` sends at that rate once its soft start has reached the first frame.
A walk is the paper's (skeleton angles, mapped onto the servos; ``cycle`` and ``phase`` of
its cycle) or the robot gait (:class:`~biped.play.robot_walk.RobotWalk`, ``joint_space``:
servo angles already, only clamped, slew-limited and converted; ``cycle`` + ``phase`` the
cycles walked, as ``biped play`` counts them).
"""

from __future__ import annotations

from typing import IO, Any, Iterator

import numpy as np

from biped.files.progress import Progress, write_text_chunks
from biped.files.space import mean_line_length
from biped.servo.mapping import Mapped, ServoMap, servo_csv_header

__all__ = ["mapped_chunks", "write_servo_csv", "format_rows", "estimate_bytes"]


def mapped_chunks(walk: Any, servo_map: ServoMap, rate_hz: float, *,
                  cycles: float | None = None, duration_s: float | None = None,
                  **chunk: int) -> Iterator[tuple[Any, Mapped]]:
    """``(frames, mapped)`` per chunk of ``walk.sample_rate(rate_hz, ...)`` (``chunk=N``
    rows at most, if given)."""
    previous = None
    to_servos = _to_servos(walk, servo_map)
    for frames in walk.sample_rate(rate_hz, cycles=cycles, duration_s=duration_s, **chunk):
        mapped = to_servos(frames.angles, rate_hz=rate_hz, previous_deg=previous)
        previous = mapped.last_deg
        yield frames, mapped


def _to_servos(walk: Any, servo_map: ServoMap):
    """The map for ``walk``'s angles: skeleton angles (the paper's walk) or servo angles
    already (a walk with ``joint_space``, the robot gait)."""
    return servo_map.map_joints if getattr(walk, "joint_space", False) else servo_map.map


def format_rows(frames: Any, deg: np.ndarray, position: np.ndarray) -> str:
    """The CSV lines (with trailing newline) of one chunk of frames and the degrees and
    steps they map to, (frames, servos) each."""
    n, n_servos = len(frames.time_s), np.shape(deg)[1]
    fmt = ",".join(["%.6f", "%d", "%.9f"] + ["%.4f", "%d"] * n_servos) + "\n"
    data = np.empty((n, 3 + 2 * n_servos))
    data[:, 0] = frames.time_s
    data[:, 1] = frames.cycle
    data[:, 2] = np.floor(np.asarray(frames.phase) * 1e9) / 1e9  # never prints as 1.0
    data[:, 3::2] = deg
    data[:, 4::2] = position
    data[:, 3::2][np.abs(data[:, 3::2]) < 5e-5] = 0.0  # no "-0.0000"
    return "".join([fmt % tuple(row) for row in data.tolist()])


def write_servo_csv(chunks: Iterator[tuple[Any, Mapped]], servo_map: ServoMap,
                    out: IO[str], progress: Progress | None = None) -> int:
    """Write the header and every ``(frames, mapped)`` chunk to ``out``; returns the rows.
    ``progress`` is told the rows and bytes after each chunk."""
    return write_text_chunks(out, ",".join(servo_csv_header(servo_map.servos)) + "\n",
                             ((format_rows(f, m.deg, m.position), len(f.time_s))
                              for f, m in chunks), progress)


def estimate_bytes(walk: Any, config: Any, rate_hz: float, rows: int) -> int:
    """The size of the servo CSV of ``rows`` frames of ``walk`` at ``rate_hz`` on the robot
    of ``config``, from rows spread over the whole span (mapped one by one, with a servo
    map of their own so that the reported clamp counts stay those of the real rows)."""
    smap = ServoMap(config)
    to_servos = _to_servos(walk, smap)

    def lines(k: np.ndarray) -> str:
        frames = walk.sample(k / rate_hz)
        # one by one: the rows are far apart, the slew limit is for neighbours
        mapped = [to_servos(frames.angles[i:i + 1], rate_hz=rate_hz) for i in range(len(k))]
        return format_rows(frames, np.vstack([m.deg for m in mapped]),
                           np.vstack([m.position for m in mapped]))

    header = ",".join(servo_csv_header(config.servos)) + "\n"
    return len(header) + round(rows * mean_line_length(lines, rows))
