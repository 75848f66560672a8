"""biped play on the in-process emulated bus, fast mode (virtual clock), no timing asserts."""

from __future__ import annotations

import csv
import io
import os
import signal

from biped.emulator.engine.chain import imu_devices
import numpy as np
import pytest

from biped.emulator import EmulatedChain, EmulatedServo, Faults
from biped.errors import HardwareError, PortError, ServoMismatchError, ServoTimeoutError
from biped.play.clock import VirtualClock
from biped.play.protocols import PlayableWalk, ServoBus
from biped.play.session import PlayRequest, play
from biped.servo.config import load_config
from biped.servo.mapping import ServoMap

RATE = 125.0


def _emulated(config, clock, *, positions=None, faults=None):
    servos = [EmulatedServo(s.id, s.model, position=None if positions is None else int(positions[i]))
              for i, s in enumerate(config.servos)]
    return EmulatedChain(servos, protocol=config.bus.protocol, baudrate=config.bus.baudrate,
                       clock=clock, faults=faults, devices=imu_devices(config))


def _play(config, tmp_path, *, emu=None, clock=None, on_frame=None, **kw):
    clock = clock or VirtualClock(0.0)
    emu = emu or _emulated(config, clock)
    kw.setdefault("mood", "normal")
    kw.setdefault("cycles", 2)
    kw.setdefault("speed", 1.0)  # the mood's own tempo: the expected goals are sampled at it
    kw.setdefault("gait", "paper")  # ... from the paper's walk (the robot gait: test_play_gait)
    # the test's own virtual clock: nothing waits, and a walk may go on until a hook or a
    # fault ends it (`fast`, the command line's no-waiting, insists on an end)
    req = PlayRequest(dry_run=True, rate_hz=RATE, telemetry=tmp_path / "t.csv",
                      config=config.path, **kw)
    out, err = io.StringIO(), io.StringIO()
    result = play(req, out=out, err=err, emulated=emu, clock=clock, on_frame=on_frame)
    return result, emu, out.getvalue(), err.getvalue()


def _rows(tmp_path):
    path = tmp_path / "t.csv"
    assert path.exists() and not (tmp_path / "t.csv.partial").exists()
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def _assert_telemetry_whole(tmp_path, result, config):
    rows = _rows(tmp_path)
    assert len(rows) == result.stats.frames
    assert [int(r["frame"]) for r in rows] == list(range(len(rows)))
    for r in rows:
        for s in config.servos:
            int(r[f"{s.joint}.cmd.steps"])  # every commanded position is there
    return rows


def _torque_off_everywhere(emu):
    return all(not s.torque for s in emu.servos)


def _expected_walk_positions(config, mood, n, rate=RATE):
    from biped.synthesis.mood import load_mood
    from biped.synthesis.walk import build_walk

    walk = build_walk(load_mood(mood), config.proportions)
    frames = walk.sample(np.arange(n) / rate)
    return ServoMap(config).map(frames.angles, rate_hz=rate).position


# --- the goals are the servo-space dump, frame for frame ----------------------------------


def test_goals_received_equal_servo_space_dump_frame_for_frame(config, tmp_path):
    result, emu, out, _ = _play(config, tmp_path, mood="normal", cycles=2)
    assert result.exit_code == 0 and result.error is None
    st = result.stats
    assert st.walk_frames > 2 * 0.5 * RATE  # two cycles of at least half a second
    expected = _expected_walk_positions(config, "normal", st.walk_frames)
    first = 1 + st.ramp_in_frames  # the goals := present write before torque on, then the ramp
    for i, s in enumerate(config.servos):
        got = [g for _, g in emu.servo(s.id).history]
        assert len(got) == 1 + st.frames
        assert got[first:first + st.walk_frames] == expected[:, i].tolist(), s.joint
    assert _torque_off_everywhere(emu)
    assert "frames:" in out and "lateness:" in out


