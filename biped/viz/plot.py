"""Pictures of a walk, after the paper's figures 6-12 (matplotlib, the optional extra ``plot``).

* :func:`joint_curves_figure` - one panel per driven degree of freedom of the pelvis and
  legs over one cycle in percent, keyframe instants marked and labelled, a comparison mood
  drawn faintly behind (figures 6-10).
* :func:`keyframes_figure` - side views (x forward, z up) of the skeleton at the four
  keyframes of the first half-cycle, ground line and support foot marked, a comparison mood
  in a second row (figures 11 and 12).
* :func:`servo_curves_figure` - what every servo is told over one cycle, a joint's right
  and left servos side by side on one y range, their limits as bands and clamped
  stretches highlighted.

Every title names the proportions, the speed factor and the cycle's period.  Every
function returns the :class:`matplotlib.figure.Figure`; :func:`save_png` writes it
whole or not at all.  Each drawn curve carries a ``gid`` (``"<mood>:<what>"``) so callers
and tests can find it.  matplotlib is imported only inside these functions; without it,
:func:`require_matplotlib` raises :class:`biped.errors.UsageError` saying how to install it.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from biped.synthesis import skeleton
from biped.errors import UsageError
from biped.files.atomic import atomic_open

INSTALL_HINT = ("matplotlib is not installed; plots need the 'plot' extra: "
                "pip install 'biped[plot]' (in a checkout: pip install -e '.[plot]')")

# The paper's four characteristic instants (percent of the cycle) and their mirrors.
KEYFRAMES: tuple[tuple[str, float], ...] = (
    ("extended", 0.0), ("recoil", 12.5), ("passing", 25.0), ("anticipation", 37.5),
)
KEYFRAME_INSTANTS: tuple[tuple[str, float], ...] = KEYFRAMES + tuple(
    (name, pct + 50.0) for name, pct in KEYFRAMES)

# Panels of the joint plot: (dof, title, y label with the clinical sign named).
SIGNS: dict[str, str] = {
    "pelvis.y": "deg (+ right hip up)",
    "pelvis.z": "deg (+ right hip forward)",
    "thigh.x": "deg (+ hip flexion)",
    "shin.x": "deg (+ knee flexion)",
    "heel.x": "deg (+ dorsiflexion)",
    "toe.x": "deg (+ toes up)",
}
_PART_NAMES = {"thigh": "hip", "shin": "knee", "heel": "ankle", "toe": "toes"}
PANEL_DOFS: tuple[str, ...] = ("pelvis.y", "pelvis.z") + tuple(
    f"{side}_{part}.x" for part in ("thigh", "shin", "heel", "toe") for side in ("right", "left"))

MAIN_COLOR = "#1f4e9c"
COMPARE_COLOR = "#9a9a9a"
RIGHT_COLOR = "#c0392b"
LEFT_COLOR = "#2e6fb7"
CLAMP_COLOR = "#e67e22"


def require_matplotlib() -> Any:
    """Import matplotlib with the Agg backend; UsageError (exit 2) with the install hint if absent."""
    try:
        import matplotlib
    except ImportError as err:
        raise UsageError(INSTALL_HINT) from err
    matplotlib.use("Agg")
    return matplotlib


def new_figure(width: float, height: float, layout: str | None = "constrained") -> Any:
    require_matplotlib()
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), dpi=100, layout=layout)


def mood_label(walk: Any) -> str:
    """The name a walk's mood is shown by."""
    mood = walk.mood
    return str(getattr(mood, "name", mood))


def walk_caption(walk: Any, speed: float = 1.0) -> str:
    """What a title says of the walk drawn: its proportions, speed factor and period."""
    return (f"{walk.proportions.name} proportions, speed x{speed:.3g}, "
            f"period {float(walk.period_s):.2f} s")


def dof_label(dof: str) -> str:
    """The y-axis label of a degree of freedom: degrees with its positive direction."""
    obj, axis = dof.split(".")
    part = obj.split("_", 1)[1] if obj.startswith(("right_", "left_")) else obj
    return SIGNS.get(f"{part}.{axis}", "deg")


