"""Steering the robot gait (biped.gait.steer, the track's live changes, biped.play.drive):
turned footsteps whose soles never slip and whose support polygon turns with them, the
legs solved for them within their limits, marking time, the schedule's steering syntax
and its refusals, live turns and changes of walk without a jump, the Driver, and
``biped drive`` over a pseudo-terminal on the emulated bus."""

from __future__ import annotations

import dataclasses
import math
import os
import pty
import select
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from biped import cli
from biped.gait.body import convex_hull, load_body
from biped.gait.rig import SIDES
from biped.gait.steer import CLEARANCE_M, MAX_TURN_DEG, _gap
from biped.gait.track import STOP_NOTICE_S, GaitTrack, TrackEntry
from biped.play.drive import Driver, DriveState, KeyReader
from biped.play.robot_walk import build_robot_walk
from biped.play.schedule import parse_schedule
from biped.errors import UsageError
from biped.servo.config import load_config
from biped.synthesis.mood import mood_names

ROOT = Path(__file__).resolve().parent.parent
RATE = 250.0


@pytest.fixture(scope="module")
def config():
    return load_config()


@pytest.fixture(scope="module")
def walks(config):
    """The shipped robot walk of each mood, 4 cycles turning 90 deg (22.5 a cycle)."""
    return {m: build_robot_walk(config, [(m, 4, 90.0)]) for m in mood_names()}


def frames(track, rate=RATE):
    return track.sample(np.arange(0.0, track.duration_s + 0.2, 1.0 / rate))


def _grounded(fr, k):
    """Frame pairs in which foot k is down in both."""
    return fr.contact[1:, k] & fr.contact[:-1, k]


@pytest.mark.parametrize("mood", mood_names())
def test_every_mood_turns_as_asked_and_ends_standing_with_its_feet_side_by_side(walks, mood):
    fr = frames(walks[mood].track)
    assert fr.heading_deg[-1] == pytest.approx(90.0, abs=1e-6)
    assert fr.foot_yaw_deg[-1] == pytest.approx([90.0, 90.0], abs=1e-6)
    # heading only grows on a left turn, and by at most two steps' share at once
    assert np.all(np.diff(fr.heading_deg) >= -1e-9)
    # the feet end side by side across the heading (the stance's spacing, turned; a
    # footprint set outward to clear the other sole may leave it a few mm wider)
    d = fr.foot_pos[-1, 0, :2] - fr.foot_pos[-1, 1, :2]
    h = math.radians(90.0)
    assert abs(d[0] * math.cos(h) + d[1] * math.sin(h)) < 1e-6  # none ahead of the other
    stance = np.linalg.norm(fr.foot_pos[0, 0, :2] - fr.foot_pos[0, 1, :2])
    assert stance - 1e-9 <= np.linalg.norm(d) <= stance + CLEARANCE_M


@pytest.mark.parametrize("turn", [MAX_TURN_DEG, -MAX_TURN_DEG])
def test_soles_on_the_ground_keep_clear_of_each_other_at_the_most_turn(config, turn):
    track = build_robot_walk(config, [("brisk", 4, 4 * turn)]).track
    fr = frames(track, rate=100.0)
    both = np.nonzero(fr.contact.all(axis=1))[0]
    gaps = [_gap(track.polygons[0], fr.foot_pos[i, 0, :2], math.radians(fr.foot_yaw_deg[i, 0]),
                 track.polygons[1], fr.foot_pos[i, 1, :2], math.radians(fr.foot_yaw_deg[i, 1]))
            for i in both]
    assert min(gaps) >= CLEARANCE_M - 1e-6


@pytest.mark.parametrize("mood", mood_names())
def test_a_sole_on_the_ground_never_slips_nor_turns(walks, mood):
    fr = frames(walks[mood].track)
    for k in range(2):
        on = _grounded(fr, k)
        assert on.sum() > 0.4 * len(on)
        assert np.abs(np.diff(fr.foot_pos[:, k], axis=0))[on].max() < 1e-9
        assert np.abs(np.diff(fr.foot_yaw_deg[:, k]))[on].max() < 1e-9
    # and each swing turns its sole: one cycle's turn a swing, about
    lifted = ~fr.contact
    turned = [np.ptp(fr.foot_yaw_deg[lifted[:, k], k]) for k in range(2)]
    assert min(turned) > 40.0


