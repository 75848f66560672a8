"""SimWorld: the OP3 model on a floor, with a light and a side camera; a thin loop of mj_step.

The world holds no controller: a caller sets position targets (radians, actuator order),
switches torque and force limits per servo, and steps the physics to a time.  The actuators
are MuJoCo position servos (kp 21.1 N*m/rad, force limited to 4.1 N*m); with torque off an
actuator produces no force and its joint keeps the damping and dry friction of the geared
servo, so it back-drives like an unpowered Dynamixel.

Time: ``time`` is 0 when the world is built, after the robot has settled on its soles for
``settle`` seconds holding the initial pose.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from biped.errors import UsageError
from biped.sim import OP3_XML, require_mujoco
from biped.validate import positive

mujoco = require_mujoco()

__all__ = ["SimWorld", "FALL_HEIGHT_FRACTION", "FALL_TILT_RAD", "SOLE_GEOMS"]

#: The robot has fallen when its torso sank below this fraction of its standing height ...
FALL_HEIGHT_FRACTION = 0.6
#: ... or tilted more than this from upright (45 deg).
FALL_TILT_RAD = math.radians(45.0)

#: The sole boxes of biped's OP3 file (class "sole"): the only geoms on the floor when standing.
SOLE_GEOMS: tuple[str, ...] = ("l_sole", "l_sole_wide", "r_sole", "r_sole_wide")

ROOT_BODY = "body_link"
TORSO_SITE = "torso"
TORSO_GYRO, TORSO_ACCELEROMETER = "torso_gyro", "torso_accelerometer"
CAMERA = "side"

# Off-screen frame buffer, large enough for 1280 x 720 video.
_OFFSCREEN = (1280, 720)
#: the board of ``board_mm``: its near edge this far ahead of the torso, this deep
BOARD_AHEAD_M = 0.15
BOARD_DEPTH_M = 0.3
# Floor contacts as stiff as the robot's own (time constant 4 ms = 2 time steps).
_FLOOR_SOLREF = (0.004, 1.0)
# The side camera: 0.8 m to the robot's right, looking at it level with the torso, tilted
# 8 deg down, following the robot's centre of mass (not its rotation).
_CAMERA_DISTANCE = 0.8
_CAMERA_PITCH_DOWN = math.radians(8.0)


class SimWorld:
    """The OP3 on a flat floor.

    Parameters (all optional):
      pose:             joint name -> radians, the initial pose (other joints 0).  The robot
                        is placed with its lowest sole point on the floor, then settles.
      floor_friction:   sliding friction coefficient of the floor (it is used for every
                        contact with the floor, whatever the robot's geoms say).
      torso_mass_scale: factor on the torso body's mass and inertia (a heavier battery...).
      slope_deg:        the floor's slope along +x, uphill positive (gravity tilted by it:
                        the robot walks up a ramp of that slope, or down one for < 0).
      kp_scale:         factor on every servo's stiffness (softer, or worn, servos).
      board_mm:         a board this high lying across the floor, its near edge
                        :data:`BOARD_AHEAD_M` ahead of the torso (0: none).
      timestep:         physics step in seconds.
      settle:           seconds of holding ``pose`` on the floor before time 0.
      robot_xml:        the robot file (default: biped's OP3).
    """

    def __init__(
        self,
        pose: Mapping[str, float] | None = None,
        *,
        floor_friction: float = 1.0,
        torso_mass_scale: float = 1.0,
        slope_deg: float = 0.0,
        kp_scale: float = 1.0,
        board_mm: float = 0.0,
        timestep: float = 0.002,
        settle: float = 0.2,
        robot_xml: str | Path = OP3_XML,
    ) -> None:
        self.floor_friction = positive(floor_friction, "floor_friction")
        self.torso_mass_scale = positive(torso_mass_scale, "torso_mass_scale")
        self.timestep = positive(timestep, "timestep")
        self.kp_scale = positive(kp_scale, "kp_scale")
        if not (isinstance(slope_deg, (int, float)) and math.isfinite(slope_deg)
                and abs(slope_deg) < 30):
            raise UsageError(f"{slope_deg!r} must be a number of degrees between -30 and 30",
                             key="slope_deg")
        self.slope_deg = float(slope_deg)
        if not (isinstance(settle, (int, float)) and math.isfinite(settle) and settle >= 0):
            raise UsageError(f"{settle!r} must be a finite number >= 0", key="settle")

        if not (isinstance(board_mm, (int, float)) and 0 <= board_mm <= 30):
            raise UsageError(f"{board_mm!r} must be a height of 0 to 30 mm", key="board_mm")
        self.board_mm = float(board_mm)
        self.model = _compile(Path(robot_xml), self.floor_friction, self.torso_mass_scale,
                              self.timestep, self.board_mm)
        m = self.model
        # a slope is the floor's gravity tilted: uphill along +x pulls the robot back
        g = float(np.linalg.norm(m.opt.gravity))
        a = math.radians(self.slope_deg)
        m.opt.gravity[:] = (-g * math.sin(a), 0.0, -g * math.cos(a))
        m.actuator_gainprm[:, 0] *= self.kp_scale
        m.actuator_biasprm[:, 1] *= self.kp_scale
        self.data = mujoco.MjData(self.model)

        self.joint_names: tuple[str, ...] = tuple(
            m.joint(int(m.actuator_trnid[i, 0])).name for i in range(m.nu))
        joint_ids = m.actuator_trnid[:, 0]
        self._qadr = m.jnt_qposadr[joint_ids].copy()
        self._vadr = m.jnt_dofadr[joint_ids].copy()
        self._root_qadr = int(m.jnt_qposadr[m.body(ROOT_BODY).jntadr[0]])
        self._kp = m.actuator_gainprm[:, 0].copy()
        self._bias = m.actuator_biasprm[:, :3].copy()
        self._torque = np.ones(m.nu, dtype=bool)
        self._sole_geoms = np.array([m.geom(n).id for n in SOLE_GEOMS])
        self._floor_geom = m.geom("floor").id
        self._torso_body = m.body(ROOT_BODY).id

        q0 = self._pose_vector(pose or {})
        self._place(q0)
        self.set_targets(q0)
        if settle > 0:
            self.step_to(settle)
        self.data.time = 0.0
        self.standing_height: float = float(self.torso_position()[2])

    # --- servos -------------------------------------------------------------------------

    @property
    def time(self) -> float:
        """Simulated seconds since the world was built (after settling)."""
        return float(self.data.time)

    def step_to(self, t: float) -> int:
        """Step the physics until ``time >= t`` (to within a step); returns the steps taken."""
        n = math.ceil((t - self.data.time) / self.timestep - 1e-6)
        if n > 0:
            mujoco.mj_step(self.model, self.data, nstep=n)
        return max(n, 0)

    def set_targets(self, q_rad: Sequence[float] | np.ndarray) -> None:
        """Position targets in radians, one per actuator in ``joint_names`` order."""
        q = np.asarray(q_rad, dtype=float)
        if q.shape != (self.model.nu,) or not np.all(np.isfinite(q)):
            raise UsageError(f"need {self.model.nu} finite angles in radians, got shape "
                             f"{q.shape}", key="targets")
        self.data.ctrl[:] = q

    def targets(self) -> np.ndarray:
        return self.data.ctrl.copy()

    def set_torque_enabled(self, which: int | Sequence[bool] | np.ndarray, on: bool) -> None:
        """Torque on or off for one actuator (an index) or for those a boolean mask selects.

        Off: the actuator's gain and bias are zeroed, so it produces no force; the joint keeps
        its damping and friction."""
        mask = self._mask(which)
        self._torque[mask] = bool(on)
        m = self.model
        m.actuator_gainprm[:, 0] = np.where(self._torque, self._kp, 0.0)
        m.actuator_biasprm[:, :3] = np.where(self._torque[:, None], self._bias, 0.0)

    def torque_enabled(self) -> np.ndarray:
        return self._torque.copy()

    def set_force_limit(self, index: int, limit_nm: float) -> None:
        """Largest torque actuator ``index`` may apply, N*m (>= 0)."""
        i = self._index(index)
        if not (isinstance(limit_nm, (int, float)) and math.isfinite(limit_nm)
                and limit_nm >= 0):
            raise UsageError(f"{limit_nm!r} must be a finite number >= 0 (N*m)",
                             key="force_limit")
        self.model.actuator_forcerange[i] = (-limit_nm, limit_nm)

    def force_limits(self) -> np.ndarray:
        return self.model.actuator_forcerange[:, 1].copy()

    def joint_positions(self) -> np.ndarray:
        """Joint angles in radians, in ``joint_names`` order."""
        return self.data.qpos[self._qadr].copy()

    def joint_velocities(self) -> np.ndarray:
        """Joint speeds in rad/s, in ``joint_names`` order."""
        return self.data.qvel[self._vadr].copy()

    def actuator_torques(self) -> np.ndarray:
        """Torque each actuator applied in the last step, N*m (0 with torque off)."""
        return self.data.actuator_force.copy()

    # --- torso --------------------------------------------------------------------------

    def torso_position(self) -> np.ndarray:
        """Position of the torso (the ``torso`` site at body_link's origin), m, world frame."""
        a = self._root_qadr
        return self.data.qpos[a:a + 3].copy()

    def torso_rotation(self) -> np.ndarray:
        """3 x 3 rotation matrix of the torso; its columns are the torso's x, y, z axes."""
        a = self._root_qadr
        r = np.zeros(9)
        mujoco.mju_quat2Mat(r, self.data.qpos[a + 3:a + 7])
        return r.reshape(3, 3)

    def torso_angular_velocity(self) -> np.ndarray:
        """Angular velocity of the torso in its own axes (x forward, y left, z up), rad/s,
        as of the last step: what a gyro on it reads."""
        return self.data.sensor(TORSO_GYRO).data.copy()

    def torso_specific_force(self) -> np.ndarray:
        """Specific force at the torso site in the torso's axes, m/s^2, as of the last step:
        what an accelerometer on it reads (standing still: +9.81 along its up axis)."""
        return self.data.sensor(TORSO_ACCELEROMETER).data.copy()

    def torso_yaw(self) -> float:
        """Heading of the torso's forward axis about the vertical, rad (0 = world +x)."""
        r = self.torso_rotation()
        return math.atan2(r[1, 0], r[0, 0])

    def torso_tilt(self) -> float:
        """Angle between the torso's up axis and the vertical, rad."""
        return math.acos(max(-1.0, min(1.0, float(self.torso_rotation()[2, 2]))))

    def fallen(self) -> bool:
        """The torso sank below 60 % of its standing height or tilted more than 45 deg."""
        return bool(self.torso_position()[2] < FALL_HEIGHT_FRACTION * self.standing_height
                    or self.torso_tilt() > FALL_TILT_RAD)

    def floor_contacts(self) -> set[str]:
        """Names of the robot's geoms touching the floor (as of the last step)."""
        d = self.data
        out = set()
        for g1, g2 in d.contact.geom[:d.ncon]:
            if self._floor_geom in (g1, g2):
                other = g2 if g1 == self._floor_geom else g1
                out.add(self.model.geom(int(other)).name)
        return out

    def set_push(self, fx: float, fy: float) -> None:
        """A force of ``fx``, ``fy`` newtons (along the floor's x forward and y left) on the
        torso's centre of mass from now on, until set again (0, 0: none)."""
        f = self.data.xfrc_applied[self._torso_body]
        f[:] = 0.0
        f[0], f[1] = float(fx), float(fy)

    def push_force(self) -> np.ndarray:
        return self.data.xfrc_applied[self._torso_body, :3].copy()

    # --- internals ----------------------------------------------------------------------

    def _pose_vector(self, pose: Mapping[str, float]) -> np.ndarray:
        q = np.zeros(self.model.nu)
        index = {n: i for i, n in enumerate(self.joint_names)}
        for name, value in pose.items():
            if name not in index:
                raise UsageError(f"unknown joint; valid: {', '.join(self.joint_names)}",
                                 key=f"pose.{name}")
            if not (isinstance(value, (int, float)) and math.isfinite(value)):
                raise UsageError(f"{value!r} is not a finite angle in radians",
                                 key=f"pose.{name}")
            q[index[name]] = value
        return q

    def _place(self, q: np.ndarray) -> None:
        """Joints at ``q``, torso upright, lowest sole corner on the floor (z = 0)."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[self._qadr] = q
        a = self._root_qadr
        d.qpos[a:a + 7] = (0, 0, 0, 1, 0, 0, 0)
        mujoco.mj_kinematics(m, d)
        d.qpos[a + 2] = -float(self.sole_corners()[:, 2].min())
        mujoco.mj_forward(m, d)

    def sole_corners(self) -> np.ndarray:
        """World positions of the 8 corners of each sole box (as of the last kinematics),
        shape (4 * 8, 3), in SOLE_GEOMS order."""
        m, d = self.model, self.data
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        out = []
        for g in self._sole_geoms:
            local = signs * m.geom_size[g]
            out.append(d.geom_xpos[g] + local @ d.geom_xmat[g].reshape(3, 3).T)
        return np.vstack(out)

    def _index(self, index: int) -> int:
        if isinstance(index, bool) or not isinstance(index, (int, np.integer)) \
                or not 0 <= index < self.model.nu:
            raise UsageError(f"{index!r} is not an actuator index; valid: 0..{self.model.nu - 1}",
                             key="actuator")
        return int(index)

    def _mask(self, which: int | Sequence[bool] | np.ndarray) -> np.ndarray:
        if isinstance(which, (int, np.integer)) and not isinstance(which, bool):
            mask = np.zeros(self.model.nu, dtype=bool)
            mask[self._index(which)] = True
            return mask
        mask = np.asarray(which)
        if mask.dtype != bool or mask.shape != (self.model.nu,):
            raise UsageError(f"need an actuator index or {self.model.nu} booleans",
                             key="actuator")
        return mask


def _compile(robot_xml: Path, floor_friction: float, torso_mass_scale: float,
             timestep: float, board_mm: float = 0.0):
    """The robot file plus floor, light and side camera, compiled."""
    try:
        spec = mujoco.MjSpec.from_file(str(robot_xml))
    except Exception as err:  # MuJoCo reports a bad file as a plain ValueError
        raise UsageError(f"cannot load the robot model: {err}", file=str(robot_xml)) from None
    spec.option.timestep = timestep
    spec.visual.global_.offwidth, spec.visual.global_.offheight = _OFFSCREEN

    torso = spec.body(ROOT_BODY)
    missing = [name for name, found in
               [(ROOT_BODY, torso), (TORSO_SITE, spec.site(TORSO_SITE))]
               + [(g, spec.geom(g)) for g in SOLE_GEOMS] if found is None]
    if missing:
        raise UsageError(f"the robot model lacks {', '.join(missing)}", file=str(robot_xml))
    torso.mass *= torso_mass_scale
    torso.inertia = [i * torso_mass_scale for i in torso.inertia]
    # what the OP3's IMU (on its OpenCR, in the trunk) measures, in the torso site's axes
    for name, kind in ((TORSO_GYRO, mujoco.mjtSensor.mjSENS_GYRO),
                       (TORSO_ACCELEROMETER, mujoco.mjtSensor.mjSENS_ACCELEROMETER)):
        spec.add_sensor(name=name, type=kind, objtype=mujoco.mjtObj.mjOBJ_SITE,
                        objname=TORSO_SITE)

    spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, rgb1=[0.3, 0.5, 0.7],
                     rgb2=[0, 0, 0], width=512, height=3072)
    spec.add_texture(name="floor_grid", type=mujoco.mjtTexture.mjTEXTURE_2D,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, mark=mujoco.mjtMark.mjMARK_EDGE,
                     rgb1=[0.2, 0.3, 0.4], rgb2=[0.1, 0.2, 0.3], markrgb=[0.8, 0.8, 0.8],
                     width=300, height=300)
    floor_mat = spec.add_material(name="floor", texrepeat=[10, 10], texuniform=True,
                                  reflectance=0.0)
    floor_mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "floor_grid"
    # priority 1: the floor's friction and contact softness are the contact's, whatever the
    # robot's geoms say (MuJoCo otherwise takes the larger of the two frictions).
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05],
                            material="floor", priority=1,
                            friction=[floor_friction, 0.005, 0.0001], solref=_FLOOR_SOLREF)
    if board_mm > 0:  # a board across the path, as hard and rough as the floor
        h = board_mm / 2000.0
        spec.worldbody.add_geom(name="board", type=mujoco.mjtGeom.mjGEOM_BOX,
                                size=[BOARD_DEPTH_M / 2, 1.0, h],
                                pos=[BOARD_AHEAD_M + BOARD_DEPTH_M / 2, 0, h], priority=1,
                                friction=[floor_friction, 0.005, 0.0001], solref=_FLOOR_SOLREF,
                                rgba=[0.6, 0.45, 0.3, 1])
    spec.worldbody.add_light(name="sun", type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
                             pos=[0, 0, 2], dir=[0, 0.3, -1],
                             # software GL (llvmpipe, OSMesa) spends 2/3 of a frame on shadows
                             castshadow=False)
    half = (math.pi / 2 - _CAMERA_PITCH_DOWN) / 2
    torso.add_camera(name=CAMERA, mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM,
                     pos=[0, -_CAMERA_DISTANCE, _CAMERA_DISTANCE * math.tan(_CAMERA_PITCH_DOWN)],
                     quat=[math.cos(half), math.sin(half), 0, 0], fovy=45)
    return spec.compile()
