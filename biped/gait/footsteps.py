"""Footsteps: where each sole is, when it swings, and the ZMP reference that goes with it.

A sole is flat on the ground (z = 0, level, facing forward) except while it swings; a
swing moves it from one footprint to the next with a horizontal profile
(:func:`swing_advance`: minimum jerk, or a cruise between two smooth ramps) and a height
profile (:class:`~biped.gait.params.SwingShape`), both with zero velocity and acceleration
at lift-off and at the strike: the sole lifts and lands flat and softly, and a support sole
never slips.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from biped.gait.body import Side
from biped.gait.params import SwingShape

__all__ = ["Swing", "FootTrack", "minimum_jerk", "swing_advance", "swing_height", "ZmpKnots"]


def minimum_jerk(s: np.ndarray) -> np.ndarray:
    """10 s^3 - 15 s^4 + 6 s^5: 0 -> 1 with zero velocity and acceleration at both ends."""
    return s * s * s * (10.0 + s * (-15.0 + 6.0 * s))


def swing_advance(s: np.ndarray, ramp: float = 0.0) -> np.ndarray:
    """How far (0 .. 1) the swing foot has gone at s in [0, 1]: ``ramp`` 0 minimum jerk;
    else its speed rises smoothly (3x^2 - 2x^3) over the first ``ramp`` of the swing, holds
    and falls over the last ``ramp``: zero speed and acceleration at both ends still, but a
    lower top speed than minimum jerk's 1.875 times the mean (1 / (1 - ramp)).  The hip
    reverses from pushing the body over the stance foot to swinging the leg forward, so a
    swing at its servos' top speed for longer asks less of them than a bell of speed: on
    the OP3 at 165 steps a minute with servos 30 % softer, ramp 0.2 walks where minimum
    jerk falls (docs/gait.md)."""
    s = np.asarray(s, dtype=float)
    if ramp <= 0.0:
        return minimum_jerk(s)
    top = 1.0 / (1.0 - ramp)

    def rise(u: np.ndarray) -> np.ndarray:  # the distance gone while the speed ramps up
        x = np.clip(u / ramp, 0.0, 1.0)
        return top * ramp * x ** 3 * (1.0 - 0.5 * x)

    cruise = top * (np.clip(s, ramp, 1.0 - ramp) - 0.5 * ramp)
    return np.where(s <= ramp, rise(s), np.where(s >= 1.0 - ramp, 1.0 - rise(1.0 - s), cruise))


def swing_height(s: np.ndarray, shape: SwingShape) -> np.ndarray:
    """Height fraction (0 .. 1) over the swing s in [0, 1]."""
    if shape is SwingShape.BUMP:
        u = s * (1.0 - s)
        return 64.0 * u * u * u
    rise = minimum_jerk(np.clip(3.0 * s, 0.0, 1.0))
    fall = minimum_jerk(np.clip(3.0 * (1.0 - s), 0.0, 1.0))
    return np.minimum(rise, fall)


@dataclass(frozen=True)
class Swing:
    """One swing of a foot: lift-off and strike times (s) and footprints (x, y); its own
    clearance (m) and toe-down pitch (rad) or None for the walk's."""

    t_lift: float
    t_land: float
    start: tuple[float, float]
    end: tuple[float, float]
    height_m: float | None = None
    pitch_rad: float | None = None


@dataclass(frozen=True)
class FootTrack:
    """A foot's whole timeline: its first footprint and its swings in time order."""

    side: Side
    start: tuple[float, float]
    swings: tuple[Swing, ...]

    def at(self, t: np.ndarray, height_m: float, shape: SwingShape, pitch_rad: float = 0.0,
           toe_m: float = 0.0, heel_m: float = 0.0, ramp: float = 0.0
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Sole centre (N, 3), sole pitch (N,) radians (toe down positive) and contact flag
        (N,) at times ``t``.  The pitch follows the height profile, so the sole lifts and
        lands level; a toe-down sole turns about its front edge (``toe_m`` ahead of the
        centre), a toe-up one about its back edge (``heel_m`` behind it), so the lowest
        point of the sole is the one that follows the height profile and never goes
        lower.  ``ramp``: the horizontal profile's (:func:`swing_advance`).  At the lift-off
        and strike instants the foot counts as down."""
        t = np.asarray(t, dtype=float)
        pos = np.zeros((len(t), 3))
        pos[:, :2] = self.start
        pitch = np.zeros(len(t))
        contact = np.ones(len(t), dtype=bool)
        if not self.swings:
            return pos, pitch, contact
        lift = np.array([s.t_lift for s in self.swings])
        land = np.array([s.t_land for s in self.swings])
        a = np.array([s.start for s in self.swings])
        b = np.array([s.end for s in self.swings])
        hs = np.array([height_m if s.height_m is None else s.height_m for s in self.swings])
        ps = np.array([pitch_rad if s.pitch_rad is None else s.pitch_rad for s in self.swings])
        k = np.searchsorted(lift, t, side="right") - 1
        on = k >= 0
        kk = np.maximum(k, 0)
        s = np.clip((t - lift[kk]) / (land[kk] - lift[kk]), 0.0, 1.0)
        xy = a[kk] + (b[kk] - a[kk]) * swing_advance(s, ramp)[:, None]
        rise = swing_height(s[on], shape)
        sp = ps[kk[on]]
        th = sp * rise
        arm = np.where(sp >= 0, toe_m, -heel_m)  # the pivot, ahead of the centre
        pos[on, :2] = xy[on]
        pos[on, 0] += arm * (1.0 - np.cos(th))
        pos[on, 2] = hs[kk[on]] * rise + arm * np.sin(th)
        pitch[on] = th
        contact[on] = ~((s[on] > 0.0) & (s[on] < 1.0))
        return pos, pitch, contact


@dataclass(frozen=True)
class ZmpKnots:
    """A piecewise-linear ZMP reference: knot times (K+1,) and points (K+1, 2)."""

    t: np.ndarray
    p: np.ndarray

    def at(self, t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        return np.stack([np.interp(t, self.t, self.p[:, 0]),
                         np.interp(t, self.t, self.p[:, 1])], axis=1)
