"""`biped dump --gait`: in servo space the robot gait by default, frame for frame what
`biped play` sends; `--gait paper` the paper's walk exactly as before; the refusals."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest

from biped.cli import main
from biped.emulator import EmulatedChain, EmulatedServo
from biped.emulator.engine.chain import imu_devices
from biped.play.clock import VirtualClock
from biped.play.session import PlayRequest, play
from biped.servo.config import load_config
from biped.servo.mapping import ServoMap, servo_csv_header

ROOT = Path(__file__).resolve().parents[1]
AX12 = str(ROOT / "config/examples/bioloid-ax12.yaml")
RATE = 125.0


def _read(path):
    with open(path) as fh:
        header = fh.readline().strip().split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def _play_goals(config, **kw):
    """`biped play --gait robot --dry-run --fast` in process on emulated servos: the result
    and each servo's goals (its history: the present-pose write, the ramp, the walk, ...)."""
    clock = VirtualClock(0.0)
    emu = EmulatedChain([EmulatedServo(s.id, s.model) for s in config.servos],
                        protocol=config.bus.protocol, baudrate=config.bus.baudrate, clock=clock,
                        devices=imu_devices(config))  # the OP3's OpenCR, as play expects it
    req = PlayRequest(dry_run=True, fast=True, rate_hz=RATE, config=config.path, gait="robot",
                      **kw)
    out = io.StringIO()
    result = play(req, out=out, err=io.StringIO(), emulated=emu, clock=clock)
    assert result.exit_code == 0 and result.error is None, out.getvalue()
    return result, {s.id: [g for _, g in emu.servo(s.id).history] for s in config.servos}


@pytest.mark.parametrize("mood, argv, request_kw", [
    ("normal", ["--cycles", "2"], {"cycles": 2}),
    # a tempo of the user's, faster than the body's factor and within the servos' speeds
    ("tired", ["--cycles", "1", "--speed", "0.33"], {"cycles": 1, "speed": 0.33}),
    ("brisk", ["--duration", "2.5"], {"duration_s": 2.5}),
])
def test_robot_dump_is_what_play_sends_frame_for_frame(config, tmp_path, mood, argv,
                                                       request_kw):
    """The goals the emulated servos receive while walking (after the ramp in, before the
    ramp out) are the rows of `dump --space servo` (default gait robot, play's rate), every
    frame from standing still to standing still, none more, none less."""
    result, goals = _play_goals(config, mood=mood, **request_kw)
    st = result.stats
    out = tmp_path / "servo.csv"
    assert main(["dump", "--space", "servo", "--mood", mood, *argv, "--out", str(out)]) == 0
    header, data = _read(out)
    assert header == servo_csv_header(config.servos)
    assert st.walk_frames > 2 * RATE  # start, cycles, stop: seconds of walking
    assert len(data) == st.walk_frames
    np.testing.assert_allclose(data[:, 0], np.arange(len(data)) / RATE, atol=1e-6)
    first = 1 + st.ramp_in_frames  # the present-pose write before torque on, then the ramp
    for i, s in enumerate(config.servos):
        got = goals[s.id]
        assert len(got) == 1 + st.frames
        assert got[first:first + st.walk_frames] == data[:, 4 + 2 * i].astype(int).tolist(), \
            s.joint
    # it starts and ends standing still: the first and last frames repeat
    np.testing.assert_array_equal(data[0, 3:], data[1, 3:])
    np.testing.assert_array_equal(data[-1, 3:], data[-2, 3:])
    # cycle + phase is the cycles walked, as play counts them: 0 standing, whole at the end
    walked = data[:, 1] + data[:, 2]
    assert walked[0] == 0.0 and np.all(np.diff(walked) >= -1e-9)
    assert walked[-1] == pytest.approx(result.stats.cycles, abs=1e-6)
    assert np.all((data[:, 2] >= 0) & (data[:, 2] < 1))


