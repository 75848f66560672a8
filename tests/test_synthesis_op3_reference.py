"""biped's OP3 against the ROBOTIS OP3 itself: the MuJoCo Menagerie's model of the ROBOTIS
URDF (reference data kept beside the repository, in shared/reference/mujoco_op3; skipped
where it is absent).  Servo angles go through config/servos.yaml's sign and offset to the
skeleton's dofs, and straight into the model's joints (its angle 0 is the servo's 2048)."""

from pathlib import Path

import numpy as np
import pytest

from biped.servo.config import load_config
from biped.servo.mapping import ServoMap
from biped.synthesis import skeleton
from biped.synthesis.kinematics import OBJECT_INDEX, foot_points, forward
from biped.synthesis.mood import mood_names
from biped.synthesis.walk import build_walk

from conftest import reference_xml

mujoco = pytest.importorskip("mujoco", reason="the model needs the sim extra (mujoco)")

ROOT = Path(__file__).resolve().parents[1]
CONFIG = load_config(ROOT / "config" / "servos.yaml")
P = CONFIG.proportions


@pytest.fixture(scope="module")
def op3():
    path = reference_xml("to compare biped's OP3 config with the ROBOTIS OP3 itself")
    return _Model(mujoco.MjModel.from_xml_path(str(path)))


class _Model:
    """The reference model with its free joint at the origin, posed by servo angles."""

    def __init__(self, model):
        self.m, self.d = model, mujoco.MjData(model)
        self.adr = {s.joint: model.jnt_qposadr[model.joint(s.joint).id] for s in CONFIG.servos}
        self.pose({})
        # the skeleton's pelvis joint: where the hip roll and pitch axes cross
        left, right = (self.d.xanchor[model.joint(f"{s}_hip_pitch").id] for s in "lr")
        self.hip_centre = np.array([0.5 * (left[0] + right[0]), 0.0, left[2]])
        self.soles = {s: next(g for g in range(model.ngeom)
                              if model.geom_bodyid[g] == model.body(f"{s}_ank_roll_link").id
                              and model.geom_size[g][0] > 0.06) for s in "lr"}

    def pose(self, servo_deg: dict) -> None:
        self.d.qpos[:] = 0.0
        self.d.qpos[3] = 1.0  # the free joint's quaternion: the torso upright at the origin
        for joint, deg in servo_deg.items():
            self.d.qpos[self.adr[joint]] = np.radians(deg)
        mujoco.mj_kinematics(self.m, self.d)

    def sole_points(self) -> np.ndarray:
        """[left heel, left toe, right heel, right toe]: the back and front of each sole's
        plate on its centre line, relative to the hip centre."""
        out = []
        for s in "lr":
            g = self.soles[s]
            c, r = self.d.geom_xpos[g], self.d.geom_xmat[g].reshape(3, 3)
            half_length, _, half_thickness = self.m.geom_size[g]
            out += [c + r @ [-half_length, 0, -half_thickness], c + r @ [half_length, 0, -half_thickness]]
        return np.array(out) - self.hip_centre

    def site(self, name: str) -> np.ndarray:
        return self.d.site_xpos[self.m.site(name).id].copy()

    def torso(self) -> np.ndarray:
        return self.d.xpos[self.m.body("body_link").id].copy()


def _dofs(servo_deg: dict) -> np.ndarray:
    a = np.zeros(len(skeleton.DOFS))
    for s in CONFIG.servos:
        if s.joint in servo_deg and s.dof is not None:
            a[skeleton.DOF_INDEX[s.dof]] = (servo_deg[s.joint] - s.offset_deg) / s.sign
    return a


LEGS = [s for s in CONFIG.servos if s.joint.split("_", 1)[1].startswith(("hip", "knee", "ank"))]


def test_the_soles_agree_with_the_op3_within_2_mm_at_random_leg_poses(op3):
    rng = np.random.default_rng(10)
    worst = 0.0
    for _ in range(300):
        servo = {s.joint: rng.uniform(s.min_deg, s.max_deg) for s in LEGS}
        op3.pose(servo)
        ours = foot_points(_dofs(servo)[None], None, P)[0]
        worst = max(worst, float(np.linalg.norm(ours - op3.sole_points(), axis=1).max()))
    assert worst < 0.002, f"{worst * 1000:.2f} mm"


