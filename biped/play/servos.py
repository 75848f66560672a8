"""The servos a play drives: all of the config's, or with ``--ignore-missing`` those that
answer; and the conversions between their present positions and joint degrees."""

from __future__ import annotations

from typing import Sequence

import numpy as np

__all__ = ["DrivenServos"]


class DrivenServos:
    """The servos of ``servomap`` (config order) that a play drives: ``active`` indexes
    them (default: all).  Arrays named ``*_all`` hold one value per config servo, the
    others one per driven servo."""

    def __init__(self, servomap, active: Sequence[int] | None = None) -> None:
        self.map = servomap
        self.all = tuple(servomap.servos)
        self.active = (np.arange(len(self.all)) if active is None
                       else np.asarray(active, dtype=np.intp))
        driven = [self.all[i] for i in self.active]
        self.joints = [s.joint for s in driven]
        self.ids = [s.id for s in driven]
        self.speed_limit_dps_all = np.array([s.speed_limit_dps for s in self.all], dtype=float)
        self.rest_deg_all = np.asarray(servomap.rest_deg, dtype=float)
        self._rest_steps_all = np.asarray(servomap.degrees_to_positions(self.rest_deg_all),
                                          dtype=np.int64)
        self._joint_of = {s.id: s.joint for s in self.all}

    def present_deg(self, present_steps: np.ndarray) -> np.ndarray:
        """Joint degrees of the driven servos from their present positions (steps)."""
        full = self._rest_steps_all.copy()
        full[self.active] = present_steps
        return np.asarray(self.map.positions_to_degrees(full), float)[self.active]

    def steps(self, deg_all: np.ndarray) -> np.ndarray:
        """Goal positions (steps) of the driven servos for joint degrees of all servos."""
        return np.asarray(self.map.degrees_to_positions(deg_all), dtype=np.int64)[..., self.active]

    def joint_of(self, servo_id: int | None) -> str:
        """The joint of a servo id ("?" for None or an id not in the config)."""
        return self._joint_of.get(servo_id, "?") if servo_id is not None else "?"

    def __len__(self) -> int:
        return len(self.ids)