def test_speed_and_rate_change_the_sample_times(config, tmp_path):
    from biped.synthesis.mood import load_mood
    from biped.synthesis.walk import build_walk

    rate = 50.0
    clock = VirtualClock(0.0)
    emu = _emulated(config, clock)
    req = PlayRequest(mood="normal", dry_run=True, fast=True, rate_hz=rate, cycles=1, speed=2.0,
                      gait="paper")
    result = play(req, out=io.StringIO(), err=io.StringIO(), emulated=emu, clock=clock)
    walk = build_walk(load_mood("normal"), config.proportions)
    n = result.stats.walk_frames
    assert n == pytest.approx(walk.period_s / 2 * rate + 1, abs=1)  # a cycle in half the time
    expected = ServoMap(config).map(walk.sample(2.0 * np.arange(n) / rate).angles, rate_hz=rate).position
    s = config.servos[10]
    got = [g for _, g in emu.servo(s.id).history][1 + result.stats.ramp_in_frames:][:n]
    assert got == expected[:, 10].tolist()


# --- soft start and stop ----------------------------------------------------------------


def test_ramp_in_starts_at_the_present_pose_and_respects_every_speed_limit(config, tmp_path):
    sm = ServoMap(config)
    rng = np.random.default_rng(5)
    odd_deg = sm.lower_deg + rng.uniform(0.1, 0.9, len(config.servos)) * (sm.upper_deg - sm.lower_deg)
    odd = sm.degrees_to_positions(odd_deg)
    clock = VirtualClock(0.0)
    emu = _emulated(config, clock, positions=odd)
    result, emu, _, _ = _play(config, tmp_path, emu=emu, clock=clock, cycles=1)
    assert result.exit_code == 0
    st = result.stats
    limit_steps = np.array([s.speed_limit_dps / s.model.range_deg * s.model.resolution / RATE
                            for s in config.servos])
    for i, s in enumerate(config.servos):
        goals = np.array([g for _, g in emu.servo(s.id).history])
        assert goals[0] == odd[i], s.joint  # the first goal is where the servo stands
        ramp_in = goals[: 1 + st.ramp_in_frames + 1]  # present, the ramp, the first walk frame
        assert np.all(np.abs(np.diff(ramp_in)) <= limit_steps[i] + 1), s.joint
        ramp_out = goals[-(st.ramp_out_frames + 1):]
        assert np.all(np.abs(np.diff(ramp_out)) <= limit_steps[i] + 1), s.joint
        assert goals[-1] == sm.rest_position[i]  # ends at the rest pose
    assert _torque_off_everywhere(emu)


def test_hold_leaves_torque_on_at_the_end(config, tmp_path):
    result, emu, _, _ = _play(config, tmp_path, cycles=0.5, hold=True)
    assert result.exit_code == 0
    assert all(s.torque for s in emu.servos)


# --- endings: torque off and telemetry whole after each ----------------------------------


def test_normal_ending_torque_off_and_telemetry_whole(config, tmp_path):
    result, emu, _, _ = _play(config, tmp_path, cycles=1)
    rows = _assert_telemetry_whole(tmp_path, result, config)
    assert _torque_off_everywhere(emu)
    stages = [r["stage"] for r in rows]
    assert stages[0] == "ramp_in" and stages[-1] == "ramp_out" and "walk" in stages
    walk_rows = [r for r in rows if r["stage"] == "walk"]
    dphi = float(walk_rows[1]["cycles"]) - float(walk_rows[0]["cycles"])
    assert 1.0 - dphi < float(walk_rows[-1]["cycles"]) <= 1.0 + 1e-9  # the last frame of the cycle
    assert all(r["lateness_ms"] == "0.0000" for r in rows)  # virtual time is never late


@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 0)])
def test_signal_walks_on_to_the_end_of_the_step_then_rests(config, tmp_path, signum, code):
    at = {}

    def hook(player, stage, index):
        if stage == "walk" and "k" not in at and player.stats.walk_frames == 40:
            at["k"] = player.stats.walk_frames
            at["kinds"] = (isinstance(player.walk, PlayableWalk),  # what the player asks of
                           isinstance(player.bus, ServoBus))  # a walk and a bus (protocols)
            os.kill(os.getpid(), signum)

    result, emu, _, _ = _play(config, tmp_path, cycles=None, on_frame=hook)
    assert result.exit_code == code and result.error is None and at["kinds"] == (True, True)
    rows = _assert_telemetry_whole(tmp_path, result, config)
    walk = [r for r in rows if r["stage"] == "walk"]
    cycles_at_signal = float(walk[at["k"] - 1]["cycles"])
    step_end = np.ceil(cycles_at_signal * 2) / 2
    last = float(walk[-1]["cycles"])
    dphi = float(walk[1]["cycles"]) - float(walk[0]["cycles"])
    assert last <= step_end + 1e-9 and step_end - last < dphi + 1e-9  # the last frame of the step
    assert result.stats.ramp_out_frames > 0 and rows[-1]["stage"] == "ramp_out"
    assert _torque_off_everywhere(emu)