def test_the_support_polygon_turns_with_the_soles(walks):
    track = walks["normal"].track
    fr = frames(track)
    single = np.nonzero(fr.contact.sum(axis=1) == 1)[0]
    i = single[np.argmax(np.abs(fr.foot_yaw_deg[single]).max(axis=1))]  # a turned sole
    k = int(np.nonzero(fr.contact[i])[0][0])
    yaw = math.radians(fr.foot_yaw_deg[i, k])
    assert abs(yaw) > math.radians(20.0)
    poly = fr.support[i]
    c, s = math.cos(yaw), math.sin(yaw)
    own = track.polygons[k] @ np.array([[c, s], [-s, c]]) + fr.foot_pos[i, k, :2]
    assert np.allclose(convex_hull(own), convex_hull(poly), atol=1e-9)
    # the multi-body ZMP stays inside the turned polygons with the plan's margin
    margin = float(track.entries[0].params.zmp_margin_m)
    assert fr.zmp_margin_m.min() >= margin - 1e-6


@pytest.mark.parametrize("mood", mood_names())
def test_the_legs_reach_the_turned_soles_within_every_joint_limit(config, mood):
    """At the most a cycle turns, either way, every shipped mood: the solved legs put each
    sole where the steering places it relative to the torso, and no angle nor command
    leaves its joint's limits (the hip yaw carries the turn)."""
    body = load_body(config.body)
    for turn in (MAX_TURN_DEG, -MAX_TURN_DEG):
        walk = build_robot_walk(config, [(mood, 3, 3 * turn)])
        track = walk.track
        fr = frames(track, rate=100.0)
        lo = np.array([track.limits_deg.get(n, (-1e9, 1e9))[0] for n in track.joint_names])
        hi = np.array([track.limits_deg.get(n, (-1e9, 1e9))[1] for n in track.joint_names])
        for arr in (fr.angles_deg, fr.command_deg):
            assert np.all(arr >= lo - 1e-6) and np.all(arr <= hi + 1e-6)
        yaw_cols = [track.joint_names.index(n) for n in ("l_hip_yaw", "r_hip_yaw")]
        assert np.abs(fr.angles_deg[:, yaw_cols]).max() > 10.0  # the hips do turn
        from biped.gait.ik import LegIK
        from biped.gait.rotation import rpy_matrix

        r = np.radians(fr.torso_rpy_deg)
        rot = rpy_matrix(r[:, 0], r[:, 1], r[:, 2])
        for k, side in enumerate(SIDES):
            leg = body.legs[side]
            p, _, _, _ = LegIK(body, leg).sole(np.radians(fr.angles_deg[:, list(leg.joints)]))
            world = fr.torso_pos + np.einsum("nab,nb->na", rot, p)
            # the sole frame is where the footprint is, at the sole's pitch (z as planned)
            assert np.abs(world[:, :2] - fr.foot_pos[:, k, :2]).max() < 2e-3


def test_the_track_takes_a_turn_and_a_stride_per_entry(config):
    body = load_body(config.body)
    track = GaitTrack(body, [("normal", 2), ("normal", 3, 15.0, 0.5)], config=config)
    a, b = track.entries
    assert (a.turn_deg, b.turn_deg) == (0.0, 15.0)
    assert b.params.stride_m == pytest.approx(0.5 * a.params.stride_m)
    assert track.sample([track.duration_s]).heading_deg[0] == pytest.approx(45.0, abs=1e-6)
    for bad in ((("normal", 2, 45.0),), (("normal", 2, None, 1.5),)):
        with pytest.raises(Exception) as e:
            GaitTrack(body, list(bad), config=config)
        assert "valid:" in str(e.value) and "\n" not in str(e.value)


def test_a_walk_that_does_not_turn_is_sampled_exactly_as_planned(config):
    walk = build_robot_walk(config, [("normal", 3)])
    fr = walk.track.sample(np.arange(0.0, 3.0, 0.01))
    assert fr.foot_yaw_deg is None and fr.heading_deg is None
    assert walk.track._steering is None


