"""biped.gait.planner / transitions: properties of the planned walk on the OP3 model.

Checked on the final joint angles (forward kinematics of what would be sent), not on the
planner's inputs: support sole flat and still, swing sole above the ground and landing
flat, double support as long as asked, the multi-body ZMP inside the support polygon with
the margin in every frame, periodic, within the OP3's limits, starting and ending at rest.
"""

import math

import numpy as np
import pytest

from biped.gait.errors import GaitParamError, GaitPlanError
from biped.gait.params import GaitParams, SwingShape
from biped.gait.planner import plan_gait
from biped.gait.rig import SIDES
from biped.gait.rotation import rpy_matrix
from biped.gait.servo import ServoModel
from biped.gait.sources import FD_STEP_S
from biped.gait.transitions import plan_walk

# The OP3's servo limits (degrees, servo angles; ROBOTIS OP3 e-Manual joint ranges, kept
# conservative against self-collision) and the XM430-W350's speed held well under.
OP3_LIMITS = {"r_hip_yaw": (-30, 30), "l_hip_yaw": (-30, 30), "r_hip_roll": (-10, 30),
              "l_hip_roll": (-30, 10), "r_hip_pitch": (-30, 90), "l_hip_pitch": (-90, 30),
              "r_knee": (-130, 0), "l_knee": (0, 130), "r_ank_pitch": (-35, 45),
              "l_ank_pitch": (-45, 35), "r_ank_roll": (-20, 25), "l_ank_roll": (-25, 20)}

PARAMS = {
    "normal": GaitParams(period_s=1.2, stride_m=0.08, step_height_m=0.012, crouch_m=0.02,
                         double_support=0.2, swing_pitch_deg=8, torso_pitch_deg=3,
                         torso_roll_deg=1, torso_yaw_deg=3, arm_swing_deg=12,
                         zmp_inset_m=0.015),
    "tired": GaitParams(period_s=1.6, stride_m=0.04, step_height_m=0.01, crouch_m=0.02,
                        double_support=0.4, swing_pitch_deg=5, torso_pitch_deg=10,
                        head_tilt_deg=15, arm_swing_deg=4, zmp_roll_m=0.01,
                        zmp_inset_m=0.015, swing_shape=SwingShape.PLATEAU),
    "brisk": GaitParams(period_s=1.0, stride_m=0.09, step_height_m=0.012, crouch_m=0.02,
                        double_support=0.15, swing_pitch_deg=6, arm_swing_deg=20,
                        elbow_deg=20, zmp_inset_m=0.01),
}


@pytest.fixture(scope="module")
def op3(op3_body):  # the body alone here (conftest's op3 is body and config)
    return op3_body


@pytest.fixture(scope="module")
def gaits(op3):
    return {name: plan_gait(op3, p, limits_deg=OP3_LIMITS, speed_limit_dps=240)
            for name, p in PARAMS.items()}


@pytest.fixture(scope="module")
def run(gaits):
    return plan_walk(gaits["normal"], 2)


def _soles(body, fr):
    """Sole poses (N, 2, 3), (N, 2, 3, 3) and all sole box corners' z (N, 2, C) from the
    frames' own joint angles and torso pose."""
    r = np.radians(fr.torso_rpy_deg)
    frames = body.forward(np.radians(fr.angles_deg), fr.torso_pos,
                          rpy_matrix(r[:, 0], r[:, 1], r[:, 2]))
    pos, rot, low = [], [], []
    for s in SIDES:
        sole = body.legs[s].sole
        p, m = body.sole_pose(frames, sole)
        pos.append(p)
        rot.append(m)
        low.append(body.sole_corners_world(frames, sole)[..., 2])
    return np.stack(pos, 1), np.stack(rot, 1), np.stack(low, 1), frames


