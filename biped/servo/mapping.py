"""From skeleton joint angles to Dynamixel positions: sign and offset, clamping, slew
limiting, whole steps.

Per servo ``s`` following skeleton dof ``d``::

    joint_deg = sign_s * angle_d + offset_s                     # degrees, servo's own angle
    joint_deg = clip(joint_deg, lower_s, upper_s)                # intersection of limits
    joint_deg = previous + clip(joint_deg - previous, +-speed_limit_s / rate_hz)
    position  = zero_position + rint(joint_deg * resolution / range_deg)

Two sets of limits, one rule: ``lower_deg/upper_deg`` are the robot's own, the configured
``min/max`` within the model's range; they bound angles already in servo space
(:meth:`ServoMap.map_joints`, what the robot gait commands).  ``skeleton_lower_deg/
skeleton_upper_deg`` are those within the skeleton's range of the dof too (mapped through
sign and offset); they bound skeleton angles (:meth:`ServoMap.map`, the paper's walk), as a
human joint's range keeps a human walk human.  The same code runs on a whole
trajectory ``(N, 55)`` and on one frame ``(55,)``; ``previous_deg`` carries the slew limiter
across calls, so mapping frame by frame, chunk by chunk or all at once gives identical
results.  The robot gait's commands (:meth:`ServoMap.map_joints`) lead the servo by what
its load, back-EMF and inertia need (:mod:`biped.gait.servo`), so they move faster than the
servo turns; they are slew-limited at ``COMMAND_LEAD`` times the speed limit instead
(capped at 240 deg/s the OP3's brisk knee command, planned up to 640 deg/s at 165 steps a
minute, lagged its plan and the robot fell; ROBOTIS's own engine commands up to 736).
Each :class:`Mapped` frame carries its own clamps and slow-downs; a
:class:`LimitTally` adds up those of the frames a caller actually uses (``biped play`` maps
ahead and tallies only the frames it sends).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

#: the robot gait's commands may change this many times faster than the speed limit (see
#: the module); a jump is still cut (at the OP3's 240 deg/s limit: 5.8 deg in an 8 ms frame)
COMMAND_LEAD = 3.0

from biped.synthesis import skeleton
from biped.errors import ConfigError, InputError
from biped.servo.config import RobotConfig, ServoSpec

__all__ = ["ServoMap", "Mapped", "LimitReport", "LimitTally", "servo_csv_header"]


@dataclass(frozen=True)
class Mapped:
    """The result of :meth:`ServoMap.map`: arrays ``(N, S)`` (or ``(S,)`` for one frame).

    ``deg``: joint angles after clamping and slew limiting (degrees, before rounding);
    ``position``: the whole steps sent to the servos; ``clamped``: the joint's wanted angle
    was outside its limits, by ``excess_deg``; ``slewed``: the change was cut to the speed
    limit, leaving the joint ``lag_deg`` behind the wanted angle (both 0 elsewhere);
    ``lead``: the slew limit's multiple of the speed limit (``COMMAND_LEAD`` for the robot
    gait's commands, else 1)."""

    deg: np.ndarray
    position: np.ndarray
    clamped: np.ndarray
    slewed: np.ndarray
    excess_deg: np.ndarray
    lag_deg: np.ndarray
    lead: float = 1.0

    @property
    def last_deg(self) -> np.ndarray:
        """``(S,)`` the last frame's angles: pass as ``previous_deg`` to the next call."""
        return self.deg if self.deg.ndim == 1 else self.deg[-1]

    @property
    def any_clamped(self) -> bool:
        return bool(self.clamped.any())

    @property
    def any_slewed(self) -> bool:
        return bool(self.slewed.any())

    def frame(self, i: int) -> "Mapped":
        """Frame ``i`` of a trajectory, as a one-frame :class:`Mapped` (arrays ``(S,)``)."""
        return Mapped(self.deg[i], self.position[i], self.clamped[i], self.slewed[i],
                      self.excess_deg[i], self.lag_deg[i], self.lead)