def test_marking_time_stays_on_the_spot_with_the_moods_cadence(config):
    normal = build_robot_walk(config, [("normal", 10)]).track
    mark = build_robot_walk(config, [("normal", 10, None, 0.0)]).track
    assert mark.entries[0].params.stride_m == 0.0
    assert mark.entries[0].params.period_s == normal.entries[0].params.period_s
    fr = frames(mark, rate=50.0)
    start = fr.foot_pos[0, :, :2]
    assert np.abs(fr.foot_pos[:, :, :2] - start).max() < 1e-9  # the feet land where they lift
    assert fr.contact.sum(axis=1).min() == 1  # it does step
    # and marking time turning turns on the spot
    spin = build_robot_walk(config, [("normal", 4, 120.0, 0.0)]).track
    fs = frames(spin, rate=50.0)
    assert fs.heading_deg[-1] == pytest.approx(120.0, abs=1e-6)
    mid = fs.foot_pos[:, :, :2].mean(axis=1)
    assert np.abs(mid - mid[0]).max() < 0.02


# --- the schedule and the options ------------------------------------------------------

def test_the_schedule_takes_a_turn_and_a_stride_per_entry():
    s = parse_schedule("normal=4@90,tired:0.5=2*0.5@-30,sad*0")
    assert [(e.spec, e.cycles, e.turn_deg, e.stride) for e in s.entries] == [
        ("normal", 4.0, 90.0, None), ("tired:0.5", 2.0, -30.0, 0.5), ("sad", None, None, 0.0)]
    assert s.label == "normal=4@90,tired:0.5=2@-30*0.5,sad*0"
    for bad, word in (("normal=4@left", "turn"), ("normal=4*1.5", "stride"),
                      ("normal=4*x", "stride")):
        with pytest.raises(UsageError) as e:
            parse_schedule(bad)
        assert word in str(e.value) and "\n" not in str(e.value)


