"""biped.gait.moodgait: a mood's paper walk turned into gait parameters for a robot body.

Properties: the moods keep their order and their ratios to the normal walk in cadence,
stride, swing height and lean (one spatial and one tempo factor for all of them; the
clearance Froude's scaled like the stride, never below LIFT_FLOOR of it); the
factors are derived for the body and config (a bigger body gets its own), and at them
every shipped mood plans within its limits; arm and head curves come from the paper walk
on the robot's own proportions; the mood files' double_support key.
"""

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from biped.gait import cache
from biped.gait.body import load_body
from biped.gait.moodgait import (DUTY_SHARE, LIFT_FLOOR, STRIDE_LEGS, SUPPORT_SHARE,
                                 figures, gait_params, leg_length_m, robot_factors)
from biped.synthesis import skeleton
from biped.synthesis.mood import default_double_support, load_mood, mood_names
from biped.synthesis.walk import build_walk

from conftest import OP3_XML


@pytest.fixture(scope="module")
def params(op3):
    body, config = op3
    return {m: gait_params(m, body, config) for m in mood_names()}


def _order(values: dict) -> list:
    return sorted(values, key=values.get)


def test_the_moods_keep_their_order_and_ratios_on_the_robot(op3, params):
    body, config = op3
    human = {m: build_walk(m, "human") for m in mood_names()}
    fig = {m: figures(m, body, config) for m in mood_names()}
    # cadence and stride: in proportion to the paper walk's, mood by mood
    for m in mood_names():
        assert params[m].period_s / params["normal"].period_s == pytest.approx(
            human[m].period_s / human["normal"].period_s, rel=1e-9)
        assert params[m].stride_m / params["normal"].stride_m == pytest.approx(
            human[m].stride_m / human["normal"].stride_m, rel=1e-9)
        assert params[m].step_height_m / params["normal"].step_height_m == pytest.approx(
            fig[m].clearance_m / fig["normal"].clearance_m, rel=1e-9)
    per = {m: p.period_s for m, p in params.items()}
    assert _order(per) == _order({m: w.period_s for m, w in human.items()})
    assert _order(per) == ["brisk", "normal", "bored", "tired", "sad"]
    stride = {m: p.stride_m for m, p in params.items()}
    assert _order(stride)[0] == "sad" and _order(stride)[-1] == "brisk"
    # tired: slower, shorter, lower swing, bent forward beside normal
    t, n = params["tired"], params["normal"]
    assert t.period_s > n.period_s and t.stride_m < n.stride_m
    assert t.step_height_m < n.step_height_m
    assert min(p.step_height_m for p in params.values()) == t.step_height_m
    assert t.torso_pitch_deg > n.torso_pitch_deg
    # the trunk lean is the paper walk's abdomen + chest
    lean = {m: p.torso_pitch_deg for m, p in params.items()}
    assert lean == pytest.approx({"normal": 0.0, "bored": 8.0, "brisk": 2.0, "sad": 14.0,
                                  "tired": 16.0})
    # double support from the mood files (the robot's share of it): tired and sad longer,
    # brisk shorter
    ds = {m: p.double_support for m, p in params.items()}
    assert ds["tired"] > ds["normal"] and ds["sad"] > ds["normal"] > ds["brisk"]
    assert ds == pytest.approx({m: SUPPORT_SHARE * load_mood(m).double_support_share
                                for m in ds})


def test_one_spatial_and_one_tempo_factor_for_every_mood(op3, params):
    body, config = op3
    f = robot_factors(body, config)
    lam = leg_length_m(body) / 0.93
    assert f.leg_ratio == pytest.approx(lam)
    for m, p in params.items():
        w = build_walk(m, "human")
        assert p.period_s == pytest.approx(w.period_s * math.sqrt(lam) / f.tempo)
        assert p.stride_m == pytest.approx(w.stride_m * lam * f.spatial)
    assert 0 < f.spatial <= 1 and 0 < f.tempo <= 1
    # the spatial factor never gives a stride beyond the cap
    assert max(p.stride_m for p in params.values()) <= STRIDE_LEGS * leg_length_m(body) + 1e-9
    assert f.spatial_by and f.tempo_by


