"""Pictures of the robot gait: `biped plot --space servo` draws what `biped play` sends (the
robot gait by default, the paper's walk over it with --gait both) and `--zmp` the
zero-moment point inside the support polygons, from the data the track planned."""

from __future__ import annotations

import numpy as np
import pytest
from figure_reading import lines_by_gid, png_size, suptitle

pytest.importorskip("matplotlib", reason="the plot tests need the 'plot' extra: "
                                         "pip install -e '.[plot]'")

from biped.cli import main  # noqa: E402
from biped.play.robot_walk import build_robot_walk  # noqa: E402
from biped.servo.mapping import ServoMap  # noqa: E402
from biped.viz import gait_plot, plot  # noqa: E402

RATE = 125.0


@pytest.fixture(scope="module")
def robot(config):
    return build_robot_walk(config, [("normal", gait_plot.STEADY_CYCLES)])


def inside_by(point: np.ndarray, polygon: np.ndarray) -> float:
    """How far ``point`` is inside the convex ``polygon`` (K, 2), counter-clockwise: the
    least distance to the line of an edge, negative outside."""
    a, b = polygon, np.roll(polygon, -1, axis=0)
    e = b - a
    cross = e[:, 0] * (point[1] - a[:, 1]) - e[:, 1] * (point[0] - a[:, 0])
    return float(np.min(cross / np.linalg.norm(e, axis=1)))


def _spy(monkeypatch, name):
    """Figures drawn by ``gait_plot.<name>`` during a command, kept."""
    drawn = []
    real = getattr(gait_plot, name)

    def spy(*a, **kw):
        drawn.append(real(*a, **kw))
        return drawn[-1]

    monkeypatch.setattr(gait_plot, name, spy)
    return drawn


def test_the_robot_servo_curves_are_the_rows_biped_dump_writes(config, tmp_path, monkeypatch):
    """Each servo's curve is the servo CSV of the robot gait (what play sends) over the
    steady cycle: the rows whose cycles walked (cycle + phase) are in [1, 2]."""
    drawn = _spy(monkeypatch, "gait_servo_figure")
    png = tmp_path / "servo.png"
    assert main(["plot", "--mood", "normal", "--space", "servo", "--out", str(png)]) == 0
    (fig,) = drawn
    csv = tmp_path / "servo.csv"
    assert main(["dump", "--space", "servo", "--mood", "normal", "--cycles",
                 str(gait_plot.STEADY_CYCLES), "--out", str(csv)]) == 0
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    walked = data[:, 1] + data[:, 2]
    steady = (walked >= 1.0 - 1e-9) & (walked <= 2.0 + 1e-9)
    assert steady.sum() > 0.9 * RATE  # a cycle of about a second at play's 125 Hz
    lines = lines_by_gid(fig)
    for i, s in enumerate(config.servos):
        ((ax, line),) = lines[f"normal:robot:servo:{s.joint}"]
        np.testing.assert_allclose(line.get_xdata(), (walked[steady] - 1) * 100, atol=1e-6)
        np.testing.assert_allclose(line.get_ydata(), data[steady, 3 + 2 * i], atol=5e-5)
        assert line.get_label() == "normal (robot gait)"
        assert f"normal:paper:servo:{s.joint}" not in lines  # the paper only when asked
    assert "`biped play` sends" in suptitle(fig) and "at 125 Hz" in suptitle(fig)
    w, h = png_size(png)
    assert w == 1100 and h > 1500


def test_gait_both_draws_the_paper_walk_over_the_robot_gait_labelled(config, robot, tmp_path,
                                                                     monkeypatch):
    drawn = _spy(monkeypatch, "gait_servo_figure")
    png = tmp_path / "both.png"
    assert main(["plot", "--mood", "normal", "--space", "servo", "--gait", "both",
                 "--out", str(png)]) == 0
    (fig,) = drawn
    # the paper's walk as `plot --gait paper` draws it: at the robot's speed, same rate
    from biped.gait.tempo import robot_speed
    from biped.synthesis.walk import build_walk

    walk = build_walk("normal", config.proportions)
    walk = build_walk("normal", config.proportions,
                      period_s=walk.period_s / robot_speed(config).playback)
    percent, mapped, _ = plot.servo_cycle(walk, ServoMap(config), rate_hz=RATE)
    lines = lines_by_gid(fig)
    for i, s in enumerate(config.servos):
        ((ax, mine),) = lines[f"normal:robot:servo:{s.joint}"]
        ((pax, paper),) = lines[f"normal:paper:servo:{s.joint}"]
        assert pax is ax  # one over the other, in the servo's panel
        np.testing.assert_allclose(paper.get_xdata(), percent)
        np.testing.assert_allclose(paper.get_ydata(), np.asarray(mapped.deg)[:, i])
        assert paper.get_color() != mine.get_color()
        assert (mine.get_label(), paper.get_label()) == ("normal (robot gait)",
                                                         "normal (paper's walk)")
    legend = fig.axes[0].get_legend()
    assert [t.get_text() for t in legend.get_texts()] == ["normal (robot gait)",
                                                          "normal (paper's walk)"]
    assert "orange: the paper's walk" in suptitle(fig)
    assert png_size(png)[0] == 1100


