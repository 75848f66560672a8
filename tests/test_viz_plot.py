"""Plots: the data drawn on each axis are the mood's own curves, poses and servo commands,
and the PNG written is a valid image of a sensible size."""

from __future__ import annotations

import numpy as np
import pytest
from figure_reading import lines_by_gid, png_size, suptitle

pytest.importorskip("matplotlib", reason="the plot tests need the 'plot' extra: "
                                         "pip install -e '.[plot]'")

from biped.synthesis import skeleton  # noqa: E402
from biped.synthesis.mood import list_moods  # noqa: E402
from biped.viz import plot  # noqa: E402
from biped.synthesis.walk import build_walk  # noqa: E402


def other_mood() -> str:
    names = [n for n, _ in list_moods() if n != "normal"]
    return "tired" if "tired" in names else names[0]


@pytest.fixture(scope="module")
def walk():
    return build_walk("normal")


@pytest.fixture(scope="module")
def other():
    return build_walk(other_mood())


def test_joint_panels_hold_the_moods_curves(walk, other):
    fig = plot.joint_curves_figure(walk, other)
    lines = lines_by_gid(fig)
    name, oname = plot.mood_label(walk), plot.mood_label(other)
    assert len(plot.PANEL_DOFS) == 10
    for dof in plot.PANEL_DOFS:
        ((ax, line),) = lines[f"{name}:{dof}"]
        x = np.asarray(line.get_xdata(), float)
        assert x[0] == 0.0 and x[-1] == 100.0 and np.all(np.diff(x) > 0)
        want = np.asarray(walk.sample(x / 100.0 * walk.period_s).angles)[:, skeleton.DOF_INDEX[dof]]
        np.testing.assert_allclose(line.get_ydata(), want, atol=1e-9)
        ((oax, oline),) = lines[f"{oname}:{dof}"]
        assert oax is ax
        owant = np.asarray(other.sample(x / 100.0 * other.period_s).angles)[:, skeleton.DOF_INDEX[dof]]
        np.testing.assert_allclose(oline.get_ydata(), owant, atol=1e-9)
        assert oline.get_alpha() < 1.0 and oline.get_zorder() < line.get_zorder()  # faint, behind
        assert "deg (+ " in ax.get_ylabel()
        # keyframe instants are marked on every panel
        vlines = {round(float(l.get_xdata()[0]), 3) for l in ax.get_lines()
                  if not l.get_gid() and len(l.get_xdata()) == 2 and l.get_xdata()[0] == l.get_xdata()[1]}
        assert vlines == {0.0, 12.5, 25.0, 37.5, 50.0, 62.5, 75.0, 87.5}
    # the two moods differ somewhere, so the comparison shows something
    assert any(not np.allclose(lines[f"{name}:{d}"][0][1].get_ydata(), lines[f"{oname}:{d}"][0][1].get_ydata())
               for d in plot.PANEL_DOFS)
    assert "hip flexion" in lines[f"{name}:right_thigh.x"][0][0].get_ylabel()
    assert "knee flexion" in lines[f"{name}:left_shin.x"][0][0].get_ylabel()
    assert "dorsiflexion" in lines[f"{name}:right_heel.x"][0][0].get_ylabel()


def test_keyframe_instants_are_labelled(walk):
    fig = plot.joint_curves_figure(walk)
    axes = [a for ax in fig.axes for a in (ax, *ax.child_axes)]  # the names sit on a top axis
    labels = [t.get_text() for ax in axes for t in ax.get_xticklabels()]
    for key in ("extended", "recoil", "passing", "anticipation"):
        assert sum(key in t for t in labels) >= 2, key  # both halves of the cycle


def test_keyframe_dots_are_the_keyframe_values(walk):
    fig = plot.joint_curves_figure(walk)
    lines = lines_by_gid(fig)
    name = plot.mood_label(walk)
    kf = walk.keyframe_poses()
    for dof in plot.PANEL_DOFS:
        ((_, dots),) = lines[f"{name}:{dof}:keyframes"]
        np.testing.assert_allclose(dots.get_xdata(), np.arange(8) * 12.5)
        np.testing.assert_allclose(dots.get_ydata(), np.asarray(kf.angles)[:, skeleton.DOF_INDEX[dof]],
                                   atol=1e-6)


