"""Analytic inverse kinematics of one arm: shoulder (flexion, abduction) and elbow.

The arm is two rigid links: the upper arm (shoulder -> elbow) and the forearm with the
hand (elbow -> hand point; hand dofs stay 0).  Shoulder rotation (upper_arm.z) is kept 0.
Targets are the hand point relative to the shoulder joint, in the shoulder's parent frame
(the clavicle, i.e. the chest when the clavicle is at 0): x forward, y left, z up, metres;
messages give them in arm lengths (shoulder to hand point, straight), the unit of a mood's
``hands``.

Per body (:class:`~biped.synthesis.proportions.ArmKind`): a ``human`` arm bends its elbow
in the arm's own sagittal plane (abduction tilts that plane, flexion swings it); a
``pitch-roll`` arm (the OP3's) bends it in the plane across the shoulder pitch axis:
the pitch turns that plane toward the target, the roll and the elbow (toward the body)
reach it within the plane.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from biped.synthesis import skeleton
from biped.errors import ReachError
from biped.synthesis.proportions import ArmKind, Proportions

__all__ = ["ArmAngles", "solve_arm", "arm_reach", "ReachWarning"]


class ReachWarning(UserWarning):
    """A hand target was out of reach: the nearest reachable point was used, or the
    shoulder was held at its limit."""


@dataclass(frozen=True)
class ArmAngles:
    """Clinical degrees: upper_arm.x (flexion), upper_arm.y (abduction), forearm.x (elbow);
    on a ``pitch-roll`` arm: the shoulder pitch, the roll out of hanging, the elbow's bend
    toward the body."""

    flexion: float
    abduction: float
    elbow: float


def arm_reach(p: Proportions) -> tuple[float, float]:
    """(nearest, farthest) distance of the hand point from the shoulder within the elbow's
    limits."""
    l1, l2 = p.upper_arm, p.forearm + p.hand
    lo, hi = skeleton.JOINT_LIMITS["left_forearm.x"]
    d = lambda e: math.sqrt(l1 * l1 + l2 * l2 + 2 * l1 * l2 * math.cos(math.radians(e)))  # noqa: E731
    return d(hi), d(lo)


def _elbow(d: float, l1: float, l2: float) -> tuple[float, float]:
    """The elbow bend (rad) that puts the hand point ``d`` from the shoulder, and the angle
    between the upper arm and the shoulder-to-hand line it leaves."""
    c = (d * d - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    e = math.acos(max(-1.0, min(1.0, c)))
    return e, math.atan2(l2 * math.sin(e), l1 + l2 * math.cos(e))


def _solve_human(t: np.ndarray, l1: float, l2: float, side: int) -> tuple[float, float, float]:
    e, beta = _elbow(float(np.linalg.norm(t)), l1, l2)
    r = math.hypot(t[1], t[2])
    alpha = math.atan2(t[1], -t[2]) if r > 1e-12 else 0.0
    flex = math.atan2(t[0], r) - beta
    return math.degrees(flex), math.degrees(side * alpha), math.degrees(e)


def _solve_pitch_roll(t: np.ndarray, l1: float, l2: float, side: int) -> tuple[float, float, float]:
    e, beta = _elbow(float(np.linalg.norm(t)), l1, l2)
    down = math.hypot(t[0], t[2])  # the target's distance below the pitch axis' line
    pitch = math.atan2(t[0], -t[2]) if down > 1e-12 else 0.0
    # in the pitched plane: outward of straight down by atan2(side * y, down); the upper
    # arm rolls out by beta more, and the elbow, bent toward the body, brings the hand back
    roll = math.atan2(side * t[1], down) + beta
    return math.degrees(pitch), math.degrees(roll), math.degrees(e)


def solve_arm(target_m: np.ndarray | tuple[float, float, float], p: Proportions, side: str, *,
              keyframe: str = "", nearest: bool = False) -> ArmAngles:
    """Shoulder and elbow angles that put the ``side`` ("left"/"right") hand point at
    ``target_m`` (relative to the shoulder, parent frame, metres).

    Raises :class:`~biped.errors.ReachError` naming the arm and ``keyframe`` when the target
    is out of reach or needs a joint beyond its limit; with ``nearest=True`` it uses the
    nearest reachable point instead (or, for a shoulder angle beyond its limit, holds the
    shoulder at that limit) and warns (:class:`ReachWarning`).
    """
    s = 1 if side == "left" else -1
    t = np.asarray(target_m, dtype=float).reshape(3)
    l1, l2 = p.upper_arm, p.forearm + p.hand
    near, far = arm_reach(p)
    where = f"{side} hand" + (f" at {keyframe}" if keyframe else "")
    d = float(np.linalg.norm(t))
    problems = []
    if d > far + 1e-12 or d < near - 1e-12:
        u = t / p.arm_length  # said in arm lengths, the unit of a mood's hand targets
        problems.append(f"target ({u[0]:.3f}, {u[1]:.3f}, {u[2]:.3f}) arm lengths is "
                        f"{d / p.arm_length:.3f} arm lengths from the shoulder; valid: "
                        f"{near / p.arm_length:.3f}..{far / p.arm_length:.3f}")
        if d < 1e-12:
            t = np.array([0.0, 0.0, -1.0])
            d = 1.0
        t = t * (min(max(d, near), far) / d)
    solve = _solve_pitch_roll if p.arm is ArmKind.PITCH_ROLL else _solve_human
    flex, abd, elbow = solve(t, l1, l2, s)
    lim = skeleton.JOINT_LIMITS
    beyond = False
    for name, val in ((f"{side}_upper_arm.x", flex), (f"{side}_upper_arm.y", abd)):
        lo, hi = lim[name]
        if not lo - 1e-9 <= val <= hi + 1e-9:
            problems.append(f"needs {name} = {val:.1f} deg beyond its limit {lo:g}..{hi:g}")
            beyond = True
    if problems:
        if not nearest:
            raise ReachError("out of reach: " + "; ".join(problems), key=where)
        # in reach of the elbow, the nearest point is on the line to the target; a shoulder
        # angle beyond its limit is held at the limit, which puts the hand near, not nearest
        used = ("the shoulder held at its limit" if beyond else "the nearest reachable point")
        warnings.warn(f"{where}: " + "; ".join(problems) + f"; using {used}",
                      ReachWarning, stacklevel=2)
        flex = min(max(flex, lim[f"{side}_upper_arm.x"][0]), lim[f"{side}_upper_arm.x"][1])
        abd = min(max(abd, lim[f"{side}_upper_arm.y"][0]), lim[f"{side}_upper_arm.y"][1])
    return ArmAngles(flexion=flex, abduction=abd, elbow=elbow)
