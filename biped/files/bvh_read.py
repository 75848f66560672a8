"""Read a motion-capture walk from a BVH file as a :class:`~biped.files.recording.Recording`.

Any BVH of a walking figure is read, not only the files ``biped dump --format bvh``
writes: the joints are found by name (biped's own, or the usual mocap names -- ``Hips``,
``RightUpLeg``, ``RightLeg``, ``RightFoot``, ``RightToeBase``, ``Spine``, ``Neck``,
``Head``, with or without a ``prefix:``), and the angles are measured from the joints'
positions, not read from the channels, so every rig's rest pose and channel order give
the same angles: each segment's angle in the sagittal plane (the figure's facing direction
and the vertical), relative to its parent segment, minus the same angle in the file's rest
pose.  So the hip flexion is the thigh's angle to the vertical (the mood's ``thigh.x``),
the knee and ankle the angles between neighbouring segments, the pelvis obliquity and
rotation the tilt and turn of the line between the hips.

BVH is Y-up (the format's convention); the facing direction is the mean of (right hip to
left hip) x up over the walk.  The cycles are cut at the right heel strikes
(:func:`biped.files.recording.heel_strikes`), found from the height and forward speed of
a point under the ankle at the sole's level (where the heel meets the ground).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from biped.files.recording import Recording, RecordingError, cycle_phases, heel_strikes

__all__ = ["read_bvh_recording", "parse_bvh", "Bvh"]

_UP = np.array([0.0, 1.0, 0.0])


@dataclass
class _Node:
    name: str
    parent: int
    offset: np.ndarray
    channels: list[str] = field(default_factory=list)
    first: int = 0  # column of its first channel
    end: bool = False


@dataclass
class Bvh:
    """A parsed BVH file: its nodes (End Sites included) and motion (frames, channels)."""

    nodes: list[_Node]
    frame_time: float
    motion: np.ndarray

    def positions(self, rest: bool = False) -> np.ndarray:
        """World positions (frames, nodes, 3) of every node; ``rest``: one frame, every
        channel 0 (the file's rest pose)."""
        motion = np.zeros((1, self.motion.shape[1])) if rest else self.motion
        n = motion.shape[0]
        pos = np.zeros((n, len(self.nodes), 3))
        rot = np.zeros((n, len(self.nodes), 3, 3))
        for i, node in enumerate(self.nodes):
            t = np.broadcast_to(node.offset, (n, 3)).copy()
            r = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
            for k, ch in enumerate(node.channels):
                v = motion[:, node.first + k]
                axis = "XYZ".index(ch[0].upper())
                if ch.lower().endswith("position"):
                    t[:, axis] += v
                else:
                    r = r @ _rotation(axis, np.radians(v))
            if node.parent < 0:
                pos[:, i], rot[:, i] = t, r
            else:
                pos[:, i] = pos[:, node.parent] + np.einsum("nij,nj->ni", rot[:, node.parent], t)
                rot[:, i] = rot[:, node.parent] @ r
        return pos


def _rotation(axis: int, a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    out = np.zeros((len(a), 3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    out[:, axis, axis] = 1.0
    out[:, i, i], out[:, i, j], out[:, j, i], out[:, j, j] = c, -s, s, c
    return out


def parse_bvh(text: str, source: str) -> Bvh:
    """The hierarchy and motion of a BVH file; a malformed one is one RecordingError."""
    tokens = text.split()
    pos = 0
    nodes: list[_Node] = []
    columns = 0

    def bad(what: str) -> RecordingError:
        return RecordingError(f"not a BVH file: {what}; valid: HIERARCHY, ROOT/JOINT/End Site "
                              "blocks with OFFSET and CHANNELS, then MOTION", file=source)

    def take() -> str:
        nonlocal pos
        if pos >= len(tokens):
            raise bad("it ends early")
        pos += 1
        return tokens[pos - 1]

    def number() -> float:
        tok = take()
        try:
            return float(tok)
        except ValueError:
            raise bad(f"{tok!r} where a number belongs") from None

    def block(parent: int, end: bool) -> None:
        nonlocal columns
        name = "End Site" if end else take()
        if take() != "{":
            raise bad(f"no '{{' after {name}")
        if take().upper() != "OFFSET":
            raise bad(f"no OFFSET in {name}")
        node = _Node(name, parent, np.array([number(), number(), number()]), end=end)
        nodes.append(node)
        me = len(nodes) - 1
        while True:
            tok = take()
            if tok == "}":
                return
            if tok.upper() == "CHANNELS":
                count = int(number())
                node.channels = [take() for _ in range(count)]
                node.first, columns = columns, columns + count
            elif tok.upper() == "JOINT":
                block(me, False)
            elif tok.upper() == "END":
                take()  # "Site"
                block(me, True)
            else:
                raise bad(f"{tok!r} inside {name}")

    if not tokens or tokens[0].upper() != "HIERARCHY":
        raise bad("it does not start with HIERARCHY")
    pos = 1
    if take().upper() != "ROOT":
        raise bad("no ROOT")
    block(-1, False)
    if take().upper() != "MOTION":
        raise bad("no MOTION after the hierarchy")
    take()  # "Frames:"
    frames = int(number())
    take(), take()  # "Frame" "Time:"
    frame_time = number()
    values = tokens[pos:]
    if len(values) != frames * columns or frame_time <= 0:
        raise bad(f"{len(values)} motion values for {frames} frames of {columns} channels")
    try:
        motion = np.array(values, dtype=float).reshape(frames, columns)
    except ValueError:
        raise bad("a motion value is not a number") from None
    return Bvh(nodes, frame_time, motion)


# Joint names, lower case, without a "prefix:" and without "_" or "-".
_SIDE_NAMES = {
    "hip": ("{s}thigh", "{s}upleg", "{s}hip", "{s}femur", "{s}upperleg"),
    "knee": ("{s}shin", "{s}leg", "{s}knee", "{s}tibia", "{s}lowerleg", "{s}lowleg", "{s}calf"),
    "ankle": ("{s}heel", "{s}foot", "{s}ankle"),
    "toe": ("{s}toe", "{s}toebase", "{s}toes", "{s}ball"),
}
_SIDES = {"right": ("right", "r"), "left": ("left", "l")}
_TRUNK = {
    "abdomen": ("abdomen", "spine", "lowerback", "spine0"),
    "chest": ("chest", "spine1", "spine2", "upperchest", "thorax"),
    "neck": ("neck", "neck1"),
    "head": ("head",),
}


def _key(name: str) -> str:
    return re.sub(r"[^a-z0-9]", "", name.split(":")[-1].lower())


@dataclass(frozen=True)
class _Joints:
    """Node indices of the joints the angles are measured on (-1: not in the file)."""

    hips: dict[str, int]
    knees: dict[str, int]
    ankles: dict[str, int]
    toes: dict[str, int]
    tips: dict[str, int]  # toe tip (the toe's End Site), or the ankle's End Site
    trunk: dict[str, int]
    top: int  # end of the head


def _find(bvh: Bvh, source: str) -> _Joints:
    keys = [_key(n.name) if not n.end else "" for n in bvh.nodes]

    def one(candidates: tuple[str, ...]) -> int:
        for c in candidates:
            if c in keys:
                return keys.index(c)
        return -1

    found: dict[str, dict[str, int]] = {r: {} for r in _SIDE_NAMES}
    for side, prefixes in _SIDES.items():
        for role, names in _SIDE_NAMES.items():
            found[role][side] = one(tuple(n.format(s=p) for p in prefixes for n in names))
            if found[role][side] < 0 and role != "toe":
                valid = ", ".join(n.format(s=side.capitalize()) for n in names[:3])
                raise RecordingError(f"no joint for the {side} {role} (a joint named e.g. "
                                     f"{valid}); valid: a BVH of a walking figure with hips, "
                                     "knees and ankles", file=source)
    children = {i: [j for j, n in enumerate(bvh.nodes) if n.parent == i]
                for i in range(len(bvh.nodes))}
    tips = {}
    for side in _SIDES:
        last = found["toe"][side] if found["toe"][side] >= 0 else found["ankle"][side]
        kids = children[last]
        tips[side] = kids[0] if kids else -1
    trunk = {part: one(names) for part, names in _TRUNK.items()}
    head_kids = children[trunk["head"]] if trunk["head"] >= 0 else []
    return _Joints(found["hip"], found["knee"], found["ankle"], found["toe"], tips, trunk,
                   head_kids[0] if head_kids else -1)


def _angle(v: np.ndarray, f: np.ndarray, down: bool = True) -> np.ndarray:
    """Sagittal angle (deg) of segment vectors (..., 3): from hanging down (``down``) or
    from upright, positive forward."""
    vertical = -(v @ _UP) if down else v @ _UP
    return np.degrees(np.arctan2(v @ f, vertical))


def _facing(pos: np.ndarray, j: _Joints) -> np.ndarray:
    across = (pos[:, j.hips["left"]] - pos[:, j.hips["right"]]).mean(axis=0)
    f = np.cross(across, _UP)
    return f / np.linalg.norm(f)


def _curves(pos: np.ndarray, rest: np.ndarray, j: _Joints, f: np.ndarray) -> dict[str, np.ndarray]:
    """The skeleton's dofs (clinical degrees) measured on the joints' positions."""
    f_rest = _facing(rest, j)

    def seg(a: int, b: int, down: bool = True) -> tuple[np.ndarray, float]:
        return (_angle(pos[:, b] - pos[:, a], f, down),
                float(_angle(rest[0, b] - rest[0, a], f_rest, down)))

    out: dict[str, np.ndarray] = {}
    for side in _SIDES:
        th, th0 = seg(j.hips[side], j.knees[side])
        sh, sh0 = seg(j.knees[side], j.ankles[side])
        foot_end = j.toes[side] if j.toes[side] >= 0 else j.tips[side]
        out[f"{side}_thigh.x"] = th - th0
        out[f"{side}_shin.x"] = (th - sh) - (th0 - sh0)
        if foot_end >= 0:
            ft, ft0 = seg(j.ankles[side], foot_end)
            out[f"{side}_heel.x"] = (ft - sh) - (ft0 - sh0)
            if j.toes[side] >= 0 and j.tips[side] >= 0:
                tt, tt0 = seg(j.toes[side], j.tips[side])
                out[f"{side}_toe.x"] = (tt - ft) - (tt0 - ft0)
    d = pos[:, j.hips["right"]] - pos[:, j.hips["left"]]
    d0 = rest[0, j.hips["right"]] - rest[0, j.hips["left"]]
    lateral = np.cross(_UP, f)  # the figure's left

    def obliquity(v, lat, fw):
        return np.degrees(np.arctan2(v @ _UP, np.hypot(v @ lat, v @ fw)))

    def rotation(v, lat, fw):
        return np.degrees(np.arctan2(v @ fw, -(v @ lat)))

    lat0 = np.cross(_UP, f_rest)
    out["pelvis.y"] = obliquity(d, lateral, f) - obliquity(d0, lat0, f_rest)
    out["pelvis.z"] = rotation(d, lateral, f) - rotation(d0, lat0, f_rest)
    # the trunk: each segment's forward bend relative to the one below it
    chain = [j.trunk[p] for p in ("abdomen", "chest", "neck", "head")] + [j.top]
    parent_angle, parent_rest = np.zeros(len(pos)), 0.0
    for part, a, b in zip(("abdomen", "chest", "neck", "head"), chain[:-1], chain[1:]):
        if a < 0 or b < 0:
            break
        ang, ang0 = seg(a, b, down=False)
        out[f"{part}.x"] = (ang - parent_angle) - (ang0 - parent_rest)
        parent_angle, parent_rest = ang, ang0
    return out


def read_bvh_recording(path: str | Path) -> Recording:
    """A recording of the walk in a BVH file, its cycles cut at the right heel strikes."""
    source = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as err:
        raise RecordingError(f"cannot read: {err.strerror or err}", file=source) from None
    except UnicodeDecodeError as err:
        raise RecordingError(f"not UTF-8 text (byte {err.start}); valid: a BVH file",
                             file=source) from None
    bvh = parse_bvh(text, source)
    joints = _find(bvh, source)
    pos = bvh.positions()
    rest = bvh.positions(rest=True)
    f = _facing(pos, joints)
    # the heel: under the ankle, at the height the sole has below it in the rest pose
    ankle, low = joints.ankles["right"], joints.tips["right"]
    drop = (rest[0, ankle] - rest[0, low]) @ _UP if low >= 0 else 0.0
    # ... turned with the foot: by the change of the foot segment's sagittal angle
    foot_end = joints.toes["right"] if joints.toes["right"] >= 0 else low
    pitch = np.zeros(len(pos))
    if foot_end >= 0:
        pitch = np.radians(_angle(pos[:, foot_end] - pos[:, ankle], f)
                           - _angle(rest[0, foot_end] - rest[0, ankle], _facing(rest, joints)))
    heel = pos[:, ankle] + drop * (np.sin(pitch)[:, None] * f - np.cos(pitch)[:, None] * _UP)
    t = np.arange(len(pos)) * bvh.frame_time
    rows, phase, cycle_s, cycles = cycle_phases(t, heel_strikes(t, heel @ f, heel @ _UP), source)
    curves = {d: v[rows] for d, v in _curves(pos, rest, joints, f).items()}
    rec = Recording(source, phase, curves, cycle_s, float(cycles))
    rec.check_coverage()
    return rec
