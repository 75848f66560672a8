"""biped calibrate: offsets from the calibration pose written into a copy of the config, comments
kept; the home pose (T pose, ROBOTIS's zero pose) refused."""

from __future__ import annotations

import io
import shutil
import subprocess
import sys
from pathlib import Path

from biped.emulator.engine.chain import imu_devices
import numpy as np
import pytest

from biped.bus import open_bus
from biped.emulator import EmulatedChain, EmulatedServo, TimedEmulatedPortHandler
from biped.errors import ConfigError, UsageError
from biped.play.calibration import calibrate, rewrite_offsets
from biped.servo.config import default_config_path, load_config

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture()
def config_copy(tmp_path):
    path = tmp_path / "servos.yaml"
    shutil.copy(default_config_path(), path)
    return path


def _bus_at(config, degrees):
    servos = [EmulatedServo(s.id, s.model, position=int(s.model.position_of(d)))
              for s, d in zip(config.servos, degrees)]
    chain = EmulatedChain(servos, protocol=config.bus.protocol, baudrate=config.bus.baudrate,
                          devices=imu_devices(config))  # the OP3's OpenCR
    return open_bus(config, TimedEmulatedPortHandler(chain))


def test_offsets_are_the_angles_read_in_the_calibration_pose_and_nothing_else_changes(
        config_copy):
    config = load_config(config_copy)
    rng = np.random.default_rng(2)
    # a few degrees off the calibration pose (arms hanging: the shoulder rolls near -90 / +90)
    posed = np.array([np.clip(s.offset_deg + rng.uniform(-3, 3), s.min_deg + 0.5, s.max_deg - 0.5)
                      for s in config.servos])
    before = config_copy.read_text().splitlines()
    bus = _bus_at(config, posed)
    with bus:
        changes = calibrate(config, bus, stdin=io.StringIO("\n"), out=io.StringIO(), err=io.StringIO())
        emu_torque = [bus.port.bus.servo(s.id).torque for s in config.servos]
    assert not any(emu_torque)
    new = load_config(config_copy)
    for s, d, c in zip(new.servos, posed, changes):
        step = s.model.deg_per_step
        assert s.offset_deg == pytest.approx(d, abs=step / 2 + 0.005), s.joint
        assert s.model.position_of(s.offset_deg) == s.model.position_of(d)  # the same step
        assert c.new_deg == pytest.approx(s.offset_deg, abs=0.005)
    after = config_copy.read_text().splitlines()
    assert len(after) == len(before)
    changed = [i for i, (a, b) in enumerate(zip(before, after)) if a != b]
    offset_lines = {s.offset_line - 1 for s in config.servos}
    assert set(changed) <= offset_lines  # comments and every other line kept byte for byte
    for i in changed:  # only the number after offset: differs
        assert before[i].split("offset:")[0] == after[i].split("offset:")[0]


def test_pose_outside_the_limits_is_refused_and_the_file_untouched(config_copy):
    config = load_config(config_copy)
    posed = [s.offset_deg for s in config.servos]  # the calibration pose, but for the knee
    knee = next(i for i, s in enumerate(config.servos) if s.joint == "r_knee")
    s = config.servos[knee]
    posed[knee] = s.max_deg + 5 if s.max_deg + 5 < s.model.max_deg else s.min_deg - 5
    text = config_copy.read_text()
    with _bus_at(config, posed) as bus, pytest.raises(ConfigError) as err:
        calibrate(config, bus, stdin=io.StringIO("\n"), out=io.StringIO(), err=io.StringIO())
    assert "r_knee" in str(err.value) and "nothing was written" in str(err.value)
    assert config_copy.read_text() == text


def test_no_enter_means_nothing_written(config_copy):
    config = load_config(config_copy)
    text = config_copy.read_text()
    with _bus_at(config, [0.0] * len(config.servos)) as bus, pytest.raises(UsageError):
        calibrate(config, bus, stdin=io.StringIO(""), out=io.StringIO(), err=io.StringIO())
    assert config_copy.read_text() == text


def test_missing_offset_key_is_added_in_flow_and_block_mappings():
    text = (
        "bus: {port: /dev/null, baudrate: 1000000, protocol: 2.0}\n"
        "servos:\n"
        "  - {joint: a, id: 1, model: XM430-W350, dof: null, sign: 1, min: -10, max: 10, speed_limit: 100}  # c\n"
        "  - joint: b\n"
        "    id: 2\n"
        "    sign: -1   # keep me\n"
    )

    class S:
        def __init__(self, joint, line):
            self.joint, self.line, self.offset_line = joint, line, None

    out = rewrite_offsets(text, [S("a", 3), S("b", 4)], {"a": 1.5, "b": -2.25})
    lines = out.splitlines()
    assert lines[2] == ("  - {joint: a, id: 1, model: XM430-W350, dof: null, sign: 1, offset: 1.50, "
                        "min: -10, max: 10, speed_limit: 100}  # c")
    assert lines[5] == "    sign: -1   # keep me" and lines[6] == "    offset: -2.25"


