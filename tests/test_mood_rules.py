"""Moods: loading, inheritance, blends, validation (every bad input names file/line/key)."""

import subprocess
import sys
import textwrap

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from biped import cli
from biped.synthesis import skeleton
from biped.errors import MoodError, RuleError
from biped.synthesis.keyframes import EXTREMA
from biped.synthesis.mood import list_moods, load_mood, mood_names
from biped.synthesis.walk import build_walk

IDX = skeleton.DOF_INDEX


def write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def assert_extrema_at_their_instants(walk):
    n = 512
    a = walk.angles_at(np.arange(n) / n)
    for part, spec in EXTREMA.items():
        v = a[:, IDX[part if part.startswith("pelvis") else f"left_{part}"]]
        v = np.roll(v, -n // 2)  # the left leg's own cycle starts half a cycle later
        if part.startswith("pelvis"):
            v = -v
        for pos, kind in spec.items():
            i = pos * n // 8
            w = v[np.r_[i - n // 16:i + n // 16 + 1] % n]
            assert (v[i] >= w.max() - 1e-9) if kind.endswith("max") else (v[i] <= w.min() + 1e-9)
            if kind in ("max", "min"):
                assert (v[i] >= v.max() - 1e-9) if kind == "max" else (v[i] <= v.min() + 1e-9)


def test_shipped_moods_list_with_descriptions_and_differ_from_normal():
    moods = dict(list_moods())
    assert {"normal", "tired", "bored", "brisk", "sad"} <= set(moods)
    assert all(desc and "\n" not in desc for desc in moods.values())
    normal = build_walk("normal")
    for name in moods:
        if name == "normal":
            continue
        w = build_walk(name)
        differs = [abs(w.stride_m - normal.stride_m) > 0.05,
                   abs(w.speed_mps - normal.speed_mps) > 0.1,
                   bool(w.mood.posture),
                   np.abs(w.keyframes.values[:, IDX["right_upper_arm.x"]]
                          - normal.keyframes.values[:, IDX["right_upper_arm.x"]]).max() > 5]
        assert any(differs), name


@pytest.mark.parametrize("interp", ["linear", "smooth"])
@pytest.mark.parametrize("props", ["human", "op3"])
@settings(max_examples=50, deadline=None)
@given(name=st.sampled_from(mood_names()), weight=st.floats(0.0, 1.0))
def test_random_blends_pass_the_rules_and_keep_the_extrema(props, interp, name, weight):
    w = build_walk(f"{name}:{weight}", props, interp=interp)
    assert_extrema_at_their_instants(w)
    lo = np.array([skeleton.JOINT_LIMITS[d][0] for d in skeleton.DOFS])
    hi = np.array([skeleton.JOINT_LIMITS[d][1] for d in skeleton.DOFS])
    a = w.angles_at(np.arange(256) / 256)
    assert np.all(a >= lo - 1e-9) and np.all(a <= hi + 1e-9)


def test_blend_interpolates_parameters():
    n, t = load_mood("normal"), load_mood("tired")
    half = load_mood("tired:0.5")
    assert half.cycle_s == pytest.approx((n.cycle_s + t.cycle_s) / 2)
    assert half.support["shin.x"][1] == pytest.approx((n.support["shin.x"][1] + t.support["shin.x"][1]) / 2)
    assert load_mood("tired:1").support == t.support
    assert build_walk("tired:0").keyframes.values == pytest.approx(build_walk("normal").keyframes.values)


def test_user_file_inherits_and_overrides_only_what_differs(tmp_path):
    p = write(tmp_path, "proud.yaml", """\
        description: chest out
        base: normal
        airborne:
          shin.x: {passing: 66.0}
        posture:
          chest.x: -5
    """)
    m, n = load_mood(str(p)), load_mood("normal")
    assert m.airborne["shin.x"][2] == 66.0
    assert m.airborne["shin.x"][:2] == n.airborne["shin.x"][:2]
    assert m.support == n.support and m.posture["chest.x"] == -5
    w = build_walk(str(p))
    assert w.keyframes.values[0, IDX["chest.x"]] == -5
    assert build_walk(f"{p}:0.5").mood.posture["chest.x"] == pytest.approx(-2.5)


def test_a_mood_breaking_rules_lists_every_breach_by_dof_and_keyframe(tmp_path):
    p = write(tmp_path, "broken.yaml", """\
        support:
          shin.x: [30.0, 17.3, 7.6, 12.5]
          heel.x: [1.3, 5.0, ~, 8.4]
        pelvis:
          y: [1.0, 2.0, 2.2, 0.5]
    """)
    with pytest.raises(RuleError) as err:
        build_walk(str(p))
    text = str(err.value)
    assert str(p) in text
    breaches = err.value.breaches
    assert len(breaches) >= 3
    assert any(b.startswith("shin.x at extended (support leg, frame 0)") for b in breaches)
    assert any("heel.x (support leg) at recoil (frame 4)" in b and "foot flat" in b for b in breaches)
    assert any(b.startswith("pelvis.y at extended (frame 0)") for b in breaches)


def test_a_swing_foot_below_the_ground_is_listed_with_the_other_breaches(tmp_path):
    swing = "airborne:\n  shin.x: [14.3, 46.9, 48, 27.9]\n  heel.x: [4.4, -13.8, -10, 6.3]\n"
    only = write(tmp_path, "low.yaml", swing)
    with pytest.raises(RuleError) as err:
        build_walk(str(only))
    assert len(err.value.breaches) == 1 and "below the ground" in err.value.breaches[0]
    both = write(tmp_path, "both.yaml", swing + "support:\n  heel.x: [1.0, ~, ~, 30]\n")
    with pytest.raises(RuleError) as err:
        build_walk(str(both))
    breaches = err.value.breaches
    assert any("below the ground" in b for b in breaches)
    assert any(b.startswith("heel.x (support leg) at anticipation") for b in breaches)


@pytest.mark.parametrize("text,key,line", [
    ("posture:\n  tail.x: 3\n", "posture.tail.x", 2),
    ("posture:\n  head.x: 80\n", "posture.head.x", 2),
    ("posture:\n  right_thigh.x: 3\n", "posture.right_thigh.x", 2),
    ("support:\n  shin.x: [5, 17, 300, 12]\n", "support.shin.x[2]", 2),
    ("support:\n  knee.x: [5, 17, 3, 12]\n", "support.knee.x", 2),
    ("airborne:\n  shin.x: [5, 17, 3]\n", "airborne.shin.x", 2),
    ("airborne:\n  shin.x: {swing: 3}\n", "airborne.shin.x.swing", 2),
    ("cycle_s: -1\n", "cycle_s", 1),
    ("hands:\n  right: [[0, 0, -1], [0, 0], [0, 0, -1], [0, 0, -1]]\n", "hands.right[1]", 2),
    ("speed: 3\n", "speed", 1),
    ("base: nosuchmood\n", "base", 1),
    ("for_proportions:\n  op3: {}\n", "for_proportions", 1),  # no longer read: refused
])
def test_bad_mood_files_name_file_line_and_key(tmp_path, text, key, line):
    p = write(tmp_path, "bad.yaml", text)
    with pytest.raises(MoodError) as err:
        load_mood(str(p))
    assert err.value.file == str(p.resolve())
    assert err.value.key == key
    assert err.value.line == line


def test_malformed_yaml_and_unknown_names():
    with pytest.raises(MoodError, match="unknown mood 'grumpy'"):
        load_mood("grumpy")
    with pytest.raises(MoodError, match="blend weight"):
        load_mood("tired:1.5")
    with pytest.raises(MoodError, match="does not exist"):
        load_mood("./nowhere.yaml")


def test_malformed_yaml_names_the_line(tmp_path):
    p = write(tmp_path, "bad.yaml", "support:\n  shin.x: [1, 2\n  heel.x: 3\n")
    with pytest.raises(MoodError) as err:
        load_mood(str(p))
    assert "malformed YAML" in str(err.value) and err.value.line is not None


def test_a_duplicate_key_or_a_file_not_in_utf8_is_refused(tmp_path):
    p = write(tmp_path, "dup.yaml", "support:\n  shin.x: [0.5, 17.3, 7.9, 12.5]\n"
                                    "airborne: {}\nsupport:\n  shin.x: [0.5, 17.3, 7.9, 13]\n")
    with pytest.raises(MoodError, match=r"duplicate key \(first on line 1\)") as err:
        load_mood(str(p))
    assert (err.value.key, err.value.line) == ("support", 4)
    p = write(tmp_path, "dup2.yaml", "posture:\n  head.x: 3\n  head.x: 4\n")
    with pytest.raises(MoodError, match=r"line 2") as err:
        load_mood(str(p))
    assert (err.value.key, err.value.line) == ("posture.head.x", 3)
    p = tmp_path / "latin1.yaml"
    p.write_bytes("description: caf\xe9\n".encode("latin-1"))
    with pytest.raises(MoodError, match="UTF-8"):
        load_mood(str(p))


def test_a_base_path_is_relative_to_the_file_that_names_it(tmp_path, monkeypatch):
    (tmp_path / "sub").mkdir()
    write(tmp_path, "parent.yaml", "cycle_s: 2.0\n")  # a namesake in the working directory
    write(tmp_path, "sub/parent.yaml", "cycle_s: 1.5\n")
    child = write(tmp_path, "sub/child.yaml", "base: ./parent.yaml\n")
    monkeypatch.chdir(tmp_path)
    assert load_mood(str(child)).cycle_s == 1.5


def test_inheritance_loop_is_refused(tmp_path):
    write(tmp_path, "a.yaml", "base: ./b.yaml\n")
    write(tmp_path, "b.yaml", "base: ./a.yaml\n")
    with pytest.raises(MoodError, match="inheritance loop"):
        load_mood(str(tmp_path / "a.yaml"))


@pytest.mark.parametrize("argv,needle", [
    (["dump", "--mood", "grumpy"], "unknown mood"),
    (["dump", "--rate", "0"], "--rate"),
    (["dump", "--rate", "-5"], "--rate"),
    (["dump", "--rate", "inf"], "--rate"),
    (["dump", "--rate", "nan"], "--rate"),
    (["dump", "--cycles", "inf"], "--cycles"),
    (["dump", "--out", "."], "is a directory"),
    (["dump", "--cycles", "0"], "--cycles"),
    (["dump", "--duration", "-1"], "--duration"),
    (["dump", "--frames-per-cycle", "0"], "--frames-per-cycle"),
    (["dump", "--period", "0"], "--period"),
    (["dump", "--proportions", "giant"], "unknown proportions"),
    (["dump", "--mood", "tired:2"], "blend weight"),
])
def test_bad_input_exits_2_with_one_line(capsys, argv, needle):
    assert cli.main(argv) == 2
    captured = capsys.readouterr()
    err = captured.err
    assert err.count("\n") == 1 and needle in err and "Traceback" not in err
    assert captured.out == ""  # refused before a row is written


def test_bad_mood_file_via_the_real_command(tmp_path):
    beyond = write(tmp_path, "beyond.yaml", "posture:\n  head.x: 80\n")
    broken = write(tmp_path, "broken.yaml", "support:\n  shin.x: [30, 17.3, 7.6, 12.5]\n")
    unknown = write(tmp_path, "unknown.yaml", "posture:\n  tail.y: 1\n")
    malformed = write(tmp_path, "malformed.yaml", "posture: [1, 2\n")
    for path, needle in ((beyond, "beyond.yaml:2: posture.head.x"), (broken, "breaks"),
                         (unknown, "unknown degree of freedom"), (malformed, "malformed YAML")):
        r = subprocess.run([sys.executable, "-m", "biped", "dump", "--mood", str(path)],
                           capture_output=True, text=True, timeout=60)
        assert r.returncode == 2, r.stderr
        assert r.stdout == ""
        assert r.stderr.count("\n") == 1 and needle in r.stderr and "Traceback" not in r.stderr


def test_a_hand_out_of_reach_names_the_file_and_line_of_its_target(tmp_path):
    from biped.errors import ReachError

    p = write(tmp_path, "reach.yaml", """\
        hands:
          left:
            - [0, 0, -1.0]
            - [0.1, 0, -0.9]
            - [0, 0, -1.6]
            - [-0.06, 0, -0.99]
    """)
    with pytest.raises(ReachError) as err:
        build_walk(str(p))
    assert (err.value.file, err.value.line) == (str(p.resolve()), 5)
    assert "left hand at passing (frame 8)" in str(err.value)


def test_every_value_beyond_a_joint_limit_is_named_in_one_error(tmp_path):
    p = write(tmp_path, "beyond.yaml", """\
        support:
          shin.x: [5, 17, 300, 12]
        posture:
          head.x: 80
    """)
    with pytest.raises(MoodError) as err:
        load_mood(str(p))
    assert (err.value.key, err.value.line) == ("support.shin.x[2]", 2)  # the first
    assert "also posture.head.x (line 4): 80 deg is beyond the joint limit" in str(err.value)


def test_a_misspelt_dof_or_weight_says_what_was_meant(tmp_path):
    for text, key, hint in (("support:\n  shinn.x: [5, 17, 3, 12]\n", "support.shinn.x", "'shin.x'"),
                            ("posture:\n  chest.xx: 3\n", "posture.chest.xx", "'chest.x'"),
                            ("airborne:\n  shin.x: {pasing: 60}\n", "airborne.shin.x.pasing",
                             "'passing'")):
        p = write(tmp_path, "typo.yaml", text)
        with pytest.raises(MoodError, match=f"did you mean {hint}") as err:
            load_mood(str(p))
        assert (err.value.key, err.value.line) == (key, 2)
    with pytest.raises(MoodError, match="blend weight 'abc' is not a number; valid: a number 0..1"):
        load_mood("tired:abc")
    p = write(tmp_path, "mine.yaml", "cycle_s: 1.2\n")
    with pytest.raises(MoodError, match="blend weight 'half' is not a number"):
        load_mood(f"{p}:half")
    assert load_mood(f"{p}:0.5").cycle_s == pytest.approx(1.15)
    with pytest.raises(MoodError, match="unknown mood 'grumpy:0.5'|unknown mood 'grumpy'"):
        load_mood("grumpy:0.5")


def test_a_hand_out_of_reach_is_told_in_arm_lengths(tmp_path):
    from biped.errors import ReachError

    p = write(tmp_path, "far.yaml", "hands:\n  left: [[0, 0, -1.2], [0, 0, -1], [0, 0, -1], [0, 0, -1]]\n")
    with pytest.raises(ReachError, match=r"target \(0.000, 0.000, -1.200\) arm lengths is 1.200 "
                                         r"arm lengths from the shoulder; valid: 0\.\d+\.\.1\.000"):
        build_walk(str(p))
