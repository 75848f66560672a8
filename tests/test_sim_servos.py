"""The simulated OP3 behind emulated servos, driven through the real dynamixel SDK and biped's
bus (never mocked): standing, folding, tracking at the profile velocity, the torque limit,
Overload as an XM430 reports it, the clock, and the report of a walk."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco", reason="MuJoCo is not installed (pip install 'biped[sim]')")

from dynamixel_sdk import COMM_SUCCESS  # noqa: E402

from biped.backends import Backend, open_port  # noqa: E402
from biped.bus import open_bus  # noqa: E402
from biped.errors import ConfigError, HardwareError, UsageError  # noqa: E402
from biped.play.clock import RealClock, VirtualClock  # noqa: E402
from biped.servo.mapping import ServoMap  # noqa: E402
from biped.servo.models import Item  # noqa: E402
from biped.sim.report import REPORT_KEYS  # noqa: E402
from biped.sim.robot import OVERLOAD_AFTER_S, SimRobot  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
RATE = 125.0  # frames per second, as biped play
OVERLOAD_BIT = 0x20  # Hardware Error Status bit 5 (XM430 e-Manual)
ALERT_BIT = 0x80  # the status packet's hardware error alert (Protocol 2.0)


class Rig:
    """The sim robot of ``config``, its bus through the SDK, and frames at 125 Hz."""

    def __init__(self, config, clock=None, *, torque: bool = True, **kw) -> None:
        self.config = config
        self.clock = clock if clock is not None else VirtualClock(1000.0)
        self.robot = SimRobot.from_config(config, clock=self.clock, **kw)
        port = open_port(config, Backend.EMULATED, chain=self.robot.chain, clock=self.clock)
        self.bus = open_bus(config, port)
        self.map = ServoMap(config)
        self.rest = self.map.rest_position
        self.bus.prepare()
        if torque:
            self.bus.set_torque(True)

    @property
    def world(self):
        return self.robot.world

    def index(self, joint: str) -> int:
        return self.map.joints.index(joint)

    def id(self, joint: str) -> int:
        return self.config.servo(joint).id

    def frames(self, seconds: float, goals=None, *, each=None) -> dict[str, np.ndarray]:
        """Frames for ``seconds``: one sync write of ``goals`` (default the rest pose) and
        one read of every present position each; the trace of what was read and the torso."""
        goals = self.rest if goals is None else goals
        t0 = self.clock()
        rows = []
        for k in range(1, round(seconds * RATE) + 1):
            self.bus.write_goals(goals)
            present = self.bus.read_positions()
            w = self.world
            rows.append((self.clock() - t0, w.torso_position()[2], w.torso_tilt(), present))
            if each is not None:
                each(k)
            self.clock.sleep_until(t0 + k / RATE)
        return {"t": np.array([r[0] for r in rows]), "z": np.array([r[1] for r in rows]),
                "tilt": np.degrees([r[2] for r in rows]),
                "deg": self.map.positions_to_degrees(np.array([r[3] for r in rows]))}

    def write(self, joint: str, item: Item, value: int) -> None:
        """One register of one servo, written with the SDK's own writeTxRx."""
        sid = self.id(joint)
        reg = self.config.servo(joint).model.reg(item)
        write = {1: self.bus.ph.write1ByteTxRx, 2: self.bus.ph.write2ByteTxRx,
                 4: self.bus.ph.write4ByteTxRx}[reg.size]
        self.bus.port.replies = 1
        result, error = write(self.bus.port, sid, reg.address, value & ((1 << 8 * reg.size) - 1))
        assert result == COMM_SUCCESS and error == 0, (joint, item, value, result, error)

    def read(self, joint: str, item: Item) -> tuple[int, int]:
        """(value, status packet error byte) of one register, with the SDK's readTxRx."""
        reg = self.config.servo(joint).model.reg(item)
        read = {1: self.bus.ph.read1ByteTxRx, 2: self.bus.ph.read2ByteTxRx,
                4: self.bus.ph.read4ByteTxRx}[reg.size]
        self.bus.port.replies = 1
        value, result, error = read(self.bus.port, self.id(joint), reg.address)
        assert result == COMM_SUCCESS, (joint, item, result)
        return value, error

    def eeprom(self, joints, item: Item, value: int) -> None:
        """An EEPROM item of ``joints``: torque off to write it (the bus turns every servo
        off, with a broadcast first), then every servo on again."""
        self.bus.set_torque(False)
        for joint in joints:
            self.write(joint, item, value)
        self.bus.set_torque(True)


