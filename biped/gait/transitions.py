"""Starting from standing still and stopping: boundary-value problems of the pendulum.

A walk of n cycles (n >= 2) in run time u:

- start window [0, U_s]: standing on both feet side by side (the COM at rest over the
  middle of the sole centres), a double support of ``start_duration_s`` whose last
  ``APA_S`` shift the weight (as a person's anticipatory postural adjustment), the left
  foot's first (half-length) step, the right foot's first full step; it ends where the
  periodic cycle 0 ends (the right foot's strike).
- the periodic walk (:class:`~biped.gait.planner.RobotGait`) in between;
- stop window: from the right foot's strike of the last cycle: the left foot's last full
  step, the right foot's half-length step beside it, a double support of
  ``stop_duration_s`` in which the COM comes to rest over the middle of the soles, then
  ``SETTLE_S`` of standing.

In each window the ZMP reference is the nominal one (as in the cycle) except at a few
free knots (start: three in the weight shift, one late in the last single support; stop:
three in the last single support, two in the last double support).  Their values change
least from the nominal, within boxes that keep them ``zmp_margin_m`` inside the support
polygon, such that the pendulum meets exact conditions on its divergent and convergent
parts (x +- v / omega): at the window's end the orbit's state (start) or rest over the
middle of the feet (stop), and for the start also the orbit's sideways convergent part at
the first lift-off (so the first step leaves swinging as a walking step does, not from a
static lean).  So the COM leaves rest and joins the orbit, or leaves it and ends at rest,
with the ZMP exactly on the (changed) reference; a window whose conditions cannot be met
within the boxes is refused (more ``start_s`` / ``stop_s``, a slower cadence or a shorter
stride).  The second stage (multi-body ZMP correction) runs on each window as on the
cycle, the correction held at the periodic one where a window meets the cycle and at zero
while standing.  The arms' and the pelvis' swings fade in over the start window and out
over the stop's steps (a minimum-jerk envelope: zero velocity and acceleration at both
ends).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterator

import numpy as np

from biped.gait.body import Side
from biped.gait.errors import GaitPlanError
from biped.gait.footsteps import FootTrack, Swing, ZmpKnots, minimum_jerk
from biped.gait.frames import GaitChecks, GaitFrames
from biped.gait.lipm import Lipm, end_state_map, solve_lipm
from biped.gait.planner import (CHECK_STEP_S, GRID_STEP_S, ZMP_TOL_M, RobotGait,
                                joint_checks, omega, sample_chunks, support_point)
from biped.gait.rig import SIDES, Rig
from biped.gait.servo import ServoModel
from biped.gait.sources import Inputs, evaluate, mb_zmp, support_margin, tracks_at
from biped.gait.zmp import polygon_margin
from biped.validate import positive

__all__ = ["WalkRun", "plan_walk", "SETTLE_S"]

SETTLE_S = 0.4
APA_S = 0.5  # the start's weight shift before the first lift-off (at most)
_MAX_PASSES = 25


@dataclass(frozen=True)
class _Window:
    """A finite stretch with its own footsteps and a boundary-value pendulum.  Times are
    window-local; ``x_shift`` moves everything forward; before 0 the COM rests at
    ``rest_start`` (if given), from ``lipm_end`` on at ``rest_end`` (if given)."""

    rig: Rig
    double_support: float
    tracks: tuple[FootTrack, FootTrack]
    ref: ZmpKnots
    lipm: Lipm
    lipm_end: float
    rest_start: np.ndarray | None
    rest_end: np.ndarray | None
    phase0: float
    period_s: float
    fade: tuple[float, float, bool]  # the swings' envelope: from t0 to t1, rising or not
    x_shift: float = 0.0

    def inputs(self, t: np.ndarray) -> Inputs:
        t = np.asarray(t, dtype=float)
        feet, pitch, contact = tracks_at(self.tracks, t, self.rig)
        com = self.lipm.com(np.clip(t, self.lipm.t[0], self.lipm_end))[0]
        if self.rest_start is not None:
            com[t <= 0] = self.rest_start
        if self.rest_end is not None:
            com[t >= self.lipm_end] = self.rest_end
        zmp = self.ref.at(t)
        t0, t1, rising = self.fade
        env = minimum_jerk(np.clip((t - t0) / (t1 - t0), 0.0, 1.0))
        if not rising:
            env = 1.0 - env
        feet[:, :, 0] += self.x_shift
        com[:, 0] += self.x_shift
        zmp[:, 0] += self.x_shift
        return Inputs(feet=feet, foot_pitch=pitch, contact=contact, com_xy=com, zmp_ref=zmp,
                      phase=self.phase0 + t / self.period_s, envelope=env)


@dataclass(frozen=True)
class _Spec:
    """A window before its pendulum is solved."""

    name: str  # "start" or "stop"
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
    phase0: float
    fade: tuple[float, float, bool]
    rest_start: np.ndarray | None
    rest_end: np.ndarray | None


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


def _window(rig: Rig, spec: _Spec, x_shift: float) -> tuple[_Window, int]:
    p = rig.params
    n = max(16, int(math.ceil(spec.duration / GRID_STEP_S)))
    grid = np.arange(n + 1) * (spec.duration / n)
    gt, gv = spec.corr_guess
    corr = np.column_stack([np.interp(grid, gt, gv[:, 0]), np.interp(grid, gt, gv[:, 1])])
    head = grid <= spec.corr_start_until + 1e-12
    tail = grid >= spec.corr_end_at - 1e-12
    corr[tail] = spec.corr_end
    free = ~(head | tail)
    passes = 0
    warm = None
    for passes in range(1, _MAX_PASSES + 1):
        ref, lipm, ok = _solve_window(rig, spec, grid, corr)
        if not ok:
            raise GaitPlanError(f"the {spec.name} needs a ZMP beyond the support polygon's "
                                f"margin; give it more time ({spec.knob}), or a slower "
                                "cadence or a shorter stride", key=spec.knob)
        win = _Window(rig=rig, double_support=p.double_support, tracks=spec.tracks, ref=ref,
                      lipm=lipm, lipm_end=spec.end_t, rest_start=spec.rest_start,
                      rest_end=spec.rest_end, phase0=spec.phase0, period_s=p.period_s,
                      fade=spec.fade, x_shift=x_shift)
        zr = ref.at(grid[free])
        zr[:, 0] += x_shift
        zmp, warm = mb_zmp(rig, win, grid[free], warm)
        err = zr - zmp
        if np.max(np.abs(err)) < ZMP_TOL_M:
            break
        corr[free] += err
    return win, passes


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
    per = gait.source.lipm
    end = np.stack([per.x[0] + [S, 0.0], per.v[0]])  # the orbit at the cycle's end
    # at the first lift-off the pendulum's convergent part is the orbit's there, so the
    # first step leaves as a walking step does (not from a static lean over the foot)
    x_lo, v_lo, _ = per.com(np.array([d * T]))
    mid = np.stack([x_lo[0], v_lo[0]])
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
                 phase0=-u0 / T, fade=(t_a, u0 + T, True), rest_start=rest,
                 rest_end=None)


def _stop_spec(gait: RobotGait) -> _Spec:
    rig, p = gait.rig, gait.params
    T, S, d = p.period_s, p.stride_m, p.double_support / 2.0
    L, w = S / 2.0, rig.foot_spacing_m / 2.0
    tf = p.stop_duration_s
    left = FootTrack(Side.LEFT, (-L, w), (Swing(d * T, 0.5 * T, (-L, w), (L, w)),))
    right = FootTrack(Side.RIGHT, (0.0, -w), (Swing((0.5 + d) * T, T, (0.0, -w), (L, -w)),))
    rest = np.array([L, 0.0])
    # The time reverse of the start: in the first APA_S of the last double support three
    # free knots take the COM's sway and speed (the pendulum's divergent part to rest),
    # one late knot the rest (its convergent part); the nominal ZMP goes from the left
    # sole to the middle of the feet in that time and stays there.  Two knots of the last
    # single support are spares, used (at a higher cost) only when the double support
    # alone cannot stop the COM within the margin (a fast or long step: braking on the
    # left sole).
    shift = min(0.8 * tf, APA_S)
    late = T + shift + 0.5 * (tf - shift)
    ss0, ss = (0.5 + d) * T, (0.5 - d) * T
    knots_t = [0.0, d * T, 0.5 * T, ss0, ss0 + ss / 3, ss0 + 2 * ss / 3, T,
               T + 0.25 * shift, T + 0.5 * shift, T + 0.75 * shift, T + shift, late, T + tf,
               T + tf + SETTLE_S]
    ls, le = support_point(rig, Side.LEFT, L, False), support_point(rig, Side.LEFT, L, True)
    knots_p = [support_point(rig, Side.LEFT, -L, True),
               support_point(rig, Side.RIGHT, 0.0, False),
               support_point(rig, Side.RIGHT, 0.0, True), ls, ls + (le - ls) / 3,
               ls + 2 * (le - ls) / 3, le, le + 0.25 * (rest - le), le + 0.5 * (rest - le),
               le + 0.75 * (rest - le), rest, rest, rest, rest]
    half = _sole_box(rig)
    on_left = _box(np.array([L, w]), half)
    both = _box(rest, half + [0.0, w])
    lo = np.array([on_left[0]] * 2 + [both[0]] * 4)
    hi = np.array([on_left[1]] * 2 + [both[1]] * 4)
    per = gait.source.lipm
    gt = np.linspace(0.0, T, 200)
    guess = (np.concatenate([gt, [T + tf / 2]]),
             np.concatenate([_periodic_correction(gait, gt), np.zeros((1, 2))]))
    return _Spec(name="stop", knob="stop_s", tracks=(left, right),
                 knot_t=np.array(knots_t), knot_p=np.array(knots_p),
                 free=np.array([4, 5, 7, 8, 9, 11]),
                 free_scale=np.array([0.03, 0.03, 1.0, 1.0, 1.0, 0.1]), free_lo=lo, free_hi=hi,
                 spare=np.array([True, True, False, False, False, False]),
                 end_t=T + tf, duration=T + tf + SETTLE_S,
                 s0=np.stack([per.x[0], per.v[0]]), s_end=np.stack([rest, np.zeros(2)]),
                 mid_t=None, s_mid=None, corr_start_until=ss0, corr_end_at=T + tf,
                 corr_end=np.zeros(2), corr_guess=guess, phase0=0.0,
                 fade=(ss0, T + tf, False),
                 rest_start=None, rest_end=rest)


def _periodic_correction(gait: RobotGait, t: np.ndarray) -> np.ndarray:
    """The periodic plan's ZMP target minus its reference at cycle times ``t``."""
    src = gait.source
    return src.lipm.zmp(t) - src.ref.at(t)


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
        self.double_support = p.double_support
        start = _start_spec(gait)
        stop = _stop_spec(gait)
        self.u0 = start.duration - T  # run time of the periodic t = 0
        self.start, self.start_passes = _window(self.rig, start, 0.0)
        self.stop_at = self.u0 + (cycles - 1) * T
        self.stop, self.stop_passes = _window(self.rig, stop, (cycles - 1) * S)
        self.start_end = start.duration
        self.duration_s = self.stop_at + stop.duration
        self.planned_advance_m = (cycles - 1) * S + S / 2.0
        self._check_reference()
        self.checks = self._checks()

    def inputs(self, u: np.ndarray) -> Inputs:
        u = np.asarray(u, dtype=float)
        parts = [(u < self.start_end, self.start, u),
                 ((u >= self.start_end) & (u < self.stop_at), self.gait.source, u - self.u0),
                 (u >= self.stop_at, self.stop, np.minimum(u - self.stop_at,
                                                           self.duration_s - self.stop_at))]
        out: dict[str, np.ndarray] = {}
        for mask, src, t in parts:
            if not mask.any():
                continue
            inp = src.inputs(np.maximum(t[mask], 0.0) if src is self.start else t[mask])
            for k in ("feet", "foot_pitch", "contact", "com_xy", "zmp_ref", "phase", "envelope"):
                v = getattr(inp, k)
                if k not in out:
                    out[k] = np.empty((len(u),) + v.shape[1:], dtype=v.dtype)
                out[k][mask] = v
        return Inputs(**out)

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

    def _check_reference(self) -> None:
        """The solved free knots must leave the ZMP reference inside with the margin."""
        p = self.gait.params
        for name, t0, t1 in (("start", 0.0, self.start_end),
                             ("stop", self.stop_at, self.duration_s)):
            t = np.linspace(t0, t1, int((t1 - t0) / CHECK_STEP_S) + 1)
            inp = self.inputs(t)
            _, margin = support_margin(self.rig, inp.feet, inp.contact, inp.zmp_ref)
            i = int(np.argmin(margin))
            if margin[i] < p.zmp_margin_m:
                knob = "start_s" if name == "start" else "stop_s"
                raise GaitPlanError(
                    f"the {name}'s ZMP reference comes {margin[i] * 1000:.1f} mm from "
                    f"the support polygon's edge at t = {t[i]:.3f} s (margin "
                    f"{p.zmp_margin_m * 1000:.1f} mm); give the {name} more time", key=knob)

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
