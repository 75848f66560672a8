"""The cart-table / linear inverted pendulum model, solved exactly for a piecewise-linear ZMP.

Kajita et al. 2003 ("Biped walking pattern generation by using preview control of
zero-moment point"): with the centre of mass at a constant height z_c, the ZMP is
p = x - x''/omega^2, omega^2 = g / z_c, so x'' = omega^2 (x - p).  For p linear on a segment
(p = p_k + b_k tau) the solution is x = p + A cosh(omega tau) + B sinh(omega tau); the
constants follow from the state (x, x') at the segment's start.  Each axis (x, y) is
independent.

- :func:`solve_lipm`: the initial-value problem (state given at the first knot).
- :func:`periodic_lipm`: the periodic orbit, x(T) = x(0) + advance, x'(T) = x'(0) (the
  walk's forward advance per cycle in x, 0 in y); a 2x2 solve per axis.
- :func:`end_state_map`: the state at the last knot as an affine map of the start state
  and of every knot value (for boundary-value problems: starting and stopping).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Lipm", "solve_lipm", "periodic_lipm", "end_state_map", "GRAVITY"]

GRAVITY = 9.81


def _check_knots(t: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    p = np.asarray(p, dtype=float)
    if p.ndim == 1:
        p = p[:, None]
    if t.ndim != 1 or len(t) < 2 or len(p) != len(t):
        raise ValueError("knots: t (K+1,) and p (K+1, D) with K >= 1")
    if np.any(np.diff(t) <= 0):
        raise ValueError("knot times must increase")
    return t, p


@dataclass(frozen=True)
class Lipm:
    """A solved LIPM: ``t`` (K+1,) knot times, ``p`` (K+1, D) ZMP at the knots (linear in
    between), ``x``/``v`` (K+1, D) the COM state at the knots."""

    omega: float
    t: np.ndarray
    p: np.ndarray
    x: np.ndarray
    v: np.ndarray

    def _segment(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        times = np.asarray(times, dtype=float)
        k = np.clip(np.searchsorted(self.t, times, side="right") - 1, 0, len(self.t) - 2)
        return k, times - self.t[k]

    def zmp(self, times: np.ndarray) -> np.ndarray:
        """The ZMP reference (N, D) at ``times`` (linear between knots)."""
        k, tau = self._segment(times)
        b = (self.p[k + 1] - self.p[k]) / (self.t[k + 1] - self.t[k])[:, None]
        return self.p[k] + b * tau[:, None]

    def com(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """COM position, velocity, acceleration (each (N, D)) at ``times`` inside
        [t_0, t_K] (outside it the end segments are extended)."""
        k, tau = self._segment(times)
        w = self.omega
        b = (self.p[k + 1] - self.p[k]) / (self.t[k + 1] - self.t[k])[:, None]
        a = self.x[k] - self.p[k]
        bb = (self.v[k] - b) / w
        ch, sh = np.cosh(w * tau)[:, None], np.sinh(w * tau)[:, None]
        pos = self.p[k] + b * tau[:, None] + a * ch + bb * sh
        vel = b + w * (a * sh + bb * ch)
        acc = w * w * (a * ch + bb * sh)
        return pos, vel, acc


def _propagate(omega: float, t: np.ndarray, p: np.ndarray, x0: np.ndarray,
               v0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    h = np.diff(t)
    ch, sh = np.cosh(omega * h), np.sinh(omega * h)
    x = np.empty_like(p)
    v = np.empty_like(p)
    x[0], v[0] = x0, v0
    for k in range(len(h)):
        b = (p[k + 1] - p[k]) / h[k]
        a = x[k] - p[k]
        bb = (v[k] - b) / omega
        x[k + 1] = p[k + 1] + a * ch[k] + bb * sh[k]
        v[k + 1] = b + omega * (a * sh[k] + bb * ch[k])
    return x, v


def solve_lipm(omega: float, t: np.ndarray, p: np.ndarray, x0: np.ndarray,
               v0: np.ndarray) -> Lipm:
    """The COM from its state (x0, v0) at t[0] under the piecewise-linear ZMP (t, p).
    The model is unstable (e^(omega t)): use it over short windows only."""
    t, p = _check_knots(t, p)
    x0 = np.broadcast_to(np.asarray(x0, dtype=float), p.shape[1:]).copy()
    v0 = np.broadcast_to(np.asarray(v0, dtype=float), p.shape[1:]).copy()
    x, v = _propagate(omega, t, p, x0, v0)
    return Lipm(omega=float(omega), t=t, p=p, x=x, v=v)


def end_state_map(omega: float, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The state at t[-1] as an affine map: [x_K, v_K] = phi @ [x_0, v_0] + g @ p, where
    phi (2, 2) depends on the duration only and g (2, K+1) maps the knot values (one axis)."""
    t = np.asarray(t, dtype=float)
    tt = t[-1] - t[0]
    ch, sh = np.cosh(omega * tt), np.sinh(omega * tt)
    phi = np.array([[ch, sh / omega], [omega * sh, ch]])
    eye = np.eye(len(t))
    x, v = _propagate(omega, t, eye, np.zeros(len(t)), np.zeros(len(t)))
    return phi, np.stack([x[-1], v[-1]])


def periodic_lipm(omega: float, t: np.ndarray, p: np.ndarray,
                  advance: np.ndarray | None = None) -> Lipm:
    """The periodic orbit over one cycle [t_0, t_K]: x(t_K) = x(t_0) + advance and
    x'(t_K) = x'(t_0).  ``advance`` (D,) defaults to p[-1] - p[0] (the ZMP's own advance;
    a periodic ZMP reference must advance as much as the COM)."""
    t, p = _check_knots(t, p)
    adv = p[-1] - p[0] if advance is None else np.broadcast_to(advance, p.shape[1:])
    phi, g = end_state_map(omega, t)
    rhs = np.stack([adv, np.zeros_like(adv)]) - g @ p  # (2, D)
    s0 = np.linalg.solve(phi - np.eye(2), rhs)
    return solve_lipm(omega, t, p, s0[0], s0[1])