def test_the_rest_pose_hangs_the_arms_at_the_sides(op3):
    op3.pose({s.joint: s.rest_deg for s in CONFIG.servos})
    for side in "RL":
        shoulder = op3.site(f"BODY_25:{side}Shoulder")
        elbow, wrist = op3.site(f"BODY_25:{side}Elbow"), op3.site(f"BODY_25:{side}Wrist")
        assert shoulder[2] - elbow[2] > 0.08  # the upper arm is 0.09 m
        assert shoulder[2] - wrist[2] > 0.2  # and the forearm 0.145 m
        assert abs(wrist[1]) > 0.08  # beside the torso (0.065 m either side), not in front


def _arm_angles(walk) -> np.ndarray:
    """Servo angles (64, S) over one cycle of ``walk`` with only the arms moving: the
    robot's torso is the model's, upright (the skeleton's pelvis and spine are not driven)."""
    f = walk.sample(np.arange(64) * walk.period_s / 64)
    arms = [skeleton.DOF_INDEX[f"{s}_{o}"] for s in ("right", "left")
            for o in ("upper_arm.x", "upper_arm.y", "forearm.x")]
    only = np.zeros_like(f.angles)
    only[:, arms] = f.angles[:, arms]
    return only, ServoMap(CONFIG).joint_degrees(only)


def test_a_walk_swings_the_hands_fore_and_aft(op3):
    _, deg = _arm_angles(build_walk("normal", P))
    path = []
    for row in deg:
        op3.pose(dict(zip((s.joint for s in CONFIG.servos), row)))
        path.append([op3.site("BODY_25:RWrist") - op3.torso(), op3.site("BODY_25:LWrist") - op3.torso()])
    reach = np.ptp(np.array(path), axis=0)  # (2 hands, xyz)
    assert np.all(reach[:, 0] > 0.1)  # 0.14 m fore and aft
    assert np.all(reach[:, 0] > 4 * reach[:, 2])  # against 0.02 m up and down
    assert np.all(reach[:, 1] < 0.005)  # and not sideways


@pytest.mark.parametrize("mood", mood_names())
def test_the_arms_follow_the_skeleton_within_the_roll_axis_drop(op3, mood):
    """The skeleton's shoulder is one point, on the pitch axis; the OP3's roll axis is
    0.010 m below it, so a rolled arm is off by at most 2 x 0.010 x sin(roll / 2); and the
    pitch axes are 1.1 mm behind the hip centre, the skeleton's are above it."""
    angles, deg = _arm_angles(build_walk(mood, P))
    pos, _ = forward(angles, np.zeros((len(angles), 3)), P)
    origin = op3.hip_centre  # the skeleton's pelvis joint, in the model's frame
    for i, row in enumerate(deg):
        op3.pose(dict(zip((s.joint for s in CONFIG.servos), row)))
        for side, S in (("right", "R"), ("left", "L")):
            roll = np.radians(angles[i, skeleton.DOF_INDEX[f"{side}_upper_arm.y"]])
            allowed = 2 * 0.010 * abs(np.sin(roll / 2)) + 0.0015
            for obj, site in (("forearm", "Elbow"), ("hand", "Wrist")):
                ours = pos[i, OBJECT_INDEX[f"{side}_{obj}"]] + origin
                assert np.linalg.norm(ours - op3.site(f"BODY_25:{S}{site}")) < allowed, (side, obj, i)


@pytest.mark.parametrize("mood", mood_names())
def test_no_walk_puts_an_arm_into_the_torso_or_a_leg(op3, mood):
    """Every shipped mood on the OP3, its whole walk (legs too), on the collision meshes."""
    walk = build_walk(mood, P)
    deg = ServoMap(CONFIG).joint_degrees(walk.sample(np.arange(32) * walk.period_s / 32).angles)
    m = op3.m
    geoms = {b: [g for g in range(m.ngeom) if m.geom_bodyid[g] == m.body(b).id]
             for b in ["body_link"] + [f"{s}_{l}_link" for s in "rl" for l in
                                       ("sho_roll", "el", "hip_yaw", "hip_roll", "hip_pitch", "knee")]}
    pairs = [(a, b) for s in "rl" for a in (f"{s}_sho_roll_link", f"{s}_el_link")
             for b in ("body_link", f"{s}_hip_yaw_link", f"{s}_hip_roll_link",
                       f"{s}_hip_pitch_link", f"{s}_knee_link")]
    nearest = np.inf
    for row in deg:
        op3.pose(dict(zip((s.joint for s in CONFIG.servos), row)))
        mujoco.mj_forward(m, op3.d)
        for a, b in pairs:
            for g1 in geoms[a]:
                for g2 in geoms[b]:
                    nearest = min(nearest, mujoco.mj_geomDistance(m, op3.d, g1, g2, 0.05, None))
    assert nearest > 0.003, f"{nearest * 1000:.1f} mm"
