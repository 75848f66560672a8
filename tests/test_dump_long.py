"""Long dumps: the size known up front (and refused when it does not fit), a progress bar on
a terminal, no hidden temporary file left by SIGTERM or SIGHUP, permissions from the umask."""

from __future__ import annotations

import io
import os
import pty
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from biped.cli import main
from biped.files import progress as progress_mod
from biped.files import space
from biped.files.progress import Progress, human_bytes

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}  # this checkout's biped, from any directory


def _estimate(argv: list[str]) -> tuple[int, int]:
    """(bytes, rows) `biped dump` estimates for ``argv``, via the function it calls."""
    from biped.commands import dump
    from biped.cli import build_parser

    args = build_parser().parse_args(["dump", *argv])
    walk, rate, cycles, duration = dump.build(args)
    fmt = "servo" if args.space == "servo" else args.format
    rows = walk.frame_count(rate, cycles=cycles, duration_s=duration)
    return dump.ESTIMATORS[fmt](args, walk, rate, rows), rows


@pytest.mark.parametrize("argv", [
    [],                                                         # one cycle, 32 rows
    ["--rate", "100", "--duration", "30"],
    ["--rate", "10", "--duration", "3000"],                     # time and x gain digits
    ["--space", "servo", "--gait", "paper", "--speed", "1", "--rate", "125", "--duration", "20"],
    ["--space", "servo", "--gait", "paper", "--speed", "1", "--config",
     "config/examples/bioloid-ax12.yaml", "--rate", "5", "--duration", "2000"],
    ["--space", "servo", "--cycles", "2"],                      # the robot gait: every row
    ["--space", "servo", "--duration", "60"],                   # the robot gait, 60 s
    ["--format", "bvh", "--rate", "30", "--duration", "60"],
    ["--format", "bvh", "--rate", "2", "--duration", "5000", "--proportions", "op3"],
], ids=["1-cycle", "csv-30s", "csv-3000s", "servo-20s", "servo-ax12-2000s", "robot-2-cycles",
        "robot-60s", "bvh-60s", "bvh-5000s"])
def test_the_size_estimate_matches_the_file_written(tmp_path, monkeypatch, capsys, argv):
    monkeypatch.chdir(ROOT)
    out = tmp_path / "walk.out"
    estimate, rows = _estimate(argv)
    assert main(["dump", *argv, "--out", str(out)]) == 0
    real = out.stat().st_size
    assert abs(estimate - real) <= 0.002 * real, (estimate, real)  # within 0.2 %
    if rows <= 64:  # every row measured: exact
        assert estimate == real


def test_a_dump_larger_than_the_free_space_is_refused_in_one_line(tmp_path, capsys):
    out = tmp_path / "big.csv"
    t = time.monotonic()
    assert main(["dump", "--duration", "1e12", "--out", str(out)]) == 2
    assert time.monotonic() - t < 10  # refused before the first row, not after filling a disk
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    assert err.startswith(f"biped dump: error: {out}: --out: about ")
    assert "more than the" in err and "free on its disk" in err and "valid:" in err
    assert list(tmp_path.iterdir()) == []


def test_the_refusal_is_at_the_free_space_and_counts_the_bvh_temporary_copy(tmp_path, monkeypatch,
                                                                            capsys):
    """Exactly: a dump that fits is written, one byte less free space refuses it; the BVH
    writer first collects the motion in TMPDIR, so on the same disk it needs twice."""
    monkeypatch.chdir(ROOT)
    argv = ["--rate", "30", "--duration", "20"]
    need, _ = _estimate(argv)
    bvh_need, _ = _estimate(argv + ["--format", "bvh"])
    monkeypatch.setenv("TMPDIR", str(tmp_path))  # the temporary copy on the same disk
    monkeypatch.setattr("tempfile.tempdir", None)
    free = {"bytes": need}
    real_free = space.free_bytes
    monkeypatch.setattr(space, "free_bytes", lambda where: (free["bytes"], real_free(where)[1]))
    out = tmp_path / "w.csv"
    assert main(["dump", *argv, "--out", str(out)]) == 0 and out.exists()
    out.unlink()
    free["bytes"] = need - 1
    assert main(["dump", *argv, "--out", str(out)]) == 2 and not out.exists()
    assert f"{human_bytes(need)} free" in capsys.readouterr().err
    bvh = tmp_path / "w.bvh"
    free["bytes"] = 2 * bvh_need - 1
    assert main(["dump", *argv, "--format", "bvh", "--out", str(bvh)]) == 2 and not bvh.exists()
    assert "TMPDIR" in capsys.readouterr().err.splitlines()[-1]
    free["bytes"] = 2 * bvh_need
    assert main(["dump", *argv, "--format", "bvh", "--out", str(bvh)]) == 0 and bvh.exists()


