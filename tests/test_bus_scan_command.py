"""`biped scan` on the emulated robot: one table row per servo."""

from __future__ import annotations

from pathlib import Path

from biped.cli import main
from biped.servo.config import load_config

ROOT = Path(__file__).resolve().parents[1]


def rows(out: str) -> dict[int, str]:
    table = {}
    for line in out.splitlines():
        first = line.split()[0] if line.split() else ""
        if first.isdigit() and "answered" not in line:
            table[int(first)] = line
    return table


def test_scan_dry_run_lists_every_servo(capsys):
    assert main(["scan", "--dry-run"]) == 0
    out = capsys.readouterr().out
    config = load_config()
    table = rows(out)
    assert set(table) == {s.id for s in config.servos} | {config.imu.id}
    for s in config.servos:
        line = table[s.id]
        assert s.model.name in line and str(s.model.number) in line and s.joint in line
    assert table[200].split()[1:3] == ["OpenCR", "29696"] and table[200].endswith("imu")
    assert f"{len(config.servos) + 1} device(s) answered" in out


def test_scan_dry_run_protocol1_example(capsys):
    path = ROOT / "config" / "examples" / "bioloid-ax12.yaml"
    assert main(["scan", "--dry-run", "--config", str(path)]) == 0
    out = capsys.readouterr().out
    config = load_config(path)
    table = rows(out)
    assert set(table) == {s.id for s in config.servos}
    assert all("AX-12A" in line for line in table.values())
    assert "Protocol 1.0" in out


def test_scan_bad_input_is_one_line(capsys, tmp_path):
    from biped.servo.config import SDK_BAUDRATES

    for baud in ("-5", "12345", "fast"):
        assert main(["scan", "--dry-run", "--baud", baud]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "--baud" in err
        assert "valid: " + ", ".join(map(str, SDK_BAUDRATES)) in err
    assert main(["scan", "--port", str(tmp_path / "ttyUSB9")]) == 4
    err = capsys.readouterr().err
    assert err.startswith("biped scan: error:") and "cannot open port" in err


def test_scan_and_calibrate_take_the_port_from_biped_port_below_the_command_line(
        capsys, tmp_path, monkeypatch):
    env_port, cli_port = str(tmp_path / "ttyUSB8"), str(tmp_path / "ttyUSB9")
    monkeypatch.setenv("BIPED_PORT", env_port)
    for argv in (["scan"], ["calibrate"]):
        assert main(argv) == 4
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and env_port in err, argv
        assert main(argv + ["--port", cli_port]) == 4
        err = capsys.readouterr().err
        assert cli_port in err and env_port not in err, argv


def test_scan_at_the_wrong_protocol_says_which_one_answers_exit_4(capsys):
    """The emulated robot is the config's as written; --protocol 1.0 scans it at 1.0."""
    assert main(["scan", "--dry-run", "--protocol", "1.0"]) == 4
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("biped scan: error: nothing answers")
    assert "at Protocol 1.0, 2000000 baud" in err
    assert "21 servos (id 1-20, 200) answer at Protocol 2.0, 2000000 baud" in err  # 200: OpenCR
    assert "--protocol 2.0 --baud 2000000" in err


def test_scan_at_the_wrong_baud_rate_says_which_one_answers(capsys):
    path = ROOT / "config" / "examples" / "bioloid-ax12.yaml"
    assert main(["scan", "--dry-run", "--config", str(path), "--baud", "2000000"]) == 4
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "18 servos (id 1-18) answer at Protocol 1.0, 1000000 baud" in err