def test_png_is_valid_and_sensibly_sized(walk, other, tmp_path):
    out = tmp_path / "curves.png"
    plot.save_png(plot.joint_curves_figure(walk, other), out)
    w, h = png_size(out)
    assert 600 <= w <= 4000 and 600 <= h <= 4000
    assert out.stat().st_size > 20_000  # ten panels of curves, not an empty canvas
    assert sorted(p.name for p in tmp_path.iterdir()) == ["curves.png"]  # no temp left


def test_keyframe_figure_draws_the_forward_kinematics(walk, other, tmp_path):
    from biped.synthesis import kinematics

    fig = plot.keyframes_figure(walk, other)
    lines = lines_by_gid(fig)
    for w in (walk, other):
        name = plot.mood_label(w)
        kf = w.keyframe_poses()
        pos, _ = kinematics.forward(kf.angles, kf.pelvis_pos, w.proportions)
        pos = np.asarray(pos)
        contact = np.asarray(kf.contact, bool)
        feet = np.asarray(kf.foot_points)
        for k, (key, _) in enumerate(plot.KEYFRAMES):
            for side in ("left", "right"):
                ((ax, leg),) = lines[f"{name}:{key}:{side}_leg"]
                idx = [skeleton.OBJECTS.index(f"{side}_{p}") for p in ("thigh", "shin", "heel")]
                np.testing.assert_allclose(leg.get_xdata(), pos[k, idx, 0], atol=1e-9)  # x forward
                np.testing.assert_allclose(leg.get_ydata(), pos[k, idx, 2], atol=1e-9)  # z up
                ((_, foot),) = lines[f"{name}:{key}:{side}_foot"]
                s = 0 if side == "left" else 1
                np.testing.assert_allclose(foot.get_xdata()[1:3], feet[k, 2 * s:2 * s + 2, 0], atol=1e-9)
                np.testing.assert_allclose(foot.get_ydata()[1:3], feet[k, 2 * s:2 * s + 2, 2], atol=1e-9)
                marked = f"{name}:{key}:{side}_support" in lines
                assert marked == bool(contact[k, s]), (name, key, side)
            ((ax, spine),) = lines[f"{name}:{key}:spine"]
            ground = [l for l in ax.get_lines() if not l.get_gid() and np.all(np.asarray(l.get_ydata()) == 0)]
            assert ground, "ground line at z = 0"
            xlo, xhi = ax.get_xlim()
            assert xlo < pos[k, 0, 0] < xhi
    # at the extended position both feet are on the ground (the paper's rule)
    name = plot.mood_label(walk)
    assert f"{name}:extended:left_support" in lines and f"{name}:extended:right_support" in lines
    out = tmp_path / "kf.png"
    plot.save_png(fig, out)
    w, h = png_size(out)
    assert w > h > 300


