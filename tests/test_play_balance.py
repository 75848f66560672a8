"""Balance feedback from the IMU: the tilt estimate, the corrections' signs and bounds, a
fall told from the IMU (exit 6, torque off, limp), ``--push`` and ``--balance``."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from biped import cli
from biped.errors import FallError
from biped.imu.reading import GRAVITY, ImuReading
from biped.play.balance import (BALANCE_COLUMNS, FALL_TILT_DEG, Balance, BalanceGains,
                                FallDetector, TiltFilter, joint_axes)
from biped.play.telemetry import IMU_COLUMNS
from biped.sim import OP3_XML

LEGS = ["l_hip_roll", "l_hip_pitch", "l_ank_pitch", "l_ank_roll",
        "r_hip_roll", "r_hip_pitch", "r_ank_pitch", "r_ank_roll"]


def still(roll, pitch, t, gyro=(0.0, 0.0, 0.0)):
    """The reading of a torso held at ``roll``, ``pitch`` (rad): gravity's reaction."""
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    acc = (-GRAVITY * sp, GRAVITY * sr * cp, GRAVITY * cr * cp)
    return ImuReading(tuple(gyro), acc, t)


def test_the_filter_finds_a_held_tilt_and_learns_the_gyros_bias():
    f = TiltFilter(tau_s=1.0)
    bias = math.radians(2.0)
    for k in range(2000):  # 16 s at 125 Hz, held at 8 deg pitch, -5 deg roll
        f.update(still(math.radians(-5), math.radians(8), k / 125.0, (bias, -bias, 0.0)))
    assert math.degrees(f.pitch) == pytest.approx(8.0, abs=0.2)
    assert math.degrees(f.roll) == pytest.approx(-5.0, abs=0.2)
    assert f.bias[:2] == pytest.approx([bias, -bias], abs=math.radians(0.1))
    assert f.tilt_deg == pytest.approx(math.degrees(math.acos(
        math.cos(math.radians(5)) * math.cos(math.radians(8)))), abs=0.3)


def test_the_filter_follows_a_fast_rotation_from_the_gyro():
    f = TiltFilter(tau_s=2.0)
    f.update(still(0.0, 0.0, 0.0))
    rate = math.radians(90.0)  # 90 deg/s forward for 0.2 s; the accelerometer saying 0
    for k in range(1, 26):
        f.update(ImuReading((0.0, rate, 0.0), (0.0, 0.0, GRAVITY), k / 125.0))
    assert math.degrees(f.pitch) == pytest.approx(18.0, abs=3.0)
    assert f.tilt_rate_dps == pytest.approx(90.0, abs=5.0)


def balance(**gains):
    axes = joint_axes(OP3_XML)
    b = Balance(LEGS, axes, BalanceGains(**gains))
    b.observe(still(0.0, 0.0, 0.0))
    b.start_walk(0.0)
    return b, axes


@pytest.mark.parametrize("about,err_deg", [(0, 6.0), (0, -6.0), (1, 6.0), (1, -6.0)])
def test_each_correction_turns_the_torso_against_its_tilt(about, err_deg):
    """A joint turning by d about its axis a (the foot, or the legs below the hip, held)
    turns the torso by -(a . u) d about the torso's axis u: every correction's turn of the
    torso has the sign opposite to the tilt error."""
    b, axes = balance(hip_kp=0.3)
    tilt = [0.0, 0.0]
    tilt[about] = math.radians(err_deg)
    for k in range(1, 40):
        b.observe(still(tilt[0], tilt[1], k / 125.0))
    corr = b.corrections((1.0, 1.0))
    moved = 0
    for j, d in zip(LEGS, corr):
        turn = -axes[j][about] * d
        if abs(d) > 1e-9:
            moved += 1
            assert np.sign(turn) == -np.sign(err_deg), j
    assert moved == 4  # both ankles and both hips about that axis


