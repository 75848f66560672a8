"""The body posed for walking: given where the soles are and where the centre of mass must
be, the torso's place and every joint angle.

- Upper body (arms, head) and the torso's orientation come from the parameters
  (:class:`Posture`: an oscillation phase and an envelope 0..1 that scales every swing,
  for starting and stopping; arm and head joints may follow given curves of the phase).
- The torso's height is fixed (the crouch); its horizontal place is iterated so that the
  whole-body centre of mass (every link, the swing leg and the arms included) is where the
  plan wants it: move the torso by the COM error times the inverse of the COM's measured
  sensitivity to the torso, solve both legs again, until the error is below 1e-10 m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from biped.gait.body import Body, Frames, Side
from biped.gait.errors import GaitPlanError
from biped.gait.ik import LegIK, crouch_angles
from biped.gait.params import GaitParams
from biped.gait.rotation import rpy_matrix

__all__ = ["Rig", "Pose", "Posture", "SIDES"]

SIDES: tuple[Side, Side] = (Side.LEFT, Side.RIGHT)  # the order of every per-foot array
_TOL_M = 1e-10


@dataclass(frozen=True)
class Pose:
    """N solved poses: ``q`` (N, J) radians, torso position (N, 3) and axes (N, 3, 3),
    every link's frame, the whole-body COM (N, 3)."""

    q: np.ndarray
    torso_pos: np.ndarray
    torso_rot: np.ndarray
    frames: Frames
    com: np.ndarray


