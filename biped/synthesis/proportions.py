"""Body proportions: the segment lengths the skeleton is built from, and how a body's hips
and arms are jointed (data, not code).

The named sets live in ``biped/synthesis/proportions.yaml`` ("human", "op3").  A servo config
may name one of them or give a mapping of lengths, optionally ``base: <name>`` plus the
lengths that differ.  Besides the lengths a set may give ``sole_lateral`` (metres, default 0),
``hip_order`` and ``arm`` (defaults: the paper's skeleton, see :class:`HipOrder` and
:class:`ArmKind`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from enum import Enum
from functools import lru_cache
from pathlib import Path
from typing import Any, Mapping

import yaml

from biped.errors import ConfigError

__all__ = ["Proportions", "load_proportions", "PROPORTION_NAMES", "LENGTH_FIELDS",
           "OPTIONAL_FIELDS", "PROPORTIONS_FILE", "HipOrder", "ArmKind"]

PROPORTIONS_FILE = Path(__file__).with_name("proportions.yaml")


class HipOrder(Enum):
    """The order of a hip's three rotations, from the pelvis down.

    ``roll-yaw-pitch``: the paper's skeleton (abduction, then rotation, then flexion).
    ``yaw-roll-pitch``: a servo hip as on the ROBOTIS OP3 and the Bioloid: the yaw servo at
    the pelvis, the roll servo under it, the pitch servo last (the ROBOTIS URDF's chain).
    Either way the pelvis turns in the reverse order, so thighs counter-rotated by the
    pelvis' angles cancel its rotation exactly (see :mod:`biped.synthesis.kinematics`).
    """

    ROLL_YAW_PITCH = "roll-yaw-pitch"
    YAW_ROLL_PITCH = "yaw-roll-pitch"


class ArmKind(Enum):
    """How a shoulder and elbow are jointed.

    ``human``: the shoulder abducts, then flexes; the elbow flexes the forearm forward, about
    the arm's lateral axis.
    ``pitch-roll``: the ROBOTIS OP3's arm: shoulder pitch (about the lateral axis), then
    shoulder roll (about the pitched forward axis), and an elbow whose axis is parallel to
    the roll's, so that with the arm hanging the elbow bends the forearm toward the body, in
    the arm's frontal plane.  ``upper_arm.x`` is then the pitch, ``upper_arm.y`` the roll
    (0 = hanging), ``forearm.x`` that elbow (positive toward the body).
    """

    HUMAN = "human"
    PITCH_ROLL = "pitch-roll"


@dataclass(frozen=True)
class Proportions:
    """Segment lengths in metres.

    thigh: hip -> knee; shin: knee -> ankle; ankle_height: ankle axis -> sole;
    hip_width: between the hip joints; heel_back: back of the heel behind the ankle;
    ball_front: ankle -> toe joint (ball) forward; toe: ball -> toe tip;
    abdomen: lumbar joint (at the hip centre) -> chest joint; chest: chest joint -> base
    of the neck (the shoulder line); neck: -> head joint; head: head joint -> crown;
    shoulder_width: between the shoulder joints; upper_arm: shoulder -> elbow;
    forearm: elbow -> wrist; hand: wrist -> hand point (the arm's end effector);
    sole_lateral: the sole's centre line outward of the ankle joint (0 for a human foot).
    """

    name: str
    thigh: float
    shin: float
    ankle_height: float
    hip_width: float
    heel_back: float
    ball_front: float
    toe: float
    abdomen: float
    chest: float
    neck: float
    head: float
    shoulder_width: float
    upper_arm: float
    forearm: float
    hand: float
    sole_lateral: float = 0.0
    hip_order: HipOrder = HipOrder.ROLL_YAW_PITCH
    arm: ArmKind = ArmKind.HUMAN
    source: str | None = field(default=None, compare=False)  # the config file that gave them

    @property
    def leg_length(self) -> float:
        """Hip joint height when standing straight: thigh + shin + ankle height."""
        return self.thigh + self.shin + self.ankle_height

    @property
    def arm_length(self) -> float:
        """Shoulder to hand point with the arm straight."""
        return self.upper_arm + self.forearm + self.hand

    @property
    def foot_length(self) -> float:
        return self.heel_back + self.ball_front + self.toe


OPTIONAL_FIELDS: tuple[str, ...] = ("sole_lateral", "hip_order", "arm")
LENGTH_FIELDS: tuple[str, ...] = tuple(f.name for f in fields(Proportions)
                                       if f.name not in ("name", "source") + OPTIONAL_FIELDS)


@lru_cache(maxsize=1)
def _named_sets() -> dict[str, dict[str, Any]]:
    with open(PROPORTIONS_FILE, encoding="utf-8") as fh:
        return yaml.safe_load(fh)


PROPORTION_NAMES: tuple[str, ...] = tuple(_named_sets())


def _build(name: str, values: Mapping[str, Any], file: str | None,
           source: str | None) -> Proportions:
    out: dict[str, float] = {}
    for key in LENGTH_FIELDS:
        if key not in values:
            raise ConfigError(f"missing length; every one of {', '.join(LENGTH_FIELDS)} is "
                              "needed (or give base: <name> and only the ones that differ)",
                              file=file, key=key)
        v = values[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ConfigError(f"{v!r} is not a length; valid: a number of metres", file=file,
                              key=key)
        if not 0.0 < float(v) < 5.0:
            raise ConfigError(f"{v} m is out of range; valid: 0 < length < 5 m", file=file,
                              key=key)
        out[key] = float(v)
    extra: dict[str, Any] = {}
    if "sole_lateral" in values:
        v = values["sole_lateral"]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not -0.5 < v < 0.5:
            raise ConfigError(f"{v!r} is not a sideways offset; valid: a number of metres, "
                              "-0.5 < sole_lateral < 0.5 (positive: outward)", file=file,
                              key="sole_lateral")
        extra["sole_lateral"] = float(v)
    for key, kind in (("hip_order", HipOrder), ("arm", ArmKind)):
        if key in values:
            v = values[key]
            try:
                extra[key] = v if isinstance(v, kind) else kind(str(v).strip().lower())
            except ValueError:
                raise ConfigError(f"unknown {key} {v!r}; valid: "
                                  + ", ".join(k.value for k in kind), file=file,
                                  key=key) from None
    return Proportions(name=name, **out, **extra, source=source)


def load_proportions(name_or_mapping: str | Mapping[str, Any] | Proportions, *,
                     file: str | None = None) -> Proportions:
    """A named set ("human", "op3") or a mapping of lengths in metres.

    A mapping may hold ``name`` and ``base`` (a named set whose lengths it starts from).
    Raises :class:`~biped.errors.ConfigError` naming the key for an unknown name, an
    unknown or missing length, or a length that is not a positive number.
    """
    if isinstance(name_or_mapping, Proportions):
        return name_or_mapping
    sets = _named_sets()
    if isinstance(name_or_mapping, str):
        key = name_or_mapping.strip().lower()
        if key not in sets:
            raise ConfigError(f"unknown proportions {name_or_mapping!r}; valid: "
                              f"{', '.join(sets)} or a mapping of lengths", file=file,
                              key="proportions")
        return _build(key, sets[key], str(PROPORTIONS_FILE), file)
    if not isinstance(name_or_mapping, Mapping):
        raise ConfigError(f"must be a name ({', '.join(sets)}) or a mapping of lengths, not "
                          f"{type(name_or_mapping).__name__}", file=file, key="proportions")
    values = dict(name_or_mapping)
    name = str(values.pop("name", "custom"))
    base = values.pop("base", None)
    unknown = [k for k in values if k not in LENGTH_FIELDS + OPTIONAL_FIELDS]
    if unknown:
        raise ConfigError(f"unknown length {unknown[0]!r}; valid: name, base, "
                          + ", ".join(LENGTH_FIELDS + OPTIONAL_FIELDS), file=file,
                          key=str(unknown[0]))
    if base is not None:
        if not isinstance(base, str) or base.lower() not in sets:
            raise ConfigError(f"unknown base {base!r}; valid: {', '.join(sets)}", file=file,
                              key="base")
        values = {**sets[base.lower()], **values}
    return _build(name, values, file, file)
