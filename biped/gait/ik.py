"""Leg inverse kinematics: the sole's pose relative to the torso -> the leg's joint angles.

Generic: damped Newton steps on the body's own forward kinematics with the geometric
Jacobian, for all N frames at once (one batched 6x6 solve per step), so any 6-joint leg
whose sole pose is locally controllable works.  The knee's bend direction is chosen by the
start pose (``q0``; by default a crouch that bends the knee forward), the solution found is
the one connected to it.  Joint limits are not imposed; the planner reports excursions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from biped.gait.body import Body, LegChain
from biped.gait.rotation import rotation_vector

__all__ = ["LegIK", "IKResult", "crouch_angles"]


@dataclass(frozen=True)
class IKResult:
    """``q`` (N, 6) radians in the leg's joint order; ``position_error_m`` and
    ``rotation_error_rad`` (N,) the residual per frame; ``converged`` (N,) bool."""

    q: np.ndarray
    position_error_m: np.ndarray
    rotation_error_rad: np.ndarray
    converged: np.ndarray


def crouch_angles(body: Body, leg: LegChain, knee_rad: float) -> np.ndarray:
    """The leg's 6 angles for a symmetric crouch: the hip pitch flexed by knee/2, the knee
    bent by ``knee_rad`` (the foot goes back), the ankle pitch taking the rest so the sole
    keeps its zero-pose orientation.  Signs from the joint axes: a positive turn about
    world +y moves a point below the joint backward."""
    q = np.zeros(6)
    hip, knee, ankle = leg.pitch
    for k, turn in ((hip, -0.5 * knee_rad), (knee, knee_rad), (ankle, -0.5 * knee_rad)):
        q[k] = turn / np.sign(body.zero_axis(leg.joints[k])[1])
    return q


class LegIK:
    """IK of one leg of ``body``."""

    def __init__(self, body: Body, leg: LegChain, *, tol_m: float = 1e-10,
                 max_steps: int = 60):
        self.body = body
        self.leg = leg
        self.tol = tol_m
        self.max_steps = max_steps
        self.q_default = crouch_angles(body, leg, np.radians(60.0))
        joints_on = [l for l in leg.links if body.link_joint[l] >= 0]
        self._joint_slot = [leg.links.index(l) for l in joints_on]
        self._axis = body.axis_local[list(leg.joints)]
        self._anchor = body.anchor_local[list(leg.joints)]

    def sole(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Sole position (N,3) and axes (N,3,3) in the torso frame for leg angles q (N,6),
        with the joints' axes (N,6,3) and anchors (N,6,3)."""
        pos, rot = self.body.chain_forward(self.leg.links, q)
        s = self.leg.sole
        p = pos[:, -1] + rot[:, -1] @ s.frame_pos
        r = rot[:, -1] @ s.frame_rot
        lr = rot[:, self._joint_slot]
        axes = np.einsum("nkab,kb->nka", lr, self._axis)
        anchors = pos[:, self._joint_slot] + np.einsum("nkab,kb->nka", lr, self._anchor)
        return p, r, axes, anchors

    def solve(self, position: np.ndarray, rotation: np.ndarray,
              q0: np.ndarray | None = None) -> IKResult:
        """Leg angles that put the sole frame at ``position`` (N, 3) with axes ``rotation``
        (N, 3, 3), both in the torso frame.  ``q0``: (6,) or (N, 6) start (warm start)."""
        position = np.atleast_2d(position)
        n = len(position)
        rotation = np.broadcast_to(rotation, (n, 3, 3))
        q = np.array(np.broadcast_to(self.q_default if q0 is None else q0, (n, 6)), dtype=float)
        active = np.ones(n, dtype=bool)
        ep = np.zeros(n)
        er = np.zeros(n)
        for _ in range(self.max_steps):
            idx = np.nonzero(active)[0]
            if len(idx) == 0:
                break
            p, r, axes, anchors = self.sole(q[idx])
            e = np.concatenate([position[idx] - p,
                                rotation_vector(rotation[idx] @ np.swapaxes(r, -1, -2))], axis=1)
            ep[idx] = np.linalg.norm(e[:, :3], axis=1)
            er[idx] = np.linalg.norm(e[:, 3:], axis=1)
            done = (ep[idx] < self.tol) & (er[idx] < self.tol)
            active[idx[done]] = False
            keep = ~done
            if not keep.any():
                break
            idx, e, axes, anchors, p = idx[keep], e[keep], axes[keep], anchors[keep], p[keep]
            jp = np.cross(axes, p[:, None, :] - anchors)  # (n, 6, 3)
            jac = np.concatenate([jp, axes], axis=2).transpose(0, 2, 1)  # (n, 6 rows, 6 joints)
            jt = jac.transpose(0, 2, 1)
            lam = 1e-9 + 1e-3 * np.sum(e * e, axis=1)  # damping only while far away
            h = jt @ jac + lam[:, None, None] * np.eye(6)
            dq = np.linalg.solve(h, (jt @ e[:, :, None]))[:, :, 0]
            big = np.max(np.abs(dq), axis=1)
            dq *= np.minimum(1.0, 0.3 / np.maximum(big, 1e-12))[:, None]
            q[idx] += dq
        if active.any():  # the last step's residual
            idx = np.nonzero(active)[0]
            p, r, _, _ = self.sole(q[idx])
            ep[idx] = np.linalg.norm(position[idx] - p, axis=1)
            er[idx] = np.linalg.norm(rotation_vector(rotation[idx] @ np.swapaxes(r, -1, -2)),
                                     axis=1)
        ok = (ep < max(self.tol, 1e-9)) & (er < max(self.tol, 1e-9))
        return IKResult(q=q, position_error_m=ep, rotation_error_rad=er, converged=ok)
