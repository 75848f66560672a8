"""From a mood to the 8 keyframe poses of a cycle, and the rules of the paper's section 4.

The cycle starts at the right heel strike, so in frames 0-12 the right leg is the
*support* leg and the left the *airborne* one; frames 16-28 are frames 0-12 with the legs
and arms swapped and the pelvis mirrored (y and z change sign).  Keyframe ``k`` (0..7) is
at phase k/8 (frame 4k of 32).

Figure 5 in clinical signs (for one leg over its own cycle, positions 0-3 = support leg at
extended, recoil, passing, anticipation; 4-7 = airborne leg at the same):
thigh.x max at 7, min at 4; shin.x min at 0, local max at 1, local min at 2, max at 6;
heel.x local min at 1, max at 3, min at 5, local max at 7; toe.x 0 at 0, 1, 2, 5, 6, 7,
max at 4; pelvis.y 0 at extended, max at passing; pelvis.z max at extended, 0 at passing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from biped.synthesis import skeleton
from biped.synthesis.arm_ik import solve_arm
from biped.errors import ReachError
from biped.synthesis.kinematics import foot_points
from biped.synthesis.mood import KEYFRAMES, LEG_DOFS, Mood
from biped.synthesis.proportions import Proportions

__all__ = ["KeyframeSet", "solve_keyframes", "EXTREMA", "position_name", "leg_sequence"]

IDX = skeleton.DOF_INDEX
# position in the 8-cycle of one leg -> kind of extremum (Figure 5)
EXTREMA: dict[str, dict[int, str]] = {
    "thigh.x": {7: "max", 4: "min"},
    "shin.x": {0: "min", 1: "local max", 2: "local min", 6: "max"},
    "heel.x": {1: "local min", 3: "max", 5: "min", 7: "local max"},
    "toe.x": {4: "max"},
    "pelvis.y": {2: "max", 6: "min"},
    "pelvis.z": {0: "max", 4: "min"},
}
_TOE_ZERO = (0, 1, 2, 5, 6, 7)
_TOL = 1e-6


def position_name(i: int, *, pelvis: bool = False) -> str:
    kf = KEYFRAMES[i % 4]
    if pelvis:
        return f"{kf} (frame {4 * i})"
    return f"{kf} ({'support' if i < 4 else 'airborne'} leg, frame {4 * (i % 4)})"


def _pitch(thigh: float, shin: float, heel: float) -> float:
    """Foot pitch in the sagittal plane, + toes down (heel raised), degrees."""
    return -thigh + shin - heel


@dataclass(frozen=True)
class KeyframeSet:
    """The solved keyframes: ``values`` (8,55) degrees at phases k/8; ``support`` and
    ``airborne`` (dof -> 4 values, nothing left derived); ``breaches`` of the rules."""

    values: np.ndarray
    support: dict[str, tuple[float, ...]]
    airborne: dict[str, tuple[float, ...]]
    breaches: tuple[str, ...]


def leg_sequence(ks: KeyframeSet, dof: str) -> np.ndarray:
    """One leg's 8 keyframe values over its own cycle (support 0-3, then airborne 0-3)."""
    return np.array(list(ks.support[dof]) + list(ks.airborne[dof]))


def _table(sup: dict, air: dict, mood: Mood, arms: np.ndarray) -> np.ndarray:
    t = np.zeros((8, len(skeleton.DOFS)))
    for k in range(8):
        right, left = (sup, air) if k < 4 else (air, sup)
        for dof in LEG_DOFS:
            t[k, IDX[f"right_{dof}"]] = right[dof][k % 4]
            t[k, IDX[f"left_{dof}"]] = left[dof][k % 4]
        sgn = 1.0 if k < 4 else -1.0
        py, pz = sgn * mood.pelvis_y[k % 4], sgn * mood.pelvis_z[k % 4]
        t[k, IDX["pelvis.y"]], t[k, IDX["pelvis.z"]] = py, pz
        # thighs counter-rotated so the legs keep pointing forward (kinematics docstring)
        for side, s in (("left", 1.0), ("right", -1.0)):
            t[k, IDX[f"{side}_thigh.y"]] = s * py
            t[k, IDX[f"{side}_thigh.z"]] = s * pz
        for dof, v in mood.posture.items():
            t[k, IDX[dof]] = v
    t[:, :] += arms
    return t


