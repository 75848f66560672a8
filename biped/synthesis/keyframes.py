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

from dataclasses import dataclass, replace
from typing import Mapping

import numpy as np

from biped.synthesis import skeleton
from biped.synthesis.arm_ik import solve_arm
from biped.errors import ReachError
from biped.synthesis.kinematics import foot_points
from biped.synthesis.mood import KEYFRAMES, LEG_DOFS, Mood
from biped.synthesis.proportions import Proportions

__all__ = ["KeyframeSet", "LegValues", "solve_keyframes", "derive_legs", "keyframe_table",
           "EXTREMA", "position_name", "foot_pitch"]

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

LegValues = dict[str, tuple[float, ...]]  # dof -> its 4 keyframe values, one leg


def position_name(i: int, *, pelvis: bool = False) -> str:
    kf = KEYFRAMES[i % 4]
    if pelvis:
        return f"{kf} (frame {4 * i})"
    return f"{kf} ({'support' if i < 4 else 'airborne'} leg, frame {4 * (i % 4)})"


def foot_pitch(thigh: float, shin: float, heel: float) -> float:
    """Foot pitch in the sagittal plane, + toes down (heel raised), degrees."""
    return -thigh + shin - heel


@dataclass(frozen=True)
class KeyframeSet:
    """The solved keyframes: ``values`` (8,55) degrees at phases k/8; ``support`` and
    ``airborne`` (dof -> 4 values, nothing left derived); ``breaches`` of the rules;
    ``fitted``: what was changed to fit the mood to the body (empty when nothing was)."""

    values: np.ndarray
    support: LegValues
    airborne: LegValues
    breaches: tuple[str, ...]
    fitted: tuple[str, ...] = ()


def keyframe_table(sup: Mapping[str, tuple], air: Mapping[str, tuple], mood: Mood,
                   arms: np.ndarray | None = None) -> np.ndarray:
    """The 8 poses (8,55): the legs (support leg right in frames 0-12), the pelvis (mirrored
    in the second half) with the thighs counter-rotated, the posture and the arms."""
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
    if arms is not None:
        t += arms
    return t


def _arms(mood: Mood, p: Proportions, nearest: bool) -> np.ndarray:
    """The shoulder and elbow angles that put each hand on the mood's targets."""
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


# ------------------------------------------------------------ the rules' derived values


def rear_thigh_roots(sup: Mapping[str, tuple], air: Mapping[str, tuple], mood: Mood,
                     p: Proportions, *, bisections: int = 60) -> list[float]:
    """Every airborne (rear) hip angle at extended, between its joint limit and 0, that puts
    the rear toe tip (toe flat) at the height of the front heel: both feet on the ground.
    Ordered from upright to the limit; each found to 30 / 120 / 2**bisections deg."""
    lo = skeleton.JOINT_LIMITS["left_thigh.x"][0]
    a2 = dict(air)
    a2["thigh.x"] = (0.0,) + tuple(air["thigh.x"][1:])
    a2["toe.x"] = (0.0,) + tuple(air["toe.x"][1:])
    base = keyframe_table(sup, a2, mood)[0]
    jth, jt = IDX["left_thigh.x"], IDX["left_toe.x"]
    knee, heel = air["shin.x"][0], air["heel.x"][0]

    def gap(th: np.ndarray) -> np.ndarray:
        rows = np.repeat(base[None, :], len(th), axis=0)
        rows[:, jth] = th
        rows[:, jt] = foot_pitch(th, knee, heel)
        fp = foot_points(rows, None, p)
        return fp[:, 1, 2] - fp[:, 2, 2]  # left toe tip - right heel back

    grid = np.linspace(lo, 0.0, 121)
    g = gap(grid)
    roots = []
    for i in reversed(np.nonzero(np.sign(g[:-1]) != np.sign(g[1:]))[0]):
        a, b, ga = grid[i], grid[i + 1], g[i]
        for _ in range(bisections):
            m = 0.5 * (a + b)
            gm = gap(np.array([m]))[0]
            if np.sign(gm) == np.sign(ga):
                a, ga = m, gm
            else:
                b = m
        roots.append(0.5 * (a + b))
    return roots


