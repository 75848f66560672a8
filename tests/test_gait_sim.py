"""The balanced walk in MuJoCo, short: a few cycles of normal and tired on biped's OP3
(tools/bench_track_sim.py --fast; the whole bench walks every mood 30 cycles in 3 worlds).
A physics result counts only from the simulation: upright, forward >= 80 % of the plan,
little drift and turn, no command beyond a joint limit, the swing foot as high as planned."""

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def bench():
    pytest.importorskip("mujoco", reason="the simulation needs the sim extra (mujoco)")
    spec = importlib.util.spec_from_file_location("bench_track_sim", ROOT / "tools" / "bench_track_sim.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["bench_track_sim"] = mod  # its dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("mood", ["normal", "tired"])
def test_a_few_cycles_walk_upright_and_straight(bench, op3, mood):
    from biped.gait.track import GaitTrack

    body, config = op3
    track = GaitTrack(body, bench.entries(mood, 4), config=config)
    r = bench.simulate(track, mood, "nominal", config)
    assert r.fell_at_s is None
    assert r.forward_m >= 0.8 * r.planned_m
    assert abs(r.drift_m) <= 0.1 * r.forward_m and abs(r.turn_deg) <= 10.0
    assert r.beyond_limits == 0 and r.passed
    assert r.lean_deg == pytest.approx(track.entries[0].params.torso_pitch_deg, abs=1.0)
    # the swing foot rises as high as planned (the lowest sole corner's highest point in
    # a swing): no drag from servo sag; normal 17 mm, tired (a shuffle) 10 mm
    plan = track.entries[0].params.step_height_m
    assert r.swing_height_m == pytest.approx(plan, rel=0.15)
    assert r.swing_height_m >= {"normal": 14e-3, "tired": 8e-3}[mood]
    # at the robot's own pace (three times the 51 mm/s normal walked before the servos
    # had their torque-speed line), and the simulated robot covers it (>= 80 % above)
    p = track.entries[0].params
    assert p.stride_m / p.period_s >= {"normal": 0.15, "tired": 0.10}[mood]