def test_second_ctrl_c_turns_torque_off_at_once(config, tmp_path):
    def hook(player, stage, index):
        if stage == "walk" and player.stats.walk_frames in (10, 11):
            os.kill(os.getpid(), signal.SIGINT)

    result, emu, _, _ = _play(config, tmp_path, cycles=None, on_frame=hook)
    assert result.exit_code == 130
    assert result.stats.walk_frames == 11 and result.stats.ramp_out_frames == 0
    _assert_telemetry_whole(tmp_path, result, config)
    assert _torque_off_everywhere(emu)


def test_duration_ends_at_a_step_boundary(config, tmp_path):
    result, emu, _, _ = _play(config, tmp_path, cycles=None, duration_s=0.7)
    assert result.exit_code == 0
    walk = [r for r in _rows(tmp_path) if r["stage"] == "walk"]
    assert float(walk[-1]["time_s"]) - float(walk[0]["time_s"]) >= 0.7 - 1 / RATE
    last = float(walk[-1]["cycles"])
    dphi = float(walk[1]["cycles"]) - float(walk[0]["cycles"])
    assert np.ceil(last * 2 - 1e-9) / 2 - last < dphi + 1e-9  # the last frame of a step


# --- faults -----------------------------------------------------------------------------


def _faults_from_walk_frame(emu, faults):
    """A hook that switches the faults on once walking (the setup's own retries are the
    bus's business, tested there)."""

    def hook(player, stage, index):
        if stage == "walk" and player.stats.walk_frames == 1:
            emu.faults = faults

    return hook


def test_occasional_read_failures_are_counted_and_the_walk_goes_on(config, tmp_path):
    clock = VirtualClock(0.0)
    emu = _emulated(config, clock)
    result, emu, out, _ = _play(config, tmp_path, emu=emu, clock=clock, cycles=1,
                                on_frame=_faults_from_walk_frame(emu, Faults(drop_reply_fraction=0.3, seed=3)))
    assert result.exit_code == 0 and result.error is None
    assert result.stats.read_errors > 0 and result.stats.retried > 0
    rows = _assert_telemetry_whole(tmp_path, result, config)
    assert sum(int(r["read_errors"]) for r in rows) == result.stats.read_errors
    assert float([r for r in rows if r["stage"] == "walk"][-1]["cycles"]) > 0.97  # walked it all
    assert _torque_off_everywhere(emu)


def test_corrupt_replies_are_counted_and_the_walk_goes_on(config, tmp_path):
    clock = VirtualClock(0.0)
    emu = _emulated(config, clock)
    result, emu, _, _ = _play(config, tmp_path, emu=emu, clock=clock, cycles=1,
                              on_frame=_faults_from_walk_frame(emu, Faults(corrupt_crc_fraction=0.2, seed=1)))
    assert result.exit_code == 0
    assert result.stats.retried + result.stats.read_errors > 0
    _assert_telemetry_whole(tmp_path, result, config)


@pytest.mark.parametrize("kind, words", [("overload", "overload"), ("overheating", "overheating"),
                                         ("voltage", "voltage"), ("encoder", "encoder"),
                                         ("electrical_shock", "electrical shock")])
