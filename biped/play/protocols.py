"""What the player asks of a walk and of a servo bus, declared: the paper's schedule
(:class:`~biped.play.schedule.ScheduledWalk`), the robot gait
(:class:`~biped.play.robot_walk.RobotWalk`) and the bus (:class:`~biped.bus.DynamixelBus`,
the emulated and simulated ones behind it) each meet theirs, so the player depends on these
few methods and on no class of either side."""

from __future__ import annotations

from typing import Iterable, Protocol, Sequence, runtime_checkable

import numpy as np

from biped.play.schedule import ScheduledFrame

__all__ = ["WalkEndRule", "PlayableWalk", "ServoBus"]


@runtime_checkable
class WalkEndRule(Protocol):
    """Where a walk ends, frame by frame (:class:`~biped.play.stop.WalkEnd`,
    :class:`~biped.play.robot_walk.TrackEnd`)."""

    @property
    def reason(self) -> str: ...

    def is_last(self, k: int, cycles: float, next_cycles: float) -> bool: ...

    def seconds_left(self, k: int, cycles: float, next_cycles: float) -> float | None: ...

    def walked(self, next_cycles: float) -> float: ...


@runtime_checkable
class PlayableWalk(Protocol):
    """A walk the player plays: frames at walking times (``angles`` in skeleton degrees, or
    in servo degrees in config order when ``joint_space``), the status line's mood, the end
    rule, and the pose it ends in.  Optional, looked up by the player: ``lookahead_s``
    (how far it may be sampled ahead; None: the player's own) and ``observe_imu(reading)``
    (each IMU reading as it comes)."""

    joint_space: bool

    def at_many(self, times: Sequence[float]) -> list[ScheduledFrame]: ...

    def mood_label(self, entry: int, weight: float) -> str: ...

    def end(self, stop, rate_hz: float, *, cycles: float | None,
            duration_s: float | None) -> WalkEndRule: ...

    def end_pose_deg(self, end: WalkEndRule, entry: int, servomap) -> np.ndarray:
        """(S,) the servo angles in degrees (config order) the walk stands in at ``end``
        (``entry`` in force), before clamping."""
        ...


@runtime_checkable
class ServoBus(Protocol):
    """The bus as the player drives it: goals out, positions (and temperatures, the IMU)
    in, torque on and off, and its counters."""

    stats: object  # biped.bus.dynamixel.BusStats
    imu: object | None  # the config's IMU where it answers

    def write_goals(self, positions: Sequence[int] | np.ndarray) -> None: ...

    def read_positions(self) -> np.ndarray: ...

    def read_temperatures(self) -> dict[int, int]: ...

    def read_imu(self, t: float = 0.0, *, retries: int | None = None): ...

    def torque_on(self, ids: Iterable[int] | None = None) -> None: ...

    def torque_off(self, ids: Iterable[int] | None = None) -> None: ...
