"""Starting from standing still, stopping, and changing from one walk to another: each a
window (a finite stretch with its own footsteps, ZMP reference and pendulum) whose few free
ZMP knots are chosen so that the pendulum joins the periodic orbit, leaves it for rest, or
goes from one orbit to another exactly; a window that cannot is refused.  What each window
walks, and the conditions it meets: docs/gait.md#the-windows-start-stop-change.

:class:`WalkRun` is the start, ``cycles - 2`` cycles and the right foot's stop, sampled
directly (slow: every frame solves the body); :mod:`biped.gait.track` tabulates windows
and cycles for playing."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Iterator, Protocol

import numpy as np

from biped.gait.body import Side
from biped.gait.errors import GaitPlanError
from biped.gait.footsteps import FootTrack, Swing, ZmpKnots, minimum_jerk
from biped.gait.frames import GaitChecks, GaitFrames
from biped.gait.lipm import Lipm, end_state_map, solve_lipm
from biped.gait.planner import (CHECK_STEP_S, GRID_STEP_S, ZMP_TOL_M, RobotGait,
                                joint_checks, omega, sample_chunks, support_point)
from biped.gait.rig import SIDES, Posture, Rig
from biped.gait.servo import ServoModel
from biped.gait.sources import (Inputs, Source, evaluate, mb_zmp, merge_inputs,
                                support_margin, tracks_at)
from biped.gait.zmp import polygon_margin
from biped.validate import positive

__all__ = ["WalkRun", "Window", "plan_walk", "plan_start", "plan_stop", "plan_change",
           "SETTLE_S", "APA_S"]

SETTLE_S = 0.4
APA_S = 0.5  # the start's weight shift before the first lift-off (at most)
_MAX_PASSES = 25


class WindowPosture(Protocol):
    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(upper (N, J), torso rpy (N, 3), phase (N,)) at window times ``t``."""


@dataclass(frozen=True)
class FadePosture:
    """A walk's posture at the phase ``phase0 + t / period_s``, its swings faded in (or
    out) by a minimum-jerk envelope from ``t0`` to ``t1``."""

    posture: Posture
    phase0: float
    period_s: float
    t0: float
    t1: float
    rising: bool

    def envelope(self, t: np.ndarray) -> np.ndarray:
        env = minimum_jerk(np.clip((t - self.t0) / (self.t1 - self.t0), 0.0, 1.0))
        return env if self.rising else 1.0 - env

    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        phase = self.phase0 + t / self.period_s
        upper, rpy = self.posture.at(phase % 1.0, self.envelope(t))
        return upper, rpy, phase


@dataclass(frozen=True)
class BlendPosture:
    """From walk A's posture to walk B's over ``duration`` s (weight: minimum jerk), both
    at one phase that runs from 0 to 1 with A's cadence at the start and B's at the end
    (a cubic Hermite: zero jumps in the arms' speed at either end)."""

    a: Posture
    b: Posture
    period_a: float
    period_b: float
    duration: float

    def phase(self, t: np.ndarray) -> np.ndarray:
        s = np.clip(t / self.duration, 0.0, 1.0)
        m0, m1 = self.duration / self.period_a, self.duration / self.period_b
        h10 = s * (1 - s) ** 2
        h01 = s * s * (3 - 2 * s)
        h11 = s * s * (s - 1)
        out = m0 * h10 + h01 + m1 * h11
        # beyond the window each walk's own rate
        out = np.where(t < 0, t / self.period_a, out)
        return np.where(t > self.duration, 1.0 + (t - self.duration) / self.period_b, out)

    def weight(self, t: np.ndarray) -> np.ndarray:
        return minimum_jerk(np.clip(np.asarray(t, dtype=float) / self.duration, 0.0, 1.0))

    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        phase = self.phase(t)
        w = self.weight(t)[:, None]
        ones = np.ones(len(phase))
        ua, ra = self.a.at(phase % 1.0, ones)
        ub, rb = self.b.at(phase % 1.0, ones)
        return ua + w * (ub - ua), ra + w * (rb - ra), phase


