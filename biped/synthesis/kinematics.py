"""Forward kinematics of the 21-object skeleton, vectorised over frames.

Frames and axes
---------------
World: x forward, y left, z up, ground at z = 0.  Every object's rest frame is aligned
with the world (rest pose: standing straight, arms hanging, feet flat), so a rotation
matrix of an object is its orientation relative to that rest pose; its columns are the
object's local x, y, z axes in world coordinates.

A degree of freedom's letter is the paper's anatomical axis, not the world axis:
``.x`` turns about the lateral axis (world y at rest: flexion/extension), ``.y`` about the
forward axis (world x: ab-/adduction, obliquity), ``.z`` about the long/vertical axis
(world z: rotation).  The signs are clinical and the same on both sides (see
:mod:`biped.synthesis.skeleton`), so some rotations change sign with the side.

Order of the elementary rotations inside one joint (R_local = first @ second @ third):
pelvis and spine (abdomen, chest, neck, head): z, then y, then x dof;
hips (``*_thigh``): y, then z, then x dof -- the reverse of the pelvis, so that thighs
counter-rotated by the pelvis angles (thigh.y = side * pelvis.y, thigh.z = side * pelvis.z,
side = +1 left, -1 right) cancel the pelvis rotation exactly and the legs keep pointing
forward; every other 3-axis joint: z, then y, then x dof.
"""

from __future__ import annotations

import numpy as np

from biped.synthesis import skeleton
from biped.synthesis.proportions import Proportions

__all__ = ["forward", "foot_points", "hand_points", "local_rotations", "rest_offsets",
           "foot_point_offsets", "FOOT_POINTS", "HAND_POINT_OBJECTS",
           "OBJECT_INDEX", "RECIPES", "rot"]

OBJECT_INDEX = {o: i for i, o in enumerate(skeleton.OBJECTS)}

# The four foot points of Frames.foot_points, in that order, named by the object each is
# fixed in (the back of the heel, the tip of the toe).
FOOT_POINTS: tuple[str, ...] = ("left_heel", "left_toe", "right_heel", "right_toe")
HAND_POINT_OBJECTS: tuple[str, ...] = ("left_hand", "right_hand")

_AX = {"x": 0, "y": 1, "z": 2}


def _side(obj: str) -> int:
    return 1 if obj.startswith("left_") else (-1 if obj.startswith("right_") else 0)


def _recipe(obj: str) -> tuple[tuple[int, int, float], ...]:
    """(world axis index, dof index, sign) for each elementary rotation, in product order."""
    s = _side(obj)
    part = obj.split("_", 1)[1] if s else obj
    d = {a: skeleton.DOF_INDEX.get(f"{obj}.{a}") for a in "xyz"}
    if part in ("pelvis", "abdomen", "chest", "neck", "head"):
        steps = (("z", "z", 1), ("x", "y", -1), ("y", "x", 1))
    elif part == "thigh":
        steps = (("x", "y", s), ("z", "z", -s), ("y", "x", -1))
    elif part == "shin":
        steps = (("y", "x", 1),)
    elif part == "forearm":
        steps = (("y", "x", -1),)
    elif part in ("clavicle", "upper_arm"):
        steps = (("z", "z", -s), ("x", "y", s), ("y", "x", -1))
    else:  # hand, heel, toe
        steps = (("z", "z", -s), ("x", "y", -s), ("y", "x", -1))
    return tuple((_AX[w], d[a], float(sg)) for w, a, sg in steps)


RECIPES: tuple[tuple[tuple[int, int, float], ...], ...] = tuple(_recipe(o) for o in skeleton.OBJECTS)
_PARENT_INDEX = tuple(-1 if skeleton.PARENT[o] is None else OBJECT_INDEX[skeleton.PARENT[o]]
                      for o in skeleton.OBJECTS)


