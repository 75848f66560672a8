"""Does a mood play on a robot, and if not, which of the mood file's values to change.

    track = plan_mood(mood, body, config, factors)        # the robot gait, as play plans it
    err = refusal(mood, body, config, factors, planning_error, robot="ROBOTIS OP3")

The robot gait turns a mood into gait parameters (:func:`~biped.gait.moodgait.params_from`
of its figures) and plans a track from them; the planner's refusals name its own
parameters (``stride_m``, ``stop_s``), which a mood file has no key for.  :func:`refusal`
says it in the file's keys instead: it plans the mood with one of its own values at a
time put back to its base's; a value whose return makes the mood play is the one to
change, and bisecting between the base's value and the file's finds how far it may go
(as planned: the same planning play does).  ``biped moods --check`` and ``biped play``
both say a refused mood with it, in the same words.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Callable

import numpy as np

from biped.errors import InputError, MoodError

__all__ = ["plan_mood", "refusal", "refuse_schedule", "Change", "base_of", "BISECT_STEPS"]

#: halvings of the interval between the base's value and the file's (1/32 of it)
BISECT_STEPS = 5


def plan_mood(mood, body, config, factors, label: str | None = None):
    """The robot gait of ``mood`` on ``body`` as ``biped play`` plans it (one entry, until
    stopped: the start, the cycle and both stops); raises InputError (GaitPlanError) if the
    planner or the track's limits refuse it."""
    from biped.gait import GaitTrack, TrackEntry
    from biped.gait.moodgait import mood_figures, params_from

    p = params_from(mood_figures(mood, body, config), body, factors)
    return GaitTrack(body, [TrackEntry(p, None, label or mood.name)], config=config)


def _plays(mood, body, config, factors) -> bool:
    try:
        plan_mood(mood, body, config, factors)
    except (InputError, np.linalg.LinAlgError):
        return False
    return True


def base_of(mood) -> "object | None":
    """The mood a file's ``base:`` names (normal when it names none), None for normal
    itself, a blend or a mood that is not a file."""
    from biped.synthesis import mood as moods

    if mood.file is None or ":" in mood.name:
        return None
    path = Path(mood.file)
    if not path.is_file():
        return None
    data, _ = moods._read_mood_file(path)
    spec = data.get("base", None if path.stem == "normal" else "normal")
    if not isinstance(spec, str):
        return None
    return moods._resolve(moods._mood_path(spec, relative_to=path.parent))


@dataclass(frozen=True)
class Change:
    """One of the file's values, moved ``w`` of the way from its base's (0) to its own (1)."""

    key: str  # the file's key path: "cycle_s", "airborne.shin.x", "posture.head.x"
    base: object
    own: object

    def value(self, w: float):
        def mix(x, y):
            if isinstance(x, tuple):
                return tuple(mix(a, b) for a, b in zip(x, y))
            if x is None or y is None:
                return x if w == 0.0 else y
            return x + w * (y - x)

        return mix(self.base, self.own)

    def apply(self, mood, w: float):
        v = self.value(w)
        head, _, rest = self.key.partition(".")
        if head in ("cycle_s", "double_support"):
            return dataclasses.replace(mood, **{head: v})
        if head in ("support", "airborne", "hands"):
            return dataclasses.replace(mood, **{head: MappingProxyType(
                {**getattr(mood, head), rest: v})})
        if head == "pelvis":
            return dataclasses.replace(mood, **{f"pelvis_{rest}": v})
        return dataclasses.replace(mood, posture=MappingProxyType({**mood.posture, rest: v}))

    def text(self, w: float) -> str:
        return _show(self.value(w), self.key)


def _show(v, key: str) -> str:
    """A value as the file writes it, with its unit (degrees but for the cycle, the double
    support's share and the hands' arm lengths)."""
    plain = key in ("cycle_s", "double_support") or key.startswith("hands")
    return _text(v, key) + ("" if plain else " deg")


def _text(v, key: str) -> str:
    if isinstance(v, tuple):
        return "[" + ", ".join(_text(x, key) for x in v) + "]"
    if v is None:
        return "~"
    if key == "cycle_s":
        return f"{v:.2f} s"
    if key.startswith("hands") or key == "double_support":
        return f"{v:.3f}".rstrip("0").rstrip(".")
    return f"{v:.1f}"