def _arms(mood: Mood, p: Proportions, nearest: bool) -> np.ndarray:
    out = np.zeros((8, len(skeleton.DOFS)))
    for k in range(4):
        for arm in ("right", "left"):
            target = np.asarray(mood.hands[arm][k], dtype=float) * p.arm_length
            try:
                a = solve_arm(target, p, arm, keyframe=f"{KEYFRAMES[k]} (frame {4 * k}) of "
                              f"mood {mood.name}", nearest=nearest)
            except ReachError as err:  # say where the target was given
                file, line = mood.where(f"hands.{arm}[{k}]")
                raise ReachError(err.message, file=file, line=line, key=err.key) from None
            other = "left" if arm == "right" else "right"
            for row, side in ((k, arm), (k + 4, other)):
                out[row, IDX[f"{side}_upper_arm.x"]] = a.flexion
                out[row, IDX[f"{side}_upper_arm.y"]] = a.abduction
                out[row, IDX[f"{side}_forearm.x"]] = a.elbow
    return out


def _solve_rear_thigh(sup: dict, air: dict, mood: Mood, p: Proportions) -> float | None:
    """Airborne (rear) hip at extended that puts its toe tip (toe flat) at the height of
    the front heel: both feet on the ground.  The stride follows from it.  None when no
    thigh angle between the joint limit and 0 does."""
    lo = skeleton.JOINT_LIMITS["left_thigh.x"][0]
    a2 = dict(air)
    a2["thigh.x"] = (0.0,) + tuple(air["thigh.x"][1:])
    a2["toe.x"] = (0.0,) + tuple(air["toe.x"][1:])
    base = _table(sup, a2, mood, np.zeros((8, len(skeleton.DOFS))))[0]
    jth, jt = IDX["left_thigh.x"], IDX["left_toe.x"]
    jy = (IDX["left_thigh.y"], IDX["left_thigh.z"])
    knee, heel = air["shin.x"][0], air["heel.x"][0]

    def gap(th: np.ndarray) -> np.ndarray:
        rows = np.repeat(base[None, :], len(th), axis=0)
        rows[:, jth] = th
        rows[:, jt] = _pitch(th, knee, heel)
        rows[:, jy[0]], rows[:, jy[1]] = base[jy[0]], base[jy[1]]
        fp = foot_points(rows, None, p)
        return fp[:, 1, 2] - fp[:, 2, 2]  # left toe tip - right heel back

    grid = np.linspace(lo, 0.0, 121)
    g = gap(grid)
    idx = np.nonzero(np.sign(g[:-1]) != np.sign(g[1:]))[0]
    if len(idx) == 0:
        return None
    i = idx[-1]  # the root nearest upright
    a, b, ga = grid[i], grid[i + 1], g[i]
    for _ in range(60):
        m = 0.5 * (a + b)
        gm = gap(np.array([m]))[0]
        if np.sign(gm) == np.sign(ga):
            a, ga = m, gm
        else:
            b = m
    return 0.5 * (a + b)


def _extremum_breaches(name: str, v: np.ndarray, spec: dict[int, str], pelvis: bool) -> list[str]:
    out = []
    n = len(v)
    pos = lambda i: position_name(i, pelvis=pelvis)  # noqa: E731
    for i in range(n):
        j = (i + 1) % n
        nxt = next((j + s) % n for s in range(n) if (j + s) % n in spec)
        up = "max" in spec[nxt]
        ok = v[j] > v[i] + _TOL if up else v[j] < v[i] - _TOL
        if not ok:
            out.append(f"{name} at {pos(j)}: must be {'above' if up else 'below'} its value at "
                       f"{pos(i)} ({v[i]:.2f}) on the way to its {spec[nxt]} at {pos(nxt)}, "
                       f"but is {v[j]:.2f}")
    for m, kind in spec.items():
        if kind in ("max", "min"):
            worse = [j for j in range(n) if j != m
                     and (v[j] >= v[m] - _TOL if kind == "max" else v[j] <= v[m] + _TOL)]
            if worse:
                j = worse[0]
                out.append(f"{name} at {pos(m)}: must be the cycle's {kind} ({v[m]:.2f}) but "
                           f"{pos(j)} reaches {v[j]:.2f}")
    return out


