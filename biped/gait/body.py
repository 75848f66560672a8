"""A walking robot's mass and kinematic model, read from MJCF (see :mod:`biped.gait.mjcf`).

Frames: world x forward, y left, z up.  Each link's frame is its MJCF body frame; the root
link is the torso (it carries the free joint).  Joint angles are radians here, in the
body's joint order (MJCF order, free joint excluded).

The tree is read for structure, not names: a *leg* is the chain of joints from the torso
to a link that carries sole boxes; an *arm* is a chain into a side branch of the torso
(its first link off the midline) that carries no sole; a *head* chain is a branch on the
midline.  Joint roles (pitch, roll, yaw) come from the direction of the joint axis in the
all-zero pose.  Left is +y.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from biped.gait.errors import ModelFileError
from biped.gait.mjcf import SOLE_CLASSES, ActuatorSpec, ModelSpec, read_mjcf

__all__ = ["Body", "Frames", "Sole", "LegChain", "ArmChain", "HeadChain", "Side", "load_body",
           "convex_hull"]


class Side(enum.Enum):
    LEFT = 1
    RIGHT = -1

    @property
    def sign(self) -> int:
        """+1 left, -1 right (the sign of y)."""
        return self.value


@dataclass(frozen=True)
class Frames:
    """World frames of every link for N poses: ``pos`` (N, L, 3), ``rot`` (N, L, 3, 3)."""

    pos: np.ndarray
    rot: np.ndarray


@dataclass(frozen=True)
class Sole:
    """A foot's sole: the convex hull of its boxes' bottom faces.

    ``frame_pos``/``frame_rot``: the sole frame in the link's frame (origin: the hull's
    centroid on the sole plane; z: the sole's normal into the foot; x: the direction that
    points forward in the all-zero pose).  ``polygon``: (K, 2) hull corners in the sole
    frame, counter-clockwise seen from above; ``corners``: (B, 4, 3) each box's bottom
    face in the link frame."""

    link: int
    side: Side
    frame_pos: np.ndarray
    frame_rot: np.ndarray
    polygon: np.ndarray
    corners: np.ndarray
    box_names: tuple[str, ...]


@dataclass(frozen=True)
class LegChain:
    """Joints (body joint indices) from the torso to the sole, and its three pitch joints
    (axis along y in the zero pose: hip, knee, ankle) as positions in ``joints``."""

    side: Side
    joints: tuple[int, ...]
    links: tuple[int, ...]
    sole: Sole
    pitch: tuple[int, ...]


@dataclass(frozen=True)
class ArmChain:
    """An arm's joints; ``pitch``, ``roll``: the first joint turning about y and about x
    (positions in ``joints``, None if absent); ``elbow``: the first joint after both."""

    side: Side
    joints: tuple[int, ...]
    pitch: int | None
    roll: int | None
    elbow: int | None


@dataclass(frozen=True)
class HeadChain:
    joints: tuple[int, ...]
    pan: int | None
    tilt: int | None


def convex_hull(points: np.ndarray) -> np.ndarray:
    """(P, 2) points -> (K, 2) hull corners counter-clockwise (Andrew's monotone chain)."""
    pts = np.unique(np.round(np.asarray(points, dtype=float), 12), axis=0)
    if len(pts) < 3:
        return pts

    def cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
        return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))

    lower: list[np.ndarray] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 1e-15:
            lower.pop()
        lower.append(p)
    upper: list[np.ndarray] = []
    for p in pts[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 1e-15:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def _cross_matrix(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _polygon_centroid(poly: np.ndarray) -> np.ndarray:
    x, y = poly[:, 0], poly[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    c = x * yn - xn * y
    a = c.sum() / 2.0
    return np.array([((x + xn) * c).sum(), ((y + yn) * c).sum()]) / (6.0 * a)


class Body:
    """The model: use :func:`load_body`.  Arrays are per link (``L``) or per joint (``J``)."""

    def __init__(self, spec: ModelSpec):
        self.file = spec.file
        self.name = spec.name
        links = spec.links
        self.link_names: tuple[str, ...] = tuple(l.name for l in links)
        self.parent = np.array([l.parent for l in links], dtype=np.int64)
        self.offset_pos = np.array([l.pos for l in links])
        self.offset_rot = np.array([l.rot for l in links])
        self.mass = np.array([l.mass for l in links])
        self.com_local = np.array([l.com for l in links])
        self.inertia_local = np.array([l.inertia for l in links])
        self.total_mass = float(self.mass.sum())
        if self.total_mass <= 0:
            raise ModelFileError("the robot has no mass", file=self.file)
        joint_links = [i for i, l in enumerate(links) if l.joint is not None]
        joints = [links[i].joint for i in joint_links]
        self.joint_names: tuple[str, ...] = tuple(j.name for j in joints if j is not None)
        if len(set(self.joint_names)) != len(self.joint_names):
            raise ModelFileError("joint names must be unique", file=self.file)
        self.joint_index = {n: j for j, n in enumerate(self.joint_names)}
        self.joint_link = np.array(joint_links, dtype=np.int64)
        self.link_joint = np.full(len(links), -1, dtype=np.int64)
        self.link_joint[self.joint_link] = np.arange(len(joint_links))
        self.axis_local = np.array([j.axis for j in joints if j is not None])
        self.anchor_local = np.array([j.pos for j in joints if j is not None])
        # per joint: the cross-product matrix K of the axis and K @ K, for Rodrigues'
        # R = I + sin(q) K + (1 - cos(q)) K^2
        self._k1 = np.array([_cross_matrix(a) for a in self.axis_local])
        self._k2 = self._k1 @ self._k1
        self.range_rad: tuple[tuple[float, float] | None, ...] = tuple(
            j.range_rad for j in joints if j is not None)
        # the geared servos' friction (per joint) and the position servos (per joint name)
        self.damping = np.array([j.damping for j in joints if j is not None])
        self.armature = np.array([j.armature for j in joints if j is not None])
        self.frictionloss = np.array([j.frictionloss for j in joints if j is not None])
        self.actuators: dict[str, ActuatorSpec] = {a.joint: a for a in spec.actuators}
        self.children: list[list[int]] = [[] for _ in links]
        for i, p in enumerate(self.parent):
            if p >= 0:
                self.children[p].append(i)
        zero = self.forward(np.zeros((1, self.n_joints)))
        self._zero = zero
        self.soles: tuple[Sole, ...] = tuple(self._sole(i, l.soles, zero)
                                             for i, l in enumerate(links) if l.soles)
        self.legs: dict[Side, LegChain] = self._legs(zero)
        self.arms: dict[Side, ArmChain] = {}
        self.head: HeadChain | None = None
        self._branches(zero)

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    @property
    def n_links(self) -> int:
        return len(self.link_names)

    # ------------------------------------------------------------------ kinematics

    def forward(self, q: np.ndarray, root_pos: np.ndarray | None = None,
                root_rot: np.ndarray | None = None) -> Frames:
        """World frames of every link for joint angles ``q`` (N, J) radians, the torso at
        ``root_pos`` (N, 3) with orientation ``root_rot`` (N, 3, 3) (default: origin,
        identity)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        n = len(q)
        if q.shape[1] != self.n_joints:
            raise ValueError(f"q has {q.shape[1]} columns; the body has {self.n_joints} joints")
        pos = np.empty((n, self.n_links, 3))
        rot = np.empty((n, self.n_links, 3, 3))
        pos[:, 0] = 0.0 if root_pos is None else root_pos
        rot[:, 0] = np.eye(3) if root_rot is None else root_rot
        for i in range(1, self.n_links):
            p = self.parent[i]
            j = self.link_joint[i]
            pos[:, i], rot[:, i] = self._link_frame(pos[:, p], rot[:, p], i,
                                                    None if j < 0 else q[:, j])
        return Frames(pos=pos, rot=rot)

    def _link_frame(self, base_pos: np.ndarray, base_rot: np.ndarray, link: int,
                    angle: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """The frame (N, 3), (N, 3, 3) of ``link`` on its parent's frame at ``base``, its
        joint (if any) at ``angle`` (N,) radians.  Every product with a constant matrix is
        one (3N, 3) @ (3, 3) product, and the joint's rotation is Rodrigues' formula
        multiplied out (R = I + sin K + (1 - cos) K^2): no stack of small matrix products,
        which numpy does one by one."""
        n = len(base_rot)
        r_off = (base_rot.reshape(-1, 3) @ self.offset_rot[link]).reshape(n, 3, 3)
        o = base_pos + (base_rot.reshape(-1, 3) @ self.offset_pos[link]).reshape(n, 3)
        if angle is None:
            return o, r_off
        j = self.link_joint[link]
        s = np.sin(angle)[:, None, None]
        c1 = (1.0 - np.cos(angle))[:, None, None]
        k1 = (r_off.reshape(-1, 3) @ self._k1[j]).reshape(n, 3, 3)
        k2 = (r_off.reshape(-1, 3) @ self._k2[j]).reshape(n, 3, 3)
        rot = r_off + s * k1 + c1 * k2
        a = self.anchor_local[j]
        if np.any(a):  # the anchor a moves by R_off (a - R a) = -R_off (sin K a + (1-cos) K^2 a)
            o = o - s[:, :, 0] * (k1.reshape(-1, 3) @ a).reshape(n, 3) \
                - c1[:, :, 0] * (k2.reshape(-1, 3) @ a).reshape(n, 3)
        return o, rot

    def chain_forward(self, links: tuple[int, ...], q_chain: np.ndarray,
                      base_pos: np.ndarray | None = None,
                      base_rot: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Frames of a chain of links (each the parent of the next; the first one's parent
        at ``base``), for the chain's own joint angles ``q_chain`` (N, len(joints on the
        chain)).  Returns pos (N, len(links), 3), rot (N, len(links), 3, 3)."""
        q_chain = np.atleast_2d(q_chain)
        n = len(q_chain)
        pos = np.empty((n, len(links), 3))
        rot = np.empty((n, len(links), 3, 3))
        bp = np.zeros((n, 3)) if base_pos is None else base_pos
        br = np.broadcast_to(np.eye(3), (n, 3, 3)) if base_rot is None else base_rot
        k = 0
        for c, i in enumerate(links):
            angle = None
            if self.link_joint[i] >= 0:
                angle, k = q_chain[:, k], k + 1
            pos[:, c], rot[:, c] = self._link_frame(bp, br, i, angle)
            bp, br = pos[:, c], rot[:, c]
        return pos, rot

    def joint_axes(self, frames: Frames) -> tuple[np.ndarray, np.ndarray]:
        """World joint axes (N, J, 3) and a point on each axis (N, J, 3)."""
        r = frames.rot[:, self.joint_link]
        axes = np.einsum("njab,jb->nja", r, self.axis_local)
        anchors = frames.pos[:, self.joint_link] + np.einsum("njab,jb->nja", r, self.anchor_local)
        return axes, anchors

    def link_com(self, frames: Frames) -> np.ndarray:
        """Every link's centre of mass in the world (N, L, 3)."""
        return frames.pos + np.einsum("nlab,lb->nla", frames.rot, self.com_local)

    def com(self, frames: Frames) -> np.ndarray:
        """The whole body's centre of mass (N, 3)."""
        return np.einsum("nla,l->na", self.link_com(frames), self.mass) / self.total_mass

    def sole_pose(self, frames: Frames, sole: Sole) -> tuple[np.ndarray, np.ndarray]:
        """The sole frame in the world: origin (N, 3) and axes (N, 3, 3)."""
        r = frames.rot[:, sole.link]
        return frames.pos[:, sole.link] + r @ sole.frame_pos, r @ sole.frame_rot

    def sole_polygon_world(self, frames: Frames, sole: Sole) -> np.ndarray:
        """The sole's hull corners in the world (N, K, 3)."""
        p, r = self.sole_pose(frames, sole)
        local = np.column_stack([sole.polygon, np.zeros(len(sole.polygon))])
        return p[:, None, :] + np.einsum("nab,kb->nka", r, local)

    def sole_corners_world(self, frames: Frames, sole: Sole) -> np.ndarray:
        """Every sole box's bottom-face corners in the world (N, B*4, 3)."""
        c = sole.corners.reshape(-1, 3)
        return frames.pos[:, sole.link, None, :] + np.einsum("nab,kb->nka",
                                                             frames.rot[:, sole.link], c)

    # ------------------------------------------------------------------ structure

    def path_to(self, link: int) -> tuple[int, ...]:
        """Links from the torso's child down to ``link`` (the torso excluded)."""
        path = []
        while link > 0:
            path.append(link)
            link = int(self.parent[link])
        return tuple(reversed(path))

    def _sole(self, link: int, boxes: tuple, zero: Frames) -> Sole:
        r0 = zero.rot[0, link]
        faces, names = [], []
        for b in boxes:
            # the bottom face: the one whose outward normal points most downward at zero
            normals = np.concatenate([b.rot.T, -b.rot.T])  # rows: +x +y +z -x -y -z (link)
            k = int(np.argmin((normals @ r0.T)[:, 2]))
            axis, sgn = k % 3, (1.0 if k < 3 else -1.0)
            u, v = [a for a in range(3) if a != axis]
            corners = []
            for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                loc = np.zeros(3)
                loc[axis] = sgn * b.half_size[axis]
                loc[u], loc[v] = su * b.half_size[u], sv * b.half_size[v]
                corners.append(b.pos + b.rot @ loc)
            faces.append((np.array(corners), normals[k]))
            names.append(b.name)
        normal = faces[0][1]
        for f, n in faces:
            if abs(float(n @ normal)) < 1 - 1e-9:
                raise ModelFileError(f"the sole boxes of link {self.link_names[link]!r} are "
                                     "not parallel", file=self.file)
        corners = np.array([f for f, _ in faces])
        heights = (corners.reshape(-1, 3) - corners[0, 0]) @ normal
        if np.max(np.abs(heights)) > 1e-6:
            raise ModelFileError(f"the sole boxes of link {self.link_names[link]!r} do not "
                                 "share one bottom plane (1e-6 m)", file=self.file)
        z = -normal
        fwd = r0.T @ np.array([1.0, 0.0, 0.0])  # world x at zero, in the link frame
        x = fwd - (fwd @ z) * z
        if np.linalg.norm(x) < 1e-6:
            raise ModelFileError(f"the sole of link {self.link_names[link]!r} faces forward "
                                 "in the zero pose", file=self.file)
        x /= np.linalg.norm(x)
        rot = np.column_stack([x, np.cross(z, x), z])
        origin0 = corners[0, 0]
        flat = (corners.reshape(-1, 3) - origin0) @ rot
        hull = convex_hull(flat[:, :2])
        centre2 = _polygon_centroid(hull)
        frame_pos = origin0 + rot[:, :2] @ centre2
        polygon = hull - centre2
        side_y = float((zero.pos[0, link] + zero.rot[0, link] @ frame_pos)[1])
        side = Side.LEFT if side_y > 0 else Side.RIGHT
        return Sole(link=link, side=side, frame_pos=frame_pos, frame_rot=rot, polygon=polygon,
                    corners=corners, box_names=tuple(names))

    def _axis_role(self, j: int, zero_axes: np.ndarray) -> str:
        a = zero_axes[j]
        k = int(np.argmax(np.abs(a)))
        return "xyz"[k] if abs(a[k]) > 0.99 else "oblique"

    def _legs(self, zero: Frames) -> dict[Side, LegChain]:
        axes, _ = self.joint_axes(zero)
        legs: dict[Side, LegChain] = {}
        for sole in self.soles:
            links = self.path_to(sole.link)
            joints = tuple(int(self.link_joint[l]) for l in links if self.link_joint[l] >= 0)
            if sole.side in legs:
                raise ModelFileError(f"two soles on the {sole.side.name.lower()} side; one "
                                     "foot per side is supported", file=self.file)
            pitch = tuple(k for k, j in enumerate(joints) if self._axis_role(j, axes[0]) == "y")
            legs[sole.side] = LegChain(side=sole.side, joints=joints, links=links, sole=sole,
                                       pitch=pitch)
        if set(legs) != {Side.LEFT, Side.RIGHT}:
            raise ModelFileError("a left and a right sole are needed (box geoms of class "
                                 + " or ".join(repr(c) for c in SOLE_CLASSES) + ")",
                                 file=self.file)
        for leg in legs.values():
            if len(leg.joints) != 6 or len(leg.pitch) != 3:
                raise ModelFileError(f"the {leg.side.name.lower()} leg has {len(leg.joints)} "
                                     f"joints, {len(leg.pitch)} of them pitch; the gait needs "
                                     "6 joints with 3 pitch (hip, knee, ankle)", file=self.file)
        return legs

    def _branches(self, zero: Frames) -> None:
        axes, _ = self.joint_axes(zero)
        leg_links = {l for leg in self.legs.values() for l in leg.links}
        for top in self.children[0]:
            if top in leg_links:
                continue
            sub = [top]
            for i in range(top + 1, self.n_links):  # depth-first order: a subtree is contiguous
                if self.parent[i] in sub:
                    sub.append(i)
            deepest = max(sub, key=lambda i: len(self.path_to(i)))
            joints = tuple(int(self.link_joint[l]) for l in self.path_to(deepest)
                           if self.link_joint[l] >= 0)
            if not joints:
                continue
            roles = [self._axis_role(j, axes[0]) for j in joints]
            y = float(zero.pos[0, top, 1])
            if abs(y) > 0.01:
                side = Side.LEFT if y > 0 else Side.RIGHT
                pitch = roles.index("y") if "y" in roles else None
                roll = roles.index("x") if "x" in roles else None
                after = max(k for k in (pitch, roll) if k is not None) + 1 \
                    if (pitch is not None or roll is not None) else None
                elbow = after if after is not None and after < len(joints) else None
                self.arms[side] = ArmChain(side=side, joints=joints, pitch=pitch, roll=roll,
                                           elbow=elbow)
            elif self.head is None:
                self.head = HeadChain(joints=joints,
                                      pan=roles.index("z") if "z" in roles else None,
                                      tilt=roles.index("y") if "y" in roles else None)

    # ------------------------------------------------------------------ helpers

    def zero_axis(self, joint: int) -> np.ndarray:
        """The joint's axis in the world in the all-zero pose, torso level."""
        axes, _ = self.joint_axes(self._zero)
        return axes[0, joint]

    def limits_rad(self) -> np.ndarray:
        """(J, 2) joint ranges from the model (radians; -inf..inf where none is given)."""
        return np.array([r if r is not None else (-np.inf, np.inf) for r in self.range_rad])


def load_body(path: str | Path, sole_classes: tuple[str, ...] = SOLE_CLASSES) -> Body:
    """The robot in an MJCF file (the subset documented in :mod:`biped.gait.mjcf`)."""
    return Body(read_mjcf(path, sole_classes))