def test_the_zmp_drawn_lies_inside_the_support_polygon_drawn_with_its_margin(robot):
    """The ZMP points drawn, frame by frame, are at least the plan's margin inside the
    support polygon of their frame, which is one of the polygons drawn; the margin panel is
    that distance."""
    fig = gait_plot.zmp_figure(robot)
    lines = lines_by_gid(fig)
    ((top, zmp_line),) = lines["normal:zmp"]
    zmp = np.asarray(zmp_line.get_xydata())
    t = np.arange(len(zmp)) / gait_plot.ZMP_RATE_HZ
    fr = robot.track.sample(t)  # the data the picture was drawn from
    np.testing.assert_allclose(zmp, fr.zmp, atol=1e-12)
    polygons = {p.get_gid(): np.asarray(p.get_xy())[:-1] for p in top.patches}
    single = [g for g in polygons if g.startswith("normal:support:")]
    double = [g for g in polygons if g.startswith("normal:support2:")]
    assert len(single) >= 4 and len(double) >= 3  # steps on each foot, and both feet down
    plan = robot.track.entries[0].params.zmp_margin_m
    assert plan > 0
    margins = fr.zmp_margin_m  # (a property computed at each access)
    for i, support in enumerate(fr.support):
        drawn = [g for g, xy in polygons.items()
                 if len(xy) == len(support) and np.allclose(xy, support, atol=1e-12)]
        assert drawn, f"frame {i}: its support polygon is not drawn"
        xy = polygons[drawn[0]]
        assert inside_by(xy.mean(axis=0), xy) > 0  # counter-clockwise: its centre is inside
        margin = inside_by(zmp[i], xy)
        assert margin >= plan, (i, margin, plan)
        assert margin == pytest.approx(margins[i], abs=1e-9)
    ((low, margin_line),) = lines["normal:zmp_margin"]
    np.testing.assert_allclose(margin_line.get_ydata(), margins * 1000, atol=1e-9)
    ((_, plan_line),) = lines["normal:zmp_margin_plan"]
    assert set(np.asarray(plan_line.get_ydata(), float)) == {plan * 1000}
    # the steady cycle, drawn bold, is a part of the path: cycles walked 1 to 2
    ((_, cycle_line),) = lines["normal:zmp:cycle"]
    steady = (fr.cycles >= 1) & (fr.cycles <= 2)
    np.testing.assert_allclose(cycle_line.get_xydata(), fr.zmp[steady])
    assert cycle_line.get_linewidth() > zmp_line.get_linewidth()
    # from standing to standing: the feet side by side at both ends, the walk went forward
    assert fr.contact[0].all() and fr.contact[-1].all()
    assert fr.foot_pos[-1, :, 0].mean() - fr.foot_pos[0, :, 0].mean() > 0.05
    assert top.get_aspect() == 1.0
    assert f"least margin {margins.min() * 1000:.1f} mm" in suptitle(fig)


def test_zmp_plot_command_writes_the_png(tmp_path, capsys):
    png = tmp_path / "zmp.png"
    assert main(["plot", "--mood", "tired", "--zmp", "--out", str(png)]) == 0
    assert capsys.readouterr().out.strip() == f"wrote {png}"
    assert png_size(png) == (1100, 800)


def test_a_compare_mood_is_its_robot_gait_drawn_behind(config, tmp_path, monkeypatch):
    drawn = _spy(monkeypatch, "gait_servo_figure")
    assert main(["plot", "--mood", "normal", "--space", "servo", "--compare", "tired",
                 "--out", str(tmp_path / "c.png")]) == 0
    lines = lines_by_gid(drawn[0])
    tired = build_robot_walk(config, [("tired", gait_plot.STEADY_CYCLES)])
    want = gait_plot.robot_servo_cycle(tired, ServoMap(config), rate_hz=RATE)
    for i, s in enumerate(config.servos):
        ((_, line),) = lines[f"tired:robot:servo:{s.joint}"]
        np.testing.assert_allclose(line.get_ydata(), want.deg[:, i])
        assert line.get_alpha() < 1.0


AX12 = "config/examples/bioloid-ax12.yaml"


@pytest.mark.parametrize("argv, key, words", [
    (["--gait", "robot"], "--gait", "--space servo or --zmp"),
    (["--gait", "both"], "--gait", "--space servo or --zmp"),
    (["--keyframes", "--gait", "robot"], "--gait", "keyframes"),
    (["--zmp", "--gait", "paper"], "--zmp", "--gait robot"),
    (["--zmp", "--keyframes"], "--zmp", "without --keyframes"),
    (["--zmp", "--compare", "tired"], "--zmp", "without --compare"),
    (["--space", "servo", "--gait", "both", "--compare", "tired"], "--compare", "--gait both"),
    (["--space", "servo", "--proportions", "human"], "--proportions", "--gait paper"),
    (["--space", "servo", "--gait", "both", "--interp", "smooth"], "--interp", "--gait paper"),
    (["--space", "servo", "--config", AX12], "--gait", "has no body"),
    (["--zmp", "--config", AX12], "--gait", "has no body"),
    (["--space", "servo", "--compare", "nrmal"], "--compare", "unknown mood 'nrmal'"),
])
def test_plot_refusals_are_one_line_exit_2(tmp_path, monkeypatch, capsys, argv, key, words):
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    argv = [str(root / a) if a == AX12 else a for a in argv]
    monkeypatch.chdir(tmp_path)
    assert main(["plot", "--mood", "normal", *argv, "--out", "x.png"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("biped plot: error: "), err
    assert key in err and words in err, err
    assert list(tmp_path.iterdir()) == []


def test_gait_paper_draws_the_paper_servo_figure_as_before(tmp_path, monkeypatch):
    called = []
    real = plot.servo_curves_figure
    monkeypatch.setattr(plot, "servo_curves_figure",
                        lambda *a, **kw: called.append(kw["rate_hz"]) or real(*a, **kw))
    assert main(["plot", "--mood", "normal", "--space", "servo", "--gait", "paper",
                 "--out", str(tmp_path / "p.png")]) == 0
    assert called == [50.0]  # the paper plot's own default rate, unchanged
