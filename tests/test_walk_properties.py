"""Properties every shipped walk must have (the issue's list), for the human body, the OP3
and the Bioloid example (the moods fitted to the robots' bodies keep every rule)."""

from pathlib import Path

import numpy as np
import pytest

from biped.servo.config import load_config
from biped.synthesis import skeleton
from biped.synthesis.keyframes import EXTREMA
from biped.synthesis.mood import mood_names
from biped.synthesis.walk import build_walk

IDX = skeleton.DOF_INDEX
CASES = [(m, p) for p in ("human", "op3", "bioloid") for m in mood_names()]
BIOLOID = Path(__file__).resolve().parents[1] / "config" / "examples" / "bioloid-ax12.yaml"


@pytest.fixture(scope="module", params=CASES, ids=lambda c: f"{c[0]}-{c[1]}")
def walk(request):
    mood, props = request.param
    return build_walk(mood, load_config(BIOLOID).proportions if props == "bioloid" else props)


def _fine(walk, n=2048, cycles=2):
    return walk.sample(np.arange(n * cycles) * walk.period_s / n)


def test_lowest_foot_point_on_the_ground_and_none_below(walk):
    f = _fine(walk)
    z = f.foot_points[:, :, 2]
    assert np.all(np.abs(z.min(axis=1)) < 1e-9)
    assert np.all(z > -1e-9)


def test_support_foot_does_not_slip(walk):
    n = 2048
    f = _fine(walk, n)
    # (anchor point, phase interval) of each support period
    for pt, lo, hi in ((2, 0.0, 0.25), (3, 0.25, 0.5), (0, 0.5, 0.75), (1, 0.75, 1.0)):
        sel = (f.phase >= lo) & (f.phase < hi) & (f.cycle == 0)
        xy = f.foot_points[sel, pt, :2]
        assert np.ptp(xy, axis=0).max() < 1e-4
    # and the whole support foot stays put while it is flat (recoil to passing)
    sel = (f.phase >= 0.125) & (f.phase <= 0.25) & (f.cycle == 0)
    assert np.ptp(f.foot_points[sel][:, 2:4, :], axis=0).max() < 1e-4


def test_pelvis_moves_continuously_and_advances_one_stride_per_cycle(walk):
    n = 4096
    f = _fine(walk, n, cycles=3)
    step = np.diff(f.pelvis_pos, axis=0)
    dt = walk.period_s / n
    # no jumps: never faster than 3x the mean speed between two samples
    assert np.abs(step[:, 0]).max() < 3 * walk.speed_mps * dt + 1e-12
    assert np.abs(step[:, 1:]).max() < 0.05 * walk.proportions.leg_length * 2 * np.pi / n * 10
    one = walk.sample(np.array([0.3, 0.3 + walk.period_s]))
    assert one.pelvis_pos[1, 0] - one.pelvis_pos[0, 0] == pytest.approx(walk.stride_m, abs=1e-9)
    assert walk.stride_m > 0 and walk.speed_mps == pytest.approx(walk.stride_m / walk.period_s)


