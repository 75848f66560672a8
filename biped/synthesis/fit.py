"""Fit a mood to a recording: the keyframe values whose walk is nearest the measured curves.

The paper's walk is a handful of values at four instants, interpolated; on the human body
its joint curves are an affine function of those values under linear interpolation (and a
smooth one under ``smooth``).  :func:`fit_mood` finds, by least squares over every recorded
sample of every recorded dof (both legs are one leg's values half a cycle apart), each dof
weighted by 1 / its spread, the values under the paper's rules, as
:mod:`biped.synthesis.bodyfit` states them:

- the pelvis obliquity and rotation (0 at extended and passing, their extrema at their
  instants) from ``pelvis.y`` / ``pelvis.z``;
- the leg values (support and airborne leg, extended / recoil / passing / anticipation),
  the support foot flat, the toes flat where the paper says (so the toe curves, when
  recorded, inform the other values), the extrema at their instants with
  ``bodyfit.ORDER_MARGIN_DEG``, the joint limits, and both feet on the ground at extended (the
  rear hip, which sets the stride, is a variable of the fit with that equation);
- when those values would bring the swing foot nearer the ground than ``bodyfit.SWING_MARGIN``
  (on the human body, with either interpolation), the nearest values that keep it so far
  above, as the shipped moods are;
- the posture's constants (torso and head) as the mean of their curves;
- the cycle time where the recording has times.

Each step of the sequential quadratic programme solves a least-squares problem under
linear rows exactly (Cholesky to a least-distance problem, then bodyfit's non-negative
least squares).  A small pull (``PRIOR``) toward the base mood's values decides what the
recording does not (a dof it lacks).  Values not recorded (the arms, a posture dof) are
the base's.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from types import MappingProxyType
from typing import Callable, Mapping

import numpy as np

from biped.errors import InputError
from biped.files.recording import Recording, RecordingError
from biped.synthesis import skeleton
from biped.synthesis.bodyfit import (FREE_VALUES, GROUND_NEED, GROUND_UNIT, N_FREE, REAR_HIP,
                                     Poses, ground_gaps, leg_values, linear_rules, solve_qp,
                                     start_values)
from biped.synthesis.interp import fritsch_carlson, slopes_of
from biped.synthesis.keyframes import rear_thigh_roots
from biped.synthesis.mood import KEYFRAMES, LEG_DOFS, POSTURE_DOFS, Mood
from biped.synthesis.proportions import Proportions, load_proportions

__all__ = ["fit_mood", "shift_mood", "mood_text", "report_lines", "MoodFit", "JointFit",
           "curve_stats", "PRIOR", "PELVIS_MARGIN_DEG", "JOINT_GROUPS"]

PRIOR = 1e-6  # pull toward the base's values, per value, against the mean squared weighted
# residual: enough to decide what the recording does not, too little to bias what it does
PELVIS_MARGIN_DEG = 0.1
MIN_SPREAD_DEG = 1.0
_TYPICAL_SPREAD_DEG = 10.0  # keeps the weighted residuals in degrees of a typical joint
IDX = skeleton.DOF_INDEX
# what the report calls each recorded dof (both sides pooled)
JOINT_GROUPS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("hip (thigh.x)", ("right_thigh.x", "left_thigh.x")),
    ("knee (shin.x)", ("right_shin.x", "left_shin.x")),
    ("ankle (heel.x)", ("right_heel.x", "left_heel.x")),
    ("toe (toe.x)", ("right_toe.x", "left_toe.x")),
    ("pelvis obliquity (pelvis.y)", ("pelvis.y",)),
    ("pelvis rotation (pelvis.z)", ("pelvis.z",)),
) + tuple((d, (d,)) for d in POSTURE_DOFS)
_LEG_COLUMNS = tuple(f"{s}_{d}" for s in ("right", "left") for d in LEG_DOFS)


@dataclass(frozen=True)
class JointFit:
    """How well the fitted walk follows one recorded joint: RMS residual (deg), Pearson's
    r (None for a curve that does not move), samples compared."""

    name: str
    rms: float
    r: float | None
    samples: int


@dataclass(frozen=True)
class MoodFit:
    """The fitted mood (values rounded as written), the interpolation it was fitted with,
    per joint how well its walk follows the recording, and the values the ground rule moved
    from the plain fit (one line each; empty when none had to)."""

    mood: Mood
    interp: str
    joints: tuple[JointFit, ...]
    ground_moves: tuple[str, ...]
    recording: Recording
    base_posture: Mapping[str, float]  # the base's, which the file need not repeat


# ------------------------------------------------------------------ interpolation


def _interp(values: np.ndarray, slopes: np.ndarray | None, phase: np.ndarray) -> np.ndarray:
    """Curves (m, N, D) at ``phase`` through keyframe values (m, 8, D): linear, or the
    cubic Hermite of node ``slopes`` (per unit phase), as :class:`~biped.synthesis.walk.Walk`."""
    x = phase * 8.0
    seg = np.minimum(np.floor(x).astype(np.int64), 7)
    u = (x - seg)[None, :, None]
    k0, k1 = values[:, seg], values[:, (seg + 1) % 8]
    if slopes is None:
        return k0 + u * (k1 - k0)
    m0, m1 = slopes[:, seg] / 8.0, slopes[:, (seg + 1) % 8] / 8.0
    return k0 + u * (m0 + u * (3 * (k1 - k0) - 2 * m0 - m1 + u * (2 * (k0 - k1) + m0 + m1)))


# ------------------------------------------------------------ the least squares


@dataclass
class _Problem:
    """min 1/2 mean((model(x) - y)^2) + PRIOR/2 |x - prior|^2 subject to A x >= b (and,
    through ``extra``, linearised rows lo <= C d <= hi of the step d)."""

    model: Callable[[np.ndarray], np.ndarray]  # (m, n) variables -> (m, samples)
    y: np.ndarray
    prior: np.ndarray
    A: np.ndarray
    b: np.ndarray

    def residual(self, X: np.ndarray) -> np.ndarray:
        return self.model(np.atleast_2d(X)) - self.y[None]

    @property
    def scale(self) -> float:
        """The objective is the mean squared residual times the number of variables: in
        the units of bodyfit's distance (the sum of squares of the values' changes), so
        that the price of a broken ground rule weighs the same here."""
        return len(self.prior) / len(self.y)

    def objective(self, x: np.ndarray) -> float:
        r = self.residual(x)[0]
        dx = x - self.prior
        return 0.5 * self.scale * float(r @ r) + 0.5 * PRIOR * len(self.prior) * float(dx @ dx)

    def gauss_newton(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(H, g): the objective's Gauss-Newton Hessian and its gradient at ``x``."""
        h = 1e-4
        n = len(x)
        R = self.residual(np.vstack([x, x + h * np.eye(n)]))
        r, J = R[0], ((R[1:] - R[0]) / h).T
        H = self.scale * J.T @ J + PRIOR * n * np.eye(n)
        g = self.scale * J.T @ r + PRIOR * n * (x - self.prior)
        return H, g


