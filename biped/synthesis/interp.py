"""Periodic shape-preserving cubic interpolation through the 8 keyframes of a cycle.

Each dof is a periodic cubic Hermite curve through its keyframe values with node slopes
chosen as in Fritsch & Carlson (1980): zero at a local extremum, the harmonic mean of the
neighbouring secants elsewhere, never above 3x the smaller secant.  Such a curve is
monotone on every segment where the values are, so it adds no extremum and keeps every
extremum at its keyframe.

The walk also relies on linear relations between dofs holding *between* keyframes, not
only at them: the support foot stays flat from recoil to passing (heel = shin - thigh), the
support toe stays flat from passing to the next extended position (toe = shin - thigh -
heel), the thighs are counter-rotated copies of the pelvis.  Hermite interpolation is
linear in values and slopes, so a relation holds on a segment when it holds for the values
and for the slopes at both ends; the slopes at those keyframes are made to agree, only ever
by shrinking some toward zero, which keeps every curve inside the monotone region.
"""

from __future__ import annotations

import numpy as np

from biped.synthesis import skeleton

__all__ = ["hermite_slopes", "slopes_of", "fritsch_carlson"]

IDX = skeleton.DOF_INDEX


def fritsch_carlson(values: np.ndarray) -> np.ndarray:
    """Periodic node slopes (per unit phase) for values (..., 8, D) at phases k/8."""
    v = np.asarray(values, dtype=float)
    h = 1.0 / v.shape[-2]
    right = (np.roll(v, -1, axis=-2) - v) / h  # secant of the segment after node k
    left = np.roll(right, 1, axis=-2)  # secant of the segment before node k
    same = left * right > 0
    denom = np.where(same, left + right, 1.0)
    return np.where(same, 2.0 * left * right / denom, 0.0)


def _bound(v: np.ndarray, k: int) -> np.ndarray:
    """Largest slope magnitude at node k that keeps both neighbouring segments monotone
    (v (..., 8): one dof's node values)."""
    n = v.shape[-1]
    left = np.abs(v[..., k] - v[..., (k - 1) % n]) * n
    right = np.abs(v[..., (k + 1) % n] - v[..., k]) * n
    return 3.0 * np.minimum(left, right)


def hermite_slopes(ks) -> np.ndarray:
    """Node slopes (8,55), degrees per unit phase, for the keyframes ``ks``
    (a :class:`biped.synthesis.keyframes.KeyframeSet`)."""
    return slopes_of(ks.values)


def slopes_of(values: np.ndarray) -> np.ndarray:
    """Node slopes (..., 8, 55) for keyframe values (..., 8, 55): several tables at once."""
    v = np.asarray(values, dtype=float)
    m = fritsch_carlson(v)
    for side, off in (("right", 0), ("left", 4)):
        th, sh = IDX[f"{side}_thigh.x"], IDX[f"{side}_shin.x"]
        he, to = IDX[f"{side}_heel.x"], IDX[f"{side}_toe.x"]
        n1, n2, n3, n4 = ((off + k) % 8 for k in (1, 2, 3, 4))
        # recoil: shin and heel are at extrema (slope 0), so the flat foot needs thigh 0
        m[..., n1, th] = 0.0
        m[..., n1, sh] = m[..., n1, he] = 0.0
        # passing: shin at its local minimum; heel = shin - thigh => m_heel = -m_thigh
        m[..., n2, sh] = 0.0
        s = np.minimum(np.abs(m[..., n2, th]), np.abs(m[..., n2, he]))
        m[..., n2, th] = np.where(s != 0, np.copysign(s, m[..., n2, th]), 0.0)
        m[..., n2, he] = -m[..., n2, th]
        m[..., n2, to] = m[..., n2, sh] - m[..., n2, th] - m[..., n2, he]
        # anticipation: heel at its max; toe = shin - thigh - heel
        m[..., n3, he] = 0.0
        want = np.abs(m[..., n3, sh] - m[..., n3, th])
        b = _bound(v[..., :, to], n3)
        lam = np.where(want > b, b / np.where(want > b, want, 1.0), 1.0)
        m[..., n3, sh] *= lam
        m[..., n3, th] *= lam
        m[..., n3, to] = m[..., n3, sh] - m[..., n3, th] - m[..., n3, he]
        # next extended (rear leg): thigh at its min, toe at its max => shin = heel slope,
        # with opposite signs unless both are 0
        m[..., n4, th] = m[..., n4, to] = 0.0
        m[..., n4, sh] = m[..., n4, he] = 0.0
    return m