def test_calibrate_command_dry_run_with_enter_on_stdin_writes_nothing(config_copy):
    before = config_copy.read_bytes()
    proc = subprocess.run([sys.executable, "-m", "biped", "calibrate", "--config", str(config_copy), "--dry-run"],
                          input="\n", capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "nothing was written" in proc.stdout and "Traceback" not in proc.stderr
    assert "r_el" in proc.stdout and "new offset" in proc.stdout  # the table is shown
    # the emulated robot stands at its rest pose: its angles must not become the offsets
    assert config_copy.read_bytes() == before


def test_the_home_pose_is_refused_in_one_line_and_the_file_untouched(config_copy):
    """ROBOTIS's zero pose (T pose, every servo at 2048) would set the shoulder rolls' offsets
    to 0 instead of -90 / +90."""
    config = load_config(config_copy)
    before = config_copy.read_bytes()
    bus = _bus_at(config, [0.0] * len(config.servos))
    with bus, pytest.raises(ConfigError) as err:
        calibrate(config, bus, stdin=io.StringIO("\n"), out=io.StringIO(), err=io.StringIO())
    text = str(err.value)
    assert "\n" not in text and "home pose (T pose" in text and "calibration pose" in text
    assert "r_sho_roll reads 0.0° where its offset is -90°" in text
    assert "l_sho_roll reads 0.0° where its offset is 90°" in text
    assert config_copy.read_bytes() == before


def test_arms_near_hanging_are_not_taken_for_the_home_pose(config_copy):
    config = load_config(config_copy)
    posed = [s.offset_deg + (2.0 if "sho_roll" in s.joint else 0.0) * s.sign
             for s in config.servos]
    with _bus_at(config, posed) as bus:
        changes = calibrate(config, bus, stdin=io.StringIO("\n"), out=io.StringIO(),
                            err=io.StringIO(), write=False)
    roll = {c.joint: c.new_deg for c in changes if "sho_roll" in c.joint}
    assert roll["r_sho_roll"] == pytest.approx(-88.0, abs=0.1)
    assert roll["l_sho_roll"] == pytest.approx(88.0, abs=0.1)


def test_dry_run_reads_the_calibration_pose_every_offset_unchanged(config_copy):
    proc = subprocess.run([sys.executable, "-m", "biped", "calibrate", "--config",
                           str(config_copy), "--dry-run"], input="\n", capture_output=True,
                          text=True, cwd=ROOT, timeout=60)
    assert proc.returncode == 0, proc.stderr
    rows = [ln.split() for ln in proc.stdout.splitlines() if ln.endswith("°")]
    assert len(rows) == len(load_config(config_copy).servos)
    for row in rows:  # the table's change column: what the reading moves each offset by
        assert abs(float(row[-1].rstrip("°"))) <= 0.05, row
    assert "calibration pose" in proc.stderr and "T pose" in proc.stderr


def _virtual_bus(config: Path, pose: str):
    proc = subprocess.Popen([sys.executable, "-m", "biped", "virtual-bus", "--config",
                             str(config), "--pose", pose, "--no-wire-timing"], cwd=ROOT,
                            text=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    device = proc.stdout.readline().strip()
    assert device.startswith("/dev/"), proc.stderr.read()
    return proc, device


def _stop(proc) -> None:
    proc.send_signal(__import__("signal").SIGINT)
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


@pytest.mark.parametrize("pose", ["home", "zero"])
def test_calibrate_on_a_robot_in_the_home_pose_exit_2_one_line(config_copy, pose):
    proc, device = _virtual_bus(config_copy, pose)
    try:
        before = config_copy.read_bytes()
        done = subprocess.run([sys.executable, "-m", "biped", "calibrate", "--config",
                               str(config_copy), "--port", device], input="\n",
                              capture_output=True, text=True, cwd=ROOT, timeout=60)
    finally:
        _stop(proc)
    assert done.returncode == 2
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("biped calibrate: error: ") and "home pose (T pose" in last
    assert "Traceback" not in done.stderr and config_copy.read_bytes() == before


def test_calibrate_through_a_symlinked_directory_writes_the_real_config(tmp_path):
    """``--config lnk/servos.yaml``: the real file gets the offsets, the links stay links."""
    real_dir = tmp_path / "robot"
    real_dir.mkdir()
    served = tmp_path / "served.yaml"
    shutil.copy(default_config_path(), served)
    real = real_dir / "servos.yaml"
    # the file to calibrate says r_el's offset is 5 deg; the robot stands at 0 there
    text = served.read_text()
    line = next(ln for ln in text.splitlines() if "joint: r_el," in ln)
    real.write_text(text.replace(line, line.replace("offset: 0.0", "offset: 5.0")))
    (tmp_path / "lnk").symlink_to(real_dir)
    (tmp_path / "cfg.yaml").symlink_to(real)
    proc, device = _virtual_bus(served, "calibration")
    try:
        for given in (tmp_path / "lnk" / "servos.yaml", tmp_path / "cfg.yaml"):
            real.write_text(text.replace(line, line.replace("offset: 0.0", "offset: 5.0")))
            assert load_config(real).servos[4].offset_deg == 5.0
            done = subprocess.run([sys.executable, "-m", "biped", "calibrate", "--config",
                                   str(given), "--port", device], input="\n",
                                  capture_output=True, text=True, cwd=ROOT, timeout=60)
            assert done.returncode == 0, done.stderr
            assert load_config(real).servos[4].offset_deg == 0.0
            assert (tmp_path / "lnk").is_symlink() and (tmp_path / "cfg.yaml").is_symlink()
            assert sorted(p.name for p in real_dir.iterdir()) == ["servos.yaml"]
    finally:
        _stop(proc)
