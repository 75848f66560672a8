"""The capture step: a push the ankles cannot hold is caught by moving the next footstep.

    step = CaptureStep(track, gains)                   # a RobotWalk's track
    delta_deg, contact = step.frame(frames, i, capture_xy, tilt_deg)  # each frame, in order

The planned walk (the track) stays as it is; on top of it each foot and the body get a
horizontal *shift* in the track's floor frame:

- a foot on the ground keeps the shift of the footprint it stands on (it never slips); a
  swinging foot blends (minimum jerk) from its last footprint's shift to its next one's,
  which is the walk's shift at its lift-off: the later footsteps continue from where the
  last foot landed, not from where the plan meant it to land;
- when the capture point's deviation from the plan (``capture_xy``, from the IMU:
  :class:`~biped.play.balance.Balance`) leaves what the ankles hold while a foot swings,
  that foot's landing moves to where the deviation will be when it lands (the divergent
  component of motion grows by exp(omega t) beyond the ankles' hold, Pratt's capture point
  / Englsberger's DCM), bounded, and a foot never steps across the other one; the walk's
  shift becomes that landing's, so every later footprint follows it;
- and the foot lands sooner: the rest of its planned swing (its path, height and sole
  pitch) is walked faster (at most ``step_speedup`` times, within ``step_soonest_s`` if
  that allows), after which it stands on its footprint until the plan puts it down; its
  footprint moves back by the body's planned advance until the plan's strike, so that it
  lands where the plan has it relative to the body at the time it lands;
- while it swings, the swing leg is aimed from where the torso's tilt (beyond the plan's,
  about the stance sole) has carried its hip: a robot tipping over its stance foot lifts
  and pulls back a swing foot aimed from the upright torso;
- the body follows the support: its shift blends to the shift of each foot that lands
  (over ``step_body_s``), so it stands over the new footprints as the plan stands it over
  its own.

The legs are solved again for each sole's shifted place relative to the shifted torso
(:class:`~biped.gait.ik.LegIK`, warm-started from the planned angles); the change of angles is
what :meth:`CaptureStep.frame` returns (the servo map clamps it into the joints' limits and
slews: no jump).  With no push nothing is shifted and the legs are the plan's exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from biped.gait.footsteps import minimum_jerk
from biped.gait.ik import LegIK
from biped.gait.rig import SIDES
from biped.gait.rotation import rpy_matrix
from biped.imu.reading import GRAVITY

__all__ = ["CaptureStep"]

_SCAN_S = 0.005  # the grid the planned landing is found on
_SCAN_AHEAD_S = 2.0
_MAX_DELTA_DEG = 45.0  # beyond this change of a leg's joint the solve is not trusted
_REACH_M = 0.02  # ... nor a sole this far from its place


@dataclass
class _Swing:
    """One swing of a foot as walked: planned lift-off and strike, the shift it blends from
    (``a`` at ``t_a``) to ``b``; a capture step's own, faster, landing at ``t_c``."""

    t_lift: float
    t_land: float
    a: np.ndarray
    t_a: float
    b: np.ndarray
    captured: bool = False
    t_trig: float = 0.0
    t_c: float | None = None
    #: the walk's shift the swing started from (before its capture step)
    base: np.ndarray | None = None
    #: the planned footprint's y (m), once asked
    land_y: float | None = None
    #: the landing's move for landing sooner (m, x and y)
    early: np.ndarray | None = None

    def shift(self, t: float) -> np.ndarray:
        end = self.t_land if self.t_c is None else self.t_c
        s = 1.0 if end <= self.t_a else min(1.0, max(0.0, (t - self.t_a) / (end - self.t_a)))
        return self.a + (self.b - self.a) * float(minimum_jerk(np.array(s)))

    def warped(self, t: float) -> float:
        """The planned swing's time whose place the foot takes at ``t`` (the capture step
        walks the rest of the swing faster; then it stands at the planned footprint)."""
        if self.t_c is None or t <= self.t_trig:
            return t
        k = (self.t_land - self.t_trig) / max(1e-6, self.t_c - self.t_trig)
        return min(self.t_land, self.t_trig + (t - self.t_trig) * k)


