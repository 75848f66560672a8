"""The planner: gait parameters and a body in, a balanced periodic walk out.

Steps (Kajita et al. 2003's two stages, with the pendulum solved exactly):

1. footsteps: soles flat, each foot advancing one stride per swing (one per cycle);
2. ZMP reference: in single support under the support sole's centre (optionally rolling
   heel to toe by ``zmp_roll_m``, inset by ``zmp_inset_m``); in double support a linear
   transfer from one sole to the other;
3. the centre of mass: the periodic orbit of the linear inverted pendulum at the nominal
   COM height for that reference;
4. the torso placed so that the whole-body COM (every link) follows it (:mod:`rig`);
5. second stage: the multi-body ZMP of that joint trajectory is computed, and its error
   against the reference is added to the pendulum's ZMP target, which is solved again;
   repeated until the error is below ``ZMP_TOL_M`` on the grid.

The plan is accepted only if the multi-body ZMP keeps ``zmp_margin_m`` inside the support
polygon at every point of a ``CHECK_STEP_S`` grid; otherwise :class:`GaitPlanError`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Callable, Iterator, Mapping

import numpy as np

from biped.gait.body import Body, Side
from biped.gait.errors import GaitParamError, GaitPlanError
from biped.gait.footsteps import FootTrack, Swing, ZmpKnots
from biped.gait.frames import GaitChecks, GaitFrames, JointCheck
from biped.gait.limits import joint_limits_deg
from biped.gait.lipm import GRAVITY, periodic_lipm
from biped.gait.params import GaitParams
from biped.gait.rig import Rig
from biped.gait.servo import ServoModel
from biped.gait.sources import PeriodicSource, evaluate, mb_zmp
from biped.validate import positive

__all__ = ["RobotGait", "plan_gait", "sample_chunks", "Anderson", "ZMP_TOL_M", "CHECK_STEP_S",
           "GRID_STEP_S"]

ZMP_TOL_M = 5e-5
GRID_STEP_S = 0.02  # the second stage's correction grid
CHECK_STEP_S = 0.004
_MAX_PASSES = 25


class Anderson:
    """Anderson mixing for the second stage's fixed point c = c + (reference - ZMP(c)):
    the next correction combines the last few so that their residuals cancel best (the
    plain update converges by a factor of about 0.3 to 0.6 per pass; this, in fewer)."""

    def __init__(self, depth: int = 3):
        self.depth = depth
        self.xs: list[np.ndarray] = []
        self.fs: list[np.ndarray] = []

    def step(self, x: np.ndarray, f: np.ndarray) -> np.ndarray:
        """The next iterate from the current ``x`` and its residual ``f`` (same shape)."""
        self.xs.append(x.ravel().copy())
        self.fs.append(f.ravel().copy())
        if len(self.xs) > self.depth + 1:
            self.xs.pop(0)
            self.fs.pop(0)
        nxt = x.ravel() + f.ravel()
        if len(self.xs) > 1:
            df = np.diff(np.array(self.fs), axis=0).T
            dx = np.diff(np.array(self.xs), axis=0).T
            gamma = np.linalg.lstsq(df, f.ravel(), rcond=None)[0]
            nxt = nxt - (dx + df) @ gamma
        return nxt.reshape(x.shape)


def _merge(*times: np.ndarray) -> np.ndarray:
    """The sorted union of knot times, those closer than 1 ns taken once."""
    t = np.unique(np.concatenate(times))
    keep = np.concatenate([[True], np.diff(t) > 1e-9])
    return t[keep]


@dataclass(frozen=True)
class CycleLayout:
    """The cycle's footprints and ZMP points, cycle-0 coordinates (phase 0: the right
    foot strikes at x = 0)."""

    tracks: tuple[FootTrack, FootTrack]
    ref: ZmpKnots


def support_point(rig: Rig, side: Side, x: float, end: bool) -> np.ndarray:
    """The single-support ZMP under the sole whose centre is at x on ``side``: the sole
    centre, inset toward the other foot, rolled back (start) or forward (end)."""
    p = rig.params
    y = side.sign * (rig.foot_spacing_m / 2.0 - p.zmp_inset_m)
    return np.array([x + (0.5 if end else -0.5) * p.zmp_roll_m, y])


def cycle_layout(rig: Rig) -> CycleLayout:
    p = rig.params
    T, S, d = p.period_s, p.stride_m, p.double_support / 2.0
    L, w = S / 2.0, rig.foot_spacing_m / 2.0
    left = FootTrack(Side.LEFT, (-L, w), (Swing(d * T, 0.5 * T, (-L, w), (L, w)),))
    right = FootTrack(Side.RIGHT, (0.0, -w), (Swing((0.5 + d) * T, T, (0.0, -w), (S, -w)),))
    t = np.array([0.0, d, 0.5, 0.5 + d, 1.0]) * T
    pts = np.array([support_point(rig, Side.LEFT, -L, True),
                    support_point(rig, Side.RIGHT, 0.0, False),
                    support_point(rig, Side.RIGHT, 0.0, True),
                    support_point(rig, Side.LEFT, L, False),
                    support_point(rig, Side.LEFT, L, True)])
    return CycleLayout(tracks=(left, right), ref=ZmpKnots(t, pts))


def omega(rig: Rig) -> float:
    return math.sqrt(GRAVITY / rig.com_height_m)


def _periodic_source(rig: Rig, layout: CycleLayout, grid: np.ndarray,
                     corr: np.ndarray) -> PeriodicSource:
    p = rig.params
    t = _merge(layout.ref.t, grid)
    target = layout.ref.at(t) + np.column_stack([np.interp(t, grid, corr[:, 0]),
                                                 np.interp(t, grid, corr[:, 1])])
    lipm = periodic_lipm(omega(rig), t, target, advance=np.array([p.stride_m, 0.0]))
    return PeriodicSource(rig=rig, period_s=p.period_s, stride_m=p.stride_m,
                          double_support=p.double_support, tracks=layout.tracks,
                          ref=layout.ref, lipm=lipm)


def joint_checks(names: tuple[str, ...], angles_deg: np.ndarray, speed_dps: np.ndarray,
                 limits_deg: Mapping[str, tuple[float, float]]) -> tuple[JointCheck, ...]:
    out = []
    for j, name in enumerate(names):
        lo, hi = float(angles_deg[:, j].min()), float(angles_deg[:, j].max())
        lim = limits_deg.get(name)
        excess = 0.0 if lim is None else max(0.0, lim[0] - lo, hi - lim[1])
        out.append(JointCheck(joint=name, min_deg=lo, max_deg=hi,
                              max_speed_dps=float(np.abs(speed_dps[:, j]).max()),
                              limit_deg=None if lim is None else (float(lim[0]), float(lim[1])),
                              excess_deg=excess))
    return tuple(out)


class RobotGait:
    """A balanced periodic walk for a body.  Build it with :func:`plan_gait`.

    ``sample(times)`` gives :class:`GaitFrames` at any times (t = 0: the right foot's
    strike; phase = t / period mod 1; x advances ``stride_m`` per cycle), so every rate
    samples the same curves.  ``checks``: the plan's figures on a ``CHECK_STEP_S`` grid.
    The same walk started from and ended in standing still:
    :func:`biped.gait.transitions.plan_walk` (the windows build on this module)."""

    def __init__(self, rig: Rig, source: PeriodicSource, passes: int,
                 limits_deg: dict[str, tuple[float, float]], speed_limit_dps: float | None):
        self.rig = rig
        self.body = rig.body
        self.params = rig.params
        self.source = source
        self.passes = passes
        self.limits_deg = limits_deg
        self.speed_limit_dps = speed_limit_dps
        self.period_s = rig.params.period_s
        self.stride_m = rig.params.stride_m
        self.speed_mps = self.stride_m / self.period_s
        self.joint_names = rig.body.joint_names

    @functools.cached_property
    def checks(self) -> GaitChecks:
        """The plan's figures on a ``CHECK_STEP_S`` grid (computed when first asked)."""
        return self._checks()

    def sample(self, times_s: np.ndarray, *, with_zmp: bool = True,
               servo: ServoModel | None = None) -> GaitFrames:
        """Frames at ``times_s`` (seconds; any rate).  ``with_zmp=False`` skips the
        multi-body ZMP (3x faster; ``zmp`` is NaN, the margin is the reference's).
        ``servo``: add the joint torques and the commands for such servos."""
        return evaluate(self.rig, self.source, times_s, with_zmp=with_zmp, servo=servo)

    def _checks(self) -> GaitChecks:
        n = max(8, int(round(self.period_s / CHECK_STEP_S)))
        step = self.period_s / n
        fr = self.sample(np.arange(n) * step)
        speed = (np.roll(fr.angles_deg, -1, axis=0) - np.roll(fr.angles_deg, 1, axis=0)) \
            / (2 * step)
        i = int(np.argmin(fr.zmp_margin_m))
        return GaitChecks(step_s=step, min_zmp_margin_m=float(fr.zmp_margin_m[i]),
                          min_margin_time_s=float(fr.time_s[i]),
                          max_zmp_error_m=float(np.abs(fr.zmp - fr.zmp_plan).max()),
                          joints=joint_checks(self.joint_names, fr.angles_deg, speed,
                                              self.limits_deg),
                          speed_limit_dps=self.speed_limit_dps)

    def sample_rate(self, rate_hz: float, *, cycles: float = 1.0, chunk: int = 4096,
                    with_zmp: bool = True, servo: ServoModel | None = None
                    ) -> Iterator[GaitFrames]:
        """Frames at t = k / rate_hz for t < cycles * period, in chunks of ``chunk``."""
        return sample_chunks(self.sample, rate_hz,
                             positive(cycles, "cycles") * self.period_s, chunk, with_zmp,
                             servo)

    def describe(self) -> str:
        p = self.params
        return (f"{self.body.name}: cycle {p.period_s:.3f} s, stride {p.stride_m:.3f} m "
                f"({self.speed_mps:.3f} m/s), double support {p.double_support:.2f}, "
                f"COM height {self.rig.com_height_m:.3f} m; {self.checks}")


