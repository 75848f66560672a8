"""`biped dump` and the streaming CSV writer."""

import csv
import io
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from biped import cli
from biped.synthesis import skeleton
from biped.files.walk_csv import COLUMNS, write_csv, write_csv_file
from biped.synthesis.walk import build_walk

# the suffix of a column is its unit: .deg degrees, .m metres (time_s: seconds)
EXPECTED = (["time_s", "cycle", "phase"] + [f"{d}.deg" for d in skeleton.DOFS]
            + ["pelvis.px.m", "pelvis.py.m", "pelvis.pz.m", "left_contact", "right_contact"]
            + [f"{p}_point.{a}.m" for p in ("left_heel", "left_toe", "right_heel", "right_toe")
               for a in "xyz"])


def run_dump(capsys, *argv):
    assert cli.main(["dump", *argv]) == 0
    out = capsys.readouterr().out
    return list(csv.reader(io.StringIO(out)))


def test_columns_exactly_as_the_issue_says():
    assert list(COLUMNS) == EXPECTED
    assert COLUMNS[3] == "pelvis.x.deg" and "pelvis.px.m" in COLUMNS  # angle and position apart


def test_frames_per_cycle_rows_and_values_match_the_api(capsys):
    rows = run_dump(capsys, "--mood", "tired", "--cycles", "2", "--frames-per-cycle", "32")
    assert rows[0] == EXPECTED
    data = np.array(rows[1:], dtype=float)
    assert data.shape == (64, len(EXPECTED))
    walk = build_walk("tired")
    f = walk.sample(np.arange(64) * walk.period_s / 32)
    col = {c: i for i, c in enumerate(EXPECTED)}
    assert np.allclose(data[:, col["time_s"]], f.time_s, atol=1e-6)
    assert np.array_equal(data[:, col["cycle"]], np.repeat([0, 1], 32))
    assert np.all((data[:, col["phase"]] >= 0) & (data[:, col["phase"]] < 1))
    assert np.allclose(data[:, 3:3 + 55], f.angles, atol=1e-6)
    assert np.allclose(data[:, col["pelvis.px.m"]:col["pelvis.pz.m"] + 1], f.pelvis_pos, atol=1e-6)
    assert set(data[:, col["left_contact"]]) <= {0.0, 1.0}
    assert np.array_equal(data[:, col["right_contact"]].astype(bool), f.contact[:, 1])
    feet = data[:, col["left_heel_point.x.m"]:]
    assert np.allclose(feet, f.foot_points.reshape(64, 12), atol=1e-6)
    assert np.abs(feet[:, 2::3].min(axis=1)).max() < 1e-6  # lowest point on the ground


def test_rate_and_duration(capsys):
    walk = build_walk("normal")
    rows = run_dump(capsys, "--rate", "100", "--cycles", "1")
    assert len(rows) - 1 == math.ceil(100 * walk.period_s - 1e-9)
    rows = run_dump(capsys, "--rate", "50", "--duration", "2")
    assert len(rows) - 1 == 100
    assert float(rows[-1][0]) == pytest.approx(1.98)


def test_smooth_and_op3(capsys):
    rows = run_dump(capsys, "--mood", "brisk", "--interp", "smooth", "--proportions", "op3")
    assert len(rows) == 33


def test_out_file_written_whole_or_not_at_all(tmp_path, capsys):
    out = tmp_path / "walk.csv"
    assert cli.main(["dump", "--mood", "bored", "--out", str(out)]) == 0
    assert out.read_text().splitlines()[0] == ",".join(EXPECTED)
    before = out.read_bytes()
    assert cli.main(["dump", "--mood", "grumpy", "--out", str(out)]) == 2
    assert out.read_bytes() == before  # a failed run leaves the old file alone

    def failing():
        yield from build_walk("normal").sample_rate(100, cycles=1)
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        write_csv_file(failing(), out)
    assert out.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["walk.csv"]  # no temp file left behind
    assert cli.main(["dump", "--out", str(tmp_path / "no" / "such" / "dir.csv")]) == 2


def test_long_dumps_stream_in_bounded_chunks():
    walk = build_walk("normal")
    sizes = [len(c) for c in walk.sample_rate(100.0, duration_s=60.0, chunk=1000)]
    assert sum(sizes) == 6000 and max(sizes) == 1000
    buf = io.StringIO()
    assert write_csv(walk.sample_rate(100.0, duration_s=30.0, chunk=500), buf) == 3000
    # streaming and one-shot sampling agree
    t = np.arange(3000) / 100.0
    last = np.array(buf.getvalue().splitlines()[-1].split(","), dtype=float)
    assert np.allclose(last[3:58], walk.sample(t[-1:]).angles[0], atol=1e-6)


