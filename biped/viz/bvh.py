"""Write a walk as a Biovision Hierarchy (BVH) file, for Blender and other animation tools.

The file holds the paper's 21-object hierarchy.  Every ``OFFSET`` is the object's joint
position relative to its parent's joint in the rest pose (standing straight, arms hanging,
feet flat), from :func:`biped.synthesis.kinematics.rest_offsets`; BVH has no rest rotations, so every
joint's frame in the rest pose is the file's axes.  The root (pelvis) has six channels
``Xposition Yposition Zposition Zrotation Xrotation Yrotation`` and an ``OFFSET`` of 0 0 0,
so its position channels are the pelvis joint's world position whichever way a reader
combines ``OFFSET`` and channels; every other joint has ``Zrotation Xrotation Yrotation``
(knees and elbows too: their Z and Y stay 0).  ``End Site`` blocks mark the top of the head,
the hand points and the toe tips.  Units: metres and degrees.

Axes: BVH is Y up.  The project's world (x forward, y left, z up) maps to the file as
``X = -y`` (the figure's right), ``Y = z`` (up), ``Z = -x`` (the figure walks towards -Z),
which is what Blender's importer assumes by default (Forward -Z, Up Y): imported with the
defaults, the figure stands upright on Blender's ground and walks along Blender's +Y.

Rotation channels ``Zrotation Xrotation Yrotation`` mean the joint's transform to its parent
is ``T(offset) · Rz · Rx · Ry`` (the rightmost turns a vector first), the usual reading of
BVH and the one Blender's importer uses.
"""

from __future__ import annotations

import io
import os
import shutil
import sys
import tempfile
from dataclasses import dataclass
from typing import IO, Any, Iterable, Sequence

import numpy as np

from biped.synthesis import skeleton
from biped.files.atomic import atomic_open
from biped.files.progress import CHUNK_ROWS, Progress
from biped.files.space import mean_line_length
from biped.validate import positive

# Project world (x forward, y left, z up) -> BVH (X right, Y up, Z backward).
WORLD_TO_BVH: np.ndarray = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]])

ROOT_CHANNELS = ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")
JOINT_CHANNELS = ("Zrotation", "Xrotation", "Yrotation")

_DECIMALS = 6


@dataclass(frozen=True)
class BvhSkeleton:
    """The hierarchy part of a BVH file, in BVH axes (metres).

    ``order`` lists object indices (into :data:`biped.synthesis.skeleton.OBJECTS`) in the order the
    joints appear in the file, which is also the order of their channels in each frame.
    """

    order: tuple[int, ...]
    offsets: np.ndarray  # (21, 3) in OBJECTS order, parent joint -> joint, BVH axes
    end_sites: dict[int, np.ndarray]  # object index -> End Site offset, BVH axes

    @property
    def channel_count(self) -> int:
        return len(ROOT_CHANNELS) + len(JOINT_CHANNELS) * (len(self.order) - 1)


def _children() -> dict[str, list[str]]:
    kids: dict[str, list[str]] = {o: [] for o in skeleton.OBJECTS}
    for obj in skeleton.OBJECTS:
        parent = skeleton.PARENT[obj]
        if parent is not None:
            kids[parent].append(obj)
    return kids


def _file_order() -> tuple[int, ...]:
    """Depth-first, children in OBJECTS order (the order they are written)."""
    kids = _children()
    index = {o: i for i, o in enumerate(skeleton.OBJECTS)}
    out: list[int] = []

    def visit(obj: str) -> None:
        out.append(index[obj])
        for child in kids[obj]:
            visit(child)

    visit(skeleton.OBJECTS[0])
    return tuple(out)


def rest_pose(proportions: Any) -> tuple[np.ndarray, np.ndarray]:
    """Rest-pose joint positions (21, 3) and orientations (21, 3, 3), project world axes."""
    from biped.synthesis import kinematics

    n = len(skeleton.DOFS)
    offsets = np.asarray(kinematics.rest_offsets(proportions), dtype=float)
    pos, rot = kinematics.forward(np.zeros((1, n)), offsets[:1].copy(), proportions)
    return np.asarray(pos[0], dtype=float), np.asarray(rot[0], dtype=float)


def end_site_offsets(proportions: Any, rest_pos: np.ndarray) -> dict[str, np.ndarray]:
    """End Site offsets in world axes, rest pose: head top, hand points, toe tips on the sole."""
    sites = {"head": np.array([0.0, 0.0, float(proportions.head)])}
    for side in ("right", "left"):
        # arms hang straight down in the rest pose: the hand point is `hand` below the wrist
        sites[f"{side}_hand"] = np.array([0.0, 0.0, -float(proportions.hand)])
        # the toe tip is `toe` ahead of the ball joint and on the sole (z = 0)
        toe_joint = rest_pos[skeleton.OBJECTS.index(f"{side}_toe")]
        sites[f"{side}_toe"] = np.array([float(proportions.toe), 0.0, -toe_joint[2]])
    return sites