def test_stdout_redirected_to_a_file_is_checked_too(tmp_path):
    path = tmp_path / "big.csv"
    with open(path, "w") as fh:
        r = subprocess.run([sys.executable, "-m", "biped", "dump", "--duration", "1e12"],
                           stdout=fh, stderr=subprocess.PIPE, text=True, env=ENV, timeout=60)
    assert r.returncode == 2
    assert r.stderr.startswith("biped dump: error: stdout: about ") and r.stderr.count("\n") == 1
    assert path.stat().st_size == 0
    # a pipe holds nothing: no refusal (head takes what it wants)
    r = subprocess.run(f"{sys.executable} -m biped dump --duration 1e12 | head -c 100",
                       shell=True, capture_output=True, text=True, env=ENV, timeout=60)
    assert r.stdout.startswith("time_s,cycle,phase,") and "error" not in r.stderr


# --- progress ---------------------------------------------------------------------------------


NO_DELAY = ("import sys, biped.files.progress as p; p.DELAY_S = 0.0\n"  # no wait: a short test
            "from biped.cli import main; sys.exit(main(sys.argv[1:]))")


def test_the_progress_bar_on_a_terminal(tmp_path):
    """A real pseudo-terminal as stderr: the bar shows rows, bytes and time left, then a
    closing line."""
    master, slave = pty.openpty()
    out = tmp_path / "walk.csv"
    proc = subprocess.Popen([sys.executable, "-c", NO_DELAY, "dump", "--rate", "1000",
                             "--duration", "40", "--out", str(out)],
                            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=slave,
                            env=ENV)
    os.close(slave)
    seen = b""
    while True:
        try:
            data = os.read(master, 4096)
        except OSError:  # the child closed the terminal
            break
        if not data:
            break
        seen += data
    os.close(master)
    assert proc.wait(timeout=60) == 0
    text = seen.decode()
    bars = [part for part in text.split("\r") if part.startswith("[")]
    assert bars, text
    for bar in bars:
        assert "/40,000 rows" in bar and " MB/~" in bar and bar.rstrip().endswith("left"), bar
        assert len(bar) < 80
    assert f"\rwrote 40,000 rows, {human_bytes(out.stat().st_size)} in 0:0" in text
    assert text.endswith("\r\n")


def test_no_progress_bar_when_stderr_is_not_a_terminal(tmp_path):
    r = subprocess.run([sys.executable, "-c", NO_DELAY, "dump", "--rate", "1000", "--duration",
                        "40", "--out", str(tmp_path / "w.csv")], capture_output=True,
                       text=True, env=ENV, timeout=60)
    assert r.returncode == 0 and r.stderr.count("\n") == 1 and "\r" not in r.stderr