def _step(H: np.ndarray, g: np.ndarray, C: np.ndarray, lo: np.ndarray,
          hi: np.ndarray) -> np.ndarray | None:
    """argmin 1/2 d'Hd + g'd subject to lo <= C d <= hi (H positive definite): with
    H = L L' and e = L'd, a least-distance problem for bodyfit's solver."""
    L = np.linalg.cholesky(H)
    Linv = np.linalg.inv(L)
    e = solve_qp(np.eye(len(g)), Linv @ g, C @ Linv.T, lo, hi)
    return None if e is None else Linv.T @ e


def _solve(prob: _Problem, x0: np.ndarray, rows: Callable[[np.ndarray], tuple] | None = None,
           merit_extra: Callable[[np.ndarray], float] | None = None,
           restore: Callable[[np.ndarray], np.ndarray] | None = None,
           iterations: int = 40) -> np.ndarray:
    """Sequential quadratic programme from ``x0``: the linear rows A x >= b exactly, the
    rows of ``rows(x)`` (C, lo, hi, for the step) linearised, each step's end put back on
    the nonlinear equality by ``restore``, a step kept when it lowers the objective plus
    ``merit_extra`` (the price of the nonlinear rules broken)."""
    n = len(x0)
    restore = restore or (lambda z: z)
    x = restore(x0.copy())

    def merit(z: np.ndarray) -> float:
        return prob.objective(z) + (merit_extra(z) if merit_extra else 0.0)

    m = merit(x)
    trust = 16.0
    for _ in range(iterations):
        H, g = prob.gauss_newton(x)
        C = [prob.A, np.eye(n)]
        lo = [prob.b - prob.A @ x, np.full(n, -trust)]
        hi = [np.full(len(prob.b), np.inf), np.full(n, trust)]
        if rows is not None:
            c, l, u = rows(x)
            C.append(c), lo.append(l), hi.append(u)
        d = _step(H, g, np.concatenate(C), np.concatenate(lo), np.concatenate(hi))
        if d is None or np.abs(d).max() < 1e-6:
            break
        for t in (1.0, 0.5, 0.25):
            xt = restore(x + t * d)
            mt = merit(xt)
            if mt < m - 1e-15:
                x, m = xt, mt
                break
        else:
            trust /= 4.0
            if trust < 1e-4:
                break
            continue
        if t * np.abs(d).max() < 1e-5:
            break
    return x