def test_stdout_via_the_real_command_and_moods_listing():
    r = subprocess.run([sys.executable, "-m", "biped", "dump", "--mood", "tired:0.5",
                        "--frames-per-cycle", "8"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert len(r.stdout.splitlines()) == 9
    r = subprocess.run([sys.executable, "-m", "biped", "moods"], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0
    names = [line.split()[0] for line in r.stdout.splitlines()]
    assert names[0] == "normal" and {"tired", "bored", "brisk", "sad"} <= set(names)


def test_config_proportions_and_nearest_reach(tmp_path, capsys):
    from pathlib import Path

    config = Path(__file__).resolve().parents[1] / "config" / "servos.yaml"
    rows = run_dump(capsys, "--config", str(config), "--frames-per-cycle", "4")
    walk = build_walk("normal", "op3")
    assert np.allclose(np.array(rows[1:], dtype=float)[:, 3:58],
                       walk.sample(np.arange(4) * walk.period_s / 4).angles, atol=1e-6)
    far = tmp_path / "reach.yaml"
    far.write_text("hands:\n  left: [[0, 0, -1.5], [0.1, 0, -0.9], [0, 0, -0.99], [-0.06, 0, -0.99]]\n")
    assert cli.main(["dump", "--mood", str(far)]) == 2
    err = capsys.readouterr().err
    assert "left hand at extended (frame 0)" in err and err.count("\n") == 1
    assert cli.main(["dump", "--mood", str(far), "--nearest-reach"]) == 0
    err = capsys.readouterr().err
    assert "warning: left hand at extended" in err and "Traceback" not in err


def test_csv_rows_are_written_chunk_by_chunk_not_collected():
    """Streaming: each chunk's rows are in the output before the next chunk is sampled, so
    the writer holds one chunk at a time, whatever the walk's length."""
    walk = build_walk("normal")
    out = io.StringIO()
    seen = []

    def watched(chunks):
        for c in chunks:
            seen.append(out.getvalue().count("\n"))  # lines written before this chunk
            yield c

    assert write_csv(watched(walk.sample_rate(100.0, duration_s=5.0, chunk=100)), out) == 500
    assert seen == [1, 101, 201, 301, 401]  # the header, then 100 rows per chunk already out


@pytest.mark.parametrize("argv, proportions", [
    ([], "human"),
    (["--proportions", "op3"], "op3"),
    (["--config", "config/servos.yaml"], "op3"),                       # a config: its body
    (["--config", "config/servos.yaml", "--proportions", "human"], "human"),
    (["--speed", "auto"], "op3"),                                      # the robot's tempo: its body
    (["--space", "servo", "--gait", "paper"], "op3"),                  # the servos: the robot's body
    (["--space", "servo", "--gait", "paper", "--proportions", "human"], "human"),
    (["--format", "bvh"], "human"),
])
def test_one_rule_for_the_proportions(monkeypatch, capsys, argv, proportions):
    """--proportions, else the robot config's whenever one is used (--config, --space servo,
    --speed auto), else human; the rule is what --help says."""
    from pathlib import Path

    monkeypatch.chdir(Path(__file__).resolve().parents[1])
    monkeypatch.delenv("BIPED_CONFIG", raising=False)
    assert cli.main(["dump", "--frames-per-cycle", "4", *argv]) == 0
    described = capsys.readouterr().err.splitlines()[0]
    assert described.startswith(f"mood normal, proportions {proportions}, "), described


def test_the_help_of_dump_and_plot_says_the_rule(capsys):
    from biped.commands._walk import CONFIG_HELP, PROPORTIONS_HELP

    for command in ("dump", "plot"):
        with pytest.raises(SystemExit):
            cli.main([command, "--help"])
        text = " ".join(capsys.readouterr().out.split())
        assert " ".join(PROPORTIONS_HELP.split()) in text and " ".join(CONFIG_HELP.split()) in text


@pytest.mark.parametrize("option", ["--cycles", "--duration", "--rate", "--period",
                                    "--frames-per-cycle"])
@pytest.mark.parametrize("value", ["abc", "-1", "0", "nan", "1e999"])
def test_every_bad_number_is_the_same_kind_of_one_line(capsys, option, value):
    """Not a number, or not > 0: one UsageError line keyed by the option (argparse used to
    report 'abc' its own way), exit 2."""
    assert cli.main(["dump", option, value]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"biped dump: error: {option}: {value!r} "), err
    assert ("whole number" in err) == (option == "--frames-per-cycle")