def test_hardware_error_stops_within_a_frame_others_rest_torque_off_exit_3(config, tmp_path, kind, words):
    sid, at_s = 13, 2.0  # after the ramp in (1.4 s from the home pose: the arms come down)
    joint = config.servo(sid).joint
    clock = VirtualClock(0.0)
    emu = _emulated(config, clock, faults=Faults().hardware_error(sid, at_s, kind))
    result, emu, _, _ = _play(config, tmp_path, emu=emu, clock=clock, cycles=None)
    assert isinstance(result.error, HardwareError) and result.exit_code == 3
    text = str(result.error)
    assert f"servo {sid}" in text and joint in text and words in text
    rows = _assert_telemetry_whole(tmp_path, result, config)
    walk = [r for r in rows if r["stage"] == "walk"]
    # the frame that saw it is the last one walked: within one frame of the fault
    assert float(walk[-1]["time_s"]) - at_s < 1.0 / RATE + 1e-9
    assert "hardware" in walk[-1]["error"]
    sm = ServoMap(config)
    for i, s in enumerate(config.servos):
        if s.id != sid:
            assert emu.servo(s.id).history[-1][1] == sm.rest_position[i], s.joint
    assert _torque_off_everywhere(emu)


def test_servo_that_stops_answering_stops_the_walk_exit_4(config, tmp_path):
    sid = 7
    clock = VirtualClock(0.0)
    emu = _emulated(config, clock, faults=Faults().stop_answering(sid, 0.8))
    result, emu, _, _ = _play(config, tmp_path, emu=emu, clock=clock, cycles=None)
    assert isinstance(result.error, ServoTimeoutError) and result.exit_code == 4
    assert f"servo {sid}" in str(result.error) and config.servo(sid).joint in str(result.error)
    _assert_telemetry_whole(tmp_path, result, config)
    assert all(not s.torque for s in emu.servos if s.id != sid)


def test_port_lost_exit_4_clear_message_telemetry_whole(config, tmp_path):
    clock = VirtualClock(0.0)
    emu = _emulated(config, clock, faults=Faults(port_vanish_after_packets=400))
    result, emu, _, _ = _play(config, tmp_path, emu=emu, clock=clock, cycles=None)
    assert isinstance(result.error, PortError) and result.exit_code == 4
    assert "port" in str(result.error) and "lost" in str(result.error)
    _assert_telemetry_whole(tmp_path, result, config)


def test_absent_servo_refused_listing_it_unless_ignore_missing(config, tmp_path):
    clock = VirtualClock(0.0)
    emu = _emulated(config, clock, faults=Faults(absent={19}))
    with pytest.raises(ServoMismatchError) as err:
        _play(config, tmp_path, emu=emu, clock=clock, cycles=0.5)
    assert "servo 19" in str(err.value) and "head_pan" in str(err.value)
    assert err.value.exit_code == 4
    assert not any(s.history for s in emu.servos)  # nothing moved
    clock = VirtualClock(0.0)
    emu = _emulated(config, clock, faults=Faults(absent={19}))
    result, emu, _, err_text = _play(config, tmp_path, emu=emu, clock=clock, cycles=0.5,
                                     ignore_missing=True)
    assert result.exit_code == 0 and "head_pan" in err_text
    assert result.stats.read_errors == 0
    assert len(emu.servo(20).history) == 1 + result.stats.frames
    assert _torque_off_everywhere(emu)


# --- schedules --------------------------------------------------------------------------


def test_schedule_crossfades_without_a_jump(config, tmp_path):
    result, emu, _, _ = _play(config, tmp_path, mood=None, schedule="normal=1,tired=2", cycles=None)
    assert result.exit_code == 0
    rows = [r for r in _rows(tmp_path) if r["stage"] == "walk"]
    moods = [r["mood"] for r in rows]
    assert moods[0] == "normal" and moods[-1] == "tired" and any("->" in m for m in moods)
    assert 2.97 < float(rows[-1]["cycles"]) <= 3.0 + 1e-9
    limit_steps = np.array([s.speed_limit_dps / s.model.range_deg * s.model.resolution / RATE
                            for s in config.servos])
    cmd = np.array([[int(r[f"{s.joint}.cmd.steps"]) for s in config.servos] for r in rows])
    assert np.all(np.abs(np.diff(cmd, axis=0)) <= limit_steps + 1)