# --- standing and folding ---------------------------------------------------------------


def test_stands_5_s_in_the_rest_pose_with_torque_on(config):
    rig = Rig(config)
    h0 = rig.world.standing_height
    trace = rig.frames(5.0)
    # the world is where the last frame's packets left it: 5 s less one frame
    assert trace["t"][-1] == pytest.approx(5.0 - 1 / RATE)
    assert rig.world.time == pytest.approx(trace["t"][-1], abs=rig.world.timestep)
    assert trace["z"].min() > 0.97 * h0 and trace["z"].max() < 1.01 * h0
    assert trace["tilt"].max() < 5.0
    assert rig.robot.monitor.fell_at is None and not rig.world.fallen()
    # the servos hold the rest pose within a few degrees under the robot's weight ...
    err = np.abs(trace["deg"][-1] - rig.map.rest_deg)
    assert err.max() < 3.0, dict(zip(rig.map.joints, err.round(2)))
    # ... the knees carrying a load that reads back through Present Load (Present Current)
    load = rig.bus.read_item(Item.PRESENT_LOAD, [rig.id("r_knee"), rig.id("l_knee")])
    assert all(50 < abs(v) < 500 for v in load.values()), load  # 5 % .. 50 % of full
    assert rig.world.floor_contacts() == {"l_sole", "l_sole_wide", "r_sole", "r_sole_wide"}


def test_folds_within_2_s_with_torque_off(config):
    rig = Rig(config)
    rig.frames(0.2)
    rig.bus.set_torque(False)
    trace = rig.frames(2.0)
    h0 = rig.world.standing_height
    assert trace["z"].min() < 0.6 * h0
    fell = rig.robot.monitor.fell_at
    assert fell is not None and 0.2 < fell < 2.2
    assert rig.world.fallen()
    assert not rig.robot.torque_on.any() and np.allclose(rig.robot.force, 0.0)
    loads = rig.bus.read_item(Item.PRESENT_LOAD)
    assert set(loads.values()) == {0}
    # the limp joints went where gravity took them, far from the goals still being written
    assert np.abs(trace["deg"][-1] - rig.map.rest_deg).max() > 10.0


def test_held_in_the_start_pose_until_the_first_torque_on(config):
    rig = Rig(config, torque=False)
    torque = rig.bus.read_item(Item.TORQUE_ENABLE)
    assert set(torque.values()) == {0} and not rig.robot.torque_on.any()  # as at power-on
    rig.clock.advance(1.0)  # a client scanning, preparing, or not there yet
    present = rig.bus.read_positions()
    assert rig.robot.start is None and rig.world.time == 0.0 and rig.robot.steps == 0
    assert np.abs(present - rig.rest).max() <= 20  # where the builder stood it (< 2 deg)
    rig.bus.set_torque(True)
    assert rig.robot.start == rig.clock() and rig.robot.torque_on.all()
    trace = rig.frames(0.5)
    assert rig.world.time == pytest.approx(trace["t"][-1], abs=rig.world.timestep)
    assert not rig.world.fallen()


# --- tracking at the profile velocity ---------------------------------------------------


