"""biped play as a command: usage errors, signals in a real process, the pseudo-terminal path,
and where the port comes from (command line > $BIPED_PORT > config)."""

from __future__ import annotations

import csv
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from biped.servo.config import default_config_path

ROOT = Path(__file__).resolve().parents[1]


def _env(**extra):
    env = dict(os.environ)
    env.pop("BIPED_PORT", None)
    env.pop("BIPED_CONFIG", None)
    env.update(extra)
    return env


def _biped(*args, env=None, timeout=60, **kw):
    return subprocess.run([sys.executable, "-m", "biped", *args], capture_output=True, text=True,
                          cwd=ROOT, env=env or _env(), timeout=timeout, **kw)


@pytest.mark.parametrize("args, key", [
    (["--mood", "normal", "--fast"], "--fast"),
    (["--mood", "normal", "--dry-run", "--rate", "0"], "--rate"),
    (["--mood", "normal", "--dry-run", "--speed", "-1"], "--speed"),
    (["--mood", "normal", "--dry-run", "--read-every", "0"], "--read-every"),
    (["--schedule", "normal,tired", "--dry-run"], "--schedule"),
    (["--mood", "normal", "--dry-run", "--cycles", "-2"], "--cycles"),
])
def test_bad_options_one_line_exit_2(args, key):
    proc = _biped("play", *args)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and key in lines[0] and lines[0].startswith("biped play: error:")


def test_unknown_mood_and_missing_config_exit_2():
    proc = _biped("play", "--mood", "no-such-mood", "--dry-run", "--fast", "--cycles", "1")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    proc = _biped("play", "--mood", "normal", "--dry-run", "--config", "/nonexistent/servos.yaml")
    assert proc.returncode == 2 and "/nonexistent/servos.yaml" in proc.stderr


def test_fast_dry_run_command_exit_0_with_summary_and_telemetry(tmp_path):
    tel = tmp_path / "t.csv"
    proc = _biped("play", "--mood", "normal", "--dry-run", "--fast", "--cycles", "1", "--telemetry", str(tel))
    assert proc.returncode == 0, proc.stderr
    for word in ("frames:", "rate:", "lateness:", "overruns", "clamps per joint", "read errors",
                 "tracking error"):
        assert word in proc.stdout
    rows = list(csv.DictReader(tel.open()))
    assert rows and rows[-1]["stage"] == "ramp_out"