def _title(dof: str) -> str:
    obj, axis = dof.split(".")
    if obj == "pelvis":
        return {"y": "pelvis y (obliquity)", "z": "pelvis z (rotation)"}.get(axis, dof)
    side, part = obj.split("_", 1)
    return f"{side} {part} {axis} ({_PART_NAMES.get(part, part)})"


def cycle_percent(samples: int = 201) -> np.ndarray:
    """``samples`` instants from 0 % to 100 % of a cycle, both ends included."""
    if samples < 2:
        raise UsageError(f"samples {samples}: need at least 2")
    return np.linspace(0.0, 100.0, samples)


def sample_cycle(walk: Any, percent: np.ndarray) -> Any:
    """The walk's Frames at ``percent`` of its cycle (100 % is the next cycle's start)."""
    return walk.sample(np.asarray(percent, dtype=float) / 100.0 * float(walk.period_s))


def mark_keyframes(ax: Any, *, label: bool, ticks: bool = True) -> None:
    """Keyframe instants as vertical lines, their names on a top axis (``label``), and
    the x range and ticks (``ticks``: once is enough for axes sharing x, which share them)."""
    for name, pct in KEYFRAME_INSTANTS:
        ax.axvline(pct, color="#cccccc", lw=0.8, zorder=0)
    if label:  # names on a top axis; (R)/(L) is the support leg
        top = ax.secondary_xaxis("top")
        top.set_xticks([pct for _, pct in KEYFRAME_INSTANTS],
                       labels=[f"{n} ({'R' if pct < 50 else 'L'})" for n, pct in KEYFRAME_INSTANTS],
                       rotation=40, fontsize=6.5, ha="left", color="#555555")
        top.tick_params(length=2, pad=1)
    if not ticks:
        return
    ax.set_xlim(0.0, 100.0)
    ax.set_xticks(np.arange(0.0, 100.1, 12.5), minor=True)
    ax.set_xticks(np.arange(0.0, 100.1, 25.0))


