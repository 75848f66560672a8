"""biped play with the robot gait (the default): the balanced walk through the whole driver
path, on the emulated bus and on the simulated OP3.  The paper's walk through play is
pinned in test_play_run.py (``--gait paper``)."""

from __future__ import annotations

import csv
import io
import os
import signal
from pathlib import Path

from biped.emulator.engine.chain import imu_devices
import numpy as np
import pytest

import biped
from biped import cli
from biped.emulator import EmulatedChain, EmulatedServo
from biped.play.clock import VirtualClock
from biped.play.protocols import PlayableWalk, ServoBus
from biped.play.session import PlayRequest, play
from biped.servo.mapping import ServoMap

RATE = 125.0
ROBOTS = Path(biped.__file__).parent / "robots"  # the packaged configs


def _play(config, tmp_path, *, on_frame=None, **kw):
    clock = VirtualClock(0.0)
    emu = EmulatedChain([EmulatedServo(s.id, s.model) for s in config.servos],
                        protocol=config.bus.protocol, baudrate=config.bus.baudrate, clock=clock,
                        devices=imu_devices(config))
    kw.setdefault("mood", "normal")
    req = PlayRequest(dry_run=True, rate_hz=RATE, telemetry=tmp_path / "t.csv", **kw)
    out, err = io.StringIO(), io.StringIO()
    result = play(req, out=out, err=err, emulated=emu, clock=clock, on_frame=on_frame)
    with (tmp_path / "t.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    return result, emu, rows, out.getvalue()


def _commands(config, rows):
    return np.array([[int(r[f"{s.joint}.cmd.steps"]) for s in config.servos] for r in rows])


def _speed_limit_steps(config):
    return np.array([s.speed_limit_dps / s.model.range_deg * s.model.resolution / RATE
                     for s in config.servos])


def test_the_default_walk_is_the_robot_gait_inside_every_limit_without_a_jump(config, tmp_path):
    result, emu, rows, out = _play(config, tmp_path, cycles=2)
    assert result.exit_code == 0 and result.error is None
    assert "gait: the robot's own, balanced" in out
    st = result.stats
    # "joint limits and speed limits hold without clamping at the default speed"
    assert st.clamped_frames == 0
    assert not any(r["clamped_joints"] or r["slowed_joints"] for r in rows if r["stage"] == "walk")
    cmd = _commands(config, rows)
    smap = ServoMap(config)
    lo = smap.map_joints(smap.lower_deg, rate_hz=RATE).position
    hi = smap.map_joints(smap.upper_deg, rate_hz=RATE).position
    lo, hi = np.minimum(lo, hi), np.maximum(lo, hi)  # a reversed servo counts down
    assert np.all(cmd >= lo) and np.all(cmd <= hi)
    assert np.all(np.abs(np.diff(cmd, axis=0)) <= _speed_limit_steps(config) + 1)
    # what the servos received is what the telemetry says was sent
    for i, s in enumerate(config.servos):
        assert [g for _, g in emu.servo(s.id).history][1:] == cmd[:, i].tolist(), s.joint
    assert all(not s.torque for s in emu.servos)


def test_the_robot_walk_starts_and_ends_standing_still(config, tmp_path):
    result, _, rows, _ = _play(config, tmp_path, cycles=2)
    walk = _commands(config, [r for r in rows if r["stage"] == "walk"])
    # two whole cycles between a start from standing and a stop to standing
    assert result.stats.cycles == pytest.approx(2.0, abs=0.02)
    # the first and last tenth of a second: the servos barely move (standing)
    n = int(0.1 * RATE)
    assert np.ptp(walk[:n], axis=0).max() <= 3
    assert np.ptp(walk[-n:], axis=0).max() <= 3
    # in between the legs walk: the hip pitch servos swing tens of degrees' worth of steps
    legs = [i for i, s in enumerate(config.servos) if s.joint.endswith("hip_pitch")]
    assert np.ptp(walk[:, legs], axis=0).min() > 50


@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 0)])
def test_a_signal_ends_the_walk_on_its_planned_stop_standing(config, tmp_path, signum, code):
    at = {}

    def hook(player, stage, index):
        # frame 400: 3.2 s in, walking, past the start
        if stage == "walk" and "k" not in at and player.stats.walk_frames == 400:
            at["k"] = player.stats.walk_frames
            at["kinds"] = (isinstance(player.walk, PlayableWalk),  # what the player asks of
                           isinstance(player.bus, ServoBus))  # a walk and a bus (protocols)
            os.kill(os.getpid(), signum)

    result, emu, rows, _ = _play(config, tmp_path, cycles=None, duration_s=None,
                                 on_frame=hook)
    assert result.exit_code == code and result.error is None and at["kinds"] == (True, True)
    walk_rows = [r for r in rows if r["stage"] == "walk"]
    walk = _commands(config, walk_rows)
    # nothing sent before the signal differs from the walk that was never stopped
    (tmp_path / "whole").mkdir()
    _, _, whole, _ = _play(config, tmp_path / "whole", cycles=4)
    unstopped = _commands(config, [r for r in whole if r["stage"] == "walk"])
    assert np.array_equal(walk[:at["k"]], unstopped[:at["k"]])
    # then the stop the track plans: the step in progress, a step that brings the feet
    # together, and the body settling over them -- seconds, not a cut
    from biped.play.robot_walk import build_robot_walk

    period = build_robot_walk(config, [("normal", None)]).period_s
    after_s = (len(walk) - at["k"]) / RATE
    assert 0.25 * period < after_s < 3.0 * period
    n = int(0.1 * RATE)
    assert np.ptp(walk[-n:], axis=0).max() <= 3
    assert np.all(np.abs(np.diff(walk, axis=0)) <= _speed_limit_steps(config) + 1)
    assert all(not s.torque for s in emu.servos)


