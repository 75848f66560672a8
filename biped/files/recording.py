"""Joint-angle recordings of a walk, for fitting a mood to them (``biped fit-mood``).

A recording is joint curves over one gait cycle or more, each sample at a *phase* of its
cycle (0 at the right heel strike, as in biped's own walks), in the skeleton's clinical
degrees (:mod:`biped.synthesis.skeleton`).  Two forms are read:

- CSV with the columns of ``biped dump``: ``phase`` (0 <= phase < 1) or ``time_s``, and any
  subset of the ``<dof>.deg`` columns; ``cycle`` and the dump's other columns (positions,
  contacts) are allowed and ignored, except that a file with ``time_s`` but no ``phase``
  has its cycles cut at the right heel strikes of ``right_heel_point.x.m`` and ``.z.m``.
  Lines starting with ``#`` are comments.  Where the file has times the cycle time is
  measured too.
- BVH (:mod:`biped.files.bvh_read`): a motion-capture walk, its cycles cut at the right
  heel strikes.

:func:`biped.files.reading.read_recording` reads either, by the file's suffix.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Mapping

import numpy as np

from biped.errors import InputError
from biped.files.walk_csv import COLUMNS as DUMP_COLUMNS
from biped.synthesis import skeleton
from biped.yamlio import did_you_mean

__all__ = ["Recording", "RecordingError", "read_csv_recording",
           "heel_strikes", "cycle_phases", "MIN_SAMPLES_PER_EIGHTH"]

MIN_SAMPLES_PER_EIGHTH = 2  # each eighth of the cycle (between two keyframes) needs samples
# a heel is still when its forward speed is below this share of its peak (swing) speed
STILL_SHARE = 0.03
# ... and low: in the lowest share of its height range
LOW_SHARE = 0.15


class RecordingError(InputError):
    """A recording that cannot be fitted: unreadable, too short, no heel strike found, an
    unknown column."""


@dataclass(frozen=True)
class Recording:
    """``phase`` (N,) in [0, 1), 0 at a right heel strike; ``curves`` dof -> (N,) clinical
    degrees; ``cycle_s`` the mean cycle time where the recording has times, else None;
    ``cycles`` how many cycles (or parts of one) the samples cover; ``source`` the file;
    ``notes`` what the file says of itself (its comment lines: where the data is from)."""

    source: str
    phase: np.ndarray
    curves: Mapping[str, np.ndarray]
    cycle_s: float | None
    cycles: float
    notes: tuple[str, ...] = ()  # the file's own comment lines (a CSV's leading "#" lines)

    def check_coverage(self) -> None:
        """Every eighth of the cycle (between two keyframes) holds samples, or this is one
        :class:`RecordingError`."""
        counts = np.bincount(np.minimum((self.phase * 8).astype(int), 7), minlength=8)
        if counts.min() < MIN_SAMPLES_PER_EIGHTH or not self.curves:
            have = int((counts >= MIN_SAMPLES_PER_EIGHTH).sum())
            raise RecordingError(
                f"too short: {len(self.phase)} samples cover {have} of the cycle's 8 eighths; "
                f"valid: one gait cycle or more, at least {MIN_SAMPLES_PER_EIGHTH} samples in "
                "every eighth", file=self.source)


def heel_strikes(t: np.ndarray, forward: np.ndarray, height: np.ndarray) -> np.ndarray:
    """Indices of the right heel strikes: the first sample of each run where the heel is
    still (forward speed below ``STILL_SHARE`` of its peak) and low (in the lowest
    ``LOW_SHARE`` of its height range), after a sample where it was not."""
    if len(t) < 3:
        return np.zeros(0, dtype=int)
    speed = np.abs(np.diff(forward) / np.maximum(np.diff(t), 1e-12))
    speed = np.append(speed, speed[-1])
    low = height <= height.min() + LOW_SHARE * max(float(np.ptp(height)), 1e-12)
    still = (speed <= STILL_SHARE * max(float(speed.max()), 1e-12)) & low
    return np.nonzero(still[1:] & ~still[:-1])[0] + 1


def cycle_phases(t: np.ndarray, strikes: np.ndarray,
                 source: str) -> tuple[np.ndarray, np.ndarray, float, int]:
    """(sample indices within whole cycles, their phases, mean cycle time, cycles) for
    samples at times ``t`` cut at ``strikes``."""
    if len(strikes) < 2:
        raise RecordingError(f"no heel strike found ({len(strikes)} right heel strike"
                             f"{'' if len(strikes) == 1 else 's'} in {len(t)} samples); valid: "
                             "a walk of one gait cycle or more, the right foot striking the "
                             "ground at least twice", file=source)
    idx, ph = [], []
    for a, b in zip(strikes[:-1], strikes[1:]):
        rows = np.arange(a, b)
        idx.append(rows)
        ph.append((t[rows] - t[a]) / (t[b] - t[a]))
    return (np.concatenate(idx), np.concatenate(ph),
            float(np.mean(np.diff(t[strikes]))), len(strikes) - 1)


_DOF_COLUMNS = {f"{d}.deg": d for d in skeleton.DOFS}
_KNOWN = set(DUMP_COLUMNS)


def read_csv_recording(path: str | Path) -> Recording:
    """A recording from a CSV of ``biped dump``'s columns (see the module's docstring)."""
    source = str(path)
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            every = list(enumerate(fh, 1))
        lines = [(n, ln) for n, ln in every if ln.strip() and not ln.startswith("#")]
        notes = tuple(ln[1:].strip() for _, ln in every if ln.startswith("#"))
    except OSError as err:
        raise RecordingError(f"cannot read: {err.strerror or err}", file=source) from None
    except UnicodeDecodeError as err:
        raise RecordingError(f"not UTF-8 text (byte {err.start}); valid: a CSV file",
                             file=source) from None
    if not lines:
        raise RecordingError("empty; valid: a header line of biped dump's columns (phase or "
                             "time_s, <dof>.deg ...) and one line per sample", file=source)
    header_line, header = lines[0][0], next(csv.reader([lines[0][1]]))
    header = [h.strip() for h in header]
    for h in header:
        if h not in _KNOWN:
            raise RecordingError(f"unknown column {h!r}; {did_you_mean(h, sorted(_KNOWN))}valid: "
                                 "phase or time_s, and any of biped dump's columns "
                                 "(<dof>.deg, e.g. right_shin.x.deg)", file=source,
                                 line=header_line)
    if len(set(header)) != len(header):
        dup = next(h for h in header if header.count(h) > 1)
        raise RecordingError(f"column {dup!r} appears twice", file=source, line=header_line)
    rows = []
    for n, text in lines[1:]:
        cells = next(csv.reader([text]))
        if len(cells) != len(header):
            raise RecordingError(f"has {len(cells)} values; valid: {len(header)}, one per "
                                 "column of the header", file=source, line=n)
        try:
            values = [float(c) for c in cells]
        except ValueError:
            bad = next(c for c in cells if not _is_number(c))
            raise RecordingError(f"{bad.strip()!r} is not a number", file=source,
                                 line=n) from None
        if not all(math.isfinite(v) for v in values):
            raise RecordingError("a value is not finite; valid: numbers", file=source, line=n)
        rows.append(values)
    data = np.array(rows, dtype=float).reshape(len(rows), len(header))
    col = {h: data[:, i] for i, h in enumerate(header)}
    curves = {_DOF_COLUMNS[h]: v for h, v in col.items() if h in _DOF_COLUMNS}
    if not curves:
        raise RecordingError("no joint-angle column; valid: any of biped dump's <dof>.deg "
                             "columns (e.g. right_thigh.x.deg)", file=source, line=header_line)
    if "phase" in col:
        rec = _with_phase(source, col, curves)
    elif "time_s" in col and {"right_heel_point.x.m", "right_heel_point.z.m"} <= set(col):
        t = col["time_s"]
        keep, phase, cycle_s, cycles = cycle_phases(
            t, heel_strikes(t, col["right_heel_point.x.m"], col["right_heel_point.z.m"]), source)
        rec = Recording(source, phase, {d: v[keep] for d, v in curves.items()}, cycle_s,
                        float(cycles))
    else:
        raise RecordingError("needs a phase column (0 <= phase < 1, 0 at the right heel "
                             "strike), or time_s with right_heel_point.x.m and "
                             "right_heel_point.z.m to find the heel strikes", file=source,
                             line=header_line)
    rec = replace(rec, notes=notes)
    rec.check_coverage()
    return rec


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _with_phase(source: str, col: Mapping[str, np.ndarray],
                curves: Mapping[str, np.ndarray]) -> Recording:
    phase = col["phase"]
    if np.any((phase < 0) | (phase >= 1)):
        bad = float(phase[(phase < 0) | (phase >= 1)][0])
        raise RecordingError(f"phase {bad:g} is out of range; valid: 0 <= phase < 1 (the "
                             "fraction of the cycle, 0 at the right heel strike)", file=source,
                             key="phase")
    # cycle index of each sample: the file's own, else one more at each wrap of the phase
    if "cycle" in col:
        cyc = col["cycle"]
    else:
        cyc = np.concatenate([[0], np.cumsum(np.diff(phase) < 0)])
    unwrapped = cyc + phase
    cycle_s = None
    if "time_s" in col and np.ptp(unwrapped) > 0:
        slope = np.polyfit(unwrapped, col["time_s"], 1)[0]  # time = cycle_s * cycles + t0
        cycle_s = float(slope) if slope > 0 else None
    steps = np.diff(np.sort(unwrapped))
    step = float(np.median(steps[steps > 0])) if np.any(steps > 0) else 0.0
    # the samples cover their span plus one sample's share (32 a cycle: one cycle)
    return Recording(source, phase.copy(), dict(curves), cycle_s,
                     round(float(np.ptp(unwrapped)) + step, 3))
