"""biped.gait.servo: joint torques of a motion (checked against MuJoCo's inverse dynamics)
and the commands that make a compliant position servo hold a plan."""

import math

import numpy as np
import pytest

from biped.gait.rig import SIDES
from biped.gait.servo import ServoModel, double_support_share, joint_torques
from biped.gait.zmp import multibody_zmp

from conftest import OP3_XML


@pytest.fixture(scope="module")
def setup(op3_body):
    mujoco = pytest.importorskip("mujoco", reason="the check against MuJoCo needs the sim "
                                 "extra (mujoco)")
    m = mujoco.MjModel.from_xml_path(str(OP3_XML))
    m.dof_damping[:] = 0.0
    m.dof_armature[:] = 0.0
    m.dof_frictionloss[:] = 0.0
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    return mujoco, m, op3_body


def _motion(body, seed):
    rng = np.random.default_rng(seed)
    amp = rng.uniform(0.1, 0.4, body.n_joints)
    freq = rng.uniform(0.5, 1.5, body.n_joints) * 2 * math.pi
    ph = rng.uniform(0, 2 * math.pi, body.n_joints)

    def at(t):
        q = amp * np.sin(freq * t + ph)
        v = amp * freq * np.cos(freq * t + ph)
        a = -amp * freq * freq * np.sin(freq * t + ph)
        root = np.array([0.1 * math.sin(2 * t), 0.05 * math.cos(3 * t), 0.3])
        vroot = np.array([0.2 * math.cos(2 * t), -0.15 * math.sin(3 * t), 0.0])
        aroot = np.array([-0.4 * math.sin(2 * t), -0.45 * math.cos(3 * t), 0.0])
        return q, v, a, root, vroot, aroot
    return at


@pytest.mark.parametrize("contact,inset", [((False, False), 0.0), ((True, False), 0.0),
                                           ((False, True), 0.0), ((True, True), 0.0),
                                           ((True, True), 0.015)])
def test_torques_equal_mujocos_inverse_dynamics_with_that_ground_reaction(setup, contact,
                                                                          inset):
    """For a whole-body motion with the ground reaction our model assumes applied to the
    soles as external forces, MuJoCo's mj_inverse needs exactly our joint torques and no
    wrench at the free root (the reaction balances the motion: the ZMP's definition)."""
    mujoco, m, body = setup
    d = mujoco.MjData(m)
    qadr = [m.jnt_qposadr[m.joint(n).id] for n in body.joint_names]
    vadr = [m.jnt_dofadr[m.joint(n).id] for n in body.joint_names]
    at = _motion(body, 4)
    h = 1e-3
    contact = np.array([contact])
    for t in (0.2, 0.9):
        frames = []
        for dt in (-h, 0.0, h):
            q, _, _, root, _, _ = at(t + dt)
            frames.append(body.forward(q[None], root[None]))
        feet = np.stack([body.sole_pose(frames[1], body.legs[s].sole)[0][0] for s in SIDES])[None]
        feet[..., 2] = 0.0
        zmp = multibody_zmp(body, tuple(frames), h)
        tau = joint_torques(body, tuple(frames), h, feet, contact, zmp, inset)[0]
        # the ground reaction our model puts on each sole, from the same formulas
        q, v, a, root, vroot, aroot = at(t)
        d.qpos[:] = 0
        d.qpos[:3], d.qpos[3] = root, 1.0
        d.qpos[qadr] = q
        d.qvel[:] = 0
        d.qvel[:3] = vroot
        d.qvel[vadr] = v
        d.qacc[:] = 0
        d.qacc[:3] = aroot
        d.qacc[vadr] = a
        mujoco.mj_inverse(m, d)
        need = d.qfrc_inverse.copy()
        applied = np.zeros(m.nv)
        wrench = _ground_wrench(body, frames, h, feet[0], contact[0], zmp[0], inset)
        for k, side in enumerate(SIDES):
            f, torque_origin = wrench[k]
            if not contact[0, k]:
                continue
            bid = m.body(body.link_names[body.legs[side].sole.link]).id
            # a wrench given about the world origin: the force applied at that point
            mujoco.mj_applyFT(m, d, f, torque_origin, np.zeros(3), bid, applied)
        rest = need - applied
        if contact.any():
            assert np.abs(rest[:6]).max() < 2e-4
        ours = tau
        theirs = rest[vadr]
        assert np.abs(ours - theirs).max() < 2e-4, (ours - theirs)


