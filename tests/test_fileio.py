import os
import stat

import pytest

from biped.errors import UsageError
from biped.files.atomic import atomic_open


def test_written_whole_on_success(tmp_path):
    path = tmp_path / "a.txt"
    with atomic_open(path) as fh:
        fh.write("one\ntwo\n")
    assert path.read_text() == "one\ntwo\n"
    assert os.listdir(tmp_path) == ["a.txt"]


def test_an_error_half_way_keeps_the_old_file_and_leaves_no_temp(tmp_path):
    path = tmp_path / "a.txt"
    path.write_text("old")
    with pytest.raises(KeyboardInterrupt):
        with atomic_open(path) as fh:
            fh.write("new, half")
            raise KeyboardInterrupt
    assert path.read_text() == "old"
    assert os.listdir(tmp_path) == ["a.txt"]


def test_keep_mode_and_line_endings_for_files_edited_in_place(tmp_path):
    path = tmp_path / "servos.yaml"
    path.write_bytes(b"a: 1\r\n")
    path.chmod(0o640)
    with atomic_open(path, keep_mode=True, newline="") as fh:
        fh.write("a: 2\r\n")
    assert path.read_bytes() == b"a: 2\r\n"
    assert stat.S_IMODE(path.stat().st_mode) == 0o640


def test_a_missing_directory_is_one_clear_error(tmp_path):
    with pytest.raises(UsageError) as err:
        with atomic_open(tmp_path / "no" / "x.csv"):
            pass
    assert "does not exist" in str(err.value) and "--out" in str(err.value)


def test_a_directory_as_target_is_refused_before_anything_is_written(tmp_path):
    (tmp_path / "d").mkdir()
    with pytest.raises(UsageError) as err:
        with atomic_open(tmp_path / "d") as fh:
            fh.write("x")
    assert "is a directory" in str(err.value) and "--out" in str(err.value)
    assert sorted(os.listdir(tmp_path)) == ["d"] and os.listdir(tmp_path / "d") == []


def test_a_new_file_follows_the_umask_and_keep_mode_keeps_the_old_bits(tmp_path):
    old = os.umask(0o027)
    try:
        path = tmp_path / "a.txt"
        with atomic_open(path) as fh:
            fh.write("x")
        assert stat.S_IMODE(path.stat().st_mode) == 0o640  # not mkstemp's 0o600
        path.chmod(0o604)
        with atomic_open(path, keep_mode=True) as fh:
            fh.write("y")
        assert stat.S_IMODE(path.stat().st_mode) == 0o604
    finally:
        os.umask(old)


def test_sigterm_and_sighup_raise_only_while_writing_and_only_where_they_would_kill(tmp_path):
    """While a file is written, SIGTERM and SIGHUP raise Terminated (so the temporary file
    goes), then their handlers are put back; a handler of the program's own (`biped play`
    has one) or SIG_IGN (nohup) is left alone."""
    import signal

    from biped.files.atomic import Terminated

    before = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGHUP)}
    assert before[signal.SIGTERM] is signal.SIG_DFL
    with pytest.raises(Terminated) as stop:
        with atomic_open(tmp_path / "a.txt") as fh:
            assert signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL
            fh.write("half")
            os.kill(os.getpid(), signal.SIGTERM)
            signal.sigtimedwait([], 0)  # a point where Python runs the handler, if not yet
    assert stop.value.signum == signal.SIGTERM
    assert os.listdir(tmp_path) == []
    assert {s: signal.getsignal(s) for s in before} == before
    own = []
    signal.signal(signal.SIGHUP, lambda *a: own.append(a))
    try:
        with atomic_open(tmp_path / "b.txt") as fh:
            os.kill(os.getpid(), signal.SIGHUP)
            signal.sigtimedwait([], 0)
            fh.write("whole")
        assert own and (tmp_path / "b.txt").read_text() == "whole"
    finally:
        signal.signal(signal.SIGHUP, before[signal.SIGHUP])
