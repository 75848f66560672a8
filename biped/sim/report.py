"""What the simulated robot did: the torso traced at a fixed rate, the fall, and the report.

:class:`TorsoMonitor` samples the torso (position, heading, tilt) every ``1 / rate_hz``
seconds of sim time as the world steps, and notes the first instant the robot fell: the
torso sank below 60 % of its standing height or tilted more than 45 deg from upright.

:class:`SimReport` sums up one walk from that trace, given the walk's start and end::

    fell          bool: fell before the walk ended (during the ramp to the first frame too)
    fell_at_s     null, or when it fell in seconds from the start of the walk (negative:
                  before the walk, during the ramp to its first frame)
    upright_s     seconds of the walk it stayed up
    duration_s    seconds the walk took
    forward_m     torso displacement along the heading it had when the walk started, m,
                  over the upright part of the walk
    lateral_m     ... across it, m, left positive
    yaw_deg       turn of the heading over the upright part, deg, left (counter-clockwise
                  seen from above) positive
    max_tilt_deg  largest tilt of the torso from upright during the walk, deg
    planned_m     the distance the walk itself would cover (strides walked x stride), m
    clamped_frames  frames in which any servo command was clamped to its limits
    speed_mps     steady speed: forward over the whole cycles between the start and the
                  stop (the start's weight shift and the stop's settling left out), m/s
    cadence_spm   steps a minute (median time between foot strikes), steady part
    stride_m      advance per cycle (one foot, strike to strike), steady part, m
    swing_height_m  median of each swing's highest lowest-sole-corner, steady part, m
    lean_deg      mean forward pitch of the torso, steady part, deg
    torque_limited_pct  the worst joint's share of the walk at its drive's limit, %
    pushes        each ``--push``: t_s, fx_n, fy_n, duration_s, applied (reached before
                  the walk ended), survived (up until the next push, or the walk's end)
    fall_detected_s  null, or when the IMU told a fall, seconds into the walk
    torque        per servo joint: ``limited_pct`` (its share of the walk at the limit),
                  ``peak_nm`` and ``rms_nm`` of its motor torque (the drive less the
                  back-EMF: what heats the motor), over the walk
    heading_deg   the total turn of the heading from the walk's start to its end (or the
                  fall), deg, left positive: what a steered walk (--turn) turned
    path          the torso's place [forward_m, left_m] in the walk's starting frame at
                  the walk's start, at each foot strike, and at its end (or the fall)
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from biped.errors import UsageError
from biped.files.atomic import atomic_open

__all__ = ["TorsoMonitor", "SimReport", "REPORT_KEYS", "GaitMeasures", "CONTACT_M"]

#: A sole whose lowest corner is at most this high is on the ground (the contact's own
#: penetration and the sole's give are a fraction of a millimetre).
CONTACT_M = 0.002
#: ... and it counts as lifted (a step) only once it has been this high.
LIFT_M = 0.004

#: The keys of ``--sim-report FILE.json``, in this order.
REPORT_KEYS = ("fell", "fell_at_s", "upright_s", "duration_s", "forward_m", "lateral_m",
               "yaw_deg", "max_tilt_deg", "planned_m", "clamped_frames", "speed_mps",
               "cadence_spm", "stride_m", "swing_height_m", "lean_deg", "torque_limited_pct",
               "torque", "heading_deg", "path", "pushes", "fall_detected_s")
#: An output counts as at its drive's limit above this share of it.
AT_LIMIT = 0.98


class TorsoMonitor:
    """The torso of ``world`` every ``1 / rate_hz`` s of sim time (and the soles, for the
    walk's measures: :meth:`measures`); the first fall.

    Whoever steps the world calls :meth:`sample` after the step that reaches
    :attr:`next_due` (to within half a step; :class:`biped.sim.robot.SimRobot` does)."""

    def __init__(self, world, rate_hz: float = 100.0) -> None:
        from biped.sim.world import FALL_HEIGHT_FRACTION, FALL_TILT_RAD  # (imports MuJoCo)

        if not (isinstance(rate_hz, (int, float)) and math.isfinite(rate_hz) and rate_hz > 0):
            raise UsageError(f"{rate_hz!r} must be a finite number > 0 (Hz)", key="monitor_hz")
        self.world = world
        self.period_s = 1.0 / float(rate_hz)
        self.standing_height = float(world.standing_height)
        self._root = world._root_qadr
        self._low, self._tipped = FALL_HEIGHT_FRACTION * self.standing_height, FALL_TILT_RAD
        self.fell_at: float | None = None  # sim time of the first fallen sample
        # t, x, y, z, yaw, tilt, pitch, then per sole (left, right) x, y and lowest z;
        # doubled when full
        self._rows = np.empty((1024, 13))
        w = world
        self._soles = [[w.model.geom(n).id for n in names]
                       for names in (("l_sole", "l_sole_wide"), ("r_sole", "r_sole_wide"))]
        signs = np.array([[sx, sy, -1.0] for sx in (-1, 1) for sy in (-1, 1)])
        self._corners = [[signs * w.model.geom_size[g] for g in side] for side in self._soles]
        m = w.model
        self._vadr = m.jnt_dofadr[m.actuator_trnid[:, 0]].copy()
        self._emf = m.dof_damping[self._vadr].copy()  # the servo's back-EMF (the damping)
        # per sample and actuator: motor torque (N*m) and whether the drive is at its limit
        self._motor = np.empty((1024, m.nu))
        self._limited = np.empty((1024, m.nu), dtype=bool)
        self._n = 0
        #: sim time of the next sample
        self.next_due = world.time
        self.sample()

    def tilt_trace(self) -> tuple[np.ndarray, np.ndarray]:
        """The samples' sim times (s) and the torso's tilt from upright at each (deg)."""
        rows = self._rows[:self._n]
        return rows[:, 0].copy(), np.degrees(rows[:, 5])

    def sample(self) -> None:
        """Record the torso as it is now; note the fall the first time it has fallen (the
        rule of :meth:`SimWorld.fallen`, from the same numbers)."""
        w = self.world
        t = w.time
        a = self._root
        x, y, z, qw, qx, qy, qz = w.data.qpos[a:a + 7].tolist()
        # heading of the torso's x axis and tilt of its z axis, from its unit quaternion
        yaw = math.atan2(2.0 * (qx * qy + qw * qz), 1.0 - 2.0 * (qy * qy + qz * qz))
        tilt = math.acos(max(-1.0, min(1.0, 1.0 - 2.0 * (qx * qx + qy * qy))))
        # forward lean: the turn of the torso about its own y axis (nose down positive)
        pitch = math.asin(max(-1.0, min(1.0, 2.0 * (qw * qy - qz * qx))))
        if self._n == len(self._rows):
            self._rows = np.concatenate([self._rows, np.empty_like(self._rows)])
            self._motor = np.concatenate([self._motor, np.empty_like(self._motor)])
            self._limited = np.concatenate([self._limited, np.empty_like(self._limited)])
        d, on = w.data, w.torque_enabled()
        force = d.actuator_force
        self._motor[self._n] = np.where(on, force - self._emf * d.qvel[self._vadr], 0.0)
        self._limited[self._n] = on & (np.abs(force) >= AT_LIMIT * w.model.actuator_forcerange[:, 1])
        feet = []
        for side, corners in zip(self._soles, self._corners):
            xpos, xmat = w.data.geom_xpos, w.data.geom_xmat
            low = min(float((xpos[g] + c @ xmat[g].reshape(3, 3).T)[:, 2].min())
                      for g, c in zip(side, corners))
            feet += [float(xpos[side[0]][0]), float(xpos[side[0]][1]), low]
        self._rows[self._n] = (t, x, y, z, yaw, tilt, pitch, *feet)
        self._n += 1
        if self.fell_at is None and (z < self._low or tilt > self._tipped):
            self.fell_at = t
        self.next_due += self.period_s
        if self.next_due <= t:  # a long step: keep the rate from here on
            self.next_due = t + self.period_s

    @property
    def samples(self) -> int:
        return self._n

    def trace(self) -> dict[str, np.ndarray]:
        """Arrays over the samples: ``t`` (s), ``position`` (N, 3) m, ``yaw`` (rad, unwrapped),
        ``tilt`` (rad)."""
        a = self._rows[:self._n]
        return {"t": a[:, 0], "position": a[:, 1:4], "yaw": np.unwrap(a[:, 4]),
                "tilt": a[:, 5], "pitch": a[:, 6], "feet": a[:, 7:13].reshape(-1, 2, 3)}

    def measures(self, walk_start: float, walk_end: float) -> "GaitMeasures":
        """How the robot walked from sim time ``walk_start`` to ``walk_end``, measured on the
        simulation (not the plan): see :class:`GaitMeasures`."""
        tr = self.trace()
        t = tr["t"]
        during = (t >= walk_start) & (t <= walk_end)
        feet = tr["feet"][during]
        tt = t[during]
        strikes, heights = _strikes(feet, tt)
        duration = max(walk_end - walk_start, 1e-9)
        pos = tr["position"][during]
        heading = float(tr["yaw"][during][0]) if during.any() else 0.0
        along = (pos[:, 0] * math.cos(heading) + pos[:, 1] * math.sin(heading)) if len(pos) \
            else np.zeros(1)
        forward = float(along[-1] - along[0])
        times = sorted(s[0] for side in strikes for s in side)
        # a stride is what one foot advances from one strike to its next (a cycle)
        strides = [b[1] - a[1] for side in strikes for a, b in zip(side, side[1:])]
        steps = len(times)
        step_times = np.diff(times)
        return GaitMeasures(
            speed_mps=forward / duration,
            cadence_steps_min=60.0 / float(np.median(step_times)) if len(step_times) else 0.0,
            stride_m=float(np.median(strides)) if strides else 0.0,
            swing_height_m=float(np.median(heights)) if heights else 0.0,
            lean_deg=math.degrees(float(np.mean(tr["pitch"][during]))) if during.any() else 0.0,
            steps=steps,
        )

    def torque(self, walk_start: float, walk_end: float,
               joints: Sequence[str] | None = None) -> dict[str, dict[str, float]]:
        """Per actuator (``joints``: those to report, default all) over sim time
        ``walk_start`` .. ``walk_end``: ``limited_pct``, ``peak_nm``, ``rms_nm`` (see the
        module)."""
        t = self._rows[:self._n, 0]
        during = (t >= walk_start) & (t <= walk_end)
        if not during.any():
            during = np.zeros_like(during)
            during[-1] = True
        motor, limited = self._motor[:self._n][during], self._limited[:self._n][during]
        names = self.world.joint_names
        out = {}
        for i, name in enumerate(names):
            if joints is not None and name not in joints:
                continue
            out[name] = {"limited_pct": round(100.0 * float(limited[:, i].mean()), 2),
                         "peak_nm": round(float(np.abs(motor[:, i]).max()), 3),
                         "rms_nm": round(float(np.sqrt((motor[:, i] ** 2).mean())), 3)}
        return out

    def report(self, walk_start: float, walk_end: float, *, planned_m: float,
               clamped_frames: int, steady: tuple[float, float] | None = None,
               joints: Sequence[str] | None = None) -> SimReport:
        """The report of a walk from sim time ``walk_start`` to ``walk_end``; ``steady``: the
        sim times of its steady part (default the whole walk); ``joints``: the actuators
        servos drive (for the torque figures; default all)."""
        for key, value in (("walk_start", walk_start), ("walk_end", walk_end),
                           ("planned_m", planned_m)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value):
                raise UsageError(f"{value!r} is not a finite number", key=key)
        if walk_end < walk_start:
            raise UsageError(f"the walk ends ({walk_end:g} s) before it starts "
                             f"({walk_start:g} s)", key="walk_end")
        if isinstance(clamped_frames, bool) or not isinstance(clamped_frames, (int, np.integer)) \
                or clamped_frames < 0:
            raise UsageError(f"{clamped_frames!r} must be a whole number >= 0",
                             key="clamped_frames")
        tr = self.trace()
        t = tr["t"]
        fell = self.fell_at is not None and self.fell_at <= walk_end
        up_end = min(walk_end, self.fell_at) if fell else walk_end
        i0, i1 = _nearest(t, walk_start), _nearest(t, max(up_end, walk_start))
        heading = tr["yaw"][i0]
        d = tr["position"][i1, :2] - tr["position"][i0, :2]
        forward = float(d[0] * math.cos(heading) + d[1] * math.sin(heading))
        lateral = float(-d[0] * math.sin(heading) + d[1] * math.cos(heading))
        during = (t >= t[i0]) & (t <= t[_nearest(t, walk_end)])
        duration = walk_end - walk_start
        s0, s1 = steady if steady is not None else (walk_start, walk_end)
        gait = self.measures(max(s0, walk_start), min(s1, up_end))
        torque = self.torque(walk_start, up_end, joints)
        worst = max((v["limited_pct"] for v in torque.values()), default=0.0)
        upright = (t >= t[i0]) & (t <= t[i1])
        strikes, _ = _strikes(tr["feet"][upright], t[upright])
        at = sorted({i0, i1, *(_nearest(t, s[0]) for side in strikes for s in side)})
        c, s_ = math.cos(heading), math.sin(heading)
        rel = tr["position"][at, :2] - tr["position"][i0, :2]
        path = tuple((_r(dx * c + dy * s_), _r(-dx * s_ + dy * c)) for dx, dy in rel)
        return SimReport(
            fell=fell,
            fell_at_s=_r(self.fell_at - walk_start) if fell else None,
            upright_s=_r(min(max(up_end - walk_start, 0.0), duration)),
            duration_s=_r(duration),
            forward_m=_r(forward),
            lateral_m=_r(lateral),
            yaw_deg=_r(math.degrees(tr["yaw"][i1] - heading)),
            max_tilt_deg=_r(math.degrees(float(tr["tilt"][during].max()))),
            planned_m=_r(planned_m),
            clamped_frames=int(clamped_frames),
            speed_mps=_r(gait.speed_mps),
            cadence_spm=round(gait.cadence_steps_min, 1),
            stride_m=_r(gait.stride_m),
            swing_height_m=_r(gait.swing_height_m),
            lean_deg=round(gait.lean_deg, 2),
            torque_limited_pct=worst,
            torque=torque,
            heading_deg=_r(math.degrees(tr["yaw"][i1] - heading)),
            path=path,
        )


def _strikes(feet: np.ndarray, tt: np.ndarray
             ) -> tuple[list[list[tuple[float, float]]], list[float]]:
    """Per foot the (time, x) of each strike (a sole rising ``LIFT_M`` and coming down to
    ``CONTACT_M``), and each swing's highest lowest corner."""
    strikes: list[list[tuple[float, float]]] = [[], []]
    heights: list[float] = []
    for side in range(2):
        z = feet[:, side, 2]
        lifted, top = False, 0.0
        for k in range(len(z)):
            if not lifted and z[k] > LIFT_M:
                lifted, top = True, z[k]
            elif lifted:
                top = max(top, z[k])
                if z[k] <= CONTACT_M:
                    strikes[side].append((float(tt[k]), float(feet[k, side, 0])))
                    heights.append(float(top))
                    lifted = False
    return strikes, heights


def _side(value: float, shown: float) -> str:
    """left / right for a value that prints as nonzero at the precision ``shown``."""
    return "left" if value >= shown else "right" if value <= -shown else "none"


def _nearest(t: np.ndarray, x: float) -> int:
    i = int(np.searchsorted(t, x))
    if i >= len(t):
        return len(t) - 1
    if i > 0 and x - t[i - 1] <= t[i] - x:
        return i - 1
    return i


def _r(x: float) -> float:
    """Four decimals: 0.1 mm, 0.1 ms, 0.0001 deg (the trace is no finer than that)."""
    return round(float(x), 4) + 0.0  # + 0.0 turns -0.0 into 0.0


@dataclass(frozen=True)
class GaitMeasures:
    """A walk as the simulation saw it: ``speed_mps`` forward over the walking time;
    ``cadence_steps_min`` (median time between foot strikes); ``stride_m`` (advance per
    cycle, two steps: twice the distance over the steps taken); ``swing_height_m`` (median of
    each swing's highest lowest-sole-corner); ``lean_deg`` (mean forward pitch of the torso);
    ``steps`` (foot strikes seen)."""

    speed_mps: float
    cadence_steps_min: float
    stride_m: float
    swing_height_m: float
    lean_deg: float
    steps: int

    def line(self) -> str:
        """The walk as measured, in one line (what ``biped play --sim`` prints)."""
        if self.steps < 2:
            return (f"sim: measured: {self.speed_mps:.3f} m/s, {self.steps} step seen (a step: "
                    f"a foot rising {LIFT_M * 1000:g} mm and striking), torso lean "
                    f"{self.lean_deg:.1f} deg")
        return (f"sim: measured: {self.speed_mps:.3f} m/s, "
                f"{self.cadence_steps_min:.0f} steps/min, stride {self.stride_m * 1000:.0f} mm, "
                f"swing foot {self.swing_height_m * 1000:.0f} mm up, torso lean "
                f"{self.lean_deg:.1f} deg ({self.steps} steps)")


def _outcome(push: dict) -> str:
    return "up" if push["survived"] else "fell" if push["applied"] else "not reached"


@dataclass(frozen=True)
class SimReport:
    """One walk on the simulated robot (see the module's docstring for each field)."""

    fell: bool
    fell_at_s: float | None
    upright_s: float
    duration_s: float
    forward_m: float
    lateral_m: float
    yaw_deg: float
    max_tilt_deg: float
    planned_m: float
    clamped_frames: int
    speed_mps: float = 0.0
    cadence_spm: float = 0.0
    stride_m: float = 0.0
    swing_height_m: float = 0.0
    lean_deg: float = 0.0
    torque_limited_pct: float = 0.0
    torque: dict = field(default_factory=dict)
    heading_deg: float = 0.0
    path: tuple[tuple[float, float], ...] = ()
    #: each ``--push`` (t_s, fx_n, fy_n, duration_s, applied, survived: up until the next
    #: push, or the walk's end)
    pushes: list = field(default_factory=list)
    #: seconds into the walk the IMU told the fall (None: it told none)
    fall_detected_s: float | None = None

    def to_dict(self) -> dict:
        """Exactly :data:`REPORT_KEYS`, JSON-ready."""
        d = asdict(self)
        d["path"] = [list(p) for p in self.path]
        return {k: d[k] for k in REPORT_KEYS}

    @property
    def mean_speed_m_s(self) -> float:
        """Forward distance over the time it stayed up (0 when it never was)."""
        return self.forward_m / self.upright_s if self.upright_s > 0 else 0.0

    def lines(self) -> list[str]:
        """The summary printed at the end of a simulated walk."""
        if not self.fell:
            first = f"upright for the whole walk ({self.duration_s:.2f} s)"
        elif self.fell_at_s is not None and self.fell_at_s < 0:
            first = (f"fell {-self.fell_at_s:.2f} s before the walk began (during the ramp "
                     "to its first frame)")
        else:
            first = (f"fell at {self.fell_at_s:.2f} s of the {self.duration_s:.2f} s walk")
        planned = ""
        if self.planned_m > 0:
            planned = (f" of {self.planned_m:.3f} m planned "
                       f"({100.0 * self.forward_m / self.planned_m:.0f} %)")
        side = _side(self.lateral_m, 0.0005)
        turn = _side(self.yaw_deg, 0.05)
        return [
            f"sim: {first}",
            f"sim: forward {self.forward_m:+.3f} m{planned}",
            f"sim: sideways drift {self.lateral_m:+.3f} m ({side})",
            f"sim: turn {self.yaw_deg:+.1f} deg ({turn})",
            f"sim: largest torso tilt {self.max_tilt_deg:.1f} deg",
            f"sim: mean speed {self.mean_speed_m_s:.3f} m/s while upright; steady "
            f"{self.speed_mps:.3f} m/s (the start and the stop left out)",
        ] + ([self.torque_line()] if self.torque else []) + self.balance_lines()

    def balance_lines(self) -> list[str]:
        out = []
        if self.pushes:
            done = [p for p in self.pushes if p["applied"]]
            kept = sum(bool(p["survived"]) for p in done)
            each = ", ".join(f"{p['t_s']:g} s {p['fx_n']:+g},{p['fy_n']:+g} N "
                             f"{_outcome(p)}" for p in self.pushes)
            out.append(f"sim: pushes: stayed up after {kept} of {len(self.pushes)} ({each})")
        if self.fall_detected_s is not None:
            out.append(f"sim: the IMU told the fall at {self.fall_detected_s:.2f} s")
        return out

    def torque_line(self) -> str:
        """The servos' effort in one line: the joint longest at its drive's limit, and the
        highest RMS torque (what heats a motor on a long walk)."""
        limited = max(self.torque, key=lambda j: self.torque[j]["limited_pct"])
        hot = max(self.torque, key=lambda j: self.torque[j]["rms_nm"])
        return (f"sim: servos at their drive's limit at most {self.torque_limited_pct:.1f} % of "
                f"the walk ({limited}); highest RMS torque {self.torque[hot]['rms_nm']:.2f} N*m "
                f"({hot}, peak {self.torque[hot]['peak_nm']:.2f})")

    def write_json(self, path: str | Path, *, key: str = "--sim-report") -> Path:
        """Write :meth:`to_dict` to ``path`` whole or not at all; returns the path."""
        with atomic_open(path, "w", key=key) as fh:
            json.dump(self.to_dict(), fh, indent=2)
            fh.write("\n")
        return Path(path)