# ------------------------------------------------------------------- the pelvis


def _pelvis_rows(which: str) -> tuple[np.ndarray, np.ndarray, Callable[[np.ndarray], np.ndarray]]:
    """(A, b, seq) for one pelvis dof's 3 free values: ``seq`` maps them (m, 3) to the 8
    keyframe values (m, 8); A x >= b keeps Figure 5's extrema with the margin and the joint
    limits."""
    zero = 0 if which == "y" else 2  # y is 0 at extended, z at passing

    def four(X: np.ndarray) -> np.ndarray:
        X = np.atleast_2d(X)
        out = np.insert(X, zero, 0.0, axis=1)
        return np.concatenate([out, -out], axis=1)

    spec = {"y": {2: "max", 6: "min"}, "z": {0: "max", 4: "min"}}[which]
    base = four(np.zeros(3))[0]
    unit = four(np.eye(3)) - base
    rows, bounds = [], []
    m = PELVIS_MARGIN_DEG
    for i in range(8):
        j = (i + 1) % 8
        nxt = next((j + s) % 8 for s in range(8) if (j + s) % 8 in spec)
        up = "max" in spec[nxt]
        a = unit[:, j] - unit[:, i] if up else unit[:, i] - unit[:, j]
        if np.abs(a).max() > 0:
            rows.append(a)
            bounds.append(m)
    lo, hi = skeleton.JOINT_LIMITS[f"pelvis.{which}"]
    for k in range(3):
        e = np.eye(3)[k]
        rows += [e, -e]
        bounds += [lo, -hi]
    return np.array(rows), np.array(bounds), four


def _fit_pelvis(rec: Recording, base: Mood, interp: str) -> dict[str, tuple[float, ...]]:
    out = {"y": tuple(base.pelvis_y), "z": tuple(base.pelvis_z)}
    for which in ("y", "z"):
        y = rec.curves.get(f"pelvis.{which}")
        if y is None:
            continue
        A, b, four = _pelvis_rows(which)
        zero = 0 if which == "y" else 2
        prior = np.delete(np.array(out[which], dtype=float), zero)

        def model(X: np.ndarray, four=four) -> np.ndarray:
            v = four(X)[:, :, None]
            s = None if interp == "linear" else fritsch_carlson(v)
            return _interp(v, s, rec.phase)[:, :, 0]

        prob = _Problem(model, y, prior, A, b)
        x = _solve(prob, _feasible(A, b, prior))
        out[which] = tuple(float(v) for v in np.insert(x, zero, 0.0))
    return out