class _Derivation:
    """The mood's leg values with what the rules derive filled in; a given value that
    disagrees with its rule is a breach."""

    def __init__(self, mood: Mood):
        self.sup = {d: list(v) for d, v in mood.support.items()}
        self.air = {d: list(v) for d, v in mood.airborne.items()}
        self.breaches: list[str] = []

    def set(self, leg: str, dof: str, k: int, derived: float, rule: str) -> float:
        values = self.sup if leg == "support" else self.air
        v = values[dof][k]
        if v is not None and abs(v - derived) > _TOL:
            self.breaches.append(f"{dof} ({leg} leg) at {KEYFRAMES[k]} (frame {4 * k}): "
                                 f"{v:.2f} breaks '{rule}'; the rule needs {derived:.2f}")
        values[dof][k] = derived
        return derived

    def support_foot_flat(self) -> None:
        """Recoil and passing: the ankle takes up what hip and knee leave."""
        for k in (1, 2):
            self.set("support", "heel.x", k, self.sup["shin.x"][k] - self.sup["thigh.x"][k],
                     "support foot flat: heel.x = shin.x - thigh.x")

    def support_toe_flat(self) -> None:
        """Anticipation: the toe lies flat, the heel lifts."""
        s = self.sup
        toe3 = foot_pitch(s["thigh.x"][3], s["shin.x"][3], s["heel.x"][3])
        self.set("support", "toe.x", 3, toe3, "toe flat at anticipation: toe.x = shin.x - "
                 "thigh.x - heel.x")
        if toe3 < -_TOL:
            self.breaches.append(
                f"heel.x (support leg) at anticipation (frame 12): {s['heel.x'][3]:.2f} leaves "
                f"the foot resting on its heel; it must be at most "
                f"{s['shin.x'][3] - s['thigh.x'][3]:.2f} (= shin.x - thigh.x) so the heel "
                "lifts and the toe stays flat")

    def toes_zero(self) -> None:
        for leg, values in (("support", self.sup), ("airborne", self.air)):
            for k in range(4):
                if values["toe.x"][k] is None and not (leg == "airborne" and k == 0):
                    values["toe.x"][k] = 0.0

    def both_feet_down(self, mood: Mood, p: Proportions) -> None:
        """Extended: the rear hip extends as far as the stride needs (the root nearest the
        value given, else nearest upright), and the rear toe lies flat."""
        given = self.air["thigh.x"][0]
        if given is not None and self._feet_down(given, mood, p):
            roots = [given]  # a given value that keeps the rule (e.g. one the fit solved)
        else:
            roots = rear_thigh_roots(self.frozen(self.sup), self.frozen(self.air), mood, p)
        if not roots:
            self.breaches.append(
                "thigh.x (airborne leg) at extended (frame 0): no hip extension within its "
                "limit puts the rear toe and the front heel on the ground together; change "
                "the front leg at extended or the rear knee and ankle")
            solved = given if given is not None else -10.0
        else:
            solved = roots[0] if given is None else min(roots, key=lambda r: abs(r - given))
        self.set("airborne", "thigh.x", 0, solved, "both feet on the ground at extended")
        self.set("airborne", "toe.x", 0,
                 foot_pitch(solved, self.air["shin.x"][0], self.air["heel.x"][0]),
                 "toe flat on the rear leg at extended: toe.x = shin.x - thigh.x - heel.x")

    def _feet_down(self, thigh: float, mood: Mood, p: Proportions) -> bool:
        """The rear toe tip (toe flat) and the front heel at one height, to a nanometre per
        metre of leg, with the rear hip at ``thigh``."""
        air = self.frozen(self.air)
        air["thigh.x"] = (thigh,) + air["thigh.x"][1:]
        air["toe.x"] = (foot_pitch(thigh, air["shin.x"][0], air["heel.x"][0]),) + air["toe.x"][1:]
        fp = foot_points(keyframe_table(self.frozen(self.sup), air, mood)[:1], None, p)[0]
        return abs(fp[1, 2] - fp[2, 2]) < 1e-9 * p.leg_length

    @staticmethod
    def frozen(values: Mapping[str, list]) -> dict[str, tuple]:
        return {d: tuple(v) for d, v in values.items()}