def test_the_bar_waits_redraws_and_estimates_the_time_left():
    now = {"t": 0.0}

    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    tty = Tty()
    bar = Progress(1000, 50_000, tty, delay_s=1.0, every_s=0.25, clock=lambda: now["t"], width=100)
    now["t"] = 0.5
    bar.update(100, 5000)
    assert tty.getvalue() == ""  # short work says nothing
    now["t"] = 2.0
    bar.update(400, 20_000)
    assert tty.getvalue() == "\r[############------------------]   40%  400/1,000 rows  20 kB/~50 kB  0:03 left"
    now["t"] = 2.1
    bar.update(500, 25_000)  # too soon to redraw
    assert tty.getvalue().count("\r") == 1
    now["t"] = 4.0
    bar.update(1000, 50_000)
    bar.close()
    last = tty.getvalue().split("\r")[-1]
    assert last.startswith("wrote 1,000 rows, 50 kB in 0:04") and last.endswith("\n")
    assert progress_mod.terminal_progress(10, 10, io.StringIO()) is None  # not a terminal
    assert isinstance(progress_mod.terminal_progress(10, 10, Tty()), Progress)


@pytest.mark.parametrize("n, text", [(0, "0 B"), (999, "999 B"), (1000, "1 kB"),
                                     (12_345_678, "12.3 MB"), (123_456_789, "123 MB"),
                                     (9.8e13, "98 TB")])
def test_human_bytes(n, text):
    assert human_bytes(n) == text


# --- signals -----------------------------------------------------------------------------------


def _wait_for_temp(directory: Path, name: str, proc: subprocess.Popen) -> Path:
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        found = [p for p in directory.iterdir()
                 if p.name.startswith(f".{name}.") and p.name.endswith(".tmp")]
        if found and found[0].stat().st_size > 0:
            return found[0]
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.01)
    proc.kill()
    raise AssertionError("no temporary file appeared")


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP], ids=["SIGTERM", "SIGHUP"])
def test_a_signal_during_a_dump_leaves_no_temporary_file(tmp_path, sig):
    old = tmp_path / "big.csv"
    old.write_text("the old file\n")
    proc = subprocess.Popen([sys.executable, "-m", "biped", "dump", "--duration", "20000",
                             "--out", "big.csv"], cwd=tmp_path, env=ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _wait_for_temp(tmp_path, "big.csv", proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + sig
    assert err.splitlines()[-1] == f"biped dump: terminated by {signal.Signals(sig).name}"
    assert [p.name for p in tmp_path.iterdir()] == ["big.csv"]  # no .big.csv.XXXX.tmp
    assert old.read_text() == "the old file\n"  # and the old file as it was


SLOW_SAVE = """
import sys, time
from matplotlib.figure import Figure

def slow_savefig(self, fh, **kw):  # half a PNG, then a long wait: time to be terminated
    fh.write(b"\\x89PNG partial"); fh.flush(); time.sleep(120)

Figure.savefig = slow_savefig
from biped.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_sigterm_during_plot_leaves_no_temporary_file(tmp_path):
    pytest.importorskip("matplotlib", reason="biped plot needs the 'plot' extra")
    proc = subprocess.Popen([sys.executable, "-c", SLOW_SAVE, "plot", "--mood", "normal",
                             "--keyframes", "--out", "p.png"], cwd=tmp_path, env=ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _wait_for_temp(tmp_path, "p.png", proc)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143 and err.strip() == "biped plot: terminated by SIGTERM"
    assert list(tmp_path.iterdir()) == []


# --- permissions -------------------------------------------------------------------------------


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_dump_and_plot_outputs_follow_the_umask(tmp_path, monkeypatch, capsys, umask, mode):
    old = os.umask(umask)
    try:
        outs = {"csv": ["dump", "--frames-per-cycle", "4"],
                "bvh": ["dump", "--format", "bvh", "--frames-per-cycle", "4"]}
        try:
            import matplotlib  # noqa: F401

            if umask == 0o022:  # one picture is enough: they go through the same writer
                outs["png"] = ["plot", "--mood", "normal", "--keyframes"]
        except ImportError:
            pass
        for ext, argv in outs.items():
            out = tmp_path / f"out.{ext}"
            assert main([*argv, "--out", str(out)]) == 0
            assert stat.S_IMODE(out.stat().st_mode) == mode, (ext, oct(out.stat().st_mode))
    finally:
        os.umask(old)
