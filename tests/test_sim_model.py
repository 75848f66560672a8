"""biped's MJCF of the ROBOTIS OP3 (biped/robots/op3.xml): structure, physics numbers, and a
cross-check against the MuJoCo Menagerie's OP3 where that reference model is present."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import yaml

mujoco = pytest.importorskip("mujoco", reason="MuJoCo is not installed (pip install 'biped[sim]')")

from biped.sim import OP3_XML  # noqa: E402
from conftest import REFERENCE_WHY, reference_dir  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
# The Menagerie's OP3 (Apache-2.0) is kept beside the repository, not in it; CI clones lack
# it.  The cross-checks compare biped's file with it, so they need it.
REFERENCE_DIR = reference_dir()
REFERENCE_XML = None if REFERENCE_DIR is None else REFERENCE_DIR / "op3.xml"
needs_reference = pytest.mark.skipif(
    REFERENCE_DIR is None,
    reason=f"needs the reference model to cross-check biped's OP3 against it: {REFERENCE_WHY}; "
           "not found")

# Dynamixel ids 1..20 of the OP3, in order.
SERVOS = ("r_sho_pitch", "l_sho_pitch", "r_sho_roll", "l_sho_roll", "r_el", "l_el",
          "r_hip_yaw", "l_hip_yaw", "r_hip_roll", "l_hip_roll", "r_hip_pitch", "l_hip_pitch",
          "r_knee", "l_knee", "r_ank_pitch", "l_ank_pitch", "r_ank_roll", "l_ank_roll",
          "head_pan", "head_tilt")
SOLES = {"l": ("l_sole", "l_sole_wide"), "r": ("r_sole", "r_sole_wide")}
D = math.radians
CROUCH = dict(r_hip_pitch=D(15), r_knee=D(-30), r_ank_pitch=D(-15),
              l_hip_pitch=D(-15), l_knee=D(30), l_ank_pitch=D(15))
ARMS_DOWN = dict(r_sho_roll=D(-90), l_sho_roll=D(90))


@pytest.fixture(scope="module")
def model():
    return mujoco.MjModel.from_xml_path(str(OP3_XML))


@pytest.fixture(scope="module")
def reference():
    return mujoco.MjModel.from_xml_path(str(REFERENCE_XML))


def posed(m, pose: dict[str, float], root=(0.0, 0.0, 0.0)):
    d = mujoco.MjData(m)
    d.qpos[:3] = root
    for name, angle in pose.items():
        d.qpos[m.jnt_qposadr[m.joint(name).id]] = angle
    mujoco.mj_forward(m, d)
    return d


def box_bottom_corners(m, d, geom_id: int) -> np.ndarray:
    sx, sy, sz = m.geom_size[geom_id]
    local = np.array([[x, y, -sz] for x in (-sx, sx) for y in (-sy, sy)])
    return d.geom_xpos[geom_id] + local @ d.geom_xmat[geom_id].reshape(3, 3).T


# --- everywhere ----------------------------------------------------------------------------


def test_twenty_position_servos_in_dynamixel_id_order(model):
    names = tuple(model.actuator(i).name for i in range(model.nu))
    assert names == SERVOS
    for i in range(model.nu):
        assert model.joint(int(model.actuator_trnid[i, 0])).name == names[i]
        assert model.jnt_type[model.actuator_trnid[i, 0]] == mujoco.mjtJoint.mjJNT_HINGE


def test_servo_names_are_the_configs_joints():
    config = yaml.safe_load((REPO / "config" / "servos.yaml").read_text())
    by_id = sorted(config["servos"], key=lambda s: s["id"])
    assert tuple(s["joint"] for s in by_id) == SERVOS


def test_xm430_actuator_and_joint_numbers(model):
    assert np.allclose(model.actuator_gainprm[:, 0], 21.1)
    assert np.allclose(model.actuator_biasprm[:, :3], [0.0, -21.1, 0.0])
    assert model.actuator_forcelimited.all()
    assert np.allclose(model.actuator_forcerange, [-4.1, 4.1])
    hinge_dofs = model.jnt_dofadr[model.actuator_trnid[:, 0]]
    # the XM430-W350's back-EMF at 12 V: the 4.1 N*m stall torque over its 46 rpm no-load
    # speed, so the torque falls linearly to 0 at 276 deg/s (the Menagerie's 1.084: 217)
    assert np.allclose(model.dof_damping[hinge_dofs], 0.851)
    assert np.degrees(4.1 / 0.851) == pytest.approx(46 * 6, abs=1.0)
    assert np.allclose(model.dof_armature[hinge_dofs], 0.045)
    assert np.allclose(model.dof_frictionloss[hinge_dofs], 0.03)


def test_total_mass_about_3_1_kg(model):
    assert 3.05 < model.body_mass.sum() < 3.2


def test_home_pose_puts_torso_0279_above_flat_soles(model):
    d = posed(model, {})
    assert np.allclose(d.site_xpos[model.site("torso").id], 0.0, atol=1e-12)
    assert np.allclose(d.site_xmat[model.site("torso").id], np.eye(3).ravel())
    bottoms = np.vstack([box_bottom_corners(model, d, model.geom(g).id)
                         for pair in SOLES.values() for g in pair])
    # Every bottom corner of all four sole boxes at the same height: flat, 0.27915 m down.
    assert np.allclose(bottoms[:, 2], -0.27915, atol=1e-9)
    assert -bottoms[:, 2].min() == pytest.approx(0.279, abs=0.0005)


def test_sole_plate_centred_under_the_ankle_13_mm_outward(model):
    d = posed(model, {})
    for side, outward in (("l", 1), ("r", -1)):
        ankle_pitch = d.xpos[model.body(f"{side}_ank_pitch_link").id]
        ankle_roll = d.xpos[model.body(f"{side}_ank_roll_link").id]
        for name in SOLES[side]:
            centre = d.geom_xpos[model.geom(name).id]
            assert centre[0] - ankle_pitch[0] == pytest.approx(0.0, abs=0.0002)
            assert (centre[1] - ankle_roll[1]) * outward == pytest.approx(0.013, abs=0.0006)
        assert 2 * model.geom_size[model.geom(f"{side}_sole").id][0] == pytest.approx(0.127)


@pytest.mark.parametrize("pose", [
    {}, CROUCH, CROUCH | ARMS_DOWN,
    {k: 3 * v for k, v in CROUCH.items()} | ARMS_DOWN,        # knees at 90 deg
    dict(r_sho_pitch=D(15), l_sho_pitch=D(-15), r_sho_roll=D(-45), l_sho_roll=D(45),
         r_el=D(45), l_el=D(-45), r_hip_pitch=D(70), l_hip_pitch=D(-70), r_knee=D(-140),
         l_knee=D(140), r_ank_pitch=D(-70), l_ank_pitch=D(70), head_tilt=D(-10)),
], ids=["home", "crouch", "crouch_arms_down", "deep_crouch", "robotis_init_squat"])
def test_no_self_collision_at_rest_poses(model, pose):
    d = posed(model, pose, root=(0, 0, 1))
    touching = [(model.geom(int(a)).name, model.geom(int(b)).name)
                for a, b in d.contact.geom[:d.ncon]]
    assert touching == []


def test_forearms_folded_into_the_body_do_collide(model):
    # Arms hanging, elbows bent 90 deg toward the body: the forearms go through the torso.
    d = posed(model, ARMS_DOWN | dict(r_el=D(90), l_el=D(-90)), root=(0, 0, 1))
    bodies = {frozenset((model.body(model.geom_bodyid[a]).name,
                         model.body(model.geom_bodyid[b]).name))
              for a, b in d.contact.geom[:d.ncon]}
    assert frozenset(("l_el_link", "body_link")) in bodies
    assert frozenset(("r_el_link", "body_link")) in bodies


def test_file_keeps_the_conventions_of_bipeds_reader():
    root = ET.parse(OP3_XML).getroot()
    compiler = root.find("compiler")
    assert compiler.get("angle") == "radian" and compiler.get("autolimits") == "true"
    bodies = list(root.iter("body"))
    assert len(bodies) == 21
    for body in bodies:
        assert set(body.attrib) <= {"name", "pos", "quat"}, body.get("name")
        assert body.find("inertial") is not None, body.get("name")
        joints = body.findall("joint")
        if body.get("name") == "body_link":
            assert joints == [] and body.find("freejoint") is not None
        else:
            assert len(joints) == 1 and joints[0].get("type", "hinge") == "hinge"
    soles = {g.get("name"): g for g in root.iter("geom") if g.get("class") == "sole"}
    assert set(soles) == {"l_sole", "l_sole_wide", "r_sole", "r_sole_wide"}
    assert root.find("worldbody/geom") is None and root.find(".//light") is None
    assert {child.tag for d in root.iter("default") for child in d} <= {
        "default", "joint", "geom", "position"}
    for geom in root.iter("geom"):
        assert geom.get("type", "") != "mesh"


# --- against the Menagerie's OP3 -----------------------------------------------------------


@needs_reference
def test_same_tree_frames_axes_and_inertia_as_reference(model, reference):
    assert model.nbody == reference.nbody
    for b in range(1, reference.nbody):
        ref, own = reference.body(b), model.body(reference.body(b).name)
        assert model.body(int(model.body_parentid[own.id])).name == \
            reference.body(int(reference.body_parentid[b])).name
        if ref.name != "body_link":   # the root's height is where each file puts it
            assert np.allclose(own.pos, ref.pos, atol=1e-9), ref.name
        assert np.allclose(own.quat, ref.quat, atol=1e-9), ref.name
        assert own.mass == pytest.approx(ref.mass, rel=1e-9), ref.name
        assert np.allclose(own.ipos, ref.ipos, atol=1e-9), ref.name
        assert np.allclose(own.inertia, ref.inertia, rtol=1e-6), ref.name
        assert np.allclose(np.abs(own.iquat @ ref.iquat), 1.0, atol=1e-6), ref.name
    for j in range(reference.njnt):
        name = reference.joint(j).name
        if reference.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
            continue
        own = model.joint(name).id
        assert np.allclose(model.jnt_axis[own], reference.jnt_axis[j]), name
        assert model.body(int(model.jnt_bodyid[own])).name == \
            reference.body(int(reference.jnt_bodyid[j])).name


@needs_reference
def test_total_mass_within_1_percent_of_reference(model, reference):
    assert model.body_mass.sum() == pytest.approx(reference.body_mass.sum(), rel=0.01)


@needs_reference
def test_centre_of_mass_at_home_within_2_mm_of_reference(model, reference):
    own, ref = posed(model, {}), posed(reference, {})
    assert np.linalg.norm(own.subtree_com[1] - ref.subtree_com[1]) < 0.002


def _reference_soles(reference, side: str) -> list[int]:
    body = reference.body(f"{side}_ank_roll_link").id
    boxes = [g for g in range(reference.ngeom) if reference.geom_bodyid[g] == body
             and reference.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX]
    assert len(boxes) == 2
    return sorted(boxes, key=lambda g: reference.geom_size[g][1])   # narrow, then wide


@needs_reference
def test_sole_corners_within_1_mm_of_reference_at_random_poses(model, reference):
    rng = np.random.default_rng(20260513)
    # Within the OP3's usable joint ranges (deg), knees bent the way they bend.
    ranges = {name: (-45.0, 45.0) for name in SERVOS}
    ranges |= {"r_knee": (-130.0, 0.0), "l_knee": (0.0, 130.0)}
    for _ in range(50):
        pose = {n: D(rng.uniform(*ranges[n])) for n in SERVOS}
        own, ref = posed(model, pose), posed(reference, pose)
        for side, names in SOLES.items():
            ours = np.vstack([box_bottom_corners(model, own, model.geom(n).id) for n in names])
            theirs = np.vstack([box_bottom_corners(reference, ref, g)
                                for g in _reference_soles(reference, side)])
            # Root heights differ between the files: compare relative to the torso.
            ours -= own.xpos[1]
            theirs -= ref.xpos[1]
            assert np.abs(ours - theirs).max() < 0.001, pose


@needs_reference
def test_folds_with_torque_off_like_the_reference_model():
    """Same start, torque off: the torso's height and tilt follow the reference's fall (the
    masses and frames are the same, the servos' damping made the same; the collision shapes
    differ once the robot lands)."""
    from biped.sim.world import SimWorld

    pose = CROUCH | ARMS_DOWN
    own = SimWorld(pose, settle=0.0)
    own.set_torque_enabled(np.ones(len(own.joint_names), dtype=bool), False)
    scene = mujoco.MjSpec.from_file(str(REFERENCE_DIR / "scene.xml")).compile()
    ref = mujoco.MjData(scene)
    ref.qpos[:] = own.data.qpos                 # both files: free joint first, then hinges
    ref.qpos[7:] = 0
    for name, angle in pose.items():
        ref.qpos[scene.jnt_qposadr[scene.joint(name).id]] = angle
    scene.actuator_gainprm[:, 0] = 0.0
    scene.actuator_biasprm[:, :3] = 0.0
    # the servos' own damping is biped's (the XM430's back-EMF, 0.851; the Menagerie's
    # 1.084 is the damping of a slower servo): the bodies are what is compared here
    hinges = scene.jnt_dofadr[1:]
    scene.dof_damping[hinges] = own.model.dof_damping[own.model.jnt_dofadr[1:]]
    for k in range(1, 9):                       # 1.6 s in 0.2 s steps
        own.step_to(0.2 * k)
        mujoco.mj_step(scene, ref, nstep=round(0.2 * k / scene.opt.timestep) - round(
            ref.time / scene.opt.timestep))
        tilt = math.acos(min(1.0, 1 - 2 * (ref.qpos[4] ** 2 + ref.qpos[5] ** 2)))
        assert own.torso_position()[2] == pytest.approx(ref.qpos[2], abs=0.005)
        if tilt < D(60):  # still falling; once down the collision shapes decide
            assert own.torso_tilt() == pytest.approx(tilt, abs=D(4))
    assert own.fallen()