def _feasible(A: np.ndarray, b: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The point nearest ``x`` with A x >= b."""
    d = solve_qp(np.eye(len(x)), np.zeros(len(x)), A, b - A @ x, np.full(len(b), np.inf))
    if d is None:
        raise RecordingError("the rules of the paper's Figure 5 leave no values to fit")
    return x + d


# --------------------------------------------------------------------- the legs


def _weight(curve: np.ndarray) -> float:
    """A recorded dof's weight in the leg fit: 1 / its standard deviation (at least
    ``MIN_SPREAD_DEG``), so each joint counts alike in its own range -- the ankle's 30 deg
    as much as the knee's 60 -- and no flat curve (a toe at 0) outweighs the others."""
    return _TYPICAL_SPREAD_DEG / max(float(np.std(curve)), MIN_SPREAD_DEG)


def _leg_model(rec: Recording, poses: Poses, interp: str) -> tuple[Callable, np.ndarray, list]:
    """The legs' recorded samples as a function of the fit's variables (m, 22)."""
    cols = [c for c in _LEG_COLUMNS if c in rec.curves]
    j = np.array([IDX[c] for c in cols])
    w = np.concatenate([np.full(len(rec.phase), _weight(rec.curves[c])) for c in cols])
    y = np.concatenate([rec.curves[c] for c in cols]) * w

    def model(X: np.ndarray) -> np.ndarray:
        tables = poses.tables(np.atleast_2d(X))
        s = None if interp == "linear" else slopes_of(tables)
        curves = _interp(tables[:, :, j], None if s is None else s[:, :, j], rec.phase)
        return curves.transpose(0, 2, 1).reshape(len(tables), -1) * w

    return model, y, cols


def _fit_legs(rec: Recording, mood: Mood, interp: str,
              p: Proportions) -> tuple[tuple[dict, dict], tuple[str, ...]]:
    """The leg values (support, airborne) nearest the recording under the rules, and the
    values the swing-foot rule moved (none when the plain fit keeps it)."""
    poses = Poses(mood)
    prior = start_values(mood, p)
    A, b = linear_rules(prior)
    model, y, _ = _leg_model(rec, poses, interp)
    prob = _Problem(model, y, prior, A, b)
    x0 = _feasible(A, b, prior)

    def gap_row(x: np.ndarray) -> tuple:
        h = 1e-4
        gap, _ = ground_gaps(np.vstack([x, x + h * np.eye(N_FREE)]), poses, p)
        row = ((gap[1:] - gap[0]) / h)[None] / GROUND_UNIT
        return row, np.array([-gap[0] / GROUND_UNIT]), np.array([-gap[0] / GROUND_UNIT])

    def ground_rows(x: np.ndarray) -> tuple:
        h = 1e-4
        gap, c = ground_gaps(np.vstack([x, x + h * np.eye(N_FREE)]), poses, p)
        C = np.concatenate([((gap[1:] - gap[0]) / h)[None], ((c[1:] - c[0]) / h).T]) / GROUND_UNIT
        lo = np.concatenate([[-gap[0]], GROUND_NEED - c[0]]) / GROUND_UNIT
        hi = np.concatenate([[-gap[0]], np.full(len(GROUND_NEED), np.inf)]) / GROUND_UNIT
        return C, lo, hi

    def gap_price(x: np.ndarray) -> float:
        gap, _ = ground_gaps(x[None], poses, p)
        return 1e4 * abs(float(gap[0])) / GROUND_UNIT

    def ground_price(x: np.ndarray) -> float:
        gap, c = ground_gaps(x[None], poses, p)
        broken = abs(float(gap[0])) + float(np.maximum(GROUND_NEED - c[0], 0).sum())
        return 1e4 * broken / GROUND_UNIT

    def restore(x: np.ndarray) -> np.ndarray:
        return _exact_rear_hip(x, mood, p)

    x = _solve(prob, x0, gap_row, gap_price, restore)
    if _keeps_ground(x, mood, p):
        return leg_values(x), ()
    plain = x
    x = _solve(prob, x, ground_rows, ground_price, restore)
    moves = tuple(f"{dof} ({leg} leg) at {KEYFRAMES[k]}: {plain[i]:.1f} -> {x[i]:.1f}"
                  for i, (leg, dof, k) in enumerate(FREE_VALUES)
                  if i != REAR_HIP and abs(x[i] - plain[i]) > 0.05)
    return leg_values(x), moves


