"""The tabulated stretches of a walk (:class:`Part`): a cycle, a start, a stop or a change
window (:mod:`biped.gait.transitions`) sampled into a :class:`~biped.gait.table.Table`
with what the track's timeline needs of it, and cached (:mod:`biped.gait.cache`): what
the track plays and what the mood's factors are tried on."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from biped.gait import cache
from biped.gait.servo import ServoModel
from biped.gait.table import Table, tabulate
from biped.gait.transitions import FadePosture, Window

__all__ = ["Part", "window_part", "cached_part", "table_key"]


@dataclass(frozen=True)
class Part:
    """A tabulated stretch with what the timeline needs of it."""

    table: Table
    duration: float  # local time where it ends (the table holds its last values after)
    advance_m: float = 0.0  # x of its end in its own frame
    diverge_s: float = 0.0  # a stop: where it leaves the cycle
    first_lift_s: float = 0.0
    last_strike_s: float = 0.0


def _swing_events(tracks) -> list[float]:
    return sorted({x for tr in tracks for s in tr.swings for x in (s.t_lift, s.t_land)})


def _share_events(w: Window) -> list[float]:
    """Where, in a double support, the ZMP reference (whose free knots may leave the
    segment between the single-support points) crosses one: the load split is clipped
    there (servo.double_support_share), a kink in the torques and so in the commands."""
    t = np.arange(w.begin_s, w.duration, 1e-3)
    inp = w.inputs(t)
    a = inp.feet[:, 0, 1] - inp.inset_m
    b = inp.feet[:, 1, 1] + inp.inset_m
    span = np.where(np.abs(a - b) > 1e-9, a - b, 1e-9)
    raw = (a - inp.zmp_ref[:, 1]) / span
    both = inp.contact.all(axis=1)
    out: list[float] = []
    for edge in (0.0, 1.0):
        s = raw - edge
        k = np.nonzero(both[:-1] & both[1:] & (np.sign(s[:-1]) * np.sign(s[1:]) < 0))[0]
        out += list(t[k] + (t[k + 1] - t[k]) * s[k] / (s[k] - s[k + 1]))
    return out


def _window_events(w: Window) -> tuple[list[float], list[float]]:
    plain = list(w.ref.t) + [w.lipm_end, w.begin_s] + _share_events(w)
    if isinstance(w.posture, FadePosture):
        plain += [w.posture.t0, w.posture.t1]
    return plain, _swing_events(w.tracks)


def table_key(body_key: str, servo: ServoModel, step: float, *what: Any) -> str:
    """The cache key of a table of ``what`` on a body (its file's digest) for ``servo``."""
    return cache.digest(body_key, servo, step, *what)


def cached_part(key: str, kind: str, build: Callable[[], Part]) -> Part:
    """The part under ``key``: from this process, else from disk, else ``build()`` (then
    kept in both)."""
    hit = cache.memo(key)
    if hit is not None:
        return hit
    disk = cache.load(key, kind)
    if disk is not None:
        arrays, meta = disk
        part = Part(table=Table.from_arrays(arrays), **meta)
        cache.remember(key, part)
        return part
    part = build()
    meta = {f.name: getattr(part, f.name) for f in dataclasses.fields(part) if f.name != "table"}
    cache.store(key, kind, part.table.arrays(), meta, value=part)
    return part


def window_part(w: Window, servo: ServoModel, step: float, t0: float | None = None,
                t1: float | None = None) -> Part:
    """Window ``w`` tabulated from ``t0`` to ``t1`` (default: its whole span), its knots,
    strikes and lift-offs (and its posture's fade) as the table's events."""
    plain, fd = _window_events(w)
    a = w.begin_s if t0 is None else t0
    b = w.duration if t1 is None else t1
    table = tabulate(w.rig, w, a, b, events=plain, fd_events=fd, servo=servo, step_s=step)
    return Part(table=table, duration=float(w.duration), advance_m=float(w.advance_m),
                diverge_s=float(w.diverge_s), first_lift_s=float(w.first_lift_s),
                last_strike_s=float(w.last_strike_s))