@dataclass(frozen=True)
class LimitReport:
    """How one joint met its limits over the frames tallied: ``clamped_frames`` held at a
    position limit, the largest excess beyond it (deg); ``slewed_frames`` slowed to the
    speed limit, the largest lag behind the wanted angle that this left (deg)."""

    joint: str
    clamped_frames: int
    largest_excess_deg: float
    slewed_frames: int = 0
    largest_lag_deg: float = 0.0
    speed_limit_dps: float = 0.0
    lead: float = 1.0  # the slew limit's multiple of the speed limit (see Mapped)

    def _limit_text(self) -> str:
        if self.lead == 1.0:
            return f"its speed limit ({self.speed_limit_dps:g} deg/s)"
        return (f"its commands' slew limit ({self.lead * self.speed_limit_dps:g} deg/s: "
                f"{self.lead:g} x its speed limit)")

    def __str__(self) -> str:
        parts = []
        if self.clamped_frames:
            parts.append(f"clamped in {self.clamped_frames} frame(s), up to "
                         f"{self.largest_excess_deg:.2f} deg beyond its limit")
        if self.slewed_frames:
            parts.append(f"slowed to {self._limit_text()} in "
                         f"{self.slewed_frames} frame(s), up to {self.largest_lag_deg:.2f} deg behind")
        return f"{self.joint}: " + ("; ".join(parts) if parts else "within its limits")


class LimitTally:
    """Adds up the clamps and slow-downs of the :class:`Mapped` frames it is given, per joint."""

    def __init__(self, joints: Sequence[str], speed_limit_dps: Sequence[float]) -> None:
        self.joints = tuple(joints)
        self.speed_limit_dps = np.asarray(speed_limit_dps, dtype=np.float64)
        n = len(self.joints)
        self.clamped_frames = np.zeros(n, dtype=np.int64)
        self.largest_excess_deg = np.zeros(n)
        self.slewed_frames = np.zeros(n, dtype=np.int64)
        self.largest_lag_deg = np.zeros(n)
        self.lead = 1.0  # the slew limit's multiple of the speed limit, of the frames added

    def add(self, mapped: Mapped) -> None:
        """Count one frame (arrays ``(S,)``) or every frame of a trajectory (``(N, S)``)."""
        clamped = np.asarray(mapped.clamped, bool).reshape(-1, len(self.joints))
        if not len(clamped):
            return
        slewed = np.asarray(mapped.slewed, bool).reshape(clamped.shape)
        self.clamped_frames += clamped.sum(axis=0)
        self.slewed_frames += slewed.sum(axis=0)
        self.lead = max(self.lead, mapped.lead)
        excess = np.asarray(mapped.excess_deg, float).reshape(clamped.shape)
        lag = np.asarray(mapped.lag_deg, float).reshape(clamped.shape)
        np.maximum(self.largest_excess_deg, excess.max(axis=0), out=self.largest_excess_deg)
        np.maximum(self.largest_lag_deg, lag.max(axis=0), out=self.largest_lag_deg)

    @property
    def report(self) -> dict[str, LimitReport]:
        """Per joint (config order), everything tallied since construction or reset."""
        return {j: LimitReport(j, int(self.clamped_frames[i]), float(self.largest_excess_deg[i]),
                               int(self.slewed_frames[i]), float(self.largest_lag_deg[i]),
                               float(self.speed_limit_dps[i]), self.lead)
                for i, j in enumerate(self.joints)}

    def lines(self) -> list[str]:
        """One line per joint that was clamped or slowed; empty when none was."""
        return [str(r) for r in self.report.values() if r.clamped_frames or r.slewed_frames]

    @property
    def clamped_total(self) -> int:
        """Clamped joint-frames, all joints together."""
        return int(self.clamped_frames.sum())

    def reset(self) -> None:
        for a in (self.clamped_frames, self.largest_excess_deg, self.slewed_frames,
                  self.largest_lag_deg):
            a[...] = 0


