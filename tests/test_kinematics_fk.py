"""Forward kinematics: rest pose, signs of the clinical angles, counter-rotation, arm IK."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from biped.synthesis import skeleton
from biped.synthesis.arm_ik import ReachWarning, arm_reach, solve_arm
from biped.errors import ConfigError, ReachError
from biped.synthesis.kinematics import OBJECT_INDEX, foot_points, forward, hand_points, rest_offsets
from biped.synthesis.proportions import (LENGTH_FIELDS, PROPORTION_NAMES, ArmKind, HipOrder,
                                        load_proportions)

IDX = skeleton.DOF_INDEX
P = load_proportions("human")


def pose(**angles):
    a = np.zeros((1, len(skeleton.DOFS)))
    for k, v in angles.items():
        a[0, IDX[k.replace("__", ".")]] = v
    return a


def standing():
    return np.array([[0.0, 0.0, P.leg_length]])


def test_rest_pose_stands_on_flat_feet_with_arms_hanging():
    fp = foot_points(pose(), standing(), P)
    assert np.allclose(fp[0, :, 2], 0.0)
    assert fp[0, 1, 0] - fp[0, 0, 0] == pytest.approx(P.foot_length)
    pos, rot = forward(pose(), standing(), P)
    assert np.allclose(rot, np.eye(3))
    hands = hand_points(pos, rot, P)
    shoulder = pos[0, OBJECT_INDEX["left_upper_arm"]]
    assert np.allclose(hands[0, 0], shoulder - [0, 0, P.arm_length])
    assert rest_offsets(P).shape == (21, 3)
    head_top = pos[0, OBJECT_INDEX["head"], 2] + P.head
    assert 1.6 < head_top < 1.9


@pytest.mark.parametrize("side,s", [("left", 1), ("right", -1)])
def test_clinical_signs_are_the_same_on_both_sides(side, s):
    base = foot_points(pose(), standing(), P)[0]
    heel, toe = (0, 1) if side == "left" else (2, 3)
    flex = foot_points(pose(**{f"{side}_thigh__x": 30}), standing(), P)[0]
    assert flex[heel, 0] > base[heel, 0]  # hip flexion: foot forward
    knee = foot_points(pose(**{f"{side}_shin__x": 30}), standing(), P)[0]
    assert knee[heel, 0] < base[heel, 0] and knee[heel, 2] > 0  # knee flexion: foot back, up
    dorsi = foot_points(pose(**{f"{side}_heel__x": 20}), standing(), P)[0]
    assert dorsi[toe, 2] > 0  # dorsiflexion: toes up
    abd = foot_points(pose(**{f"{side}_thigh__y": 20}), standing(), P)[0]
    assert s * (abd[heel, 1] - base[heel, 1]) > 0  # abduction: foot out to its side
    pos, rot = forward(pose(**{f"{side}_upper_arm__x": 30}), standing(), P)
    assert hand_points(pos, rot, P)[0, 0 if side == "left" else 1, 0] > 0  # arm forward


@pytest.mark.parametrize("side,s", [("left", 1), ("right", -1)])
def test_the_other_clinical_signs_of_the_docs_table(side, s):
    """thigh.z, heel.y, heel.z, toe.x, upper_arm.y/.z and forearm.x turn the way the table
    in biped.synthesis.skeleton (and the README) says, on both sides alike; ``s`` is +1 for the
    side at +y (left), so ``-s`` is towards the midline."""
    heel, toe = (0, 1) if side == "left" else (2, 3)
    base = foot_points(pose(), standing(), P)[0]
    for dof in ("thigh__z", "heel__z"):  # internal rotation, adduction: toes inward
        moved = foot_points(pose(**{f"{side}_{dof}": 20}), standing(), P)[0]
        assert -s * (moved[toe, 1] - base[toe, 1]) > 0.01, dof
    pos, rot = forward(pose(**{f"{side}_heel__y": 20}), standing(), P)
    sole = rot[0, OBJECT_INDEX[f"{side}_heel"]] @ np.array([0.0, 0.0, -1.0])
    assert -s * sole[1] > 0.3  # inversion: the sole turned towards the midline
    up = foot_points(pose(**{f"{side}_toe__x": 20}), standing(), P)[0]
    assert up[toe, 2] > base[toe, 2] + 0.01  # toes up
    hand = 0 if side == "left" else 1
    pos, rot = forward(pose(), standing(), P)
    rest = hand_points(pos, rot, P)[0, hand]
    pos, rot = forward(pose(**{f"{side}_upper_arm__y": 30}), standing(), P)
    assert s * (hand_points(pos, rot, P)[0, hand, 1] - rest[1]) > 0.1  # abduction: out
    pos, rot = forward(pose(**{f"{side}_forearm__x": 60}), standing(), P)
    bent = hand_points(pos, rot, P)[0, hand]
    assert bent[0] > rest[0] + 0.1 and bent[2] > rest[2] + 0.1  # elbow flexion: hand forward, up
    pos, rot = forward(pose(**{f"{side}_forearm__x": 90, f"{side}_upper_arm__z": 30}),
                       standing(), P)
    shoulder = pos[0, OBJECT_INDEX[f"{side}_upper_arm"]]
    assert -s * (hand_points(pos, rot, P)[0, hand, 1] - shoulder[1]) > 0.1  # internal rotation


def test_pelvis_signs():
    pos, _ = forward(pose(pelvis__y=10), standing(), P)
    assert pos[0, OBJECT_INDEX["right_thigh"], 2] > pos[0, OBJECT_INDEX["left_thigh"], 2]
    pos, _ = forward(pose(pelvis__z=10), standing(), P)
    assert pos[0, OBJECT_INDEX["right_thigh"], 0] > pos[0, OBJECT_INDEX["left_thigh"], 0]


@pytest.mark.parametrize("props", PROPORTION_NAMES)
@settings(max_examples=100, deadline=None)
@given(st.floats(-15, 15), st.floats(-20, 20), st.floats(-30, 60), st.floats(0, 60))
def test_counter_rotated_thighs_keep_the_legs_pointing_forward(props, py, pz, flex, knee):
    """For either hip order (the pelvis turns in the reverse order of the hips)."""
    a = pose(pelvis__y=py, pelvis__z=pz, left_thigh__x=flex, right_thigh__x=flex,
             left_shin__x=knee, right_shin__x=knee,
             left_thigh__y=py, right_thigh__y=-py, left_thigh__z=pz, right_thigh__z=-pz)
    _, rot = forward(a, standing(), load_proportions(props))
    for side in ("left", "right"):
        r = rot[0, OBJECT_INDEX[f"{side}_thigh"]]
        t = math.radians(-flex)
        want = np.array([[math.cos(t), 0, math.sin(t)], [0, 1, 0], [-math.sin(t), 0, math.cos(t)]])
        assert np.allclose(r, want, atol=1e-12)


def test_forward_and_foot_points_agree():
    rng = np.random.default_rng(1)
    a = rng.uniform(-20, 20, size=(50, len(skeleton.DOFS)))
    root = rng.uniform(-1, 1, size=(50, 3))
    pos, rot = forward(a, root, P)
    fp = foot_points(a, root, P)
    k = OBJECT_INDEX["left_heel"]
    assert np.allclose(fp[:, 0], pos[:, k] + rot[:, k] @ np.array([-P.heel_back, 0, -P.ankle_height]))
    k = OBJECT_INDEX["right_toe"]
    assert np.allclose(fp[:, 3], pos[:, k] + rot[:, k] @ np.array([P.toe, 0, 0]))


@pytest.mark.parametrize("props", PROPORTION_NAMES)
@settings(max_examples=200, deadline=None)
@given(st.floats(-0.6, 0.9), st.floats(-0.3, 0.3), st.floats(-0.99, -0.2), st.sampled_from(["left", "right"]))
def test_arm_ik_reaches_its_target_within_1_mm(props, x, y, z, side):
    p = load_proportions(props)
    t = np.array([x, y, z])
    near, far = arm_reach(p)
    t = t / np.linalg.norm(t) * np.clip(np.linalg.norm(t), near / p.arm_length + 0.01, 0.99)
    t = t * p.arm_length
    try:
        a = solve_arm(t, p, side)
    except ReachError:
        return  # beyond a shoulder limit: refused, tested below
    s = side
    angles = pose(**{f"{s}_upper_arm__x": a.flexion, f"{s}_upper_arm__y": a.abduction,
                     f"{s}_forearm__x": a.elbow})
    pos, rot = forward(angles, np.zeros((1, 3)), p)
    hand = hand_points(pos, rot, p)[0, 0 if s == "left" else 1]
    shoulder = pos[0, OBJECT_INDEX[f"{s}_upper_arm"]]
    assert np.linalg.norm(hand - shoulder - t) < 1e-3
    for dof, v in ((f"{s}_upper_arm.x", a.flexion), (f"{s}_upper_arm.y", a.abduction),
                   (f"{s}_forearm.x", a.elbow)):
        lo, hi = skeleton.JOINT_LIMITS[dof]
        assert lo - 1e-9 <= v <= hi + 1e-9


def test_arm_out_of_reach_names_the_arm_and_keyframe_or_warns_with_nearest():
    with pytest.raises(ReachError) as err:
        solve_arm((0.0, 0.0, -2.0), P, "left", keyframe="recoil (frame 4)")
    assert "left hand at recoil (frame 4)" in str(err.value)
    with pytest.warns(ReachWarning):
        a = solve_arm((0.0, 0.0, -2.0), P, "left", nearest=True)
    assert a.elbow == pytest.approx(0.0, abs=1e-3)


def test_proportions_by_name_by_mapping_and_bad_keys():
    assert set(PROPORTION_NAMES) >= {"human", "op3"}
    op3 = load_proportions("op3")  # the ROBOTIS URDF's link lengths
    assert (op3.thigh, op3.shin, op3.ankle_height, op3.hip_width) == (0.11015, 0.110, 0.0305, 0.070)
    assert op3.heel_back == pytest.approx(op3.ball_front + op3.toe) == pytest.approx(0.0635)
    assert op3.sole_lateral == 0.013
    assert (op3.hip_order, op3.arm) == (HipOrder.YAW_ROLL_PITCH, ArmKind.PITCH_ROLL)
    human = load_proportions("human")
    assert (human.sole_lateral, human.hip_order, human.arm) == (0.0, HipOrder.ROLL_YAW_PITCH,
                                                                ArmKind.HUMAN)
    custom = load_proportions({"base": "op3", "thigh": 0.12, "name": "mine"})
    assert custom.thigh == 0.12 and custom.shin == 0.110 and custom.name == "mine"
    full = load_proportions({k: 0.1 for k in LENGTH_FIELDS})
    assert full.leg_length == pytest.approx(0.3)
    for bad, key in (("giant", "proportions"), ({"base": "op3", "tail": 0.1}, "tail"),
                     ({"base": "op3", "thigh": -1}, "thigh"), ({"thigh": 0.1}, "shin"),
                     ({"base": "op3", "shin": "long"}, "shin"),
                     ({"base": "op3", "hip_order": "pitch-first"}, "hip_order"),
                     ({"base": "op3", "arm": "tentacle"}, "arm"),
                     ({"base": "op3", "sole_lateral": 1.0}, "sole_lateral")):
        with pytest.raises(ConfigError) as err:
            load_proportions(bad)
        assert err.value.key == key


def test_a_shoulder_beyond_its_limit_is_held_there_and_the_warning_says_so():
    with pytest.warns(ReachWarning, match="shoulder held at its limit"):
        a = solve_arm((-0.3, 0.0, 0.3), P, "left", nearest=True)  # behind and above: -98 deg
    assert a.flexion == skeleton.JOINT_LIMITS["left_upper_arm.x"][0]
    with pytest.warns(ReachWarning, match="nearest reachable point"):
        solve_arm((0.0, 0.0, -2.0), P, "left", nearest=True)
