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
    double_support: 0.2       # share of the cycle with both feet down, for a walk that
                              # has any (a robot's; the paper's walk has none)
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

The values are for the human body (the ``human`` proportions); on another body (a robot
config's proportions) :mod:`biped.synthesis.bodyfit` derives the values that body needs from
them, so one file walks on every body.

``double_support`` is read only by a walk with both feet down around each strike (the
balanced robot walk of :mod:`biped.gait`), never by the paper's walk.  It is the mood's
own value, or its base's when the mood keeps its base's ``cycle_s``; a mood that sets its
own ``cycle_s`` without it gets ``default_double_support(cycle_s)``: 0.2 times
(cycle_s / normal's cycle_s) ** 1.5, within 0.1 .. 0.4 -- the trend of the shipped moods'
values (human walkers' double support is about 20 % of the cycle at free speed and grows
as they slow down), so a mood with tired's cadence gets about tired's share.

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
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, Callable, Mapping, Sequence

from biped.synthesis import skeleton
from biped.errors import MoodError
from biped.yamlio import YamlMap, did_you_mean, key_lines, read_yaml

__all__ = ["Mood", "load_mood", "list_moods", "blend", "schedule_label", "MOOD_DIR", "KEYFRAMES", "LEG_DOFS",
           "POSTURE_DOFS", "DERIVED", "mood_names", "default_double_support"]

MOOD_DIR = Path(__file__).with_name("moods")
KEYFRAMES: tuple[str, ...] = ("extended", "recoil", "passing", "anticipation")
LEG_DOFS: tuple[str, ...] = ("thigh.x", "shin.x", "heel.x", "toe.x")
ARMS: tuple[str, ...] = ("right", "left")
TOP_KEYS = ("description", "base", "cycle_s", "double_support", "support", "airborne", "pelvis",
            "hands", "posture")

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
Four = tuple  # the values of one dof at the 4 keyframes


@dataclass(frozen=True)
class Mood:
    """A mood, fully resolved (inheritance applied).  Angles in clinical degrees, for the
    human body.

    ``support``/``airborne`` map each of LEG_DOFS to 4 values (None = derived by a rule);
    ``pelvis_y``/``pelvis_z`` have 4 values; ``hands`` maps "right"/"left" to 4 targets
    (x, y, z) in arm lengths; ``posture`` maps POSTURE_DOFS to constant degrees;
    ``origin`` maps a key path ("support.shin.x[2]") to the (file, line) it came from;
    ``double_support`` the share of the cycle with both feet down for a walk that has any
    (None: :func:`default_double_support` of ``cycle_s``).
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
    double_support: float | None = None  # None: default_double_support(cycle_s)

    @property
    def double_support_share(self) -> float:
        """``double_support``, or the default for the mood's cycle."""
        if self.double_support is not None:
            return self.double_support
        return default_double_support(self.cycle_s)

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


def _read_mood_file(path: Path) -> tuple[YamlMap, dict[str, int]]:
    """The file's mapping plus a map from key path to 1-based line."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise MoodError(f"cannot read mood file: {err.strerror or err}", file=str(path)) from None
    except UnicodeDecodeError as err:
        raise MoodError(f"not UTF-8 text (byte {err.start}); valid: a YAML file in UTF-8",
                        file=str(path)) from None
    data = read_yaml(text, file=str(path), error=MoodError)
    if data is None or isinstance(data, YamlMap) and not data:
        # an empty file would walk as the normal mood without a word
        raise MoodError("the mood file is empty; valid: a mapping of keys (description, base, "
                        "cycle_s, support, airborne, pelvis, hands, posture), e.g. "
                        "'base: normal' and the values that differ", file=str(path), line=1)
    if not isinstance(data, YamlMap):
        raise MoodError("a mood file must be a mapping of keys (description, base, cycle_s, "
                        "support, airborne, pelvis, hands, posture)", file=str(path), line=1)
    return data, key_lines(data)


# ----------------------------------------------------------------- raw -> resolved


class _Ctx:
    def __init__(self, file: str, lines: Mapping[str, int]):
        self.file, self.lines = file, lines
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

    def check_limit(self, dof: str, v: float | None, key: str) -> None:
        if v is None:
            return
        lo, hi = skeleton.JOINT_LIMITS[dof]
        if not lo <= v <= hi:
            self.beyond.append(self.err(key, f"{v:g} deg is beyond the joint limit of {dof}; "
                                             f"valid: {lo:g}..{hi:g}"))


def _four(ctx: _Ctx, value: Any, key: str, base: Four | None, allow_none: Callable[[int], bool],
          conv: Callable[[Any, str, int], Any] | None = None) -> Four:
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
                raise ctx.err(f"{key}.{kf}", f"unknown keyframe {kf!r}; {did_you_mean(kf, KEYFRAMES)}"
                                             "valid: " + ", ".join(KEYFRAMES))
            i = KEYFRAMES.index(kf)
            out[i] = conv(v, f"{key}.{kf}", i)
        if base is None and any(o is None for i, o in enumerate(out) if not allow_none(i)):
            raise ctx.err(key, "needs a value at every keyframe (" + ", ".join(KEYFRAMES) + ")")
        return tuple(out)
    raise ctx.err(key, f"must be a list of 4 values ({', '.join(KEYFRAMES)}) or a mapping "
                       "keyframe: value")


def _resolve(path: Path, stack: tuple[str, ...] = ()) -> Mood:
    """The mood of a file, inheritance applied."""
    path = path.resolve()
    if str(path) in stack:
        raise MoodError("inheritance loop: " + " -> ".join(stack + (str(path),)), file=str(path))
    data, lines = _read_mood_file(path)
    ctx = _Ctx(str(path), lines)
    if "for_proportions" in data:
        raise ctx.err("for_proportions", "is no longer read: the program fits every mood to "
                      "each body from the mood's own values; valid: delete the section (the "
                      "values outside it are the mood, for the human body)")
    for k in data:
        if k not in TOP_KEYS:
            raise ctx.err(str(k), f"unknown key {k!r}; {did_you_mean(k, TOP_KEYS)}valid: "
                          + ", ".join(TOP_KEYS))
    name = path.stem
    base_spec = data.get("base", None if name == "normal" else "normal")
    base = None
    if base_spec is not None:
        if not isinstance(base_spec, str):
            raise ctx.err("base", "must be a mood name or a path to a mood file")
        base = _resolve(_mood_path(base_spec, relative_to=path.parent, ctx=ctx, key="base"),
                        stack + (str(path),))
    return _apply(ctx, data, base, name)


def _apply(ctx: _Ctx, data: Mapping[str, Any], base: Mood | None, name: str) -> Mood:
    """``base`` with the keys of ``data`` applied (lists replace, mappings merge)."""
    legs = {leg: _leg(ctx, leg, data.get(leg, {}), base) for leg in ("support", "airborne")}
    pelvis = _pelvis(ctx, data.get("pelvis", {}), base)
    hands = _hands(ctx, data.get("hands", {}), base)
    posture = _posture(ctx, data.get("posture", {}) or {}, base)
    ctx.raise_beyond()
    origin: dict[str, Origin] = dict(base.origin) if base else {}
    origin.update({k: (ctx.file, ln) for k, ln in ctx.lines.items()})
    return Mood(name=name, description=_description(ctx, data, base),
                cycle_s=_cycle(ctx, data, base),
                double_support=_double_support(ctx, data, base),
                support=MappingProxyType(legs["support"]),
                airborne=MappingProxyType(legs["airborne"]),
                pelvis_y=pelvis["y"], pelvis_z=pelvis["z"],
                hands=MappingProxyType(hands), posture=MappingProxyType(posture),
                file=ctx.file, origin=MappingProxyType(origin))


def _description(ctx: _Ctx, data: Mapping[str, Any], base: Mood | None) -> str:
    description = data.get("description", "" if base is None else base.description)
    if not isinstance(description, str):
        raise ctx.err("description", "must be one line of text")
    return description


def _cycle(ctx: _Ctx, data: Mapping[str, Any], base: Mood | None) -> float:
    if "cycle_s" not in data:
        return base.cycle_s if base is not None else 1.1
    cycle = ctx.number(data["cycle_s"], "cycle_s")
    if not 0.2 <= cycle <= 5.0:
        raise ctx.err("cycle_s", f"{cycle:g} s is out of range; valid: 0.2..5 s")
    return cycle


DOUBLE_SUPPORT_RANGE = (0.05, 0.6)


def default_double_support(cycle_s: float) -> float:
    """The double-support share of a mood that does not give one: 0.2 (human walkers at
    free speed) times (cycle_s / normal's cycle_s) ** 1.5, within 0.1 .. 0.4."""
    normal = _resolve(MOOD_DIR / "normal.yaml").cycle_s
    return float(min(0.4, max(0.1, 0.2 * (cycle_s / normal) ** 1.5)))


def _double_support(ctx: _Ctx, data: Mapping[str, Any], base: Mood | None) -> float | None:
    if "double_support" not in data:
        if base is None or "cycle_s" in data:
            return None  # its own cadence: the default for it
        return base.double_support
    v = ctx.number(data["double_support"], "double_support")
    lo, hi = DOUBLE_SUPPORT_RANGE
    if not lo <= v <= hi:
        raise ctx.err("double_support", f"{v:g} is out of range; valid: {lo:g}..{hi:g} (a "
                                        "share of the cycle)")
    return v


def _leg(ctx: _Ctx, leg: str, raw: Any, base: Mood | None) -> dict[str, Four]:
    """One leg's 4 keyframe values per dof: the base's, with the file's applied."""
    if not isinstance(raw, dict):
        raise ctx.err(leg, "must be a mapping dof: [4 values], dofs: " + ", ".join(LEG_DOFS))
    cur = dict(base.leg(leg)) if base else {}
    for dof, value in raw.items():
        key = f"{leg}.{dof}"
        if dof not in LEG_DOFS:
            raise ctx.err(key, f"unknown degree of freedom {dof!r} for the {leg} leg; "
                               f"{did_you_mean(dof, LEG_DOFS)}valid: " + ", ".join(LEG_DOFS))
        allow = lambda i, dof=dof: (leg, dof, i) in DERIVED  # noqa: E731
        cur[dof] = _four(ctx, value, key, cur.get(dof), allow)
        for i, v in enumerate(cur[dof]):
            ctx.check_limit(f"right_{dof}", v, f"{key}[{i}]")
    cur.setdefault("toe.x", _TOE_DEFAULT[leg])
    missing = [d for d in LEG_DOFS if d not in cur]
    if missing:
        raise ctx.err(leg, f"missing {', '.join(missing)}; every mood needs "
                           + ", ".join(LEG_DOFS[:3]) + " (directly or from its base)")
    return cur


def _pelvis(ctx: _Ctx, raw: Any, base: Mood | None) -> dict[str, Four]:
    if not isinstance(raw, dict):
        raise ctx.err("pelvis", "must be a mapping with y and z (4 values each)")
    pel = {"y": base.pelvis_y if base else None, "z": base.pelvis_z if base else None}
    for k, v in raw.items():
        if k not in ("y", "z"):
            raise ctx.err(f"pelvis.{k}", f"unknown key {k!r}; valid: y (obliquity), z (rotation);"
                                         " pelvis.x stays 0 (Figure 5)")
        pel[k] = _four(ctx, v, f"pelvis.{k}", pel[k], lambda i: False)
        for i, x in enumerate(pel[k]):
            ctx.check_limit(f"pelvis.{k}", x, f"pelvis.{k}[{i}]")
    for k in ("y", "z"):
        if pel[k] is None:
            raise ctx.err("pelvis", f"missing pelvis.{k} (4 values)")
    return {k: tuple(v) for k, v in pel.items()}


def _hands(ctx: _Ctx, raw: Any, base: Mood | None) -> dict[str, Four]:
    if not isinstance(raw, dict):
        raise ctx.err("hands", "must be a mapping right/left: [4 targets [x, y, z]]")
    hands = {a: (base.hands[a] if base else None) for a in ARMS}

    def triple(v: Any, key: str, i: int) -> tuple[float, float, float]:
        if not isinstance(v, list) or len(v) != 3:
            raise ctx.err(key, f"{v!r} is not a target; valid: [x, y, z] in arm lengths")
        return tuple(ctx.number(c, f"{key}[{j}]") for j, c in enumerate(v))  # type: ignore

    for arm, v in raw.items():
        if arm not in ARMS:
            raise ctx.err(f"hands.{arm}", f"unknown arm {arm!r}; valid: right, left")
        hands[arm] = _four(ctx, v, f"hands.{arm}", hands[arm], lambda i: False, conv=triple)
    for arm in ARMS:
        if hands[arm] is None:
            raise ctx.err("hands", f"missing hands.{arm} (4 targets)")
    return {a: tuple(hands[a]) for a in ARMS}


def _posture(ctx: _Ctx, raw: Any, base: Mood | None) -> dict[str, float]:
    if not isinstance(raw, dict):
        raise ctx.err("posture", "must be a mapping dof: degrees")
    posture = dict(base.posture) if base else {}
    for dof, v in raw.items():
        key = f"posture.{dof}"
        if dof not in skeleton.DOF_INDEX:
            raise ctx.err(key, f"unknown degree of freedom {dof!r}; "
                               f"{did_you_mean(dof, POSTURE_DOFS)}valid: " + ", ".join(POSTURE_DOFS))
        if dof not in POSTURE_DOFS:
            raise ctx.err(key, f"{dof} is set by the walk itself, not by posture; valid: "
                               + ", ".join(POSTURE_DOFS))
        x = ctx.number(v, key)
        ctx.check_limit(dof, x, key)
        posture[dof] = x
    return posture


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
        msg = (f"unknown mood {spec!r}; valid: {', '.join(mood_names())}, NAME:W (a blend, "
               "W in 0..1) or a path to a .yaml file")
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
                double_support=a.double_support_share
                + w * (b.double_support_share - a.double_support_share),
                support=legs(a.support, b.support), airborne=legs(a.airborne, b.airborne),
                pelvis_y=tuple(mix(x, y) for x, y in zip(a.pelvis_y, b.pelvis_y)),
                pelvis_z=tuple(mix(x, y) for x, y in zip(a.pelvis_z, b.pelvis_z)),
                hands=MappingProxyType(hands), posture=MappingProxyType(posture),
                file=b.file, origin={})


def schedule_label(labels: Sequence[str], entry: int, weight: float) -> str:
    """The status line's mood for a schedule of moods (``labels``) at ``entry``, ``weight``
    of the way into its change from the entry before (1: settled): ``tired`` or, inside a
    change, ``normal->tired 40%``.  The paper's walk and the robot gait say it alike."""
    if entry == 0 or weight >= 1.0:
        return labels[entry]
    return f"{labels[entry - 1]}->{labels[entry]} {weight:.0%}"


def _names_a_mood(spec: str) -> bool:
    """A shipped mood's name or an existing file."""
    if "/" in spec or "\\" in spec or spec.endswith((".yaml", ".yml")):
        return Path(spec).expanduser().is_file()
    return (MOOD_DIR / f"{spec}.yaml").is_file()


def _split_weight(spec: str) -> tuple[str, float | None]:
    """``"tired:0.5"`` -> ("tired", 0.5); a spec without a weight -> (spec, None)."""
    head, sep, tail = spec.rpartition(":")
    if not sep or not head or re.fullmatch(r"[A-Za-z]", head) or _names_a_mood(spec):
        return spec, None  # no colon, a Windows drive letter, or a file whose name has one
    if ":" in head and not _names_a_mood(head) and _names_a_mood(head.split(":", 1)[0]):
        raise MoodError(f"{spec!r} has more than one weight; valid: NAME, NAME:W (W in 0..1, "
                        "e.g. tired:0.5: half-way from normal to tired) or FILE.yaml[:W]; in a "
                        "schedule, cycles follow '=' (tired:0.5=2)", key="mood")
    try:
        weight = float(tail)
    except ValueError:
        if _names_a_mood(head):
            raise MoodError(f"blend weight {tail!r} is not a number; valid: a number 0..1 "
                            f"after the colon (e.g. {head}:0.5)", key="mood") from None
        return spec, None
    if not (math.isfinite(weight) and 0.0 <= weight <= 1.0):
        raise MoodError(f"blend weight {tail} is out of range; valid: 0..1 (e.g. tired:0.5)",
                        key="mood")
    return head, weight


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
    spec, weight = _split_weight(spec.strip())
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