def sample_chunks(sample: Callable[..., GaitFrames], rate_hz: float, duration_s: float,
                  chunk: int, with_zmp: bool, servo: ServoModel | None
                  ) -> Iterator[GaitFrames]:
    """``sample`` at t = k / rate_hz for t < duration_s, ``chunk`` frames at a time."""
    rate = positive(rate_hz, "rate")
    if chunk <= 0:
        raise GaitParamError(f"chunk {chunk} must be positive", key="chunk")
    n = max(1, math.ceil(duration_s * rate - 1e-9))
    for start in range(0, n, chunk):
        k = np.arange(start, min(start + chunk, n))
        yield sample(k / rate, with_zmp=with_zmp, servo=servo)


def plan_gait(body: Body, params: GaitParams, *,
              limits_deg: Mapping[str, tuple[float, float]] | None = None,
              speed_limit_dps: float | None = None, strict: bool = True) -> RobotGait:
    """Plan the periodic walk of ``body`` for ``params``.

    ``limits_deg``: joint name -> (min, max) degrees, within the model's own ranges
    (:func:`biped.gait.limits.joint_limits_deg`); only reported in ``checks`` (the plan is
    not bent to fit).  ``strict``: raise
    :class:`GaitPlanError` when the multi-body ZMP leaves the margin anywhere on the check
    grid (else the figures are in ``checks``)."""
    limits = joint_limits_deg(body, limits_deg)
    rig = Rig(body, params)
    layout = cycle_layout(rig)
    T = params.period_s
    g = max(16, int(math.ceil(T / GRID_STEP_S)))
    grid = np.arange(g + 1) * (T / g)
    corr = np.zeros((g + 1, 2))
    ref = layout.ref.at(grid[:-1])
    passes = 0
    warm = None
    mixer = Anderson()
    for passes in range(1, _MAX_PASSES + 1):
        source = _periodic_source(rig, layout, grid, corr)
        zmp, warm = mb_zmp(rig, source, grid[:-1], warm)
        err = ref - zmp
        if np.max(np.abs(err)) < ZMP_TOL_M:
            break
        corr[:-1] = mixer.step(corr[:-1], err)
        corr[-1] = corr[0]
    gait = RobotGait(rig, source, passes, limits, speed_limit_dps)
    if strict and gait.checks.min_zmp_margin_m < params.zmp_margin_m:
        c = gait.checks
        raise GaitPlanError(
            f"the multi-body ZMP comes {c.min_zmp_margin_m * 1000:.1f} mm from the support "
            f"polygon's edge at t = {c.min_margin_time_s:.3f} s of the cycle, less than the "
            f"margin {params.zmp_margin_m * 1000:.1f} mm", key="zmp_margin_m")
    return gait