def test_servo_figure_draws_every_servo_its_limits_and_clamps(walk, tmp_path):
    from biped.servo.config import load_config
    from biped.servo.mapping import ServoMap

    config = load_config()
    # narrow the knees and the elbows so that legs and arms must both be clamped
    limits = dict(skeleton.JOINT_LIMITS)
    limits["right_shin.x"] = limits["left_shin.x"] = (0.0, 20.0)
    limits["right_forearm.x"] = limits["left_forearm.x"] = (0.0, 16.0)
    smap = ServoMap(config, limits)
    rate = 50.0
    fig = plot.servo_curves_figure(walk, smap, rate_hz=rate, speed=0.5)
    lines = lines_by_gid(fig)
    name = plot.mood_label(walk)
    percent, mapped, wanted = plot.servo_cycle(walk, smap, rate_hz=rate)
    deg = np.asarray(mapped.deg)
    clamped_all = np.asarray(mapped.clamped)
    rows = plot.servo_panels(smap)
    drawn = [i for row in rows for i in row if i is not None]
    assert sorted(drawn) == list(range(len(smap.servos)))  # every servo, once
    axes_of = {}
    for i in drawn:
        spec = smap.servos[i]
        ((ax, line),) = lines[f"{name}:servo:{spec.joint}"]
        axes_of[i] = ax
        np.testing.assert_allclose(line.get_xdata(), percent)
        np.testing.assert_allclose(line.get_ydata(), deg[:, i])
        assert np.all(deg[:, i] >= smap.skeleton_lower_deg[i] - 1e-9) and np.all(deg[:, i] <= smap.skeleton_upper_deg[i] + 1e-9)
        bands = [p for p in ax.patches if (p.get_gid() or "") in
                 (f"{name}:servo:{spec.joint}:lower", f"{name}:servo:{spec.joint}:upper")]
        edges = sorted(round(v, 6) for p in bands for v in (p.get_y(), p.get_y() + p.get_height()))
        assert round(float(smap.skeleton_lower_deg[i]), 6) in edges and round(float(smap.skeleton_upper_deg[i]), 6) in edges
        highlighted = lines.get(f"{name}:servo:{spec.joint}:clamped", [])
        clamped = clamped_all[:, i]
        assert bool(highlighted) == bool(clamped.any()), spec.joint
        assert sum(len(l.get_xdata()) for _, l in highlighted) == int(clamped.sum())
        # a clamped stretch also stands out as an orange column over the whole panel,
        # covering each clamped sample, and the panel's title counts them
        columns = [p for p in ax.patches if p.get_gid() == f"{name}:servo:{spec.joint}:clamped_span"]
        assert len(columns) == len(highlighted)
        for (_, seg), col in zip(highlighted, columns):
            x0, x1 = col.get_x(), col.get_x() + col.get_width()
            assert x0 < min(seg.get_xdata()) and max(seg.get_xdata()) < x1
        assert (ax.get_title(loc="right") == f"clamped: {int(clamped.sum())} samples") == bool(clamped.any())
    # a joint's right and left servos sit in one row and share its y range
    for right, left in rows:
        if right is None or left is None:
            continue
        a, b = smap.servos[right].dof, smap.servos[left].dof
        if a and b and a.startswith("right_"):
            assert b == "left_" + a[len("right_"):]
        assert axes_of[right].get_ylim() == axes_of[left].get_ylim()
    by_dof = {smap.servos[i].dof: i for i in drawn}
    for dof in ("right_shin.x", "left_shin.x", "right_forearm.x", "left_forearm.x"):
        assert clamped_all[:, by_dof[dof]].any(), dof  # arms are drawn, so their clamps show
    title = suptitle(fig)
    assert f"clamped, {int(clamped_all.sum())} samples" in title
    assert "r_el" in title and "r_knee" in title
    assert plot.walk_caption(walk, 0.5) in title
    assert plot.walk_caption(walk, 0.5) == (f"{walk.proportions.name} proportions, speed x0.5, "
                                           f"period {walk.period_s:.2f} s")
    out = tmp_path / "servo.png"
    plot.save_png(fig, out)
    png_size(out)


def test_servo_panels_pair_by_dof_and_place_the_rest_two_to_a_row():
    from types import SimpleNamespace as NS

    servos = [NS(dof="head.z"), NS(dof="left_thigh.x"), NS(dof=None), NS(dof="right_thigh.x"),
              NS(dof="right_heel.y")]
    assert plot.servo_panels(NS(servos=servos)) == [(3, 1), (0, 2), (4, None)]


def test_every_title_names_proportions_speed_and_period(walk, other):
    for fig in (plot.joint_curves_figure(walk, speed=2.0), plot.keyframes_figure(walk, speed=2.0)):
        assert plot.walk_caption(walk, 2.0) in suptitle(fig)