def test_corrections_are_bounded_rate_limited_and_only_on_the_stance_ankle():
    b, _ = balance(max_deg=5.0, max_rate_dps=100.0)
    prev = b.corrections((1.0, 0.0))
    for k in range(1, 100):
        b.observe(still(0.0, math.radians(30.0), k / 125.0))  # far beyond what is corrected
        now = b.corrections((1.0, 0.0))
        assert np.all(np.abs(now - prev) <= 100.0 / 125.0 + 1e-9)  # deg per frame
        assert np.all(np.abs(now) <= 5.0 + 1e-9)
        prev = now
    assert np.abs(now).max() == pytest.approx(5.0)
    assert now[LEGS.index("r_ank_pitch")] == 0.0  # swinging: its foot is left alone
    assert now[LEGS.index("l_ank_pitch")] != 0.0


def test_balance_off_still_watches_but_corrects_nothing():
    axes = joint_axes(OP3_XML)
    b = Balance(LEGS, axes, enabled=False)
    b.observe(still(0.0, 0.0, 0.0))
    b.start_walk(0.0)
    for k in range(1, 20):
        b.observe(still(0.0, math.radians(10.0), k / 125.0))
    assert not np.any(b.corrections())


def test_the_detector_tells_a_fall_by_its_tilt_or_by_how_fast_it_grows():
    d = FallDetector()
    assert not d.falling(FALL_TILT_DEG - 1, 0.0)
    assert d.falling(FALL_TILT_DEG, 0.0)
    assert not d.falling(15.0, 400.0)  # a quick turn near upright is no fall
    assert d.falling(25.0, (FALL_TILT_DEG - 25.0) / d.horizon_s)
    assert not d.falling(25.0, (FALL_TILT_DEG - 25.0) / d.horizon_s - 10)
    with pytest.raises(FallError) as err:
        d.check(3.5, 45.0, 20.0, walk_start_t=1.0)
    assert err.value.exit_code == 6 and err.value.fell_at_s == pytest.approx(2.5)
    assert "2.50 s into the walk" in str(err.value) and "\n" not in str(err.value)
    d.check(3.6, 60.0, 20.0, walk_start_t=1.0)  # said once
    assert d.detected_t == 3.5


# --- the command line ------------------------------------------------------------------


@pytest.mark.parametrize("args,key", [
    (["--sim", "--push", "1:2"], "--push"),
    (["--sim", "--push", "a:1:2"], "--push"),
    (["--sim", "--push=-1:1:2"], "--push"),
    (["--sim", "--push", "1:500:0"], "--push"),
    (["--dry-run", "--push", "1:10:0"], "--push"),
    (["--dry-run", "--balance", "on", "--gait", "paper"], "--balance"),
    (["--sim", "--world", "board_mm=40"], "--world"),
])
def test_bad_push_and_balance_options_are_one_line_exit_2(capsys, args, key):
    code = cli.main(["play", "--mood", "normal", "--cycles", "2", "--fast", *args])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and f"{key}: " in err[0] and "Traceback" not in err[0]


