"""ServoMap: known positions, signs, clamps and their report, slew limiting that continues
across calls, properties over wild trajectories, and the servo CSV header."""

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from biped.synthesis import skeleton
from biped.errors import InputError
from biped.servo.config import load_config
from biped.servo.mapping import ServoMap, servo_csv_header

ROOT = Path(__file__).resolve().parents[1]
OP3 = load_config(ROOT / "config" / "servos.yaml")
AX12 = load_config(ROOT / "config" / "examples" / "bioloid-ax12.yaml")
D = skeleton.DOF_INDEX
NDOF = len(skeleton.DOFS)
NO_SLEW = 1e-3  # Hz: frames so far apart that no speed limit binds


def frame(**deg) -> np.ndarray:
    a = np.zeros(NDOF)
    for k, v in deg.items():
        a[D[k.replace("__", ".")]] = v
    return a


def col(smap: ServoMap, joint: str) -> int:
    return smap.joints.index(joint)


def test_known_positions_op3():
    m = ServoMap(OP3)
    zero = m.map(np.zeros(NDOF), rate_hz=125)
    # the skeleton's zero hangs the arms: the OP3's shoulder rolls at -90 / +90 deg (its
    # home pose, every servo at 2048, holds them out sideways)
    hanging = {"r_sho_roll": 2048 - 1024, "l_sho_roll": 2048 + 1024}
    assert zero.position.tolist() == [hanging.get(j, 2048) for j in m.joints]
    r = m.map(frame(right_thigh__x=90, left_thigh__x=90), rate_hz=125)
    assert r.position[col(m, "r_hip_pitch")] == 3072  # +90 deg
    assert r.position[col(m, "l_hip_pitch")] == 1024  # -90 deg: mirrored
    k = m.map(frame(right_shin__x=45, left_shin__x=45), rate_hz=125)
    assert k.deg[col(m, "l_knee")] == 45 and k.deg[col(m, "r_knee")] == -45
    assert k.position[col(m, "l_knee")] == 2048 + 512


def test_known_positions_ax12():
    m = ServoMap(AX12)
    r = m.map(np.zeros(NDOF), rate_hz=100)
    assert r.position.tolist() == [512] * 18
    r = m.map(frame(right_thigh__x=30), rate_hz=100)
    assert r.position[col(m, "r_hip_pitch")] == 512 + round(30 * 1024 / 300)


def test_same_code_for_one_frame_and_trajectory():
    m = ServoMap(OP3)
    rng = np.random.default_rng(1)
    traj = rng.uniform(-20, 20, size=(50, NDOF))
    whole = m.map(traj, rate_hz=NO_SLEW)
    for i in (0, 17, 49):
        one = m.map(traj[i], rate_hz=NO_SLEW)
        assert one.position.shape == (20,)
        np.testing.assert_array_equal(one.position, whole.position[i])
        np.testing.assert_array_equal(one.deg, whole.deg[i])


def test_effective_limits_are_the_intersection():
    m = ServoMap(OP3)
    # the robot's own: the config's min/max within the model's range
    for i, s in enumerate(OP3.servos):
        assert m.lower_deg[i] == max(s.min_deg, s.model.min_deg)
        assert m.upper_deg[i] == min(s.max_deg, s.model.max_deg)
    # skeleton angles: those within the skeleton's range of the dof too
    i = col(m, "head_pan")  # config -60..60, skeleton head.z -35..35
    assert (m.lower_deg[i], m.upper_deg[i]) == (-60.0, 60.0)
    assert (m.skeleton_lower_deg[i], m.skeleton_upper_deg[i]) == (-35.0, 35.0)
    i = col(m, "r_ank_pitch")  # config -70..28, skeleton heel.x -50..30 with sign -1 -> -30..50
    assert (m.lower_deg[i], m.upper_deg[i]) == (-70.0, 28.0)
    assert (m.skeleton_lower_deg[i], m.skeleton_upper_deg[i]) == (-30.0, 28.0)
    i = col(m, "r_hip_pitch")  # config -28..90, skeleton thigh.x -30..125
    assert (m.skeleton_lower_deg[i], m.skeleton_upper_deg[i]) == (-28.0, 90.0)
    assert m.lower_position[i] == 2048 - round(28 * 4096 / 360) and m.upper_position[i] == 3072