def bvh_skeleton(proportions: Any) -> BvhSkeleton:
    """The BVH hierarchy for ``proportions`` (a :class:`biped.synthesis.proportions.Proportions`)."""
    from biped.synthesis import kinematics

    offsets = np.asarray(kinematics.rest_offsets(proportions), dtype=float).copy()
    offsets[0] = 0.0  # root: position channels carry the whole pelvis position
    rest_pos, _ = rest_pose(proportions)
    ends = {
        skeleton.OBJECTS.index(o): WORLD_TO_BVH @ v
        for o, v in end_site_offsets(proportions, rest_pos).items()
    }
    return BvhSkeleton(order=_file_order(), offsets=offsets @ WORLD_TO_BVH.T, end_sites=ends)


def zxy_angles(local: np.ndarray) -> np.ndarray:
    """Euler angles (deg) ``(z, x, y)`` with ``local == Rz(z) @ Rx(x) @ Ry(y)``; (..., 3, 3) -> (..., 3)."""
    x = np.arcsin(np.clip(local[..., 2, 1], -1.0, 1.0))
    z = np.arctan2(-local[..., 0, 1], local[..., 1, 1])
    y = np.arctan2(-local[..., 2, 0], local[..., 2, 2])
    return np.degrees(np.stack([z, x, y], axis=-1))


def motion_values(positions: np.ndarray, rotations: np.ndarray, rest_rotations: np.ndarray,
                  order: Sequence[int]) -> np.ndarray:
    """The channel values of N frames, (N, 6 + 3*20), from forward kinematics.

    ``positions`` (N, 21, 3) and ``rotations`` (N, 21, 3, 3) are world joint positions and
    orientations (project axes) as :func:`biped.synthesis.kinematics.forward` returns them;
    ``rest_rotations`` (21, 3, 3) the orientations in the rest pose.  A joint's rotation
    relative to the rest pose, in world axes, is ``D = R @ R_rest.T``; BVH's local rotation
    is ``D_parent.T @ D``, written in BVH axes.
    """
    delta = rotations @ np.swapaxes(rest_rotations, -1, -2)[None]
    parent_idx = [skeleton.OBJECTS.index(skeleton.PARENT[o]) if skeleton.PARENT[o] else -1
                  for o in skeleton.OBJECTS]
    cols = [positions[:, 0, :] @ WORLD_TO_BVH.T]
    for i in order:
        p = parent_idx[i]
        local = delta[:, i] if p < 0 else np.swapaxes(delta[:, p], -1, -2) @ delta[:, i]
        local_bvh = WORLD_TO_BVH @ local @ WORLD_TO_BVH.T
        cols.append(zxy_angles(local_bvh))
    return np.concatenate(cols, axis=1)


def hierarchy_text(skel: BvhSkeleton) -> str:
    """The ``HIERARCHY`` section."""
    kids = _children()
    lines = ["HIERARCHY"]

    def fmt(v: np.ndarray) -> str:
        return " ".join(f"{x + 0.0:.{_DECIMALS}f}" for x in np.round(v, _DECIMALS))

    def visit(i: int, depth: int) -> None:
        obj = skeleton.OBJECTS[i]
        pad = "  " * depth
        head = "ROOT" if depth == 0 else "JOINT"
        chans = ROOT_CHANNELS if depth == 0 else JOINT_CHANNELS
        lines.append(f"{pad}{head} {obj}")
        lines.append(f"{pad}{{")
        lines.append(f"{pad}  OFFSET {fmt(skel.offsets[i])}")
        lines.append(f"{pad}  CHANNELS {len(chans)} {' '.join(chans)}")
        for child in kids[obj]:
            visit(skeleton.OBJECTS.index(child), depth + 1)
        if i in skel.end_sites:
            lines.append(f"{pad}  End Site")
            lines.append(f"{pad}  {{")
            lines.append(f"{pad}    OFFSET {fmt(skel.end_sites[i])}")
            lines.append(f"{pad}  }}")
        lines.append(f"{pad}}}")

    visit(skel.order[0], 0)
    return "\n".join(lines) + "\n"


def _write_rows(out: IO[str], values: np.ndarray) -> None:
    vals = np.round(values, _DECIMALS) + 0.0  # + 0.0 turns -0.0 into 0.0
    np.savetxt(out, vals, fmt=f"%.{_DECIMALS}f", delimiter=" ")


def _span(cycles: float | None, duration_s: float | None) -> dict[str, float]:
    if duration_s is not None:
        return {"duration_s": positive(duration_s, "--duration")}
    return {"cycles": positive(1.0 if cycles is None else cycles, "--cycles")}