class CaptureStep:
    """Footstep shifts and the legs solved for them, over one walk of ``track``."""

    def __init__(self, track, gains) -> None:
        self.track = track
        self.gains = gains
        body = track.body
        self._ik = [LegIK(body, body.legs[s]) for s in SIDES]
        self._cols = [np.array(body.legs[s].joints, dtype=np.intp) for s in SIDES]
        self.omega = math.sqrt(GRAVITY / gains.com_height_m)
        self._reset()

    def _reset(self) -> None:
        """Nothing shifted, no swing known: the start of a walk."""
        #: each foot's shift now (left, right; x, y in the track's floor frame, m)
        self.shift = np.zeros((2, 2))
        #: the walk's shift: where the next footprint lands relative to the plan's
        self.walk_shift = np.zeros(2)
        self.body_shift = np.zeros(2)
        self._body = (0.0, np.zeros(2), np.zeros(2), 0.0)  # blend: t0, from, to, duration
        self._swing: list[_Swing | None] = [None, None]
        self._down = np.ones(2, dtype=bool)
        self._t: float | None = None
        self._last = np.zeros(len(self.track.joint_names))
        #: the capture steps taken: (time, foot, x, y: the landing moved toward the capture
        #: point, beside its move for landing sooner)
        self.steps: list[tuple[float, int, float, float]] = []

    # ------------------------------------------------------------------ the plan

    def _landing(self, t: float, foot: int) -> float:
        """The planned strike of ``foot``'s swing in progress at ``t``."""
        ts = t + np.arange(1, int(_SCAN_AHEAD_S / _SCAN_S)) * _SCAN_S
        # the straight walk's contacts: a turn moves the footprints, not when they land,
        # and the straight frames are read off tables where the turned ones solve the legs
        # (a steered scan cost a frame's budget at every lift-off)
        sample = getattr(self.track, "sample_straight", self.track.sample)
        con = sample(ts).contact[:, foot]
        k = int(np.argmax(con))
        return float(ts[k]) if con[k] else float(ts[-1])


    # ------------------------------------------------------------------ a frame

    def frame(self, fr, i: int, capture_xy, tilt_deg=(0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
        """Frame ``i`` of ``fr`` (TrackFrames, the frames in time order from call to call),
        ``capture_xy`` the capture point's deviation (torso's x forward, y left, m) and
        ``tilt_deg`` the torso's roll and pitch beyond the plan's: the change (J,) degrees of
        the track's joints and each foot's contact as walked (a capture step's foot stands
        before the plan puts it down)."""
        t = float(fr.time_s[i])
        if self._t is not None and t < self._t - 1e-9:
            self._reset()  # sampled from the start again: another walk
        dt = 0.0 if self._t is None else t - self._t
        self._t = t
        planned = np.asarray(fr.contact[i], dtype=bool)
        yaw = 0.0 if fr.heading_deg is None else math.radians(float(fr.heading_deg[i]))
        c, s = math.cos(yaw), math.sin(yaw)
        cp = np.array([[c, -s], [s, c]]) @ np.asarray(capture_xy, dtype=float)
        for foot in range(2):
            if self._down[foot] and not planned[foot]:  # a lift-off: the walk's shift is its
                self._swing[foot] = _Swing(t - dt, self._landing(t, foot), self.shift[foot].copy(),
                                           t, self.walk_shift.copy())
            sw = self._swing[foot]
            if sw is not None and not planned[foot]:
                self._capture(foot, sw, t, dt, cp, fr, i)
            if sw is not None:
                self.shift[foot] = sw.shift(t)
                if planned[foot] or (sw.t_c is not None and t >= sw.t_c):
                    self._body_to(t, sw.b)  # landed: the body moves onto it
                if planned[foot]:
                    self.shift[foot] = sw.b
                    self._swing[foot] = None
        self._down = planned
        self._body_now(t)
        contact = planned.copy()
        for foot, sw in enumerate(self._swing):
            if sw is not None and sw.t_c is not None and t >= sw.t_c:
                contact[foot] = True
        return self._legs(fr, i, t, np.radians(np.asarray(tilt_deg, dtype=float)), yaw), contact

    def _capture(self, foot: int, sw: _Swing, t: float, dt: float, cp: np.ndarray, fr,
                 i: int) -> None:
        """Move the swinging ``foot``'s landing toward where the capture point will be."""
        g = self.gains
        if g.step_gain <= 0:
            return
        hold = np.asarray(g.step_hold_m, dtype=float)
        beyond = np.abs(cp) > hold
        if not sw.captured:
            if not np.any(np.abs(cp) > np.asarray(g.step_from_m)) \
                    or sw.t_land - t < g.step_latest_s:
                return
            sw.captured, sw.t_trig = True, t
            soonest = max(g.step_soonest_s, (sw.t_land - t) / g.step_speedup)
            sw.early = np.zeros(2)
            if sw.t_land - t > soonest + 1e-9:
                sw.t_c = t + soonest
                # landing before the plan does, the foot lands where the plan has it relative
                # to the body then: back by the body's planned advance until the strike
                x = self.track.sample(np.array([sw.t_c, sw.t_land])).torso_pos[:, 0]
                sw.early[0] = float(x[0] - x[1])
            sw.a, sw.t_a = sw.shift(t), t
            self.steps.append((t, foot, 0.0, 0.0))
        end = sw.t_land if sw.t_c is None else sw.t_c
        left = end - t
        if left <= 0.0 or (t - sw.t_trig) > g.step_retarget * (end - sw.t_trig):
            return
        # the deviation where the foot lands: beyond the ankles' hold it grows by exp(w t)
        h = np.clip(cp, -hold, hold)
        dev = np.where(beyond, h + (cp - h) * math.exp(self.omega * left), 0.0)
        want = np.clip(g.step_gain * dev, -np.asarray(g.step_max_m), np.asarray(g.step_max_m))
        if sw.base is None:
            sw.base = sw.b.copy()
        want = sw.base + sw.early + want
        want[1] = self._not_across(foot, want[1], fr, i)
        rate = g.step_rate_m_s * max(dt, 1e-3)
        sw.b = sw.b + np.clip(want - sw.b, -rate, rate)
        self.walk_shift = sw.b.copy()
        self.steps[-1] = (sw.t_trig, foot, *(sw.b - sw.base - sw.early))

    def _not_across(self, foot: int, y: float, fr, i: int) -> float:
        """The swinging foot's landing shift across, kept ``step_gap_m`` from the other sole
        (outward from it: a foot never steps across)."""
        other = 1 - foot
        out = 1.0 if foot == 0 else -1.0  # the left foot's outward is +y
        sw = self._swing[foot]
        if sw.land_y is None:  # where the plan puts this foot down, across
            sw.land_y = float(self.track.sample(np.array([sw.t_land])).foot_pos[0, foot, 1])
        other_y = float(fr.foot_pos[i, other, 1]) + self.shift[other, 1]
        least = out * (other_y + out * self.gains.step_gap_m - sw.land_y)
        return out * max(out * y, least)

    def _body_to(self, t: float, target: np.ndarray) -> None:
        if np.allclose(self._body[2], target):
            return
        self._body = (t, self.body_shift.copy(), np.array(target, dtype=float),
                      self.gains.step_body_s)

    def _body_now(self, t: float) -> None:
        t0, a, b, d = self._body
        s = 1.0 if d <= 0 else min(1.0, max(0.0, (t - t0) / d))
        self.body_shift = a + (b - a) * float(minimum_jerk(np.array(s)))

    # ------------------------------------------------------------------ the legs

    def _tilted(self, k: int, t: float, tilt: np.ndarray, yaw: float, fr, i: int,
                rot: np.ndarray, torso: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The torso's axes and place as tilted by ``tilt`` about the other foot's sole
        while ``k`` takes a capture step (the body falling over its stance foot carries the
        swing hip with it: the swing leg is aimed from where the hip is), fading out over
        ``step_body_s`` after the landing."""
        sw = self._swing[k]
        if sw is None or not sw.captured:
            return rot, torso
        end = sw.t_land if sw.t_c is None else sw.t_c
        fade = self.gains.step_tilt * (
            1.0 - min(1.0, max(0.0, (t - end) / max(1e-6, self.gains.step_body_s))))
        if fade <= 0.0:
            return rot, torso
        z = np.zeros(1)
        rz = rpy_matrix(z, z, np.array([yaw]))[0]
        err = rz @ rpy_matrix(np.array([fade * tilt[0]]), np.array([fade * tilt[1]]), z)[0] @ rz.T
        other = 1 - k
        pivot = fr.foot_pos[i, other] + np.array([*self.shift[other], 0.0])
        return err @ rot, pivot + err @ (torso - pivot)

    def _legs(self, fr, i: int, t: float, tilt: np.ndarray, yaw: float) -> np.ndarray:
        out = np.zeros(len(fr.joint_names))
        r = np.radians(fr.torso_rpy_deg[i])
        rot0 = rpy_matrix(r[None, 0], r[None, 1], r[None, 2])[0]
        torso0 = fr.torso_pos[i] + np.array([*self.body_shift, 0.0])
        for k, ik in enumerate(self._ik):
            rot, torso = self._tilted(k, t, tilt, yaw, fr, i, rot0, torso0)
            sw = self._swing[k]
            warped = sw is not None and sw.t_c is not None
            off = self.shift[k] - self.body_shift
            if not warped and rot is rot0 and not np.any(np.abs(off) > 1e-9):
                continue
            cols = self._cols[k]
            q = np.radians(fr.angles_deg[i, cols])
            if warped:  # the sole where the faster swing has it, in the floor frame
                fw = self.track.sample(np.array([sw.warped(t)]))
                rw = np.radians(fw.torso_rpy_deg[0])
                rot_w = rpy_matrix(rw[None, 0], rw[None, 1], rw[None, 2])[0]
                p, rr, _, _ = ik.sole(np.radians(fw.angles_deg[:1, cols]))
                sole = fw.torso_pos[0] + rot_w @ p[0]
                sole_rot = rot_w @ rr[0]
            else:
                p, rr, _, _ = ik.sole(q[None])
                sole = fr.torso_pos[i] + rot0 @ p[0]
                sole_rot = rot0 @ rr[0]
            sole = sole + np.array([*self.shift[k], 0.0])
            rel = rot.T @ (sole - torso)
            res = ik.solve(rel[None], (rot.T @ sole_rot)[None], q0=q[None])
            d = np.degrees(res.q[0] - q)
            # out of reach the solve stretches the leg as far as it goes toward the sole
            if res.position_error_m[0] < _REACH_M and np.all(np.abs(d) <= _MAX_DELTA_DEG):
                out[cols] = d
            else:  # out of reach: the last change that was reached
                out[cols] = self._last[cols]
        self._last = out
        return out
