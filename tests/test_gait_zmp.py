"""biped.gait.zmp: the multi-body ZMP from every link's mass, acceleration and inertia."""

import math

import numpy as np
import pytest

from biped.gait.lipm import GRAVITY
from biped.gait.rotation import axis_angle_matrix
from biped.gait.zmp import multibody_zmp, polygon_margin, zmp_from_links

from conftest import OP3_XML


@pytest.fixture(scope="module")
def op3(op3_body):  # the body alone here (conftest's op3 is body and config)
    return op3_body


def test_a_static_pose_has_its_zmp_under_the_com(op3):
    rng = np.random.default_rng(5)
    q = rng.uniform(-1, 1, (20, op3.n_joints))
    pos = rng.normal(scale=0.1, size=(20, 3)) + [0, 0, 0.3]
    rot = axis_angle_matrix(np.array([0.3, -0.2, 0.9]) / math.sqrt(0.94), rng.uniform(-1, 1, 20))
    fr = op3.forward(q, pos, rot)
    zmp = multibody_zmp(op3, (fr, fr, fr), 0.004)
    assert np.abs(zmp - op3.com(fr)[:, :2]).max() < 1e-12


def test_a_swinging_point_mass():
    """x = A sin(W t) at a fixed height z: p = x - z x'' / g = x (1 + z W^2 / g)."""
    a, w, z, h = 0.05, 2 * math.pi * 1.3, 0.25, 1e-4
    t = np.linspace(0, 1, 50)
    com = np.zeros((3, 50, 1, 3))
    for k, dt in enumerate((-h, 0.0, h)):
        com[k, :, 0, 0] = a * np.sin(w * (t + dt))
        com[k, :, 0, 2] = z
    zmp = zmp_from_links(com, None, np.array([2.0]), None, h)
    x = a * np.sin(w * t)
    assert np.abs(zmp[:, 0] - x * (1 + z * w * w / GRAVITY)).max() < 1e-8
    assert np.abs(zmp[:, 1]).max() == 0.0


@pytest.mark.parametrize("axis,k,sign", [((0, 1, 0), 0, -1.0), ((1, 0, 0), 1, 1.0)])
def test_a_spinning_up_body_moves_the_zmp_by_its_angular_momentum_rate(axis, k, sign):
    """A body at rest over the origin spun up about y (x) with angular acceleration al:
    p_x = -I_yy al / (m g) (p_y = +I_xx al / (m g))."""
    m, inertia, al, h = 1.5, np.diag([0.02, 0.03, 0.01]), 4.0, 1e-4
    t = 0.3
    rot = np.stack([axis_angle_matrix(np.array(axis, float), np.array([0.5 * al * (t + dt) ** 2]))
                    for dt in (-h, 0.0, h)])[:, :, None]  # (3, 1, 1, 3, 3)
    com = np.zeros((3, 1, 1, 3))
    com[..., 2] = 0.2
    zmp = zmp_from_links(com, rot, np.array([m]), inertia[None], h)
    i = inertia[1 - k, 1 - k] if k == 0 else inertia[0, 0]
    assert zmp[0, k] == pytest.approx(sign * i * al / (m * GRAVITY), rel=1e-6)
    assert zmp[0, 1 - k] == pytest.approx(0.0, abs=1e-12)


def test_it_matches_the_zmp_from_mujocos_momentum(op3):
    """A smooth whole-body motion (every joint and the root moving): the ZMP from MuJoCo's
    total linear and angular momentum (mj_subtreeVel), differentiated, equals ours."""
    mujoco = pytest.importorskip("mujoco", reason="the check against MuJoCo needs the sim "
                                 "extra (mujoco)")
    m = mujoco.MjModel.from_xml_path(str(OP3_XML))
    d = mujoco.MjData(m)
    rng = np.random.default_rng(11)
    amp = rng.uniform(0.2, 0.6, op3.n_joints)
    freq = rng.uniform(0.5, 1.5, op3.n_joints) * 2 * math.pi
    phase = rng.uniform(0, 2 * math.pi, op3.n_joints)
    qadr = [m.jnt_qposadr[m.joint(n).id] for n in op3.joint_names]
    vadr = [m.jnt_dofadr[m.joint(n).id] for n in op3.joint_names]

    def state(t):
        q = amp * np.sin(freq * t + phase)
        v = amp * freq * np.cos(freq * t + phase)
        root = np.array([0.1 * math.sin(2 * t), 0.05 * math.cos(3 * t),
                         0.3 + 0.02 * math.sin(5 * t)])
        vroot = np.array([0.2 * math.cos(2 * t), -0.15 * math.sin(3 * t), 0.1 * math.cos(5 * t)])
        return q, v, root, vroot

    def momentum(t):
        q, v, root, vroot = state(t)
        d.qpos[:] = 0
        d.qvel[:] = 0
        d.qpos[:3], d.qpos[3] = root, 1.0
        d.qvel[:3] = vroot
        d.qpos[qadr], d.qvel[vadr] = q, v
        mujoco.mj_forward(m, d)
        mujoco.mj_subtreeVel(m, d)
        return (d.subtree_com[1].copy(), d.subtree_linvel[1] * op3.total_mass,
                d.subtree_angmom[1].copy())

    h = 1e-3
    for t in (0.1, 0.7, 1.3):
        c, _, _ = momentum(t)
        _, p0, h0 = momentum(t - h)
        _, p1, h1 = momentum(t + h)
        dp, dh = (p1 - p0) / (2 * h), (h1 - h0) / (2 * h)
        fz = dp[2] + op3.total_mass * GRAVITY
        theirs = np.array([c[0] - (c[2] * dp[0] + dh[1]) / fz, c[1] - (c[2] * dp[1] - dh[0]) / fz])
        frames = []
        for dt in (-h, 0.0, h):
            q, _, root, _ = state(t + dt)
            frames.append(op3.forward(q[None], root[None]))
        ours = multibody_zmp(op3, tuple(frames), h)[0]
        assert np.abs(ours - theirs).max() < 2e-5
        # the rotation terms matter here: without them the answer is off
        com = np.stack([op3.link_com(f) for f in frames])
        plain = zmp_from_links(com, None, op3.mass, None, h)[0]
        assert np.abs(plain - theirs).max() > 1e-4


def test_polygon_margin_is_the_distance_to_the_nearest_edge():
    square = np.array([[0, 0], [2, 0], [2, 1], [0, 1]], float)
    pts = np.array([[1.0, 0.5], [0.2, 0.5], [3.0, 0.5], [1.0, -0.25]])
    assert polygon_margin(pts, square) == pytest.approx([0.5, 0.2, -1.0, -0.25])
