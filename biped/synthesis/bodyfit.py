"""Fit a mood to a body: the leg values a body needs, derived from the mood's own.

A mood's values are written for the human body.  As the paper says, "the actual values that
define the keyframes depend on the proportions of the model's joints": on the ROBOTIS OP3,
whose sole is half a leg long and centred under the ankle, the human heel strike leaves the
front heel lower than the rear toe can reach, and the long swing foot scrapes the ground.
:func:`fit_legs` finds the leg values nearest to the mood's (least squares, in degrees) for
which every rule holds on the body, with margins:

- the extrema stay at their instants of Figure 5, each value at least ``ORDER_MARGIN_DEG``
  beyond its neighbour on the way to the next extremum;
- the support foot flat at recoil and passing, the toe flat at anticipation (support leg)
  and at extended (rear leg), the support heel lifted at anticipation (these are derived
  values, so they hold by construction);
- every value within the skeleton's joint limits, and no knee hyperextended that the mood
  did not hyperextend;
- both feet on the ground at extended (the rear hip, which sets the stride, is a variable
  of the fit with this equation);
- the swing foot at least ``SWING_MARGIN`` (a share of the leg length) above the ground
  from recoil to anticipation, and not below it from extended to recoil and from
  anticipation to the next heel strike.

The rules are linear in the leg values except the two ground contacts, which are
linearised (finite differences of the forward kinematics) and re-linearised at every step
of a sequential quadratic programme.  Each step's quadratic programme is solved exactly, as a
least-distance problem through non-negative least squares (Lawson & Hanson, Solving Least
Squares Problems, 1974, ch. 23); a step is taken when it lowers a merit (the distance plus a
heavy price on the ground rules broken), halved up to twice, else the trust region shrinks.
:func:`biped.synthesis.walk.build_walk` fits only a mood that does not already keep the
rules on the body with these margins (:func:`meets_margins`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from biped.synthesis import skeleton
from biped.synthesis.interp import slopes_of
from biped.synthesis.keyframes import (EXTREMA, LegValues, foot_pitch, keyframe_table,
                                       rear_thigh_roots)
from biped.synthesis.kinematics import foot_points
from biped.synthesis.mood import KEYFRAMES, LEG_DOFS, Mood
from biped.synthesis.proportions import Proportions

__all__ = ["fit_legs", "meets_margins", "swing_clearance", "Fit", "SWING_MARGIN",
           "ORDER_MARGIN_DEG",
           # the pieces a fit to a recording (:mod:`biped.synthesis.fit`) builds on
           "FREE_VALUES", "N_FREE", "REAR_HIP", "GROUND_UNIT", "GROUND_NEED", "Poses",
           "leg_values", "linear_rules", "ground_gaps", "solve_qp", "start_values"]

SWING_MARGIN = 0.01  # of the leg length: 2.5 mm on the OP3, 9 mm on the human body
ORDER_MARGIN_DEG = 0.5
_GRAZE = 1e-3  # of the leg length: what a foot may touch the ground with at a hand-over

# The fit's variables: every leg value the rules do not derive, plus the rear hip at
# extended (derived by "both feet down", but here a variable with that equation).
FREE_VALUES: tuple[tuple[str, str, int], ...] = (
    tuple(("support", "thigh.x", k) for k in range(4))
    + tuple(("support", "shin.x", k) for k in range(4))
    + (("support", "heel.x", 0), ("support", "heel.x", 3))
    + tuple(("airborne", "thigh.x", k) for k in range(4))
    + tuple(("airborne", "shin.x", k) for k in range(4))
    + tuple(("airborne", "heel.x", k) for k in range(4)))
REAR_HIP = FREE_VALUES.index(("airborne", "thigh.x", 0))
N_FREE = len(FREE_VALUES)
# the swing of the left leg (airborne in the first half; the second half mirrors it), at
# every 128th of the cycle between the hand-overs, recoil and anticipation included
_PHASES = np.arange(1, 64) / 128.0
_MID_SWING = (_PHASES >= 0.125) & (_PHASES <= 0.375)


def leg_values(x: np.ndarray) -> tuple[LegValues, LegValues]:
    """Support and airborne leg values from the fit's variables, the derived ones derived."""
    v = {(leg, d): [0.0] * 4 for leg in ("support", "airborne") for d in LEG_DOFS}
    for value, (leg, dof, k) in zip(x, FREE_VALUES):
        v[(leg, dof)][k] = float(value)
    s, a = "support", "airborne"
    for k in (1, 2):  # support foot flat
        v[(s, "heel.x")][k] = v[(s, "shin.x")][k] - v[(s, "thigh.x")][k]
    v[(s, "toe.x")][3] = foot_pitch(v[(s, "thigh.x")][3], v[(s, "shin.x")][3], v[(s, "heel.x")][3])
    v[(a, "toe.x")][0] = foot_pitch(v[(a, "thigh.x")][0], v[(a, "shin.x")][0], v[(a, "heel.x")][0])
    return ({d: tuple(v[(s, d)]) for d in LEG_DOFS}, {d: tuple(v[(a, d)]) for d in LEG_DOFS})


