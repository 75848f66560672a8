"""A stretch of a walk tabulated once and read back by interpolation, in microseconds.

Knots: the stretch is cut at its events -- each foot's lift-off and strike, and the
instants one central-difference step (``FD_STEP_S``) either side of them, where the
commands' accelerations change slope; the ZMP reference's knots and the swings' fade
ends -- and each piece is divided evenly at most ``step_s`` apart (at least 4 knots).
Inside a piece every curve is smooth, so a cubic through the 4 nearest knots *of that
piece* (Lagrange, the stencil shifted at the piece's ends, never across an event) reads
the angles and commands back within a few thousandths to hundredths of a degree of the
engine's own sample at 10 ms knots.  Contact is per interval between knots (constant
inside a piece).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from biped.gait.servo import ServoModel
from biped.gait.sources import FD_STEP_S, Source, evaluate

__all__ = ["Table", "tabulate", "FIELDS", "STEP_S"]

#: the largest distance between knots inside a piece
STEP_S = 0.01
#: the interpolated columns, as :class:`~biped.gait.frames.GaitFrames` names them
FIELDS: tuple[str, ...] = ("command_deg", "angles_deg", "com", "com_plan", "zmp", "zmp_plan",
                           "foot_pos", "torso_pos", "torso_rpy_deg", "phase")
_MERGE_S = 5e-4  # events closer than this are one


@dataclass(frozen=True)
class Table:
    """Knots ``t`` (K,) (a piece's boundary appears twice: as the end of one piece and
    the start of the next), for each knot the first and last knot of the piece that the
    interval starting there belongs to (``lo``, ``hi``), the values at the knots, and the
    contact (K, 2) of the interval starting at each knot.  Outside [t[0], t[-1]] the end
    values hold."""

    t: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    values: dict[str, np.ndarray]
    contact: np.ndarray

    @property
    def start_s(self) -> float:
        return float(self.t[0])

    @property
    def end_s(self) -> float:
        return float(self.t[-1])

    def stencil(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(index (N, 4), weights (N, 4), interval (N,)) of the cubic at ``tau``."""
        t = self.t
        tau = np.clip(np.asarray(tau, dtype=float), t[0], t[-1])
        i = np.clip(np.searchsorted(t, tau, side="right") - 1, 0, len(t) - 2)
        k = np.clip(i - 1, self.lo[i], self.hi[i] - 3)
        idx = k[:, None] + np.arange(4)
        tt = t[idx]
        x = tau[:, None]
        w = np.ones(idx.shape)
        for a in range(4):
            for c in range(4):
                if a != c:
                    w[:, a] *= (x[:, 0] - tt[:, c]) / (tt[:, a] - tt[:, c])
        return idx, w, i

    def sample(self, tau: np.ndarray, fields: tuple[str, ...] = FIELDS
               ) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """The ``fields`` and the contact at table times ``tau`` (N,)."""
        idx, w, i = self.stencil(tau)
        out = {}
        for f in fields:
            v = self.values[f]
            out[f] = np.einsum("nk,nk...->n...", w, v[idx])
        return out, self.contact[i]

    def arrays(self) -> dict[str, np.ndarray]:
        """Everything as named arrays (for the disk cache)."""
        return {"t": self.t, "lo": self.lo, "hi": self.hi, "contact": self.contact,
                **{f"v_{k}": v for k, v in self.values.items()}}

    @classmethod
    def from_arrays(cls, a: dict[str, np.ndarray]) -> "Table":
        return cls(t=a["t"], lo=a["lo"], hi=a["hi"], contact=a["contact"].astype(bool),
                   values={k[2:]: v for k, v in a.items() if k.startswith("v_")})


def _boundaries(t0: float, t1: float, events: list[float], fd_events: list[float]
                ) -> np.ndarray:
    pts = [t0, t1]
    pts += [e for e in events if t0 < e < t1]
    for e in fd_events:
        pts += [x for x in (e - FD_STEP_S, e, e + FD_STEP_S) if t0 < x < t1]
    pts = np.sort(np.array(pts, dtype=float))
    keep = [pts[0]]
    for p in pts[1:]:
        if p - keep[-1] > _MERGE_S:
            keep.append(p)
    if t1 - keep[-1] < _MERGE_S and len(keep) > 1:
        keep[-1] = t1
    elif keep[-1] != t1:
        keep.append(t1)
    return np.array(keep)


def tabulate(rig, source: Source, t0: float, t1: float, *, events: list[float],
             fd_events: list[float], servo: ServoModel, step_s: float = STEP_S) -> Table:
    """Tabulate ``source`` (frames by :func:`~biped.gait.sources.evaluate`, commands for
    ``servo``) over [t0, t1]; pieces cut at ``events`` and at ``fd_events`` and one
    central-difference step either side of them."""
    b = _boundaries(t0, t1, events, fd_events)
    knots, lo, hi = [], [], []
    for a, c in zip(b[:-1], b[1:]):
        n = max(3, int(np.ceil((c - a) / step_s - 1e-9)))
        first = len(knots)
        knots += list(a + (c - a) * np.arange(n + 1) / n)
        lo += [first] * (n + 1)
        hi += [first + n] * (n + 1)
    t = np.array(knots)
    uniq, inv = np.unique(t, return_inverse=True)
    fr = evaluate(rig, source, uniq, servo=servo)
    values = {}
    for f in FIELDS:
        v = getattr(fr, f)
        values[f] = np.asarray(v, dtype=float)[inv]
    # the contact inside each interval (at its middle); the last knot's is its own
    mid = np.append(0.5 * (t[:-1] + t[1:]), t[-1])
    contact = source.inputs(mid).contact
    return Table(t=t, lo=np.array(lo), hi=np.array(hi), values=values, contact=contact)
