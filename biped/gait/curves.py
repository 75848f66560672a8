"""Periodic joint curves of the cycle's phase, for the joints the balance does not set
(arms, head): a truncated Fourier series per joint, so a curve is smooth (its speed and
acceleration, which the ZMP and the servo commands need, exist everywhere) and cheap to
evaluate at any phase.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["JointCurves", "HARMONICS"]

#: Harmonics kept by :meth:`JointCurves.fit`: a walk's arm and head curves are within a few
#: hundredths of a degree of their first six harmonics (the paper's keyframes are 1/8 of a
#: cycle apart, so the 7th and higher carry the keyframes' corners, not the swing).
HARMONICS = 6


@dataclass(frozen=True)
class JointCurves:
    """Degrees of ``joints`` (body joint names) as functions of the phase p in [0, 1):
    q_j(p) = a0 + sum_k (a_k cos 2 pi k p + b_k sin 2 pi k p); ``coef[j]`` is
    (a0, a1, b1, a2, b2, ...).  Tuples, so that :class:`~biped.gait.params.GaitParams`
    holding a set stays hashable and comparable."""

    joints: tuple[str, ...]
    coef: tuple[tuple[float, ...], ...]

    @classmethod
    def fit(cls, joints: tuple[str, ...], samples_deg: np.ndarray,
            harmonics: int = HARMONICS) -> "JointCurves":
        """The first ``harmonics`` harmonics of curves sampled at phases k / M, k = 0..M-1
        (``samples_deg`` (M, len(joints)), M > 2 * harmonics)."""
        x = np.asarray(samples_deg, dtype=float)
        m = len(x)
        if x.ndim != 2 or x.shape[1] != len(joints) or m <= 2 * harmonics:
            raise ValueError(f"samples ({x.shape}) must be (M > {2 * harmonics}, "
                             f"{len(joints)})")
        f = np.fft.rfft(x, axis=0) / m
        rows = []
        for j in range(len(joints)):
            c = [float(f[0, j].real)]
            for k in range(1, harmonics + 1):
                c += [float(2 * f[k, j].real), float(-2 * f[k, j].imag)]
            rows.append(tuple(c))
        return cls(joints=tuple(joints), coef=tuple(rows))

    @property
    def harmonics(self) -> int:
        return (len(self.coef[0]) - 1) // 2 if self.coef else 0

    def _basis(self, phase: np.ndarray, order: int) -> np.ndarray:
        """(N, 2K+1) the basis functions' ``order``-th derivative in the phase."""
        p = np.asarray(phase, dtype=float).reshape(-1)
        k = np.arange(1, self.harmonics + 1)
        w = 2 * np.pi * k
        arg = np.outer(p, w)
        c, s = np.cos(arg), np.sin(arg)
        out = np.empty((len(p), 2 * len(k) + 1))
        out[:, 0] = 1.0 if order == 0 else 0.0
        # d/dp cos = -w sin, d/dp sin = w cos; every second derivative flips the sign
        dc = [c, -s, -c, s][order % 4]
        ds = [s, c, -s, -c][order % 4]
        out[:, 1::2] = dc * w ** order
        out[:, 2::2] = ds * w ** order
        return out

    def at(self, phase: np.ndarray, order: int = 0) -> np.ndarray:
        """(N, len(joints)) degrees (``order`` > 0: its derivatives in the phase, degrees
        per cycle^order) at ``phase`` (N,)."""
        return self._basis(phase, order) @ np.array(self.coef, dtype=float).T

    @property
    def mean_deg(self) -> np.ndarray:
        """(len(joints),) the curves' mean over the cycle."""
        return np.array([c[0] for c in self.coef], dtype=float)

    def extremes_deg(self, samples: int = 720) -> tuple[np.ndarray, np.ndarray]:
        """Each curve's least and largest value over the cycle (on a fine grid)."""
        v = self.at(np.arange(samples) / samples)
        return v.min(axis=0), v.max(axis=0)

    def moved(self, shift_deg: np.ndarray, scale: np.ndarray | None = None) -> "JointCurves":
        """Each curve scaled about its mean by ``scale`` (default 1) and shifted."""
        sc = np.ones(len(self.joints)) if scale is None else np.asarray(scale, dtype=float)
        rows = []
        for c, d, s in zip(self.coef, np.asarray(shift_deg, dtype=float), sc):
            rows.append((float(c[0] + d),) + tuple(float(v * s) for v in c[1:]))
        return JointCurves(joints=self.joints, coef=tuple(rows))

    def blend(self, other: "JointCurves", weight: float) -> "JointCurves":
        """These curves moved ``weight`` of the way to ``other``'s (same joints)."""
        if other.joints != self.joints or other.harmonics != self.harmonics:
            raise ValueError("curves of different joints or harmonics do not blend")
        w = float(weight)
        return JointCurves(joints=self.joints, coef=tuple(
            tuple(float(a + w * (b - a)) for a, b in zip(ca, cb))
            for ca, cb in zip(self.coef, other.coef)))
