"""The heading feedback (biped.play.heading): the gyro's heading with its bias learnt while
the robot stands, the steering's trims (bounded, rate-limited, nothing sent changing), on a
toy robot a slip made up and a veer held straight, --balance off open loop, and on the
simulated OP3 a brisk quarter turn ending within 10 deg and a straight walk with a biased
gyro."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest

from biped.gait.track import STOP_NOTICE_S
from biped.imu.reading import GRAVITY, ImuReading
from biped.play.balance import Balance
from biped.play.heading import HEADING_COLUMNS, GyroHeading, HeadingGains, HeadingHold
from biped.play.robot_walk import build_robot_walk

RATE = 125.0
UP = (0.0, 0.0, GRAVITY)


def test_the_gyro_heading_learns_its_bias_standing_and_integrates_the_turn_without_it():
    rng = np.random.default_rng(1)
    bias, noise = math.radians(3.0), math.radians(1.0)
    g = GyroHeading()
    t = 0.0
    for _ in range(100):  # the ramp: standing still
        g.update(ImuReading((0.0, 0.0, bias + noise * rng.standard_normal()), UP, t), 0.0, 0.0,
                 standing=True)
        t += 1 / RATE
    assert math.degrees(g.bias) == pytest.approx(3.0, abs=0.5)
    rate = math.radians(15.0)  # then 6 s turning left at 15 deg/s
    for _ in range(int(6 * RATE)):
        g.update(ImuReading((0.0, 0.0, rate + bias + noise * rng.standard_normal()), UP, t),
                 0.0, 0.0, standing=False)
        t += 1 / RATE
    # open loop the bias alone would add 18 deg
    assert math.degrees(g.heading) == pytest.approx(90.0, abs=3.0)


def test_the_yaw_rate_is_about_the_vertical_for_a_leaning_torso():
    # a torso pitched 16 deg forward (tired) turning about the vertical at 10 deg/s reads
    # the rate along its own z and x; the heading's rate is the vertical one
    pitch, w = math.radians(16.0), math.radians(10.0)
    gyro = (-math.sin(pitch) * w, 0.0, math.cos(pitch) * w)
    assert GyroHeading.yaw_rate(gyro, 0.0, pitch) == pytest.approx(w, rel=1e-9)
    roll = math.radians(10.0)  # rolled: its y axis takes part of the vertical rate
    gyro = (0.0, math.sin(roll) * w, math.cos(roll) * w)
    assert GyroHeading.yaw_rate(gyro, roll, 0.0) == pytest.approx(w, rel=1e-9)


def _walk(config, entries, gains: HeadingGains | None = None):
    walk = build_robot_walk(config, entries)
    walk.attach_balance(Balance.for_config(config))
    if gains is not None:
        walk.heading = HeadingHold(walk.track.steering, gains, notice_s=STOP_NOTICE_S)
    return walk


def _toy_walk(walk, *, slip: float, drift_dps: float, bias_dps: float = 0.0,
              ramp_frames: int = 30, rate: float = 50.0):
    """Play ``walk``'s frames on a toy robot whose heading follows the plan's, losing
    ``slip`` of every degree it turns and veering ``drift_dps``; the gyro reads its rate
    plus ``bias_dps``; ``rate`` frames a second (fewer than the player's: the feedback
    acts once a step).  Returns the times, the plan's heading as sent, the feedback's
    trims of it and the robot's heading (deg)."""
    end = walk.frame_count(rate, cycles=None)
    t_clock, robot, last_plan = 0.0, 0.0, 0.0
    bias = math.radians(bias_dps)
    for _ in range(ramp_frames):  # standing: the ramp to the first frame
        walk.observe_imu(ImuReading((0.0, 0.0, bias), UP, t_clock))
        t_clock += 1 / rate
    out = []
    hold = walk.heading
    for k in range(end):
        t = k / rate
        walk.at_many([t])
        # the plan's heading of the frame read in (the one before the frame just sampled)
        plan = hold.plan_deg + hold.trim_deg
        new = robot + (1.0 - slip) * (plan - last_plan) + drift_dps / rate
        yaw_rate = math.radians(new - robot) * rate
        robot, last_plan = new, plan
        walk.observe_imu(ImuReading((0.0, 0.0, yaw_rate + bias), UP, t_clock))
        t_clock += 1 / rate
        out.append((t, hold.plan_deg + hold.trim_deg, hold.trim_deg, robot))
    return np.array(out)