@dataclass(frozen=True)
class Window:
    """A finite stretch with its own footsteps and a boundary-value pendulum.  Times are
    window-local, clamped to [0, ``duration``] (standing still before a start and after a
    stop); ``x_shift`` moves everything forward; before 0 the COM rests at ``rest_start``
    (if given), from ``lipm_end`` on at ``rest_end`` (if given).

    ``kind``: "start", "stop" or "change"; ``advance_m``: how far the window's end is
    ahead of its start in x (the walk it ends in continues from there); ``diverge_s``:
    until then a stop is the cycle it leaves (a track may splice it in there);
    ``first_lift_s``/``last_strike_s``: the start's first lift-off, the stop's last
    strike.  ``before``/``after``: the walk it comes from / goes into, as (source, time
    offset, x offset) in the window's frame: times before ``begin_s`` or after
    ``duration`` are that walk's (so central differences at the window's ends see the
    real neighbours), or the window's end pose where there is none (standing).  A stop
    begins (``begin_s``) where it leaves the cycle, at the first foot's last lift-off:
    before that it is the cycle itself, exactly."""

    kind: str
    rig: Rig
    tracks: tuple[FootTrack, FootTrack]
    ref: ZmpKnots
    lipm: Lipm
    lipm_end: float
    rest_start: np.ndarray | None
    rest_end: np.ndarray | None
    posture: WindowPosture
    inset_m: float
    duration: float
    advance_m: float
    diverge_s: float = 0.0
    first_lift_s: float = 0.0
    last_strike_s: float = 0.0
    passes: int = 0
    x_shift: float = 0.0
    before: tuple[Source, float, float] | None = None
    after: tuple[Source, float, float] | None = None
    begin_s: float = 0.0

    def inputs(self, t: np.ndarray) -> Inputs:
        t = np.asarray(t, dtype=float)
        parts = []
        inside = np.ones(len(t), dtype=bool)
        for mask, side in ((t < self.begin_s, self.before), (t > self.duration, self.after)):
            if side is None or not mask.any():
                continue
            src, dt, dx = side
            inp = src.inputs(t[mask] + dt)
            for a in (inp.feet[:, :, 0], inp.com_xy[:, 0], inp.zmp_ref[:, 0]):
                a += dx + self.x_shift
            parts.append((mask, inp))
            inside &= ~mask
        if not parts:
            return self._inputs(t)
        parts.append((inside, self._inputs(t[inside])))
        return merge_inputs(len(t), parts)

    def _inputs(self, t: np.ndarray) -> Inputs:
        t = np.clip(t, self.begin_s, self.duration)
        feet, pitch, contact = tracks_at(self.tracks, t, self.rig)
        com = self.lipm.com(np.clip(t, self.lipm.t[0], self.lipm_end))[0]
        if self.rest_start is not None:
            com[t <= self.begin_s] = self.rest_start
        if self.rest_end is not None:
            com[t >= self.lipm_end] = self.rest_end
        zmp = self.ref.at(t)
        upper, rpy, phase = self.posture.at(t)
        feet[:, :, 0] += self.x_shift
        com[:, 0] += self.x_shift
        zmp[:, 0] += self.x_shift
        return Inputs(feet=feet, foot_pitch=pitch, contact=contact, com_xy=com, zmp_ref=zmp,
                      phase=phase, upper=upper, torso_rpy=rpy,
                      inset_m=np.full(len(t), self.inset_m))

    def sample(self, times_s: np.ndarray, *, with_zmp: bool = True,
               servo: ServoModel | None = None) -> GaitFrames:
        """Frames at window times (see :meth:`RobotGait.sample`)."""
        return evaluate(self.rig, self, times_s, with_zmp=with_zmp, servo=servo)

    def check_reference(self, margin_m: float, knob: str) -> None:
        """The solved free knots must leave the ZMP reference inside with the margin."""
        span = self.duration - self.begin_s
        t = np.linspace(self.begin_s, self.duration, int(span / CHECK_STEP_S) + 1)
        inp = self.inputs(t)
        _, margin = support_margin(self.rig, inp.feet, inp.contact, inp.zmp_ref)
        i = int(np.argmin(margin))
        if margin[i] < margin_m:
            raise GaitPlanError(
                f"the {self.kind}'s ZMP reference comes {margin[i] * 1000:.1f} mm from the "
                f"support polygon's edge at t = {t[i]:.3f} s (margin "
                f"{margin_m * 1000:.1f} mm); give it more time or a smaller step", key=knob)


@dataclass(frozen=True)
class _Spec:
    """A window before its pendulum is solved."""

    name: str  # "start", "stop" or "change"
    knob: str  # the parameter that gives it more time
    tracks: tuple[FootTrack, FootTrack]
    knot_t: np.ndarray
    knot_p: np.ndarray
    free: np.ndarray  # indices into knot_t
    free_scale: np.ndarray  # how freely each may move (its change is costed / scale^2)
    free_lo: np.ndarray  # (M, 2) bounds of the free knots: inside the support polygon
    free_hi: np.ndarray
    spare: np.ndarray  # (M,) bool: knots kept nominal unless the others cannot do it
    end_t: float  # where the end condition holds
    duration: float
    s0: np.ndarray  # (2, 2): [x, v] rows, axes x, y
    s_end: np.ndarray
    mid_t: float | None  # the convergent part is also held here (None: not)
    s_mid: np.ndarray | None
    corr_start_until: float  # the correction held at the guess up to here
    corr_end_at: float  # correction pinned from here on
    corr_end: np.ndarray
    corr_guess: tuple[np.ndarray, np.ndarray]  # (times, (n, 2) values): the first guess
    posture: WindowPosture
    rest_start: np.ndarray | None
    rest_end: np.ndarray | None
    advance_m: float
    diverge_s: float = 0.0
    first_lift_s: float = 0.0
    last_strike_s: float = 0.0
    before: tuple[Source, float, float] | None = None
    after: tuple[Source, float, float] | None = None
    begin_s: float = 0.0  # where its knots (and its pendulum's state s0) begin