@pytest.mark.parametrize("name", list(PARAMS))
def test_support_soles_are_flat_and_still_swing_soles_above_the_ground(op3, gaits, name):
    g = gaits[name]
    T = g.period_s
    t = np.arange(0.0, 2 * T, 1 / 211.0)  # an odd rate: the curves, not a grid
    fr = g.sample(t, with_zmp=False)
    pos, rot, low, _ = _soles(op3, fr)
    down = fr.contact
    assert np.allclose(pos, fr.foot_pos, atol=1e-8)  # the angles put the soles as planned
    assert np.abs(low[down]).max() < 1e-8  # a sole on the ground: every corner at z = 0
    assert np.abs(rot[down] - np.eye(3)).max() < 1e-8  # level, facing forward
    assert low[~down].min() > -1e-9  # a swing sole: every corner above the ground
    assert (pos[~down][:, 2] > 0).all()
    # not slipping: while down, each foot stays where it landed
    for k in range(2):
        d = down[:, k]
        starts = np.flatnonzero(d & ~np.roll(d, 1))
        for s0 in starts:
            e = s0
            while e + 1 < len(t) and d[e + 1]:
                e += 1
            assert np.ptp(pos[s0:e + 1, k, :2], axis=0).max() < 1e-9
    # the swing sole's lowest point (the toe when pitched toe down) rises to the step height
    lowest = low.min(axis=2)
    assert lowest.max() == pytest.approx(g.params.step_height_m, abs=2e-4)


@pytest.mark.parametrize("name", list(PARAMS))
def test_the_swing_sole_lifts_and_lands_flat_and_softly(gaits, name):
    g = gaits[name]
    p = g.params
    T, d = p.period_s, p.double_support / 2
    for t_land, k in ((T, 1), (0.5 * T, 0)):  # right strikes at phase 0, left at 0.5
        for t_event in (t_land, t_land - 0.5 * T + d * T):  # strike, and the lift-off
            h = 1e-4
            fr = g.sample(np.array([t_event - h, t_event, t_event + h]), with_zmp=False)
            z = fr.foot_pos[:, k, 2]
            assert np.abs(z).max() < 1e-9  # third-order contact: z, z', z'' all 0
            assert np.abs(fr.foot_pitch_deg[:, k]).max() < 1e-6  # 0.1 ms away: ~(s^3)
            vx = (fr.foot_pos[2, k, 0] - fr.foot_pos[0, k, 0]) / (2 * h)
            assert abs(vx) < 1e-6


@pytest.mark.parametrize("ramp", [0.1, 0.2, 0.4])
def test_a_ramped_swing_starts_and_ends_at_rest_and_cruises_below_minimum_jerks_top_speed(ramp):
    from biped.gait.footsteps import minimum_jerk, swing_advance

    s = np.linspace(0.0, 1.0, 20001)
    x = swing_advance(s, ramp)
    v = np.gradient(x, s)
    a = np.gradient(v, s)
    assert x[0] == 0.0 and x[-1] == pytest.approx(1.0) and np.all(np.diff(x) >= 0)
    assert abs(v[0]) < 1e-3 and abs(v[-1]) < 1e-3 and abs(a[1]) < 0.1 and abs(a[-2]) < 0.1
    assert v.max() == pytest.approx(1.0 / (1.0 - ramp), rel=1e-3)
    assert v.max() < 1.875  # minimum jerk's top speed: 30 s^2 (1 - s)^2 at s = 1/2
    np.testing.assert_allclose(x + x[::-1], 1.0, atol=1e-12)  # as fast off as on
    np.testing.assert_array_equal(swing_advance(s, 0.0), minimum_jerk(s))


@pytest.mark.parametrize("name", list(PARAMS))
def test_both_feet_are_down_for_the_double_support_share(gaits, name):
    g = gaits[name]
    n = 600
    fr = g.sample((np.arange(n) + 0.5) * g.period_s / n, with_zmp=False)
    both = fr.contact.all(axis=1).mean()
    assert both == pytest.approx(g.params.double_support, abs=2.0 / n)
    assert fr.contact.any(axis=1).all()  # never both in the air


