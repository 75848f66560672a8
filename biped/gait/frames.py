"""What a sampled gait gives per frame (a periodic plan or a window: :class:`GaitFrames`; a
playable track: :class:`TrackFrames`), and the checks over a whole plan."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from biped.gait.support import support_margins, support_polygons

__all__ = ["GaitFrames", "GaitChecks", "JointCheck", "TrackFrames"]


@dataclass(frozen=True)
class GaitFrames:
    """N frames of a gait (world: x forward, y left, z up, ground z = 0; metres, degrees).

    - ``time_s`` (N,), ``phase`` (N,) in [0, 1) of the cycle (for a start or a stop: the
      phase of the cycle it blends into or out of).
    - ``joint_names`` (J,) the body's joint order; ``angles_deg`` (N, J).
    - ``torso_pos`` (N, 3), ``torso_rpy_deg`` (N, 3) roll, pitch, yaw.
    - ``com_plan`` (N, 3) the planned centre of mass (x, y from the pendulum, z the model's
      height of it); ``com`` (N, 3) the whole-body COM of the final joint angles.
    - ``zmp_plan`` (N, 2) the ZMP reference; ``zmp`` (N, 2) the multi-body ZMP of the final
      joint trajectory (every link's mass and inertia).
    - ``foot_pos`` (N, 2, 3) sole centres [left, right], facing +x, ``foot_pitch_deg``
      (N, 2) the soles' pitch (toe down positive; 0 on the ground);
      ``contact`` (N, 2) [left, right] sole on the ground.
    - ``support`` N polygons (K_i, 2) counter-clockwise: the convex hull of the soles on the
      ground; ``zmp_margin_m`` (N,) the multi-body ZMP's distance inside it (negative:
      outside).
    - ``torque_nm`` (N, J), ``command_deg`` (N, J): with a servo model only (else None):
      the joint torques of the motion and the position commands that make such a servo
      (stiffness, damping, rotor inertia) hold the planned angles.
    """

    time_s: np.ndarray
    phase: np.ndarray
    joint_names: tuple[str, ...]
    angles_deg: np.ndarray
    torso_pos: np.ndarray
    torso_rpy_deg: np.ndarray
    com_plan: np.ndarray
    com: np.ndarray
    zmp_plan: np.ndarray
    zmp: np.ndarray
    foot_pos: np.ndarray
    foot_pitch_deg: np.ndarray
    contact: np.ndarray
    support: tuple[np.ndarray, ...]
    zmp_margin_m: np.ndarray
    torque_nm: np.ndarray | None = None
    command_deg: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.time_s)

    def angle(self, joint: str) -> np.ndarray:
        """(N,) degrees of one joint by name."""
        return self.angles_deg[:, self.joint_names.index(joint)]


@dataclass(frozen=True)
class JointCheck:
    """One joint over the plan: range used, fastest speed, excursion beyond its limits."""

    joint: str
    min_deg: float
    max_deg: float
    max_speed_dps: float
    limit_deg: tuple[float, float] | None
    excess_deg: float  # 0 when within the limits

    def __str__(self) -> str:
        lim = "" if self.limit_deg is None else \
            f" (limits {self.limit_deg[0]:g}..{self.limit_deg[1]:g})"
        over = f", {self.excess_deg:.2f} deg beyond" if self.excess_deg > 0 else ""
        return (f"{self.joint}: {self.min_deg:.1f}..{self.max_deg:.1f} deg{lim}{over}, "
                f"up to {self.max_speed_dps:.0f} deg/s")


@dataclass(frozen=True)
class GaitChecks:
    """Figures of a plan, on a grid of ``step_s``: the least ZMP margin (m) and where,
    the largest ZMP tracking error (multi-body vs reference, m), per joint figures."""

    step_s: float
    min_zmp_margin_m: float
    min_margin_time_s: float
    max_zmp_error_m: float
    joints: tuple[JointCheck, ...]
    speed_limit_dps: float | None

    @property
    def max_speed_dps(self) -> float:
        return max(j.max_speed_dps for j in self.joints)

    @property
    def within_limits(self) -> bool:
        return all(j.excess_deg == 0 for j in self.joints)

    @property
    def within_speed(self) -> bool:
        return self.speed_limit_dps is None or self.max_speed_dps <= self.speed_limit_dps

    def __str__(self) -> str:
        lines = [f"least ZMP margin {self.min_zmp_margin_m * 1000:.1f} mm at "
                 f"{self.min_margin_time_s:.3f} s; ZMP tracking error up to "
                 f"{self.max_zmp_error_m * 1000:.2f} mm; fastest joint "
                 f"{self.max_speed_dps:.0f} deg/s"]
        lines += [f"  {j}" for j in self.joints]
        return "\n".join(lines)


@dataclass(frozen=True)
class TrackFrames:
    """N frames of a track (world frame: x forward, y left, z up, metres, degrees).

    ``command_deg``/``angles_deg`` (N, J) in ``joint_names`` order; ``cycles`` walked
    (N,); ``entry`` (N,) the schedule entry in force and ``weight`` (N,) how far its
    change window has blended into it (1: settled); ``phase`` (N,) of the cycle;
    ``com`` (N, 3) the planned whole-body COM; ``zmp`` (N, 2) its multi-body ZMP,
    ``zmp_plan`` the reference; ``foot_pos`` (N, 2, 3) sole centres [left, right],
    ``contact`` (N, 2); ``torso_pos`` (N, 3), ``torso_rpy_deg`` (N, 3).  ``support``
    (the support polygons) and ``zmp_margin_m`` are computed when asked."""

    time_s: np.ndarray
    joint_names: tuple[str, ...]
    command_deg: np.ndarray
    angles_deg: np.ndarray
    cycles: np.ndarray
    entry: np.ndarray
    weight: np.ndarray
    phase: np.ndarray
    com: np.ndarray
    zmp: np.ndarray
    zmp_plan: np.ndarray
    foot_pos: np.ndarray
    contact: np.ndarray
    torso_pos: np.ndarray
    torso_rpy_deg: np.ndarray
    polygons: tuple[np.ndarray, np.ndarray]  # each sole's hull (K, 2) about its centre
    #: (N, 2) each sole's heading (deg, + to the left); None: straight (all 0)
    foot_yaw_deg: np.ndarray | None = None
    #: (N,) the body's heading (deg, the turn walked so far); None: straight (all 0)
    heading_deg: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.time_s)

    @property
    def support(self) -> tuple[np.ndarray, ...]:
        """The support polygon of each frame (K_i, 2), counter-clockwise."""
        return tuple(support_polygons(self.polygons, self.foot_pos, self.contact, self._yaw()))

    @property
    def zmp_margin_m(self) -> np.ndarray:
        """(N,) how far the multi-body ZMP is inside the support polygon (negative:
        outside)."""
        return support_margins(self.polygons, self.foot_pos, self.contact, self.zmp,
                               self._yaw())[1]

    def _yaw(self) -> np.ndarray:
        """(N, 2) the soles' headings in radians."""
        if self.foot_yaw_deg is None:
            return np.zeros((len(self), 2))
        return np.radians(self.foot_yaw_deg)
