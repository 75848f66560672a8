"""biped.gait.ik: the sole's pose relative to the torso -> the leg's six angles."""

import numpy as np
import pytest

from biped.gait.body import Side
from biped.gait.ik import LegIK, crouch_angles
from biped.gait.rotation import rotation_vector, rpy_matrix


@pytest.fixture(scope="module")
def op3(op3_body):  # the body alone here (conftest's op3 is body and config)
    return op3_body


@pytest.mark.parametrize("side", list(Side))
def test_round_trip_over_a_workspace_sample(op3, side):
    """Poses reached by random joint angles around a crouch are found again from the
    default start: FK(IK(pose)) = pose within 1e-6 m / 1e-6 rad, and the same angles."""
    leg = op3.legs[side]
    ik = LegIK(op3, leg)
    rng = np.random.default_rng(7)
    q = crouch_angles(op3, leg, np.radians(50)) + rng.uniform(-0.35, 0.35, (500, 6))
    p, r, _, _ = ik.sole(q)
    res = ik.solve(p, r)
    assert res.converged.all()
    p2, r2, _, _ = ik.sole(res.q)
    assert np.abs(p2 - p).max() < 1e-6
    assert np.abs(rotation_vector(r2 @ np.swapaxes(r, -1, -2))).max() < 1e-6
    assert np.abs(res.q - q).max() < 1e-6


@pytest.mark.parametrize("side", list(Side))
def test_walking_poses_level_soles_and_the_crouch_signs(op3, side):
    """A level sole under the hip at several heights, shifted and turned: the knee bends
    the way the servo signs say (r_knee negative, l_knee positive), the sole stays level."""
    leg = op3.legs[side]
    ik = LegIK(op3, leg)
    n = 200
    rng = np.random.default_rng(1)
    pos = np.column_stack([rng.uniform(-0.06, 0.06, n),
                           side.sign * 0.0475 + rng.uniform(-0.03, 0.03, n),
                           -0.279 + rng.uniform(0.015, 0.06, n)])
    rot = rpy_matrix(np.zeros(n), np.zeros(n), rng.uniform(-0.3, 0.3, n))
    res = ik.solve(pos, rot)
    assert res.converged.all()
    knee = res.q[:, leg.pitch[1]]
    name = op3.joint_names[leg.joints[leg.pitch[1]]]
    assert name == ("l_knee" if side is Side.LEFT else "r_knee")
    assert np.all(side.sign * knee > 0)
    crouch = crouch_angles(op3, leg, np.radians(40))
    hip, kn, ank = (crouch[k] for k in leg.pitch)
    s = -1 if side is Side.RIGHT else 1  # r_hip_pitch +a, r_knee -2a, r_ank_pitch -a
    assert np.degrees([hip, kn, ank]) == pytest.approx([-s * 20, s * 40, s * 20])


def test_out_of_reach_is_reported_not_hidden(op3):
    ik = LegIK(op3, op3.legs[Side.LEFT])
    far = np.array([[0.0, 0.0475, -0.40], [0.0, 0.0475, -0.25]])
    res = ik.solve(far, np.eye(3))
    assert list(res.converged) == [False, True]
    assert res.position_error_m[0] > 0.05
