"""Moods: YAML files of the few numbers that make a walk tired, bored, brisk ...

A mood gives the values of the paper's four keyframes (extended, recoil, passing,
anticipation) for the leg dofs of its Figure 5, for the *support* leg (the one that touched
down at extended) and the *airborne* leg, in clinical degrees; the pelvis obliquity and
rotation at the same keyframes; the hand target of each arm at each keyframe; a constant
torso and head posture; and the cycle duration.  The second half of the cycle is the first
with the legs (and arms) swapped and the pelvis mirrored, so four keyframes say it all.

File layout (every key optional: a mood inherits from ``normal`` unless it names another
``base``, and overrides only what it gives)::

    description: one line
    base: normal              # a mood name or a path relative to this file
    cycle_s: 1.10             # cycle duration for human proportions, seconds; other
                              # proportions scale it by sqrt(leg length / human leg length)
    support:                  # lists are [extended, recoil, passing, anticipation]
      thigh.x: [19.3, 17.2, 6.9, -10.0]
      shin.x: [0.5, 17.3, 7.9, 12.5]
      heel.x: [1.0, ~, ~, 7.3]    # ~ : derived by the rules (here: the support foot flat)
    airborne:
      thigh.x: [~, -18.2, 18.3, 26.9]
      shin.x: {passing: 66}   # a mapping changes only the keyframes it names
      heel.x: [4.4, -13.8, 5.2, 6.3]
    pelvis:
      y: [0, 2.0, 2.2, 0.5]   # obliquity (+ right hip higher); 0 at extended
      z: [4.4, 3.4, 0, -1.1]  # rotation (+ right hip ahead); 0 at passing
    hands:                    # hand point relative to the shoulder, chest frame, in arm
      right: [[-0.17, 0, -0.98], ...]  # lengths (x forward, y left, z up), 4 keyframes
      left: [...]
    posture:                  # constant angles of torso, head, clavicles, hands
      abdomen.x: 5
    for_proportions:          # the keyframe values depend on the body (the paper says so):
      op3:                    # overrides used when the walk is built for these proportions
        airborne: {shin.x: [24, 52, 95, 46]}

Entries that the rules of the paper's section 4 determine may be left ``~`` (or out):
the support heel at recoil and passing (foot flat), the support toe (0, then flat at
anticipation), the airborne toe (flat at extended, then 0), and the airborne thigh at
extended (both feet on the ground: the rear hip extends as far as the stride needs -- the
paper's "only the stride length is free" at extended).  A value given there must agree
with the rule.  The rules themselves are checked by :func:`biped.synthesis.keyframes.solve_keyframes`
when a walk is built; this module checks names, numbers and joint limits.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

import yaml

from biped.synthesis import skeleton
from biped.errors import MoodError

__all__ = ["Mood", "load_mood", "list_moods", "blend", "MOOD_DIR", "KEYFRAMES", "LEG_DOFS",
           "POSTURE_DOFS", "DERIVED", "mood_names"]

MOOD_DIR = Path(__file__).with_name("moods")
KEYFRAMES: tuple[str, ...] = ("extended", "recoil", "passing", "anticipation")
LEG_DOFS: tuple[str, ...] = ("thigh.x", "shin.x", "heel.x", "toe.x")
ARMS: tuple[str, ...] = ("right", "left")
TOP_KEYS = ("description", "base", "cycle_s", "support", "airborne", "pelvis", "hands", "posture")

# (leg, dof, keyframe index) entries the rules derive when left out.
DERIVED: frozenset[tuple[str, str, int]] = frozenset({
    ("support", "heel.x", 1), ("support", "heel.x", 2), ("support", "toe.x", 3),
    ("airborne", "toe.x", 0), ("airborne", "thigh.x", 0),
})
# Defaults when a toe list is left out: 0 where Figure 5 says 0.
_TOE_DEFAULT = {"support": (0.0, 0.0, 0.0, None), "airborne": (None, 0.0, 0.0, 0.0)}

_SYNTH_PARTS = {"thigh", "shin", "heel", "toe", "upper_arm", "forearm", "pelvis"}
POSTURE_DOFS: tuple[str, ...] = tuple(
    d for d in skeleton.DOFS
    if d.split(".")[0].replace("left_", "").replace("right_", "") not in _SYNTH_PARTS)

Origin = tuple[str | None, int | None]  # (file, line) a value came from


@dataclass(frozen=True)
class Mood:
    """A mood, fully resolved (inheritance applied).  Angles in clinical degrees.

    ``support``/``airborne`` map each of LEG_DOFS to 4 values (None = derived by a rule);
    ``pelvis_y``/``pelvis_z`` have 4 values; ``hands`` maps "right"/"left" to 4 targets
    (x, y, z) in arm lengths; ``posture`` maps POSTURE_DOFS to constant degrees;
    ``origin`` maps a key path ("support.shin.x[2]") to the (file, line) it came from.
    """

    name: str
    description: str
    cycle_s: float
    support: Mapping[str, tuple[float | None, ...]]
    airborne: Mapping[str, tuple[float | None, ...]]
    pelvis_y: tuple[float, ...]
    pelvis_z: tuple[float, ...]
    hands: Mapping[str, tuple[tuple[float, float, float], ...]]
    posture: Mapping[str, float]
    file: str | None = None
    origin: Mapping[str, Origin] = field(default_factory=dict, compare=False, repr=False)
    proportions_set: str | None = None
    recipe: tuple = field(default=(), compare=False, repr=False)

    def for_proportions(self, pset: str | None) -> "Mood":
        """This mood with the ``for_proportions`` overrides of the proportion set ``pset``
        (the keyframe values depend on the body's proportions; a mood may tune them)."""
        if pset == self.proportions_set or not self.recipe:
            return self
        if self.recipe[0] == "file":
            m = _resolve(Path(self.recipe[1]), pset)
            return replace(m, name=self.name)
        _, a, b, w = self.recipe
        return blend(a.for_proportions(pset), b.for_proportions(pset), w, name=self.name)

    def leg(self, which: str) -> Mapping[str, tuple[float | None, ...]]:
        return self.support if which == "support" else self.airborne

    def where(self, key: str) -> Origin:
        """(file, line) of a key path, or of its nearest parent known."""
        k = key
        while k:
            if k in self.origin:
                return self.origin[k]
            k = re.sub(r"(\[\d+\]|\.[^.\[]*)$", "", k) if ("." in k or "[" in k) else ""
        return (self.file, None)


# ---------------------------------------------------------------------------- YAML


def _read_yaml(path: Path) -> tuple[Any, dict[str, int]]:
    """Parsed YAML plus a map from key path to 1-based line."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise MoodError(f"cannot read mood file: {err.strerror or err}", file=str(path)) from None
    except UnicodeDecodeError as err:
        raise MoodError(f"not UTF-8 text (byte {err.start}); valid: a YAML file in UTF-8",
                        file=str(path)) from None
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        problem = getattr(err, "problem", None) or str(err).splitlines()[0]
        raise MoodError(f"malformed YAML: {problem}", file=str(path),
                        line=None if mark is None else mark.line + 1) from None
    lines: dict[str, int] = {}
    constructor = yaml.SafeLoader(text)

    def walk(n: Any, key: str) -> Any:
        if key:
            lines[key] = n.start_mark.line + 1
        if isinstance(n, yaml.MappingNode):
            out, key_line = {}, {}
            for k, v in n.value:
                kk = constructor.construct_object(k, deep=True)
                if kk in out:  # YAML keeps the last silently; a mood must not
                    raise MoodError(f"duplicate key (first on line {key_line[kk]}); valid: each "
                                    "key once", file=str(path), line=k.start_mark.line + 1,
                                    key=f"{key}.{kk}" if key else str(kk))
                key_line[kk] = k.start_mark.line + 1
                out[kk] = walk(v, f"{key}.{kk}" if key else str(kk))
                lines.setdefault(f"{key}.{kk}" if key else str(kk), k.start_mark.line + 1)
            return out
        if isinstance(n, yaml.SequenceNode):
            return [walk(v, f"{key}[{i}]") for i, v in enumerate(n.value)]
        return constructor.construct_object(n, deep=True)

    try:
        data = {} if node is None else walk(node, "")
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        raise MoodError(f"malformed YAML: {getattr(err, 'problem', err)}", file=str(path),
                        line=None if mark is None else mark.line + 1) from None
    finally:
        constructor.dispose()
    if not isinstance(data, dict):
        raise MoodError("a mood file must be a mapping of keys (description, base, cycle_s, "
                        "support, airborne, pelvis, hands, posture)", file=str(path), line=1)
    return data, lines


# ----------------------------------------------------------------- raw -> resolved


class _Ctx:
    def __init__(self, file: str, lines: Mapping[str, int], prefix: str = ""):
        self.file, self.lines, self.prefix = file, lines, prefix
        self.beyond: list[MoodError] = []  # values beyond a joint limit, reported together

    def raise_beyond(self) -> None:
        """Every value beyond its joint limit in one error: the first names file, line and
        key; the others follow with their own key and line."""
        if not self.beyond:
            return
        first, rest = self.beyond[0], self.beyond[1:]
        more = "".join(f"; also {e.key} (line {e.line}): {e.message}" for e in rest)
        raise MoodError(first.message + more, file=first.file, line=first.line, key=first.key)

    def err(self, key: str, message: str) -> MoodError:
        key = self.prefix + key
        k = key
        while k and k not in self.lines:
            k = re.sub(r"(\[\d+\]|\.[^.\[]*)$", "", k)
        return MoodError(message, file=self.file, line=self.lines.get(k), key=key)

    def number(self, v: Any, key: str, *, allow_none: bool = False) -> float | None:
        if v is None and allow_none:
            return None
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            what = "a number" + (" or ~ (derived by the rules)" if allow_none else "")
            raise self.err(key, f"{v!r} is not valid; valid: {what}")
        return float(v)


def _four(ctx: _Ctx, value: Any, key: str, base: tuple | None, allow_none: Any,
          conv=None) -> tuple:
    """A keyframe list of 4, or a mapping keyframe -> value merged onto ``base``."""
    conv = conv or (lambda v, k, i: ctx.number(v, k, allow_none=allow_none(i)))
    if isinstance(value, list):
        if len(value) != 4:
            raise ctx.err(key, f"has {len(value)} values; valid: 4, for "
                               + ", ".join(KEYFRAMES))
        return tuple(conv(v, f"{key}[{i}]", i) for i, v in enumerate(value))
    if isinstance(value, dict):
        out = list(base) if base is not None else [None] * 4
        for kf, v in value.items():
            if kf not in KEYFRAMES:
                raise ctx.err(f"{key}.{kf}", f"unknown keyframe {kf!r}; valid: "
                                             + ", ".join(KEYFRAMES))
            i = KEYFRAMES.index(kf)
            out[i] = conv(v, f"{key}.{kf}", i)
        if base is None and any(o is None for i, o in enumerate(out) if not allow_none(i)):
            raise ctx.err(key, "needs a value at every keyframe (" + ", ".join(KEYFRAMES) + ")")
        return tuple(out)
    raise ctx.err(key, f"must be a list of 4 values ({', '.join(KEYFRAMES)}) or a mapping "
                       "keyframe: value")


def _check_limit(ctx: _Ctx, dof: str, v: float | None, key: str) -> None:
    if v is None:
        return
    lo, hi = skeleton.JOINT_LIMITS[dof]
    if not lo <= v <= hi:
        ctx.beyond.append(ctx.err(key, f"{v:g} deg is beyond the joint limit of {dof}; valid: "
                                       f"{lo:g}..{hi:g}"))


def _resolve(path: Path, pset: str | None = None, stack: tuple[str, ...] = ()) -> Mood:
    """The mood of a file, inheritance applied, for the proportion set ``pset`` (its
    ``for_proportions.<pset>`` overrides applied last, on top of the base's own)."""
    path = path.resolve()
    if str(path) in stack:
        raise MoodError("inheritance loop: " + " -> ".join(stack + (str(path),)), file=str(path))
    data, lines = _read_yaml(path)
    ctx = _Ctx(str(path), lines)
    for k in data:
        if k not in TOP_KEYS + ("for_proportions",):
            raise ctx.err(str(k), f"unknown key {k!r}; valid: " + ", ".join(TOP_KEYS)
                          + ", for_proportions")
    name = path.stem
    base_spec = data.get("base", None if name == "normal" else "normal")
    if base_spec is not None:
        if not isinstance(base_spec, str):
            raise ctx.err("base", "must be a mood name or a path to a mood file")
        base = _resolve(_mood_path(base_spec, relative_to=path.parent, ctx=ctx, key="base"),
                        pset, stack + (str(path),))
    else:
        base = None
    mood = _apply(ctx, data, base, name, str(path))
    variants = data.get("for_proportions", {}) or {}
    if not isinstance(variants, dict):
        raise ctx.err("for_proportions", "must be a mapping proportion-set: overrides")
    from biped.synthesis.proportions import PROPORTION_NAMES

    for set_name, sub in variants.items():
        if set_name not in PROPORTION_NAMES:
            raise ctx.err(f"for_proportions.{set_name}", f"unknown proportion set "
                          f"{set_name!r}; valid: {', '.join(PROPORTION_NAMES)}")
        if not isinstance(sub, dict):
            raise ctx.err(f"for_proportions.{set_name}", "must be a mapping of overrides")
        for k in sub:
            if k not in TOP_KEYS[2:]:
                raise ctx.err(f"for_proportions.{set_name}.{k}", f"unknown key {k!r}; valid: "
                              + ", ".join(TOP_KEYS[2:]))
        if set_name == pset:
            mood = _apply(_Ctx(str(path), lines, f"for_proportions.{set_name}."), sub, mood,
                          name, str(path))
    return replace(mood, proportions_set=pset, recipe=("file", str(path)))


def _apply(ctx: _Ctx, data: Mapping[str, Any], base: Mood | None, name: str,
           file: str) -> Mood:
    """``base`` with the keys of ``data`` applied (lists replace, mappings merge)."""
    lines = {k[len(ctx.prefix):]: v for k, v in ctx.lines.items() if k.startswith(ctx.prefix)}
    origin: dict[str, Origin] = dict(base.origin) if base else {}

    def note(key: str) -> None:
        for k, ln in lines.items():
            if k == key or k.startswith(key + ".") or k.startswith(key + "["):
                origin[ctx.prefix + k] = (ctx.file, ln)

    description = data.get("description", "" if base is None else base.description)
    if not isinstance(description, str):
        raise ctx.err("description", "must be one line of text")
    if "cycle_s" in data:
        cycle = ctx.number(data["cycle_s"], "cycle_s")
        if not 0.2 <= cycle <= 5.0:
            raise ctx.err("cycle_s", f"{cycle:g} s is out of range; valid: 0.2..5 s")
        note("cycle_s")
    elif base is not None:
        cycle = base.cycle_s
    else:
        cycle = 1.1

    legs: dict[str, dict[str, tuple]] = {}
    for leg in ("support", "airborne"):
        raw = data.get(leg, {})
        if not isinstance(raw, dict):
            raise ctx.err(leg, "must be a mapping dof: [4 values], dofs: " + ", ".join(LEG_DOFS))
        cur = dict(base.leg(leg)) if base else {}
        for dof, value in raw.items():
            key = f"{leg}.{dof}"
            if dof not in LEG_DOFS:
                raise ctx.err(key, f"unknown degree of freedom {dof!r} for the {leg} leg; "
                                   "valid: " + ", ".join(LEG_DOFS))
            allow = lambda i, leg=leg, dof=dof: (leg, dof, i) in DERIVED  # noqa: E731
            cur[dof] = _four(ctx, value, key, cur.get(dof), allow)
            for i, v in enumerate(cur[dof]):
                _check_limit(ctx, f"right_{dof}", v, f"{key}[{i}]")
            note(key)
        cur.setdefault("toe.x", _TOE_DEFAULT[leg])
        missing = [d for d in LEG_DOFS if d not in cur]
        if missing:
            raise ctx.err(leg, f"missing {', '.join(missing)}; every mood needs "
                               + ", ".join(LEG_DOFS[:3]) + " (directly or from its base)")
        legs[leg] = cur

    pelvis = data.get("pelvis", {})
    if not isinstance(pelvis, dict):
        raise ctx.err("pelvis", "must be a mapping with y and z (4 values each)")
    pel = {"y": base.pelvis_y if base else None, "z": base.pelvis_z if base else None}
    for k, v in pelvis.items():
        if k not in ("y", "z"):
            raise ctx.err(f"pelvis.{k}", f"unknown key {k!r}; valid: y (obliquity), z (rotation);"
                                         " pelvis.x stays 0 (Figure 5)")
        pel[k] = _four(ctx, v, f"pelvis.{k}", pel[k], lambda i: False)
        for i, x in enumerate(pel[k]):
            _check_limit(ctx, f"pelvis.{k}", x, f"pelvis.{k}[{i}]")
        note(f"pelvis.{k}")
    for k in ("y", "z"):
        if pel[k] is None:
            raise ctx.err("pelvis", f"missing pelvis.{k} (4 values)")

    hands_raw = data.get("hands", {})
    if not isinstance(hands_raw, dict):
        raise ctx.err("hands", "must be a mapping right/left: [4 targets [x, y, z]]")
    hands = {a: (base.hands[a] if base else None) for a in ARMS}

    def triple(v: Any, key: str, i: int) -> tuple[float, float, float]:
        if not isinstance(v, list) or len(v) != 3:
            raise ctx.err(key, f"{v!r} is not a target; valid: [x, y, z] in arm lengths")
        return tuple(ctx.number(c, f"{key}[{j}]") for j, c in enumerate(v))  # type: ignore

    for arm, v in hands_raw.items():
        if arm not in ARMS:
            raise ctx.err(f"hands.{arm}", f"unknown arm {arm!r}; valid: right, left")
        hands[arm] = _four(ctx, v, f"hands.{arm}", hands[arm], lambda i: False, conv=triple)
        note(f"hands.{arm}")
    for arm in ARMS:
        if hands[arm] is None:
            raise ctx.err("hands", f"missing hands.{arm} (4 targets)")

    posture = dict(base.posture) if base else {}
    raw_posture = data.get("posture", {}) or {}
    if not isinstance(raw_posture, dict):
        raise ctx.err("posture", "must be a mapping dof: degrees")
    for dof, v in raw_posture.items():
        key = f"posture.{dof}"
        if dof not in skeleton.DOF_INDEX:
            raise ctx.err(key, f"unknown degree of freedom {dof!r}; valid: "
                               + ", ".join(POSTURE_DOFS))
        if dof not in POSTURE_DOFS:
            raise ctx.err(key, f"{dof} is set by the walk itself, not by posture; valid: "
                               + ", ".join(POSTURE_DOFS))
        x = ctx.number(v, key)
        _check_limit(ctx, dof, x, key)
        posture[dof] = x
        note(key)

    ctx.raise_beyond()
    return Mood(name=name, description=description, cycle_s=cycle,
                support=MappingProxyType(legs["support"]),
                airborne=MappingProxyType(legs["airborne"]),
                pelvis_y=tuple(pel["y"]), pelvis_z=tuple(pel["z"]),
                hands=MappingProxyType({a: tuple(hands[a]) for a in ARMS}),
                posture=MappingProxyType(posture), file=file,
                origin=MappingProxyType(origin))


# ----------------------------------------------------------------- public API


def mood_names() -> list[str]:
    """Names of the shipped moods, normal first."""
    names = sorted(p.stem for p in MOOD_DIR.glob("*.yaml"))
    return sorted(names, key=lambda n: (n != "normal", n))


def _mood_path(spec: str, *, relative_to: Path | None = None, ctx: _Ctx | None = None,
               key: str = "mood") -> Path:
    looks_like_path = "/" in spec or "\\" in spec or spec.endswith((".yaml", ".yml"))
    if looks_like_path:
        p = Path(spec).expanduser()
        if not p.is_absolute() and relative_to is not None:
            p = relative_to / p  # a base is relative to the file that names it
        if not p.is_file():
            msg = f"mood file {spec!r} does not exist"
            raise ctx.err(key, msg) if ctx else MoodError(msg, key=key)
        return p
    p = MOOD_DIR / f"{spec}.yaml"
    if not p.is_file():
        msg = f"unknown mood {spec!r}; valid: {', '.join(mood_names())} or a path to a .yaml file"
        raise ctx.err(key, msg) if ctx else MoodError(msg, key=key)
    return p


def blend(a: Mood, b: Mood, weight: float, *, name: str | None = None) -> Mood:
    """``a`` moved ``weight`` (0..1) of the way to ``b``: every parameter interpolated;
    entries derived by a rule in either mood are derived again for the blend."""
    w = float(weight)

    def mix(x: float | None, y: float | None) -> float | None:
        return None if x is None or y is None else x + w * (y - x)

    def legs(la: Mapping, lb: Mapping) -> Mapping:
        return MappingProxyType({d: tuple(mix(x, y) for x, y in zip(la[d], lb[d])) for d in LEG_DOFS})

    hands = {arm: tuple(tuple(x + w * (y - x) for x, y in zip(ta, tb))
                        for ta, tb in zip(a.hands[arm], b.hands[arm])) for arm in ARMS}
    keys = set(a.posture) | set(b.posture)
    posture = {k: a.posture.get(k, 0.0) + w * (b.posture.get(k, 0.0) - a.posture.get(k, 0.0))
               for k in sorted(keys, key=skeleton.DOF_INDEX.__getitem__)}
    return Mood(name=name or f"{b.name}:{w:g}",
                description=f"{w:g} of the way from {a.name} to {b.name}",
                cycle_s=a.cycle_s + w * (b.cycle_s - a.cycle_s),
                support=legs(a.support, b.support), airborne=legs(a.airborne, b.airborne),
                pelvis_y=tuple(mix(x, y) for x, y in zip(a.pelvis_y, b.pelvis_y)),
                pelvis_z=tuple(mix(x, y) for x, y in zip(a.pelvis_z, b.pelvis_z)),
                hands=MappingProxyType(hands), posture=MappingProxyType(posture),
                file=b.file, origin={}, proportions_set=b.proportions_set,
                recipe=("blend", a, b, w))


def load_mood(spec: "str | Mood") -> Mood:
    """A mood by name ("tired"), by blend ("tired:0.5" = half-way from normal to tired),
    or by path ("./my-mood.yaml", also "./my-mood.yaml:0.3").

    Raises :class:`~biped.errors.MoodError` (file, line, key) for an unknown mood, an
    unknown dof, a value beyond a joint limit or malformed YAML.  The rules of the
    paper's section 4 are checked when the walk is built (:func:`biped.synthesis.walk.build_walk`).
    """
    if isinstance(spec, Mood):
        return spec
    if not isinstance(spec, str) or not spec.strip():
        raise MoodError("a mood is a name, name:weight or a path to a .yaml file", key="mood")
    spec = spec.strip()
    weight = None
    m = re.match(r"^(.*):([-+0-9.eE]+)$", spec)
    if m and not re.match(r"^[A-Za-z]:[\\/]", spec):
        try:
            weight = float(m.group(2))
        except ValueError:
            weight = None
        if weight is not None:
            spec = m.group(1)
            if not (math.isfinite(weight) and 0.0 <= weight <= 1.0):
                raise MoodError(f"blend weight {m.group(2)} is out of range; valid: 0..1 "
                                "(e.g. tired:0.5)", key="mood")
    mood = _resolve(_mood_path(spec))
    if weight is None:
        return mood
    return blend(_resolve(_mood_path("normal")), mood, weight, name=f"{mood.name}:{weight:g}")


def list_moods() -> list[tuple[str, str]]:
    """(name, one-line description) of every shipped mood."""
    out = []
    for n in mood_names():
        try:
            out.append((n, _resolve(MOOD_DIR / f"{n}.yaml").description))
        except MoodError as err:
            out.append((n, f"(broken: {err})"))
    return out
