"""Pictures of the robot gait (matplotlib, the optional extra ``plot``).

* :func:`robot_servo_cycle` - one steady cycle of the servo commands ``biped play`` sends
  (the walk mapped from its first frame, as the player maps it), in percent of the cycle
  from the right foot's strike, like the paper walk's :func:`biped.viz.plot.servo_cycle`.
* :func:`gait_servo_figure` - those commands, one panel per servo (the rows of
  :func:`biped.viz.plot.servo_panels`), the paper's walk drawn over them when asked
  (``biped plot --space servo --gait both``), each curve labelled in a legend.
* :func:`zmp_figure` - the walk seen from above: every support polygon (one sole, or the
  hull of both), the multi-body zero-moment point's path over the whole walk (from
  standing to standing, the steady cycle drawn bold), the planned ZMP and the COM; below
  it the ZMP's margin inside the support polygon over time, with the margin the plan
  keeps.

Each drawn curve and polygon carries a ``gid`` (``"<mood>:<what>"``) so callers and tests
can find it; matplotlib is imported only inside these functions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from biped.viz.plot import (CLAMP_COLOR, COMPARE_COLOR, MAIN_COLOR, mark_keyframes,
                            new_figure, draw_clamped_spans, draw_servo_limits,
                            servo_panels, servo_row_range)

__all__ = ["ServoCycle", "robot_servo_cycle", "paper_servo_cycle", "gait_servo_figure",
           "zmp_figure", "STEADY_CYCLES", "ZMP_RATE_HZ"]

#: a robot walk drawn over a steady cycle has this many: the start, one steady cycle, the
#: stop (the start is the first cycle walked, the steady one the second)
STEADY_CYCLES = 3
#: frames per second of the top view and the margin plot
ZMP_RATE_HZ = 200.0

PAPER_COLOR = "#d35400"
DOUBLE_COLOR = "#7f8c8d"


@dataclass(frozen=True)
class ServoCycle:
    """One cycle of servo commands as drawn: ``percent`` of the cycle (0 = right foot
    strike), ``deg`` (N, S) the commands after clamping and slew limiting, ``wanted``
    (N, S) before them, ``clamped`` / ``slewed`` (N, S), and what the legend calls it."""

    mood: str
    label: str
    gait: str  # "robot" or "paper": the gid's middle
    percent: np.ndarray
    deg: np.ndarray
    wanted: np.ndarray
    clamped: np.ndarray
    slewed: np.ndarray
    period_s: float


def robot_servo_cycle(walk: Any, servo_map: Any, *, rate_hz: float) -> ServoCycle:
    """The second cycle walked (the steady one) of a robot walk (a
    :class:`~biped.play.robot_walk.RobotWalk` of at least :data:`STEADY_CYCLES` cycles) at
    ``rate_hz``: the frames k / rate the player sends, mapped from the walk's first frame
    as the player maps them, those with 1 <= cycles walked <= 2 kept."""
    track = walk.track
    end = float(track.duration_s)
    t = np.arange(int(np.floor(end * rate_hz)) + 1) / rate_hz
    fr = track.sample(t)
    want = fr.command_deg[:, walk.columns]
    mapped = servo_map.map_joints(want, rate_hz=rate_hz)
    keep = (fr.cycles >= 1.0 - 1e-9) & (fr.cycles <= 2.0 + 1e-9) & (fr.entry == 0)
    if not keep.any() or fr.cycles[-1] < 2.0 + 1e-9:
        raise ValueError(f"the walk has no steady cycle; plan it with {STEADY_CYCLES} cycles")
    return ServoCycle(mood=walk.labels[0], label=f"{walk.labels[0]} (robot gait)", gait="robot",
                      percent=(fr.cycles[keep] - 1.0) * 100.0,
                      deg=np.asarray(mapped.deg)[keep], wanted=want[keep],
                      clamped=np.asarray(mapped.clamped, bool)[keep],
                      slewed=np.asarray(mapped.slewed, bool)[keep], period_s=walk.period_s)


def paper_servo_cycle(walk: Any, servo_map: Any, *, rate_hz: float) -> ServoCycle:
    """The paper's walk's cycle as :func:`biped.viz.plot.servo_cycle` draws it."""
    from biped.viz.plot import mood_label, servo_cycle

    percent, mapped, wanted = servo_cycle(walk, servo_map, rate_hz=rate_hz)
    return ServoCycle(mood=mood_label(walk), label=f"{mood_label(walk)} (paper's walk)",
                      gait="paper",
                      percent=percent, deg=np.asarray(mapped.deg), wanted=wanted,
                      clamped=np.asarray(mapped.clamped, bool),
                      slewed=np.asarray(mapped.slewed, bool), period_s=float(walk.period_s))


def gait_servo_figure(robot: ServoCycle, servo_map: Any, *, rate_hz: float, caption: str,
                      paper: ServoCycle | None = None,
                      compare: ServoCycle | None = None) -> Any:
    """The robot gait's commands over its steady cycle, one panel per servo: the command
    (``gid`` ``"<mood>:robot:servo:<joint>"``), the wanted angle dashed (``...:wanted``),
    the limits as shaded bands, clamped stretches over an orange column; ``paper`` (the
    paper's walk, ``"<mood>:paper:servo:<joint>"``) drawn over it in orange, ``compare``
    (another mood's robot gait) faintly behind; a legend names each curve."""
    rows = servo_panels(servo_map)
    height = 1.9 * len(rows) + 2.4
    fig = new_figure(11.0, height, layout=None)
    fig.subplots_adjust(left=0.06, right=0.985, bottom=0.5 / height, top=1 - 1.3 / height,
                        wspace=0.16, hspace=0.45)
    axes = fig.subplots(len(rows), 2, sharex=True, squeeze=False)
    lower = np.asarray(servo_map.lower_deg, float)
    upper = np.asarray(servo_map.upper_deg, float)
    wanted = [c.wanted for c in (robot, paper, compare) if c is not None]
    mood = robot.mood

    for r, row in enumerate(rows):
        y0, y1 = servo_row_range(lower, upper, wanted, [i for i in row if i is not None])
        for c, s in enumerate(row):
            ax = axes[r, c]
            if s is None:
                ax.set_visible(False)
                continue
            joint = servo_map.servos[s].joint
            gid = f"{mood}:robot:servo:{joint}"
            mark_keyframes(ax, label=False, ticks=r == 0 and c == 0)
            draw_servo_limits(ax, y0, y1, lower[s], upper[s], gid)
            if compare is not None:
                ax.plot(compare.percent, compare.deg[:, s], color=COMPARE_COLOR, lw=1.6,
                        alpha=0.5, zorder=1, label=compare.label,
                        gid=f"{compare.mood}:robot:servo:{joint}")
            ax.plot(robot.percent, robot.wanted[:, s], "--", color=COMPARE_COLOR, lw=1.0,
                    zorder=2, gid=f"{gid}:wanted")
            ax.plot(robot.percent, robot.deg[:, s], color=MAIN_COLOR, lw=1.6, zorder=3,
                    gid=gid, label=robot.label)
            if paper is not None:
                ax.plot(paper.percent, paper.deg[:, s], color=PAPER_COLOR, lw=1.3, zorder=3.5,
                        gid=f"{mood}:paper:servo:{joint}", label=paper.label)
            draw_clamped_spans(ax, robot.percent, robot.clamped[:, s], gid)
            ax.set_ylim(y0, y1)
            ax.set_title(f"id {servo_map.servos[s].id} {joint}", fontsize=9, loc="left")
            n_clamped = int(robot.clamped[:, s].sum())
            if n_clamped:
                ax.set_title(f"clamped: {n_clamped} frames", fontsize=9, loc="right",
                             color=CLAMP_COLOR, fontweight="bold")
            ax.set_ylabel("servo deg", fontsize=8)
            ax.tick_params(labelsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("% of cycle (0 = right foot strike)", fontsize=8)
    axes[0, 0].legend(fontsize=7, loc="lower right")
    over = (f"\norange: the paper's walk of the same mood, {paper.period_s:.2f} s cycle, "
            f"mapped at the same rate" if paper is not None else "")
    fig.suptitle(f"{mood} robot gait: the servo commands `biped play` sends over its steady "
                 f"cycle, at {rate_hz:g} Hz\n{caption}, period {robot.period_s:.2f} s{over}\n"
                 "shaded: beyond limits; orange column: clamped; dashed: wanted",
                 fontsize=10, y=1 - 0.1 / height, va="top")
    return fig


def _unique_supports(frames: Any) -> list[tuple[np.ndarray, bool, np.ndarray]]:
    """(polygon, on both feet, the frame indexes it supports) of each distinct support
    polygon, in the order met."""
    found: dict[bytes, int] = {}
    out: list[tuple[np.ndarray, bool, list[int]]] = []
    for i, poly in enumerate(frames.support):
        key = np.round(poly, 9).tobytes()
        if key not in found:
            found[key] = len(out)
            out.append((poly, bool(frames.contact[i].all()), []))
        out[found[key]][2].append(i)
    return [(p, both, np.asarray(idx)) for p, both, idx in out]


def zmp_figure(walk: Any, *, rate_hz: float = ZMP_RATE_HZ, caption: str = "") -> Any:
    """The robot walk ``walk`` (:class:`~biped.play.robot_walk.RobotWalk`, one mood) from
    above and its ZMP margin over time.  Top view (x forward, y left, metres, equal scale):
    each distinct support polygon (``"<mood>:support:<k>"``, one sole solid, both feet's
    hull ``"<mood>:support2:<k>"`` dashed), the multi-body ZMP over the whole walk
    (``"<mood>:zmp"``) and over the steady cycle (``"<mood>:zmp:cycle"``, bold), the
    planned ZMP (``"<mood>:zmp_plan"``) and the COM (``"<mood>:com"``).  Below: the ZMP's
    distance inside its support polygon (``"<mood>:zmp_margin"``, mm) and the margin the
    plan keeps (``"<mood>:zmp_margin_plan"``)."""
    from matplotlib.patches import Polygon

    track = walk.track
    mood = walk.labels[0]
    t = np.arange(int(np.floor(float(track.duration_s) * rate_hz)) + 1) / rate_hz
    fr = track.sample(t)
    margin = fr.zmp_margin_m
    plan_margin = float(track.entries[0].params.zmp_margin_m)
    steady = (fr.cycles >= 1.0) & (fr.cycles <= 2.0)

    fig = new_figure(11.0, 8.0)
    top, low = fig.subplots(2, 1, height_ratios=[2.2, 1.0])
    for k, (poly, both, _) in enumerate(_unique_supports(fr)):
        if both:
            patch = Polygon(poly, closed=True, fill=True, facecolor=DOUBLE_COLOR, alpha=0.08,
                            edgecolor=DOUBLE_COLOR, ls="--", lw=0.9, gid=f"{mood}:support2:{k}")
        else:
            patch = Polygon(poly, closed=True, fill=True, facecolor="#f5d6a0", alpha=0.5,
                            edgecolor="#a0522d", lw=1.0, gid=f"{mood}:support:{k}")
        top.add_patch(patch)
    top.plot(fr.com[:, 0], fr.com[:, 1], ":", color="#555555", lw=1.0, gid=f"{mood}:com",
             label="centre of mass (ground projection)")
    top.plot(fr.zmp_plan[:, 0], fr.zmp_plan[:, 1], "--", color=COMPARE_COLOR, lw=1.0,
             gid=f"{mood}:zmp_plan", label="planned ZMP")
    top.plot(fr.zmp[:, 0], fr.zmp[:, 1], color=MAIN_COLOR, lw=1.0, alpha=0.6,
             gid=f"{mood}:zmp", label="ZMP (multi-body), standing to standing")
    top.plot(fr.zmp[steady, 0], fr.zmp[steady, 1], color=MAIN_COLOR, lw=2.4,
             gid=f"{mood}:zmp:cycle", label="ZMP over the steady cycle")
    top.set_aspect("equal", adjustable="datalim")
    top.autoscale_view()
    top.set_xlabel("x forward (m)", fontsize=9)
    top.set_ylabel("y left (m)", fontsize=9)
    top.set_title("from above: soles in support (tan: one foot; dashed: both feet's hull)",
                  fontsize=9, loc="left")
    top.legend(fontsize=7, loc="upper left")
    top.tick_params(labelsize=8)

    low.plot(t, margin * 1000.0, color=MAIN_COLOR, lw=1.4, gid=f"{mood}:zmp_margin",
             label="ZMP inside its support polygon")
    low.axhline(plan_margin * 1000.0, color=CLAMP_COLOR, ls="--", lw=1.0,
                gid=f"{mood}:zmp_margin_plan", label="the margin the plan keeps")
    low.axhline(0.0, color="#c0392b", lw=0.8)
    if steady.any():
        low.axvspan(t[steady][0], t[steady][-1], color="#dfe8f5", zorder=0,
                    gid=f"{mood}:steady_cycle")
    low.set_xlim(0.0, t[-1])
    low.set_ylim(min(0.0, float(margin.min()) * 1000.0) - 2.0,
                 float(margin.max()) * 1000.0 + 2.0)
    low.set_xlabel("time (s): start, the steady cycle (shaded), stop", fontsize=9)
    low.set_ylabel("margin (mm)", fontsize=9)
    low.legend(fontsize=7, loc="lower right")
    low.tick_params(labelsize=8)
    i = int(np.argmin(margin))
    fig.suptitle(f"{mood} robot gait: the zero-moment point and the support polygons"
                 + (f", {caption}" if caption else "")
                 + f"\nleast margin {margin[i] * 1000:.1f} mm at {t[i]:.2f} s (plan keeps "
                 f"{plan_margin * 1000:.1f} mm); {len(t)} frames at {rate_hz:g} Hz",
                 fontsize=10)
    return fig