def test_a_schedule_changes_mood_in_the_walk_and_labels_the_frames(config, tmp_path):
    result, _, rows, _ = _play(config, tmp_path, mood=None, schedule="normal=1,tired=1")
    assert result.exit_code == 0 and result.stats.clamped_frames == 0
    moods = [r["mood"] for r in rows if r["stage"] == "walk"]
    assert moods[0] == "normal" and moods[-1] == "tired"
    assert any(m.startswith("normal->tired ") for m in moods)
    # the labels run forward: normal, then the change, then tired, never back
    order = {"normal": 0, "tired": 2}
    stage = [order.get(m, 1) for m in moods]
    assert stage == sorted(stage)


def test_a_config_without_a_body_is_refused_for_the_robot_gait_with_one_line(capsys):
    code = cli.main(["play", "--mood", "normal", "--dry-run", "--fast", "--cycles", "1",
                     "--config", str(ROBOTS / "bioloid-ax12.yaml")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert "--gait" in err[0] and "body" in err[0] and "--gait paper" in err[0]


@pytest.mark.slow  # the walk's tables at a second tempo, derived cold
def test_speed_replaces_the_robot_tempo_factor(config, tmp_path):
    auto, _, _, out_auto = _play(config, tmp_path, cycles=2)
    slower, _, _, out_slower = _play(config, tmp_path, cycles=2, speed=0.3)
    assert "(--speed)" in out_slower and "(--speed)" not in out_auto
    # the auto factor on the OP3 is about 0.42: at 0.3 every part of the walk takes longer,
    # by the ratio of the factors (the cycles, the start and the stop alike)
    from biped.play.robot_walk import build_robot_walk

    factor = build_robot_walk(config, [("normal", 2)]).factors.tempo
    assert slower.stats.walk_frames / auto.stats.walk_frames == pytest.approx(factor / 0.3,
                                                                              rel=0.05)


# --- on the simulated OP3 ------------------------------------------------------------------

CYCLES = 3


@pytest.fixture(scope="module")
def walked():
    pytest.importorskip("mujoco", reason="the simulation needs the sim extra (mujoco)")
    out = {}
    for mood in ("normal", "tired"):
        result = play(PlayRequest(mood=mood, sim=True, fast=True, cycles=CYCLES),
                      out=io.StringIO(), err=io.StringIO())
        assert result.exit_code == 0, result.error
        out[mood] = result
    return out


@pytest.mark.parametrize("mood", ["normal", "tired"])
def test_the_simulated_op3_walks_the_mood_upright_and_straight(walked, mood):
    r = walked[mood].sim_report
    assert not r.fell and r.fell_at_s is None
    assert r.forward_m >= 0.8 * r.planned_m and r.planned_m > 0.05  # it walked, it did not stand
    assert abs(r.lateral_m) <= 0.1 * r.forward_m
    assert abs(r.yaw_deg) <= 10.0
    assert r.clamped_frames == 0


def test_tired_walks_slower_shorter_and_bent_forward_beside_normal_in_the_simulation(walked):
    normal, tired = walked["normal"].sim_measures, walked["tired"].sim_measures
    # the feet were seen to step (each lifts clear of the floor and strikes, every cycle)
    assert normal.steps >= 2 * CYCLES and tired.steps >= 2 * CYCLES
    assert tired.speed_mps < 0.85 * normal.speed_mps
    assert tired.lean_deg > normal.lean_deg + 8.0
    assert tired.stride_m < normal.stride_m
    assert tired.cadence_steps_min < normal.cadence_steps_min


@pytest.mark.parametrize("option, key", [(["--speed", "2"], "--speed"),  # cannot balance
                                         (["--speed", "1"], "--speed"),  # servos too slow
                                         (["--interp", "smooth"], "--interp")])
def test_what_the_robot_gait_cannot_play_is_one_line_naming_the_option(option, key, capsys):
    code = cli.main(["play", "--mood", "normal", "--dry-run", "--fast", "--cycles", "1",
                     *option])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and f"error: {key}:" in err[0] and "valid:" in err[0]


def test_the_stop_notice_covers_what_the_player_has_sampled_ahead():
    """A stop is asked at frame k after frame k + 1 was prepared, which may begin a chunk:
    the track's notice must cover that chunk at every rate play accepts for the robot gait
    (and play refuses the rest: below 6.67 Hz one frame is longer than the notice)."""
    from biped import defaults
    from biped.errors import UsageError
    from biped.gait.track import STOP_NOTICE_S
    from biped.play.frames import LOOKAHEAD_S, WalkFrames
    from biped.play.session import check_stop_notice

    assert LOOKAHEAD_S < STOP_NOTICE_S
    accepted = []
    for rate in np.arange(0.5, defaults.MAX_RATE_HZ + 1e-9, 0.05):
        try:
            check_stop_notice(rate)
        except UsageError:
            continue
        accepted.append(rate)
        for ahead in (LOOKAHEAD_S, 0.0):  # the player's, and with balance one frame
            frames = WalkFrames(None, None, rate, lookahead_s=ahead)
            assert frames.chunk / rate < STOP_NOTICE_S, (rate, ahead)
    # only the rates at which one frame is longer than the notice are refused
    assert min(accepted) == pytest.approx(6.7) and len(accepted) == len(
        np.arange(6.7, defaults.MAX_RATE_HZ + 1e-9, 0.05))


def test_counts_the_track_cannot_walk_are_said_and_walked_as_whole_cycles(config, tmp_path):
    from biped.play.robot_walk import whole_cycles

    assert whole_cycles([("normal", 1)]) == (
        [2], ["normal: 1 cycle is walked as 2 (at least 2: the start and the stop take a "
              "cycle each)"])
    assert whole_cycles([("normal", 2.4)])[0] == [2]
    assert whole_cycles([("normal", 1), ("tired", 3), ("bored", None)]) == ([1, 3, None], [])
    result, _, _, out = _play(config, tmp_path, cycles=1)
    assert "gait: normal: 1 cycle is walked as 2" in out
    assert result.stats.cycles == pytest.approx(2.0, abs=0.02)  # what was said is what walked


def test_play_sim_says_what_the_simulation_measured_of_the_gait(capsys):
    pytest.importorskip("mujoco", reason="the simulation needs the sim extra (mujoco)")
    code = cli.main(["play", "--mood", "normal", "--sim", "--fast", "--cycles", "2"])
    out = capsys.readouterr().out
    assert code == 0 and "sim: upright for the whole walk" in out
    line = next(x for x in out.splitlines() if x.startswith("sim: measured: "))
    assert "steps/min" in line and "swing foot" in line and "torso lean" in line


# --- checked before the walk is planned ----------------------------------------------------


def test_a_missing_port_is_said_before_any_gait_derivation(tmp_path):
    """A fresh install (an empty gait cache) and a wrong --port: "no such device" at once,
    nothing derived, nothing cached."""
    import subprocess
    import sys

    cache = tmp_path / "cache"
    env = dict(os.environ, BIPED_CACHE_DIR=str(cache))
    env.pop("BIPED_PORT", None)
    env.pop("BIPED_CONFIG", None)
    proc = subprocess.run([sys.executable, "-m", "biped", "play", "--mood", "normal", "--port",
                           str(tmp_path / "ttyUSB9")], capture_output=True, text=True, env=env,
                          cwd=Path(__file__).resolve().parents[1], timeout=120)
    assert proc.returncode == 4, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "ttyUSB9" in lines[0] and "deriving" not in proc.stdout
    assert "gait:" not in proc.stdout
    assert not cache.exists() or not any(cache.rglob("*.npz"))


def test_a_bad_mood_and_a_bodiless_config_are_said_before_the_port_is_opened(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("base: tired\nsupport: {bogus: 1}\n")
    missing_port = str(tmp_path / "ttyUSB9")
    assert cli.main(["play", "--mood", str(bad), "--port", missing_port]) == 2
    assert "bogus" in capsys.readouterr().err
    text = (ROBOTS / "op3.yaml").read_text()
    assert "\nbody:" in text
    bodiless = tmp_path / "servos.yaml"
    bodiless.write_text(_without_body(text))
    assert cli.main(["play", "--mood", "normal", "--config", str(bodiless),
                     "--port", missing_port]) == 2
    err = capsys.readouterr().err
    assert "no body" in err and "ttyUSB9" not in err


def _without_body(text: str) -> str:
    """The config's text without its ``body:`` section (the key and its indented lines)."""
    out, skipping = [], False
    for line in text.splitlines(keepends=True):
        if line.startswith("body:"):
            skipping = True
            continue
        if skipping and (line.startswith((" ", "\t")) or not line.strip()):
            continue
        skipping = False
        out.append(line)
    return "".join(out)


def test_ignore_missing_refuses_a_missing_leg_servo_for_the_robot_gait(config, tmp_path):
    from biped.emulator import Faults
    from biped.errors import ServoMismatchError

    knee = next(s for s in config.servos if s.joint == "r_knee")
    clock = VirtualClock(0.0)
    servos = [EmulatedServo(s.id, s.model) for s in config.servos]
    emu = EmulatedChain(servos, protocol=config.bus.protocol, baudrate=config.bus.baudrate,
                        clock=clock, faults=Faults(absent={knee.id}),
                        devices=imu_devices(config))
    req = PlayRequest(mood="normal", dry_run=True, cycles=2, ignore_missing=True)
    out = io.StringIO()
    with pytest.raises(ServoMismatchError) as err:
        play(req, out=out, err=io.StringIO(), emulated=emu, clock=clock)
    text = str(err.value)
    assert f"servo {knee.id} (r_knee) does not answer" in text and "fall" in text
    assert "--gait paper" in text and err.value.exit_code == 4
    assert not any(s.history for s in emu.servos)  # nothing moved
    assert "gait:" not in out.getvalue()  # refused before the walk was planned


def test_ignore_missing_walks_the_robot_gait_without_a_head_servo(config, tmp_path):
    from biped.emulator import Faults

    pan = next(s for s in config.servos if s.joint == "head_pan")
    clock = VirtualClock(0.0)
    servos = [EmulatedServo(s.id, s.model) for s in config.servos]
    emu = EmulatedChain(servos, protocol=config.bus.protocol, baudrate=config.bus.baudrate,
                        clock=clock, faults=Faults(absent={pan.id}), devices=imu_devices(config))
    err = io.StringIO()
    result = play(PlayRequest(mood="normal", dry_run=True, cycles=2, ignore_missing=True),
                  out=io.StringIO(), err=err, emulated=emu, clock=clock)
    assert result.exit_code == 0 and "head_pan" in err.getvalue()
    knee = next(s for s in config.servos if s.joint == "r_knee")
    assert len(emu.servo(knee.id).history) == 1 + result.stats.frames


def test_a_head_tilt_moved_into_its_limits_while_planning_is_said(config, tmp_path):
    """The sad mood's head tilt lies beyond the OP3's range: the plan moves it inside, and
    the output and the summary say so instead of "clamps per joint: none"; every head tilt
    sent lies within its limits."""
    result, emu, rows, out = _play(config, tmp_path, mood="sad", cycles=2)
    assert result.exit_code == 0
    said = [ln for ln in out.splitlines() if ln.startswith("gait: moved into the limits: ")]
    assert len(said) == 1 and "sad: head_tilt: moved " in said[0]
    assert "moved into the limits while planning: sad: head_tilt: moved " in result.summary
    assert "clamps per joint: none while sending" in result.summary
    tilt = next(s for s in config.servos if s.joint == "head_tilt")
    sent = np.array([int(r["head_tilt.cmd.steps"]) for r in rows])
    assert tilt.min_position <= sent.min() and sent.max() <= tilt.max_position


def test_a_mood_within_the_limits_says_nothing_was_moved(config, tmp_path):
    result, _, _, out = _play(config, tmp_path, mood="normal", cycles=2)
    assert "moved into the limits" not in out + result.summary
    assert "clamps per joint: none\n" in result.summary
