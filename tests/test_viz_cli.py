"""`biped plot` end to end, its bad-input errors, and the message without matplotlib."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

from biped.cli import main

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("extra", [
    [],
    ["--compare", "normal", "--interp", "smooth"],
    ["--keyframes"],
    ["--keyframes", "--compare", "normal"],
    ["--space", "servo"],
])
def test_plot_writes_a_png(tmp_path, capsys, extra):
    out = tmp_path / "p.png"
    assert main(["plot", "--mood", "normal", *extra, "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == PNG
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.png"]


@pytest.mark.parametrize("args, words", [
    (["--mood", "normal", "--out", "x.txt"], ".png"),
    (["--mood", "normal", "--keyframes", "--space", "servo", "--out", "x.png"], "--space servo"),
    (["--mood", "no-such-mood-xyz", "--out", "x.png"], "no-such-mood-xyz"),
    (["--mood", "normal", "--out", "no/such/dir/x.png"], "does not exist"),
    (["--mood", "normal", "--space", "servo", "--config", "missing.yaml", "--out", "x.png"], "missing.yaml"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, monkeypatch, capsys, args, words):
    monkeypatch.chdir(tmp_path)
    assert main(["plot", *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("biped plot: error: ") and words in err
    assert list(tmp_path.iterdir()) == []


BLOCKER = textwrap.dedent("""
    import sys
    class Block:
        def find_spec(self, name, path=None, target=None):
            if name == "matplotlib" or name.startswith("matplotlib."):
                raise ModuleNotFoundError(f"No module named {name!r}", name=name)
            return None
    sys.meta_path.insert(0, Block())
    from biped.cli import main
    sys.exit(main(sys.argv[1:]))
""")


def test_without_matplotlib_one_line_says_how_to_install(tmp_path):
    out = tmp_path / "p.png"
    proc = subprocess.run([sys.executable, "-c", BLOCKER, "plot", "--mood", "normal", "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert "pip install 'biped[plot]'" in proc.stderr
    assert not out.exists()


def test_importing_the_package_does_not_import_matplotlib():
    code = ("import sys, biped.viz, biped.viz.plot, biped.viz.bvh, biped.cli; biped.cli.build_parser(); "
            "print('matplotlib' in sys.modules)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "False"


def test_servo_plot_walks_at_the_tempo_biped_play_sends(tmp_path, monkeypatch, capsys):
    """In servo space the plot shows what `biped play` sends by default (--speed auto), so
    no joint is slowed to its speed limit; --speed 1 shows the mood's own tempo."""
    from biped.servo.config import load_config
    from biped.gait.tempo import robot_speed
    from biped.viz import plot
    from biped.synthesis.walk import build_walk

    drawn = []
    real = plot.servo_curves_figure

    def spy(walk, servo_map, **kw):
        drawn.append((walk, servo_map))
        return real(walk, servo_map, **kw)

    monkeypatch.setattr(plot, "servo_curves_figure", spy)
    config = load_config()
    own = build_walk("tired", config.proportions).period_s
    for extra, period in (([], own / robot_speed(config).playback), (["--speed", "1"], own)):
        out = tmp_path / "s.png"
        assert main(["plot", "--mood", "tired", "--space", "servo", *extra, "--out", str(out)]) == 0
        walk, servo_map = drawn.pop()
        assert walk.period_s == pytest.approx(period, rel=1e-12)
        slowed = [r for r in servo_map.report.values() if r.slewed_frames]
        assert bool(slowed) == (extra != [])  # at the robot's speed nothing lags
