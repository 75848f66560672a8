"""Writing through symlinks, to named pipes and to devices: a link stays a link and its file
is replaced whole; a pipe or a device is written straight, never replaced by a plain file."""

from __future__ import annotations

import csv
import io
import os
import shutil
import stat
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from biped.errors import OutputError
from biped.files.atomic import atomic_open, check_writable, resolve_target

ROOT = Path(__file__).resolve().parents[1]
DUMP = ["dump", "--mood", "normal", "--cycles", "0.25", "--rate", "50"]


def _biped(*args, **kw):
    env = dict(os.environ)
    env.pop("BIPED_CONFIG", None)
    env.pop("BIPED_PORT", None)
    return subprocess.run([sys.executable, "-m", "biped", *args], capture_output=True, text=True,
                          cwd=ROOT, env=env, timeout=120, **kw)


def _rows(text: str) -> list[dict]:
    return list(csv.DictReader(io.StringIO(text)))


def test_a_symlink_stays_a_link_and_its_file_gets_the_data_whole(tmp_path):
    real_dir = tmp_path / "real"
    real_dir.mkdir()
    real = real_dir / "walk.csv"
    real.write_text("old\n")
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    proc = _biped(*DUMP, "--out", str(link))
    assert proc.returncode == 0, proc.stderr
    assert link.is_symlink() and os.readlink(link) == str(real)
    rows = _rows(real.read_text())
    assert rows and "time_s" in rows[0]
    assert sorted(os.listdir(real_dir)) == ["walk.csv"]  # no temporary file left
    assert sorted(os.listdir(tmp_path)) == ["link.csv", "real"]


def test_a_dangling_symlink_creates_the_file_it_names(tmp_path):
    link = tmp_path / "link.csv"
    link.symlink_to("made.csv")
    with atomic_open(link) as fh:
        fh.write("a\n")
    assert link.is_symlink() and (tmp_path / "made.csv").read_text() == "a\n"


def test_a_link_into_a_missing_directory_says_where_it_points(tmp_path):
    link = tmp_path / "link.csv"
    link.symlink_to(tmp_path / "gone" / "x.csv")
    with pytest.raises(OutputError) as err:
        check_writable(link)
    assert "where the link" in str(err.value) and str(link) in str(err.value)


def test_a_named_pipe_is_written_straight_to_its_reader(tmp_path):
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    got: list[bytes] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()), daemon=True)
    reader.start()
    proc = _biped(*DUMP, "--out", str(fifo))
    reader.join(timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)  # still the pipe
    rows = _rows(got[0].decode())
    assert rows and float(rows[-1]["time_s"]) > 0
    assert os.listdir(tmp_path) == ["pipe.csv"]


def test_dev_stdout_is_written_straight_not_replaced(tmp_path):
    # stdout is a pipe to this test: the CSV arrives on it, and /dev/stdout stays a link
    before = os.lstat("/dev/stdout")
    proc = _biped(*DUMP, "--out", "/dev/stdout")
    assert proc.returncode == 0, proc.stderr
    assert _rows(proc.stdout) and "time_s" in proc.stdout.splitlines()[0]
    after = os.lstat("/dev/stdout")
    assert stat.S_ISLNK(after.st_mode) and after.st_ino == before.st_ino
    assert resolve_target("/dev/stdout").straight


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_dev_full_is_one_line_exit_2_and_the_device_untouched():
    before = os.stat("/dev/full")
    assert stat.S_ISCHR(before.st_mode)
    proc = _biped(*DUMP, "--out", "/dev/full")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert lines[-1].startswith("biped dump: error: /dev/full: --out: cannot write: ")
    assert "No space left on device" in lines[-1] and "Traceback" not in proc.stderr
    after = os.stat("/dev/full")
    assert stat.S_ISCHR(after.st_mode) and after.st_rdev == before.st_rdev
    assert after.st_ino == before.st_ino


def test_calibrate_through_a_linked_config_calibrates_the_real_file(tmp_path):
    from biped.servo.config import default_config_path, load_config

    real_dir = tmp_path / "robot"
    real_dir.mkdir()
    real = real_dir / "servos.yaml"
    shutil.copy(default_config_path(), real)
    (tmp_path / "lnk").symlink_to(real_dir)
    link = tmp_path / "cfg.yaml"
    link.symlink_to(real)
    text = real.read_text().replace("offset: 0.0, min:    0.0, max: 100.0", "offset: 5.0, min:"
                                    "    0.0, max: 100.0")
    real.write_text(text)
    with atomic_open(link, keep_mode=True, newline="") as fh:
        fh.write(text.replace("offset: 5.0", "offset: 7.5"))
    assert link.is_symlink()
    assert load_config(real).servos[4].offset_deg == 7.5
    assert sorted(os.listdir(real_dir)) == ["servos.yaml"]