class Posture:
    """The upper body (arm and head joints) and the torso's orientation of a parameter set
    at a phase of the cycle, every swing scaled by an envelope 0..1 (0: standing)."""

    def __init__(self, body: Body, params: GaitParams):
        self.body = body
        self.params = params
        self.double_support = params.double_support
        cur = params.upper
        if cur is not None:
            unknown = [n for n in cur.joints if n not in body.joint_index]
            legs = {j for leg in body.legs.values() for j in leg.joints}
            ours = [n for n in cur.joints if n in body.joint_index
                    and body.joint_index[n] in legs]
            if unknown or ours:
                what = (f"no joint {unknown[0]!r} in {body.file}" if unknown else
                        f"{ours[0]!r} is a leg joint: the balance sets the legs")
                raise GaitPlanError(what, key="upper")
        self._curve_idx = [] if cur is None else [body.joint_index[n] for n in cur.joints]

    def upper_body(self, phase: np.ndarray, envelope: np.ndarray) -> np.ndarray:
        """(N, J) radians: arm and head joints from the parameters (or their curves), the
        rest 0."""
        p = self.params
        body = self.body
        n = len(phase)
        q = np.zeros((n, body.n_joints))
        swing = np.radians(p.arm_swing_deg) * envelope * np.cos(2.0 * np.pi * phase)
        for side, arm in body.arms.items():
            js = arm.joints
            if arm.pitch is not None:
                j = js[arm.pitch]
                # forward for the hand hanging below the joint: a turn about -y; the left
                # hand is forward when the right foot strikes (phase 0)
                forward = np.radians(p.arm_pitch_deg) + side.sign * swing
                q[:, j] = -forward * np.sign(body.zero_axis(j)[1])
            if arm.roll is not None:
                j = js[arm.roll]
                # from the T pose (arm along side.sign * y) down to abduction a: a turn of
                # -side * (90 - a) about +x
                turn = -side.sign * np.radians(90.0 - p.arm_abduction_deg)
                q[:, j] = turn * np.sign(body.zero_axis(j)[0])
            if arm.elbow is not None:
                j = js[arm.elbow]
                a = body.zero_axis(j)
                k = int(np.argmax(np.abs(a)))
                q[:, j] = -side.sign * np.radians(p.elbow_deg) * np.sign(a[k])
        head = body.head
        if head is not None:
            if head.pan is not None:
                j = head.joints[head.pan]
                q[:, j] = np.radians(p.head_pan_deg) * np.sign(body.zero_axis(j)[2])
            if head.tilt is not None:
                j = head.joints[head.tilt]
                q[:, j] = np.radians(p.head_tilt_deg) * np.sign(body.zero_axis(j)[1])
        if p.upper is not None:
            mean = p.upper.mean_deg
            q[:, self._curve_idx] = np.radians(
                mean + np.asarray(envelope, dtype=float).reshape(-1, 1)
                * (p.upper.at(np.asarray(phase) % 1.0) - mean))
        return q

    def torso_rpy(self, phase: np.ndarray, envelope: np.ndarray) -> np.ndarray:
        """(N, 3) torso roll, pitch, yaw (radians): pitch held, list and turn oscillating
        with the cycle.  The list is deepest at mid single support (the swing side
        drops), the turn largest at each strike (the leading leg's hip forward)."""
        p = self.params
        mid = 0.25 + self.double_support / 4.0  # middle of the right single support
        roll = -np.radians(p.torso_roll_deg) * envelope * np.sin(2 * np.pi * (phase - mid + 0.25))
        yaw = np.radians(p.torso_yaw_deg) * envelope * np.cos(2 * np.pi * phase)
        pitch = np.full(len(phase), np.radians(p.torso_pitch_deg))
        return np.stack([roll, pitch, yaw], axis=1)

    def at(self, phase: np.ndarray, envelope: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(upper (N, J), torso rpy (N, 3)), radians."""
        phase = np.asarray(phase, dtype=float)
        env = np.broadcast_to(np.asarray(envelope, dtype=float), phase.shape)
        return self.upper_body(phase, env), self.torso_rpy(phase, env)


class Rig:
    """The body with the parameters' fixed choices (height, spacing, upper body)."""

    def __init__(self, body: Body, params: GaitParams):
        self.body = body
        self.params = params
        self.posture = Posture(body, params)
        self.ik = {s: LegIK(body, body.legs[s]) for s in SIDES}
        zero = body.forward(np.zeros((1, body.n_joints)))
        soles = {s: body.sole_pose(zero, body.legs[s].sole)[0][0] for s in SIDES}
        self.straight_height_m = float(-np.mean([soles[s][2] for s in SIDES]))
        self.torso_height_m = self.straight_height_m - params.crouch_m
        natural = float(soles[Side.LEFT][1] - soles[Side.RIGHT][1])
        self.foot_spacing_m = natural if params.foot_spacing_m is None else params.foot_spacing_m
        # the sole centres' mean place under the torso in the zero pose (x, y)
        self.sole_mid_xy = np.mean([soles[s][:2] for s in SIDES], axis=0)
        self._q_leg0 = {s: crouch_angles(body, body.legs[s], np.radians(60.0)) for s in SIDES}
        self.nominal = self._nominal()
        self.com_height_m = float(self.nominal.com[0, 2])
        self._gain = self._sensitivity()

    # ------------------------------------------------------------------ the solve

    def _legs(self, torso_pos: np.ndarray, torso_rot: np.ndarray, feet: np.ndarray,
              q_warm: dict[Side, np.ndarray], foot_rot: np.ndarray | None = None
              ) -> dict[Side, np.ndarray]:
        rt = np.swapaxes(torso_rot, -1, -2)
        out = {}
        for k, s in enumerate(SIDES):
            rel = np.einsum("nab,nb->na", rt, feet[:, k] - torso_pos)
            res = self.ik[s].solve(rel, rt if foot_rot is None else rt @ foot_rot[:, k],
                                   q0=q_warm[s])
            if not res.converged.all():
                i = int(np.argmax(res.position_error_m))
                raise GaitPlanError(f"the {s.name.lower()} sole is out of the leg's reach "
                                    f"({res.position_error_m[i] * 1000:.2f} mm short); "
                                    "lower the crouch or shorten the stride",
                                    key="crouch_m")
            out[s] = res.q
        return out

    def solve(self, feet: np.ndarray, com_xy: np.ndarray, upper: np.ndarray,
              torso_rpy: np.ndarray, foot_pitch: np.ndarray | None = None,
              warm: Pose | None = None) -> Pose:
        """Poses with the soles' centres at ``feet`` (N, 2, 3) [left, right] (facing +x,
        pitched toe down by ``foot_pitch`` (N, 2) radians, default level), the upper body
        at ``upper`` (N, J) radians (its leg columns are ignored), the torso turned by
        ``torso_rpy`` (N, 3) and the whole-body COM at ``com_xy`` (N, 2).  ``warm``: a
        solution for nearly the same inputs (the previous pass of the planner) to start
        from."""
        n = len(feet)
        foot_rot = None
        if foot_pitch is not None and np.any(foot_pitch):
            zero = np.zeros_like(foot_pitch)
            foot_rot = rpy_matrix(zero, foot_pitch, zero)
        q = np.array(upper, dtype=float)
        rot = rpy_matrix(torso_rpy[:, 0], torso_rpy[:, 1], torso_rpy[:, 2])
        torso = np.zeros((n, 3))
        torso[:, 2] = self.torso_height_m
        leg_joints = {s: list(self.body.legs[s].joints) for s in SIDES}
        if warm is not None:
            torso[:, :2] = warm.torso_pos[:, :2] + (com_xy - warm.com[:, :2]) @ self._gain.T
            legs = {s: warm.q[:, leg_joints[s]] for s in SIDES}
        else:
            torso[:, :2] = com_xy - (self.nominal.com[0, :2] - self.nominal.torso_pos[0, :2])
            legs = {s: np.broadcast_to(self._q_leg0[s], (n, 6)).copy() for s in SIDES}
        pos = np.empty((n, self.body.n_links, 3))
        lrot = np.empty((n, self.body.n_links, 3, 3))
        com = np.empty((n, 3))
        idx = np.arange(n)  # frames still iterating
        for _ in range(60):
            fr = foot_rot[idx] if foot_rot is not None else None
            sub = self._legs(torso[idx], rot[idx], feet[idx], {s: legs[s][idx] for s in SIDES},
                             fr)
            for s in SIDES:
                legs[s][idx] = sub[s]
                q[np.ix_(idx, leg_joints[s])] = sub[s]
            frames = self.body.forward(q[idx], torso[idx], rot[idx])
            pos[idx], lrot[idx] = frames.pos, frames.rot
            com[idx] = self.body.com(frames)
            err = com_xy[idx] - com[idx, :2]
            done = np.max(np.abs(err), axis=1) < _TOL_M
            torso[idx[~done], :2] += err[~done] @ self._gain.T
            idx = idx[~done]
            if len(idx) == 0:
                break
        else:
            raise GaitPlanError("the torso cannot be placed under the planned centre of mass "
                                f"({np.max(np.abs(err)) * 1000:.3f} mm off)", key="crouch_m")
        return Pose(q=q, torso_pos=torso, torso_rot=rot, frames=Frames(pos=pos, rot=lrot),
                    com=com)

    # ------------------------------------------------------------------ set-up

    def _nominal(self) -> Pose:
        """Standing on both feet at the nominal spacing, torso at the origin (x, y)."""
        feet = np.zeros((1, 2, 3))
        feet[0, :, :2] = self.sole_mid_xy
        feet[0, 0, 1] += self.foot_spacing_m / 2
        feet[0, 1, 1] -= self.foot_spacing_m / 2
        q, rpy = self.posture.at(np.zeros(1), np.zeros(1))
        rot = rpy_matrix(rpy[:, 0], rpy[:, 1], rpy[:, 2])
        torso = np.array([[0.0, 0.0, self.torso_height_m]])
        legs = self._legs(torso, rot, feet, self._q_leg0)
        for s in SIDES:
            q[:, list(self.body.legs[s].joints)] = legs[s]
            self._q_leg0[s] = legs[s][0]
        frames = self.body.forward(q, torso, rot)
        return Pose(q=q, torso_pos=torso, torso_rot=rot, frames=frames,
                    com=self.body.com(frames))

    def _sensitivity(self) -> np.ndarray:
        """Inverse of d(COM xy)/d(torso xy) at the nominal pose, feet fixed."""
        d = 1e-4
        base = self.nominal.com[0, :2]
        feet = np.zeros((2, 2, 3))
        feet[:, :, :2] = self.sole_mid_xy
        feet[:, 0, 1] += self.foot_spacing_m / 2
        feet[:, 1, 1] -= self.foot_spacing_m / 2
        torso = np.array([[d, 0.0, self.torso_height_m], [0.0, d, self.torso_height_m]])
        rot = np.repeat(self.nominal.torso_rot, 2, axis=0)
        legs = self._legs(torso, rot, feet, {s: self._q_leg0[s] for s in SIDES})
        q = np.repeat(self.nominal.q, 2, axis=0)
        for s in SIDES:
            q[:, list(self.body.legs[s].joints)] = legs[s]
        com = self.body.com(self.body.forward(q, torso, rot))[:, :2]
        jac = (com - base).T / d  # columns: d com / d torso_x, d torso_y
        return np.linalg.inv(jac)