def _exact_rear_hip(x: np.ndarray, mood: Mood, p: Proportions) -> np.ndarray:
    """The rear hip at the root of "both feet on the ground" nearest its fitted value."""
    roots = rear_thigh_roots(*leg_values(x), mood, p, bisections=40)
    if roots:
        x = x.copy()
        x[REAR_HIP] = min(roots, key=lambda r: abs(r - x[REAR_HIP]))
    return x


def _keeps_ground(x: np.ndarray, mood: Mood, p: Proportions) -> bool:
    """The walk of these leg values on the human body, with either interpolation, keeps
    every rule, and its swing foot clears the ground by the body fit's margin (as the
    shipped moods do: so that a body a little different needs no fit either)."""
    from biped.synthesis.bodyfit import meets_margins
    from biped.synthesis.walk import build_walk

    s, a = _written_legs(*leg_values(x), mood, p)
    m = replace(mood, support=MappingProxyType(s), airborne=MappingProxyType(a))
    try:
        for interp in ("linear", "smooth"):
            ks = build_walk(m, p, interp=interp).keyframes
    except InputError:
        return False
    return meets_margins(ks.support, ks.airborne, m, p)


# ------------------------------------------------------------------ the result


def _rounded(values: Mapping[str, tuple], leg: str) -> dict[str, tuple[float | None, ...]]:
    """One leg's values as a mood file gives them: to 0.1 deg, the derived ones ~."""
    from biped.synthesis.mood import DERIVED

    out = {}
    for dof in LEG_DOFS:
        if dof == "toe.x":
            out[dof] = {"support": (0.0, 0.0, 0.0, None), "airborne": (None, 0.0, 0.0, 0.0)}[leg]
            continue
        out[dof] = tuple(None if (leg, dof, k) in DERIVED else round(float(v), 1)
                         for k, v in enumerate(values[dof]))
    return out


def _written_legs(sup: Mapping[str, tuple], air: Mapping[str, tuple], mood: Mood,
                  p: Proportions) -> tuple[dict, dict]:
    """The leg values as the mood file gives them: to 0.1 deg, the derived ones ``~``; the
    rear hip at extended ``~`` when the rule's own choice (the root nearest upright) is the
    fitted one, else that root to 1e-7 deg (the rules' tolerance is 1e-6)."""
    s, a = _rounded(sup, "support"), _rounded(air, "airborne")
    m = replace(mood, support=MappingProxyType(s), airborne=MappingProxyType(a))
    from biped.synthesis.keyframes import derive_legs

    full_s, full_a, _ = derive_legs(m, p)
    roots = rear_thigh_roots(full_s, full_a, m, p)
    if roots:
        best = min(roots, key=lambda r: abs(r - air["thigh.x"][0]))
        if best != roots[0]:
            a["thigh.x"] = (round(best, 7),) + a["thigh.x"][1:]
    return s, a


def curve_stats(walk_angles: np.ndarray, rec: Recording) -> tuple[JointFit, ...]:
    """RMS residual and r of the walk's angles (N, 55) at the recording's phases against
    every recorded joint group."""
    out = []
    for name, dofs in JOINT_GROUPS:
        have = [d for d in dofs if d in rec.curves]
        if not have:
            continue
        y = np.concatenate([rec.curves[d] for d in have])
        f = np.concatenate([walk_angles[:, IDX[d]] for d in have])
        rms = float(np.sqrt(np.mean((f - y) ** 2)))
        r = None
        if np.ptp(y) > 1e-9 and np.ptp(f) > 1e-9:
            r = float(np.corrcoef(f, y)[0, 1])
        out.append(JointFit(name, rms, r, len(y)))
    return tuple(out)


