"""One mood file walks on any body: the values a body needs are fitted from the mood's own
(biped.synthesis.bodyfit), with the paper's rules kept on that body."""

import textwrap
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from biped.errors import RuleError
from biped.servo.config import load_config, parse_config
from biped.synthesis.bodyfit import SWING_MARGIN, swing_clearance
from biped.synthesis.mood import load_mood, mood_names
from biped.synthesis.skeleton import JOINT_LIMITS
from biped.synthesis.proportions import LENGTH_FIELDS, load_proportions
from biped.synthesis.walk import _ANCHOR, build_walk

ROOT = Path(__file__).resolve().parents[1]
OP3_CONFIG = ROOT / "config" / "servos.yaml"
BIOLOID_CONFIG = ROOT / "config" / "examples" / "bioloid-ax12.yaml"
BODIES = {"op3": load_config(OP3_CONFIG).proportions,
          "bioloid": load_config(BIOLOID_CONFIG).proportions}


def _swing_heights(walk, n=2048):
    """The swing foot's lowest point above the ground, per phase of the first half, from the
    walk's own frames (not the fit's samples)."""
    ph = (np.arange(n) + 0.5) / (2 * n)
    _, _, _, fp = walk._in_cycle(ph)
    q = np.minimum(np.floor(ph * 4).astype(int), 3)
    swing = fp[:, :2, 2].min(axis=1)  # the left foot is airborne in the first half
    return ph, swing - fp[np.arange(n), _ANCHOR[q], 2]


@pytest.mark.parametrize("interp", ["linear", "smooth"])
@pytest.mark.parametrize("body", sorted(BODIES))
def test_every_shipped_mood_walks_on_every_shipped_body_with_the_margins(body, interp):
    p = BODIES[body]
    for name in mood_names():
        walk = build_walk(name, p, interp=interp)  # the rules are checked: no RuleError
        ph, height = _swing_heights(walk)
        mid = (ph >= 0.125) & (ph <= 0.375)
        assert height[mid].min() >= SWING_MARGIN * p.leg_length * 0.99, name
        assert height[~mid].min() >= -1e-3 * p.leg_length, name  # the hand-overs' graze
        assert walk.keyframes.fitted, name  # the human values would scrape: they were fitted


def test_a_mood_that_already_keeps_the_rules_is_not_changed():
    human = load_proportions("human")
    tall = replace(human, name="tall", **{k: getattr(human, k) * 1.1 for k in LENGTH_FIELDS})
    for name in mood_names():
        for p in (human, tall):
            walk = build_walk(name, p)
            assert walk.keyframes.fitted == (), (name, p.name)
        own = build_walk(name, human).keyframes
        assert np.allclose(build_walk(name, tall).keyframes.values, own.values, atol=1e-9)


def test_the_fit_moves_little_and_keeps_the_moods_apart_on_the_op3():
    p = BODIES["op3"]
    walks = {name: build_walk(name, p) for name in mood_names()}
    for name, w in walks.items():
        mood = load_mood(name)
        for leg in ("support", "airborne"):
            for dof in ("thigh.x", "shin.x", "heel.x"):
                own = np.array([np.nan if v is None else v for v in mood.leg(leg)[dof]])
                fitted = np.array(w.keyframes.support[dof] if leg == "support"
                                  else w.keyframes.airborne[dof])
                moved = np.abs(np.nan_to_num(fitted - own))
                assert moved.max() < 8.0, (name, leg, dof)  # degrees
    speed = {n: w.speed_mps for n, w in walks.items()}
    stride = {n: w.stride_m for n, w in walks.items()}
    for slow in ("tired", "sad", "bored"):
        assert speed[slow] < speed["normal"] < speed["brisk"], slow
        assert stride[slow] < stride["normal"] < stride["brisk"], slow


MY_MOOD = """\
    description: proud, chest out
    base: normal
    airborne:
      shin.x: {passing: 66}
    posture:
      chest.x: -5
"""


@pytest.mark.parametrize("interp", ["linear", "smooth"])
def test_a_users_mood_written_for_the_human_builds_on_the_robots_without_edits(tmp_path, interp):
    path = tmp_path / "proud.yaml"
    path.write_text(textwrap.dedent(MY_MOOD))
    human = build_walk(str(path), interp=interp)
    assert human.keyframes.airborne["shin.x"][2] == 66.0
    for body, p in BODIES.items():
        walk = build_walk(str(path), p, interp=interp)
        assert walk.mood.posture["chest.x"] == -5
        mid, _ = swing_clearance(walk.keyframes.support, walk.keyframes.airborne, walk.mood, p)
        assert mid >= SWING_MARGIN - 1e-9, body
        # the fitted knee is the mood's own change, carried over: more swing than normal's
        normal = build_walk("normal", p, interp=interp).keyframes.airborne["shin.x"][2]
        assert walk.keyframes.airborne["shin.x"][2] > normal - 1.0, body


def test_a_mood_broken_on_the_human_is_refused_on_a_robot_too_saying_so(tmp_path):
    path = tmp_path / "low.yaml"
    path.write_text("airborne:\n  shin.x: [14.3, 46.9, 48, 27.9]\n  heel.x: [4.4, -13.8, -10, 6.3]\n")
    with pytest.raises(RuleError, match="below the ground") as human:
        build_walk(str(path))
    assert human.value.checked_for is None
    with pytest.raises(RuleError, match="on the human body the mood is written for") as robot:
        build_walk(str(path), BODIES["op3"])
    assert robot.value.breaches == human.value.breaches


def test_a_mood_refused_only_on_the_robot_names_the_proportions_and_the_config(tmp_path):
    """A body no walk fits (a sole three legs long) is refused with where it came from."""
    text = OP3_CONFIG.read_text().replace(
        "proportions: op3\n",
        "proportions: {base: op3, name: flipper, heel_back: 0.4, ball_front: 0.4}\n")
    path = tmp_path / "flipper.yaml"
    path.write_text(text)
    config = parse_config(text, file=str(path), path=path)
    build_walk("normal")  # the mood itself keeps the rules
    with pytest.raises(RuleError) as err:
        build_walk("normal", config.proportions)
    assert f"checked for the proportions 'flipper' of {path}" in str(err.value)


@pytest.mark.parametrize("interp", ["linear", "smooth"])
def test_a_long_stride_whose_rear_hip_reaches_its_limit_is_still_fitted(tmp_path, interp):
    # on the Bioloid's long sole this stride needs the rear hip at its -30 deg limit while
    # the fit is under way; the fit goes on until the feet can be put exactly down
    path = tmp_path / "long.yaml"
    path.write_text(textwrap.dedent("""\
        support:
          thigh.x: [28.9, 21.8, 3.6, -9.7]
          shin.x: [2.9, 20.0, 11.3, 11.8]
          heel.x: [-1.1, ~, ~, 12.6]
        airborne:
          thigh.x: [~, -17.6, 29.8, 30.7]
          shin.x: [16.5, 47.2, 73.3, 26.5]
          heel.x: [12.1, -22.9, -0.4, 4.3]
        pelvis:
          y: [0.0, 3.3, 3.4, 0.2]
          z: [5.3, 4.8, 0.0, -0.7]
    """))
    p = BODIES["bioloid"]
    walk = build_walk(str(path), p, interp=interp)  # no RuleError
    assert walk.keyframes.fitted
    ph, height = _swing_heights(walk)
    mid = (ph >= 0.125) & (ph <= 0.375)
    assert height[mid].min() >= SWING_MARGIN * p.leg_length * 0.99
    assert walk.keyframes.airborne["thigh.x"][0] >= JOINT_LIMITS["left_thigh.x"][0]