def solve_keyframes(mood: Mood, p: Proportions, *, nearest: bool = False) -> KeyframeSet:
    """Fill in what the rules derive, solve the arms, assemble the 8 poses and list every
    rule the mood breaks (the caller raises :class:`~biped.errors.RuleError`)."""
    breaches: list[str] = []
    sup = {d: list(v) for d, v in mood.support.items()}
    air = {d: list(v) for d, v in mood.airborne.items()}

    def given_vs(leg: str, dof: str, k: int, derived: float, rule: str) -> float:
        values = sup if leg == "support" else air
        v = values[dof][k]
        if v is not None and abs(v - derived) > _TOL:
            breaches.append(f"{dof} ({leg} leg) at {KEYFRAMES[k]} (frame {4 * k}): {v:.2f} "
                            f"breaks '{rule}'; the rule needs {derived:.2f}")
        values[dof][k] = derived
        return derived

    for k in (1, 2):  # support foot flat: the ankle takes up what hip and knee leave
        given_vs("support", "heel.x", k, sup["shin.x"][k] - sup["thigh.x"][k],
                 "support foot flat: heel.x = shin.x - thigh.x")
    toe3 = _pitch(sup["thigh.x"][3], sup["shin.x"][3], sup["heel.x"][3])
    given_vs("support", "toe.x", 3, toe3, "toe flat at anticipation: toe.x = shin.x - thigh.x "
             "- heel.x")
    if toe3 < -_TOL:
        breaches.append(f"heel.x (support leg) at anticipation (frame 12): {sup['heel.x'][3]:.2f}"
                        f" leaves the foot resting on its heel; it must be at most "
                        f"{sup['shin.x'][3] - sup['thigh.x'][3]:.2f} (= shin.x - thigh.x) so "
                        "the heel lifts and the toe stays flat")
    for leg, values in (("support", sup), ("airborne", air)):
        for k in range(4):
            if values["toe.x"][k] is None and not (leg == "airborne" and k == 0):
                values["toe.x"][k] = 0.0
    solved = _solve_rear_thigh({d: tuple(v) for d, v in sup.items()},
                               {d: tuple(v) for d, v in air.items()}, mood, p)
    if solved is None:
        breaches.append("thigh.x (airborne leg) at extended (frame 0): no hip extension within "
                        "its limit puts the rear toe and the front heel on the ground together; "
                        "change the front leg at extended or the rear knee and ankle")
        solved = air["thigh.x"][0] if air["thigh.x"][0] is not None else -10.0
    given_vs("airborne", "thigh.x", 0, solved, "both feet on the ground at extended")
    given_vs("airborne", "toe.x", 0, _pitch(solved, air["shin.x"][0], air["heel.x"][0]),
             "toe flat on the rear leg at extended: toe.x = shin.x - thigh.x - heel.x")

    sup_t = {d: tuple(float(x) for x in v) for d, v in sup.items()}
    air_t = {d: tuple(float(x) for x in v) for d, v in air.items()}
    for dof in ("thigh.x", "shin.x", "heel.x"):
        seq = np.array(sup_t[dof] + air_t[dof])
        breaches += _extremum_breaches(dof, seq, EXTREMA[dof], pelvis=False)
    toe = np.array(sup_t["toe.x"] + air_t["toe.x"])
    for i in _TOE_ZERO:
        if abs(toe[i]) > _TOL:
            breaches.append(f"toe.x at {position_name(i)}: must be 0 (Figure 5), is {toe[i]:.2f}")
    if not toe[4] > max(toe[3], 0.0) + _TOL:
        breaches.append(f"toe.x at {position_name(4)}: must be the cycle's max ({toe[4]:.2f}) "
                        f"but {position_name(3)} reaches {toe[3]:.2f}")
    y, z = np.array(mood.pelvis_y), np.array(mood.pelvis_z)
    if abs(y[0]) > _TOL:
        breaches.append(f"pelvis.y at extended (frame 0): must be 0 (Figure 5), is {y[0]:.2f}")
    if abs(z[2]) > _TOL:
        breaches.append(f"pelvis.z at passing (frame 8): must be 0 (Figure 5), is {z[2]:.2f}")
    breaches += _extremum_breaches("pelvis.y", np.concatenate([y, -y]), EXTREMA["pelvis.y"], True)
    breaches += _extremum_breaches("pelvis.z", np.concatenate([z, -z]), EXTREMA["pelvis.z"], True)

    table = _table(sup_t, air_t, mood, _arms(mood, p, nearest))
    for k in range(8):
        for j, dof in enumerate(skeleton.DOFS):
            lo, hi = skeleton.JOINT_LIMITS[dof]
            if not lo - _TOL <= table[k, j] <= hi + _TOL:
                breaches.append(f"{dof} at {position_name(k, pelvis=True)}: {table[k, j]:.2f} "
                                f"is beyond its joint limit {lo:g}..{hi:g}")
    return KeyframeSet(values=table, support=sup_t, airborne=air_t, breaches=tuple(breaches))
