"""Every shipped mood maps onto both shipped robots within every limit, and whatever had to
be clamped or slowed is in the report; no shipped mood needs a clamp on a shipped robot."""

from pathlib import Path

import numpy as np
import pytest

from biped.gait.tempo import robot_speed
from biped.synthesis.mood import list_moods, mood_names
from biped.servo.config import load_config
from biped.servo.mapping import ServoMap
from biped.synthesis.walk import build_walk

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = [ROOT / "config" / "servos.yaml", ROOT / "config" / "examples" / "bioloid-ax12.yaml"]
RATE = 125.0


@pytest.mark.parametrize("path", CONFIGS, ids=["op3", "bioloid-ax12"])
def test_every_mood_maps_within_limits_or_reports_its_clamps(path):
    config = load_config(path)
    moods = [name for name, _ in list_moods()]
    assert moods
    for name in moods:
        walk = build_walk(name, config.proportions)
        frames = walk.sample(np.arange(0.0, 2 * walk.period_s, 1.0 / RATE))
        smap = ServoMap(config)
        start = smap.rest_deg  # the robot stands in its rest pose before the walk
        mapped = smap.map(frames.angles, rate_hz=RATE, previous_deg=start)
        lo, hi = smap.lower_position, smap.upper_position
        assert np.all(mapped.position >= lo) and np.all(mapped.position <= hi), name
        steps = smap.speed_limit_dps / RATE
        seq = np.vstack([start, mapped.deg])
        assert np.all(np.abs(np.diff(seq, axis=0)) <= steps + 1e-9), name
        report = smap.report
        for i, joint in enumerate(smap.joints):
            assert report[joint].clamped_frames == int(mapped.clamped[:, i].sum()), (name, joint)
            assert report[joint].slewed_frames == int(mapped.slewed[:, i].sum()), (name, joint)
        assert bool(smap.report_lines()) == (mapped.any_clamped or mapped.any_slewed), name


@pytest.mark.parametrize("path", CONFIGS, ids=["op3", "bioloid-ax12"])
def test_no_shipped_mood_clamps_on_a_shipped_robot(path):
    """At the robot's own speed (play's default, --speed auto): no joint beyond a limit and
    none lagging behind its speed limit, in any mood or in a blend."""
    config = load_config(path)
    speed = robot_speed(config).factor
    for name in mood_names() + ["tired:0.5", "brisk:0.5"]:
        walk = build_walk(name, config.proportions)
        t = np.arange(0.0, 2 * walk.period_s / speed, 1.0 / RATE)
        smap = ServoMap(config)
        angles = walk.sample(t * speed).angles
        start = smap.joint_degrees(angles[:1])[0]  # play ramps to the walk's first frame
        smap.map(angles, rate_hz=RATE, previous_deg=start)
        for joint, report in smap.report.items():
            assert report.clamped_frames == 0, (name, str(report))
            # the robot's speed puts the fastest joint exactly at its limit: rounding only
            assert report.largest_lag_deg < 0.01, (name, str(report))