def test_an_unexpected_exception_still_ends_in_torque_off_without_traceback(config, tmp_path):
    def hook(player, stage, index):
        if stage == "walk" and player.stats.walk_frames == 5:
            raise ZeroDivisionError("a bug")

    result, emu, _, _ = _play(config, tmp_path, cycles=None, on_frame=hook)
    assert result.exit_code == 1 and "ZeroDivisionError" in str(result.error)
    _assert_telemetry_whole(tmp_path, result, config)
    assert _torque_off_everywhere(emu)


def test_ctrl_c_during_the_ramp_in_goes_to_rest_without_walking(config, tmp_path):
    def hook(player, stage, index):
        if stage == "ramp_in" and player.stats.ramp_in_frames == 5:
            os.kill(os.getpid(), signal.SIGINT)

    result, emu, _, _ = _play(config, tmp_path, cycles=None, on_frame=hook)
    assert result.exit_code == 130
    assert result.stats.walk_frames == 0 and result.stats.ramp_in_frames == 5
    rows = _assert_telemetry_whole(tmp_path, result, config)
    assert rows[-1]["stage"] == "ramp_out"
    sm = ServoMap(config)
    for i, s in enumerate(config.servos):
        assert emu.servo(s.id).history[-1][1] == sm.rest_position[i]
    assert _torque_off_everywhere(emu)


# --- Protocol 1.0: the AX-12A example robot ------------------------------------------------


def test_protocol_1_robot_goals_and_hardware_error(tmp_path):
    from biped.servo.config import default_config_path

    ax = load_config(default_config_path().parent / "examples" / "bioloid-ax12.yaml")
    assert ax.bus.protocol == 1.0
    result, emu, _, _ = _play(ax, tmp_path, cycles=1)
    assert result.exit_code == 0
    st = result.stats
    expected = _expected_walk_positions(ax, "normal", st.walk_frames)
    first = 1 + st.ramp_in_frames
    for i, s in enumerate(ax.servos):
        got = [g for _, g in emu.servo(s.id).history]
        assert got[first:first + st.walk_frames] == expected[:, i].tolist(), s.joint
    assert _torque_off_everywhere(emu)
    sid = ax.servos[8].id
    clock = VirtualClock(0.0)
    emu = _emulated(ax, clock, faults=Faults().hardware_error(sid, 1.0, "overload"))
    result, emu, _, _ = _play(ax, tmp_path, emu=emu, clock=clock, cycles=None)
    assert result.exit_code == 3 and f"servo {sid}" in str(result.error)
    assert ax.servos[8].joint in str(result.error) and "overload" in str(result.error)
    _assert_telemetry_whole(tmp_path, result, ax)
    assert _torque_off_everywhere(emu)


@pytest.mark.parametrize("mood", ["tired", "brisk"])
def test_goals_equal_the_servo_space_dump_command_at_the_robots_speed(config, tmp_path, mood):
    """`biped play` and `biped dump --space servo` both default to the robot's speed."""
    from biped.cli import main

    result, emu, out, _ = _play(config, tmp_path, mood=mood, cycles=1, speed="auto")
    assert result.exit_code == 0 and "(auto)" in out
    dump = tmp_path / "servo.csv"
    assert main(["dump", "--space", "servo", "--mood", mood, "--rate", str(RATE),
                 "--cycles", "1", "--gait", "paper", "--out", str(dump)]) == 0
    table = np.loadtxt(dump, delimiter=",", skiprows=1, ndmin=2)
    n = result.stats.walk_frames
    assert len(table) >= n - 1 > RATE  # the slowed cycle lasts more than a second
    first = 1 + result.stats.ramp_in_frames
    rows = min(n, len(table))
    for i, s in enumerate(config.servos):
        got = [g for _, g in emu.servo(s.id).history][first:first + rows]
        assert got == table[:rows, 4 + 2 * i].astype(int).tolist(), s.joint
    # at the robot's speed no joint is slowed: the robot walks the mood's own curves
    assert "frames slowed to the speed limit" not in out
    _, _, slow_out, _ = _play(config, tmp_path, mood=mood, cycles=1, speed=1.0)
    assert "frames slowed to the speed limit" in slow_out  # unlike at the mood's own tempo