def derive_legs(mood: Mood, p: Proportions) -> tuple[LegValues, LegValues, list[str]]:
    """The support and airborne leg values with everything the rules derive, and the
    breaches of given values against those rules."""
    d = _Derivation(mood)
    d.support_foot_flat()
    d.support_toe_flat()
    d.toes_zero()
    d.both_feet_down(mood, p)
    sup = {k: tuple(float(x) for x in v) for k, v in d.sup.items()}
    air = {k: tuple(float(x) for x in v) for k, v in d.air.items()}
    return sup, air, d.breaches


# ------------------------------------------------------------------------ the checks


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


def _leg_breaches(sup: LegValues, air: LegValues) -> list[str]:
    """Figure 5 on the legs: extrema at their instants, the toe 0 where it says 0."""
    out = []
    for dof in ("thigh.x", "shin.x", "heel.x"):
        seq = np.array(sup[dof] + air[dof])
        out += _extremum_breaches(dof, seq, EXTREMA[dof], pelvis=False)
    toe = np.array(sup["toe.x"] + air["toe.x"])
    for i in _TOE_ZERO:
        if abs(toe[i]) > _TOL:
            out.append(f"toe.x at {position_name(i)}: must be 0 (Figure 5), is {toe[i]:.2f}")
    if not toe[4] > max(toe[3], 0.0) + _TOL:
        out.append(f"toe.x at {position_name(4)}: must be the cycle's max ({toe[4]:.2f}) "
                   f"but {position_name(3)} reaches {toe[3]:.2f}")
    return out


def _pelvis_breaches(mood: Mood) -> list[str]:
    """Figure 5 on the pelvis: y 0 at extended, z 0 at passing, extrema at their instants."""
    out = []
    y, z = np.array(mood.pelvis_y), np.array(mood.pelvis_z)
    if abs(y[0]) > _TOL:
        out.append(f"pelvis.y at extended (frame 0): must be 0 (Figure 5), is {y[0]:.2f}")
    if abs(z[2]) > _TOL:
        out.append(f"pelvis.z at passing (frame 8): must be 0 (Figure 5), is {z[2]:.2f}")
    out += _extremum_breaches("pelvis.y", np.concatenate([y, -y]), EXTREMA["pelvis.y"], True)
    out += _extremum_breaches("pelvis.z", np.concatenate([z, -z]), EXTREMA["pelvis.z"], True)
    return out


def _limit_breaches(table: np.ndarray) -> list[str]:
    out = []
    for k in range(8):
        for j, dof in enumerate(skeleton.DOFS):
            lo, hi = skeleton.JOINT_LIMITS[dof]
            if not lo - _TOL <= table[k, j] <= hi + _TOL:
                out.append(f"{dof} at {position_name(k, pelvis=True)}: {table[k, j]:.2f} is "
                           f"beyond its joint limit {lo:g}..{hi:g}")
    return out


def solve_keyframes(mood: Mood, p: Proportions, *, nearest: bool = False,
                    legs: tuple[LegValues, LegValues] | None = None,
                    fitted: tuple[str, ...] = (), arms: bool = True) -> KeyframeSet:
    """Fill in what the rules derive, solve the arms, assemble the 8 poses and list every
    rule the mood breaks (the caller raises :class:`~biped.errors.RuleError`).

    ``legs`` (support, airborne), when given, replaces the mood's own leg values: the
    values :mod:`biped.synthesis.bodyfit` fitted to the body (``fitted`` says what moved).
    ``arms=False`` leaves the arms at 0 (for checking the legs only).
    """
    if legs is not None:
        mood = replace(mood, support=legs[0], airborne=legs[1])
    sup, air, breaches = derive_legs(mood, p)
    breaches += _leg_breaches(sup, air)
    breaches += _pelvis_breaches(mood)
    table = keyframe_table(sup, air, mood, _arms(mood, p, nearest) if arms else None)
    breaches += _limit_breaches(table)
    return KeyframeSet(values=table, support=sup, airborne=air, breaches=tuple(breaches),
                       fitted=fitted)
