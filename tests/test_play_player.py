"""The parts of the Player, each on its own: start guard, torque control, walk frames, read
policy, recorder, walk end, frame loop (on the emulated servos, real SDK, virtual time)."""

from __future__ import annotations

import csv

from biped.emulator.engine.chain import imu_devices
import numpy as np
import pytest

from biped.backends import Backend, open_robot_bus
from biped.emulator import EmulatedChain, EmulatedServo, Faults
from biped.errors import BusError, HardwareError, PortError, StartPoseError
from biped.play.clock import Slot, VirtualClock
from biped.play.frames import WalkFrames
from biped.play.loop import FrameLoop, TemperatureWatch
from biped.play.reads import PresentReader, Reading, ServoSilent
from biped.play.recorder import Recorder, WalkInfo
from biped.play.schedule import ScheduledWalk
from biped.play.servos import DrivenServos
from biped.play.start import START_LIMIT_SLACK_DEG, StartGuard
from biped.play.status import PlayStats, StatusLine
from biped.play.stop import Aborted, StopControl, WalkEnd
from biped.play.telemetry import Telemetry
from biped.play.torque import TorqueControl, TorqueState
from biped.servo.config import load_config
from biped.servo.mapping import ServoMap

OP3 = load_config()
RATE = 125.0


@pytest.fixture(scope="module")
def servomap():
    return ServoMap(OP3)


def _bus(positions=None, faults=None, clock=None):
    clock = clock or VirtualClock(0.0)
    servos = [EmulatedServo(s.id, s.model, position=None if positions is None else int(positions[i]))
              for i, s in enumerate(OP3.servos)]
    chain = EmulatedChain(servos, protocol=OP3.bus.protocol, baudrate=OP3.bus.baudrate,
                          clock=clock, faults=faults, devices=imu_devices(OP3))
    return open_robot_bus(OP3, Backend.EMULATED, chain=chain, hold=True), chain


def _walk():
    from biped.synthesis.walk import build_walk

    return ScheduledWalk([build_walk("normal", OP3.proportions)], [None])


# --- driven servos -----------------------------------------------------------------------


def test_driven_servos_convert_only_the_active_ones(servomap):
    sv = DrivenServos(servomap, active=[0, 5, 19])
    assert sv.ids == [OP3.servos[i].id for i in (0, 5, 19)] and len(sv) == 3
    deg = servomap.rest_deg.copy()
    deg[[0, 5, 19]] += [10.0, -5.0, 3.0]
    steps = sv.steps(deg)
    assert steps.tolist() == servomap.degrees_to_positions(deg)[[0, 5, 19]].tolist()
    assert sv.present_deg(steps) == pytest.approx(deg[[0, 5, 19]], abs=0.1)
    assert sv.joint_of(OP3.servos[5].id) == OP3.servos[5].joint and sv.joint_of(None) == "?"


# --- start guard --------------------------------------------------------------------------


def test_start_guard_gives_the_present_pose_clipped_and_warns_of_a_joint_a_little_outside(servomap):
    i = 13
    spec = OP3.servos[i]
    start = np.array(servomap.rest_position, dtype=np.int64)
    out_by = int(2.0 / spec.model.deg_per_step)  # 2 degrees beyond the upper limit
    start[i] = servomap.upper_position[i] + out_by
    bus, _ = _bus(positions=start)
    with bus:
        pose = StartGuard(bus, DrivenServos(servomap)).check()
    assert pose.present.tolist() == start.tolist()
    assert pose.deg[i] == pytest.approx(servomap.upper_deg[i])
    assert len(pose.warnings) == 1 and spec.joint in pose.warnings[0]


def test_start_guard_refuses_a_joint_far_outside_with_its_own_error(servomap):
    i = 13
    spec = OP3.servos[i]
    start = np.array(servomap.rest_position, dtype=np.int64)
    start[i] = servomap.upper_position[i] + int((START_LIMIT_SLACK_DEG + 5) / spec.model.deg_per_step)
    bus, _ = _bus(positions=start)
    with bus, pytest.raises(StartPoseError) as err:
        StartGuard(bus, DrivenServos(servomap)).check()
    assert err.value.exit_code == 5 and isinstance(err.value, ValueError)
    assert not isinstance(err.value, BusError) and spec.joint in str(err.value)


def test_start_guard_without_the_present_pose_is_a_bus_error_naming_the_joint(servomap):
    sid = OP3.servos[4].id
    bus, _ = _bus(faults=Faults().stop_answering(sid, 0.0))
    with bus, pytest.raises(BusError, match="present positions") as err:
        StartGuard(bus, DrivenServos(servomap), attempts=2).check()
    assert OP3.servos[4].joint in str(err.value)


