"""Servo config: the shipped files validate; every bad input is one line with file, line,
key, rule and what is valid, exit 2, no traceback (run through the real command line)."""

from pathlib import Path

import pytest

from biped.synthesis import skeleton
from biped.cli import main
from biped.errors import ConfigError, UsageError
from biped.servo.config import (ConfigSource, default_config_path, load_config, locate_config,
                                packaged_config, packaged_config_names, parse_config)

ROOT = Path(__file__).resolve().parents[1]
OP3 = ROOT / "config" / "servos.yaml"
AX12 = ROOT / "config" / "examples" / "bioloid-ax12.yaml"
PACKAGED_OP3 = ROOT / "biped" / "robots" / "op3.yaml"
PACKAGED_AX12 = ROOT / "biped" / "robots" / "bioloid-ax12.yaml"


def test_default_config_is_the_op3():
    c = load_config(OP3)
    assert c.bus.port == "/dev/ttyUSB0" and c.bus.baudrate == 2_000_000 and c.bus.protocol == 2.0
    assert len(c.servos) == 20
    assert {s.model.name for s in c.servos} == {"XM430-W350"}
    assert [s.id for s in c.servos] == list(range(1, 21))
    names = ["r_sho_pitch", "l_sho_pitch", "r_sho_roll", "l_sho_roll", "r_el", "l_el",
             "r_hip_yaw", "l_hip_yaw", "r_hip_roll", "l_hip_roll", "r_hip_pitch", "l_hip_pitch",
             "r_knee", "l_knee", "r_ank_pitch", "l_ank_pitch", "r_ank_roll", "l_ank_roll",
             "head_pan", "head_tilt"]
    assert [s.joint for s in c.servos] == names
    # every skeleton dof is followed or listed as not driven, never both
    followed = [s.dof for s in c.servos]
    assert sorted(followed + list(c.not_driven)) == sorted(skeleton.DOFS)
    # the OP3's joint axes (ROBOTIS URDF, robotis_op3_description): r_hip_pitch turns about
    # -y and l_hip_pitch about +y, r_knee about -y and l_knee about +y; so a hip flexion makes
    # r_hip_pitch positive and l_hip_pitch negative, a knee flexion l_knee positive, r_knee negative
    assert c.servo("r_hip_pitch").sign == 1 and c.servo("l_hip_pitch").sign == -1
    assert c.servo("l_knee").sign == 1 and c.servo("r_knee").sign == -1
    assert c.servo(13).joint == "r_knee"
    assert c.servo("r_knee").offset_line == c.servo("r_knee").line
    with pytest.raises(KeyError):
        c.servo("tail")


def test_example_is_an_ax12_on_protocol_1():
    c = load_config(AX12)
    assert c.bus.protocol == 1.0 and c.bus.baudrate == 1_000_000
    assert len(c.servos) == 18 and {s.model.name for s in c.servos} == {"AX-12A"}
    assert sorted([s.dof for s in c.servos] + list(c.not_driven)) == sorted(skeleton.DOFS)


@pytest.mark.parametrize("path", [OP3, AX12])
def test_check_config_prints_the_table(path, capsys):
    assert main(["check-config", str(path)]) == 0
    out = capsys.readouterr().out
    c = load_config(path)
    for s in c.servos:
        row = next(line for line in out.splitlines() if line.startswith(s.joint + " "))
        assert f" {s.id} " in row and s.model.name in row and s.dof in row
        assert f"{s.min_deg:g}..{s.max_deg:g}" in row
        assert f"{s.min_position}..{s.max_position}" in row