@pytest.mark.parametrize("name", list(PARAMS))
def test_multibody_zmp_keeps_the_margin_in_every_frame(op3, gaits, name):
    g = gaits[name]
    fr = g.sample(np.arange(0.0, g.period_s, 1 / 137.0))
    assert fr.zmp_margin_m.min() >= g.params.zmp_margin_m
    assert g.checks.min_zmp_margin_m >= g.params.zmp_margin_m
    # the second stage makes the multi-body ZMP follow the reference
    assert np.abs(fr.zmp - fr.zmp_plan).max() < 1e-3
    # the torso is placed so the whole-body COM is the planned one
    assert np.abs(fr.com[:, :2] - fr.com_plan[:, :2]).max() < 1e-9
    for i in (0, len(fr) // 3):
        poly = fr.support[i]
        assert len(poly) >= 4


@pytest.mark.parametrize("name", list(PARAMS))
def test_the_walk_is_periodic_and_advances_a_stride_per_cycle(gaits, name):
    g = gaits[name]
    t = np.linspace(0.0, g.period_s, 17)
    a = g.sample(t, with_zmp=False)
    b = g.sample(t + 3 * g.period_s, with_zmp=False)
    assert np.abs(a.angles_deg - b.angles_deg).max() < 1e-7
    shift = np.array([3 * g.stride_m, 0.0, 0.0])
    assert np.abs(b.torso_pos - a.torso_pos - shift).max() < 1e-9
    assert np.abs(b.foot_pos - a.foot_pos - shift).max() < 1e-9
    assert np.array_equal(a.phase, b.phase) or np.abs(a.phase - b.phase).max() < 1e-12


def test_any_rate_samples_the_same_curves(gaits):
    g = gaits["normal"]
    a = g.sample(np.arange(0, 50) / 100.0, with_zmp=False)
    b = g.sample(np.arange(0, 63) / 125.0, with_zmp=False)
    # 100 Hz and 125 Hz share every 40 ms
    assert np.abs(a.angles_deg[::4] - b.angles_deg[::5][:len(a.angles_deg[::4])]).max() < 1e-9


@pytest.mark.parametrize("name", list(PARAMS))
def test_joint_limits_and_speeds_are_held(gaits, name):
    c = gaits[name].checks
    assert c.within_limits, str(c)
    assert c.max_speed_dps < 240 * 0.95, str(c)


def test_the_upper_body_follows_the_parameters(op3, gaits):
    g = gaits["normal"]
    p = g.params
    T = g.period_s
    fr = g.sample(np.array([0.0, 0.5 * T]), with_zmp=False)
    # arms hang at the abduction asked, the left forward when the right foot strikes
    assert fr.angle("r_sho_roll")[0] == pytest.approx(-(90 - p.arm_abduction_deg))
    assert fr.angle("l_sho_roll")[0] == pytest.approx(90 - p.arm_abduction_deg)
    # forward: r_sho_pitch positive, l_sho_pitch negative (their axes are -y / +y)
    assert fr.angle("r_sho_pitch")[0] == pytest.approx(-p.arm_swing_deg)
    assert fr.angle("l_sho_pitch")[0] == pytest.approx(-p.arm_swing_deg)
    assert fr.angle("r_sho_pitch")[1] == pytest.approx(p.arm_swing_deg)
    # the pelvis turns with the leading leg and leans by the pitch asked
    assert fr.torso_rpy_deg[0, 2] == pytest.approx(p.torso_yaw_deg)
    assert fr.torso_rpy_deg[1, 2] == pytest.approx(-p.torso_yaw_deg)
    assert fr.torso_rpy_deg[:, 1] == pytest.approx([p.torso_pitch_deg] * 2)
    tired = gaits["tired"].sample(np.zeros(1), with_zmp=False)
    # chin down is a turn about +y; head_tilt's axis is -y
    assert tired.angle("head_tilt")[0] == pytest.approx(-15.0)


def test_it_starts_and_stops_at_rest_and_keeps_the_margin(op3, run):
    p = run.gait.params
    assert run.checks.min_zmp_margin_m >= p.zmp_margin_m
    assert run.checks.within_limits, str(run.checks)
    h = 0.002
    end = run.duration_s
    for t0, still in ((0.0, slice(0, 3)), (end, slice(2, 5))):
        fr = run.sample(np.array([t0 - 2 * h, t0 - h, t0, t0 + h, t0 + 2 * h]))
        # standing still before the start and after the end, and starting and ending with
        # zero speed and acceleration (2 ms away the pose has moved by less than 1e-5 deg)
        assert np.abs(np.diff(fr.angles_deg[still], axis=0)).max() < 1e-12
        assert np.abs(np.diff(fr.angles_deg, axis=0)).max() < 1e-5
        assert fr.contact.all()
        assert np.abs(fr.com[:, :2] - fr.zmp).max() < 1e-7  # static: ZMP under the COM
        mid = fr.foot_pos[2, :, :2].mean(axis=0)
        assert np.abs(fr.com[2, :2] - mid).max() < 1e-9  # COM over the middle of the soles
        assert fr.foot_pos[2, 0, 0] == pytest.approx(fr.foot_pos[2, 1, 0])  # side by side
    start = run.sample(np.zeros(1), with_zmp=False)
    stop = run.sample(np.array([end]), with_zmp=False)
    assert np.abs(start.angles_deg - stop.angles_deg).max() < 1e-6  # the same pose
    assert stop.foot_pos[0, 0, 0] == pytest.approx(run.planned_advance_m)
    # the walk joins the cycle without a jump: fine samples across both junctions
    for u in (run.start_end, run.stop_at):
        t = u + np.linspace(-0.02, 0.02, 41)
        fr = run.sample(t, with_zmp=False)
        assert np.abs(np.diff(fr.angles_deg, axis=0)).max() < 0.5
        assert np.abs(np.diff(fr.com[:, :2], axis=0)).max() < 1e-3


def test_the_whole_walk_keeps_the_zmp_inside_at_an_odd_rate(run):
    fr = run.sample(np.arange(-0.1, run.duration_s + 0.1, 1 / 97.0))
    assert fr.zmp_margin_m.min() >= run.gait.params.zmp_margin_m
    assert np.abs(fr.zmp - fr.zmp_plan).max() < 1e-3
    assert fr.contact.any(axis=1).all()


@pytest.mark.parametrize("key,value,rule", [
    ("period_s", 0.0, "must be > 0"),
    ("double_support", 0.9, "valid: 0.02 .. 0.8"),
    ("crouch_m", 0.0, "straight knees are singular"),
    ("stride_m", float("nan"), "must be a finite number"),
    ("swing_shape", "zigzag", "valid: bump, plateau"),
])
def test_bad_parameters_are_one_line_naming_the_key(key, value, rule):
    with pytest.raises(GaitParamError) as e:
        GaitParams(**{key: value})
    assert str(e.value).startswith(f"{key}: ") and rule in str(e.value)


def test_plans_that_cannot_be_balanced_or_reached_are_refused(op3, gaits):
    with pytest.raises(GaitPlanError, match="reach"):
        plan_gait(op3, GaitParams(stride_m=0.5, crouch_m=0.01))
    with pytest.raises(GaitPlanError, match="zmp_margin_m"):
        plan_gait(op3, GaitParams(zmp_margin_m=0.05))
    with pytest.raises(GaitPlanError, match="cycles"):
        plan_walk(gaits["normal"], 1)


def test_sample_rate_yields_the_same_frames_in_chunks(gaits, run):
    g = gaits["normal"]
    chunks = list(g.sample_rate(125.0, cycles=1.0, chunk=64, with_zmp=False))
    assert [len(c) for c in chunks] == [64, 64, 22]
    t = np.concatenate([c.time_s for c in chunks])
    assert np.array_equal(t, np.arange(150) / 125.0)
    whole = g.sample(t, with_zmp=False)
    assert np.array_equal(np.concatenate([c.angles_deg for c in chunks]), whole.angles_deg)
    frames = list(run.sample_rate(50.0, chunk=1000, with_zmp=False))
    assert frames[0].time_s[-1] == pytest.approx(math.floor(run.duration_s * 50) / 50)
    assert np.array_equal(frames[0].angles_deg[0], run.start_pose_deg)
    assert np.abs(run.start_pose_deg - run.end_pose_deg).max() < 1e-6


def test_servo_commands_add_the_sag_and_lag_of_the_planned_load(gaits):
    """With a servo model the frames carry the joint torques of the motion and commands
    u = q + (tau + b q' + J q'') / k; a stiffer servo needs less correction."""
    g = gaits["normal"]
    t = np.linspace(0.1, 1.0, 10)
    h = FD_STEP_S  # the planner's own central differences
    soft = ServoModel(21.1, 1.084, 0.045)
    fr = g.sample(t, servo=soft)
    lo = g.sample(t - h, with_zmp=False).angles_deg
    hi = g.sample(t + h, with_zmp=False).angles_deg
    qd = np.radians(hi - lo) / (2 * h)
    qdd = np.radians(hi - 2 * fr.angles_deg + lo) / (h * h)
    expect = fr.angles_deg + np.degrees((fr.torque_nm + 1.084 * qd + 0.045 * qdd) / 21.1)
    assert np.abs(fr.command_deg - expect).max() < 1e-6
    # the support knee carries the body: a torque of the order of m g times a lever
    knee = fr.joint_names.index("r_knee")
    assert 0.3 < np.abs(fr.torque_nm[:, knee]).max() < 4.1
    stiff = g.sample(t, servo=ServoModel(2100.0))
    assert np.abs(stiff.command_deg - stiff.angles_deg).max() < 0.05
    assert g.sample(t, with_zmp=False).command_deg is None


def test_arm_and_head_curves_are_followed_and_balanced(op3):
    """Joint curves of the phase drive the arms and head; the planner balances their mass
    (the multi-body ZMP still follows its reference), and they fade to their mean when
    standing."""
    from biped.gait.curves import JointCurves

    ph = np.arange(64) / 64
    swing = np.column_stack([35 * np.cos(2 * np.pi * ph), -35 * np.cos(2 * np.pi * ph),
                             np.full(64, -10.0)])
    cur = JointCurves.fit(("r_sho_pitch", "l_sho_pitch", "head_tilt"), swing)
    base = GaitParams(period_s=1.2, stride_m=0.06, zmp_inset_m=0.015)
    import dataclasses

    g = plan_gait(op3, dataclasses.replace(base, upper=cur))
    plain = plan_gait(op3, base)
    t = np.linspace(0.0, g.period_s, 50, endpoint=False)
    fr = g.sample(t)
    want = cur.at(t / g.period_s)
    for k, name in enumerate(cur.joints):
        assert np.abs(fr.angle(name) - want[:, k]).max() < 1e-9
    assert np.abs(fr.zmp - fr.zmp_plan).max() < 1e-3
    assert fr.zmp_margin_m.min() >= base.zmp_margin_m
    # the arms' swing moves the torso: the same footsteps, another torso path
    other = plain.sample(t, with_zmp=False)
    assert np.abs(fr.torso_pos - other.torso_pos).max() > 1e-3
    run = plan_walk(g, 2)
    stand = run.sample(np.array([0.0, run.duration_s]), with_zmp=False)
    for k, name in enumerate(cur.joints):
        assert stand.angle(name) == pytest.approx([cur.mean_deg[k]] * 2, abs=1e-9)
    with pytest.raises(GaitPlanError, match="upper: 'r_knee' is a leg joint"):
        plan_gait(op3, dataclasses.replace(base, upper=JointCurves.fit(("r_knee",),
                                                                     swing[:, :1])))