# --- torque control -----------------------------------------------------------------------


def test_torque_control_on_off_and_a_silent_servo_named(servomap):
    bus, chain = _bus()
    with bus:
        torque = TorqueControl(bus)
        assert torque.state is TorqueState.OFF
        torque.on()
        assert torque.state is TorqueState.ON and all(s.torque for s in chain.servos)
        assert torque.off() is None and torque.state is TorqueState.OFF
        assert not any(s.torque for s in chain.servos)
        torque.on()
        sid = OP3.servos[7].id
        chain.faults = Faults().stop_answering(sid, 0.0)
        problem = torque.off()
        assert problem is not None and f"servo {sid}" in problem
        assert torque.state is TorqueState.UNCONFIRMED
        assert not any(s.torque for s in chain.servos if s.id != sid)  # it stopped nobody else
    assert TorqueControl.must_switch_off(hold=True, failed=False, aborted=False) is False
    assert TorqueControl.must_switch_off(hold=True, failed=True, aborted=False) is True
    assert TorqueControl.must_switch_off(hold=True, failed=False, aborted=True) is True


# --- walk frames --------------------------------------------------------------------------


def test_walk_frames_chunk_by_chunk_are_the_whole_walk_mapped_at_once(servomap):
    frames = WalkFrames(_walk(), servomap, RATE)
    n = 3 * frames.chunk + 5
    got, previous = [], None
    for k in range(n):
        f, mapped = frames.get(k, previous)
        assert f.time_s == pytest.approx(k / RATE)
        previous = mapped.deg
        got.append(mapped)
    angles = np.stack([x.angles for x in _walk().at_many(np.arange(n) / RATE)])
    whole = ServoMap(OP3).map(angles, rate_hz=RATE)
    assert np.array_equal(np.stack([m.position for m in got]), whole.position)
    assert np.array_equal(np.stack([m.slewed for m in got]), whole.slewed)
    assert np.array_equal(np.stack([m.lag_deg for m in got]), whole.lag_deg)


# --- read policy --------------------------------------------------------------------------


def test_reader_reads_every_nth_frame_counts_failures_and_calls_a_silent_servo_fatal():
    sid = OP3.servos[2].id
    bus, chain = _bus()
    with bus:
        reader = PresentReader(bus, rate_hz=RATE, read_every=2, silent_s=0.05)
        assert reader.silent_limit == 4  # 0.05 s at 125 Hz, every 2nd frame: ceil(3.1)
        assert reader.read(1) == Reading()  # not a read frame
        ok = reader.read(2)
        assert ok.attempted and ok.present is not None and not ok.failed
        assert reader.read(4, enabled=False) == Reading()  # a fault ramp reads nothing
        chain.faults = Faults().stop_answering(sid, 0.0)
        got = [reader.read(2 * k) for k in range(1, 5)]
        assert all(r.failed for r in got) and [r.fatal is None for r in got] == [True] * 3 + [False]
        assert isinstance(got[-1].fatal, ServoSilent) and got[-1].fatal.servo_id == sid


def test_reader_hardware_error_is_fatal_and_a_lost_port_raises():
    sid = OP3.servos[3].id
    clock = VirtualClock(0.0)
    bus, chain = _bus(clock=clock, faults=Faults().hardware_error(sid, 0.0, "overload"))
    with bus:
        clock.advance(0.01)
        r = PresentReader(bus, rate_hz=RATE).read(0)
        assert isinstance(r.fatal, HardwareError) and "overload" in r.message
    bus, chain = _bus(faults=Faults(port_vanish_after_packets=1))
    with bus, pytest.raises(PortError):
        reader = PresentReader(bus, rate_hz=RATE)
        for k in range(3):
            reader.read(k)


# --- recorder -----------------------------------------------------------------------------


def _slot(k):
    return Slot(index=k, due=10.0 + k / RATE, lateness_s=0.0001 * k, skipped=0)