def _changes(mood, base) -> list[Change]:
    """The values the mood's own file sets that differ from its base's, in file order."""
    out = []
    own = {k for k, (f, _) in mood.origin.items() if f == mood.file}
    cands = [("cycle_s", base.cycle_s, mood.cycle_s),
             ("double_support", base.double_support, mood.double_support)]
    for leg in ("support", "airborne"):
        cands += [(f"{leg}.{d}", getattr(base, leg)[d], getattr(mood, leg)[d])
                  for d in getattr(mood, leg)]
    cands += [("pelvis.y", base.pelvis_y, mood.pelvis_y), ("pelvis.z", base.pelvis_z, mood.pelvis_z)]
    cands += [(f"hands.{a}", base.hands[a], mood.hands[a]) for a in mood.hands]
    cands += [(f"posture.{d}", base.posture.get(d, 0.0), v) for d, v in mood.posture.items()]
    for key, b, m in cands:
        if b == m or not any(k == key or k.startswith((key + ".", key + "[")) for k in own):
            continue
        if key == "double_support" and m is None:
            continue
        if key == "double_support" and b is None:
            b = base.double_support_share
        out.append(Change(key, b, m))
    return sorted(out, key=lambda c: mood.where(c.key)[1] or 0)


def _why(err: BaseException, label: str) -> str:
    """The planner's reason without its own advice (which names its parameters)."""
    text = getattr(err, "message", None) or str(err)
    for prefix in (f"{label}: ", f"{Path(label).name}: "):
        if text.startswith(prefix):
            text = text[len(prefix):]
    return text.split("; ")[0]


def refusal(mood, body, config, factors, err: BaseException, *, robot: str,
            label: str | None = None, say: Callable[[str], None] | None = None) -> InputError:
    """The error to give for ``mood`` refused by the robot gait with ``err``: in the mood
    file's keys, the value to change and how far it may go (found by planning, see the
    module); ``err`` itself when the mood has no file of its own to point into."""
    label = label or mood.name
    why = _why(err, label)
    base = base_of(mood)
    if base is None:
        return err if isinstance(err, InputError) else InputError(str(err), key="mood")
    changes = _changes(mood, base)
    if say is not None and changes:
        say(f"gait: {Path(mood.file).name} does not play on {robot} ({why}); planning its "
            "values nearer its base's to say which to change")
    for ch in changes:
        if not _plays(ch.apply(mood, 0.0), body, config, factors):
            continue
        good, bad = 0.0, 1.0
        for _ in range(BISECT_STEPS):
            mid = (good + bad) / 2
            if _plays(ch.apply(mood, mid), body, config, factors):
                good = mid
            else:
                bad = mid
        file, line = mood.where(ch.key)
        if isinstance(ch.own, float) and isinstance(ch.base, float):
            side = "at most" if ch.own > ch.base else "at least"
            valid = (f"{side} {_show(_toward(ch.value(good), ch.base, ch.key), ch.key)} "
                     f"(from {base.name}'s {_show(ch.base, ch.key)} to there, it plays)")
        else:
            valid = (f"nearer {base.name}'s {ch.text(0.0)}: {ch.text(good)} plays "
                     f"({good:.2f} of the way from {base.name}'s to these)")
        return MoodError(f"{ch.text(1.0)} does not play on {robot} (the robot gait: {why}); "
                         f"valid: {valid}", file=file, line=line, key=ch.key)
    file = mood.file
    if changes and _plays(base, body, config, factors):
        keys = ", ".join(c.key for c in changes)
        return MoodError(f"does not play on {robot} (the robot gait: {why}), and no one of "
                         f"its values ({keys}) alone makes it; valid: values nearer "
                         f"{base.name}'s, which plays", file=file, key="mood")
    return MoodError(f"does not play on {robot} (the robot gait: {why}), nor does its base "
                     f"{base.name}", file=file, key="base")


def _toward(v: float, base: float, key: str) -> float:
    """``v`` rounded toward ``base`` at the precision it is shown with."""
    q = 100.0 if key == "cycle_s" else (1000.0 if key == "double_support" else 10.0)
    return (np.floor(v * q) if v > base else np.ceil(v * q)) / q


def refuse_schedule(entries, body, config, factors, err: BaseException, *,
                    say: Callable[[str], None] | None = None) -> InputError:
    """:func:`refusal` for the first of a schedule's moods (spec, cycles) that does not play
    alone; ``err`` when each plays alone (the change between them is what is refused)."""
    from biped.synthesis.mood import load_mood

    moods = [(spec, load_mood(spec)) for spec, _ in entries]
    for spec, mood in moods:
        if len(moods) == 1 or not _plays(mood, body, config, factors):
            return refusal(mood, body, config, factors, err, robot=config.name, label=spec,
                           say=say)
    return err if isinstance(err, InputError) else InputError(str(err), key="mood")
