"""Sources of a gait's inputs over time (soles, planned COM, ZMP reference, upper body
and torso orientation), and the evaluation of frames from them.

A source is any object with ``inputs(t) -> Inputs``; the periodic cycle, a start, a stop
and a whole walk (start, cycles, stop) are sources.  :func:`evaluate` poses the body for a
source (the same function at any times: sampling rates only pick points on the curves)
and computes the multi-body ZMP from central differences ``FD_STEP_S`` apart.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from biped.gait.body import Frames
from biped.gait.footsteps import FootTrack, ZmpKnots
from biped.gait.frames import GaitFrames
from biped.gait.lipm import Lipm
from biped.gait.rig import SIDES, Pose, Rig
from biped.gait.rotation import matrix_rpy
from biped.gait.servo import ServoModel, joint_torques
from biped.gait.support import support_margins
from biped.gait.zmp import multibody_zmp

__all__ = ["Inputs", "INPUT_FIELDS", "merge_inputs", "Source", "PeriodicSource", "evaluate",
           "support_margin", "tracks_at", "pose", "trio", "mb_zmp", "FD_STEP_S"]

FD_STEP_S = 0.004


@dataclass(frozen=True)
class Inputs:
    """Per time: soles (N, 2, 3) [left, right], their pitch (N, 2) radians (toe down),
    contact (N, 2), planned COM (N, 2), ZMP reference (N, 2), oscillation phase (N,), the
    upper body (N, J) radians (leg columns ignored), the torso's roll, pitch, yaw (N, 3)
    radians, and the single-support ZMP's inset (N,) metres (for the load split)."""

    feet: np.ndarray
    foot_pitch: np.ndarray
    contact: np.ndarray
    com_xy: np.ndarray
    zmp_ref: np.ndarray
    phase: np.ndarray
    upper: np.ndarray
    torso_rpy: np.ndarray
    inset_m: np.ndarray

    def take(self, index: np.ndarray | slice) -> "Inputs":
        return Inputs(**{k: getattr(self, k)[index] for k in INPUT_FIELDS})


INPUT_FIELDS: tuple[str, ...] = tuple(Inputs.__dataclass_fields__)


def merge_inputs(n: int, parts: list[tuple[np.ndarray, Inputs]]) -> Inputs:
    """Inputs of ``n`` frames from parts, each (mask, its inputs in the mask's order)."""
    out: dict[str, np.ndarray] = {}
    for mask, inp in parts:
        for k in INPUT_FIELDS:
            v = getattr(inp, k)
            if k not in out:
                out[k] = np.empty((n,) + v.shape[1:], dtype=v.dtype)
            out[k][mask] = v
    return Inputs(**out)


class Source(Protocol):
    def inputs(self, t: np.ndarray) -> Inputs: ...