def joint_curves_figure(walk: Any, compare: Any | None = None, *, samples: int = 201,
                        speed: float = 1.0) -> Any:
    """Joint curves of ``walk`` over one cycle, one panel per pelvis/leg degree of freedom;
    ``speed`` is the factor the walk's cycle was sped up by (said in the title).

    Lines carry ``gid`` ``"<mood>:<dof>"``; the comparison walk's lines are drawn faintly
    behind.  Keyframe values are marked with dots (``gid`` ``"<mood>:<dof>:keyframes"``).
    """
    fig = new_figure(11.0, 13.0)
    percent = cycle_percent(samples)
    frames = sample_cycle(walk, percent)
    name = mood_label(walk)
    other = other_frames = None
    if compare is not None:
        other, other_frames = mood_label(compare), sample_cycle(compare, percent)
    kf_pct = np.array([pct for _, pct in KEYFRAME_INSTANTS])
    kf_frames = sample_cycle(walk, kf_pct)
    axes = fig.subplots(5, 2, sharex=True)
    for k, dof in enumerate(PANEL_DOFS):
        ax = axes.flat[k]
        col = skeleton.DOF_INDEX[dof]
        mark_keyframes(ax, label=k < 2, ticks=k == 0)  # the axes share x
        ax.axhline(0.0, color="#888888", lw=0.6, zorder=0)
        if other_frames is not None:
            ax.plot(percent, other_frames.angles[:, col], color=COMPARE_COLOR, lw=1.6,
                    alpha=0.55, zorder=1, label=other, gid=f"{other}:{dof}")
        ax.plot(percent, frames.angles[:, col], color=MAIN_COLOR, lw=1.8, zorder=3,
                label=name, gid=f"{name}:{dof}")
        ax.plot(kf_pct, kf_frames.angles[:, col], "o", color=MAIN_COLOR, ms=3.5, zorder=4,
                gid=f"{name}:{dof}:keyframes")
        ax.set_title(_title(dof), fontsize=9, loc="left")
        ax.set_ylabel(dof_label(dof), fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("% of cycle (0 = right heel strike)", fontsize=8)
    axes.flat[1].legend(fontsize=8, loc="lower right")
    title = f"{name} walk: joint rotations over one cycle"
    if other:
        title += f" (faint: {other})"
    fig.suptitle(f"{title}\n{walk_caption(walk, speed)}", fontsize=11)
    return fig


def end_points(walk: Any, positions: np.ndarray, rotations: np.ndarray) -> dict[str, np.ndarray]:
    """World positions (N, 3) of the head top, hand points and toe tips, from forward kinematics."""
    from biped.viz.bvh import end_site_offsets, rest_pose

    rest_pos, rest_rot = rest_pose(walk.proportions)
    out = {}
    for obj, offset in end_site_offsets(walk.proportions, rest_pos).items():
        i = skeleton.OBJECTS.index(obj)
        delta = rotations[:, i] @ rest_rot[i].T
        out[obj] = positions[:, i] + delta @ offset
    return out


def stick_chains(walk: Any, frames: Any) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Polylines (name -> (N, P, 3) world points) of the skeleton in ``frames`` and the joint
    positions (N, 21, 3)."""
    from biped.synthesis import kinematics

    pos, rot = kinematics.forward(frames.angles, frames.pelvis_pos, walk.proportions)
    pos, rot = np.asarray(pos), np.asarray(rot)
    ends = end_points(walk, pos, rot)
    at = {o: pos[:, i] for i, o in enumerate(skeleton.OBJECTS)}
    at.update({f"{o}_end": v for o, v in ends.items()})
    fp = np.asarray(frames.foot_points)  # left_heel, left_toe, right_heel, right_toe
    feet = {"left": (fp[:, 0], fp[:, 1]), "right": (fp[:, 2], fp[:, 3])}
    chains: dict[str, np.ndarray] = {
        "spine": np.stack([at[o] for o in ("pelvis", "abdomen", "chest", "neck", "head", "head_end")], 1),
        "hips": np.stack([at["right_thigh"], at["pelvis"], at["left_thigh"]], 1),
    }
    for side in ("left", "right"):
        chains[f"{side}_arm"] = np.stack(
            [at["chest"]] + [at[f"{side}_{p}"] for p in ("clavicle", "upper_arm", "forearm", "hand")]
            + [at[f"{side}_hand_end"]], 1)
        chains[f"{side}_leg"] = np.stack([at[f"{side}_{p}"] for p in ("thigh", "shin", "heel")], 1)
        heel_back, toe_tip = feet[side]
        chains[f"{side}_foot"] = np.stack(
            [at[f"{side}_heel"], heel_back, toe_tip, at[f"{side}_toe"], at[f"{side}_heel"]], 1)
    return chains, pos


def _draw_pose(ax: Any, chains: dict[str, np.ndarray], k: int, contact: np.ndarray,
               foot_points: np.ndarray, gid: str) -> None:
    # side view from the figure's right: the right side is near (drawn on top)
    style = {"left": (LEFT_COLOR, 0.55, 2), "right": (RIGHT_COLOR, 1.0, 4)}
    for name, pts in chains.items():
        if name == "spine":
            pts = pts[:, :-1]  # up to the head joint; the head is drawn as a circle
        side = name.split("_")[0]
        color, alpha, z = style.get(side, ("#333333", 1.0, 3))
        ax.plot(pts[k, :, 0], pts[k, :, 2], "-", color=color, alpha=alpha, lw=2.0, zorder=z,
                solid_capstyle="round", gid=f"{gid}:{name}")
    from matplotlib.patches import Circle

    neck, top = chains["spine"][k, -2], chains["spine"][k, -1]  # head joint, top of the head
    centre = 0.5 * (neck + top)
    ax.add_patch(Circle((centre[0], centre[2]), 0.45 * float(np.linalg.norm(top - neck)),
                        fill=False, color="#333333", lw=2.0, zorder=3))
    for s, side in enumerate(("left", "right")):
        if contact[k, s]:  # the support foot: sole shaded, its lowest point(s) marked
            color = style[side][0]
            foot = chains[f"{side}_foot"][k]
            ax.fill(foot[:, 0], foot[:, 2], color=color, alpha=0.25, zorder=1)
            pts = foot_points[k, 2 * s:2 * s + 2]
            low = pts[pts[:, 2] <= pts[:, 2].min() + 1e-3]
            ax.plot(low[:, 0], low[:, 2], "^", color=color, ms=8, zorder=6,
                    gid=f"{gid}:{side}_support")


def keyframes_figure(walk: Any, compare: Any | None = None, *, speed: float = 1.0) -> Any:
    """Side views of the four first-half keyframes of ``walk`` (and of ``compare`` in a second
    row): x forward, z up, ground line, support foot marked with triangles.  Lines carry
    ``gid`` ``"<mood>:<keyframe>:<chain>"`` with world x and z of the drawn points."""
    walks = [walk] + ([compare] if compare is not None else [])
    fig = new_figure(12.0, 4.2 * len(walks))
    axes = np.atleast_2d(fig.subplots(len(walks), len(KEYFRAMES), sharey=True))
    for row, w in enumerate(walks):
        kf = w.keyframe_poses()
        chains, pos = stick_chains(w, kf)
        contact = np.asarray(kf.contact, dtype=bool)
        feet = np.asarray(kf.foot_points)
        name = mood_label(w)
        top = max(float(np.max(c[:4, :, 2])) for c in chains.values())
        half = 0.42 * top
        for k, (key, pct) in enumerate(KEYFRAMES):
            ax = axes[row, k]
            cx = float(pos[k, 0, 0])
            ax.axhline(0.0, color="#6b4f2a", lw=1.5, zorder=1)
            ax.axhspan(-0.05 * top, 0.0, color="#e8dcc8", zorder=0)
            _draw_pose(ax, chains, k, contact, feet, f"{name}:{key}")
            ax.set_xlim(cx - half, cx + half)
            ax.set_ylim(-0.05 * top, 1.08 * top)
            ax.set_aspect("equal", adjustable="box")
            ax.set_title(f"{name}: {key} ({pct:g} %, frame {4 * k})", fontsize=9)
            ax.set_xlabel("x forward (m)", fontsize=8)
            ax.tick_params(labelsize=7)
        axes[row, 0].set_ylabel("z up (m)", fontsize=8)
    fig.suptitle("keyframes, side view from the right (red: right side, blue: left; "
                 "shaded foot with triangles: support foot, where it touches the ground)\n"
                 + walk_caption(walk, speed), fontsize=10)
    return fig


def servo_cycle(walk: Any, servo_map: Any, *, rate_hz: float) -> tuple[np.ndarray, Any, np.ndarray]:
    """One cycle of servo commands at ``rate_hz``: (percent, Mapped, wanted joint degrees).

    The cycle mapped is the second one, with the first as lead-in, so the slew limiter
    starts from where the previous cycle left the servos, as in a continuous walk.  Both
    calls count in ``servo_map.report``.
    """
    period = float(walk.period_s)
    n = max(int(round(period * rate_hz)), 2)
    t = np.arange(2 * n + 1) / rate_hz
    angles = np.asarray(walk.sample(t).angles)
    lead = servo_map.map(angles[:n], rate_hz=rate_hz)
    mapped = servo_map.map(angles[n:], rate_hz=rate_hz, previous_deg=np.asarray(lead.deg)[-1])
    wanted = np.asarray(servo_map.joint_degrees(angles[n:]))
    return (t[n:] - t[n]) / period * 100.0, mapped, wanted


def servo_panels(servo_map: Any) -> list[tuple[int | None, int | None]]:
    """Rows of the servo plot: every servo once, in config order; a servo following a
    right-side dof shares its row with the one following the same dof on the left (right
    first), the others go two to a row (``None``: an empty place)."""
    servos = servo_map.servos
    by_dof = {s.dof: i for i, s in enumerate(servos) if s.dof is not None}
    rows: list[tuple[int | None, int | None]] = []
    singles: list[int] = []
    placed: set[int] = set()
    for i, s in enumerate(servos):
        if i in placed:
            continue
        mate = None
        if s.dof is not None and s.dof.startswith(("right_", "left_")):
            side, rest = s.dof.split("_", 1)
            mate = by_dof.get(("left_" if side == "right" else "right_") + rest)
        if mate is not None and mate not in placed:
            rows.append((i, mate) if s.dof.startswith("right_") else (mate, i))
            placed |= {i, mate}
        else:
            singles.append(i)
            placed.add(i)
    rows += [(singles[k], singles[k + 1] if k + 1 < len(singles) else None)
             for k in range(0, len(singles), 2)]
    return rows


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, stop) index pairs of the True stretches of a 1-D mask."""
    m = np.concatenate([[False], np.asarray(mask, bool), [False]])
    edges = np.flatnonzero(np.diff(m.astype(np.int8)))
    return list(zip(edges[::2], edges[1::2]))


def servo_row_range(lower: np.ndarray, upper: np.ndarray, wanted: list[np.ndarray],
                    idx: list[int]) -> tuple[float, float]:
    """The y range of one row of servo panels (servos ``idx``): their limits and every
    ``wanted`` curve's extremes, with a margin of 8 % of the limits' span."""
    lo, hi = float(np.min(lower[idx])), float(np.max(upper[idx]))
    span = max(hi - lo, 1.0)
    w_lo = min(float(np.min(w[:, idx])) for w in wanted)
    w_hi = max(float(np.max(w[:, idx])) for w in wanted)
    return min(lo, w_lo) - 0.08 * span, max(hi, w_hi) + 0.08 * span


def draw_servo_limits(ax: Any, y0: float, y1: float, lower: float, upper: float,
                      gid: str) -> None:
    """A servo panel's limits: shaded bands from the panel's edges to each limit."""
    ax.axhspan(y0, lower, color="#f3c6c0", zorder=0, gid=f"{gid}:lower")
    ax.axhspan(upper, y1, color="#f3c6c0", zorder=0, gid=f"{gid}:upper")


def draw_clamped_spans(ax: Any, percent: np.ndarray, clamped: np.ndarray, gid: str) -> None:
    """An orange column over each stretch of samples ``clamped`` (one servo's, (N,))."""
    half = 50.0 / max(len(percent) - 1, 1)  # half a sample, in percent of the cycle
    for a, b in _runs(clamped):
        ax.axvspan(percent[a] - half, percent[b - 1] + half, color=CLAMP_COLOR, alpha=0.25,
                   lw=0, zorder=0.5, gid=f"{gid}:clamped_span")


def servo_curves_figure(walk: Any, servo_map: Any, *, rate_hz: float = 50.0,
                        compare: Any | None = None, speed: float = 1.0) -> Any:
    """What every servo of ``servo_map`` is told over one cycle of ``walk``, one panel per
    servo (rows from :func:`servo_panels`; a row's two panels share one y range): the
    commanded angle (``gid`` ``"<mood>:servo:<joint>"``), the wanted angle before clamping
    and slew limiting (``...:wanted``), the servo's limits as shaded bands outside the
    allowed range, clamped stretches drawn thick over an orange column (``...:clamped``,
    ``...:clamped_span``) and counted in the panel's title.  A ``compare`` walk's commands
    are drawn faintly behind (``"<other>:servo:<joint>"``)."""
    percent, mapped, wanted = servo_cycle(walk, servo_map, rate_hz=rate_hz)
    other = other_pct = other_deg = None
    if compare is not None:
        other = mood_label(compare)
        other_pct, other_mapped, _ = servo_cycle(compare, servo_map, rate_hz=rate_hz)
        other_deg = np.asarray(other_mapped.deg)
    deg = np.asarray(mapped.deg)
    clamped = np.asarray(mapped.clamped, bool)
    slewed = np.asarray(mapped.slewed, bool)
    rows = servo_panels(servo_map)
    height = 1.9 * len(rows) + 2.2
    # a fixed layout: the constrained one doubles the drawing time of twenty panels
    fig = new_figure(11.0, height, layout=None)
    fig.subplots_adjust(left=0.06, right=0.985, bottom=0.5 / height, top=1 - 1.7 / height,
                        wspace=0.16, hspace=0.45)
    axes = fig.subplots(len(rows), 2, sharex=True, squeeze=False)
    name = mood_label(walk)
    lower = np.asarray(servo_map.skeleton_lower_deg, float)  # what map() clamps to
    upper = np.asarray(servo_map.skeleton_upper_deg, float)

    for r, row in enumerate(rows):
        y0, y1 = servo_row_range(lower, upper, [wanted], [i for i in row if i is not None])
        for c, s in enumerate(row):
            ax = axes[r, c]
            if s is None:
                ax.set_visible(False)
                continue
            spec = servo_map.servos[s]
            gid = f"{name}:servo:{spec.joint}"
            mark_keyframes(ax, label=r == 0, ticks=r == 0 and c == 0)  # the axes share x
            draw_servo_limits(ax, y0, y1, lower[s], upper[s], gid)
            if other_deg is not None:
                ax.plot(other_pct, other_deg[:, s], color=COMPARE_COLOR, lw=1.6, alpha=0.5,
                        zorder=1, gid=f"{other}:servo:{spec.joint}", label=other)
            ax.plot(percent, wanted[:, s], "--", color=COMPARE_COLOR, lw=1.0, zorder=2,
                    gid=f"{gid}:wanted")
            ax.plot(percent, deg[:, s], color=MAIN_COLOR, lw=1.6, zorder=3, gid=gid, label=name)
            draw_clamped_spans(ax, percent, clamped[:, s], gid)
            for a, b in _runs(clamped[:, s]):
                ax.plot(percent[a:b], deg[a:b, s], "o-", color=CLAMP_COLOR, lw=4.0, ms=3.0,
                        alpha=0.9, zorder=4, solid_capstyle="round", gid=f"{gid}:clamped")
            for a, b in _runs(slewed[:, s]):
                ax.plot(percent[a:b], deg[a:b, s], "s", color="#8e44ad", ms=3.0, zorder=5,
                        gid=f"{gid}:slewed")
            ax.set_ylim(y0, y1)
            follows = (f" <- {spec.dof}" + (" (sign -1)" if spec.sign < 0 else "")
                       if spec.dof else " (holds its offset)")
            ax.set_title(f"id {spec.id} {spec.joint}{follows}", fontsize=9, loc="left")
            n_clamped = int(clamped[:, s].sum())
            if n_clamped:
                ax.set_title(f"clamped: {n_clamped} samples", fontsize=9, loc="right",
                             color=CLAMP_COLOR, fontweight="bold")
            ax.set_ylabel("servo deg", fontsize=8)
            ax.tick_params(labelsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("% of cycle (0 = right heel strike)", fontsize=8)
    if other is not None:
        axes[0, 0].legend(fontsize=7, loc="lower right")
    joints = [spec.joint for i, spec in enumerate(servo_map.servos) if clamped[:, i].any()]
    fig.suptitle(f"{name} walk as servo commands at {rate_hz:g} Hz, {walk_caption(walk, speed)}\n"
                 f"shaded: beyond limits; orange: clamped, {int(clamped.sum())} samples"
                 + (f" ({', '.join(joints)})" if joints else "")
                 + "; purple: speed-limited; dashed: wanted", fontsize=10,
                 y=1 - 0.1 / height, va="top")
    return fig


def save_png(fig: Any, path: str | os.PathLike[str], *, dpi: int = 100) -> Path:
    """Write ``fig`` as PNG to ``path``, whole or not at all."""
    with atomic_open(path, "wb") as out:
        fig.savefig(out, format="png", dpi=dpi)
    return Path(path)


__all__: Sequence[str] = (
    "INSTALL_HINT", "KEYFRAMES", "KEYFRAME_INSTANTS", "PANEL_DOFS", "require_matplotlib",
    "joint_curves_figure", "keyframes_figure", "servo_curves_figure", "servo_cycle",
    "servo_panels", "walk_caption", "stick_chains", "end_points", "sample_cycle", "cycle_percent",
    "dof_label", "mood_label", "save_png", "new_figure", "mark_keyframes",
)
