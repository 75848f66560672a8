"""`biped plot` end to end, its bad-input errors, and the message without matplotlib."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import textwrap

import pytest

from biped.cli import main

PNG = b"\x89PNG\r\n\x1a\n"

# Without the extra, `biped plot` stops at its install hint (tested below), so the tests
# that draw are skipped, saying why.
needs_matplotlib = pytest.mark.skipif(
    importlib.util.find_spec("matplotlib") is None,
    reason="drawing needs the 'plot' extra: pip install -e '.[plot]'")


@needs_matplotlib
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


@pytest.mark.parametrize("matplotlib", ["installed", "hidden"])
@pytest.mark.parametrize("args, words", [
    (["--mood", "normal", "--out", "x.txt"], ".png"),
    (["--mood", "normal", "--keyframes", "--space", "servo", "--out", "x.png"], "--space servo"),
    (["--mood", "no-such-mood-xyz", "--out", "x.png"], "no-such-mood-xyz"),
    (["--mood", "normal", "--out", "no/such/dir/x.png"], "does not exist"),
    (["--mood", "normal", "--space", "servo", "--config", "missing.yaml", "--out", "x.png"], "missing.yaml"),
    (["--mood", "normal", "--compare", "nrmal", "--out", "x.png"], "--compare: unknown mood 'nrmal'"),
    (["--mood", "normal", "--proportions", "giraffe", "--out", "x.png"], "giraffe"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, monkeypatch, capsys, args, words,
                                          matplotlib):
    """Refused in the same words with or without the plot extra (hidden: `import
    matplotlib` fails, as where it is not installed)."""
    if matplotlib == "hidden":
        monkeypatch.setitem(sys.modules, "matplotlib", None)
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


@needs_matplotlib
def test_servo_plot_walks_at_the_tempo_biped_play_sends(tmp_path, monkeypatch, capsys):
    """In servo space the paper's walk is drawn at the tempo `biped play --gait paper` sends
    by default (--speed auto), so no joint is slowed to its speed limit; --speed 1 shows the
    mood's own tempo."""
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
        assert main(["plot", "--mood", "tired", "--space", "servo", "--gait", "paper", *extra,
                     "--out", str(out)]) == 0
        walk, servo_map = drawn.pop()
        assert walk.period_s == pytest.approx(period, rel=1e-12)
        slowed = [r for r in servo_map.report.values() if r.slewed_frames]
        assert bool(slowed) == (extra != [])  # at the robot's speed nothing lags


@needs_matplotlib
@pytest.mark.parametrize("extra, proportions, speed", [
    ([], "human", "1"),
    (["--proportions", "op3"], "op3", "1"),
    (["--config", "config/examples/bioloid-ax12.yaml"], None, "1"),  # the config's body
    (["--config", "config/examples/bioloid-ax12.yaml", "--proportions", "human"], "human", "1"),
    (["--speed", "auto"], "op3", None),  # the robot's tempo: the robot's body (the OP3 config)
    (["--keyframes", "--speed", "2"], "human", "2"),
])
def test_plot_takes_the_proportions_rule_of_dump_and_says_it_in_the_title(
        tmp_path, monkeypatch, capsys, extra, proportions, speed):
    from pathlib import Path

    from biped.servo.config import load_config
    from biped.viz import plot

    root = Path(__file__).resolve().parents[1]
    monkeypatch.chdir(root)  # ./config/servos.yaml: the OP3
    monkeypatch.delenv("BIPED_CONFIG", raising=False)
    figures = []
    for fn in ("joint_curves_figure", "keyframes_figure"):
        real = getattr(plot, fn)

        def spy(*a, _real=real, **kw):
            figures.append((a[0], kw["speed"], _real(*a, **kw)))
            return figures[-1][2]

        monkeypatch.setattr(plot, fn, spy)
    monkeypatch.setattr(plot, "save_png", lambda fig, path: None)  # drawing is tested above
    out = tmp_path / "p.png"
    assert main(["plot", "--mood", "tired", *extra, "--out", str(out)]) == 0
    (walk, used_speed, fig), = figures
    if proportions is None:
        proportions = load_config(root / "config/examples/bioloid-ax12.yaml").proportions.name
    assert walk.proportions.name == proportions
    if speed is not None:
        assert used_speed == float(speed)
    title = fig.get_suptitle() if hasattr(fig, "get_suptitle") else fig._suptitle.get_text()
    assert f"{proportions} proportions, speed x{used_speed:.3g}, period {walk.period_s:.2f} s" in title


def test_without_matplotlib_the_drawing_tests_skip_saying_why(tmp_path):
    """`pytest` without the plot extra: the tests that draw are skipped with the reason,
    none fails (matplotlib hidden from a pytest run in a subprocess)."""
    from pathlib import Path

    here = Path(__file__).resolve().parent
    code = ("import sys; sys.modules['matplotlib'] = None\n"  # `import matplotlib` fails
            "import pytest\n"
            # -n 0: in this process, where matplotlib is hidden (not in xdist's workers)
            "sys.exit(pytest.main(['-rs', '-n', '0', '-p', 'no:cacheprovider', '-k', "
            "'not without_matplotlib and not importing_the_package', "
            f"{str(here / 'test_viz_plot.py')!r}, {str(here / 'test_viz_cli.py')!r}]))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    summary = [line for line in proc.stdout.splitlines() if " skipped" in line and " in " in line]
    # the bad input is refused without the extra as with it: those tests pass
    assert summary and "failed" not in summary[-1] and "error" not in summary[-1], proc.stdout
    assert "needs the 'plot' extra: pip install -e '.[plot]'" in proc.stdout
