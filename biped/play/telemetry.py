"""``--telemetry FILE.csv``: one row per frame sent, written as the walk goes.

Rows go to ``FILE.csv.partial`` (flushed every ``flush_every`` rows, so it can be watched
with ``tail -f``); at any ending, faults included, the file is closed and renamed to
``FILE.csv`` in one step, so ``FILE.csv`` is always whole (a symlink is followed to its
file, the ``.partial`` beside that; a device or a pipe is written straight, as
:func:`biped.files.atomic.atomic_open` does).  A process killed outright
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
- with an IMU on the bus, ``imu.gyro_x.rad_s``, ``imu.gyro_y.rad_s``, ``imu.gyro_z.rad_s``,
  ``imu.acc_x.m_s2``, ``imu.acc_y.m_s2``, ``imu.acc_z.m_s2``: its reading in this frame
  (ROBOTIS's conversion and axes: x forward, y left, z up; the accelerometer's +9.81 along
  z is gravity's reaction, standing still; empty when not read);
- with balance feedback (``--balance``, the robot gait with an IMU), the columns of
  :data:`biped.play.balance.BALANCE_COLUMNS`: the torso's estimated roll and pitch and
  their rates (deg, deg/s), the capture point ahead of / left of the support (mm), and the
  ankle and hip strategies' corrections (deg), as they stand after this frame's reading
  (they reach the servos in the frame after next: the next one was prepared already);
- with ``--balance on``, the columns of :data:`biped.play.heading.HEADING_COLUMNS`: the
  torso's heading from the gyro, the plan's without the feedback, the feedback's turn in it
  and the last step's trim (deg), and the gyro's yaw-rate bias learnt standing (deg/s);
- ``read_errors``: failed reads of the positions in this frame (0 or 1); with an IMU,
  ``imu_errors``: failed reads of it (0 or 1); ``error``: what went wrong (empty: nothing).
"""

from __future__ import annotations

import csv
import os
from pathlib import Path
from typing import Sequence

import numpy as np

from biped.imu.reading import ImuReading

#: the IMU's columns, in the order of ImuReading's gyro then acc
IMU_COLUMNS = ("imu.gyro_x.rad_s", "imu.gyro_y.rad_s", "imu.gyro_z.rad_s",
               "imu.acc_x.m_s2", "imu.acc_y.m_s2", "imu.acc_z.m_s2")


class Telemetry:
    """Writer of the per-frame CSV; use as a context manager or call :meth:`close`."""

    def __init__(self, path: str | Path, joints: Sequence[str], *, flush_every: int = 25,
                 imu: bool = False, extra: Sequence[str] = ()) -> None:
        from biped.files.atomic import resolve_target

        target = resolve_target(path, key="--telemetry")
        self.path = Path(path)
        self.imu = bool(imu)
        self.extra = tuple(extra)
        self._real = target.path
        #: where the rows go until the end (None: written straight, a device or a pipe)
        self.partial = (None if target.straight
                        else self._real.with_name(self._real.name + ".partial"))
        self.joints = list(joints)
        self.flush_every = max(1, int(flush_every))
        self._file = open(self.partial or self._real, "w", newline="", encoding="utf-8")
        self._writer = csv.writer(self._file)
        self._writer.writerow(self.header(self.joints, imu=self.imu, extra=self.extra))
        self._rows = 0
        self.closed = False

    @staticmethod
    def header(joints: Sequence[str], *, imu: bool = False,
               extra: Sequence[str] = ()) -> list[str]:
        cols = ["frame", "stage", "time_s", "lateness_ms", "mood", "cycles"]
        for j in joints:
            cols += [f"{j}.cmd.steps", f"{j}.present.steps"]
        cols += ["clamped_joints", "slowed_joints"]
        if imu:
            cols += list(IMU_COLUMNS)
        cols += list(extra)
        return cols + ["read_errors"] + (["imu_errors"] if imu else []) + ["error"]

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
        imu: ImuReading | None = None,
        imu_errors: int = 0,
        extra: Sequence[str] | None = None,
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
        cells += [clamped, slewed]
        if self.imu:
            cells += ([""] * 6 if imu is None else [f"{v:.6g}" for v in imu.gyro + imu.acc])
        if self.extra:
            cells += list(extra) if extra is not None else [""] * len(self.extra)
        cells.append(int(read_errors))
        if self.imu:
            cells.append(int(imu_errors))
        cells.append(error)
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
            try:
                self._file.flush()
                if self.partial is not None:
                    os.fsync(self._file.fileno())
            finally:
                self._file.close()
            if self.partial is not None:
                os.replace(self.partial, self._real)
        return self.path

    def __enter__(self) -> "Telemetry":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