def test_default_config_path(monkeypatch, tmp_path):
    """--config, else $BIPED_CONFIG, else ./config/servos.yaml, else the packaged OP3."""
    monkeypatch.setenv("BIPED_CONFIG", str(tmp_path / "x.yaml"))
    assert default_config_path() == tmp_path / "x.yaml"
    assert locate_config("y.yaml") == (Path("y.yaml"), ConfigSource.OPTION)
    assert locate_config(None) == (tmp_path / "x.yaml", ConfigSource.ENV)
    monkeypatch.delenv("BIPED_CONFIG")
    monkeypatch.chdir(tmp_path)  # no config/ here: the packaged copy
    assert locate_config(None) == (PACKAGED_OP3, ConfigSource.PACKAGED)
    assert load_config().source is ConfigSource.PACKAGED
    (tmp_path / "config").mkdir()
    (tmp_path / "config" / "servos.yaml").write_text(AX12.read_text())
    assert locate_config(None) == (Path("config/servos.yaml"), ConfigSource.LOCAL)
    assert len(load_config().servos) == 18


# The packaged configs (what a plain `pip install .` finds) are the repository's config/
# files, byte for byte.  After editing config/, re-sync them with:
SYNC = ("cp config/servos.yaml biped/robots/op3.yaml && "
        "cp config/examples/bioloid-ax12.yaml biped/robots/bioloid-ax12.yaml")


@pytest.mark.parametrize("repo, packaged", [(OP3, PACKAGED_OP3), (AX12, PACKAGED_AX12)],
                         ids=["op3", "bioloid-ax12"])
def test_packaged_configs_are_the_repository_files(repo, packaged):
    assert packaged.read_bytes() == repo.read_bytes(), f"out of sync; run: {SYNC}"
    assert packaged_config(packaged.stem) == packaged


def test_the_packaged_names_and_example(capsys):
    assert packaged_config_names() == ("bioloid-ax12", "op3")
    assert main(["check-config", "--example", "op3"]) == 0
    out = capsys.readouterr().out
    assert out == PACKAGED_OP3.read_text()  # the file itself, comments and all
    assert len(parse_config(out, file="my-robot.yaml").servos) == 20
    with pytest.raises(SystemExit) as stop:
        main(["check-config", "--example", "op4"])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("biped check-config: error:") and "op3" in err and "bioloid-ax12" in err
    with pytest.raises(UsageError, match="valid: bioloid-ax12, op3"):
        packaged_config("op4")


