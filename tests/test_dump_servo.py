"""`biped dump --space servo`: what each servo is told, frame by frame."""

import numpy as np
import pytest

from biped.cli import main
from biped.servo.config import load_config
from biped.servo.mapping import ServoMap, servo_csv_header
from biped.gait.tempo import robot_speed
from biped.synthesis.walk import build_walk

AX12 = "config/examples/bioloid-ax12.yaml"


def _read(path):
    with open(path) as fh:
        header = fh.readline().strip().split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


@pytest.mark.parametrize("config", [None, AX12])
def test_servo_csv_equals_the_map_of_the_sampled_walk(tmp_path, config):
    out = tmp_path / "servo.csv"
    args = ["dump", "--space", "servo", "--gait", "paper", "--mood", "tired", "--rate", "125",
            "--cycles", "2", "--out", str(out)] + (["--config", config] if config else [])
    assert main(args) == 0
    cfg = load_config(config)
    header, data = _read(out)
    assert header == servo_csv_header(cfg.servos)
    # servo space defaults to the robot's speed, as `biped play --gait paper` does
    walk = build_walk("tired", cfg.proportions)
    speed = robot_speed(cfg).playback
    assert speed < 1
    walk = build_walk("tired", cfg.proportions, period_s=walk.period_s / speed)
    n = walk.frame_count(125.0, cycles=2)
    assert len(data) == n
    t = np.arange(n) / 125.0
    np.testing.assert_allclose(data[:, 0], t, atol=1e-6)
    expected = ServoMap(cfg).map(walk.sample(t).angles, rate_hz=125.0)
    np.testing.assert_allclose(data[:, 3::2], expected.deg, atol=5e-5)
    np.testing.assert_array_equal(data[:, 4::2].astype(np.int64), expected.position)
    # every position inside its servo's limits, every step within its speed limit
    lo = np.array([s.min_position for s in cfg.servos])
    hi = np.array([s.max_position for s in cfg.servos])
    pos = data[:, 4::2]
    assert ((pos >= np.minimum(lo, hi)) & (pos <= np.maximum(lo, hi))).all()
    step = np.array([s.speed_limit_dps for s in cfg.servos]) / 125.0
    assert (np.abs(np.diff(data[:, 3::2], axis=0)) <= step + 1e-6).all()


def test_servo_space_is_csv_only(capsys):
    assert main(["dump", "--space", "servo", "--format", "bvh"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--space" in err[0]


def test_speed_scales_the_cycle_and_bad_speeds_are_refused(tmp_path, capsys):
    out = tmp_path / "half.csv"
    assert main(["dump", "--mood", "normal", "--speed", "0.5", "--frames-per-cycle", "32",
                 "--out", str(out)]) == 0
    times = np.loadtxt(out, delimiter=",", skiprows=1, usecols=0)
    assert len(times) == 32
    assert times[-1] * 32 / 31 == pytest.approx(2 * build_walk("normal").period_s, rel=1e-6)
    for bad in ("-1", "0", "fast", "5"):
        capsys.readouterr()
        assert main(["dump", "--speed", bad]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--speed" in err[0]
