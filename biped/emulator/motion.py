"""Where an emulated servo's shaft is: the part of a servo that the physics of a robot
decides, behind one small interface, so that the same register file and packets run on an
ideal joint (:class:`ProfileMotion`, the default) or on a simulated robot (``biped.sim``).

The servo tells its motion what it was told (the goal, the profile speed, torque on or
off, the torque limit) whenever that changes, and asks where the shaft is whenever a packet
reads it.  Units are the servo's own: positions in steps (without the homing offset), speeds
in steps/s, load and torque limit as fractions of full load.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Protocol

__all__ = ["Motion", "MotionState", "ProfileMotion", "LOAD_HOLD", "LOAD_MOVE"]

LOAD_HOLD = 0.10  # fraction of full load while holding with torque on
LOAD_MOVE = 0.35  # ... while moving


# A tuple rather than a frozen dataclass: one is made per servo per packet, in half the time.
class MotionState(NamedTuple):
    position: float  # steps
    velocity: float  # steps/s, signed
    load: float  # signed fraction of full load


class Motion(Protocol):
    def command(self, now: float, goal: float, speed: float, torque: bool,
                torque_limit: float = 1.0) -> None:
        """From ``now`` on: move toward ``goal`` at no more than ``speed`` with at most
        ``torque_limit`` (0..1) of full torque (torque on), or go limp (torque off)."""

    def state(self, now: float) -> MotionState:
        """The shaft at ``now`` (never earlier than the last call)."""

    def place(self, position: float) -> None:
        """Put the shaft at ``position`` at rest (power-on pose, tests)."""


class ProfileMotion:
    """An ideal joint: the shaft follows the goal at the profile speed, exactly; with torque
    off it stays where it is (nothing pulls it).  Nothing loads it, so the torque limit
    changes nothing."""

    def __init__(self, position: float) -> None:
        self._pos = float(position)
        self._vel = 0.0
        self._goal = float(position)
        self._speed = 0.0
        self._torque = False
        self._t: float | None = None

    def place(self, position: float) -> None:
        self._pos = self._goal = float(position)
        self._vel = 0.0

    def command(self, now: float, goal: float, speed: float, torque: bool,
                torque_limit: float = 1.0) -> None:
        self._advance(now)
        self._goal, self._speed, self._torque = float(goal), float(speed), bool(torque)

    def state(self, now: float) -> MotionState:
        self._advance(now)
        if not self._torque:
            return MotionState(self._pos, 0.0, 0.0)
        load = LOAD_MOVE if self._vel else LOAD_HOLD
        return MotionState(self._pos, self._vel, load if self._vel >= 0 else -load)

    def _advance(self, now: float) -> None:
        if self._t is None or now <= self._t:
            self._t = now if self._t is None else self._t
            return
        dt, self._t = now - self._t, now
        if not self._torque:
            self._vel = 0.0
            return
        d = self._goal - self._pos
        if abs(d) <= self._speed * dt:
            self._pos, self._vel = self._goal, 0.0
        else:
            self._vel = math.copysign(self._speed, d)
            self._pos += self._vel * dt