def test_present_pose_unreadable_at_the_start_never_enables_torque(config, tmp_path, monkeypatch):
    """Without the present pose there is no ramp from it: no goal is sent, torque stays off."""
    from biped.bus import DynamixelBus

    sid = config.servos[12].id
    clock = VirtualClock(0.0)
    emu = _emulated(config, clock)
    prepare = DynamixelBus.prepare

    def prepare_then_silence(self, *args, **kwargs):  # the servo answered the scan, then went quiet
        writes = prepare(self, *args, **kwargs)
        emu.faults.stop_answering(sid, 0.0)
        return writes

    monkeypatch.setattr(DynamixelBus, "prepare", prepare_then_silence)
    result, emu, _, _ = _play(config, tmp_path, emu=emu, clock=clock, cycles=1)
    assert result.exit_code == 4 and "present positions" in str(result.error)
    assert f"servo {sid}" in str(result.error) and config.servos[12].joint in str(result.error)
    assert result.stats.frames == 0
    assert not any(s.history for s in emu.servos)  # not even goals := present
    assert _torque_off_everywhere(emu)
    _assert_telemetry_whole(tmp_path, result, config)


def test_a_joint_standing_outside_its_limits_gets_no_goal_outside_them(config, tmp_path):
    from biped.bus import position_limits

    sm = ServoMap(config)
    i = 13
    spec = config.servos[i]
    lo, hi = position_limits(spec)
    start = np.array(sm.rest_position, dtype=np.int64)
    start[i] = hi + 40 if hi + 40 <= spec.model.max_position else lo - 40
    clock = VirtualClock(0.0)
    emu = _emulated(config, clock, positions=start)
    result, emu, _, err_text = _play(config, tmp_path, emu=emu, clock=clock, cycles=0.5)
    assert result.exit_code == 0
    assert spec.joint in err_text and "outside its limits" in err_text
    for j, s in enumerate(config.servos):
        goals = np.array([g for _, g in emu.servo(s.id).history])
        slo, shi = position_limits(s)
        assert goals.min() >= slo and goals.max() <= shi, s.joint
    assert _torque_off_everywhere(emu)


def test_a_joint_far_outside_its_limits_refuses_the_start_without_torque(config, tmp_path):
    from biped.bus import position_limits
    from biped.errors import StartPoseError
    from biped.play.start import START_LIMIT_SLACK_DEG

    sm = ServoMap(config)
    i = 13
    spec = config.servos[i]
    lo, hi = position_limits(spec)
    steps = int((START_LIMIT_SLACK_DEG + 10) / spec.model.deg_per_step)
    start = np.array(sm.rest_position, dtype=np.int64)
    start[i] = hi + steps if hi + steps <= spec.model.max_position else lo - steps
    clock = VirtualClock(0.0)
    emu = _emulated(config, clock, positions=start)
    result, emu, _, _ = _play(config, tmp_path, emu=emu, clock=clock, cycles=0.5)
    assert isinstance(result.error, StartPoseError) and isinstance(result.error, ValueError)
    assert result.exit_code == 5
    assert spec.joint in str(result.error) and "outside its limits" in str(result.error)
    assert result.stats.frames == 0
    assert not any(s.history for s in emu.servos)  # not a single goal sent
    assert _torque_off_everywhere(emu)
    _assert_telemetry_whole(tmp_path, result, config)


# --- the summary counts what was sent ------------------------------------------------------


def _summary_counts(out, label):
    """Per joint, the counts of the summary line that starts with ``label``."""
    line = next((x for x in out.splitlines() if x.startswith(label)), "")
    counts = {}
    for item in line[len(label):].split(","):
        words = item.split()
        if len(words) >= 2 and words[1].isdigit():
            counts[words[0]] = int(words[1])
    return counts


def _telemetry_counts(rows, column):
    counts = {}
    for r in rows:
        for joint in r[column].split():
            counts[joint] = counts.get(joint, 0) + 1
    return counts