def test_the_clearance_goes_with_the_stride_down_to_its_floor(op3, params):
    """The swing clearance is the mood's (H_h) scaled by the body (lambda) and by the
    stride's spatial factor, but never below LIFT_FLOOR of Froude's: at the robot's pace a
    clearance of the stride's share left softer servos' soles 2 mm up, scuffing."""
    body, config = op3
    f = robot_factors(body, config)
    fig = {m: figures(m, body, config) for m in mood_names()}
    L = leg_length_m(body)
    assert f.lift == pytest.approx(max(f.spatial, LIFT_FLOOR))
    for m, p in params.items():
        assert p.step_height_m == pytest.approx(fig[m].clearance_m * f.leg_ratio * f.lift,
                                                rel=1e-9)
    h = {m: p.step_height_m for m, p in params.items()}
    # the moods' ratios to normal are the paper walk's: tired lowest, brisk highest
    for m in h:
        assert h[m] / h["normal"] == pytest.approx(fig[m].clearance_m / fig["normal"].clearance_m,
                                                   rel=1e-9)
    assert h["tired"] < h["sad"] < h["normal"] < h["bored"] < h["brisk"]
    assert _order(h) == _order({m: g.clearance_m for m, g in fig.items()})
    # tired shuffles, yet clears a cable: 0.04 leg lengths (10 mm); normal 0.06 (15 mm)
    assert h["tired"] >= 0.04 * L and h["normal"] >= 0.06 * L


def test_the_pace_is_the_servos_drive(op3, params):
    """The tempo is the fastest at which no shipped mood asks a servo's drive for more
    than it gives (duty beyond 1, the torque-speed line) for more than DUTY_SHARE of its
    cycle and stop: close to that share, and within it."""
    from biped.gait.track import GaitTrack, TrackEntry

    body, config = op3
    f = robot_factors(body, config)
    assert "drive" in f.tempo_by
    worst = 0.0
    for m in ("brisk", "normal", "sad"):
        track = GaitTrack(body, [TrackEntry(params[m], 2, m)], config=config)
        j, share = track.checks.saturated()
        worst = max(worst, share)
        assert share <= DUTY_SHARE * 1.1, (m, track.joint_names[j], share)
    # brisk, the fastest, sets it: its drive saturates near the share
    assert worst >= 0.5 * DUTY_SHARE
    # three times the pace the walk had with the stall torque only (normal 0.051 m/s)
    v = {m: p.stride_m / p.period_s for m, p in params.items()}
    assert v["normal"] >= 0.15 and v["brisk"] >= 0.2


def test_the_arms_and_head_follow_the_paper_walk_on_the_robot(op3, params):
    body, config = op3
    f = robot_factors(body, config)
    from biped.servo.mapping import ServoMap

    smap = ServoMap(config)
    for m in ("normal", "brisk"):
        cur = params[m].upper
        assert "r_sho_pitch" in cur.joints and "head_tilt" in cur.joints
        walk = build_walk(m, config.proportions, interp="smooth")
        ph = np.arange(64) / 64
        want = smap.joint_degrees(walk.angles_at(ph))[:, smap.joints.index("r_sho_pitch")]
        got = cur.at(ph)[:, cur.joints.index("r_sho_pitch")]
        # the swing about its mean, scaled by the arms' factor (at least the stride's);
        # the mean as it is
        assert f.arms >= f.spatial
        assert got.mean() == pytest.approx(want.mean(), abs=0.05)
        assert np.ptp(got) == pytest.approx(f.arms * np.ptp(want), rel=0.03)
        assert np.corrcoef(got, want)[0, 1] > 0.999
    # brisk swings its arms more than normal, tired and sad hardly at all
    swing = {m: np.ptp(p.upper.at(np.arange(64) / 64)[:, p.upper.joints.index("r_sho_pitch")])
             for m, p in params.items()}
    assert swing["brisk"] > swing["normal"] > swing["tired"] > swing["sad"]
    # head tilt: the head relative to the trunk (neck.x + head.x); the OP3's tilt servo
    # turns the face down for negative angles
    tired = load_mood("tired")
    want = tired.posture["neck.x"] + tired.posture["head.x"]
    k = params["tired"].upper.joints.index("head_tilt")
    assert params["tired"].upper.mean_deg[k] == pytest.approx(-want, abs=1e-6)
    # sad's 40 deg exceeds the OP3's 35 deg tilt: held 1 deg inside, and said so
    fig = figures("sad", body, config)
    k = fig.upper.joints.index("head_tilt")
    assert fig.upper.extremes_deg()[0][k] >= -35.0 + 1.0 - 1e-9
    assert any("head_tilt" in n for n in fig.notes)