def tracks_at(tracks: tuple[FootTrack, FootTrack], t: np.ndarray, rig: Rig
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Soles, their pitch and contact of ``tracks`` at ``t``; a swing without its own
    height or pitch takes the rig's parameters'."""
    p = rig.params
    feet = np.empty((len(t), 2, 3))
    pitch = np.empty((len(t), 2))
    contact = np.empty((len(t), 2), dtype=bool)
    for k, tr in enumerate(tracks):
        poly = rig.body.legs[tr.side].sole.polygon
        feet[:, k], pitch[:, k], contact[:, k] = tr.at(
            t, p.step_height_m, p.swing_shape, np.radians(p.swing_pitch_deg),
            toe_m=float(poly[:, 0].max()), heel_m=float(-poly[:, 0].min()), ramp=p.swing_ramp)
    return feet, pitch, contact


@dataclass(frozen=True)
class PeriodicSource:
    """The periodic walk: one cycle [0, T) in cycle-0 coordinates, advanced by the stride
    per cycle.  ``lipm`` spans [0, T]."""

    rig: Rig
    period_s: float
    stride_m: float
    double_support: float
    tracks: tuple[FootTrack, FootTrack]
    ref: ZmpKnots
    lipm: Lipm

    def split(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Cycle number and time within the cycle, t = cycle * T + local."""
        t = np.asarray(t, dtype=float)
        cycle = np.floor(t / self.period_s)
        local = t - cycle * self.period_s
        wrap = local >= self.period_s
        cycle[wrap] += 1
        local[wrap] -= self.period_s
        return cycle, np.maximum(local, 0.0)

    def inputs(self, t: np.ndarray) -> Inputs:
        cycle, local = self.split(t)
        shift = cycle * self.stride_m
        feet, pitch, contact = tracks_at(self.tracks, local, self.rig)
        feet[:, :, 0] += shift[:, None]
        com = self.lipm.com(local)[0]
        com[:, 0] += shift
        zmp = self.ref.at(local)
        zmp[:, 0] += shift
        phase = local / self.period_s
        upper, rpy = self.rig.posture.at(phase, np.ones(len(local)))
        return Inputs(feet=feet, foot_pitch=pitch, contact=contact, com_xy=com, zmp_ref=zmp,
                      phase=phase, upper=upper, torso_rpy=rpy,
                      inset_m=np.full(len(local), self.rig.params.zmp_inset_m))


def support_margin(rig: Rig, feet: np.ndarray, contact: np.ndarray, points: np.ndarray
                   ) -> tuple[tuple[np.ndarray, ...], np.ndarray]:
    """The support polygon of each frame and the signed distance of ``points`` (N, 2)
    inside it (-inf with no foot down): :func:`biped.gait.support.support_margins` of the
    rig's soles."""
    polys, margin = support_margins(tuple(rig.body.legs[s].sole.polygon for s in SIDES),
                                    feet, contact, points)
    return tuple(polys), margin


def pose(rig: Rig, source: Source, t: np.ndarray, warm: Pose | None = None
         ) -> tuple[Inputs, Pose]:
    inp = source.inputs(t)
    return inp, rig.solve(inp.feet, inp.com_xy, inp.upper, inp.torso_rpy, inp.foot_pitch,
                          warm)


def _split(ps: Pose, n: int, k: int) -> Pose:
    sl = slice(k * n, (k + 1) * n)
    return Pose(q=ps.q[sl], torso_pos=ps.torso_pos[sl], torso_rot=ps.torso_rot[sl],
                frames=Frames(pos=ps.frames.pos[sl], rot=ps.frames.rot[sl]), com=ps.com[sl])


def trio(rig: Rig, source: Source, t: np.ndarray, warm: Pose | None = None
         ) -> tuple[Inputs, Pose, Pose, Pose, Pose]:
    """Poses at t - h, t, t + h (h = FD_STEP_S), solved as one batch (returned too, to
    warm-start the next call at the same times); the inputs at t."""
    h = FD_STEP_S
    n = len(t)
    inp_all, ps = pose(rig, source, np.concatenate([t - h, t, t + h]), warm)
    inp = inp_all.take(slice(n, 2 * n))
    return inp, _split(ps, n, 0), _split(ps, n, 1), _split(ps, n, 2), ps


def mb_zmp(rig: Rig, source: Source, t: np.ndarray, warm: Pose | None = None
           ) -> tuple[np.ndarray, Pose]:
    """The multi-body ZMP (N, 2) of the source's joint trajectory at times ``t``, and the
    batch of poses (for ``warm`` in the next call at the same times)."""
    _, lo, mid, hi, batch = trio(rig, source, np.asarray(t, dtype=float), warm)
    return multibody_zmp(rig.body, (lo.frames, mid.frames, hi.frames), FD_STEP_S), batch


def evaluate(rig: Rig, source: Source, times: np.ndarray, *, with_zmp: bool = True,
             servo: ServoModel | None = None) -> GaitFrames:
    """Frames of ``source`` at ``times`` (any times, any rate).  ``servo``: also the joint
    torques and the commands that make such a servo hold the plan (needs the ZMP)."""
    t = np.atleast_1d(np.asarray(times, dtype=float))
    torque = command = None
    if with_zmp or servo is not None:
        h = FD_STEP_S
        inp, lo, ps, hi, _ = trio(rig, source, t)
        frames3 = (lo.frames, ps.frames, hi.frames)
        zmp = multibody_zmp(rig.body, frames3, h)
        if servo is not None:
            torque = joint_torques(rig.body, frames3, h, inp.feet, inp.contact, zmp,
                                   inp.inset_m, inp.zmp_ref)
            qd = (hi.q - lo.q) / (2 * h)
            qdd = (hi.q - 2 * ps.q + lo.q) / (h * h)
            command = np.degrees(servo.command(ps.q, qd, qdd, torque))
    else:
        inp, ps = pose(rig, source, t)
        zmp = np.full((len(t), 2), np.nan)
    support, margin = support_margin(rig, inp.feet, inp.contact,
                                     inp.zmp_ref if np.isnan(zmp).any() else zmp)
    com_plan = np.column_stack([inp.com_xy, np.full(len(t), rig.com_height_m)])
    return GaitFrames(time_s=t, phase=inp.phase % 1.0, joint_names=rig.body.joint_names,
                      angles_deg=np.degrees(ps.q), torso_pos=ps.torso_pos,
                      torso_rpy_deg=np.degrees(matrix_rpy(ps.torso_rot)), com_plan=com_plan,
                      com=ps.com, zmp_plan=inp.zmp_ref, zmp=zmp, foot_pos=inp.feet,
                      foot_pitch_deg=np.degrees(inp.foot_pitch),
                      contact=inp.contact, support=support, zmp_margin_m=margin,
                      torque_nm=torque, command_deg=command)