def test_the_robot_gaits_commands_keep_the_robots_limits_not_the_skeletons():
    """map_joints takes the robot's own angles: an ankle dorsiflexed 50 deg (beyond the
    human heel.x range's 30, within the OP3's 70) passes; map (skeleton angles, the
    paper's walk) still holds heel.x to the human 30."""
    m = ServoMap(OP3)
    r, l = col(m, "r_ank_pitch"), col(m, "l_ank_pitch")
    want = np.zeros(20)
    want[r], want[l] = -50.0, 50.0  # 50 deg toes-up, both feet (r sign -1)
    got = m.map_joints(want, rate_hz=NO_SLEW)
    assert got.deg[r] == -50.0 and got.deg[l] == 50.0 and not got.any_clamped
    want[r], want[l] = -75.0, 75.0  # beyond the config's 70: clamped there
    got = m.map_joints(want, rate_hz=NO_SLEW)
    assert got.deg[r] == -70.0 and got.deg[l] == 70.0
    assert got.excess_deg[r] == pytest.approx(5.0) and got.excess_deg[l] == pytest.approx(5.0)
    paper = m.map(frame(right_heel__x=50, left_heel__x=50), rate_hz=NO_SLEW)
    assert paper.deg[r] == -30.0 and paper.deg[l] == 30.0
    assert paper.clamped[r] and paper.excess_deg[r] == pytest.approx(20.0)
    # and toes-down the config's 28 binds both (the skeleton's 50 is wider)
    paper = m.map(frame(right_heel__x=-40), rate_hz=NO_SLEW)
    assert paper.deg[r] == 28.0 and paper.excess_deg[r] == pytest.approx(12.0)


def test_clamps_are_counted_with_the_largest_excess():
    m = ServoMap(OP3)
    traj = np.zeros((6, NDOF))
    traj[:, D["right_thigh.x"]] = [0, 95, 120, 110, 50, 0]  # limit 90
    traj[:, D["left_heel.y"]] = [0, 0, 0, 0, 0, -40]  # l_ank_roll = +40 > 20
    r = m.map(traj, rate_hz=NO_SLEW)
    i = col(m, "r_hip_pitch")
    assert r.clamped[:, i].tolist() == [False, True, True, True, False, False]
    assert r.deg[:, i].max() == 90.0
    rep = m.report["r_hip_pitch"]
    assert rep.clamped_frames == 3 and rep.largest_excess_deg == pytest.approx(30.0)
    assert m.report["l_ank_roll"].clamped_frames == 1
    assert m.report["l_ank_roll"].largest_excess_deg == pytest.approx(20.0)
    assert m.report["r_knee"].clamped_frames == 0
    # the report accumulates over calls
    m.map(frame(right_thigh__x=124), rate_hz=NO_SLEW)
    assert m.report["r_hip_pitch"].clamped_frames == 4
    assert m.report["r_hip_pitch"].largest_excess_deg == pytest.approx(34.0)
    lines = m.report_lines()
    assert any(line.startswith("r_hip_pitch: clamped in 4 frame(s)") for line in lines)
    assert len(lines) == 2
    m.reset_report()
    assert m.report_lines() == []


def test_slew_limit_and_report():
    m = ServoMap(OP3)
    rate = 100.0
    step = 240.0 / rate  # deg per frame
    traj = np.zeros((10, NDOF))
    traj[1:, D["right_thigh.x"]] = 20.0
    r = m.map(traj, rate_hz=rate)
    i = col(m, "r_hip_pitch")
    np.testing.assert_allclose(r.deg[:, i], [0, 2.4, 4.8, 7.2, 9.6, 12, 14.4, 16.8, 19.2, 20])
    assert r.slewed[:, i].tolist() == [False] + [True] * 8 + [False]
    assert r.any_slewed and not r.any_clamped
    rep = m.report["r_hip_pitch"]
    assert rep.slewed_frames == 8 and rep.largest_lag_deg == pytest.approx(20 - step)
    assert "slowed to its speed limit (240 deg/s) in 8 frame(s), up to 17.60 deg behind" in str(rep)


def test_the_robot_gaits_commands_are_slewed_at_the_lead_allowance_not_the_servo_speed():
    """A robot-gait command leads its servo (biped.gait.servo): map_joints cuts it at
    COMMAND_LEAD times the speed limit; the paper's skeleton angles keep the limit itself."""
    from biped.servo.mapping import COMMAND_LEAD

    m = ServoMap(OP3)
    rate = 100.0
    i = col(m, "r_hip_pitch")
    want = np.tile(m.rest_deg, (6, 1))
    want[1:, i] += 30.0
    got = m.map_joints(want, rate_hz=rate)
    lead = COMMAND_LEAD * 240.0 / rate
    assert COMMAND_LEAD > 1.0
    np.testing.assert_allclose(np.diff(got.deg[:, i]), [lead, lead, lead, lead, 30 - 4 * lead])
    assert got.slewed[:, i].tolist() == [False, True, True, True, True, False]
    # the report names the limit that cut them
    assert str(m.report["r_hip_pitch"]).startswith(
        f"r_hip_pitch: slowed to its commands' slew limit ({COMMAND_LEAD * 240:g} deg/s: "
        f"{COMMAND_LEAD:g} x its speed limit) in 4 frame(s)")
    traj = np.zeros((3, NDOF))
    traj[1:, D["right_thigh.x"]] = 20.0
    assert np.diff(m.map(traj, rate_hz=rate).deg[:, i])[0] == pytest.approx(240.0 / rate)