def test_slow_move_tracks_the_profile_and_takes_the_time_it_should(config):
    rig = Rig(config)
    rig.frames(0.2)
    joints = ("head_pan", "head_tilt", "r_sho_pitch", "l_sho_pitch")
    value = 22  # Profile Velocity, 0.229 rev/min units: 30.2 deg/s
    dps = value * 0.229 * 6.0
    goal_deg = rig.map.rest_deg.copy()
    for joint in joints:
        i = rig.index(joint)
        # up to 40 deg toward whichever side of the rest angle has more room
        up, down = rig.map.upper_deg[i] - goal_deg[i], goal_deg[i] - rig.map.lower_deg[i]
        span = min(40.0, 0.8 * max(up, down))
        assert span >= 15.0, (joint, up, down)
        goal_deg[i] += span if up >= down else -span
        rig.write(joint, Item.PROFILE_VELOCITY, value)
    goals = rig.map.degrees_to_positions(goal_deg)
    start_deg = rig.map.positions_to_degrees(rig.bus.read_positions())
    moving_mid = {}

    def each(k: int) -> None:
        if k == 40:  # 0.32 s: every one of them still on its way
            moving_mid.update(rig.bus.read_item(Item.MOVING, [rig.id(j) for j in joints]))

    trace = rig.frames(2.0, goals, each=each)
    assert set(moving_mid.values()) == {1}
    for joint in joints:
        i = rig.index(joint)
        span = goal_deg[i] - start_deg[i]
        ideal = start_deg[i] + np.sign(span) * np.minimum(dps * trace["t"], abs(span))
        lag = np.abs(trace["deg"][:, i] - ideal)
        assert lag.max() < 3.0, (joint, lag.max())
        arrived = trace["t"][np.argmax(np.abs(trace["deg"][:, i] - goal_deg[i]) < 1.0)]
        assert arrived == pytest.approx(abs(span) / dps, abs=0.1), joint
    rig.frames(0.5, goals)
    assert set(rig.bus.read_item(Item.MOVING).values()) == {0}  # all at rest again


def test_latency_holds_each_command_back_by_its_time(config):
    """With ``latency_ms`` a goal reaches the shaft that much later: the actuator's target
    is still the old one just before, the new one (advancing at its profile) just after."""
    from biped.sim.worlds import WorldOptions

    rig = Rig(config, world=WorldOptions(latency_ms=8.0))
    rig.frames(0.1)
    i = rig.index("head_pan")
    before = rig.robot.setpoint[i]
    goals = rig.rest.copy()
    goals[i] += 200  # about 17.6 deg
    t0 = rig.clock()
    rig.bus.write_goals(goals)
    rig.clock.sleep_until(t0 + 0.006)
    rig.bus.read_positions()
    assert rig.robot.setpoint[i] == pytest.approx(before, abs=1e-12)
    rig.clock.sleep_until(t0 + 0.010)
    rig.bus.read_positions()
    assert rig.robot.goal[i] > before + math.radians(15)
    assert rig.robot.setpoint[i] > before


# --- torque limit and overload -----------------------------------------------------------


def knees(rig) -> np.ndarray:
    return np.array([rig.index("r_knee"), rig.index("l_knee")])


