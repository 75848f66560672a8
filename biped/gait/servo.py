"""Joint torques of a planned motion, and the position commands that make a compliant
position servo hold it.

A position servo with stiffness k (N*m/rad) ends where its torque k (u - q) balances the
load, so it sags by load / k.  With the load known from the mass model, the command
u = q + (tau + b q' + J_a q'') / k puts the joint where the plan wants it (tau: the rigid
bodies' torque; b: the servo's viscous damping; J_a: its reflected rotor inertia).

tau comes from the motion itself (Newton-Euler on every link's COM acceleration and rate
of angular momentum, from the same central differences as the ZMP) and the ground's
reaction: the whole weight and inertia force at the ZMP (with the moment about the
vertical there) in single support, split between the soles in double support by where the
ZMP lies sideways between the two single-support ZMP points (each sole's centre moved
``inset_m`` toward the other foot).  The planned ZMP is at one of those points when a foot
lifts or lands, so the load of a foot leaving or reaching the ground is zero at that
instant and the torques (and the commands) have no jump at a lift-off or a strike.

:meth:`ServoModel.from_body` takes the servo's parameters from the robot file (each
joint's position actuator kp and kv, its damping and armature).  Dry friction
(``frictionloss``) is left out: its sign flips with the speed, a step in the command that
the servo's own dead band absorbs better than a jump would.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from biped.gait.body import Body, Frames
from biped.gait.errors import ModelFileError
from biped.gait.lipm import GRAVITY
from biped.gait.zmp import half_step_momentum

__all__ = ["ServoModel", "joint_torques", "double_support_share"]


Gain = float | tuple[float, ...]


@dataclass(frozen=True)
class ServoModel:
    """A position servo: ``stiffness_nm_per_rad`` (P gain as torque per error),
    ``damping_nms_per_rad`` (torque per speed), ``armature_kgm2`` (reflected inertia);
    each one number for every joint or a tuple of one per joint (the body's joint order).
    ``drive_nm``: the most torque its drive gives (the position actuator's force range).
    biped's OP3 file: 21.1, 0.851 (the XM430-W350's back-EMF), 0.045 and 4.1."""

    stiffness_nm_per_rad: Gain
    damping_nms_per_rad: Gain = 0.0
    armature_kgm2: Gain = 0.0
    drive_nm: Gain = math.inf  # the largest torque the drive gives (the actuator's force range)

    @classmethod
    def from_body(cls, body: Body) -> "ServoModel":
        """Every joint's servo as the robot file gives it: its position actuator's kp (and
        kv, added to the joint's damping), the joint's damping and armature."""
        missing = [n for n in body.joint_names if n not in body.actuators]
        if missing:
            raise ModelFileError(f"no <position> actuator for joint(s) {', '.join(missing)}; "
                                 "the servo commands need each joint's kp", file=body.file)
        act = [body.actuators[n] for n in body.joint_names]
        return cls(stiffness_nm_per_rad=tuple(float(a.kp) for a in act),
                   damping_nms_per_rad=tuple(float(d + a.kv)
                                             for d, a in zip(body.damping, act)),
                   armature_kgm2=tuple(float(a) for a in body.armature),
                   drive_nm=tuple(math.inf if a.forcerange is None
                                  else float(min(-a.forcerange[0], a.forcerange[1]))
                                  for a in act))

    def command(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                tau: np.ndarray) -> np.ndarray:
        """Commands (radians) for angles q, speeds qd, accelerations qdd, torques tau."""
        k, b, j = (np.asarray(v, dtype=float) for v in (self.stiffness_nm_per_rad,
                                                         self.damping_nms_per_rad,
                                                         self.armature_kgm2))
        return q + (tau + b * qd + j * qdd) / k

    def duty(self, command_deg: np.ndarray, angles_deg: np.ndarray) -> np.ndarray:
        """The share of its drive each servo needs to follow ``angles_deg`` when sent
        ``command_deg`` (both (N, J), degrees): kp times the lead over the drive's limit.
        Beyond 1 (either sign) the servo cannot give what the plan needs and lags it; at
        speed the back-EMF (the damping) takes its share of the drive too, so this is the
        torque-speed line's test, not only the stall torque's."""
        k = np.asarray(self.stiffness_nm_per_rad, dtype=float)
        drive = np.asarray(self.drive_nm, dtype=float)
        return np.radians(command_deg - angles_deg) * k / drive


def _subtree_masks(body: Body) -> np.ndarray:
    """(J, L): link l is the joint's link or below it."""
    mask = np.zeros((body.n_joints, body.n_links), dtype=bool)
    for j, link in enumerate(body.joint_link):
        members = {int(link)}
        for i in range(int(link) + 1, body.n_links):  # depth-first: a subtree is contiguous
            if int(body.parent[i]) in members:
                members.add(i)
        mask[j, sorted(members)] = True
    return mask


def double_support_share(feet: np.ndarray, zmp: np.ndarray, inset_m: float | np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For frames with both soles down: the right sole's share of the load (N,), by where
    the ZMP lies sideways between the single-support points (each sole centre ``inset_m``
    toward the other), and those points (N, 2) [left], [right]."""
    inset = np.broadcast_to(np.asarray(inset_m, dtype=float), (len(feet),))
    a = feet[:, 0, :2].copy()
    b = feet[:, 1, :2].copy()
    a[:, 1] -= inset
    b[:, 1] += inset
    span = a[:, 1] - b[:, 1]
    lam = np.clip((a[:, 1] - zmp[:, 1]) / np.where(np.abs(span) > 1e-9, span, 1e-9), 0.0, 1.0)
    return lam, a, b


def joint_torques(body: Body, frames: tuple[Frames, Frames, Frames], h: float,
                  feet: np.ndarray, contact: np.ndarray, zmp: np.ndarray,
                  inset_m: float | np.ndarray = 0.0,
                  share_zmp: np.ndarray | None = None) -> np.ndarray:
    """(N, J) torques (N*m, about each joint's axis, on the link below it) for the motion
    sampled h apart (``frames`` at t-h, t, t+h), the soles at ``feet`` (N, 2, 3)
    [left, right] with ``contact`` (N, 2) and the ground reaction's centre at ``zmp``
    (N, 2); in double support the load is split as :func:`double_support_share` says for
    ``share_zmp`` (default ``zmp``; the planner gives its ZMP reference, which is exactly
    at a single-support point when a foot lifts or lands, where the multi-body ZMP is
    only within its tracking error)."""
    from biped.gait.rig import SIDES

    com = np.stack([body.link_com(f) for f in frames])
    c = com[1]
    acc = (com[0] - 2.0 * com[1] + com[2]) / (h * h)
    force = body.mass[None, :, None] * (acc + np.array([0.0, 0.0, GRAVITY]))  # (N, L, 3)
    ldot = (half_step_momentum(frames[1].rot, frames[2].rot, body.inertia_local, h)
            - half_step_momentum(frames[0].rot, frames[1].rot, body.inertia_local, h)) / h
    moment = np.cross(c, force) + ldot  # about the world origin
    mask = _subtree_masks(body).astype(float)
    sub_m = np.einsum("jl,nla->nja", mask, moment)
    sub_f = np.einsum("jl,nla->nja", mask, force)
    total = force.sum(axis=1)  # (N, 3): what the ground must give
    # split between the soles on the ground (single support: all on the one foot)
    n = len(c)
    share = np.zeros((n, 2))
    both = contact.all(axis=1)
    one = contact.any(axis=1) & ~both
    share[one] = contact[one].astype(float)
    inset = np.broadcast_to(np.asarray(inset_m, dtype=float), (n,))
    lam, a, b = double_support_share(feet[both], (zmp if share_zmp is None else share_zmp)[both],
                                     inset[both])
    share[both, 0], share[both, 1] = 1.0 - lam, lam
    # each sole's centre of pressure: its single-support point shifted with the ZMP's
    # offset from the line between the two, so that the two together act at the ZMP
    points = np.zeros((n, 2, 2))
    points[both, 0], points[both, 1] = a, b
    offset = np.zeros((n, 2))
    offset[both] = zmp[both] - (a + lam[:, None] * (b - a))
    # the ground's moment about the vertical at the ZMP (no horizontal part there by the
    # ZMP's definition), shared like the force
    p3 = np.column_stack([zmp, np.zeros(n)])
    free_z = (moment.sum(axis=1) - np.cross(p3, total))[:, 2]
    axes, anchors = body.joint_axes(frames[1])
    ext = np.zeros_like(sub_m)
    for k, side in enumerate(SIDES):
        foot_link = body.legs[side].sole.link
        holds = mask[:, foot_link] > 0  # joints whose subtree holds this foot
        cop = np.zeros((n, 3))
        cop[:, :2] = np.where(one[:, None], zmp, points[:, k] + offset)
        f = share[:, k:k + 1] * total
        m_k = np.cross(cop, f)
        m_k[:, 2] += share[:, k] * free_z
        ext[:, holds] += m_k[:, None, :]
        sub_f[:, holds] -= f[:, None, :]
    tau_vec = sub_m - ext - np.cross(anchors, sub_f)
    return np.einsum("nja,nja->nj", tau_vec, axes)