@pytest.mark.parametrize("args, key", [
    (["--schedule", "normal=2@90"], "--schedule"),  # 45 a cycle
    (["--mood", "normal", "--turn", "31"], "--turn"),
    (["--mood", "normal", "--stride", "1.2"], "--stride"),
    (["--mood", "normal", "--stride", "-0.1"], "--stride"),
    (["--mood", "normal", "--turn", "10", "--gait", "paper"], "--turn"),
    (["--schedule", "normal=2@10", "--gait", "paper"], "--schedule"),
])
def test_a_turn_or_stride_out_of_range_is_one_line_exit_2(args, key, capsys):
    code = cli.main(["play", *args, "--dry-run", "--fast", "--cycles", "2"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and key in err[0] and "valid:" in err[0], err


def test_a_schedule_turns_each_entry_its_own_turn_and_closes_a_square(config):
    sched = parse_schedule(",".join(["normal=3,normal=4@90"] * 4))
    track = build_robot_walk(config, [(e.spec, e.cycles, e.turn_deg, e.stride)
                                      for e in sched.entries]).track
    fr = frames(track, rate=50.0)
    assert fr.heading_deg[-1] == pytest.approx(360.0, abs=1e-6)
    # four identical legs and corners close the loop but for the start and the stop (the
    # stop's last step is half a stride: the last leg comes that much short)
    mid = fr.foot_pos[:, :, :2].mean(axis=1)
    half = 0.5 * track.entries[0].params.stride_m
    assert np.linalg.norm(mid[-1] - mid[0]) < half + 0.01
    assert np.ptp(mid[:, 0]) > 0.3 and np.ptp(mid[:, 1]) > 0.3  # it went round


def test_turn_counts_the_start_and_the_stop_as_cycles(config):
    from biped.play.session import PlayRequest, build_robot_walk as session_walk
    from biped.play.session import check_request
    import io

    asked = check_request(PlayRequest(mood="normal", cycles=4, turn_deg=22.5, dry_run=True,
                                      fast=True))
    walk = session_walk(asked.walk, config, io.StringIO(), fast=asked.robot.fast)
    assert walk.track.entries[0].turn_deg == pytest.approx(22.5)
    assert frames(walk.track, rate=50.0).heading_deg[-1] == pytest.approx(90.0, abs=1e-6)


# --- live -----------------------------------------------------------------------------

def _open(config, mood="normal"):
    return build_robot_walk(config, [(mood, None)])


def test_a_live_turn_changes_nothing_before_its_notice_and_nothing_jumps(config):
    walk = _open(config)
    track = walk.track
    t = np.arange(0.0, 12.0, 1.0 / RATE)
    before = track.sample(t)
    at = 4.0
    notice = track.set_turn(at, 20.0)
    assert notice == pytest.approx(at + STOP_NOTICE_S)
    after = track.sample(t)
    early = t < notice
    assert np.array_equal(after.command_deg[early], before.command_deg[early])
    assert after.heading_deg[-1] > 20.0
    limit = np.array(track.speed_limits_dps)
    step = np.abs(np.diff(after.command_deg, axis=0)).max(axis=0) * RATE
    assert np.all(step <= limit)


def test_a_live_change_of_stride_splices_a_change_window_at_a_strike(config):
    walk = _open(config)
    track = walk.track
    t = np.arange(0.0, 14.0, 1.0 / RATE)
    before = track.sample(t)
    prepared = track.prepare_change(TrackEntry(walk.params_for("normal", 0.5), None, "normal"))
    at = track.commit_change(3.3, prepared)
    assert at >= 3.3 + STOP_NOTICE_S - 1e-9
    after = track.sample(t)
    same = t < at
    assert np.array_equal(after.command_deg[same], before.command_deg[same])
    assert not np.array_equal(after.command_deg[~same], before.command_deg[~same])
    step = np.abs(np.diff(after.command_deg, axis=0)).max(axis=0) * RATE
    assert np.all(step <= np.array(track.speed_limits_dps))
    # half the stride: the feet advance half as far a cycle once it has changed
    T = prepared.entry.params.period_s
    late = (t > at + 2 * T) & (t < at + 4 * T)
    adv = np.ptp(after.foot_pos[late, :, 0].mean(axis=1))
    adv0 = np.ptp(before.foot_pos[late, :, 0].mean(axis=1))
    assert adv == pytest.approx(0.5 * adv0, rel=0.15)
    stopped = track.with_stop(at + 3 * T)
    assert stopped.duration_s is not None and track.duration_s is None  # a new plan
    keep = t < at + 3 * T + STOP_NOTICE_S
    assert np.array_equal(stopped.sample(t[keep]).command_deg, after.command_deg[keep])


def _settle(driver):
    if driver._job is not None:
        driver._job[1].result(timeout=300)


def test_the_driver_takes_commands_and_refuses_what_comes_faster_than_the_walk_can_change(config):
    walk = _open(config)
    d = Driver(walk, walk.params_for, DriveState("normal", 1.0, 0.0))
    try:
        assert d.turn(1.0, 15.0).accepted
        r = d.turn(1.01, 22.5)
        assert not r.accepted and r.text.startswith("refused") and "\n" not in r.text
        assert d.turn(1.0, 99.0).accepted is False  # still the one before
        assert d.stride(1.0, 0.5).accepted
        r = d.mood(1.02, "tired")
        assert not r.accepted and "still changing" in r.text
        _settle(d)
        lines = d.poll(1.05)
        assert len(lines) == 1 and "normal stride 0.50 from" in lines[0]
        at = d._change_at
        assert not d.mood(at - 0.01, "tired").accepted  # before the window begins
        assert d.mood(at + 0.01, "tired").accepted
        _settle(d)
        assert d.poll(at + 0.02)
        t = at + 6.0
        assert d.turn(t, 40.0).accepted and d.state.turn_deg == MAX_TURN_DEG  # clipped
        assert "tired stride 0.50 turn +30.0" in d.status(t)
        assert d.stand(t + 1.0).accepted
        assert not d.stride(t + 1.1, 1.0).accepted
        fr = walk.track.sample(np.arange(0.0, walk.track.duration_s, 0.01))
        assert walk.track.entries[-1].label == "tired"
        assert fr.heading_deg[-1] > 15.0
        for k in range(2):
            on = _grounded(fr, k)
            assert np.abs(np.diff(fr.foot_pos[:, k], axis=0))[on].max() < 1e-9
    finally:
        d.close()


def test_the_key_reader_reads_arrows_space_q_and_digits_from_a_terminal():
    master, slave = pty.openpty()
    try:
        with KeyReader(slave) as keys:
            os.write(master, b"\x1b[A\x1b[Bx\x1b[C\x1b[D 3q")
            time.sleep(0.05)
            assert keys.keys() == ["up", "down", "right", "left", "space", "3", "q"]
            os.write(master, b"\x1b[")  # half an escape waits for the rest
            time.sleep(0.05)
            assert keys.keys() == []
            os.write(master, b"A")
            time.sleep(0.05)
            assert keys.keys() == ["up"]
    finally:
        os.close(master)
        os.close(slave)


def _read_until(fd, proc, want: bytes, timeout: float) -> bytes:
    out = b""
    end = time.monotonic() + timeout
    while want not in out and time.monotonic() < end:
        running = proc.poll() is None
        if select.select([fd], [], [], 0.2 if running else 0.0)[0]:
            try:
                chunk = os.read(fd, 4096)
            except OSError:  # the other end closed
                break
            if not chunk:
                break
            out += chunk
        elif not running:  # ended, and what it wrote before it ended is read
            break
    return out


@pytest.mark.slow  # biped drive in real time over a terminal, to its stop
@pytest.mark.realtime
@pytest.mark.pty
def test_biped_drive_over_a_pty_steers_the_emulated_robot_and_q_stops_it(tmp_path):
    master, slave = pty.openpty()
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-m", "biped", "drive", "--mood", "normal",
                             "--dry-run"], stdin=slave, stdout=slave, stderr=slave, env=env,
                            cwd=tmp_path)
    os.close(slave)
    try:
        out = _read_until(master, proc, b"normal stride 1.00 turn +0.0", 240)
        assert b"normal stride 1.00 turn +0.0" in out, out[-2000:]
        os.write(master, b"\x1b[D")  # left: turn
        out += _read_until(master, proc, b"turn +7.5 deg/cycle from the next step", 30)
        os.write(master, b"\x1b[D")  # again at once: faster than a step
        out += _read_until(master, proc, b"refused: turn +15.0", 30)
        os.write(master, b"\x1b[B")  # down: a shorter stride
        out += _read_until(master, proc, b"normal stride 0.75 from", 120)
        out += _read_until(master, proc, b"heading +", 30)
        os.write(master, b"q")
        out += _read_until(master, proc, b"torque: off", 60)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        os.close(master)
    text = out.decode(errors="replace")
    assert proc.returncode == 0, text[-2000:]
    assert "turn +7.5 deg/cycle from the next step" in text
    assert "refused: turn +15.0" in text
    assert "normal stride 0.75 from" in text
    assert "q: walked to the end of the step, rested" in text
    assert "Traceback" not in text


