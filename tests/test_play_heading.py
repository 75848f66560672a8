"""The heading feedback (biped.play.heading): the gyro's heading with its bias learnt while
the robot stands, the steering's trims (bounded, rate-limited, nothing sent changing), a
walk that slips round held to the plan's heading on a toy plant, --balance off open loop,
and on the simulated OP3 a brisk quarter turn with a biased gyro ending within 10 deg."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest

from biped.gait.track import STOP_NOTICE_S
from biped.imu.reading import GRAVITY, ImuReading
from biped.play.balance import Balance
from biped.play.heading import HEADING_COLUMNS, GyroHeading, HeadingGains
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


def _walk(config, entries):
    walk = build_robot_walk(config, entries)
    walk.attach_balance(Balance.for_config(config))
    return walk


def _toy_walk(walk, *, slip: float, drift_dps: float, bias_dps: float = 0.0,
              ramp_frames: int = 60):
    """Play ``walk``'s frames on a toy robot whose heading follows the plan's, losing
    ``slip`` of every degree it turns and veering ``drift_dps``; the gyro reads its rate
    plus ``bias_dps``.  Returns the times, the plan's heading as sent, the feedback's
    trims of it and the robot's heading (deg)."""
    end = walk.frame_count(RATE, cycles=None)
    t_clock, robot, last_plan = 0.0, 0.0, 0.0
    bias = math.radians(bias_dps)
    for _ in range(ramp_frames):  # standing: the ramp to the first frame
        walk.observe_imu(ImuReading((0.0, 0.0, bias), UP, t_clock))
        t_clock += 1 / RATE
    out = []
    for k in range(end):
        t = k / RATE
        walk.at_many([t])
        fr = walk.track.sample([t])
        plan = float(fr.heading_deg[0]) if fr.heading_deg is not None else 0.0
        trim = float(walk.heading.steering.trim_deg([t])[0])
        new = robot + (1.0 - slip) * (plan - last_plan) + drift_dps / RATE
        rate = math.radians(new - robot) * RATE
        robot, last_plan = new, plan
        walk.observe_imu(ImuReading((0.0, 0.0, rate + bias), UP, t_clock))
        t_clock += 1 / RATE
        out.append((t, plan, trim, robot))
    return np.array(out)


def test_a_walk_that_slips_round_ends_at_the_plans_heading_and_nothing_jumps(config):
    walk = _walk(config, [("brisk", 4, 90.0)])
    hold = walk.heading
    assert hold is not None and walk.telemetry_columns[-len(HEADING_COLUMNS):] == HEADING_COLUMNS
    base = walk.track.sample(np.arange(0.0, walk.track.duration_s, 1 / RATE))
    run = _toy_walk(walk, slip=0.25, drift_dps=0.0, bias_dps=2.0)
    t, plan, trim, robot = run.T
    # open loop the toy robot would end at 67.5 deg: the feedback turned the plan further
    assert robot[-1] == pytest.approx(90.0, abs=6.0)
    assert plan[-1] - trim[-1] == pytest.approx(90.0, abs=1e-6)  # the plan less the trims
    assert trim[-1] > 10.0
    g = HeadingGains()
    trims = [u for _, u in walk.track.steering.trims]
    steps = [walk.track.steering.step_cycles(t0 + 0.005) * u
             for t0, u in walk.track.steering.trims]
    assert max(abs(s) for s in steps) <= g.max_step_deg + 1e-6
    assert np.all(np.abs(np.diff([0.0] + steps)) <= g.max_change_deg + 1e-6)
    assert len(trims) >= 3
    # every trim was set beyond the notice of the frame it was decided at, so what the
    # player had sent did not change; the commands stay within the servos' speed
    fr = walk.track.sample(np.arange(0.0, walk.track.duration_s, 1 / RATE))
    limit = np.array(walk.track.speed_limits_dps)
    step = np.abs(np.diff(fr.command_deg, axis=0)).max(axis=0) * RATE
    assert np.all(step <= limit)
    first = walk.track.steering.trims[0][0]
    early = base.time_s < first - STOP_NOTICE_S
    assert np.allclose(fr.command_deg[early], base.command_deg[early])


def test_a_straight_walk_that_veers_is_held_straight(config):
    walk = _walk(config, [("normal", 6)])
    run = _toy_walk(walk, slip=0.0, drift_dps=-1.0)  # open loop: -8 deg over the walk
    t, plan, trim, robot = run.T
    assert abs(robot[-1]) < 2.0 and abs(robot).max() < 3.0
    assert np.allclose(plan - trim, 0.0, atol=1e-9)  # the plan itself goes straight
    assert trim[-1] > 4.0  # turned left against the drift


def test_balance_off_keeps_the_walk_open_loop(config):
    walk = build_robot_walk(config, [("normal", 2)])
    walk.attach_balance(Balance.for_config(config, enabled=False))
    assert walk.heading is None and walk.track._steering is None
    assert "heading.deg" not in walk.telemetry_columns


def test_the_simulated_op3_turns_brisk_a_quarter_with_a_biased_gyro(tmp_path):
    pytest.importorskip("mujoco", reason="the simulation needs the sim extra (mujoco)")
    import csv

    from biped.play.session import PlayRequest, play

    tel = tmp_path / "t.csv"
    result = play(PlayRequest(mood="brisk", cycles=4, turn_deg=22.5, sim=True, fast=True,
                              world="gyro_bias_dps=2", telemetry=tel),
                  out=io.StringIO(), err=io.StringIO())
    assert result.exit_code == 0, result.error
    r = result.sim_report
    assert not r.fell and r.clamped_frames == 0
    assert abs(r.heading_deg - 90.0) <= 10.0
    rows = list(csv.DictReader(tel.open()))
    assert set(HEADING_COLUMNS) <= set(rows[0])
    last = rows[-1]
    # the estimate agrees with the simulation's heading; the bias was learnt standing
    assert float(last["heading.deg"]) == pytest.approx(r.heading_deg, abs=3.0)
    assert float(last["heading.gyro_bias.deg_s"]) == pytest.approx(2.0, abs=0.3)
    assert float(last["heading.plan.deg"]) == pytest.approx(90.0, abs=1e-3)