def _sequences(x: np.ndarray) -> dict[str, np.ndarray]:
    """One leg's 8 values per dof over its own cycle (support 0-3, airborne 4-7)."""
    sup, air = leg_values(x)
    return {d: np.array(sup[d] + air[d]) for d in LEG_DOFS}


def linear_rules(x0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rules that are linear in the variables, as ``A x >= b``: the extrema at their
    instants (with the margin), the rear toe the cycle's max, the support heel lifted at
    anticipation, the joint limits."""
    base = _sequences(np.zeros(N_FREE))
    unit = [_sequences(e) for e in np.eye(N_FREE)]

    def value(dof: str, j: int) -> tuple[np.ndarray, float]:
        return np.array([u[dof][j] - base[dof][j] for u in unit]), float(base[dof][j])

    rows: list[np.ndarray] = []
    bounds: list[float] = []

    def at_least(dof: str, j: int, other: str | None, i: int, margin: float) -> None:
        """value(dof, j) - value(other, i) >= margin (other None: value(dof, j) >= margin)."""
        a, c = value(dof, j)
        if other is not None:
            a2, c2 = value(other, i)
            a, c = a - a2, c - c2
        rows.append(a)
        bounds.append(margin - c)

    m = ORDER_MARGIN_DEG
    for dof in ("thigh.x", "shin.x", "heel.x"):
        spec = EXTREMA[dof]
        for i in range(8):
            j = (i + 1) % 8
            nxt = next((j + s) % 8 for s in range(8) if (j + s) % 8 in spec)
            if "max" in spec[nxt]:
                at_least(dof, j, dof, i, m)
            else:
                at_least(dof, i, dof, j, m)
        for ext, kind in spec.items():
            if kind in ("max", "min"):
                for j in range(8):
                    if j != ext:
                        if kind == "max":
                            at_least(dof, ext, dof, j, m)
                        else:
                            at_least(dof, j, dof, ext, m)
    at_least("toe.x", 4, "toe.x", 3, m)
    at_least("toe.x", 4, None, 0, m)
    at_least("toe.x", 3, None, 0, 0.0)
    start = _sequences(x0)
    for dof in LEG_DOFS:
        lo, hi = skeleton.JOINT_LIMITS[f"right_{dof}"]
        for j in range(8):
            # a knee the mood keeps straight or bent stays off hyperextension, with 0.01 deg
            # to spare so that a servo limit at 0 is not touched by rounding
            low = (max(lo, start[dof][j] if start[dof][j] < 0 else 0.01) if dof == "shin.x"
                   else lo)
            a, c = value(dof, j)
            rows += [a, -a]
            bounds += [low - c, -hi + c]
    A, b = np.array(rows), np.array(bounds)
    keep = np.abs(A).max(axis=1) > 0  # drop rows on values no variable moves (the toes' 0s)
    return A[keep], b[keep]


class Poses:
    """The keyframe table as an affine function of the fit's variables (the rules, the
    pelvis and the posture are linear in them): ``table(x) = T0 + sum_i x_i T_i``."""

    def __init__(self, mood: Mood):
        self.mood = mood
        self.t0 = keyframe_table(*leg_values(np.zeros(N_FREE)), mood)
        self.ti = np.array([keyframe_table(*leg_values(e), mood) - self.t0
                            for e in np.eye(N_FREE)])

    def tables(self, X: np.ndarray) -> np.ndarray:
        return self.t0 + np.tensordot(X, self.ti, axes=1)


def _curves(tables: np.ndarray) -> np.ndarray:
    """The angles (m, 2 x phases, 55) at ``_PHASES`` of each table's walk, interpolated
    linearly (as the paper) and by the smooth curves of :mod:`biped.synthesis.interp`: the
    swing foot must clear the ground with either."""
    u8 = _PHASES * 8.0
    seg = np.floor(u8).astype(np.int64)
    u = (u8 - seg)[None, :, None]
    k0, k1 = tables[:, seg], tables[:, seg + 1]
    linear = k0 * (1.0 - u) + k1 * u
    m = slopes_of(tables) / 8.0
    m0, m1 = m[:, seg], m[:, seg + 1]
    smooth = (k0 + u * (m0 + u * (3 * (k1 - k0) - 2 * m0 - m1 + u * (2 * (k0 - k1) + m0 + m1))))
    return np.concatenate([linear, smooth], axis=1)


def ground_gaps(X: np.ndarray, poses: Poses, p: Proportions) -> tuple[np.ndarray, np.ndarray]:
    """For each row of variables: the height of the rear toe tip above the front heel at
    extended, and the swing foot's height above the support foot's anchor at ``_PHASES``
    (the lower of the linear and the smooth walk), both in leg lengths."""
    tables = poses.tables(X)  # (m, 8, 55)
    angles = _curves(tables)
    m, n = angles.shape[:2]
    fp = foot_points(np.concatenate([angles.reshape(m * n, -1), tables[:, 0]]), None, p)
    swing, extended = fp[:m * n].reshape(m, n, 4, 3), fp[m * n:]
    gap = extended[:, 1, 2] - extended[:, 2, 2]  # left toe tip - right heel back
    early = np.tile(_PHASES < 0.25, 2)
    anchor = np.where(early, swing[:, :, 2, 2], swing[:, :, 3, 2])
    low = np.minimum(swing[:, :, 0, 2], swing[:, :, 1, 2]) - anchor
    half = len(_PHASES)
    return gap / p.leg_length, np.minimum(low[:, :half], low[:, half:]) / p.leg_length


def swing_clearance(sup: LegValues, air: LegValues, mood: Mood, p: Proportions) -> tuple[float, float]:
    """(lowest swing-foot height from recoil to anticipation, lowest at the hand-overs), in
    leg lengths, the lower of the linear and the smooth walk."""
    x = np.array([(sup if leg == "support" else air)[dof][k] for leg, dof, k in FREE_VALUES])
    _, c = ground_gaps(x[None], Poses(mood), p)
    return float(c[0, _MID_SWING].min()), float(c[0, ~_MID_SWING].min())


def meets_margins(sup: LegValues, air: LegValues, mood: Mood, p: Proportions) -> bool:
    """The swing foot clears the ground with the margins of the fit."""
    mid, ends = swing_clearance(sup, air, mood, p)
    return mid >= SWING_MARGIN - 1e-9 and ends >= -_GRAZE


def _nnls(E: np.ndarray, f: np.ndarray, start: np.ndarray | None = None) -> np.ndarray:
    """argmin ||E l - f|| over l >= 0: the active-set method of Lawson & Hanson (Solving
    Least Squares Problems, 1974, ch. 23), started from the set ``start`` (a boolean mask,
    e.g. the previous solution's) where given."""
    n = E.shape[1]
    lam = np.zeros(n)
    passive = np.zeros(n, dtype=bool)
    tol = 1e-10 * max(1.0, float(np.abs(E).max()))
    if start is not None and start.shape == (n,) and start.any():
        passive = start.copy()
        while passive.any():  # drop what the warm start would make negative
            z = np.zeros(n)
            z[passive] = np.linalg.lstsq(E[:, passive], f, rcond=None)[0]
            if np.all(z[passive] > tol):
                lam = z
                break
            passive &= z > tol
    for _ in range(3 * n):
        w = E.T @ (f - E @ lam)
        free = ~passive & (w > tol)
        if not free.any():
            break
        passive[np.argmax(np.where(free, w, -np.inf))] = True
        while True:
            z = np.zeros(n)
            z[passive] = np.linalg.lstsq(E[:, passive], f, rcond=None)[0]
            if np.all(z[passive] > 0):
                lam = z
                break
            bad = passive & (z <= 0)
            step = np.min(lam[bad] / (lam[bad] - z[bad]))
            lam = lam + step * (z - lam)
            passive &= lam > tol
    return lam


def solve_qp(P: np.ndarray, q: np.ndarray, C: np.ndarray, lo: np.ndarray, hi: np.ndarray,
        warm: dict | None = None) -> np.ndarray | None:
    """argmin 1/2 d'Pd + q'd subject to lo <= C d <= hi (P diagonal, positive), or None
    when no d meets the rows: a least-distance problem solved through NNLS (Lawson &
    Hanson, ch. 23)."""
    s = 1.0 / np.sqrt(np.diag(P))
    u0 = -s * q  # the unconstrained minimum, in u = sqrt(P) d
    rows, bounds = [], []
    for sign, bound in ((1.0, lo), (-1.0, hi)):
        keep = np.isfinite(bound)
        rows.append(sign * C[keep] * s)
        bounds.append(sign * bound[keep])
    G, h = np.concatenate(rows), np.concatenate(bounds)
    h = h - G @ u0  # v = u - u0: min ||v|| subject to G v >= h
    norm = np.linalg.norm(G, axis=1)
    if np.any((norm < 1e-12) & (h > 1e-12)):
        return None  # a row that no d can meet
    keep = norm >= 1e-12
    G, h = G[keep] / norm[keep, None], h[keep] / norm[keep]
    E = np.vstack([G.T, h[None, :]])
    f = np.zeros(E.shape[0])
    f[-1] = 1.0
    lam = _nnls(E, f, None if warm is None else warm.get("active"))
    if warm is not None:
        warm["active"] = lam > 0
    r = E @ lam - f
    if abs(r[-1]) < 1e-12:
        return None  # the rows contradict each other
    return s * (u0 - r[:-1] / r[-1])


@dataclass(frozen=True)
class Fit:
    """Fitted leg values (None when no values meet the rules) and what moved: one line per
    value changed by more than 0.05 deg."""

    legs: tuple[LegValues, LegValues] | None
    changes: tuple[str, ...]


def start_values(mood: Mood, p: Proportions) -> np.ndarray:
    x0 = np.array([np.nan if mood.leg(leg)[dof][k] is None else mood.leg(leg)[dof][k]
                   for leg, dof, k in FREE_VALUES], dtype=float)
    # the rear hip: the mood's own solution where there is one, else just beyond the hip's
    # other low values (it is the cycle's minimum)
    rear_low = min(mood.support["thigh.x"][3], mood.airborne["thigh.x"][1])
    sup, air = leg_values(np.nan_to_num(x0, nan=rear_low - 2 * ORDER_MARGIN_DEG))
    roots = [r for r in rear_thigh_roots(sup, air, mood, p, bisections=12) if r < rear_low]
    x0[REAR_HIP] = roots[0] if roots else rear_low - 2 * ORDER_MARGIN_DEG
    return x0


GROUND_UNIT = np.radians(1.0)  # the ground rows in "leg length x 1 degree"
# aim a little beyond the margins the result is held to (the linearisation is inexact)
GROUND_NEED = np.where(_MID_SWING, 1.05 * SWING_MARGIN, 0.5 * _GRAZE)


def _merit(x: np.ndarray, x0: np.ndarray, P: np.ndarray, poses: Poses,
           p: Proportions) -> float:
    """The distance from the mood's values plus a heavy price on the ground rules broken."""
    gap, c = ground_gaps(x[None], poses, p)
    broken = abs(gap[0]) + np.maximum(GROUND_NEED - c[0], 0.0).sum()
    return 0.5 * float((x - x0) @ P @ (x - x0)) + 1e4 * float(broken) / GROUND_UNIT


@dataclass
class _Linearised:
    """The rules around ``x``: the linear ones exactly, the ground contacts to first order
    (finite differences); rows in degrees (the ground in "leg length x 1 degree")."""

    x: np.ndarray
    C: np.ndarray
    lo: np.ndarray
    hi: np.ndarray

    @classmethod
    def at(cls, x: np.ndarray, A: np.ndarray, b: np.ndarray, poses: Poses,
           p: Proportions) -> "_Linearised":
        h = 1e-4
        gap, c = ground_gaps(x[None], poses, p)
        G, Cc = ground_gaps(x[None] + h * np.eye(N_FREE), poses, p)
        J_gap, J_c = (G - gap[0]) / h, ((Cc - c[0]) / h).T
        C = np.concatenate([A, J_gap[None] / GROUND_UNIT, J_c / GROUND_UNIT])
        lo = np.concatenate([b - A @ x, [-gap[0] / GROUND_UNIT],
                             (GROUND_NEED - c[0]) / GROUND_UNIT])
        hi = np.concatenate([np.full(len(b), np.inf), [-gap[0] / GROUND_UNIT],
                             np.full(len(GROUND_NEED), np.inf)])
        return cls(x, C, lo, hi)

    def step(self, x0: np.ndarray, P: np.ndarray, trust: float, warm: dict) -> np.ndarray | None:
        """The step to the values nearest the mood's ``x0`` that meet these rows, within a
        trust region (widened when the rows cannot be met inside it)."""
        C = np.concatenate([self.C, np.eye(N_FREE)])
        for box in (trust, 4 * trust, 16 * trust):
            d = solve_qp(P, P @ (self.x - x0), C, np.concatenate([self.lo, np.full(N_FREE, -box)]),
                    np.concatenate([self.hi, np.full(N_FREE, box)]), warm)
            if d is not None:
                return d
        return None


def _settle(x0: np.ndarray, A: np.ndarray, b: np.ndarray, poses: Poses,
            p: Proportions) -> np.ndarray:
    """The sequential quadratic programme, from the mood's values ``x0``: until the rules
    hold and a step moves no value by half a degree (or no step lowers the merit)."""
    weight = np.ones(N_FREE)
    weight[REAR_HIP] = 0.1  # the stride is free at extended (the paper's section 4)
    P = np.diag(weight ** 2)
    x, trust, warm = x0.copy(), 8.0, {}
    merit = _merit(x, x0, P, poses, p)
    rows = _Linearised.at(x, A, b, poses, p)
    for _ in range(60):
        d = rows.step(x0, P, trust, warm)
        if d is None or (np.abs(d).max() < 0.05 and _rear_hip_within_limit(x, poses.mood, p)):
            break
        for t in (1.0, 0.5, 0.25):  # backtrack on the merit (the linear rules stay met)
            m = _merit(x + t * d, x0, P, poses, p)
            if m < merit:
                x, merit = x + t * d, m
                break
        else:
            trust /= 4.0  # the same rows, a smaller region
            if trust < 1e-3:
                break
            continue
        if (t * np.abs(d).max() < 0.5 and meets_margins(*leg_values(x), poses.mood, p)
                and _rear_hip_within_limit(x, poses.mood, p)):
            break
        rows = _Linearised.at(x, A, b, poses, p)
    return x


def _rear_hip_within_limit(x: np.ndarray, mood: Mood, p: Proportions) -> bool:
    """Both feet can be put exactly on the ground at extended by the rear hip within its
    joint limit (else the programme must go on: a rear hip stopped at its limit with the
    feet a hair apart has no exact solution for :func:`_fit` to take)."""
    return bool(rear_thigh_roots(*leg_values(x), mood, p, bisections=12))


def _fit(mood: Mood, p: Proportions) -> Fit:
    x0 = start_values(mood, p)
    A, b = linear_rules(x0)
    x = _settle(x0, A, b, Poses(mood), p)
    sup, air = leg_values(x)
    roots = rear_thigh_roots(sup, air, mood, p)  # both feet exactly down
    if roots:
        x[REAR_HIP] = min(roots, key=lambda r: abs(r - x[REAR_HIP]))
        sup, air = leg_values(x)
    # the exact rear hip may eat a little into the fit's own margins; the rules themselves
    # are checked again by solve_keyframes
    ok = (bool(roots) and np.all(A @ x >= b - 0.5 * ORDER_MARGIN_DEG)
          and meets_margins(sup, air, mood, p))
    changes = tuple(
        f"{dof} ({leg} leg) at {KEYFRAMES[k]}: {x0[i]:.1f} -> {x[i]:.1f}"
        for i, (leg, dof, k) in enumerate(FREE_VALUES)
        if i != REAR_HIP and abs(x[i] - x0[i]) > 0.05)
    return Fit(legs=(sup, air) if ok else None, changes=changes)


def _key(mood: Mood) -> tuple:
    """What the fit depends on, hashable: the legs and the pelvis (the feet do not move with
    the trunk, the head or the arms)."""
    return (tuple(mood.support[d] for d in LEG_DOFS), tuple(mood.airborne[d] for d in LEG_DOFS),
            tuple(mood.pelvis_y), tuple(mood.pelvis_z))


@lru_cache(maxsize=256)
def _fit_cached(key: tuple, p: Proportions) -> Fit:
    sup, air, pelvis_y, pelvis_z = key
    mood = Mood(name="", description="", cycle_s=1.0, support=dict(zip(LEG_DOFS, sup)),
                airborne=dict(zip(LEG_DOFS, air)), pelvis_y=pelvis_y, pelvis_z=pelvis_z,
                hands={}, posture={})
    return _fit(mood, p)


def fit_legs(mood: Mood, p: Proportions) -> Fit:
    """The leg values of ``mood`` fitted to the body ``p`` (see the module's docstring);
    the same mood on the same body is fitted once per process."""
    return _fit_cached(_key(mood), p)
