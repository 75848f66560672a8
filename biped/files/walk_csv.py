"""Streaming CSV of a walk: one row per frame, memory flat in the walk's length.

Columns (the suffix names the unit): ``time_s, cycle, phase`` (phase: the fraction of the
cycle, 0 <= phase < 1), one column per dof in skeleton.DOFS order ``<dof>.deg`` (e.g.
``pelvis.x.deg``), ``pelvis.px.m, pelvis.py.m, pelvis.pz.m`` (the pelvis position),
``left_contact, right_contact`` (0/1), then the world positions of the four foot points
``left_heel_point.x.m|y.m|z.m``, ``left_toe_point...``, ``right_heel_point...``,
``right_toe_point...``.
"""

from __future__ import annotations

import os
from typing import IO, Iterable

import numpy as np

from biped.synthesis import skeleton
from biped.files.atomic import atomic_open
from biped.files.progress import Progress, write_text_chunks
from biped.files.space import mean_line_length

__all__ = ["COLUMNS", "write_csv", "write_csv_file", "format_rows", "estimate_bytes"]

DOF_COLUMNS: tuple[str, ...] = tuple(f"{dof}.deg" for dof in skeleton.DOFS)
PELVIS_COLUMNS: tuple[str, ...] = ("pelvis.px.m", "pelvis.py.m", "pelvis.pz.m")
FOOT_COLUMNS: tuple[str, ...] = tuple(
    f"{pt}_point.{a}.m" for pt in ("left_heel", "left_toe", "right_heel", "right_toe")
    for a in "xyz")
COLUMNS: tuple[str, ...] = (("time_s", "cycle", "phase") + DOF_COLUMNS + PELVIS_COLUMNS
                            + ("left_contact", "right_contact") + FOOT_COLUMNS)

_FMT = ",".join(["%.6f", "%d", "%.9f"] + ["%.6f"] * len(skeleton.DOFS) + ["%.6f"] * 3
                + ["%d", "%d"] + ["%.6f"] * 12)


def _data(frames, rows: np.ndarray | slice = slice(None)) -> np.ndarray:
    n = len(frames.time_s[rows])
    # phase is floored to 9 decimals so that it never prints as 1.000000000
    phase = np.floor(np.asarray(frames.phase[rows]) * 1e9) / 1e9
    data = np.concatenate([
        np.asarray(frames.time_s[rows], dtype=float)[:, None],
        np.asarray(frames.cycle[rows], dtype=float)[:, None],
        phase[:, None],
        frames.angles[rows],
        frames.pelvis_pos[rows],
        frames.contact[rows][:, [0, 1]].astype(float),
        frames.foot_points[rows].reshape(n, 12),
    ], axis=1)
    data[np.abs(data) < 5e-7] = 0.0  # -0.000000 is rounding noise; print 0.000000
    return data


_X_COLS = [COLUMNS.index(c) for c in ("pelvis.px.m", "left_heel_point.x.m", "left_toe_point.x.m",
                                      "right_heel_point.x.m", "right_toe_point.x.m")]


def format_rows(frames) -> str:
    """The CSV lines (with trailing newline) of a :class:`biped.synthesis.walk.Frames` chunk.

    When the chunk says which frames repeat the same pose (``frames.pattern``), the
    repeated part of each line is formatted once per pattern and only time, cycle and the
    forward positions per frame -- same text, several times faster."""
    n = len(frames.time_s)
    if n == 0:
        return ""
    pattern = getattr(frames, "pattern", None)
    if pattern is None:
        return "".join([_FMT % tuple(row) + "\n" for row in _data(frames).tolist()])
    uniq, first, inv = np.unique(pattern, return_index=True, return_inverse=True)
    if len(uniq) > n // 2:
        return "".join([_FMT % tuple(row) + "\n" for row in _data(frames).tolist()])
    rep = _data(frames, first)
    fields = _FMT.split(",")
    # constant segments between the varying columns, per pattern
    segs = []
    bounds = [(2, _X_COLS[0])] + [(_X_COLS[i] + 1, (_X_COLS + [len(COLUMNS)])[i + 1])
                                  for i in range(len(_X_COLS))]
    for lo, hi in bounds:
        f = ",".join(fields[lo:hi])
        segs.append([f % tuple(r) for r in rep[:, lo:hi].tolist()])
    seg = [np.array(s, dtype=object)[inv] for s in segs]
    t = np.asarray(frames.time_s, dtype=float)
    var = np.empty((n, 2 + len(_X_COLS)))
    var[:, 0] = t
    var[:, 1] = frames.cycle
    var[:, 2] = frames.pelvis_pos[:, 0]
    var[:, 3:] = frames.foot_points[:, :, 0]
    var[:, 2:][np.abs(var[:, 2:]) < 5e-7] = 0.0
    line = "%.6f,%d,%s,%.6f,%s,%.6f,%s,%.6f,%s,%.6f,%s,%.6f,%s\n"
    out = [line % (a, c, s0, px, s1, x1, s2, x2, s3, x3, s4, x4, s5)
           for (a, c, px, x1, x2, x3, x4), s0, s1, s2, s3, s4, s5
           in zip(var.tolist(), *seg)]
    return "".join(out)


def write_csv(chunks: Iterable, out: IO[str], progress: Progress | None = None) -> int:
    """Write the header and every chunk of frames to the text stream ``out``; returns
    the number of rows.  ``progress`` is told the rows and bytes after each chunk."""
    return write_text_chunks(out, ",".join(COLUMNS) + "\n",
                             ((format_rows(f), len(f.time_s)) for f in chunks), progress)


def write_csv_file(chunks: Iterable, path: str | os.PathLike,
                   progress: Progress | None = None) -> int:
    """Write the CSV to ``path`` whole or not at all (see :func:`biped.files.atomic.atomic_open`)."""
    with atomic_open(path) as fh:
        return write_csv(chunks, fh, progress)


def estimate_bytes(walk, rate_hz: float, rows: int) -> int:
    """The size of the CSV of ``rows`` frames of ``walk`` at ``rate_hz``, from the mean
    length of up to 64 rows spread evenly over the whole span (the time and forward
    positions gain digits as the walk goes on, so the first rows alone would not do)."""
    return len(",".join(COLUMNS)) + 1 + round(rows * mean_line_length(
        lambda k: format_rows(walk.sample(k / rate_hz)), rows))