def test_previous_deg_slews_the_first_frame_and_is_clipped_into_limits():
    m = ServoMap(OP3)
    i = col(m, "r_hip_pitch")
    prev = np.zeros(20)
    prev[i] = 150.0  # outside its limit 90: taken as 90
    r = m.map(np.zeros(NDOF), rate_hz=100, previous_deg=prev)
    assert r.deg[i] == pytest.approx(90 - 2.4)
    assert r.slewed[i]
    with pytest.raises(InputError, match="previous_deg"):
        m.map(np.zeros(NDOF), rate_hz=100, previous_deg=np.zeros(3))


def test_bad_input_is_rejected_clearly():
    m = ServoMap(OP3)
    bad = np.zeros((4, NDOF))
    bad[2, D["left_shin.x"]] = np.nan
    with pytest.raises(InputError, match="left_shin.x is nan at frame 2"):
        m.map(bad, rate_hz=100)
    bad[2, D["left_shin.x"]] = np.inf
    with pytest.raises(InputError, match="left_shin.x is inf at frame 2"):
        m.map(bad, rate_hz=100)
    with pytest.raises(InputError, match=r"valid: \(N, 55\)"):
        m.map(np.zeros((3, 54)), rate_hz=100)
    for rate in (0, -5, float("nan")):
        with pytest.raises(InputError, match="frame rate"):
            m.map(np.zeros(NDOF), rate_hz=rate)
    # a NaN in a dof no servo follows does not matter to the robot
    ok = np.zeros(NDOF)
    ok[D["right_toe.x"]] = np.nan
    assert m.map(ok, rate_hz=100).position.tolist() == m.map(np.zeros(NDOF), rate_hz=100).position.tolist()


def test_positions_back_to_degrees_for_telemetry():
    for cfg in (OP3, AX12):
        m = ServoMap(cfg)
        pos = m.rest_position
        back = m.positions_to_degrees(pos)
        steps = np.array([s.model.deg_per_step for s in cfg.servos])
        assert np.all(np.abs(back - m.rest_deg) <= steps / 2 + 1e-9)
        np.testing.assert_array_equal(m.degrees_to_positions(back), pos)
        np.testing.assert_allclose(m.dof_degrees(m.joint_degrees(
            frame(right_thigh__x=12.5)))[col(m, "r_hip_pitch")], 12.5)


def test_servo_csv_header():
    cols = servo_csv_header(OP3.servos)
    assert cols[:5] == ["time_s", "cycle", "phase", "r_sho_pitch.deg", "r_sho_pitch.steps"]
    assert cols[-2:] == ["head_tilt.deg", "head_tilt.steps"]
    assert len(cols) == 3 + 2 * 20
    assert servo_csv_header(AX12.servos, leading=())[0] == "r_sho_pitch.deg"


# --- properties ----------------------------------------------------------------------------

wild = st.one_of(st.floats(-1e6, 1e6, allow_nan=False), st.sampled_from([-1e300, 1e300, 0.0]))


@settings(max_examples=60, deadline=None)
@given(cfg=st.sampled_from([OP3, AX12]),
       traj=hnp.arrays(np.float64, st.tuples(st.integers(1, 40), st.just(NDOF)), elements=wild),
       rate=st.floats(10.0, 1000.0),
       prev=st.one_of(st.none(), st.floats(-400, 400)))