def fit_mood(rec: Recording, base: Mood, *, interp: str = "linear",
             name: str = "fitted") -> MoodFit:
    """The mood nearest the recording under the paper's rules (see the module's
    docstring), for the human body; what the recording lacks is ``base``'s."""
    from biped.synthesis.walk import build_walk

    p = load_proportions("human")
    pelvis = _fit_pelvis(rec, base, interp)
    mood = replace(base, name=name, pelvis_y=tuple(round(v, 1) for v in pelvis["y"]),
                   pelvis_z=tuple(round(v, 1) for v in pelvis["z"]))
    moves: tuple[str, ...] = ()
    if any(c in rec.curves for c in _LEG_COLUMNS):
        (sup, air), moves = _fit_legs(rec, mood, interp, p)
        s, a = _written_legs(sup, air, mood, p)
        mood = replace(mood, support=MappingProxyType(s), airborne=MappingProxyType(a))
    posture = dict(base.posture)
    for dof in POSTURE_DOFS:
        if dof in rec.curves:
            lo, hi = skeleton.JOINT_LIMITS[dof]
            posture[dof] = round(float(np.clip(np.mean(rec.curves[dof]), lo, hi)), 1)
    mood = replace(mood, posture=MappingProxyType(posture))
    if rec.cycle_s is not None:
        mood = replace(mood, cycle_s=round(float(np.clip(rec.cycle_s, 0.2, 5.0)), 3),
                       double_support=None)
    walk = build_walk(mood, p, interp=interp)  # the rules: a RuleError here is a bug's
    return MoodFit(mood, interp, curve_stats(walk.angles_at(rec.phase), rec), moves, rec,
                   base.posture)


# ------------------------------------------------------------------ the mood file


def _fmt(v: float | None) -> str:
    if v is None:
        return "~"
    text = f"{v:.7f}".rstrip("0")
    return text + "0" if text.endswith(".") else text


def _four_text(values) -> str:
    return "[" + ", ".join(_fmt(v) for v in values) + "]"


def _stats_line(j: JointFit) -> str:
    r = "r   n/a" if j.r is None else f"r {j.r:5.3f}"
    return f"#   {j.name:<28} RMS {j.rms:5.2f} deg  {r}  ({j.samples} samples)"


_ALWAYS_SHOWN = {name for name, _ in JOINT_GROUPS[:6]}  # the legs and the pelvis


def report_lines(fit: MoodFit) -> list[str]:
    """Per recorded joint, how the fitted walk follows the recording: the legs and the
    pelvis, and the posture dofs that move or are not 0 (a recording of every dof need not
    list the clavicles' zeros)."""
    def shown(j: JointFit) -> bool:
        return (j.name in _ALWAYS_SHOWN or j.r is not None or j.rms > 0.05
                or abs(fit.mood.posture.get(j.name, 0.0)) > 0.05)

    return [_stats_line(j) for j in fit.joints if shown(j)]


