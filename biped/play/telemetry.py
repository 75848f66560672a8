"""``--telemetry FILE.csv``: one row per frame sent, written as the walk goes.

Rows go to ``FILE.csv.partial`` (flushed every ``flush_every`` rows, so it can be watched
with ``tail -f``); at any ending, faults included, the file is closed and renamed to
``FILE.csv`` in one step, so ``FILE.csv`` is always whole.  A process killed outright
(SIGKILL, power loss) leaves the ``.partial`` file, whole up to its last flushed row.

Columns (a name's last part is its unit where it has one):

- ``frame``: running number of the row;
- ``stage``: ramp_in, walk, ramp_out, or fault_ramp_out (the others to rest after a fault);
- ``time_s``: the frame's deadline, seconds since the first frame's;
- ``lateness_ms``: how late the frame was sent after its deadline;
- ``mood``: the mood walked (``a->b 40%`` in a crossfade; empty on ramps);
- ``cycles``: cycles walked at this frame, continuous (1.5: half-way through the second
  cycle; empty on ramps);
- per driven servo in config order, ``<joint>.cmd.steps`` (the goal position sent) and
  ``<joint>.present.steps`` (the position read; empty on a frame without a read, or when
  the read failed);
- ``clamped_joints``, ``slowed_joints``: the joints whose goal in this frame was clamped to a
  position limit, or slowed to the speed limit (space separated; empty: none);
- ``read_errors``: failed reads in this frame (0 or 1); ``error``: what went wrong (empty:
  nothing).
"""

from __future__ import annotations

import csv
import os
from pathlib import Path
from typing import Sequence

import numpy as np


class Telemetry:
    """Writer of the per-frame CSV; use as a context manager or call :meth:`close`."""

    def __init__(self, path: str | Path, joints: Sequence[str], *, flush_every: int = 25) -> None:
        self.path = Path(path)
        self.partial = self.path.with_name(self.path.name + ".partial")
        self.joints = list(joints)
        self.flush_every = max(1, int(flush_every))
        self._file = open(self.partial, "w", newline="", encoding="utf-8")
        self._writer = csv.writer(self._file)
        self._writer.writerow(self.header(self.joints))
        self._rows = 0
        self.closed = False

    @staticmethod
    def header(joints: Sequence[str]) -> list[str]:
        cols = ["frame", "stage", "time_s", "lateness_ms", "mood", "cycles"]
        for j in joints:
            cols += [f"{j}.cmd.steps", f"{j}.present.steps"]
        return cols + ["clamped_joints", "slowed_joints", "read_errors", "error"]

    def row(
        self,
        *,
        stage: str,
        time_s: float,
        lateness_s: float,
        mood: str,
        cycles: float | None,
        commanded: np.ndarray,
        present: np.ndarray | None,
        clamped: str = "",
        slewed: str = "",
        read_errors: int = 0,
        error: str = "",
    ) -> None:
        cells: list[object] = [
            self._rows,
            stage,
            f"{time_s:.6f}",
            f"{lateness_s * 1e3:.4f}",
            mood,
            "" if cycles is None else f"{cycles:.6f}",
        ]
        cmd = np.asarray(commanded).tolist()
        pres = [""] * len(cmd) if present is None else np.asarray(present).tolist()
        for c, p in zip(cmd, pres):
            cells.append(int(c))
            cells.append("" if p == "" else int(p))
        cells += [clamped, slewed, int(read_errors), error]
        self._writer.writerow(cells)
        self._rows += 1
        if self._rows % self.flush_every == 0:
            self._file.flush()

    @property
    def rows(self) -> int:
        return self._rows

    def close(self) -> Path:
        """Close and publish the file whole as ``path``; safe to call twice."""
        if not self.closed:
            self.closed = True
            self._file.flush()
            os.fsync(self._file.fileno())
            self._file.close()
            os.replace(self.partial, self.path)
        return self.path

    def __enter__(self) -> "Telemetry":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