def test_a_low_torque_limit_makes_the_knees_sag(config):
    rig = Rig(config)
    k = knees(rig)
    rest = rig.map.rest_deg[k]
    both = ("r_knee", "l_knee")
    j = [rig.world.joint_names.index(n) for n in both]
    ids = [rig.id(n) for n in both]
    # Position Control Mode (3): Goal Current limits nothing (e-Manual, Goal Current(102))
    for joint in both:
        rig.write(joint, Item.GOAL_CURRENT, 100)
    held = rig.frames(0.5)
    assert np.abs(held["deg"][-1, k] - rest).max() < 3.0
    assert (rig.robot.torque_limit[j] == 1.0).all()
    # PWM Limit, an output limit in every mode: at 74 / 885 (0.34 of the 0.56 N*m the
    # knees need) they give way
    rig.eeprom(both, Item.PWM_LIMIT, 74)
    sag = rig.frames(0.8)
    flexion = np.abs(sag["deg"][-1, k]) - np.abs(rest)
    assert (flexion > 5.0).all(), flexion
    assert sag["z"][-1] < held["z"][-1] - 0.005  # the torso sank
    assert np.allclose(np.abs(rig.robot.force[j]), 74 / 885 * 4.1, rtol=1e-6)
    at_74 = rig.bus.read_item(Item.PRESENT_LOAD, ids)
    # the mirrored knees pull in opposite directions, as hard as the limit lets them
    assert at_74[ids[0]] == -at_74[ids[1]] != 0
    rig.eeprom(both, Item.PWM_LIMIT, 37)
    rig.frames(0.1)
    at_37 = rig.bus.read_item(Item.PRESENT_LOAD, ids)
    assert at_37[ids[0]] / at_74[ids[0]] == pytest.approx(0.5, abs=0.02)


def test_overload_after_held_at_the_limit_as_an_xm430(config):
    rig = Rig(config)
    rig.frames(0.2)
    # 111 / 885 of full torque: 0.51 of the 0.56 N*m the knees need, so they stay at their
    # limit, sagging slowly
    rig.eeprom(("r_knee", "l_knee"), Item.PWM_LIMIT, 111)
    t_limit = rig.robot.sim_time(rig.clock())
    rig.frames(OVERLOAD_AFTER_S - 0.1)  # at the limit all along, not long enough yet
    assert set(rig.bus.read_hardware_status().values()) == {0}
    with pytest.raises(HardwareError) as err:
        rig.frames(0.3)
    assert "overload" in str(err.value)
    # raised OVERLOAD_AFTER_S after the knees reached their limit (to within a frame)
    times = [t for t, _ in rig.robot.overloads]
    assert sorted(n for _, n in rig.robot.overloads) == ["l_knee", "r_knee"]
    assert all(t_limit + OVERLOAD_AFTER_S - 1e-6 <= t <= t_limit + OVERLOAD_AFTER_S + 0.02
               for t in times), (t_limit, times)
    knee_ids = {rig.id("r_knee"), rig.id("l_knee")}
    status = rig.bus.read_hardware_status()
    assert {sid: v for sid, v in status.items() if v} == {sid: OVERLOAD_BIT for sid in knee_ids}
    # every status packet of the knees carries the alert bit, the others' none; the knees'
    # torque is off ...
    assert rig.read("r_knee", Item.TORQUE_ENABLE) == (0, ALERT_BIT)
    assert rig.read("l_knee", Item.TORQUE_ENABLE) == (0, ALERT_BIT)
    assert rig.read("r_hip_pitch", Item.TORQUE_ENABLE) == (1, 0)
    # ... and stays off until reboot
    with pytest.raises(HardwareError):
        rig.bus.set_torque(True, sorted(knee_ids))
    assert rig.read("r_knee", Item.TORQUE_ENABLE) == (0, ALERT_BIT)
    j = [rig.world.joint_names.index(n) for n in ("r_knee", "l_knee")]
    assert not rig.robot.torque_on[j].any() and np.allclose(rig.robot.force[j], 0.0)
    for sid in sorted(knee_ids):
        rig.bus.reboot(sid)
    assert set(rig.bus.read_hardware_status().values()) == {0}
    assert rig.read("r_knee", Item.TORQUE_ENABLE) == (0, 0)  # a reboot leaves torque off
    rig.bus.set_torque(True, sorted(knee_ids))
    assert rig.read("r_knee", Item.TORQUE_ENABLE) == (1, 0)
    assert rig.robot.torque_on[j].all()


# --- time and the builder -------------------------------------------------------------


