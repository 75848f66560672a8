"""The simulated world's conditions, as data: floor, load, slope, servos, latency.

    world = WorldOptions.parse("friction=0.6,slope_deg=-3,latency_ms=8")   # --world
    SimRobot.from_config(config, clock=clock, world=world)

Importing this module needs no MuJoCo, so a bad ``--world`` is refused before anything is
built.  Every key is a deviation from the robot file and the flat floor the gait was
planned for: what a walk must survive open loop (``tools/bench_gait.py`` runs them).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from biped.errors import UsageError

__all__ = ["Push", "WorldOptions", "WORLD_KEYS", "PUSH_S", "parse_push"]

#: how long a push of ``--push`` lasts, s
PUSH_S = 0.1


@dataclass(frozen=True)
class WorldOptions:
    """``friction``: the floor's sliding friction; ``torso_mass``: the torso's mass and
    inertia scaled; ``slope_deg``: the floor's slope along the walk, uphill positive;
    ``kp_scale``: every servo's stiffness scaled (softer or worn servos); ``latency_ms``:
    from a command leaving the bus to the servo acting on it; ``board_mm``: a board that
    high across the floor, 0.15 m ahead of the feet (0: none); ``gyro_noise_dps``,
    ``gyro_bias_dps``: the IMU's gyro noise (its RMS, every reading) and a bias on each of
    its axes (the noise repeatable: its seed is fixed)."""

    friction: float = 1.0
    torso_mass: float = 1.0
    slope_deg: float = 0.0
    kp_scale: float = 1.0
    latency_ms: float = 0.0
    board_mm: float = 0.0
    gyro_noise_dps: float = 0.0
    gyro_bias_dps: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise UsageError(f"{f.name}={v!r} is not a number; valid: {_RULES[f.name][1]}",
                                 key="--world")
            if not _RULES[f.name][0](v):
                raise UsageError(f"{f.name}={v:g} is out of range; valid: {_RULES[f.name][1]}",
                                 key="--world")

    @classmethod
    def parse(cls, text: str, base: "WorldOptions | None" = None) -> "WorldOptions":
        """``KEY=VALUE[,KEY=VALUE...]`` over ``base`` (default the nominal world)."""
        out: dict[str, float] = {}
        for item in (p.strip() for p in str(text).split(",")):
            if not item:
                continue
            key, eq, value = item.partition("=")
            key = key.strip()
            if not eq:
                raise UsageError(f"{item!r} is not KEY=VALUE; valid keys: "
                                 f"{', '.join(WORLD_KEYS)}", key="--world")
            if key not in WORLD_KEYS:
                raise UsageError(f"unknown key {key!r}; valid: {', '.join(WORLD_KEYS)}",
                                 key="--world")
            if key in out:
                raise UsageError(f"{key} is given twice", key="--world")
            try:
                out[key] = float(value)
            except ValueError:
                raise UsageError(f"{key}={value!r} is not a number; valid: "
                                 f"{_RULES[key][1]}", key="--world") from None
        return replace(base or cls(), **out)

    @property
    def nominal(self) -> bool:
        return self == WorldOptions()

    def __str__(self) -> str:
        changed = [f"{f.name}={getattr(self, f.name):g}" for f in fields(self)
                   if getattr(self, f.name) != f.default]
        return ",".join(changed) if changed else "nominal"


_RULES = {
    "friction": (lambda v: 0 < v <= 5, "a number > 0 and <= 5"),
    "torso_mass": (lambda v: 0 < v <= 5, "a number > 0 and <= 5 (a scale)"),
    "slope_deg": (lambda v: -20 <= v <= 20, "-20 .. 20 degrees (+ uphill)"),
    "kp_scale": (lambda v: 0 < v <= 5, "a number > 0 and <= 5 (a scale)"),
    "latency_ms": (lambda v: 0 <= v <= 100, "0 .. 100 milliseconds"),
    "board_mm": (lambda v: 0 <= v <= 30, "0 .. 30 millimetres"),
    "gyro_noise_dps": (lambda v: 0 <= v <= 50, "0 .. 50 deg/s"),
    "gyro_bias_dps": (lambda v: -50 <= v <= 50, "-50 .. 50 deg/s"),
}
WORLD_KEYS: tuple[str, ...] = tuple(f.name for f in fields(WorldOptions))


@dataclass(frozen=True)
class Push:
    """A force of ``fx``, ``fy`` newtons (x forward, y left, level) on the torso for
    ``duration_s``, ``t_s`` seconds after the walk's first frame."""

    t_s: float
    fx: float
    fy: float
    duration_s: float = PUSH_S

    def __str__(self) -> str:
        return f"{self.t_s:g}:{self.fx:g}:{self.fy:g}"


def parse_push(text: str) -> Push:
    """``T:FX:FY`` (``--push``): T >= 0 seconds, forces within +-200 N."""
    parts = str(text).split(":")
    rule = "T:FX:FY (seconds after the walk's first frame >= 0, newtons within +-200)"
    if len(parts) != 3:
        raise UsageError(f"{text!r} is not T:FX:FY; valid: {rule}", key="--push")
    try:
        t, fx, fy = (float(p) for p in parts)
    except ValueError:
        raise UsageError(f"{text!r} is not three numbers; valid: {rule}", key="--push") from None
    if not all(math.isfinite(v) for v in (t, fx, fy)) or t < 0 \
            or max(abs(fx), abs(fy)) > 200:
        raise UsageError(f"{text!r} is out of range; valid: {rule}", key="--push")
    return Push(t, fx, fy)