def _scaled_op3(path: Path, k: float) -> Path:
    """The OP3 scaled by ``k`` (lengths k, masses k^3, inertias k^5, servos k^4)."""
    tree = ET.parse(OP3_XML)

    def scale(el, attr, by):
        if attr in el.attrib:
            el.set(attr, " ".join(f"{float(v) * by:.9g}" for v in el.get(attr).split()))

    for el in tree.iter():
        if el.tag in ("body", "joint", "geom", "site"):
            scale(el, "pos", k)
        if el.tag == "geom":
            scale(el, "size", k)
            scale(el, "fromto", k)
        if el.tag == "inertial":
            scale(el, "pos", k)
            scale(el, "mass", k ** 3)
            scale(el, "diaginertia", k ** 5)
        if el.tag == "position":
            scale(el, "kp", k ** 4)
            scale(el, "forcerange", k ** 4)
        if el.tag == "joint":
            scale(el, "damping", k ** 4)
            scale(el, "armature", k ** 5)
    out = path / "big_op3.xml"
    tree.write(out)
    return out


@pytest.mark.slow  # a second body's factors, derived cold
def test_a_users_body_gets_its_own_factors(op3, tmp_path):
    body, config = op3
    big = load_body(_scaled_op3(tmp_path, 1.5))
    assert leg_length_m(big) == pytest.approx(1.5 * leg_length_m(body))
    f, g = robot_factors(body, config), robot_factors(big, config)
    assert g.leg_ratio == pytest.approx(1.5 * f.leg_ratio)
    assert (g.spatial, g.tempo) != pytest.approx((f.spatial, f.tempo), rel=1e-3)
    # derived again for that body: cached under its own key, the OP3's unchanged
    assert robot_factors(body, config) == f
    p = gait_params("brisk", big, config)
    assert p.period_s == pytest.approx(build_walk("brisk", "human").period_s
                                       * math.sqrt(g.leg_ratio) / g.tempo)


def test_the_double_support_key(tmp_path):
    shipped = {m: load_mood(m).double_support for m in mood_names()}
    assert shipped == {"normal": 0.20, "bored": 0.25, "brisk": 0.16, "sad": 0.32,
                       "tired": 0.29}
    # a user's mood with its own cadence and no double_support: the rule of its cycle
    (tmp_path / "slow.yaml").write_text("cycle_s: 1.4\n")
    slow = load_mood(str(tmp_path / "slow.yaml"))
    assert slow.double_support is None
    assert slow.double_support_share == pytest.approx(0.2 * (1.4 / 1.1) ** 1.5)
    assert default_double_support(5.0) == 0.4 and default_double_support(0.2) == 0.1
    # one that keeps its base's cadence keeps its base's share
    (tmp_path / "mine.yaml").write_text("base: tired\nposture: {head.x: 5}\n")
    assert load_mood(str(tmp_path / "mine.yaml")).double_support == 0.29
    # a blend blends it
    assert load_mood("tired:0.5").double_support == pytest.approx(0.245)
    from biped.errors import MoodError

    (tmp_path / "bad.yaml").write_text("double_support: 0.9\n")
    with pytest.raises(MoodError, match=r"bad.yaml:1: double_support: 0.9 is out of range"):
        load_mood(str(tmp_path / "bad.yaml"))


def test_the_paper_walk_does_not_read_double_support():
    """--gait paper stays exactly the paper: a mood differing only in double_support
    walks the same."""
    base = load_mood("tired")
    import dataclasses

    other = dataclasses.replace(base, double_support=0.5)
    a = build_walk(base, "human").sample(np.linspace(0, 1.4, 50))
    b = build_walk(other, "human").sample(np.linspace(0, 1.4, 50))
    assert np.array_equal(a.angles, b.angles) and np.array_equal(a.pelvis_pos, b.pelvis_pos)
    assert skeleton.DOFS  # the walk's dofs are the skeleton's, untouched


def test_the_cache_keys_change_with_what_they_depend_on(op3):
    body, config = op3
    assert cache.digest(b"a", 1) != cache.digest(b"a", 2)
    assert cache.digest(b"a", 1) == cache.digest(b"a", 1)
