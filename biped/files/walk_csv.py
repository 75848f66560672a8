"""Streaming CSV of a walk: one row per frame, memory flat in the walk's length.

Columns: ``time_s, cycle, phase``, one column per dof (skeleton.DOFS order, degrees),
``pelvis.px, pelvis.py, pelvis.pz`` (m), ``left_contact, right_contact`` (0/1), then the
world positions of the four foot points ``left_heel_point.x|y|z``, ``left_toe_point.x|y|z``,
``right_heel_point.x|y|z``, ``right_toe_point.x|y|z`` (m).
"""

from __future__ import annotations

import os
from typing import IO, Iterable

import numpy as np

from biped.synthesis import skeleton
from biped.files.atomic import atomic_open

__all__ = ["COLUMNS", "write_csv", "write_csv_file", "format_rows"]

FOOT_COLUMNS: tuple[str, ...] = tuple(
    f"{pt}_point.{a}" for pt in ("left_heel", "left_toe", "right_heel", "right_toe") for a in "xyz")
COLUMNS: tuple[str, ...] = (("time_s", "cycle", "phase") + skeleton.DOFS
                            + ("pelvis.px", "pelvis.py", "pelvis.pz", "left_contact",
                               "right_contact") + FOOT_COLUMNS)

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


_X_COLS = [COLUMNS.index(c) for c in ("pelvis.px", "left_heel_point.x", "left_toe_point.x",
                                      "right_heel_point.x", "right_toe_point.x")]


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


def write_csv(chunks: Iterable, out: IO[str]) -> int:
    """Write the header and every chunk of frames to the text stream ``out``; returns
    the number of rows."""
    out.write(",".join(COLUMNS) + "\n")
    rows = 0
    for frames in chunks:
        out.write(format_rows(frames))
        rows += len(frames.time_s)
    return rows


def write_csv_file(chunks: Iterable, path: str | os.PathLike) -> int:
    """Write the CSV to ``path`` whole or not at all (see :func:`biped.files.atomic.atomic_open`)."""
    with atomic_open(path) as fh:
        return write_csv(chunks, fh)