def _least_change(a: np.ndarray, r: np.ndarray, nom: np.ndarray, sigma: np.ndarray,
                  lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """x with a @ x = r and lo <= x <= hi changing least from ``nom`` (each change costed
    by 1 / sigma^2): weighted minimum norm, the worst knot beyond its bound held at the
    bound and the rest solved again (an active set).  Returns x, the mask of the knots
    still free, and whether the conditions hold exactly."""
    m = len(nom)
    x = nom.astype(float).copy()
    held = np.zeros(m, dtype=bool)
    for _ in range(m + 1):
        f = ~held
        af = a[:, f] * sigma[f]
        rest = r - a[:, held] @ x[held] - a[:, f] @ nom[f]
        x[f] = nom[f] + sigma[f] * (np.linalg.pinv(af) @ rest)
        over = np.maximum(lo - x, x - hi)
        over[held] = -np.inf
        j = int(np.argmax(over))
        exact = bool(np.abs(a @ x - r).max() < 1e-9 * max(1.0, float(np.abs(r).max())))
        if over[j] <= 1e-12 or f.sum() <= 1:
            return x, f, exact
        x[j] = min(max(x[j], lo[j]), hi[j])
        held[j] = True
    return x, ~held, False


def _solve_window(rig: Rig, spec: _Spec, grid: np.ndarray, corr: np.ndarray
                  ) -> tuple[ZmpKnots, Lipm, bool]:
    """The free knots (least weighted change within their bounds) and the pendulum for
    the current correction; False when the bounds leave the conditions unmet.

    Conditions are on the pendulum's divergent and convergent parts (x +- v / omega): at
    the window's end both (the orbit's or rest), and optionally the convergent part at
    ``spec.mid_t`` (the orbit's there).  Each condition's row is scaled to 1: raw rows
    reach e^(omega T) and are nearly parallel."""
    w = omega(rig)
    t = np.unique(np.concatenate([spec.knot_t, grid]))
    t = t[np.concatenate([[True], np.diff(t) > 1e-9])]
    c = np.column_stack([np.interp(t, grid, corr[:, 0]), np.interp(t, grid, corr[:, 1])])
    fixed = spec.knot_p.copy()
    fixed[spec.free] = 0.0
    base = np.column_stack([np.interp(t, spec.knot_t, fixed[:, k]) for k in range(2)]) + c
    hats = np.column_stack([np.interp(t, spec.knot_t, np.eye(len(spec.knot_t))[j])
                            for j in spec.free])  # (K, M)
    div, conv = np.array([1.0, 1.0 / w]), np.array([1.0, -1.0 / w])
    end_i = int(np.argmin(np.abs(t - spec.end_t)))
    values = spec.knot_p.copy()
    solvers = []
    ok = True
    for k in range(2):
        conds = [(end_i, div, div @ spec.s_end[:, k]), (end_i, conv, conv @ spec.s_end[:, k])]
        if spec.mid_t is not None and k == 1:  # sideways only: see _start_spec
            conds.append((int(np.argmin(np.abs(t - spec.mid_t))), conv,
                          conv @ spec.s_mid[:, k]))
        rows, r = [], []
        for i, m, goal in conds:
            phi, g = end_state_map(w, t[:i + 1])
            rows.append(m @ g @ hats[:i + 1])
            r.append(goal - m @ phi @ spec.s0[:, k] - m @ g @ base[:i + 1, k])
        a = np.array(rows)
        scale = 1.0 / np.linalg.norm(a * spec.free_scale, axis=1)
        a *= scale[:, None]
        nom = spec.knot_p[spec.free, k]
        # the spare knots only when the others cannot meet the conditions in their bounds
        spare = spec.spare
        x, free, exact = _least_change(a, np.array(r) * scale, nom, spec.free_scale,
                                       np.where(spare, nom, spec.free_lo[:, k]),
                                       np.where(spare, nom, spec.free_hi[:, k]))
        if not exact and spare.any():
            x, free, exact = _least_change(a, np.array(r) * scale, nom, spec.free_scale,
                                           spec.free_lo[:, k], spec.free_hi[:, k])
        values[spec.free, k] = x
        ok = ok and exact
        pinv = np.zeros((len(x), len(conds)))
        pinv[free] = np.linalg.pinv(a[:, free] * spec.free_scale[free]) \
            * spec.free_scale[free][:, None]
        solvers.append((conds, pinv, scale))
    upto = t <= spec.end_t + 1e-12
    for _ in range(4):  # iterative refinement against the propagated states
        target = base + hats @ values[spec.free]
        lipm = solve_lipm(w, t[upto], target[upto], spec.s0[0], spec.s0[1])
        worst = 0.0
        for k, (conds, pinv, scale) in enumerate(solvers):
            miss = np.array([goal - m @ np.array([lipm.x[i, k], lipm.v[i, k]])
                             for i, m, goal in conds])
            worst = max(worst, float(np.max(np.abs(miss))))
            values[spec.free, k] += pinv @ (miss * scale)
        if worst < 1e-12 or not ok:
            break
    return ZmpKnots(spec.knot_t, values), lipm, ok


def _window(rig: Rig, spec: _Spec, x_shift: float = 0.0) -> Window:
    span = spec.duration - spec.begin_s
    n = max(16, int(math.ceil(span / GRID_STEP_S)))
    grid = spec.begin_s + np.arange(n + 1) * (span / n)
    gt, gv = spec.corr_guess
    corr = np.column_stack([np.interp(grid, gt, gv[:, 0]), np.interp(grid, gt, gv[:, 1])])
    head = grid <= spec.corr_start_until + 1e-12
    tail = grid >= spec.corr_end_at - 1e-12
    corr[tail] = spec.corr_end
    free = ~(head | tail)
    passes = 0
    warm = None
    win = None
    for passes in range(1, _MAX_PASSES + 1):
        ref, lipm, ok = _solve_window(rig, spec, grid, corr)
        if not ok:
            raise GaitPlanError(f"the {spec.name} needs a ZMP beyond the support polygon's "
                                f"margin; give it more time ({spec.knob}), or a slower "
                                "cadence or a shorter stride", key=spec.knob)
        win = Window(kind=spec.name, rig=rig, tracks=spec.tracks, ref=ref, lipm=lipm,
                     lipm_end=spec.end_t, rest_start=spec.rest_start,
                     rest_end=spec.rest_end, posture=spec.posture,
                     inset_m=rig.params.zmp_inset_m, duration=spec.duration,
                     advance_m=spec.advance_m, diverge_s=spec.diverge_s,
                     first_lift_s=spec.first_lift_s, last_strike_s=spec.last_strike_s,
                     passes=passes, x_shift=x_shift, before=spec.before, after=spec.after,
                     begin_s=spec.begin_s)
        zr = ref.at(grid[free])
        zr[:, 0] += x_shift
        zmp, warm = mb_zmp(rig, win, grid[free], warm)
        err = zr - zmp
        if np.max(np.abs(err)) < ZMP_TOL_M:
            break
        corr[free] += err
    assert win is not None
    win.check_reference(rig.params.zmp_margin_m, spec.knob)
    return win


def _sole_box(rig: Rig) -> np.ndarray:
    """Half sizes (x, y) of the largest box of the soles' proportions centred on each sole
    centre that keeps ``zmp_margin_m`` inside both soles: where a free ZMP knot may go."""
    m = rig.params.zmp_margin_m + 1e-6
    half = np.inf * np.ones(2)
    for s in SIDES:
        poly = rig.body.legs[s].sole.polygon
        full = np.maximum(np.abs(poly).max(axis=0) - m, 0.0)
        corners = np.array([[1, 1], [1, -1], [-1, 1], [-1, -1]], float)
        k = 1.0
        while k > 0 and polygon_margin(corners * full * k, poly).min() < m:
            k -= 0.01
        half = np.minimum(half, full * max(k, 0.0))
    return half


def _box(centre: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return centre - half, centre + half


def _periodic_correction(gait: RobotGait, t: np.ndarray) -> np.ndarray:
    """The periodic plan's ZMP target minus its reference at cycle times ``t`` (any, the
    cycle repeats)."""
    src = gait.source
    t = np.mod(t, gait.period_s)
    return src.lipm.zmp(t) - src.ref.at(t)


def _orbit(gait: RobotGait, t: float) -> np.ndarray:
    """(2, 2) the periodic pendulum's [x, v] at time ``t`` of the walk (cycle-0 frame; a
    later cycle is a stride further)."""
    k = math.floor(t / gait.period_s)
    if t - k * gait.period_s < 1e-12 and k > 0:  # a cycle's end is the next one's start
        k -= 1
    x, v, _ = gait.source.lipm.com(np.array([t - k * gait.period_s]))
    return np.stack([x[0] + [k * gait.stride_m, 0.0], v[0]])


def _start_spec(gait: RobotGait) -> _Spec:
    rig, p = gait.rig, gait.params
    T, S, d = p.period_s, p.stride_m, p.double_support / 2.0
    L, w = S / 2.0, rig.foot_spacing_m / 2.0
    ti = p.start_duration_s
    u0 = ti - d * T  # run time of the cycle's t = 0
    left = FootTrack(Side.LEFT, (0.0, w), (Swing(u0 + d * T, u0 + 0.5 * T, (0.0, w), (L, w)),))
    right = FootTrack(Side.RIGHT, (0.0, -w),
                      (Swing(u0 + (0.5 + d) * T, u0 + T, (0.0, -w), (S, -w)),))
    rest = np.zeros(2)  # the middle of the two sole centres
    # free: three knots in the weight shift at the end of the first double support (they
    # steer the pendulum's divergent part onto the orbit) and one late in the last single
    # support (its convergent part)
    late = u0 + (0.5 + d) * T + 0.75 * (0.5 - d) * T
    shift = min(ti, APA_S)
    t_a = ti - shift
    knots_t = [0.0, t_a, t_a + 0.25 * shift, t_a + 0.5 * shift, t_a + 0.75 * shift, ti,
               u0 + 0.5 * T, u0 + (0.5 + d) * T, late, u0 + T]
    rs = support_point(rig, Side.RIGHT, 0.0, False)
    ls, le = support_point(rig, Side.LEFT, L, False), support_point(rig, Side.LEFT, L, True)
    knots_p = [rest, rest, rest + 0.25 * (rs - rest), rest + 0.5 * (rs - rest),
               rest + 0.75 * (rs - rest), rs, support_point(rig, Side.RIGHT, 0.0, True),
               ls, ls + 0.75 * (le - ls), le]
    half = _sole_box(rig)
    both = _box(rest, half + [0.0, w])  # between the two soles side by side
    on_left = _box(np.array([L, w]), half)
    lo = np.array([both[0]] * 3 + [on_left[0]])
    hi = np.array([both[1]] * 3 + [on_left[1]])
    end = _orbit(gait, 0.0) + [[S, 0.0], [0.0, 0.0]]  # the orbit at the cycle's end
    # at the first lift-off the pendulum's convergent part is the orbit's there, so the
    # first step leaves as a walking step does (not from a static lean over the foot)
    mid = _orbit(gait, d * T)
    # first guess: the cycle's correction where the feet move as in the cycle, fading in
    # over the weight shift.  Before the weight shift the robot stands still: no
    # correction there (any would push the pendulum off rest long before a knot is free)
    gt = np.linspace(ti, u0 + T, 200)
    gv = _periodic_correction(gait, gt - u0)
    guess = (np.concatenate([[0.0, t_a], gt]), np.concatenate([np.zeros((2, 2)), gv]))
    return _Spec(name="start", knob="start_s", tracks=(left, right),
                 knot_t=np.array(knots_t), knot_p=np.array(knots_p),
                 free=np.array([2, 3, 4, 8]), free_scale=np.array([1.0, 1.0, 1.0, 0.1]),
                 free_lo=lo, free_hi=hi, spare=np.zeros(4, dtype=bool), end_t=u0 + T,
                 duration=u0 + T,
                 s0=np.stack([rest, np.zeros(2)]), s_end=end, mid_t=ti, s_mid=mid,
                 corr_start_until=t_a, corr_end_at=u0 + T,
                 corr_end=_periodic_correction(gait, np.array([T]))[0], corr_guess=guess,
                 posture=FadePosture(rig.posture, -u0 / T, T, t_a, u0 + T, True),
                 rest_start=rest, rest_end=None, advance_m=S, first_lift_s=u0 + d * T,
                 after=(gait.source, T - (u0 + T), 0.0))


def _mirror(p: np.ndarray, first: Side) -> np.ndarray:
    """A point of the right foot's stop as the left foot's stop has it (y mirrored)."""
    p = np.array(p, dtype=float)
    if first is Side.LEFT:
        p[..., 1] = -p[..., 1]
    return p


def _stop_spec(gait: RobotGait, first: Side = Side.RIGHT) -> _Spec:
    """The stop from the ``first`` foot's strike (window x = 0 at that footprint)."""
    rig, p = gait.rig, gait.params
    T, S, d = p.period_s, p.stride_m, p.double_support / 2.0
    L, w = S / 2.0, rig.foot_spacing_m / 2.0
    tf = p.stop_duration_s
    trail = Side.LEFT if first is Side.RIGHT else Side.RIGHT
    ys, yf = trail.sign * w, first.sign * w
    trail_t = FootTrack(trail, (-L, ys), (Swing(d * T, 0.5 * T, (-L, ys), (L, ys)),))
    first_t = FootTrack(first, (0.0, yf), (Swing((0.5 + d) * T, T, (0.0, yf), (L, yf)),))
    tracks = (trail_t, first_t) if trail is Side.LEFT else (first_t, trail_t)
    rest = np.array([L, 0.0])
    # The time reverse of the start: in the first APA_S of the last double support three
    # free knots take the COM's sway and speed (the pendulum's divergent part to rest),
    # one late knot the rest (its convergent part); the nominal ZMP goes from the trailing
    # sole to the middle of the feet in that time and stays there.  Two knots of the last
    # single support are spares, used (at a higher cost) only when the double support
    # alone cannot stop the COM within the margin (a fast or long step: braking on the
    # trailing sole).
    shift = min(0.8 * tf, APA_S)
    late = T + shift + 0.5 * (tf - shift)
    ss0, ss = (0.5 + d) * T, (0.5 - d) * T
    knots_t = [ss0, ss0 + ss / 3, ss0 + 2 * ss / 3, T,
               T + 0.25 * shift, T + 0.5 * shift, T + 0.75 * shift, T + shift, late, T + tf,
               T + tf + SETTLE_S]
    ls, le = support_point(rig, trail, L, False), support_point(rig, trail, L, True)
    knots_p = [ls, ls + (le - ls) / 3,
               ls + 2 * (le - ls) / 3, le, le + 0.25 * (rest - le), le + 0.5 * (rest - le),
               le + 0.75 * (rest - le), rest, rest, rest, rest]
    half = _sole_box(rig)
    on_trail = _box(np.array([L, ys]), half)
    both = _box(rest, half + [0.0, w])
    lo = np.array([on_trail[0]] * 2 + [both[0]] * 4)
    hi = np.array([on_trail[1]] * 2 + [both[1]] * 4)
    t_in = 0.0 if first is Side.RIGHT else 0.5 * T  # the cycle time of the window's 0
    dx = -(t_in / T) * S  # the window's x = 0 at the first foot's footprint
    # from the first foot's last lift-off on: the cycle until then, exactly
    s0 = _orbit(gait, t_in + ss0) + [[dx, 0.0], [0.0, 0.0]]
    gt = np.linspace(ss0, T, 100)
    guess = (np.concatenate([gt, [T + tf / 2]]),
             np.concatenate([_periodic_correction(gait, gt + t_in), np.zeros((1, 2))]))
    return _Spec(name="stop", knob="stop_s", tracks=tracks,
                 knot_t=np.array(knots_t), knot_p=np.array(knots_p),
                 free=np.array([1, 2, 4, 5, 6, 8]),
                 free_scale=np.array([0.03, 0.03, 1.0, 1.0, 1.0, 0.1]), free_lo=lo, free_hi=hi,
                 spare=np.array([True, True, False, False, False, False]),
                 end_t=T + tf, duration=T + tf + SETTLE_S,
                 s0=s0, s_end=np.stack([rest, np.zeros(2)]),
                 mid_t=None, s_mid=None, corr_start_until=ss0, corr_end_at=T + tf,
                 corr_end=np.zeros(2), corr_guess=guess,
                 posture=FadePosture(rig.posture, t_in / T, T, ss0, T + tf, False),
                 rest_start=None, rest_end=rest, advance_m=L, diverge_s=ss0,
                 last_strike_s=T, before=(gait.source, t_in, dx), begin_s=ss0)


def _change_spec(ga: RobotGait, gb: RobotGait) -> _Spec:
    """From A's right strike (window x = 0 there) to B's (x = ``advance_m``)."""
    pa, pb = ga.params, gb.params
    rig = gb.rig
    if abs(ga.rig.torso_height_m - rig.torso_height_m) > 1e-9 or \
            abs(ga.rig.foot_spacing_m - rig.foot_spacing_m) > 1e-9:
        raise GaitPlanError("walks with different crouch_m or foot_spacing_m do not change "
                            "into each other; give both the same", key="crouch_m")
    ta, tb, sa, sb = pa.period_s, pb.period_s, pa.stride_m, pb.stride_m
    w = rig.foot_spacing_m / 2.0
    h1, h2 = (ta + tb) / 4.0, tb / 2.0
    d1, d2 = (pa.double_support + pb.double_support) / 2.0, pb.double_support
    x_l = (sa + sb) / 4.0  # the left foot's step: the mean of the two half strides
    x_r = x_l + sb / 2.0  # the right foot's: B's
    dur = h1 + h2
    lift_l, lift_r = d1 * h1, h1 + d2 * h2
    mean = lambda x, y: (x + y) / 2.0  # noqa: E731
    left = FootTrack(Side.LEFT, (-sa / 2.0, w), (Swing(
        lift_l, h1, (-sa / 2.0, w), (x_l, w), height_m=mean(pa.step_height_m, pb.step_height_m),
        pitch_rad=math.radians(mean(pa.swing_pitch_deg, pb.swing_pitch_deg))),))
    right = FootTrack(Side.RIGHT, (0.0, -w), (Swing(
        lift_r, dur, (0.0, -w), (x_r, -w), height_m=pb.step_height_m,
        pitch_rad=math.radians(pb.swing_pitch_deg)),))
    rs, re_ = support_point(rig, Side.RIGHT, 0.0, False), support_point(rig, Side.RIGHT, 0.0, True)
    ls, le = support_point(rig, Side.LEFT, x_l, False), support_point(rig, Side.LEFT, x_l, True)
    p0 = support_point(ga.rig, Side.LEFT, -sa / 2.0, True)
    ss1, ss2 = h1 - lift_l, dur - lift_r
    # free: one knot in the middle of each double support (between the two soles) and two
    # in each single support (on the support sole)
    knots_t = [0.0, lift_l / 2, lift_l, lift_l + ss1 / 3, lift_l + 2 * ss1 / 3, h1,
               (h1 + lift_r) / 2, lift_r, lift_r + ss2 / 3, lift_r + 2 * ss2 / 3, dur]
    knots_p = [p0, (p0 + rs) / 2, rs, rs + (re_ - rs) / 3, rs + 2 * (re_ - rs) / 3, re_,
               (re_ + ls) / 2, ls, ls + (le - ls) / 3, ls + 2 * (le - ls) / 3, le]
    half = _sole_box(rig)
    on_r, on_l = _box(np.array([0.0, -w]), half), _box(np.array([x_l, w]), half)
    between1 = _box(np.array([-sa / 4.0, 0.0]), np.array([half[0] / 2, w / 2]))
    between2 = _box(np.array([x_l / 2, 0.0]), np.array([half[0] / 2, w / 2]))
    lo = np.array([between1[0], on_r[0], on_r[0], between2[0], on_l[0], on_l[0]])
    hi = np.array([between1[1], on_r[1], on_r[1], between2[1], on_l[1], on_l[1]])
    end = _orbit(gb, 0.0) + [[x_r, 0.0], [0.0, 0.0]]
    # first guess: A's correction over the first half (time-stretched to it), B's over
    # the second
    g1 = np.linspace(0.0, h1, 100)
    g2 = np.linspace(h1, dur, 100)
    gv = np.concatenate([_periodic_correction(ga, g1 * (ta / 2.0) / h1),
                         _periodic_correction(gb, tb / 2.0 + (g2 - h1))])
    return _Spec(name="change", knob="period_s", tracks=(left, right),
                 knot_t=np.array(knots_t), knot_p=np.array(knots_p),
                 free=np.array([1, 3, 4, 6, 8, 9]), free_scale=np.ones(6), free_lo=lo,
                 free_hi=hi, spare=np.zeros(6, dtype=bool), end_t=dur, duration=dur,
                 s0=_orbit(ga, 0.0), s_end=end, mid_t=None, s_mid=None,
                 corr_start_until=0.0, corr_end_at=dur,
                 corr_end=_periodic_correction(gb, np.array([0.0]))[0],
                 corr_guess=(np.concatenate([g1, g2]), gv),
                 posture=BlendPosture(ga.rig.posture, rig.posture, ta, tb, dur),
                 rest_start=None, rest_end=None, advance_m=x_r,
                 before=(ga.source, 0.0, 0.0), after=(gb.source, -dur, x_r))


def plan_start(gait: RobotGait) -> Window:
    """The start window of ``gait`` (see the module)."""
    return _window(gait.rig, _start_spec(gait))


def plan_stop(gait: RobotGait, first: Side = Side.RIGHT) -> Window:
    """The stop from the ``first`` foot's strike (window x = 0 at its footprint)."""
    return _window(gait.rig, _stop_spec(gait, first))


def plan_change(a: RobotGait, b: RobotGait) -> Window:
    """One cycle from ``a``'s right strike to ``b``'s (see the module)."""
    return _window(b.rig, _change_spec(a, b))


class WalkRun:
    """A walk from standing still, ``cycles`` cycles, back to standing still.

    ``sample(times)``: frames at any run times (before 0 and after ``duration_s`` the
    robot stands in the start / end pose).  ``planned_advance_m``: how far it walks.
    ``checks``: figures over the start window, one cycle and the stop window."""

    def __init__(self, gait: RobotGait, cycles: int):
        if isinstance(cycles, bool) or not isinstance(cycles, int) or cycles < 2:
            raise GaitPlanError(f"{cycles!r} must be a whole number >= 2", key="cycles")
        self.gait = gait
        self.rig = gait.rig
        self.cycles = cycles
        p = gait.params
        T, S = p.period_s, p.stride_m
        self.start = plan_start(gait)
        self.u0 = self.start.duration - T  # run time of the periodic t = 0
        self.stop_at = self.u0 + (cycles - 1) * T
        stop = plan_stop(gait)
        self.stop = dataclasses.replace(stop, x_shift=(cycles - 1) * S)
        self.start_passes, self.stop_passes = self.start.passes, self.stop.passes
        self.start_end = self.start.duration
        self.duration_s = self.stop_at + self.stop.duration
        self.planned_advance_m = (cycles - 1) * S + S / 2.0
        self.checks = self._checks()

    def inputs(self, u: np.ndarray) -> Inputs:
        u = np.asarray(u, dtype=float)
        parts = [(u < self.start_end, self.start, u),
                 ((u >= self.start_end) & (u < self.stop_at), self.gait.source, u - self.u0),
                 (u >= self.stop_at, self.stop, u - self.stop_at)]
        return merge_inputs(len(u), [(mask, src.inputs(t[mask])) for mask, src, t in parts
                                     if mask.any()])

    def sample(self, times_s: np.ndarray, *, with_zmp: bool = True,
               servo: ServoModel | None = None) -> GaitFrames:
        """Frames at run times ``times_s`` (see :meth:`RobotGait.sample`)."""
        return evaluate(self.rig, self, times_s, with_zmp=with_zmp, servo=servo)

    def sample_rate(self, rate_hz: float, *, chunk: int = 4096, with_zmp: bool = True,
                    servo: ServoModel | None = None) -> Iterator[GaitFrames]:
        """Frames at t = k / rate_hz for t <= duration_s (the end pose included), in
        chunks of ``chunk``."""
        end = self.duration_s + 0.5 / positive(rate_hz, "rate")
        return sample_chunks(self.sample, rate_hz, end, chunk, with_zmp, servo)

    @property
    def start_pose_deg(self) -> np.ndarray:
        """(J,) the standing pose the walk starts from (degrees)."""
        return self.sample(np.zeros(1), with_zmp=False).angles_deg[0]

    @property
    def end_pose_deg(self) -> np.ndarray:
        """(J,) the standing pose the walk ends in (degrees)."""
        return self.sample(np.array([self.duration_s]), with_zmp=False).angles_deg[0]

    def _checks(self) -> GaitChecks:
        frames = []
        for t0, t1 in ((0.0, self.start_end), (self.stop_at, self.duration_s)):
            n = max(8, int(round((t1 - t0) / CHECK_STEP_S)))
            frames.append(self.sample(t0 + np.arange(n + 1) * ((t1 - t0) / n)))
        per = self.gait.checks
        mins = [(float(f.zmp_margin_m.min()), float(f.time_s[np.argmin(f.zmp_margin_m)]))
                for f in frames]
        mins.append((per.min_zmp_margin_m, self.u0 + per.min_margin_time_s + self.gait.period_s))
        worst = min(mins)
        speeds = []
        for f in frames:
            dt = np.diff(f.time_s)[:, None]
            speeds.append(np.diff(f.angles_deg, axis=0) / dt)
        ang = np.concatenate([f.angles_deg for f in frames])
        sp = np.concatenate(speeds + [np.array([[j.max_speed_dps for j in per.joints]])])
        joints = joint_checks(self.rig.body.joint_names,
                              np.concatenate([ang, np.array([[j.min_deg for j in per.joints]]),
                                              np.array([[j.max_deg for j in per.joints]])]),
                              sp, self.gait.limits_deg)
        err = max(float(np.abs(f.zmp - f.zmp_plan).max()) for f in frames)
        return GaitChecks(step_s=CHECK_STEP_S, min_zmp_margin_m=worst[0],
                          min_margin_time_s=worst[1],
                          max_zmp_error_m=max(err, per.max_zmp_error_m), joints=joints,
                          speed_limit_dps=self.gait.speed_limit_dps)


def plan_walk(gait: RobotGait, cycles: int) -> WalkRun:
    """``cycles`` cycles of ``gait`` from and to standing still (see the module)."""
    return WalkRun(gait, cycles)