def test_the_robot_dump_is_within_every_limit_and_says_what_it_walked(config, tmp_path, capsys):
    out = tmp_path / "servo.csv"
    assert main(["dump", "--space", "servo", "--mood", "sad", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert err.startswith("robot gait: sad (cycle ") and "tempo factor" in err
    _, data = _read(out)
    lo = np.array([min(s.min_position, s.max_position) for s in config.servos])
    hi = np.array([max(s.min_position, s.max_position) for s in config.servos])
    pos = data[:, 4::2]
    assert ((pos >= lo) & (pos <= hi)).all()
    step = np.array([s.speed_limit_dps for s in config.servos]) / RATE
    assert (np.abs(np.diff(data[:, 3::2], axis=0)) <= step + 1e-6).all()
    # one cycle by default, as `--cycles 1` (the start is it; the stop then one more)
    again = tmp_path / "one.csv"
    assert main(["dump", "--space", "servo", "--mood", "sad", "--cycles", "1",
                 "--out", str(again)]) == 0
    assert again.read_bytes() == out.read_bytes()


def test_frames_per_cycle_and_rate_choose_the_sampling_of_the_robot_gait(config, tmp_path):
    from biped.play.robot_walk import build_robot_walk

    walk = build_robot_walk(config, [("normal", 1)])
    for argv, rate in ((["--frames-per-cycle", "40"], 40 / walk.period_s),
                       (["--rate", "60"], 60.0)):
        out = tmp_path / "s.csv"
        assert main(["dump", "--space", "servo", *argv, "--out", str(out)]) == 0
        _, data = _read(out)
        np.testing.assert_allclose(data[:, 0], np.arange(len(data)) / rate, atol=1e-6)
        n = walk.track.duration_s * rate
        assert n <= len(data) <= n + 1  # k / rate up to and including the track's end
        # the times the dump samples (the CSV prints them rounded to a microsecond)
        t = np.arange(len(data)) / rate
        expected = ServoMap(config).map_joints(walk.sample(t).angles, rate_hz=rate)
        np.testing.assert_array_equal(data[:, 4::2].astype(np.int64), expected.position)


def _paper_servo_csv(config, mood, rate, cycles) -> str:
    """The servo CSV of the paper's walk, computed the way main computed it (no --gait):
    the walk at the robot's speed, sampled at k / rate, mapped, formatted."""
    from biped.files.servo_csv import write_servo_csv
    from biped.gait.tempo import robot_speed
    from biped.synthesis.walk import build_walk

    walk = build_walk(mood, config.proportions)
    walk = build_walk(mood, config.proportions,
                      period_s=walk.period_s / robot_speed(config).playback)
    smap = ServoMap(config)

    def chunks():
        for frames in walk.sample_rate(rate, cycles=cycles):
            yield frames, smap.map(frames.angles, rate_hz=rate)

    text = io.StringIO()
    write_servo_csv(chunks(), smap, text)
    return text.getvalue()


def test_gait_paper_is_the_paper_dump_unchanged(config, tmp_path):
    out = tmp_path / "paper.csv"
    assert main(["dump", "--space", "servo", "--gait", "paper", "--mood", "tired", "--rate",
                 "125", "--cycles", "2", "--out", str(out)]) == 0
    assert out.read_text() == _paper_servo_csv(config, "tired", 125.0, 2.0)
    # and the joint space is the paper's with or without --gait paper
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    assert main(["dump", "--mood", "bored", "--out", str(a)]) == 0
    assert main(["dump", "--mood", "bored", "--gait", "paper", "--out", str(b)]) == 0
    assert a.read_bytes() == b.read_bytes()


@pytest.mark.parametrize("argv, key, words", [
    (["--gait", "robot"], "--gait", "--space servo"),
    (["--gait", "robot", "--format", "bvh"], "--gait", "BVH"),
    (["--space", "servo", "--format", "bvh"], "--space", "csv only"),
    (["--space", "servo", "--config", AX12], "--gait", "has no body"),
    (["--space", "servo", "--gait", "robot", "--config", AX12], "--gait", "--gait paper"),
    (["--space", "servo", "--proportions", "human"], "--proportions", "--gait paper"),
    (["--space", "servo", "--period", "2"], "--period", "--gait paper"),
    (["--space", "servo", "--interp", "smooth"], "--interp", "--gait paper"),
    (["--space", "servo", "--nearest-reach"], "--nearest-reach", "--gait paper"),
    (["--space", "servo", "--speed", "9"], "--speed", "speed"),
])
def test_refusals_are_one_line_naming_the_key_exit_2(tmp_path, capsys, argv, key, words):
    out = tmp_path / "x.csv"
    assert main(["dump", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("biped dump: error: ") and "Traceback" not in err
    assert key in err and words in err, err
    assert not out.exists()


def test_the_body_refusal_is_the_one_play_gives(capsys):
    assert main(["dump", "--space", "servo", "--config", AX12]) == 2
    dump_err = capsys.readouterr().err.replace("biped dump: ", "")
    assert main(["play", "--mood", "normal", "--dry-run", "--fast", "--cycles", "1",
                 "--config", AX12]) == 2
    play_err = capsys.readouterr().err.replace("biped play: ", "")
    assert dump_err == play_err and "--gait" in dump_err


def test_the_paper_gait_still_dumps_a_config_without_a_body(tmp_path):
    out = tmp_path / "ax.csv"
    assert main(["dump", "--space", "servo", "--gait", "paper", "--config", AX12,
                 "--out", str(out)]) == 0
    header, data = _read(out)
    assert header == servo_csv_header(load_config(AX12).servos) and len(data) == 32


def test_help_says_which_walk(capsys):
    with pytest.raises(SystemExit):
        main(["dump", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--gait {robot,paper}" in text
    assert "default: robot with --space servo, else paper" in text