def test_summary_counts_only_the_frames_sent_as_the_telemetry_of_the_same_run(config, tmp_path):
    """normal at speed 1 for 1.3 cycles: the player maps 12 frames ahead, the summary must
    count the 93 frames sent, not every frame mapped (it said 274 slowed; the 93 hold 265)."""
    result, _, out, _ = _play(config, tmp_path, mood="normal", cycles=1.3, speed=1.0)
    assert result.exit_code == 0
    rows = [r for r in _rows(tmp_path) if r["stage"] == "walk"]
    n = result.stats.walk_frames
    assert len(rows) == n
    slowed = _summary_counts(out, "frames slowed to the speed limit, per joint:")
    clamped = _summary_counts(out, "clamps per joint:")
    assert slowed and slowed == _telemetry_counts(rows, "slowed_joints")
    assert clamped == _telemetry_counts(rows, "clamped_joints")
    # and both are the counts of exactly the frames sent, mapped on their own
    from biped.synthesis.walk import build_walk

    walk = build_walk("normal", config.proportions)
    sent = ServoMap(config).map(walk.sample(np.arange(n) / RATE).angles, rate_hz=RATE)
    joints = [s.joint for s in config.servos]
    assert slowed == {j: int(c) for j, c in zip(joints, sent.slewed.sum(axis=0)) if c}
    assert clamped == {j: int(c) for j, c in zip(joints, sent.clamped.sum(axis=0)) if c}


def test_cycles_walked_is_the_count_asked_for_at_any_speed(config, tmp_path):
    for speed in (1.0, 2.0):
        result, _, out, _ = _play(config, tmp_path, cycles=1, speed=speed)
        assert "ending: the cycles are done" in out
        assert "cycles walked: 1.00" in out, out
        assert result.stats.cycles == pytest.approx(1.0)


def test_the_summary_says_whether_torque_was_left_on(config, tmp_path):
    result, emu, out, _ = _play(config, tmp_path, cycles=0.3, hold=True)
    assert result.torque_on and all(s.torque for s in emu.servos)
    assert out.splitlines()[-2] == "torque: left on (--hold): the servos hold the rest pose"
    result, emu, out, _ = _play(config, tmp_path, cycles=0.3)
    assert not result.torque_on and not any(s.torque for s in emu.servos)
    assert out.splitlines()[-2] == "torque: off"


def test_torque_off_is_asked_of_the_bus_once_per_play(config, tmp_path, monkeypatch):
    from biped.bus import DynamixelBus

    calls = []
    real = DynamixelBus.torque_off

    def counted(self, *args, **kwargs):
        calls.append(args)
        return real(self, *args, **kwargs)

    monkeypatch.setattr(DynamixelBus, "torque_off", counted)
    result, emu, _, _ = _play(config, tmp_path, cycles=0.3)
    assert result.exit_code == 0 and len(calls) == 1  # the player's; close() does not repeat it
    assert _torque_off_everywhere(emu)
    calls.clear()
    clock = VirtualClock(0.0)
    emu = _emulated(config, clock, faults=Faults().hardware_error(13, 2.0, "overload"))
    result, emu, _, _ = _play(config, tmp_path, emu=emu, clock=clock, cycles=None)
    assert result.exit_code == 3 and len(calls) == 1
    assert _torque_off_everywhere(emu)


def test_the_ramp_after_a_fault_reads_nothing(config, tmp_path):
    clock = VirtualClock(0.0)
    emu = _emulated(config, clock, faults=Faults().hardware_error(13, 2.0, "overload"))
    result, emu, _, _ = _play(config, tmp_path, emu=emu, clock=clock, cycles=None)
    assert result.exit_code == 3
    rows = _rows(tmp_path)
    fault = [r for r in rows if r["stage"] == "fault_ramp_out"]
    assert fault and all(r[f"{s.joint}.present.steps"] == "" for r in fault for s in config.servos)
    walk = [r for r in rows if r["stage"] == "walk"]
    assert all(r["r_knee.present.steps"] != "" for r in walk[:-1])  # the walk read each frame
    assert "hardware" in walk[-1]["error"]  # up to the one that saw the fault
    assert result.stats.reads == len(rows) - len(fault)


# --- nothing answers ----------------------------------------------------------------------