def test_balance_on_without_an_imu_is_refused(tmp_path, capsys):
    from pathlib import Path

    import biped

    src = Path(biped.__file__).parents[1] / "config" / "servos.yaml"
    text = src.read_text().replace("imu: {id: 200, model: OpenCR}", "")
    assert "imu:" not in "\n".join(ln for ln in text.splitlines() if not ln.startswith("#"))
    cfg = tmp_path / "servos.yaml"
    cfg.write_text(text)
    code = cli.main(["play", "--mood", "normal", "--cycles", "2", "--dry-run", "--fast",
                     "--config", str(cfg), "--balance", "on"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--balance: needs the robot's IMU" in err[0]


# --- the simulated OP3 ------------------------------------------------------------------

def _sim_play(monkeypatch, **kw):
    """One play --sim --fast in-process; returns (result, the SimRobot it ran on)."""
    pytest.importorskip("mujoco", reason="the simulation needs the sim extra (mujoco)")
    import io

    import biped.play.session as session

    box = {}
    real = session.open_sim

    def keep(*a, **k):
        box["sim"] = real(*a, **k)
        return box["sim"]

    monkeypatch.setattr(session, "open_sim", keep)
    out = io.StringIO()
    req = session.PlayRequest(mood="normal", sim=True, fast=True, **kw)
    result = session.play(req, out=out, err=out)
    return result, box["sim"], out.getvalue()


def test_the_telemetry_has_the_imu_and_the_corrections_as_columns(monkeypatch, tmp_path):
    from biped.play.telemetry import Telemetry
    from biped.servo.config import load_config

    path = tmp_path / "t.csv"
    result, sim, _ = _sim_play(monkeypatch, cycles=2, telemetry=path)
    assert result.exit_code == 0 and not result.sim_report.fell
    rows = list(csv.reader(path.open()))
    joints = [s.joint for s in load_config(None).servos]
    from biped.play.heading import HEADING_COLUMNS  # the heading feedback's after them

    assert rows[0] == Telemetry.header(joints, imu=True, extra=BALANCE_COLUMNS + HEADING_COLUMNS)
    head = rows[0]
    assert head.index(BALANCE_COLUMNS[0]) == head.index(IMU_COLUMNS[-1]) + 1
    walk = [dict(zip(head, r)) for r in rows[1:] if r[1] == "walk"]
    pitch = np.array([float(r["balance.ankle_pitch.deg"]) for r in walk])
    tilt = np.array([float(r["balance.pitch.deg"]) for r in walk])
    assert np.abs(pitch).max() > 0.01 and np.abs(pitch).max() <= BalanceGains().max_deg
    assert np.abs(tilt).max() < 10  # a walk, not a fall
    assert result.sim_report.fall_detected_s is None and result.sim_report.pushes == []


def test_a_push_the_open_loop_walk_falls_to_is_survived_with_balance(monkeypatch):
    """12 N forward for 0.1 s at 2 s (a case that shows it; 20 N fells both): balance off,
    the IMU tells the fall within 0.1 s of the torso's tilt crossing FALL_TILT_DEG, the walk
    stops with torque off (limp: no servo strains) and exit 6; balance on, it walks on."""
    off, sim, out = _sim_play(monkeypatch, cycles=4, balance="off", pushes=("2:12:0",))
    assert isinstance(off.error, FallError) and off.exit_code == 6
    assert "the robot is falling" in str(off.error) and "\n" not in str(off.error)
    rep = off.sim_report
    assert rep.pushes == [{"t_s": 2.0, "fx_n": 12.0, "fy_n": 0.0, "duration_s": 0.1,
                           "applied": True, "survived": False}]
    assert rep.fall_detected_s is not None and rep.fall_detected_s > 2.0
    driven = sim.driven
    assert not sim.world.torque_enabled()[driven].any()
    assert not sim.torque_on[driven].any()
    # let the limp robot finish its fall: where did its tilt cross the line?
    sim.advance(sim.now + 1.0)
    t, tilt = sim.monitor.tilt_trace()
    crossing = t[np.argmax(tilt >= FALL_TILT_DEG)]
    assert tilt.max() >= FALL_TILT_DEG
    walk0 = sim.sim_time(off.stats.first_walk_due)
    told = walk0 + rep.fall_detected_s
    assert told <= crossing + 0.1
    assert tilt[np.searchsorted(t, told) - 1] > 10.0  # it was falling, no false alarm

    on, sim_on, _ = _sim_play(monkeypatch, cycles=4, balance="on", pushes=("2:12:0",))
    assert on.exit_code == 0 and on.error is None
    assert on.sim_report.pushes[0]["survived"] and not on.sim_report.fell


def test_play_says_a_fall_in_one_line_and_exits_6(capsys):
    pytest.importorskip("mujoco", reason="the simulation needs the sim extra (mujoco)")
    code = cli.main(["play", "--mood", "normal", "--sim", "--fast", "--cycles", "4",
                     "--balance", "off", "--push", "2:12:0"])
    cap = capsys.readouterr()
    err = cap.err.strip().splitlines()
    assert code == 6
    assert err[-1].startswith("biped play: error: the robot is falling ")
    assert "torque switched off" in err[-1] and "Traceback" not in cap.err
    assert "sim: pushes: stayed up after 0 of 1 (2 s +12,+0 N fell)" in cap.out


def test_a_push_moves_the_torso_its_way_and_the_board_lies_across_the_path():
    pytest.importorskip("mujoco", reason="the simulation needs the sim extra (mujoco)")
    from biped.sim.world import BOARD_AHEAD_M, SimWorld

    moved = []
    for fx, fy in ((15.0, 0.0), (0.0, -15.0)):
        w = SimWorld(board_mm=5)
        x0 = w.torso_position()
        w.set_push(fx, fy)
        assert w.push_force().tolist() == [fx, fy, 0.0]
        w.step_to(0.1)
        w.set_push(0.0, 0.0)
        moved.append(w.torso_position() - x0)
    assert moved[0][0] > 0.005 and abs(moved[0][1]) < 0.3 * moved[0][0]
    assert moved[1][1] < -0.005 and abs(moved[1][0]) < 0.3 * -moved[1][1]
    g = w.model.geom("board")
    assert w.model.geom_size[g.id][2] == pytest.approx(0.0025)
    assert w.model.geom_pos[g.id][0] - w.model.geom_size[g.id][0] == pytest.approx(BOARD_AHEAD_M)


# --- the capture step -------------------------------------------------------------------


def _stepped(config, capture_xy, t_from, t_to=4.6, rate_hz=125.0, lasts_s=0.1):
    """The capture step over the normal walk's track, fed one frame at a time as the player
    does, with the capture point's deviation ``capture_xy`` (m) from ``t_from`` for
    ``lasts_s``: (the step, times, the changes (N, J) degrees, the shifts (N, 2, 2), the
    contacts as walked (N, 2), the frames)."""
    from biped.play.robot_walk import build_robot_walk
    from biped.play.stepping import CaptureStep

    walk = build_robot_walk(config, [("normal", 6)])
    step = CaptureStep(walk.track, BalanceGains())
    t = np.arange(int(1.0 * rate_hz), int(t_to * rate_hz)) / rate_hz
    fr = walk.track.sample(t)
    deltas, shifts, contact = [], [], []
    for i, ti in enumerate(t):
        cp = capture_xy if t_from <= ti < t_from + lasts_s else (0.0, 0.0)
        d, c = step.frame(fr, i, cp, (0.0, 0.0))
        deltas.append(d)
        shifts.append(step.shift.copy())
        contact.append(c)
    return step, t, np.array(deltas), np.array(shifts), np.array(contact), fr


def test_the_capture_step_moves_the_landing_lands_sooner_and_the_walk_follows_it(config):
    """The capture point 0.12 m ahead while the left foot swings (3.3-3.8 s): that foot's
    landing moves forward, within step_max_m, and it stands before the plan puts it down;
    the right foot's next footprint is shifted as far (the walk goes on from where the left
    landed); the legs' change is bounded frame to frame (no jump) and the commands stay
    within the joints' limits.  With no deviation the legs are the plan's exactly."""
    g = BalanceGains()
    step, t, d, shift, contact, fr = _stepped(config, (0.12, 0.0), 3.40)
    assert len(step.steps) == 1
    t0, foot, dx, dy = step.steps[0]
    assert foot == 0 and 3.40 <= t0 < 3.45
    assert 0.03 < dx <= g.step_max_m[0] + 1e-9 and dy == pytest.approx(0.0, abs=1e-9)
    sooner = (~fr.contact[:, 0]) & contact[:, 0]  # standing while the plan still swings it
    assert sooner.any() and t[sooner][0] <= t0 + g.step_soonest_s + 0.01
    after = t > 4.5  # the right foot has landed its next step
    moved = step.walk_shift[0]  # with the move back for landing sooner
    assert -0.05 < moved - dx < 0.0
    assert shift[after, 1, 0] == pytest.approx(moved, abs=1e-9)
    assert shift[after, 0, 0] == pytest.approx(moved, abs=1e-9)
    assert step.body_shift == pytest.approx(step.walk_shift, abs=1e-6)
    legs = np.abs(d).max(axis=1) > 0
    # changed from the step until the body and both feet stand on the shifted footprints;
    # from then on the walk is the plan's again, moved as a whole
    assert legs[(t > t0) & (t < 4.2)].all() and not legs[t < t0].any() and not legs[after].any()
    # continuous (a solve out of reach once froze the leg and then jumped it 22 deg): the
    # faster swing moves at most 8 deg a frame, which the servo map slews to the servos' speed
    assert np.abs(np.diff(fr.angles_deg + d, axis=0)).max() <= 8.0
    lo = np.array([step.track.limits_deg.get(n, (-np.inf, np.inf))[0] for n in fr.joint_names])
    hi = np.array([step.track.limits_deg.get(n, (-np.inf, np.inf))[1] for n in fr.joint_names])
    cmd = fr.angles_deg + d
    assert np.all(cmd >= lo - 1e-6) and np.all(cmd <= hi + 1e-6)
    none = _stepped(config, (0.0, 0.0), 3.40, t_to=3.9)
    assert not none[0].steps and not np.any(none[2])


def test_the_capture_step_never_crosses_the_other_foot(config):
    """Pushed to the right (the capture point 0.1 m right until the right foot swings)
    while the left foot swings: the left foot would have to land across the right one; it
    lands no nearer to it than step_gap_m, and the right foot's next step, outward, takes
    the rest."""
    g = BalanceGains()
    step, t, d, shift, contact, fr = _stepped(config, (0.0, -0.10), 3.40, t_to=4.4,
                                              lasts_s=0.7)
    left = [s for s in step.steps if s[1] == 0]
    assert left, step.steps
    land = fr.foot_pos[:, :, 1] + shift[:, :, 1]
    down = contact.all(axis=1) & (t > 3.5)
    assert down.any()
    assert np.all(land[down, 0] - land[down, 1] >= g.step_gap_m - 1e-9)
    right = [s for s in step.steps if s[1] == 1]
    assert right and right[0][3] < left[0][3] - 0.02  # outward, to the right


@pytest.mark.slow  # three simulated walks of the same push: ankles, open loop, the step
def test_a_push_beyond_the_ankles_is_caught_by_the_capture_step(monkeypatch, tmp_path):
    """15 N from behind for 0.1 s as the right foot is about to lift (3.77 s): the ankles
    alone (step_gain 0) and the open-loop walk fall; with the capture step (the default) the
    robot steps, its commands within the joints' limits, and stays up to the walk's end."""
    import biped.play.balance as balance_module
    from biped.servo.config import load_config

    push = ("3.77:15:0",)
    path = tmp_path / "t.csv"
    on, _, _ = _sim_play(monkeypatch, cycles=4, pushes=push, telemetry=path)
    assert on.exit_code == 0 and on.error is None
    assert on.sim_report.pushes[0]["survived"] and not on.sim_report.fell
    rows = list(csv.reader(path.open()))
    head = rows[0]
    walk = [dict(zip(head, r)) for r in rows[1:] if r[1] == "walk"]
    shifts = np.array([[float(r[c]) for c in BALANCE_COLUMNS[-4:]] for r in walk])
    assert np.abs(shifts).max() > 10.0  # mm: a footstep moved
    for s in load_config(None).servos:
        cmd = np.array([int(r[f"{s.joint}.cmd.steps"]) for r in walk])
        assert cmd.min() >= min(s.min_position, s.max_position), s.joint
        assert cmd.max() <= max(s.min_position, s.max_position), s.joint

    ankles = balance_module.BalanceGains
    monkeypatch.setattr(balance_module, "BalanceGains",
                        lambda **k: ankles(**{**k, "step_gain": 0.0}))
    alone, _, _ = _sim_play(monkeypatch, cycles=4, pushes=push, balance="on")
    assert alone.exit_code == 6 and not alone.sim_report.pushes[0]["survived"]
    off, _, _ = _sim_play(monkeypatch, cycles=4, pushes=push, balance="off")
    assert off.exit_code == 6 and not off.sim_report.pushes[0]["survived"]
