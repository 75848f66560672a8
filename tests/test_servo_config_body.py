"""The config's ``body:`` key: the robot's MJCF model, by packaged name or file."""

from pathlib import Path

import pytest

from biped.errors import ConfigError
from biped.servo.config import PACKAGED_DIR, load_config, parse_config

OP3_TEXT = (Path(__file__).resolve().parents[1] / "config" / "servos.yaml").read_text()


def _with_body(value: str) -> str:
    return OP3_TEXT.replace("\nbody: op3\n", f"\nbody: {value}\n")


def test_the_op3_config_names_the_packaged_op3_model():
    assert load_config().body == PACKAGED_DIR / "op3.xml"


def test_a_config_without_a_body_has_none():
    text = OP3_TEXT.replace("\nbody: op3\n", "\n")
    assert parse_config(text).body is None


def test_a_body_file_is_relative_to_the_config(tmp_path):
    (tmp_path / "models").mkdir()
    (tmp_path / "models" / "mine.xml").write_text((PACKAGED_DIR / "op3.xml").read_text())
    cfg = tmp_path / "robot.yaml"
    cfg.write_text(_with_body("models/mine.xml"))
    assert load_config(cfg).body == (tmp_path / "models" / "mine.xml").resolve()


def test_a_missing_body_file_is_one_line_naming_the_key(tmp_path):
    cfg = tmp_path / "robot.yaml"
    cfg.write_text(_with_body("nowhere.xml"))
    with pytest.raises(ConfigError) as err:
        load_config(cfg)
    assert err.value.key == "body" and "nowhere.xml: no such file" in str(err.value)
    assert "op3" in str(err.value)  # the packaged names are offered


def test_a_body_without_a_servo_joint_is_refused(tmp_path):
    model = (PACKAGED_DIR / "op3.xml").read_text().replace('name="head_tilt"', 'name="neck_tilt"')
    (tmp_path / "other.xml").write_text(model)
    cfg = tmp_path / "robot.yaml"
    cfg.write_text(_with_body("other.xml"))
    with pytest.raises(ConfigError) as err:
        load_config(cfg)
    assert err.value.key == "body" and "has no joint head_tilt" in str(err.value)


def test_a_body_that_is_not_mjcf_is_one_line(tmp_path):
    (tmp_path / "bad.xml").write_text("<mujoco><worldbody><body name='x' euler='0 0 1'/>"
                                      "</worldbody></mujoco>")
    cfg = tmp_path / "robot.yaml"
    cfg.write_text(_with_body("bad.xml"))
    with pytest.raises(ConfigError) as err:
        load_config(cfg)
    assert err.value.key == "body" and "bad.xml" in str(err.value)