def test_the_op3_config_on_a_protocol_1_robot_says_which_protocol_and_baud_answer(config, tmp_path):
    from biped.errors import NothingAnswersError
    from biped.servo.config import default_config_path

    ax = load_config(default_config_path().parent / "examples" / "bioloid-ax12.yaml")
    clock = VirtualClock(0.0)
    emu = EmulatedChain.from_config(ax, clock=clock)
    with pytest.raises(NothingAnswersError) as err:
        _play(config, tmp_path, emu=emu, clock=clock, cycles=0.5)
    text = str(err.value)
    assert err.value.exit_code == 4 and "\n" not in text
    assert "Protocol 2.0, 2000000 baud" in text  # what was tried
    assert f"{len(ax.servos)} servos (id 1-{len(ax.servos)}) answer at Protocol 1.0, 1000000 baud" in text
    assert "config" in text
    assert not any(s.history for s in emu.servos)  # nothing moved


def test_refused_at_the_start_the_summary_says_nothing_moved_and_no_more(config, tmp_path):
    from biped.bus import position_limits
    from biped.play.start import START_LIMIT_SLACK_DEG

    sm = ServoMap(config)
    spec = config.servos[13]
    lo, hi = position_limits(spec)
    steps = int((START_LIMIT_SLACK_DEG + 10) / spec.model.deg_per_step)
    start = np.array(sm.rest_position, dtype=np.int64)
    start[13] = hi + steps if hi + steps <= spec.model.max_position else lo - steps
    clock = VirtualClock(0.0)
    result, _, out, _ = _play(config, tmp_path, emu=_emulated(config, clock, positions=start),
                              clock=clock, cycles=0.5)
    assert result.exit_code == 5
    assert "nothing was sent to the servos" in out and "torque: off" in out
    for word in ("frames:", "rate:", "lateness:", "clamps per joint", "tracking error"):
        assert word not in out


# --- what Ctrl-C says -------------------------------------------------------------------------


def _stopping_seconds(text):
    import re

    return [float(x) for x in re.findall(r"stopping: [a-z ,]+ \(([0-9.]+) s\)", text)]


@pytest.mark.parametrize("gait", ["paper", "robot"])
def test_ctrl_c_says_at_once_what_happens_and_counts_it_down(config, tmp_path, gait):
    """The first Ctrl-C: one line at once saying the robot finishes its step and stands, how
    long that takes and what a second Ctrl-C does; the status line counts it down to 0."""
    from biped.play.status import StatusLine

    at = {}

    def hook(player, stage, index):
        if stage == "walk" and "k" not in at and player.stats.walk_frames == 60:
            at["k"], at["frames"] = player.stats.walk_frames, player.stats.frames
            os.kill(os.getpid(), signal.SIGINT)
        if player.stats.stopping is not None and "said" not in at:
            at["said"] = player.stats.frames  # the frame after which it was said

    clock = VirtualClock(0.0)
    status_stream = io.StringIO()
    out, err = io.StringIO(), io.StringIO()
    req = PlayRequest(mood="normal", dry_run=True, rate_hz=RATE, speed=1.0 if gait == "paper"
                      else "auto", gait=gait, config=config.path)
    emu = _emulated(config, clock)
    result = play(req, out=out, err=err, emulated=emu, clock=clock, on_frame=hook,
                  status=StatusLine(status_stream, interval_s=0.0, enabled=True))
    assert result.exit_code == 130
    said = [ln for ln in err.getvalue().splitlines() if "stopping:" in ln]
    assert len(said) == 1, err.getvalue()
    assert said[0].startswith("biped play: stopping: finishing the step, then standing (")
    assert "Ctrl-C again cuts torque at once and the robot falls" in said[0]
    assert at["said"] == at["frames"] + 1  # said with the next frame: at once
    estimate = _stopping_seconds(said[0])[0]
    actual = (result.stats.frames - at["said"]) / RATE  # frames still sent until standing
    assert abs(estimate - actual) <= 0.25 * actual + 0.1, (estimate, actual)
    shown = _stopping_seconds(status_stream.getvalue())
    assert len(shown) > 10 and shown[-1] <= 0.1
    assert all(b <= a + 0.05 for a, b in zip(shown, shown[1:]))  # a countdown
    assert result.stats.ramp_out_frames > 0 and _torque_off_everywhere(emu)