def test_second_half_is_the_first_with_legs_swapped_and_pelvis_mirrored(walk):
    n = 256
    ph = np.arange(n // 2) / n
    a = walk.angles_at(ph)
    b = walk.angles_at(ph + 0.5)
    for dof in skeleton.DOFS:
        obj, axis = dof.split(".")
        if obj.startswith("right_") or obj.startswith("left_"):
            other = obj.replace("right_", "LEFT_").replace("left_", "right_").replace("LEFT_", "left_")
            assert np.allclose(b[:, IDX[dof]], a[:, IDX[f"{other}.{axis}"]], atol=1e-9), dof
        elif obj == "pelvis" and axis in "yz":
            assert np.allclose(b[:, IDX[dof]], -a[:, IDX[dof]], atol=1e-9), dof
        else:
            assert np.allclose(b[:, IDX[dof]], a[:, IDX[dof]], atol=1e-9), dof


def test_no_joint_beyond_its_limit(walk):
    f = _fine(walk, 1024, 1)
    lo = np.array([skeleton.JOINT_LIMITS[d][0] for d in skeleton.DOFS])
    hi = np.array([skeleton.JOINT_LIMITS[d][1] for d in skeleton.DOFS])
    assert np.all(f.angles >= lo - 1e-9) and np.all(f.angles <= hi + 1e-9)


def test_extrema_at_the_instants_of_figure_5(walk):
    n = 1024
    ph = np.arange(n) / n
    a = walk.angles_at(ph)
    for part, spec in EXTREMA.items():
        dof = part if part.startswith("pelvis") else f"right_{part}"
        v = a[:, IDX[dof]]
        for pos, kind in spec.items():
            i = pos * n // 8
            window = np.r_[i - n // 16:i + n // 16 + 1] % n
            if kind.endswith("max"):
                assert v[i] >= v[window].max() - 1e-9, (dof, pos, kind)
            else:
                assert v[i] <= v[window].min() + 1e-9, (dof, pos, kind)
            if kind == "max":
                assert v[i] >= v.max() - 1e-9, (dof, pos)
            if kind == "min":
                assert v[i] <= v.min() + 1e-9, (dof, pos)


def test_32_frames_per_cycle_and_100_hz_agree_on_common_instants(walk):
    # a cycle of 1.28 s (or 0.64 s) puts every 32nd-of-a-cycle instant on the 100 Hz grid
    period = 1.28 if walk.period_s > 0.9 else 0.64
    walk = build_walk(walk.mood, walk.proportions, interp=walk.interp, period_s=period)
    a = next(walk.sample_rate(32 / walk.period_s, cycles=4))
    b = next(walk.sample_rate(100.0, cycles=4))
    assert a.pattern is not None and b.pattern is not None  # the periodic (cached) path
    c = walk.sample(a.time_s)  # and the direct one
    assert np.allclose(c.angles, a.angles, atol=1e-9)
    assert np.allclose(c.pelvis_pos, a.pelvis_pos, atol=1e-9)
    common = np.intersect1d(np.round(a.time_s, 9), np.round(b.time_s, 9))
    assert len(common) == len(a.time_s)
    ia = np.searchsorted(np.round(a.time_s, 9), common)
    ib = np.searchsorted(np.round(b.time_s, 9), common)
    for field in ("angles", "pelvis_pos", "foot_points"):
        assert np.allclose(getattr(a, field)[ia], getattr(b, field)[ib], atol=1e-9), field
    assert np.array_equal(a.contact[ia], b.contact[ib])


def test_contact_flags_follow_the_support_periods(walk):
    f = _fine(walk, 512, 1)
    right, left = f.contact[:, 1], f.contact[:, 0]
    assert np.array_equal(right, f.phase <= 0.5)
    assert np.array_equal(left, (f.phase >= 0.5) | (f.phase == 0))
    assert np.all(right | left)  # never both feet in the air: a walk
    both = right & left
    assert set(np.round(f.phase[both], 9)) == {0.0, 0.5}  # both down at the extended positions


def test_hand_targets_reached_at_every_keyframe_within_1_mm(walk):
    from biped.synthesis.kinematics import OBJECT_INDEX, forward, hand_points

    f = walk.keyframe_poses()
    pos, rot = forward(f.angles, f.pelvis_pos, walk.proportions)
    hands = hand_points(pos, rot, walk.proportions)
    L = walk.proportions.arm_length
    for k in range(8):
        for i, side in enumerate(("left", "right")):
            own = side if k < 4 else ("right" if side == "left" else "left")
            target = np.array(walk.mood.hands[own][k % 4]) * L
            if k >= 4:
                target[1] = -target[1]  # the other arm's target, mirrored
            clav = OBJECT_INDEX[f"{side}_clavicle"]
            shoulder = pos[k, OBJECT_INDEX[f"{side}_upper_arm"]]
            local = rot[k, clav].T @ (hands[k, i] - shoulder)
            assert np.linalg.norm(local - target) < 1e-3, (side, k)


def test_keyframe_poses_are_the_keyframes(walk):
    f = walk.keyframe_poses()
    assert len(f) == 8
    assert np.allclose(f.phase, np.arange(8) / 8, atol=1e-12)
    assert np.allclose(f.angles, walk.keyframes.values, atol=1e-9)
    assert walk.dofs == skeleton.DOFS


def test_both_feet_down_at_extended_and_the_toes_flat_where_the_rules_say(walk):
    """Section 4: at extended both feet are on the ground (front heel, rear toe) and the rear
    toe lies flat; at anticipation the support toe lies flat on the ground, heel raised."""
    from biped.synthesis.kinematics import OBJECT_INDEX, forward

    f = walk.sample(np.array([0.0, 3 / 8]) * walk.period_s)
    z = f.foot_points[:, :, 2]  # [left heel, left toe, right heel, right toe]
    _, rot = forward(f.angles, f.pelvis_pos, walk.proportions)
    assert abs(z[0, 2]) < 1e-9 and abs(z[0, 1]) < 1e-9  # right heel and left toe tip down
    assert abs(rot[0, OBJECT_INDEX["left_toe"]][2, 0]) < 1e-9  # the rear toe flat
    assert abs(z[1, 3]) < 1e-9 and z[1, 2] > 0.01 * walk.proportions.leg_length
    assert abs(rot[1, OBJECT_INDEX["right_toe"]][2, 0]) < 1e-9  # the support toe flat


def test_a_uniformly_scaled_body_walks_the_same_walk_scaled():
    from dataclasses import replace

    from biped.synthesis.proportions import LENGTH_FIELDS, load_proportions

    human = load_proportions("human")
    half = replace(human, name="half-human", **{k: getattr(human, k) / 2 for k in LENGTH_FIELDS})
    a, b = build_walk("normal", human), build_walk("normal", half)
    assert b.stride_m == pytest.approx(a.stride_m / 2, rel=1e-9)
    assert b.period_s == pytest.approx(round(a.period_s * np.sqrt(0.5), 3))
    fa, fb = a.sample(np.arange(64) * a.period_s / 64), b.sample(np.arange(64) * b.period_s / 64)
    assert np.allclose(fa.angles, fb.angles, atol=1e-9)
    assert np.allclose(fa.foot_points / 2, fb.foot_points, atol=1e-9)
