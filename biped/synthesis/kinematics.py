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

Order of the elementary rotations inside one joint (R_local = first @ second @ third), per
body (:class:`~biped.synthesis.proportions.HipOrder`, :class:`~biped.synthesis.proportions.ArmKind`):

- hips (``*_thigh``), ``roll-yaw-pitch`` (the paper's skeleton): y, then z, then x dof;
  ``yaw-roll-pitch`` (a servo hip, the ROBOTIS OP3's): z, then y, then x dof;
- pelvis: the reverse of the hips' order (x dof last): z, y for the paper's hip, y, z for
  the servo hip.  So thighs counter-rotated by the pelvis angles (thigh.y = side * pelvis.y,
  thigh.z = side * pelvis.z, side = +1 left, -1 right) undo the pelvis rotation exactly,
  R_pelvis @ R_thigh = R_flexion, whichever the body, and the legs keep pointing forward;
- ankles (``*_heel``): z, then x (pitch), then y (roll) dof: the talocrural joint above the
  subtalar one, and the OP3's ankle pitch servo above its roll servo;
- shoulders (``*_upper_arm``), ``human`` arm: z, then y (abduction), then x (flexion) dof;
  ``pitch-roll`` arm (the OP3's): x (pitch), then y (roll), then z dof;
- elbows (``*_forearm``): about the lateral axis (human), or about the forward axis, parallel
  to the shoulder roll (``pitch-roll``: positive bends the forearm toward the body);
- spine (abdomen, chest, neck, head), clavicles, hands, toes: z, then y, then x dof.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from biped.synthesis import skeleton
from biped.synthesis.proportions import ArmKind, HipOrder, Proportions

__all__ = ["forward", "foot_points", "hand_points", "local_rotations", "rest_offsets",
           "foot_point_offsets", "FOOT_POINTS", "HAND_POINT_OBJECTS",
           "OBJECT_INDEX", "recipes", "rot"]

OBJECT_INDEX = {o: i for i, o in enumerate(skeleton.OBJECTS)}

# The four foot points of Frames.foot_points, in that order, named by the object each is
# fixed in (the back of the heel, the tip of the toe).
FOOT_POINTS: tuple[str, ...] = ("left_heel", "left_toe", "right_heel", "right_toe")
HAND_POINT_OBJECTS: tuple[str, ...] = ("left_hand", "right_hand")

_AX = {"x": 0, "y": 1, "z": 2}


def _side(obj: str) -> int:
    return 1 if obj.startswith("left_") else (-1 if obj.startswith("right_") else 0)


Recipe = tuple[tuple[int, int, float], ...]


def _recipe(obj: str, hip: HipOrder, arm: ArmKind) -> Recipe:
    """(world axis index, dof index, sign) for each elementary rotation, in product order."""
    s = _side(obj)
    part = obj.split("_", 1)[1] if s else obj
    d = {a: skeleton.DOF_INDEX.get(f"{obj}.{a}") for a in "xyz"}
    servo_hip = hip is HipOrder.YAW_ROLL_PITCH
    if part == "pelvis":
        steps = ((("x", "y", -1), ("z", "z", 1)) if servo_hip
                 else (("z", "z", 1), ("x", "y", -1))) + (("y", "x", 1),)
    elif part in ("abdomen", "chest", "neck", "head"):
        steps = (("z", "z", 1), ("x", "y", -1), ("y", "x", 1))
    elif part == "thigh":
        steps = ((("z", "z", -s), ("x", "y", s)) if servo_hip
                 else (("x", "y", s), ("z", "z", -s))) + (("y", "x", -1),)
    elif part == "shin":
        steps = (("y", "x", 1),)
    elif part == "heel":
        steps = (("z", "z", -s), ("y", "x", -1), ("x", "y", -s))
    elif part == "upper_arm" and arm is ArmKind.PITCH_ROLL:
        steps = (("y", "x", -1), ("x", "y", s), ("z", "z", -s))
    elif part == "forearm":
        steps = (("x", "x", -s),) if arm is ArmKind.PITCH_ROLL else (("y", "x", -1),)
    elif part in ("clavicle", "upper_arm"):
        steps = (("z", "z", -s), ("x", "y", s), ("y", "x", -1))
    else:  # hand, toe
        steps = (("z", "z", -s), ("x", "y", -s), ("y", "x", -1))
    return tuple((_AX[w], d[a], float(sg)) for w, a, sg in steps)


@lru_cache(maxsize=None)
def _recipes(hip: HipOrder, arm: ArmKind) -> tuple[Recipe, ...]:
    return tuple(_recipe(o, hip, arm) for o in skeleton.OBJECTS)


def recipes(p: Proportions) -> tuple[Recipe, ...]:
    """Every object's elementary rotations (OBJECTS order) for the body ``p``."""
    return _recipes(p.hip_order, p.arm)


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


def _local(angles_rad: np.ndarray, recipe: Recipe) -> np.ndarray:
    r = None
    for axis, dof, sign in recipe:
        m = rot(axis, sign * angles_rad[:, dof])
        r = m if r is None else r @ m
    return r


def local_rotations(angles_deg: np.ndarray, p: Proportions) -> np.ndarray:
    """Each object's rotation relative to its parent, (N,55) degrees -> (N,21,3,3)."""
    a = np.radians(np.atleast_2d(np.asarray(angles_deg, dtype=float)))
    return np.stack([_local(a, r) for r in recipes(p)], axis=1)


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
        off[f"{side}_toe"] = (p.ball_front, s * p.sole_lateral, -p.ankle_height)
    return np.array([off[o] for o in skeleton.OBJECTS], dtype=float)


def foot_point_offsets(p: Proportions) -> np.ndarray:
    """Local offsets (4,3) of the foot points in their objects (FOOT_POINTS order): the
    back of the heel in the heel (ankle) object, the toe tip in the toe object; both on the
    sole's centre line, ``sole_lateral`` outward of the ankle."""
    toe = (p.toe, 0.0, 0.0)
    return np.array([(-p.heel_back, p.sole_lateral, -p.ankle_height), toe,
                     (-p.heel_back, -p.sole_lateral, -p.ankle_height), toe], dtype=float)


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
    rec = recipes(p)
    pos = np.empty((n, len(skeleton.OBJECTS), 3))
    rots = np.empty((n, len(skeleton.OBJECTS), 3, 3))
    for k, parent in enumerate(_PARENT_INDEX):
        loc = _local(a, rec[k])
        if parent < 0:
            pos[:, k] = root
            rots[:, k] = loc
        else:
            pos[:, k] = pos[:, parent] + rots[:, parent] @ off[k]
            rots[:, k] = rots[:, parent] @ loc
    return pos, rots


def _rotate(a: np.ndarray, recipe: Recipe, v: np.ndarray) -> np.ndarray:
    """R_local(an object of ``recipe``) @ v for vectors stored component-first, v (3, N, m),
    without building matrices."""
    v = v.copy()
    for axis, dof, sign in reversed(recipe):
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
    rec = recipes(p)
    out = np.empty((3, n, 4))
    for i, side in enumerate(("left", "right")):
        k = {o: OBJECT_INDEX[f"{side}_{o}"] for o in ("thigh", "shin", "heel", "toe")}
        tip = _rotate(a, rec[k["toe"]], np.broadcast_to(pts[2 * i + 1][:, None, None], (3, n, 1)))
        tip = tip + off[k["toe"]]
        v = np.concatenate([np.broadcast_to(pts[2 * i][:, None, None], (3, n, 1)), tip], axis=2)
        for obj in ("heel", "shin", "thigh"):
            v = _rotate(a, rec[k[obj]], v) + off[k[obj]]
        out[:, :, 2 * i:2 * i + 2] = _rotate(a, rec[OBJECT_INDEX["pelvis"]], v)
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