def _check_rate(rate_hz: float) -> float:
    return positive(rate_hz, "--rate")


def write_bvh_to(walk: Any, out: IO[str], *, cycles: float | None = 1.0, rate_hz: float = 30.0,
                 duration_s: float | None = None, progress: Progress | None = None) -> int:
    """Write the BVH text to an open text stream (e.g. ``sys.stdout``); returns the frames.

    The motion is first collected in an anonymous temporary file (``Frames:`` comes
    before it), so memory stays flat however long the walk.  ``progress`` is told the
    frames and bytes of motion after each chunk.
    """
    rate_hz = _check_rate(rate_hz)
    span = _span(cycles, duration_s)
    prop = walk.proportions
    skel = bvh_skeleton(prop)
    _, rest_rot = rest_pose(prop)
    frames = 0
    if progress is not None:  # smaller chunks, so that the bar moves
        span["chunk"] = CHUNK_ROWS
    with tempfile.TemporaryFile("w+", encoding="ascii", newline="\n") as motion:
        for chunk in walk.sample_rate(rate_hz, **span):
            if len(chunk.time_s) == 0:
                continue
            _write_rows(motion, _motion(walk, chunk, rest_rot, skel))
            frames += len(chunk.time_s)
            if progress is not None:
                progress.update(frames, motion.tell())
        motion.seek(0)
        out.write(_head(skel, frames, rate_hz))
        shutil.copyfileobj(motion, out)
    return frames


def _motion(walk: Any, frames: Any, rest_rot: np.ndarray, skel: BvhSkeleton) -> np.ndarray:
    from biped.synthesis import kinematics

    pos, rot = kinematics.forward(frames.angles, frames.pelvis_pos, walk.proportions)
    return motion_values(np.asarray(pos), np.asarray(rot), rest_rot, skel.order)


def _head(skel: BvhSkeleton, frames: int, rate_hz: float) -> str:
    return (hierarchy_text(skel) + "MOTION\n" + f"Frames: {frames}\n"
            + f"Frame Time: {1.0 / rate_hz:.9g}\n")


def estimate_bytes(walk: Any, rate_hz: float, frames: int) -> int:
    """The size of the BVH of ``frames`` frames of ``walk`` at ``rate_hz``, from frames
    spread over the whole span (the root position gains digits as the walk goes on)."""
    skel = bvh_skeleton(walk.proportions)
    _, rest_rot = rest_pose(walk.proportions)

    def lines(k: np.ndarray) -> str:
        buf = io.StringIO()
        _write_rows(buf, _motion(walk, walk.sample(k / rate_hz), rest_rot, skel))
        return buf.getvalue()

    return len(_head(skel, frames, rate_hz)) + round(frames * mean_line_length(lines, frames))


def write_bvh(walk: Any, path: str | os.PathLike[str], *, cycles: float | None = 1.0,
              rate_hz: float = 30.0, duration_s: float | None = None,
              progress: Progress | None = None) -> int:
    """Write ``cycles`` walk cycles (or ``duration_s`` seconds, if given) of ``walk`` (a
    :class:`biped.synthesis.walk.Walk`) sampled at ``rate_hz`` to ``path`` as BVH; returns the
    number of frames (those of ``walk.sample_rate``: t = k / rate for t < duration).

    The file is written whole or not at all (temporary file in the same directory, then
    :func:`os.replace`).  Frames come from ``walk.sample_rate`` in chunks, so long dumps
    need little memory.
    """
    _check_rate(rate_hz)
    _span(cycles, duration_s)
    with atomic_open(path, encoding="ascii") as out:
        frames = write_bvh_to(walk, out, cycles=cycles, rate_hz=rate_hz, duration_s=duration_s,
                              progress=progress)
    return frames


def dump_writer(args: Any, walk: Any, rate_hz: float, cycles: float | None,
                duration_s: float | None, progress: Progress | None = None) -> int:
    """The ``bvh`` entry for :data:`biped.commands.dump.WRITERS`: the walk that ``biped dump``
    built, written to ``args.out`` (whole or not at all) or, without it or with "-", to
    standard output.  Returns exit status 0."""
    out = getattr(args, "out", None)
    span = dict(cycles=cycles, rate_hz=rate_hz, duration_s=duration_s, progress=progress)
    if out is None or str(out) == "-":
        write_bvh_to(walk, sys.stdout, **span)
        sys.stdout.flush()
    else:
        write_bvh(walk, out, **span)
    return 0


__all__: Iterable[str] = (
    "WORLD_TO_BVH", "ROOT_CHANNELS", "JOINT_CHANNELS", "BvhSkeleton", "bvh_skeleton",
    "zxy_angles", "rest_pose", "end_site_offsets", "motion_values", "hierarchy_text",
    "write_bvh", "write_bvh_to", "dump_writer", "estimate_bytes",
)