def test_recorder_counts_what_it_is_given_once_into_stats_tally_and_telemetry(servomap, tmp_path):
    active = [0, 12, 13]
    sv = DrivenServos(servomap, active)
    stats = PlayStats(sv.joints, RATE)
    rec = Recorder(sv, stats, telemetry=Telemetry(tmp_path / "t.csv", sv.joints))
    traj = np.zeros((3, 55))
    from biped.synthesis import skeleton

    traj[:, skeleton.DOF_INDEX["right_shin.x"]] = [0.0, 90.0, 150.0]  # slowed, then clamped
    mapped = servomap.map(traj, rate_hz=RATE)
    rec.frame("ramp_in", _slot(0), 0.0, np.array([1, 2, 3]), Reading())
    for k in range(3):
        one = mapped.frame(k)
        rec.frame("walk", _slot(k + 1), (k + 1) / RATE, one.position[active],
                  Reading(present=one.position[active], attempted=True),
                  WalkInfo(cycles=k / 10, mood="normal", mapped=one))
    rec.frame("ramp_out", _slot(4), 4 / RATE, np.array([1, 2, 3]),
              Reading(attempted=True, message="read: timeout"))
    assert (stats.frames, stats.ramp_in_frames, stats.walk_frames, stats.ramp_out_frames) == (5, 1, 3, 1)
    assert (stats.reads, stats.read_errors) == (4, 1) and stats.cycles == pytest.approx(0.2)
    rep = rec.tally.report
    knee = OP3.servos[12].joint
    assert set(rep) == set(sv.joints)
    assert rep[knee].clamped_frames == int(mapped.clamped[:, 12].sum())
    assert rep[knee].slewed_frames == int(mapped.slewed[:, 12].sum()) >= 1
    assert rec.close_telemetry() is None
    rows = list(csv.DictReader((tmp_path / "t.csv").open()))
    assert [r["stage"] for r in rows] == ["ramp_in", "walk", "walk", "walk", "ramp_out"]
    assert sum(knee in r["slowed_joints"].split() for r in rows) == rep[knee].slewed_frames
    assert sum(knee in r["clamped_joints"].split() for r in rows) == rep[knee].clamped_frames
    assert rows[0]["cycles"] == "" and rows[2]["cycles"] == "0.100000"
    assert [r["read_errors"] for r in rows] == ["0", "0", "0", "0", "1"]


# --- walk end -----------------------------------------------------------------------------


def test_walk_end_at_the_cycles_asked_for():
    end = WalkEnd(StopControl(), RATE, cycles=1.0)
    assert not end.is_last(0, 0.99, 0.999) and end.is_last(1, 0.999, 1.01)
    assert end.walked(1.01) == 1.0 and end.reason == "cycles done"


def test_walk_end_on_a_stop_walks_to_the_end_of_the_step_and_the_duration_stops():
    stop = StopControl()
    end = WalkEnd(stop, RATE)
    assert not end.is_last(0, 0.1, 0.2)
    stop.request("SIGTERM")
    assert not end.is_last(1, 0.2, 0.45) and end.is_last(2, 0.45, 0.55)  # the step ends at 0.5
    assert end.walked(0.55) == 0.5 and end.reason == "SIGTERM"
    stop = StopControl()
    end = WalkEnd(stop, RATE, duration_s=2 / RATE)
    assert not end.is_last(0, 0.0, 0.6) and not end.is_last(1, 0.6, 0.9)
    assert end.is_last(2, 0.9, 1.2) and stop.reason == "duration"  # on to the step end at 1.0


# --- frame loop ---------------------------------------------------------------------------


def test_frame_loop_sends_prepares_reads_records_in_order_and_raises_the_fatal_after(servomap):
    clock = VirtualClock(0.0)
    bus, chain = _bus(clock=clock)
    sv = DrivenServos(servomap)
    stats = PlayStats(sv.joints, RATE)
    order = []
    stop = StopControl()
    loop = FrameLoop(bus, clock, RATE, reader=PresentReader(bus, rate_hz=RATE),
                     recorder=Recorder(sv, stats), stop=stop, status=StatusLine(enabled=False),
                     temperatures=TemperatureWatch(bus, sv.joint_of),
                     on_frame=lambda stage, index: order.append(("hook", stage, index)))
    goals = np.asarray(servomap.rest_position, dtype=np.int64)
    with bus:
        for k in range(3):
            index = loop.frame("ramp_in", goals + k, prepare=lambda: order.append(("prepare",)))
            assert index == k and clock() == pytest.approx(k / RATE)  # on the deadline
        assert order == [("prepare",), ("hook", "ramp_in", 0), ("prepare",), ("hook", "ramp_in", 1),
                         ("prepare",), ("hook", "ramp_in", 2)]
        assert chain.servo(OP3.servos[0].id).history[-1][1] == goals[0] + 2
        assert stats.frames == 3 and stats.reads == 3
        chain.faults = Faults().hardware_error(OP3.servos[1].id, 0.0, "overload")
        clock.advance(0.01)
        with pytest.raises(HardwareError):
            loop.frame("walk", goals)
        assert stats.frames == 4  # recorded before the error went up
        stop.aborted = True
        with pytest.raises(Aborted):
            loop.frame("walk", goals)
        assert stats.frames == 4
