"""A walk: the keyframes of a mood turned into a trajectory that can be sampled anywhere.

The angle curves are periodic functions of the phase (t / period mod 1) through the 8
keyframe poses: piecewise linear (``interp="linear"``, exactly the paper) or a periodic
shape-preserving cubic (``interp="smooth"``, see :mod:`biped.synthesis.interp`).  For every sample
the pelvis is placed from the forward kinematics of that very pose:

- height: the lowest of the four foot points is exactly at z = 0;
- forward and sideways: the support foot does not slip.  Its anchor -- the back of the
  heel from heel strike (extended) to passing, the toe tip from passing until the other
  heel strikes -- stays fixed in the world.  The anchors hand over at the keyframes, where
  both points are on the ground, so the pelvis path is continuous; one cycle advances it
  by ``stride_m``.

So the constraints hold at any sampling rate, and two rates agree exactly on the instants
they share.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Iterator

import numpy as np

from biped.synthesis import skeleton
from biped.errors import ReachError, RuleError, UsageError
from biped.synthesis.bodyfit import fit_legs, meets_margins
from biped.synthesis.interp import hermite_slopes
from biped.synthesis.keyframes import KeyframeSet, solve_keyframes
from biped.synthesis.kinematics import foot_points
from biped.synthesis.mood import Mood, load_mood
from biped.synthesis.proportions import Proportions, load_proportions
from biped.validate import positive

__all__ = ["Walk", "Frames", "build_walk", "INTERPOLATIONS", "HUMAN_CYCLE_S", "default_period"]

INTERPOLATIONS = ("linear", "smooth")
HUMAN_CYCLE_S = 1.1
# anchor point (index into foot_points) during each quarter of the cycle
_ANCHOR = np.array([2, 3, 0, 1])  # right heel, right toe, left heel, left toe


@dataclass(frozen=True)
class Frames:
    """N frames of a walk.  ``angles`` degrees in skeleton.DOFS order; positions in metres,
    world frame (x forward, y left, z up); ``contact`` [left, right]; ``foot_points``
    [left heel back, left toe tip, right heel back, right toe tip]."""

    time_s: np.ndarray
    cycle: np.ndarray
    phase: np.ndarray
    angles: np.ndarray
    pelvis_pos: np.ndarray
    contact: np.ndarray
    foot_points: np.ndarray
    # Optional: frames with the same ``pattern`` value have identical angles, phase,
    # pelvis y/z, contacts and foot y/z (they differ only in time, cycle and x); set when
    # sampling a periodic grid, used by the CSV writer to format each pattern once.
    pattern: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.time_s)


def default_period(mood: Mood, p: Proportions) -> float:
    """The mood's cycle (given for human proportions) scaled by Froude similarity,
    T = cycle_s * sqrt(leg length / human leg length), rounded to the millisecond (so that
    at the usual rates -- 100 Hz, 125 Hz, 1 kHz -- the samples fall on a periodic grid and
    :meth:`Walk.sample_rate` computes each phase once)."""
    human = load_proportions("human")
    return round(mood.cycle_s * math.sqrt(p.leg_length / human.leg_length), 3)


class Walk:
    """A periodic walk.  Build it with :func:`build_walk`."""

    def __init__(self, mood: Mood, proportions: Proportions, keyframes: KeyframeSet,
                 interp: str, period_s: float):
        self.mood = mood
        self.proportions = proportions
        self.keyframes = keyframes
        self.interp = interp
        self.period_s = float(period_s)
        self.dofs: tuple[str, ...] = skeleton.DOFS
        self._k = keyframes.values
        self._m = hermite_slopes(keyframes) if interp == "smooth" else None
        self._polynomials()
        self._constants()
        self._cache: dict[tuple[int, int], tuple] = {}

    # ----------------------------------------------------------- angle curves

    def _polynomials(self) -> None:
        """Per segment, the curve as a polynomial in u = 8*phase - segment (Horner form),
        only for the dofs that move; the others are constants."""
        k, k1 = self._k, np.roll(self._k, -1, axis=0)
        if self._m is None:
            coef = np.stack([k, k1 - k])
        else:
            m0, m1 = self._m / 8.0, np.roll(self._m, -1, axis=0) / 8.0
            coef = np.stack([k, m0, 3 * (k1 - k) - 2 * m0 - m1, 2 * (k - k1) + m0 + m1])
        self._active = np.nonzero(np.ptp(k, axis=0) > 0)[0]
        self._const = k[0].copy()
        self._coef = np.ascontiguousarray(coef[:, :, self._active].transpose(1, 0, 2))  # (8, d, A)

    def angles_at(self, phase: np.ndarray) -> np.ndarray:
        """Joint angles (N,55) in degrees at phases in [0, 1)."""
        ph = np.asarray(phase, dtype=float)
        x = ph * 8.0
        seg = np.minimum(np.floor(x).astype(np.int64), 7)
        u = (x - seg)[:, None]
        c = np.take(self._coef, seg, axis=0)  # (N, d, A)
        res = c[:, -1]
        for j in range(c.shape[1] - 2, -1, -1):
            res = res * u + c[:, j]
        out = np.empty((len(ph), len(self._const)))
        out[:] = self._const
        out[:, self._active] = res
        return out

    # ------------------------------------------------------- root placement

    def _constants(self) -> None:
        fp = foot_points(self._k[[0, 2, 4, 6, 0]], None, self.proportions)
        cx, cy = np.zeros(4), np.zeros(4)
        x = y = 0.0
        for j in range(4):
            a = fp[j, _ANCHOR[j]]
            cx[j], cy[j] = x + a[0], y + a[1]
            b = fp[j + 1, _ANCHOR[j]]
            x, y = cx[j] - b[0], cy[j] - b[1]
        # centre sideways: the second half mirrors the first, so shift by the mean of the
        # pelvis y at extended of the two halves
        y_half = cy[1] - fp[2, _ANCHOR[1]][1]
        shift = 0.5 * (0.0 + y_half)
        self._cx, self._cy = cx, cy - shift
        self.stride_m = float(x)
        self.speed_mps = self.stride_m / self.period_s

    def _in_cycle(self, phase: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """angles, pelvis position within the cycle, contact, world foot points (cycle 0)."""
        ang = self.angles_at(phase)
        fp = foot_points(ang, None, self.proportions)
        q = np.minimum(np.floor(phase * 4.0).astype(np.int64), 3)
        anchor = fp[np.arange(len(phase)), _ANCHOR[q]]
        pos = np.empty((len(phase), 3))
        pos[:, 0] = self._cx[q] - anchor[:, 0]
        pos[:, 1] = self._cy[q] - anchor[:, 1]
        pos[:, 2] = -fp[:, :, 2].min(axis=1)
        fp += pos[:, None, :]
        contact = np.empty((len(phase), 2), dtype=bool)
        contact[:, 1] = phase <= 0.5
        contact[:, 0] = (phase >= 0.5) | (phase == 0.0)
        return ang, pos, contact, fp

    # ---------------------------------------------------------------- sampling

    def _frames(self, t: np.ndarray, cycle: np.ndarray, phase: np.ndarray) -> Frames:
        ang, pos, contact, fp = self._in_cycle(phase)
        adv = cycle * self.stride_m
        pos[:, 0] += adv
        fp[:, :, 0] += adv[:, None]
        return Frames(time_s=t, cycle=cycle, phase=phase, angles=ang, pelvis_pos=pos,
                      contact=contact, foot_points=fp)

    def sample(self, times_s: np.ndarray) -> Frames:
        """Frames at any times (seconds from the first right heel strike)."""
        t = np.atleast_1d(np.asarray(times_s, dtype=float))
        if not np.all(np.isfinite(t)):
            raise UsageError("times must be finite numbers", key="times")
        u = t / self.period_s
        cycle = np.floor(u).astype(np.int64)
        phase = u - cycle
        wrap = phase >= 1.0
        cycle[wrap] += 1
        phase[wrap] = 0.0
        return self._frames(t, cycle, phase)

    def keyframe_poses(self) -> Frames:
        """The 8 keyframes of the first cycle (frames 0, 4, ..., 28 of 32)."""
        return self.sample(np.arange(8) * self.period_s / 8.0)

    def frame_count(self, rate_hz: float, *, cycles: float | None = None,
                    duration_s: float | None = None) -> int:
        """Frames (at t = k / rate, t < duration) that :meth:`sample_rate` yields."""
        rate_hz = positive(rate_hz, "rate")
        if cycles is not None and duration_s is not None:
            raise UsageError("give cycles or duration, not both", key="cycles")
        if duration_s is None:
            duration_s = positive(1.0 if cycles is None else cycles, "cycles") * self.period_s
        duration_s = positive(duration_s, "duration")
        return max(1, math.ceil(duration_s * rate_hz - 1e-9))

    def sample_rate(self, rate_hz: float, *, cycles: float | None = None,
                    duration_s: float | None = None, chunk: int = 65536) -> Iterator[Frames]:
        """Frames at t = k / rate_hz for t < duration (default one cycle), in chunks of at
        most ``chunk`` frames, so memory stays flat however long the walk.

        When rate * period is a ratio n/q of small integers the sample phases repeat every
        n frames: one super-period is computed once and reused (exact, since the phase is
        then computed from integers)."""
        n_frames = self.frame_count(rate_hz, cycles=cycles, duration_s=duration_s)
        if chunk <= 0:
            raise UsageError(f"chunk {chunk} must be positive", key="chunk")
        per = rate_hz * self.period_s
        frac = Fraction(per).limit_denominator(1000)
        exact = frac.numerator > 0 and abs(float(frac) - per) <= 1e-9 * per \
            and frac.numerator <= 200_000
        for start in range(0, n_frames, chunk):
            k = np.arange(start, min(start + chunk, n_frames), dtype=np.int64)
            t = k / rate_hz
            if not exact:
                yield self.sample(t)
                continue
            n, q = frac.numerator, frac.denominator
            ang, pos, contact, fp = self._table(n, q)
            phases = np.arange(n) / n
            kq = k * q
            cycle = kq // n
            r = kq % n
            adv = cycle * self.stride_m
            p = pos[r]
            p[:, 0] += adv
            f = fp[r]
            f[:, :, 0] += adv[:, None]
            yield Frames(time_s=t, cycle=cycle, phase=phases[r], angles=ang[r], pelvis_pos=p,
                         contact=contact[r], foot_points=f, pattern=r)

    def _table(self, n: int, q: int) -> tuple:
        key = (n, q)
        if key not in self._cache:
            self._cache.clear()
            self._cache[key] = self._in_cycle(np.arange(n) / n)
        return self._cache[key]

    def describe(self) -> str:
        return (f"mood {self.mood.name}, proportions {self.proportions.name}, {self.interp}: "
                f"cycle {self.period_s:.3f} s, stride {self.stride_m:.3f} m, "
                f"speed {self.speed_mps:.3f} m/s")


def _clearance_breaches(walk: Walk) -> list[str]:
    """The airborne foot must stay above the ground: between hand-overs the support
    foot's anchor is the lowest point.  Tolerance: 0.1 % of the leg length (just after
    extended the rear toe may graze the ground for an instant; the paper has no double
    support)."""
    n = 512
    ph = (np.arange(n) + 0.5) / n
    _, pos, _, fp = walk._in_cycle(ph)
    q = np.minimum(np.floor(ph * 4).astype(int), 3)
    anchor_z = fp[np.arange(n), _ANCHOR[q], 2]
    # only a point of the airborne foot counts here (points 0, 1 left; 2, 3 right): a
    # support foot that tips is the foot-flat rule's breach, reported by the keyframes
    airborne = np.where(q[:, None] < 2, np.array([0, 1]), np.array([2, 3]))
    swing_low = fp[np.arange(n)[:, None], airborne, 2].min(axis=1)
    bad = (anchor_z > 1e-3 * walk.proportions.leg_length) & (swing_low <= 0.0)
    if not bad.any():
        return []
    i = int(np.nonzero(bad)[0][0])
    side = "left" if q[i] < 2 else "right"
    return [f"{side} foot (airborne) at phase {ph[i]:.3f}: would go {anchor_z[i] * 1000:.1f} mm "
            "below the ground; raise it (more knee flexion or ankle dorsiflexion in swing, "
            "less pelvis.y)"]


def _on_body(p: Proportions) -> str:
    """How a refusal names the body a mood was checked for."""
    where = f" of {p.source}" if p.source else ""
    return f"checked for the proportions {p.name!r}{where}"


def _check_on_human(m: Mood, interp: str) -> None:
    """A mood is written for the human body: it must keep the rules there, whatever body it
    is then fitted to."""
    human = load_proportions("human")
    own = solve_keyframes(m, human, arms=False)
    breaches = list(own.breaches) + _clearance_breaches(
        Walk(m, human, own, interp, default_period(m, human)))
    if breaches:
        raise RuleError(breaches, file=m.file,
                        checked_for="on the human body the mood is written for")


def _keyframes_for(m: Mood, p: Proportions, interp: str, nearest: bool) -> KeyframeSet:
    """The keyframes of ``m`` on the body ``p``: on the human body the mood's own values; on
    another its own values where they keep the rules there with the fit's margins, else
    the values :func:`biped.synthesis.bodyfit.fit_legs` derives from them."""
    ks = solve_keyframes(m, p, nearest=nearest)
    if p == load_proportions("human"):
        return ks
    _check_on_human(m, interp)
    if not ks.breaches and meets_margins(ks.support, ks.airborne, m, p):
        return ks
    fit = fit_legs(m, p)
    if fit.legs is None:
        return ks  # its breaches are reported by the caller
    return solve_keyframes(m, p, nearest=nearest, legs=fit.legs, fitted=fit.changes)


def build_walk(mood: Mood | str, proportions: Proportions | str = "human", *,
               interp: str = "linear", period_s: float | None = None,
               nearest_reach: bool = False) -> Walk:
    """The walk of ``mood`` for ``proportions``.

    Raises :class:`~biped.errors.RuleError` listing every rule of the paper's section 4
    the mood breaks (by dof and keyframe), :class:`~biped.errors.ReachError` for a hand
    target out of reach (unless ``nearest_reach``: then the nearest point, with a warning).
    ``period_s`` overrides the mood's Froude-scaled cycle duration.  On a body other than
    the human one the leg values are fitted to the body where they need to be
    (:mod:`biped.synthesis.bodyfit`); a refusal then says which proportions it was checked
    for, and from which config file.
    """
    p = load_proportions(proportions)
    m = load_mood(mood)
    if interp not in INTERPOLATIONS:
        raise UsageError(f"unknown interpolation {interp!r}; valid: {', '.join(INTERPOLATIONS)}",
                         key="interp")
    human = p == load_proportions("human")
    try:
        ks = _keyframes_for(m, p, interp, nearest_reach)
    except ReachError as err:
        if human:
            raise
        raise ReachError(f"{err.message} ({_on_body(p)})", file=err.file, line=err.line,
                         key=err.key) from None
    breaches = list(ks.breaches)
    period = default_period(m, p) if period_s is None else positive(period_s, "period")
    walk = Walk(m, p, ks, interp, period)
    breaches += _clearance_breaches(walk)  # with the others: every broken rule is listed
    if breaches:
        raise RuleError(breaches, file=m.file, checked_for=None if human else _on_body(p))
    return walk