class ServoMap:
    """Maps skeleton angles onto the servos of ``config``, in config order."""

    def __init__(self, config: RobotConfig,
                 dof_limits: Mapping[str, tuple[float, float]] = skeleton.JOINT_LIMITS) -> None:
        self.servos: tuple[ServoSpec, ...] = tuple(config.servos)
        s = self.servos
        self.joints: tuple[str, ...] = tuple(x.joint for x in s)
        self.dof_index = np.array([-1 if x.dof is None else skeleton.DOF_INDEX[x.dof] for x in s],
                                  dtype=np.intp)
        self.sign = np.array([x.sign for x in s], dtype=np.float64)
        self.offset_deg = np.array([x.offset_deg for x in s], dtype=np.float64)
        self.speed_limit_dps = np.array([x.speed_limit_dps for x in s], dtype=np.float64)
        own_lower = np.array([max(x.min_deg, x.model.min_deg) for x in s], dtype=np.float64)
        own_upper = np.array([min(x.max_deg, x.model.max_deg) for x in s], dtype=np.float64)
        lower, upper = own_lower.copy(), own_upper.copy()
        for i, x in enumerate(s):
            if x.dof is None:
                continue
            lo, hi = dof_limits[x.dof]
            a, b = sorted((x.sign * lo + x.offset_deg, x.sign * hi + x.offset_deg))
            lower[i], upper[i] = max(lower[i], a), min(upper[i], b)
            if lower[i] >= upper[i]:
                raise ConfigError(
                    f"limits {x.min_deg:g}..{x.max_deg:g} leave no room for {x.dof}, whose range "
                    f"{lo:g}..{hi:g} maps to {a:g}..{b:g}; valid: limits that overlap it",
                    file=None if config.path is None else str(config.path), line=x.line,
                    key=f"{x.joint}.min")
        #: the robot's own limits (config within the model's range): servo-space angles
        self.lower_deg, self.upper_deg = own_lower, own_upper
        #: those within the skeleton's range of each dof: skeleton angles (:meth:`map`)
        self.skeleton_lower_deg, self.skeleton_upper_deg = lower, upper
        self.rest_deg = np.clip([x.rest_deg for x in s], lower, upper)
        # Columns grouped by model: each group converts with its model's one formula.
        groups: dict[int, list[int]] = {}
        for i, x in enumerate(s):
            groups.setdefault(x.model.number, []).append(i)
        self._groups = [(s[cols[0]].model, np.array(cols, dtype=np.intp))
                        for cols in groups.values()]
        self._driven = np.flatnonzero(self.dof_index >= 0)
        #: every frame this map has mapped (``biped dump`` writes all it maps)
        self.mapped_tally = LimitTally(self.joints, self.speed_limit_dps)

    # --- conversions ---------------------------------------------------------------------

    def joint_degrees(self, dof_angles) -> np.ndarray:
        """``(N, 55)`` -> ``(N, S)`` or ``(55,)`` -> ``(S,)``: ``sign * angle + offset``
        (a servo following no dof holds its offset).  Not clamped.  NaN or infinite angles
        of a followed dof raise InputError naming the frame and the dof."""
        a = np.asarray(dof_angles, dtype=np.float64)
        if a.ndim not in (1, 2) or a.shape[-1] != len(skeleton.DOFS):
            raise InputError(f"dof angles have shape {a.shape}; valid: (N, {len(skeleton.DOFS)}) "
                             f"or ({len(skeleton.DOFS)},) in biped.synthesis.skeleton.DOFS order",
                             key="dof_angles")
        frames = a.reshape(-1, a.shape[-1])
        picked = frames[:, np.where(self.dof_index >= 0, self.dof_index, 0)]
        bad = ~np.isfinite(picked[:, self._driven])
        if bad.any():
            f, c = np.argwhere(bad)[0]
            dof = skeleton.DOFS[self.dof_index[self._driven[c]]]
            raise InputError(f"angle of {dof} is {picked[f, self._driven[c]]} at frame {f}; "
                             "valid: finite degrees", key="dof_angles")
        out = np.where(self.dof_index >= 0, self.sign * picked, 0.0) + self.offset_deg
        return out if a.ndim == 2 else out[0]

    def degrees_to_positions(self, joint_deg) -> np.ndarray:
        """Joint angles (deg) -> whole steps (int64), same shape; not clamped."""
        d = np.asarray(joint_deg, dtype=np.float64)
        out = np.empty(d.shape, dtype=np.int64)
        for model, cols in self._groups:
            out[..., cols] = model.position_of(d[..., cols])
        return out

    def positions_to_degrees(self, positions) -> np.ndarray:
        """Steps -> joint angles (deg), e.g. for telemetry of present positions."""
        p = np.asarray(positions)
        out = np.empty(p.shape, dtype=np.float64)
        for model, cols in self._groups:
            out[..., cols] = model.degrees_of(p[..., cols])
        return out

    def dof_degrees(self, joint_deg) -> np.ndarray:
        """Joint angles -> the skeleton angles they stand for: ``(joint - offset) * sign``."""
        return (np.asarray(joint_deg, dtype=np.float64) - self.offset_deg) * self.sign

    @property
    def lower_position(self) -> np.ndarray:
        return self.degrees_to_positions(self.lower_deg)

    @property
    def upper_position(self) -> np.ndarray:
        return self.degrees_to_positions(self.upper_deg)

    @property
    def rest_position(self) -> np.ndarray:
        return self.degrees_to_positions(self.rest_deg)

    # --- the map -----------------------------------------------------------------------

    def map(self, dof_angles, *, rate_hz: float, previous_deg=None) -> Mapped:
        """Clamp, slew-limit and convert skeleton angles ``(N, 55)`` or ``(55,)``.

        ``rate_hz``: frames per second (the slew limit per frame is speed_limit / rate_hz).
        ``previous_deg``: ``(S,)`` joint angles of the frame before the first one (the last
        frame of the previous call, or the present positions in degrees); without it the
        first frame is not slew-limited.  It is clipped into the limits first, so a servo
        outside its limits is brought back at once rather than left outside.  The limits
        are :attr:`skeleton_lower_deg` .. :attr:`skeleton_upper_deg`."""
        return self._map(self.joint_degrees(dof_angles), rate_hz, previous_deg,
                         self.skeleton_lower_deg, self.skeleton_upper_deg)

    def map_joints(self, joint_deg, *, rate_hz: float, previous_deg=None) -> Mapped:
        """:meth:`map` for angles already in servo space: ``(N, S)`` or ``(S,)`` joint
        degrees in config order (what the robot gait plans), within the robot's own
        limits :attr:`lower_deg` .. :attr:`upper_deg` (no skeleton range: these are the
        robot's angles, not a human's), slew-limited at ``COMMAND_LEAD`` times the speed
        limit (a command leads its servo: see the module)."""
        return self._map(joint_deg, rate_hz, previous_deg, self.lower_deg, self.upper_deg,
                         COMMAND_LEAD)

    def _map(self, joint_deg, rate_hz: float, previous_deg, lower: np.ndarray,
             upper: np.ndarray, lead: float = 1.0) -> Mapped:
        rate = float(rate_hz)
        if not np.isfinite(rate) or rate <= 0:
            raise InputError(f"{rate_hz!r} is not a frame rate; valid: a number > 0 (Hz)",
                             key="rate_hz")
        want = np.asarray(joint_deg, dtype=np.float64)
        if want.ndim not in (1, 2) or want.shape[-1] != len(self.servos) \
                or not np.isfinite(want).all():
            raise InputError(f"joint angles have shape {want.shape}; valid: finite degrees, "
                             f"(N, {len(self.servos)}) or ({len(self.servos)},) in config order",
                             key="joint_deg")
        single = want.ndim == 1
        want = want.reshape(-1, len(self.servos))
        n_frames = want.shape[0]

        target = np.clip(want, lower, upper)
        excess = np.maximum(want - upper, lower - want)
        clamped = excess > 0

        step = lead * self.speed_limit_dps / rate
        out = target.copy()
        slewed = np.zeros_like(clamped)
        cut = np.zeros_like(target)
        prev, start = None, 0
        if previous_deg is not None:
            prev = np.asarray(previous_deg, dtype=np.float64)
            if prev.shape != (len(self.servos),) or not np.isfinite(prev).all():
                raise InputError(f"previous_deg has shape {prev.shape}; valid: "
                                 f"({len(self.servos)},) finite degrees", key="previous_deg")
            prev = np.clip(prev, lower, upper)
            start = 0
        elif n_frames:
            prev, start = target[0], 1
        if prev is not None and n_frames > start:
            # Fast path: nothing to slow down.  The same comparison as the loop below, so
            # frame-by-frame and whole-trajectory calls agree bit for bit.
            d = np.diff(np.vstack([prev[None, :], target[start:]]), axis=0)
            over = np.abs(d) > step
            if over.any():
                first = start + int(np.argmax(over.any(axis=1)))
                p = prev if first == 0 else out[first - 1]
                for i in range(first, n_frames):
                    d_i = target[i] - p
                    o = np.abs(d_i) > step
                    if o.any():
                        out[i] = np.where(o, p + np.sign(d_i) * step, target[i])
                        slewed[i] = o
                        cut[i] = np.where(o, np.abs(d_i) - step, 0.0)
                    p = out[i]

        position = self.degrees_to_positions(out)
        result = Mapped(out, position, clamped, slewed, np.where(clamped, excess, 0.0), cut,
                        lead)
        self.mapped_tally.add(result)
        return result.frame(0) if single else result

    # --- the report of every frame mapped ----------------------------------------------

    @property
    def report(self) -> dict[str, LimitReport]:
        """Per joint (config order), every frame this map has mapped since construction or
        :meth:`reset_report`: right for a caller that uses every frame it maps (``biped
        dump``); one that maps ahead tallies the frames it uses with a :class:`LimitTally`."""
        return self.mapped_tally.report

    def report_lines(self) -> list[str]:
        """One line per joint that was clamped or slowed; empty when none was."""
        return self.mapped_tally.lines()

    def reset_report(self) -> None:
        self.mapped_tally.reset()


def servo_csv_header(servos: Sequence[ServoSpec],
                     leading: Sequence[str] = ("time_s", "cycle", "phase")) -> list[str]:
    """Columns of ``biped dump --space servo``: ``leading`` then, per servo in config order,
    ``<joint>.deg`` (after clamping and slew limiting) and ``<joint>.steps`` (the position
    sent); the suffix names the unit."""
    cols = list(leading)
    for s in servos:
        cols += [f"{s.joint}.deg", f"{s.joint}.steps"]
    return cols