def test_the_world_runs_on_the_chain_clock_one_step_for_all_reads(config):
    rig = Rig(config)
    rig.clock.advance(0.25)
    rig.bus.read_positions()
    assert rig.world.time == pytest.approx(0.25, abs=rig.world.timestep)
    steps = rig.robot.steps
    for _ in range(20):  # every servo read at the same instant: nothing more is simulated
        rig.bus.read_positions()
        rig.bus.read_item(Item.PRESENT_VELOCITY)
    assert rig.robot.steps == steps


def test_real_clock_runs_the_world_in_real_time(config):
    rig = Rig(config, RealClock())
    t0 = time.monotonic()
    rig.frames(0.2)
    elapsed = time.monotonic() - rig.robot.start
    assert elapsed >= 0.2 and time.monotonic() - t0 < 1.0
    assert rig.world.time == pytest.approx(elapsed, abs=0.02)


def test_pose_option_and_undriven_joints_held_at_zero(config):
    import dataclasses

    headless = dataclasses.replace(config, servos=tuple(
        s for s in config.servos if not s.joint.startswith("head")))
    rig = Rig(headless, pose={"r_sho_pitch": 30.0, "l_sho_pitch": -30.0})
    assert rig.robot.undriven_joints == ("head_pan", "head_tilt")
    assert "held at 0: head_pan, head_tilt" in rig.robot.describe()
    names = rig.world.joint_names
    sho = [names.index("r_sho_pitch"), names.index("l_sho_pitch")]
    assert np.degrees(rig.robot.position[sho]) == pytest.approx([30.0, -30.0], abs=1.0)
    rig.frames(0.5, rig.map.degrees_to_positions(
        np.where(np.isin(rig.map.joints, ["r_sho_pitch", "l_sho_pitch"]),
                 [30.0 if j == "r_sho_pitch" else -30.0 for j in rig.map.joints],
                 rig.map.rest_deg)))
    head = [names.index("head_pan"), names.index("head_tilt")]
    assert rig.robot.torque_on[head].all()
    assert np.abs(np.degrees(rig.robot.position[head])).max() < 1.0
    assert not rig.world.fallen()


def test_a_config_joint_the_model_lacks_is_one_config_error(config):
    import dataclasses

    bad = dataclasses.replace(config.servos[0], joint="r_wrist")
    with pytest.raises(ConfigError) as err:
        SimRobot.from_config(dataclasses.replace(config, servos=(bad,) + config.servos[1:]),
                             clock=VirtualClock())
    text = str(err.value)
    assert "servos[0].joint" in text and "r_wrist" in text and "r_sho_pitch" in text
    assert "\n" not in text
    with pytest.raises(UsageError, match="pose.r_wrist"):
        SimRobot.from_config(config, clock=VirtualClock(), pose={"r_wrist": 1.0})


# --- the report -------------------------------------------------------------------------


def test_report_of_a_short_stand(config, tmp_path):
    rig = Rig(config)
    rig.frames(0.3)  # the ramp before the walk
    start = rig.clock()
    rig.frames(1.0)
    report = rig.robot.report(start, rig.clock(), 0.0, 3)
    d = report.to_dict()
    assert tuple(d) == REPORT_KEYS
    assert d["fell"] is False and d["fell_at_s"] is None
    assert d["duration_s"] == pytest.approx(1.0) and d["upright_s"] == d["duration_s"]
    assert abs(d["forward_m"]) < 0.01 and abs(d["lateral_m"]) < 0.01
    assert abs(d["yaw_deg"]) < 1.0 and 0.0 <= d["max_tilt_deg"] < 5.0
    assert d["planned_m"] == 0.0 and d["clamped_frames"] == 3
    lines = report.lines()
    assert lines[0] == "sim: upright for the whole walk (1.00 s)"
    assert len(lines) == 7 and all(line.startswith("sim: ") for line in lines)
    # standing: every servo holds well within its drive, the knees carry the most
    assert d["torque_limited_pct"] == 0.0 and len(d["torque"]) == len(config.servos)
    hot = max(d["torque"], key=lambda j: d["torque"][j]["rms_nm"])
    assert hot in ("r_knee", "l_knee", "r_hip_pitch", "l_hip_pitch", "r_ank_pitch",
                   "l_ank_pitch") and 0.1 < d["torque"][hot]["rms_nm"] < 2.0
    path = report.write_json(tmp_path / "report.json")
    assert json.loads(path.read_text()) == d
    assert [p.name for p in tmp_path.iterdir()] == ["report.json"]  # no temporary left