def test_a_missing_file_named_by_the_variable_says_so(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("BIPED_CONFIG", "/nonexistent.yaml")
    for argv in (["check-config"], ["dump", "--space", "servo"], ["dump", "--config", "/nonexistent.yaml"]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "/nonexistent.yaml" in err, err
        assert ("$BIPED_CONFIG" in err) == ("--config" not in argv), err  # only when it named it


def test_check_config_says_where_the_default_came_from(monkeypatch, tmp_path, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("BIPED_CONFIG", raising=False)
    assert main(["check-config"]) == 0
    head = capsys.readouterr().out.splitlines()[0]
    assert head.startswith(f"{PACKAGED_OP3}: valid (the packaged OP3 config")
    assert "biped check-config --example op3 > my-robot.yaml" in head
    monkeypatch.setenv("BIPED_CONFIG", str(AX12))
    assert main(["check-config"]) == 0
    assert capsys.readouterr().out.splitlines()[0] == f"{AX12}: valid (named by $BIPED_CONFIG)"


def test_servo_following_no_dof_holds_its_offset():
    text = OP3.read_text().replace(
        "dof: head.z,            sign:  1, offset: 0.0", "dof: null, sign: 1, offset: 5.0")
    text = text.replace("  head.y,\n", "  head.y, head.z,\n")
    c = parse_config(text, file="x.yaml")
    assert c.servo("head_pan").dof is None and c.servo("head_pan").rest_deg == 5.0


# --- bad input -----------------------------------------------------------------------------

def _one(text: str, old: str, new: str) -> str:
    assert text.count(old) == 1, old
    return text.replace(old, new)


def _line_of(text: str, needle: str) -> int:
    lines = [i + 1 for i, line in enumerate(text.splitlines()) if needle in line]
    assert len(lines) == 1, needle
    return lines[0]


R_SHO = "{joint: r_sho_pitch, id: 1,  model: XM430-W350, dof: right_upper_arm.x, sign:  1, "
R_SHO_TAIL = "offset: 0.0, min:  -60.0, max: 150.0, speed_limit: 240.0}"

# (name, base file, old, new, text on the line the error names, key, words in the message)
CASES = [
    ("malformed_yaml", OP3, "  port: /dev/ttyUSB0 ", "  port: [/dev/ttyUSB0 ",
     "baudrate: 2000000", "", "malformed YAML"),
    ("missing_key", OP3, "max: 150.0, speed_limit: 240.0}", "max: 150.0}",
     R_SHO, "servos[0]", "missing key 'speed_limit'"),
    ("missing_top_key", OP3, "proportions: op3\n", "\n", None, "", "missing key 'proportions'"),
    ("unknown_key", OP3, R_SHO_TAIL, R_SHO_TAIL[:-1] + ", colour: red}",
     R_SHO, "servos[0].colour", "unknown key"),
    ("unknown_top_key", OP3, "name: ROBOTIS OP3 ", "nmae: ROBOTIS OP3 ",
     "nmae: ROBOTIS OP3", "nmae", "did you mean 'name'"),
    ("wrong_type_id", OP3, "r_sho_pitch, id: 1, ", "r_sho_pitch, id: one, ",
     "r_sho_pitch", "servos[0].id", "must be a whole number"),
    ("wrong_type_bool", OP3, "r_sho_pitch, id: 1, ", "r_sho_pitch, id: true, ",
     "r_sho_pitch", "servos[0].id", "must be a whole number"),
    ("wrong_type_min", OP3, "min:  -60.0, max: 150.0", "min: low, max: 150.0",
     "r_sho_pitch", "servos[0].min", "must be a number"),
    ("nan_limit", OP3, "min:  -60.0, max: 150.0", "min: .nan, max: 150.0",
     "r_sho_pitch", "servos[0].min", "finite"),
    ("wrong_type_bus", OP3, "bus:\n  port: /dev/ttyUSB0 ", "bus: usb\nbus_:\n  port: /dev/ttyUSB0 ",
     "bus_:", "bus_", "unknown key"),
    ("wrong_type_port", OP3, "port: /dev/ttyUSB0 ", "port: 7 ", "port: 7", "bus.port",
     "must be text"),
    ("wrong_type_baud", OP3, "baudrate: 2000000", "baudrate: fast", "baudrate: fast",
     "bus.baudrate", "must be a whole number"),
    ("wrong_type_rest_pose", OP3, "right_thigh.x: 15.0", "right_thigh.x: [15.0]",
     "right_thigh.x: [15.0]", "rest_pose.right_thigh.x", "must be a number, not a list"),
    ("duplicate_ids", OP3, "l_sho_pitch, id: 2, ", "l_sho_pitch, id: 1, ",
     "l_sho_pitch", "servos[1].id", "duplicate id 1"),
    ("duplicate_yaml_key", OP3, "r_sho_pitch, id: 1, ", "r_sho_pitch, id: 1, id: 3, ",
     "r_sho_pitch", "servos[0].id", "duplicate key"),
    ("id_out_of_range", OP3, "r_sho_pitch, id: 1, ", "r_sho_pitch, id: 300, ",
     "r_sho_pitch", "servos[0].id", "valid: 0..252"),
    ("id_negative", OP3, "r_sho_pitch, id: 1, ", "r_sho_pitch, id: -1, ",
     "r_sho_pitch", "servos[0].id", "valid: 0..252"),
    ("two_servos_one_joint", OP3, "{joint: l_sho_pitch,", "{joint: r_sho_pitch,",
     "id: 2,", "servos[1].joint", "two servos on joint 'r_sho_pitch'"),
    ("unknown_model", OP3, "id: 1,  model: XM430-W350", "id: 1,  model: XM999",
     "r_sho_pitch", "servos[0].model", "unknown model 'XM999'"),
    ("model_of_other_protocol", OP3, "id: 1,  model: XM430-W350", "id: 1,  model: AX-12A",
     "r_sho_pitch", "servos[0].model", "Protocol 1"),
    ("model_other_protocol_ax_bus", AX12, "id: 1,  model: AX-12A", "id: 1,  model: XM430-W350",
     "r_sho_pitch", "servos[0].model", "Protocol 2"),
    ("baud_sdk_cannot_open", OP3, "baudrate: 2000000", "baudrate: 1234567",
     "baudrate: 1234567", "bus.baudrate", "cannot be opened by dynamixel_sdk"),
    ("baud_model_cannot_run", AX12, "baudrate: 1000000", "baudrate: 2000000",
     "r_sho_pitch,", "servos[0].model", "AX-12A cannot run at 2000000 baud"),
    ("protocol_unknown", OP3, "protocol: 2.0", "protocol: 3.0",
     "protocol: 3.0", "bus.protocol", "valid: 1.0 or 2.0"),
    ("limit_outside_model_range", OP3, "max: 150.0, speed_limit: 240.0}",
     "max: 200.0, speed_limit: 240.0}", "r_sho_pitch", "servos[0].max", "outside the range of XM430-W350"),
    ("limit_outside_ax_range", AX12, "max: 140.0, speed_limit: 300.0}",
     "max: 160.0, speed_limit: 300.0}", "r_sho_pitch", "servos[0].max", "valid: -150..149.707"),
    ("min_not_below_max", OP3, "min:  -60.0, max: 150.0", "min: 150.0, max: 150.0",
     "r_sho_pitch", "servos[0].min", "must be below max"),
    ("limits_miss_skeleton_range", OP3, "sign:  1, offset: 0.0, min:    0.0, max: 100.0",
     "sign:  1, offset: 0.0, min:  -10.0, max: 0.0", "r_el,", "servos[4].min", "leave no room"),
    ("rest_pose_outside_limits", OP3, "right_thigh.x: 15.0", "right_thigh.x: 100.0",
     "right_thigh.x: 100.0", "rest_pose.right_thigh.x", "outside its limits"),
    ("rest_pose_outside_skeleton", OP3, "right_shin.x: 30.0", "right_shin.x: 170.0",
     "right_shin.x: 170.0", "rest_pose.right_shin.x", "valid: -5..140"),
    ("rest_pose_unknown_dof", OP3, "right_shin.x: 30.0", "right_shinn.x: 30.0",
     "right_shinn.x", "rest_pose.right_shinn.x", "did you mean 'right_shin.x'"),
    ("offset_outside_limits", OP3, "sign:  1, offset: 0.0, min:    0.0, max: 100.0",
     "sign:  1, offset: 110.0, min:    0.0, max: 100.0", "r_el,", "servos[4].offset",
     "outside the limits"),
    ("unknown_dof", OP3, "dof: right_upper_arm.x,", "dof: right_uper_arm.x,",
     "r_sho_pitch", "servos[0].dof", "did you mean 'right_upper_arm.x'"),
    ("unknown_dof_not_driven", OP3, "  head.y,\n", "  head.yy,\n",
     "head.yy", "not_driven[12]", "unknown degree of freedom"),
    ("dof_dropped", OP3, "  head.y,\n", "\n", "not_driven: [", "not_driven", "head.y"),
    ("dof_driven_and_not_driven", OP3, "  head.y,\n", "  head.y, head.x,\n",
     "head.y, head.x", "not_driven[13]", "followed by servo 'head_tilt'"),
    ("negative_speed_limit", OP3, "max: 150.0, speed_limit: 240.0}", "max: 150.0, speed_limit: -10}",
     "r_sho_pitch", "servos[0].speed_limit", "valid: a number > 0"),
    ("bad_sign", OP3, "dof: right_upper_arm.x, sign:  1,", "dof: right_upper_arm.x, sign:  2,",
     "r_sho_pitch", "servos[0].sign", "valid: 1 or -1"),
    ("bad_joint_name", OP3, "{joint: r_sho_pitch,", "{joint: R Sho,",
     "R Sho", "servos[0].joint", "not a valid joint name"),
    ("unknown_proportions", OP3, "proportions: op3\n", "proportions: giraffe\n",
     "proportions: giraffe", "proportions", "unknown proportions"),
]


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_bad_input_is_one_line_exit_2(case, tmp_path, capsys):
    name, base, old, new, on_line, key, words = case
    text = _one(base.read_text(), old, new)
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    assert main(["check-config", str(path)]) == 2
    captured = capsys.readouterr()
    err = captured.err
    assert captured.out == ""
    assert err.count("\n") == 1 and "Traceback" not in err, err
    prefix = f"biped check-config: error: {path}:"
    assert err.startswith(prefix), err
    if on_line is not None:
        line = _line_of(text, on_line)
        assert err.startswith(f"{prefix}{line}: "), err
    if key:
        assert f": {key}: " in err, err
    assert words in err, err
    assert "valid" in err, err


def test_empty_and_missing_files(tmp_path, capsys):
    empty = tmp_path / "empty.yaml"
    empty.write_text("# nothing\n")
    assert main(["check-config", str(empty)]) == 2
    assert "the file is empty" in capsys.readouterr().err
    assert main(["check-config", str(tmp_path / "nope.yaml")]) == 2
    err = capsys.readouterr().err
    assert "nope.yaml" in err and "cannot read" in err
    notmap = tmp_path / "list.yaml"
    notmap.write_text("- 1\n- 2\n")
    assert main(["check-config", str(notmap)]) == 2
    assert "must be a mapping" in capsys.readouterr().err


def test_errors_are_config_errors_with_fields():
    text = _one(OP3.read_text(), "r_sho_pitch, id: 1, ", "r_sho_pitch, id: 300, ")
    with pytest.raises(ConfigError) as info:
        parse_config(text, file="robot.yaml")
    e = info.value
    assert (e.file, e.line, e.key) == ("robot.yaml", _line_of(text, "r_sho_pitch"), "servos[0].id")
    assert e.exit_code == 2 and isinstance(e, ValueError)


def test_protocol_1_allows_id_253():
    text = _one(AX12.read_text(), "r_sho_pitch, id: 1, ", "r_sho_pitch, id: 253, ")
    assert parse_config(text).servo("r_sho_pitch").id == 253
    text = _one(AX12.read_text(), "r_sho_pitch, id: 1, ", "r_sho_pitch, id: 254, ")
    with pytest.raises(ConfigError, match="valid: 0..253"):
        parse_config(text)


@pytest.mark.parametrize("text, key, words", [
    ("bus: usb\nproportions: op3\nservos: []\n", "bus", "must be a mapping"),
    ("bus: {port: /dev/x, baudrate: 1000000, protocol: 1.0}\nproportions: op3\nservos: []\n",
     "servos", "servos: is an empty list; valid: a list of {joint, id, model, dof, sign, offset, "
               "min, max, speed_limit} with at least one servo"),
    ("bus: {port: /dev/x, baudrate: 1000000, protocol: 1.0}\nproportions: op3\nservos: 3\n",
     "servos", "servos: must be a list of servos, not a whole number; valid: a list of"),
    ("bus: {port: /dev/x, baudrate: 1000000, protocol: 1.0}\nproportions: op3\n"
     "not_driven: head.x\nservos: [{}]\n", "not_driven", "must be a list"),
    ("bus: {port: /dev/x, baudrate: 1000000}\nproportions: op3\nservos: [{}]\n", "bus",
     "missing key 'protocol'"),
    ("bus: {port: /dev/x, baudrate: 1000000, protocol: 1.0}\nproportions: 3\nservos: [{}]\n",
     "proportions", "must be a name"),
])
def test_bad_small_files(text, key, words):
    with pytest.raises(ConfigError) as info:
        parse_config(text, file="small.yaml")
    msg = str(info.value)
    assert msg.startswith("small.yaml:") and f": {key}: " in msg and words in msg, msg
    assert "valid" in msg


def test_mx_name_takes_the_bus_protocol():
    text = _one(AX12.read_text(), "id: 1,  model: AX-12A", "id: 1,  model: MX-28")
    s = parse_config(text).servo("r_sho_pitch")
    assert s.model.number == 29 and s.model.protocol == 1.0
    text = _one(OP3.read_text(), "id: 1,  model: XM430-W350", "id: 1,  model: mx-64")
    assert parse_config(text).servo(1).model.number == 311


def test_check_config_without_file_uses_the_default(monkeypatch, capsys):
    monkeypatch.delenv("BIPED_CONFIG", raising=False)
    monkeypatch.chdir(ROOT)
    assert main(["check-config"]) == 0
    assert "robot ROBOTIS OP3: 20 servos" in capsys.readouterr().out
    monkeypatch.setenv("BIPED_CONFIG", str(AX12))
    assert main(["check-config"]) == 0
    assert "18 servos" in capsys.readouterr().out


def test_baud_rates_match_the_sdk():
    from dynamixel_sdk import PortHandler

    from biped.servo.config import SDK_BAUDRATES

    ph = PortHandler("/dev/null-not-opened")
    for baud in SDK_BAUDRATES:
        assert ph.getCFlagBaud(baud) == baud
    for baud in (0, 1234567, 2250000, 4500000, 250000):
        assert ph.getCFlagBaud(baud) == -1 and baud not in SDK_BAUDRATES


def _knee_only(rest: float, sign: int, offset: float, lo: float, hi: float) -> str:
    """A config of one knee servo (every other dof not driven) with its rest pose."""
    others = ", ".join(d for d in skeleton.DOFS if d != "right_shin.x")
    return ("bus: {port: /dev/x, baudrate: 2000000, protocol: 2.0}\nproportions: op3\n"
            f"rest_pose: {{right_shin.x: {rest}}}\nnot_driven: [{others}]\nservos:\n"
            f"  - {{joint: r_knee, id: 13, model: XM430-W350, dof: right_shin.x, sign: {sign}, "
            f"offset: {offset}, min: {lo}, max: {hi}, speed_limit: 240.0}}\n")


@pytest.mark.parametrize("rest, sign, offset, lo, hi, valid", [
    (-3.0, -1, 0.0, -130.0, 0.0, "between 0 and 130"),  # was "between 130 and -0"
    (-3.0, 1, 0.0, 0.0, 130.0, "between 0 and 130"),
    (130.0, -1, -5.0, -130.0, 0.0, "between -5 and 125"),
])
def test_a_rest_pose_beyond_a_limit_names_the_dofs_range_lower_first(rest, sign, offset, lo, hi,
                                                                     valid):
    with pytest.raises(ConfigError) as info:
        parse_config(_knee_only(rest, sign, offset, lo, hi), file="knee.yaml")
    e = info.value
    assert e.key == "rest_pose.right_shin.x" and e.line == 3
    assert str(e).endswith(f"outside its limits; valid: right_shin.x {valid}"), str(e)
    assert "-0 " not in str(e) + " "


def test_calibrate_will_not_rewrite_the_packaged_config(monkeypatch, tmp_path, capsys):
    """Without ./config/servos.yaml the default is the file inside the install: calibrating
    it in place would change the package, so calibrate asks for a copy (before any port)."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("BIPED_CONFIG", raising=False)
    before = PACKAGED_OP3.read_bytes()
    assert main(["calibrate", "--port", str(tmp_path / "no-such-port")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"biped calibrate: error: {PACKAGED_OP3}: --config: ")
    assert "biped check-config --example op3 > my-robot.yaml" in err
    assert PACKAGED_OP3.read_bytes() == before