def mood_text(fit: MoodFit, *, base: str, description: str) -> str:
    """The fitted mood as a mood file: the values the recording decides, ``base`` for the
    rest, and comments that say where they come from and how well they fit."""
    rec, m = fit.recording, fit.mood
    cycles = f"{rec.cycles:g} cycle{'' if rec.cycles == 1 else 's'}"
    timing = f", cycle {rec.cycle_s:.3f} s" if rec.cycle_s is not None else ", no times"
    lines = [f"# Fitted by `biped fit-mood` to {rec.source}: {len(rec.phase)} samples over "
             f"{cycles}{timing}.",
             "# Least squares under the paper's rules (biped/synthesis/fit.py), for "
             f"{fit.interp} interpolation",
             f"# between the keyframes (play it with --interp {fit.interp}); what the "
             f"recording lacks is {base}'s."]
    if rec.notes:
        lines.append("# The recording says of itself:")
        lines += [f"#   {n}" if n else "#" for n in rec.notes]
    lines.append("# The fitted walk against the recording, per joint (both legs pooled):")
    lines += report_lines(fit)
    if fit.ground_moves:
        lines.append(f"# {len(fit.ground_moves)} leg values moved from the plain fit so that "
                     "the swing foot clears the ground")
        lines.append("# (the paper's walk has no double support: the rear foot lifts at once).")
    lines.append(f"description: {_yaml_line(description)}")
    lines.append(f"base: {base}")
    if rec.cycle_s is not None:
        lines.append(f"cycle_s: {m.cycle_s:.3f}")
    if any(c in rec.curves for c in _LEG_COLUMNS):
        for leg in ("support", "airborne"):
            lines.append(f"{leg}:              # [extended, recoil, passing, anticipation]"
                         if leg == "support" else f"{leg}:")
            for dof in LEG_DOFS[:3]:
                lines.append(f"  {dof}: {_four_text(m.leg(leg)[dof])}")
    pelvis = [k for k in ("y", "z") if f"pelvis.{k}" in rec.curves]
    if pelvis:
        lines.append("pelvis:")
        for k in pelvis:
            lines.append(f"  {k}: {_four_text(m.pelvis_y if k == 'y' else m.pelvis_z)}")
    posture = [d for d in POSTURE_DOFS if d in rec.curves
               and abs(m.posture.get(d, 0.0) - fit.base_posture.get(d, 0.0)) > 0.05]
    if posture:
        lines.append("posture:")
        lines += [f"  {d}: {_fmt(m.posture[d])}" for d in posture]
    return "\n".join(lines) + "\n"


def _yaml_line(text: str) -> str:
    """One line of text as a YAML scalar (quoted when YAML would read it otherwise)."""
    import json

    plain = text and text.strip() == text and not any(c in text for c in ":#{}[],&*!|>'\"%@`")
    return text if plain and text[0].isalpha() else json.dumps(text)


# ------------------------------------------------------- a mood moved with its base


def shift_mood(mood: Mood, old_base: Mood, new_base: Mood) -> MoodFit:
    """``mood`` as a difference from its base (Unuma, Anjyo & Takeuchi 1995): every leg and
    pelvis value it gives moved by what ``old_base`` -> ``new_base`` moved the same value,
    then the nearest values (in the curves' least squares) that keep every rule; posture,
    hands, cycle and the values it derives stay its own."""
    def moved(mine, old, new):
        return tuple(None if v is None or o is None or n is None else v + (n - o)
                     for v, o, n in zip(mine, old, new))

    legs = {leg: MappingProxyType({d: moved(mood.leg(leg)[d], old_base.leg(leg)[d],
                                            new_base.leg(leg)[d]) for d in LEG_DOFS})
            for leg in ("support", "airborne")}
    target = replace(mood, support=legs["support"], airborne=legs["airborne"],
                     pelvis_y=moved(mood.pelvis_y, old_base.pelvis_y, new_base.pelvis_y),
                     pelvis_z=moved(mood.pelvis_z, old_base.pelvis_z, new_base.pelvis_z))
    from biped.synthesis.keyframes import solve_keyframes

    table = solve_keyframes(target, load_proportions("human"), arms=False).values
    phase = np.arange(64) / 64.0
    cols = _LEG_COLUMNS + ("pelvis.y", "pelvis.z")
    j = [IDX[c] for c in cols]
    curves = _interp(table[None][:, :, j], None, phase)[0]
    rec = Recording(f"{mood.name} moved with its base", phase,
                    {c: curves[:, i] for i, c in enumerate(cols)}, None, 1.0)
    return fit_mood(rec, target, name=mood.name)
