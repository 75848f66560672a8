"""The robot gait in ``biped moods``: ``--check`` plans a mood as ``biped play`` does and says
a refusal in the mood file's keys (the same line play says); ``--details`` shows what each
robot plans; the factors of the packaged robots are shipped (``biped/robots/factors.json``)."""

import dataclasses
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from biped import cli
from biped.gait import load_body
from biped.gait.moodgait import factors_key, gait_params, robot_factors, shipped_factors
from biped.servo.config import load_config, packaged_config
from biped.synthesis.walk import build_walk

ROOT = Path(__file__).resolve().parents[1]
VALID = re.compile(r"valid: (at most|at least) ([0-9.]+) s \(from normal's 1\.10 s to there, "
                   r"it plays\)")


def _op3():
    config = load_config(packaged_config("op3"))
    return config, load_body(config.body)


def _robot_line(out: str) -> str:
    return next(ln for ln in out.splitlines() if "ROBOTIS OP3" in ln and "robot gait" in ln)


# the long cycle plans slowly (each of the refusal's plans walks 3 s cycles): slow
@pytest.mark.parametrize("cycle, side", [pytest.param("3.0", "at most", marks=pytest.mark.slow),
                                         ("0.2", "at least")])
def test_a_cycle_the_robot_gait_refuses_is_said_with_its_line_and_the_range_that_plays(
        tmp_path, capsys, cycle, side):
    path = tmp_path / "cycle.yaml"
    path.write_text(f"# a mood\nbase: normal\ncycle_s: {cycle}\n")
    assert cli.main(["moods", "--check", str(path)]) == 2
    line = _robot_line(capsys.readouterr().out)
    assert f"refused: {path}:3: cycle_s: " in line and "does not play on ROBOTIS OP3" in line
    assert "stride_m" not in line and "stop_s" not in line  # the planner's own keys
    found = VALID.search(line)
    assert found and found.group(1) == side, line
    bound = float(found.group(2))
    assert 0.2 < bound < 3.0 and (bound > 1.1) == (side == "at most")

    # play refuses it in the same words
    code = cli.main(["play", "--mood", str(path), "--dry-run", "--cycles", "2"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and err[-1] == "biped play: error: " + line.split("refused: ", 1)[1]

    # and the bound it gives plays: the check passes and play plans it
    path.write_text(f"# a mood\nbase: normal\ncycle_s: {bound}\n")
    assert cli.main(["moods", "--check", str(path)]) == 0
    assert "plays: " in _robot_line(capsys.readouterr().out)
    assert cli.main(["dump", "--mood", str(path), "--space", "servo", "--cycles", "2",
                     "--out", str(tmp_path / "walk.csv")]) == 0


def test_a_mood_that_plays_is_not_refused_and_says_what_the_robot_does(tmp_path, capsys):
    config, body = _op3()
    path = tmp_path / "tired-ish.yaml"
    path.write_text("base: tired\nposture:\n  head.x: 10\n")
    assert cli.main(["moods", "--check", str(path)]) == 0
    line = _robot_line(capsys.readouterr().out)
    p = gait_params(str(path), body, config)
    speed = float(line.split("plays: ")[1].split(" m/s")[0])
    assert speed == pytest.approx(p.stride_m / p.period_s, abs=5e-4)
    assert f"cycle {p.period_s:.3f} s" in line


def test_details_show_each_robots_planned_walk_first_then_the_human_source(capsys):
    config, body = _op3()
    assert cli.main(["moods", "--details"]) == 0
    lines = capsys.readouterr().out.splitlines()
    speeds = {}
    for i, line in enumerate(lines):
        if line.startswith(" "):
            continue
        name = line.split()[0]
        robot, human = lines[i + 1].strip(), lines[i + 2].strip()
        assert robot.startswith("ROBOTIS OP3, robot gait: ")
        assert human.startswith("from the human walk (the mood file): ")
        p = gait_params(name, body, config)
        m = re.search(r"([0-9.]+) m/s, (\d+) steps/min, stride ([0-9.]+) m, cycle ([0-9.]+) s",
                      robot)
        v, cadence, stride, cycle = float(m[1]), int(m[2]), float(m[3]), float(m[4])
        assert v == pytest.approx(stride / cycle, abs=2e-3)
        assert cycle == pytest.approx(p.period_s, abs=5e-4)
        assert stride == pytest.approx(p.stride_m, abs=5e-4)
        assert cadence == round(120 / p.period_s)
        w = build_walk(name)
        assert f"{w.speed_mps:.2f} m/s" in human and f"cycle {w.period_s:.2f} s" in human
        speeds[name] = v
    assert set(speeds) >= {"normal", "tired", "brisk"}
    assert speeds["tired"] < speeds["normal"] < speeds["brisk"] < 1.0  # the robot's, not 1.37


def test_the_shipped_factors_are_what_the_code_derives_now(tmp_path):
    """Fails when a change to the gait, the moods or the robot files moves the factors (or
    their key): then run ``python3 tools/ship_factors.py``."""
    env = dict(os.environ, BIPED_CACHE_DIR=str(tmp_path / "cache"))
    r = subprocess.run([sys.executable, str(ROOT / "tools" / "ship_factors.py"), "--check"],
                       capture_output=True, text=True, env=env, timeout=900)
    assert r.returncode == 0, r.stderr
    config, body = _op3()
    assert factors_key(body, config) in shipped_factors()


def test_a_first_walk_on_the_op3_reads_the_shipped_factors_not_derives_them(tmp_path):
    cache = tmp_path / "cache"
    env = dict(os.environ, BIPED_CACHE_DIR=str(cache))
    r = subprocess.run([sys.executable, "-m", "biped", "dump", "--mood", "normal", "--space",
                        "servo", "--out", str(tmp_path / "walk.csv")],
                       capture_output=True, text=True, env=env, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "deriving the walk's factors" not in r.stderr
    assert not (cache / "factors").exists()  # nothing derived, so nothing stored


def test_a_changed_config_derives_its_own_factors(tmp_path, monkeypatch):
    monkeypatch.setenv("BIPED_CACHE_DIR", str(tmp_path / "cache"))
    config, body = _op3()
    servos = tuple(dataclasses.replace(s, max_deg=s.max_deg - 1.0) if s.joint == "r_knee"
                   else s for s in config.servos)
    changed = dataclasses.replace(config, servos=servos)
    assert factors_key(body, changed) not in shipped_factors()

    class Derived(Exception):
        pass

    def derive():
        raise Derived

    with pytest.raises(Derived):
        robot_factors(body, changed, on_derive=derive)
    robot_factors(body, config, on_derive=derive)  # the shipped config's are shipped


@pytest.mark.slow  # the refusal bisects a posture over five plans, twice
def test_a_posture_the_robot_gait_refuses_names_its_key_and_how_far_it_may_go(tmp_path,
                                                                              capsys):
    path = tmp_path / "bent.yaml"
    path.write_text("base: normal\nposture:\n  chest.x: 30\n  abdomen.x: 25\n")
    assert cli.main(["moods", "--check", str(path)]) == 2
    line = _robot_line(capsys.readouterr().out)
    found = re.search(r"refused: \S+:(\d+): (\S+): 30\.0 deg does not play on ROBOTIS OP3 "
                      r"\(the robot gait: [^)]+\)+; valid: at most ([0-9.]+) deg \(from "
                      r"normal's 0\.0 deg to there, it plays\)", line)
    assert found, line
    assert found[1] == "3" and found[2] == "posture.chest.x"
    path.write_text(f"base: normal\nposture:\n  chest.x: {found[3]}\n  abdomen.x: 25\n")
    assert cli.main(["moods", "--check", str(path)]) == 0