def rot(axis: int, angle_rad: np.ndarray) -> np.ndarray:
    """Right-handed rotations about world axis 0/1/2 by ``angle_rad`` (N,) -> (N,3,3)."""
    a = np.asarray(angle_rad, dtype=float)
    c, s = np.cos(a), np.sin(a)
    out = np.zeros(a.shape + (3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    out[..., axis, axis] = 1.0
    out[..., i, i] = c
    out[..., j, j] = c
    out[..., i, j] = -s
    out[..., j, i] = s
    return out


def _local(angles_rad: np.ndarray, k: int) -> np.ndarray:
    r = None
    for axis, dof, sign in RECIPES[k]:
        m = rot(axis, sign * angles_rad[:, dof])
        r = m if r is None else r @ m
    return r


def local_rotations(angles_deg: np.ndarray) -> np.ndarray:
    """Each object's rotation relative to its parent, (N,55) degrees -> (N,21,3,3)."""
    a = np.radians(np.atleast_2d(np.asarray(angles_deg, dtype=float)))
    return np.stack([_local(a, k) for k in range(len(skeleton.OBJECTS))], axis=1)


def rest_offsets(p: Proportions) -> np.ndarray:
    """Each object's joint position relative to its parent's joint at rest, world axes
    (21,3).  The pelvis row is the pelvis joint (centre between the hips) above the ground."""
    off = {
        "pelvis": (0.0, 0.0, p.leg_length),
        "abdomen": (0.0, 0.0, 0.0),
        "chest": (0.0, 0.0, p.abdomen),
        "neck": (0.0, 0.0, p.chest),
        "head": (0.0, 0.0, p.neck),
    }
    for side, s in (("left", 1.0), ("right", -1.0)):
        off[f"{side}_clavicle"] = (0.0, 0.0, p.chest)
        off[f"{side}_upper_arm"] = (0.0, s * p.shoulder_width / 2, 0.0)
        off[f"{side}_forearm"] = (0.0, 0.0, -p.upper_arm)
        off[f"{side}_hand"] = (0.0, 0.0, -p.forearm)
        off[f"{side}_thigh"] = (0.0, s * p.hip_width / 2, 0.0)
        off[f"{side}_shin"] = (0.0, 0.0, -p.thigh)
        off[f"{side}_heel"] = (0.0, 0.0, -p.shin)
        off[f"{side}_toe"] = (p.ball_front, 0.0, -p.ankle_height)
    return np.array([off[o] for o in skeleton.OBJECTS], dtype=float)


def foot_point_offsets(p: Proportions) -> np.ndarray:
    """Local offsets (4,3) of the foot points in their objects (FOOT_POINTS order): the
    back of the heel in the heel (ankle) object, the toe tip in the toe object."""
    heel = (-p.heel_back, 0.0, -p.ankle_height)
    toe = (p.toe, 0.0, 0.0)
    return np.array([heel, toe, heel, toe], dtype=float)


def forward(angles_deg: np.ndarray, pelvis_pos: np.ndarray,
            p: Proportions) -> tuple[np.ndarray, np.ndarray]:
    """World positions (N,21,3) of every object's joint and world orientations (N,21,3,3).

    ``angles_deg`` (N,55) in skeleton.DOFS order; ``pelvis_pos`` (N,3) world position of
    the pelvis joint.
    """
    a = np.radians(np.atleast_2d(np.asarray(angles_deg, dtype=float)))
    root = np.atleast_2d(np.asarray(pelvis_pos, dtype=float))
    n = a.shape[0]
    off = rest_offsets(p)
    pos = np.empty((n, len(skeleton.OBJECTS), 3))
    rots = np.empty((n, len(skeleton.OBJECTS), 3, 3))
    for k, parent in enumerate(_PARENT_INDEX):
        loc = _local(a, k)
        if parent < 0:
            pos[:, k] = root
            rots[:, k] = loc
        else:
            pos[:, k] = pos[:, parent] + rots[:, parent] @ off[k]
            rots[:, k] = rots[:, parent] @ loc
    return pos, rots


def _rotate(a: np.ndarray, k: int, v: np.ndarray) -> np.ndarray:
    """R_local(object k) @ v for vectors stored component-first, v (3, N, m), without
    building matrices."""
    v = v.copy()
    for axis, dof, sign in reversed(RECIPES[k]):
        ang = sign * a[:, dof]
        c, s = np.cos(ang)[:, None], np.sin(ang)[:, None]
        i, j = [(1, 2), (2, 0), (0, 1)][axis]
        vi = v[i].copy()
        v[i] = c * vi - s * v[j]
        v[j] = s * vi + c * v[j]
    return v


def foot_points(angles_deg: np.ndarray, pelvis_pos: np.ndarray | None,
                p: Proportions) -> np.ndarray:
    """World positions (N,4,3) of [left heel back, left toe tip, right heel back, right toe
    tip]; with ``pelvis_pos`` None, relative to the pelvis joint.  (The same as
    :func:`forward` gives, evaluated from the foot inwards on vectors only: much cheaper.)"""
    a = np.radians(np.atleast_2d(np.asarray(angles_deg, dtype=float)))
    n = a.shape[0]
    off = rest_offsets(p)[:, :, None, None]  # (21, 3, 1, 1)
    pts = foot_point_offsets(p)
    out = np.empty((3, n, 4))
    for i, side in enumerate(("left", "right")):
        k = {o: OBJECT_INDEX[f"{side}_{o}"] for o in ("thigh", "shin", "heel", "toe")}
        tip = _rotate(a, k["toe"], np.broadcast_to(pts[2 * i + 1][:, None, None], (3, n, 1)))
        tip = tip + off[k["toe"]]
        v = np.concatenate([np.broadcast_to(pts[2 * i][:, None, None], (3, n, 1)), tip], axis=2)
        for obj in ("heel", "shin", "thigh"):
            v = _rotate(a, k[obj], v) + off[k[obj]]
        out[:, :, 2 * i:2 * i + 2] = _rotate(a, OBJECT_INDEX["pelvis"], v)
    out = out.transpose(1, 2, 0).copy()
    if pelvis_pos is not None:
        out += np.atleast_2d(np.asarray(pelvis_pos, dtype=float))[:, None, :]
    return out


def hand_points(positions: np.ndarray, rotations: np.ndarray, p: Proportions) -> np.ndarray:
    """World positions (N,2,3) of the [left, right] hand points from :func:`forward`'s output."""
    out = np.empty(positions.shape[:1] + (2, 3))
    tip = np.array([0.0, 0.0, -p.hand])
    for i, obj in enumerate(HAND_POINT_OBJECTS):
        k = OBJECT_INDEX[obj]
        out[:, i] = positions[:, k] + rotations[:, k] @ tip
    return out