def test_report_of_a_fall(config, tmp_path):
    rig = Rig(config)
    rig.frames(0.2)
    start = rig.clock()
    rig.bus.set_torque(False)
    rig.frames(2.0)
    report = rig.robot.report(start, rig.clock(), planned_m=0.5, clamped_frames=0)
    d = report.to_dict()
    assert tuple(d) == REPORT_KEYS
    assert d["fell"] is True and 0.0 < d["fell_at_s"] < 2.0
    assert d["upright_s"] == pytest.approx(d["fell_at_s"])
    assert d["duration_s"] == pytest.approx(2.0)
    assert d["max_tilt_deg"] > 45.0  # it fell over, not only sank
    assert d["planned_m"] == 0.5
    assert abs(d["forward_m"]) < 0.2 and abs(d["lateral_m"]) < 0.2  # it folded where it stood
    assert report.lines()[0] == f"sim: fell at {d['fell_at_s']:.2f} s of the 2.00 s walk"
    # a fall before the walk began (during the ramp) comes out negative
    late = rig.robot.report(rig.clock() - 0.1, rig.clock(), 0.0, 0)
    assert late.fell and late.fell_at_s < 0 and late.upright_s == 0.0
    assert "before the walk began" in late.lines()[0]
    with pytest.raises(UsageError, match="walk_end"):
        rig.robot.report(rig.clock(), rig.clock() - 1.0, 0.0, 0)
    with pytest.raises(UsageError, match="--sim-report"):
        report.write_json(tmp_path / "missing" / "r.json")
    assert math.isfinite(report.mean_speed_m_s)


# --- video ------------------------------------------------------------------------------


def test_video_frames_are_captured_as_the_world_steps(config, tmp_path):
    from biped.sim.video import VideoUnavailable, offscreen_gl

    try:
        offscreen_gl()
    except VideoUnavailable as err:
        pytest.skip(str(err))
    rig = Rig(config)
    try:
        rig.robot.attach_video(tmp_path / "stand.gif", fps=20, width=160, height=120)
    except VideoUnavailable as err:
        pytest.skip(str(err))
    rig.frames(0.5)
    video = rig.robot.video
    assert video.frames == 10  # frames at 0, 0.05 .. 0.45 s
    lag = np.array(video.frame_times) - video.frame_times[0] - np.arange(10) / 20
    assert (np.abs(lag) < rig.world.timestep + 1e-9).all()
    path = rig.robot.close()
    from PIL import Image
    with Image.open(path) as im:
        assert im.n_frames >= 1 and im.size == (160, 120)


# --- the player on the simulated robot ---------------------------------------------------


def test_a_hardware_fault_in_a_simulated_servo_ends_the_walk_as_on_hardware(config):
    import io

    from biped.emulator import Faults
    from biped.play.session import PlayRequest, play

    clock = VirtualClock(1000.0)
    robot = SimRobot.from_config(config, clock=clock)
    robot.chain.faults = Faults().hardware_error(config.servo("r_knee").id, 0.3, "overload")
    result = play(PlayRequest(mood="normal", fast=True, duration_s=1.0), emulated=robot.chain,
                  clock=clock, out=io.StringIO(), err=io.StringIO())
    assert result.exit_code == 3 and isinstance(result.error, HardwareError)
    assert "r_knee" in str(result.error) and "overload" in str(result.error)
    assert not robot.torque_on.any()  # the player turned every servo off, as on hardware
    assert 0.3 <= robot.world.time < 1.0  # the walk ended at the fault, not at its end