def test_any_trajectory_stays_within_limits_and_speed(cfg, traj, rate, prev):
    m = ServoMap(cfg)
    previous = None if prev is None else np.full(len(cfg.servos), prev)
    r = m.map(traj, rate_hz=rate, previous_deg=previous)
    lo = np.array([s.min_position for s in cfg.servos])
    hi = np.array([s.max_position for s in cfg.servos])
    assert np.all(r.position >= lo) and np.all(r.position <= hi)
    mins = np.array([s.model.min_position for s in cfg.servos])
    maxs = np.array([s.model.max_position for s in cfg.servos])
    assert np.all(r.position >= mins) and np.all(r.position <= maxs)
    lower, upper = m.skeleton_lower_deg, m.skeleton_upper_deg  # skeleton angles: map()
    assert np.all(lower >= m.lower_deg) and np.all(upper <= m.upper_deg)
    assert np.all(r.deg >= lower) and np.all(r.deg <= upper)
    step = m.speed_limit_dps / rate
    seq = r.deg if previous is None else np.vstack([np.clip(previous, lower, upper), r.deg])
    assert np.all(np.abs(np.diff(seq, axis=0)) <= step + 1e-9)
    # in steps: the same bound plus at most one step of rounding
    steps_per_frame = np.array([s.model.resolution / s.model.range_deg for s in cfg.servos]) * step
    pseq = m.degrees_to_positions(seq)
    assert np.all(np.abs(np.diff(pseq, axis=0)) <= np.ceil(steps_per_frame) + 1)


@settings(max_examples=60, deadline=None)
@given(traj=hnp.arrays(np.float64, st.tuples(st.integers(2, 60), st.just(NDOF)),
                       elements=st.floats(-200, 200)),
       cuts=st.lists(st.integers(1, 59), max_size=5), rate=st.floats(20, 500))
def test_frame_by_frame_chunked_and_whole_agree(traj, cuts, rate):
    whole = ServoMap(OP3).map(traj, rate_hz=rate)
    # chunk by chunk
    m = ServoMap(OP3)
    bounds = sorted({c for c in cuts if c < len(traj)} | {0, len(traj)})
    prev, parts = None, []
    for a, b in zip(bounds, bounds[1:]):
        r = m.map(traj[a:b], rate_hz=rate, previous_deg=prev)
        parts.append(r)
        prev = r.last_deg
    np.testing.assert_array_equal(np.vstack([p.deg for p in parts]), whole.deg)
    np.testing.assert_array_equal(np.vstack([p.position for p in parts]), whole.position)
    np.testing.assert_array_equal(np.vstack([p.slewed for p in parts]), whole.slewed)
    # frame by frame
    f = ServoMap(OP3)
    prev = None
    for i in range(len(traj)):
        r = f.map(traj[i], rate_hz=rate, previous_deg=prev)
        np.testing.assert_array_equal(r.deg, whole.deg[i])
        np.testing.assert_array_equal(r.position, whole.position[i])
        prev = r.last_deg
    assert f.report == m.report


@settings(max_examples=100, deadline=None)
@given(cfg=st.sampled_from([OP3, AX12]), data=st.data())
def test_round_trip_within_one_step(cfg, data):
    m = ServoMap(cfg)
    deg = np.array([data.draw(st.floats(m.lower_deg[i], m.upper_deg[i]))
                    for i in range(len(cfg.servos))])
    pos = m.degrees_to_positions(deg)
    back = m.positions_to_degrees(pos)
    steps = np.array([s.model.deg_per_step for s in cfg.servos])
    assert np.all(np.abs(back - deg) <= steps / 2 + 1e-9)


def test_each_mapped_frame_carries_its_own_clamps_and_a_tally_adds_only_the_frames_given():
    """A caller that maps ahead (biped play) counts only the frames it sends."""
    from biped.servo.mapping import LimitTally

    m = ServoMap(OP3)
    rate = 100.0
    traj = np.zeros((8, NDOF))
    traj[:, D["right_thigh.x"]] = [0, 20, 20, 95, 120, 0, 0, 0]  # slowed, then clamped at 90
    r = m.map(traj, rate_hz=rate)
    i = col(m, "r_hip_pitch")
    assert r.excess_deg[:, i].tolist() == pytest.approx([0, 0, 0, 5, 30, 0, 0, 0])
    assert np.all((r.lag_deg > 0) == r.slewed) and np.all((r.excess_deg > 0) == r.clamped)
    tally = LimitTally(m.joints, m.speed_limit_dps)
    sent = [0, 1, 4]
    for k in sent:
        one = r.frame(k)
        assert one.deg.shape == (20,) and one.clamped[i] == r.clamped[k, i]
        tally.add(one)
    rep = tally.report["r_hip_pitch"]
    assert rep.clamped_frames == int(r.clamped[sent, i].sum()) == 1
    assert rep.largest_excess_deg == pytest.approx(30.0)
    assert rep.slewed_frames == int(r.slewed[sent, i].sum())
    assert rep.largest_lag_deg == pytest.approx(r.lag_deg[sent, i].max())
    assert tally.clamped_total == int(r.clamped[sent].sum())
    # the map's own tally holds every frame it mapped, sent or not
    assert m.report["r_hip_pitch"].clamped_frames == int(r.clamped[:, i].sum()) == 2
    tally.reset()
    assert tally.lines() == [] and tally.clamped_total == 0