# --- in the simulation -----------------------------------------------------------------

def _sim(**kw):
    pytest.importorskip("mujoco", reason="the simulation needs the sim extra (mujoco)")
    import io

    from biped.play.session import PlayRequest, play

    result = play(PlayRequest(mood="normal", sim=True, fast=True, **kw), out=io.StringIO(),
                  err=io.StringIO())
    assert result.exit_code == 0, result.error
    return result.sim_report


def test_the_simulated_op3_turns_as_asked_without_falling():
    r = _sim(cycles=3, turn_deg=-20.0)  # 60 deg to the right in all
    assert not r.fell and r.clamped_frames == 0
    assert abs(r.heading_deg - (-60.0)) < 12.0
    assert r.heading_deg == r.yaw_deg  # upright all the way: the same turn
    # the path bends right: it ends to the right of where it set off
    assert len(r.path) >= 6 and r.path[-1][1] < -0.02 and r.path[-1][0] > 0.05


@pytest.mark.slow  # ten simulated walks
@pytest.mark.parametrize("mood", ["normal", "tired", "bored", "brisk", "sad"])
def test_every_shipped_mood_turns_a_quarter_in_four_cycles_and_turns_at_30_a_cycle(mood):
    """Issue 22's goal on the simulated OP3, with the feedback a config with an IMU has by
    default: 90 deg in 4 cycles ends within 10 deg of it; at the most a walk may be asked,
    30 deg a cycle, it turns (at least 80 % of the 120 deg; the stop gives some back) and
    stays up."""
    pytest.importorskip("mujoco", reason="the simulation needs the sim extra (mujoco)")
    import io

    from biped.play.session import PlayRequest, play

    for turn, want, within in ((22.5, 90.0, 10.0), (30.0, 120.0, 24.0)):
        result = play(PlayRequest(mood=mood, sim=True, fast=True, cycles=4, turn_deg=turn),
                      out=io.StringIO(), err=io.StringIO())
        r = result.sim_report
        assert result.exit_code == 0 and not r.fell, (mood, turn, result.error)
        assert abs(r.heading_deg - want) <= within, (mood, turn, r.heading_deg)


def test_the_simulated_op3_marks_time_on_the_spot():
    r = _sim(cycles=4, stride=0.0)
    assert not r.fell
    assert math.hypot(*r.path[-1]) < 0.03 and abs(r.heading_deg) < 5.0
