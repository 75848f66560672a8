"""The playback speed that keeps every servo within its speed limit."""

import numpy as np
import pytest

from biped.servo.config import load_config
from biped.servo.mapping import ServoMap
from biped.gait.tempo import fit_speed, robot_speed
from biped.synthesis.walk import build_walk

AX12 = "config/examples/bioloid-ax12.yaml"


def _slewed_frames(mood, config, speed, rate=250.0):
    walk = build_walk(mood, config.proportions)
    walk = build_walk(mood, config.proportions, period_s=walk.period_s / speed)
    t = np.arange(int(2 * walk.period_s * rate)) / rate
    servo_map = ServoMap(config)
    return int(servo_map.map(walk.sample(t).angles, rate_hz=rate).slewed.sum())


@pytest.mark.parametrize("path", [None, AX12])
@pytest.mark.parametrize("mood", ["normal", "tired", "brisk"])
def test_at_the_fitted_speed_no_joint_lags_and_faster_it_does(path, mood):
    config = load_config(path)
    fit = fit_speed(build_walk(mood, config.proportions), ServoMap(config))
    assert 0 < fit.factor < 1  # these walks are too fast for the servos at their own tempo
    assert fit.peak_dps * fit.factor == pytest.approx(fit.limit_dps)
    assert _slewed_frames(mood, config, fit.factor * 0.995) == 0
    assert _slewed_frames(mood, config, fit.factor * 1.1) > 0


def test_robot_speed_is_the_slowest_mood_so_every_shipped_mood_fits():
    from biped.synthesis.mood import mood_names

    config = load_config()
    speed = robot_speed(config)
    servo_map = ServoMap(config)
    factors = {m: fit_speed(build_walk(m, config.proportions), servo_map).factor
               for m in mood_names()}
    assert speed.factor == pytest.approx(min(factors.values()))
    assert all(speed.factor <= f for f in factors.values())
