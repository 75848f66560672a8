"""biped calibrate: offsets from the zero pose written into a copy of the config, comments kept."""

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


def test_offsets_are_the_angles_read_in_the_zero_pose_and_nothing_else_changes(config_copy):
    config = load_config(config_copy)
    rng = np.random.default_rng(2)
    posed = np.array([np.clip(rng.uniform(-3, 3), s.min_deg + 0.5, s.max_deg - 0.5) for s in config.servos])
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
    posed = [0.0] * len(config.servos)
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