def _ground_wrench(body, frames, h, feet, contact, zmp, inset):
    """Force and moment about the world origin on each sole, as joint_torques splits it:
    in double support by where the ZMP lies sideways between the soles' single-support
    points (each centre ``inset`` toward the other foot), each sole's centre of pressure
    that point moved by the ZMP's offset from the line between the two."""
    from biped.gait.lipm import GRAVITY
    from biped.gait.zmp import half_step_momentum

    com = np.stack([body.link_com(f) for f in frames])
    acc = (com[0] - 2 * com[1] + com[2]) / (h * h)
    force = body.mass[None, :, None] * (acc + [0, 0, GRAVITY])
    ldot = (half_step_momentum(frames[1].rot, frames[2].rot, body.inertia_local, h)
            - half_step_momentum(frames[0].rot, frames[1].rot, body.inertia_local, h)) / h
    total = force.sum(axis=1)[0]
    moment = (np.cross(com[1], force) + ldot).sum(axis=1)[0]
    p3 = np.array([zmp[0], zmp[1], 0.0])
    free_z = (moment - np.cross(p3, total))[2]
    if contact.all():
        a = feet[0, :2] - [0.0, inset]
        b = feet[1, :2] + [0.0, inset]
        lam = np.clip((a[1] - zmp[1]) / (a[1] - b[1]), 0, 1)
        share = np.array([1 - lam, lam])
        off = zmp - (a + lam * (b - a))
        cops = [np.r_[pt + off, 0.0] for pt in (a, b)]
    else:
        share = contact.astype(float)
        cops = [p3, p3]
    return [(share[k] * total, np.cross(cops[k], share[k] * total) + [0, 0, share[k] * free_z])
            for k in range(2)]


def test_the_load_of_a_foot_is_zero_when_it_lifts_or_lands():
    """In double support the share follows the ZMP from one single-support point to the
    other, so a foot that leaves or reaches the ground carries nothing then."""
    feet = np.zeros((3, 2, 3))
    feet[:, 0, 1], feet[:, 1, 1] = 0.044, -0.044
    inset = 0.015
    zmp = np.array([[0.0, 0.044 - inset], [0.0, 0.0], [0.01, -0.044 + inset]])
    lam, a, b = double_support_share(feet, zmp, inset)
    assert lam == pytest.approx([0.0, 0.5, 1.0])
    assert a[:, 1] == pytest.approx([0.029] * 3) and b[:, 1] == pytest.approx([-0.029] * 3)


def test_the_servo_model_comes_from_the_robot_file(op3_body):
    body = op3_body
    s = ServoModel.from_body(body)
    n = body.n_joints
    # biped's OP3 file: kp 21.1 on every position servo, damping 0.851 (the XM430-W350's
    # back-EMF: 4.1 N*m stalled, 0 at 276 deg/s), armature 0.045, drive 4.1 N*m
    assert s.stiffness_nm_per_rad == (21.1,) * n
    assert s.damping_nms_per_rad == pytest.approx((0.851,) * n)
    assert s.armature_kgm2 == pytest.approx((0.045,) * n)
    assert s.drive_nm == pytest.approx((4.1,) * n)
    no_load = np.degrees(np.array(s.drive_nm) / np.array(s.damping_nms_per_rad))
    assert no_load == pytest.approx(np.full(n, 276.0), abs=1.0)
    q = np.zeros((1, n))
    tau = np.ones((1, n))
    assert s.command(q, q, q, tau) == pytest.approx(np.full((1, n), 1 / 21.1))
    # the duty: 1 N*m of the drive's 4.1
    assert s.duty(np.degrees(s.command(q, q, q, tau)), q) == pytest.approx(np.full((1, n), 1 / 4.1))


def test_the_servo_command_adds_sag_lag_and_inertia():
    s = ServoModel(20.0, 1.0, 0.05)
    q, qd, qdd, tau = (np.array([0.1]),) * 4
    assert s.command(q, qd, qdd, tau) == pytest.approx(0.1 + (0.1 + 0.1 + 0.005) / 20.0)
    assert ServoModel(20.0).command(q, 0 * q, 0 * q, tau) == pytest.approx(0.1 + 0.1 / 20.0)