@pytest.mark.slow  # the robot gait in real time, to its stop after the signal
@pytest.mark.realtime
@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 0)])
def test_signal_to_a_real_time_dry_run(tmp_path, signum, code):
    tel = tmp_path / "t.csv"
    proc = subprocess.Popen([sys.executable, "-m", "biped", "play", "--mood", "normal", "--dry-run",
                             "--telemetry", str(tel)], cwd=ROOT, env=_env(), text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    partial = tmp_path / "t.csv.partial"
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:  # wait until it walks (a few rows are flushed)
        if partial.exists() and partial.stat().st_size > 20000:
            break
        time.sleep(0.05)
    proc.send_signal(signum)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == code, err
    assert "Traceback" not in err and "frames:" in out
    rows = list(csv.DictReader(tel.open()))
    assert rows[-1]["stage"] == "ramp_out"
    # said at once, off a terminal too: what happens now, and what a second Ctrl-C does
    said = [ln for ln in err.splitlines() if "stopping:" in ln]
    assert len(said) == 1 and "finishing the step, then standing (" in said[0]
    assert "Ctrl-C again cuts torque at once and the robot falls" in said[0]


@pytest.fixture()
def virtual_bus():
    proc = subprocess.Popen([sys.executable, "-m", "biped", "virtual-bus"], cwd=ROOT, env=_env(),
                            text=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        device = proc.stdout.readline().strip()
        assert device.startswith("/dev/"), proc.stderr.read()
        yield device
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.mark.slow  # two cycles of the robot gait in real time, its start and stop
@pytest.mark.realtime
@pytest.mark.pty
def test_pseudo_terminal_end_to_end(virtual_bus, tmp_path):
    """A real-time walk on a virtual-bus process, as on a robot.  What holds on a busy
    machine too (a read that the load made time out is retried, and counted if it failed
    after the retries): the walk finishes, every failure is counted alike in the telemetry
    and the summary, the servos answered and followed, torque goes off.  The timing
    figures are tools/bench_pty_share.py's."""
    tel = tmp_path / "t.csv"
    proc = _biped("play", "--port", virtual_bus, "--cycles", "2", "--mood", "normal",
                  "--telemetry", str(tel), timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    rows = list(csv.DictReader(tel.open()))
    walk = [r for r in rows if r["stage"] == "walk"]
    assert float(walk[-1]["cycles"]) > 1.9
    failed = [r for r in rows if int(r["read_errors"])]
    said = re.search(r"read errors: (\d+) of (\d+) reads failed after retries; (\d+) "
                     r"transactions retried", proc.stdout)
    assert said and int(said.group(1)) == len(failed) and int(said.group(2)) == len(rows)
    assert all(r["r_knee.present.steps"] == "" and r["error"] for r in failed)
    answered = [r for r in rows if not int(r["read_errors"])]
    assert len(answered) > len(failed) and all(r["r_knee.present.steps"] != "" for r in answered)
    # the servos followed the goals: the last present pose is the last goal (the ramp out
    # ends standing still)
    last = answered[-1]
    assert abs(int(last["r_knee.present.steps"]) - int(last["r_knee.cmd.steps"])) <= 2
    assert "torque: off" in proc.stdout


@pytest.mark.realtime
@pytest.mark.pty
def test_port_from_environment_and_command_line_wins(virtual_bus, tmp_path):
    cfg = tmp_path / "servos.yaml"
    text = default_config_path().read_text()
    cfg.write_text(text.replace("port: /dev/ttyUSB0", "port: /nonexistent/ttyCONFIG"))
    # $BIPED_PORT over the config's port (a short walk: the paper's half cycle)
    proc = _biped("play", "--config", str(cfg), "--cycles", "0.5", "--mood", "normal",
                  "--gait", "paper", "--speed", "1", env=_env(BIPED_PORT=virtual_bus),
                  timeout=90)
    assert proc.returncode == 0, proc.stderr
    # the command line over $BIPED_PORT
    proc = _biped("play", "--config", str(cfg), "--port", "/nonexistent/ttyARG", "--cycles", "0.5",
                  "--mood", "normal", env=_env(BIPED_PORT=virtual_bus))
    assert proc.returncode == 4 and "/nonexistent/ttyARG" in proc.stderr
    # $BIPED_CONFIG names the config
    proc = _biped("play", "--cycles", "0.5", "--mood", "normal", env=_env(BIPED_CONFIG=str(cfg)))
    assert proc.returncode == 4 and "/nonexistent/ttyCONFIG" in proc.stderr


def test_status_line_on_a_terminal_only():
    import pty

    master, slave = pty.openpty()
    try:
        proc = subprocess.Popen([sys.executable, "-m", "biped", "play", "--mood", "normal", "--dry-run",
                                 "--fast", "--cycles", "2"], cwd=ROOT, env=_env(), stdout=subprocess.PIPE,
                                stderr=slave, text=True)
        os.close(slave)
        slave = -1
        out, _ = proc.communicate(timeout=60)
        chunks = []
        while True:
            try:
                data = os.read(master, 65536)
            except OSError:
                break
            if not data:
                break
            chunks.append(data)
    finally:
        os.close(master)
        if slave >= 0:
            os.close(slave)
    assert proc.returncode == 0
    tty = b"".join(chunks).decode(errors="replace")
    lines = [x for x in tty.split("\r") if "cycle" in x]
    assert len(lines) >= 3  # refreshed in place
    walking = [x for x in lines if x.startswith("normal")]
    assert walking
    for word in ("cycle", "Hz", "worst late", "clamps", "read errors", "hottest"):
        assert word in walking[-1]
    # off a terminal (stderr is a pipe here) there is no status line
    proc = _biped("play", "--mood", "normal", "--dry-run", "--fast", "--cycles", "0.5")
    assert "\r" not in proc.stderr and "worst late" not in proc.stderr


def test_telemetry_in_a_missing_directory_is_refused_before_anything_moves():
    proc = _biped("play", "--mood", "normal", "--dry-run", "--fast", "--cycles", "1",
                  "--telemetry", "/nonexistent/dir/t.csv")
    assert proc.returncode == 2 and "--telemetry" in proc.stderr and "frames:" not in proc.stdout


def test_pseudo_terminal_unplugged_mid_walk_exit_4_one_line_telemetry_whole(tmp_path):
    """The adapter lost under pyserial (the device closes under it: tcflush, read and write
    fail): one line naming the lost port, exit 4, the telemetry file complete."""
    from biped.emulator import EmulatedChain, Faults
    from biped.emulator.pty import serve_pty
    from biped.servo.config import load_config

    config = load_config()
    # past the scan and prepare (a few hundred packets), then about a second of walking
    emu = EmulatedChain.from_config(config, faults=Faults(port_vanish_after_packets=600))
    path, stop = serve_pty(emu)
    tel = tmp_path / "t.csv"
    try:
        proc = _biped("play", "--port", path, "--mood", "normal", "--telemetry", str(tel),
                      "--no-realtime", timeout=90)
    finally:
        stop()
    assert proc.returncode == 4, proc.stderr
    assert "Traceback" not in proc.stderr
    error = [x for x in proc.stderr.splitlines() if x.startswith("biped play: error:")]
    assert len(error) == 1 and "port was lost" in error[0] and path in error[0]
    assert tel.exists() and not (tmp_path / "t.csv.partial").exists()
    rows = list(csv.DictReader(tel.open()))
    assert rows and [int(r["frame"]) for r in rows] == list(range(len(rows)))


# --- refused up front, one line, exit 2 ------------------------------------------------------


@pytest.mark.parametrize("args, key, words", [
    (["--schedule", "normal=2,tired:0.5=3,bored", "--dry-run", "--fast"], "--fast", "needs an end"),
    (["--mood", "normal", "--dry-run", "--fast"], "--fast", "needs an end"),
    (["--mood", "normal", "--dry-run", "--fast", "--cycles", "1e12", "--speed", "1"], "--cycles",
     "at most 600 s"),
    (["--mood", "normal", "--dry-run", "--fast", "--duration", "1e5", "--speed", "1"], "--duration",
     "at most 600 s"),
    (["--schedule", "normal=2,tired=1e9", "--dry-run", "--fast", "--speed", "1"], "--schedule",
     "at most 600 s"),
    (["--mood", "normal", "--dry-run", "--speed", "fast"], "--speed", "valid: auto, or a factor > 0 and <= 4"),
    (["--mood", "normal", "--dry-run", "--speed", "100"], "--speed", "valid: auto, or a factor > 0 and <= 4"),
    (["--mood", "normal", "--dry-run", "--rate", "5000"], "--rate", "<= 1000"),
    (["--mood", "normal", "--dry-run", "--rate", "6"], "--rate",
     "valid: more than 6.67 Hz with the robot gait"),
])
def test_refused_before_anything_moves_in_one_line(capsys, monkeypatch, args, key, words):
    from biped.cli import main

    monkeypatch.delenv("BIPED_CONFIG", raising=False)
    assert main(["play", *args]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"biped play: error: {key}: ") and words in lines[0]
    assert "frames:" not in captured.out


@pytest.mark.parametrize("matplotlib", ["as installed", "hidden"])
def test_the_same_speed_rule_in_play_dump_and_plot(capsys, monkeypatch, matplotlib):
    """The one rule, in the same words; `plot` says it without the plot extra too."""
    from biped.cli import main

    if matplotlib == "hidden":
        monkeypatch.setitem(sys.modules, "matplotlib", None)  # `import matplotlib` fails
    said = set()
    for command in (["play", "--mood", "normal", "--dry-run"], ["dump", "--mood", "normal"],
                    ["plot", "--mood", "normal", "--out", "x.png"]):
        for bad in ("fast", "100", "0"):
            assert main([*command, "--speed", bad]) == 2
            err = capsys.readouterr().err
            assert "is not a speed (" in err
            said.add(err.split("; valid: ", 1)[1].strip())
    assert len(said) == 1


def test_telemetry_pointing_at_a_directory_is_refused_up_front(tmp_path, capsys):
    from biped.cli import main

    assert main(["play", "--mood", "normal", "--dry-run", "--fast", "--cycles", "1",
                 "--telemetry", str(tmp_path)]) == 2
    captured = capsys.readouterr()
    assert captured.err.count("\n") == 1 and "--telemetry" in captured.err
    assert "directory" in captured.err and "frames:" not in captured.out
    assert list(tmp_path.iterdir()) == []  # no .partial left behind