def test_feedback_within_a_turn_makes_up_a_slip_and_nothing_jumps(config):
    # the gains that act within a turn too (off by default: measured, the OP3's torso
    # leads its feet through a turn)
    g = HeadingGains(turning_gain=0.6, feed=1.0)
    walk = _walk(config, [("brisk", 6, 90.0)], g)
    base = walk.track.sample(np.arange(0.0, walk.track.duration_s, 1 / RATE))
    run = _toy_walk(walk, slip=0.2, drift_dps=0.0, bias_dps=2.0, rate=62.5)
    t, plan, trim, robot = run.T
    # open loop the toy robot would end at 72 deg: the feedback turned the plan further,
    # making up more than half of that
    assert abs(robot[-1] - 90.0) < 0.5 * 18.0
    assert plan[-1] - trim[-1] == pytest.approx(90.0, abs=1e-6)  # the plan less the trims
    assert trim[-1] > 5.0
    trims = [u for _, u in walk.track.steering.trims]
    steps = [walk.track.steering.step_cycles(t0 + 0.005) * u
             for t0, u in walk.track.steering.trims]
    assert max(abs(s) for s in steps) <= g.max_step_deg + 1e-6
    assert np.all(np.abs(np.diff([0.0] + steps)) <= g.max_change_deg + 1e-6)
    assert len(trims) >= 3
    # every trim was set beyond the notice of the frame it was decided at, so what the
    # player had sent did not change; no joint is driven faster than its servo goes
    fr = walk.track.sample(np.arange(0.0, walk.track.duration_s, 1 / RATE))
    def fastest(f):
        return np.abs(np.diff(f.command_deg, axis=0)).max(axis=0) * RATE

    # (brisk's own plan goes beyond some limits for a frame, which the servo map slews:
    # there the trims add at most 2 %)
    limit = np.array(walk.track.speed_limits_dps)
    over = fastest(fr) - np.maximum(limit, 1.02 * fastest(base))
    assert np.all(over <= 1e-6), (walk.track.joint_names, over)
    first = walk.track.steering.trims[0][0]
    early = base.time_s < first - STOP_NOTICE_S
    assert np.allclose(fr.command_deg[early], base.command_deg[early])


def test_what_a_turn_missed_is_taken_back_on_the_straight_steps_after_it(config):
    walk = _walk(config, [("normal", 3, 90.0), ("normal", 4)])
    assert walk.telemetry_columns[-len(HEADING_COLUMNS):] == HEADING_COLUMNS
    run = _toy_walk(walk, slip=0.2, drift_dps=0.0)
    t, plan, trim, robot = run.T
    turned = (plan - trim) >= 90.0 - 1e-9
    at_turn = robot[np.argmax(turned)]
    assert at_turn < 80.0  # open loop through the turn: 72 deg when it is done
    assert robot[-1] == pytest.approx(90.0, abs=3.0)


def test_a_straight_walk_that_veers_is_held_straight(config):
    walk = _walk(config, [("normal", 6)])
    run = _toy_walk(walk, slip=0.0, drift_dps=-1.0)
    t, plan, trim, robot = run.T
    open_loop = 1.0 * t[-1]  # -9 deg over the walk
    assert abs(robot[-1]) < 0.5 * open_loop and abs(robot).max() < 0.6 * open_loop
    assert np.allclose(plan - trim, 0.0, atol=1e-9)  # the plan itself goes straight
    assert trim[-1] > 4.0  # turned left against the drift


def test_balance_off_keeps_the_walk_open_loop(config):
    walk = build_robot_walk(config, [("normal", 2)])
    walk.attach_balance(Balance.for_config(config, enabled=False))
    assert walk.heading is None and walk.track._steering is None
    assert "heading.deg" not in walk.telemetry_columns


def test_a_stopped_walk_is_the_one_the_feedback_steers_and_steps(config):
    walk = build_robot_walk(config, [("normal", None)])
    walk.attach_balance(Balance.for_config(config))
    before = walk.track
    walk.heading.steering.set_trim(1.0, 2.0)
    walk.stop_at(1.5)
    assert walk.track is not before
    assert walk.heading.steering is walk.track.steering
    assert walk.balance.stepping is not None and walk.balance.stepping.track is walk.track
    # the stop keeps the trims given so far, and a trim after it is the stop's alone
    assert walk.track.steering.trims == [(1.0, 2.0)]
    walk.heading.steering.set_trim(2.0, 1.0)
    assert before.steering.trims == [(1.0, 2.0)]


def _sim(tmp_path, **kw):
    pytest.importorskip("mujoco", reason="the simulation needs the sim extra (mujoco)")
    import csv

    from biped.play.session import PlayRequest, play

    tel = tmp_path / "t.csv"
    result = play(PlayRequest(sim=True, fast=True, telemetry=tel, **kw),
                  out=io.StringIO(), err=io.StringIO())
    assert result.exit_code == 0, result.error
    rows = list(csv.DictReader(tel.open()))
    assert set(HEADING_COLUMNS) <= set(rows[0])
    return result.sim_report, rows[-1]


def test_the_simulated_op3_turns_brisk_a_quarter(tmp_path):
    r, last = _sim(tmp_path, mood="brisk", cycles=4, turn_deg=22.5)
    assert not r.fell and r.clamped_frames == 0
    assert abs(r.heading_deg - 90.0) <= 10.0
    # the estimate agrees with the simulation's heading
    assert float(last["heading.deg"]) == pytest.approx(r.heading_deg, abs=2.0)
    assert float(last["heading.plan.deg"]) == pytest.approx(90.0, abs=1e-3)


@pytest.mark.slow  # a simulated walk long enough for a bias to show
def test_the_simulated_op3_walks_straight_with_a_biased_gyro(tmp_path):
    # a bias of 2 deg/s not learnt would steer it 14 deg off over the walk
    r, last = _sim(tmp_path, mood="normal", cycles=6, world="gyro_bias_dps=2")
    assert not r.fell and r.clamped_frames == 0
    assert float(last["heading.gyro_bias.deg_s"]) == pytest.approx(2.0, abs=0.3)
    assert abs(r.yaw_deg) < 4.0 and abs(r.lateral_m) < 0.1 * r.forward_m
    assert float(last["heading.deg"]) == pytest.approx(r.yaw_deg, abs=2.0)
