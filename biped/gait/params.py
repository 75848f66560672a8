"""The gait's parameters: one frozen dataclass, units in the names.

Timing of one cycle (two steps), phase = t / period_s mod 1, d = double_support / 2:

    [0, d)          both feet down, the weight goes from the left foot to the right
    [d, 0.5)        right single support, the left foot swings
    [0.5, 0.5 + d)  both feet down, the weight goes to the left foot
    [0.5 + d, 1)    left single support, the right foot swings

Phase 0 is the right foot's strike (as the paper's cycle).  Angles in degrees; positive
senses are anatomical and the same on both sides (the left side is mirrored by the
planner from the robot's joint axes).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, fields

from biped.gait.curves import JointCurves
from biped.gait.errors import GaitParamError

__all__ = ["GaitParams", "SwingShape"]


class SwingShape(enum.Enum):
    """Height of the swing foot over its swing, s in [0, 1]; both have zero vertical
    velocity and acceleration at lift-off and at the strike (the sole lands flat and
    softly)."""

    BUMP = "bump"  # 64 s^3 (1 - s)^3: up and down, highest at mid-swing
    PLATEAU = "plateau"  # up in the first third, held, down in the last third


@dataclass(frozen=True)
class GaitParams:
    """Parameters of a periodic walk and of its start and stop.

    - ``period_s``: one cycle (two steps).
    - ``stride_m``: advance per cycle (each foot moves this far per swing).
    - ``step_height_m``: how high the swing sole's lowest point (its toe when pitched)
      rises: the clearance.
    - ``double_support``: fraction of the cycle with both feet down (two phases of half
      this each).
    - ``crouch_m``: how much lower the torso is than with straight legs (knees bent).
    - ``foot_spacing_m``: lateral distance between the sole centres (None: the robot's
      own, both legs straight).
    - ``torso_pitch_deg``: trunk lean forward, held by the hips (the torso pitches, the
      soles stay flat); ``torso_roll_deg``: amplitude of the pelvis list (the swing side
      drops); ``torso_yaw_deg``: amplitude of the pelvis turn (the swing side's hip
      comes forward; largest at the strike).
    - ``arm_swing_deg``: shoulder pitch amplitude (each hand forward when the opposite
      foot strikes); ``arm_pitch_deg``: shoulder pitch offset (hands forward);
      ``arm_abduction_deg``: arms out sideways from hanging (0 hanging, 90 the T pose);
      ``elbow_deg``: elbow bend towards the body.
    - ``head_pan_deg`` (left positive), ``head_tilt_deg`` (chin down positive).
    - ``zmp_margin_m``: the least distance the multi-body ZMP must keep from the support
      polygon's edge in every frame.
    - ``zmp_roll_m``: how far the ZMP travels forward under the support sole during single
      support (heel to toe, centred on the sole centre); ``zmp_inset_m``: the single
      support ZMP this much inward of the sole centre (less sideways sway, less margin).
    - ``swing_ramp``: the swing foot's horizontal profile (0: minimum jerk; else the share
      of the swing its speed takes to rise to a cruise, and to fall from it:
      :func:`~biped.gait.footsteps.swing_advance`).
    - ``swing_shape``: the swing foot's height profile; ``swing_pitch_deg``: the swing
      sole's toe-down pitch at its highest, turning about the sole's front edge so the toe
      keeps the step height's clearance (0: level all the way; it lifts and lands level
      either way); it spares the ankle's dorsiflexion early in the swing.
    - ``start_s``/``stop_s``: the weight shift from standing into the first step and the
      settling after the last one (None: one period, at least 0.6 s).
    - ``upper``: curves of the cycle's phase for arm and head joints (body joint names,
      degrees); a joint they name follows its curve (its swing fading in and out about
      the curve's mean when starting and stopping) instead of the arm and head
      parameters above.  The planner balances their mass like every other link's.
    """

    period_s: float = 1.2
    stride_m: float = 0.08
    step_height_m: float = 0.012
    double_support: float = 0.2
    crouch_m: float = 0.02
    foot_spacing_m: float | None = None
    torso_pitch_deg: float = 0.0
    torso_roll_deg: float = 0.0
    torso_yaw_deg: float = 0.0
    arm_swing_deg: float = 0.0
    arm_pitch_deg: float = 0.0
    arm_abduction_deg: float = 10.0
    elbow_deg: float = 0.0
    head_pan_deg: float = 0.0
    head_tilt_deg: float = 0.0
    zmp_margin_m: float = 0.01
    zmp_roll_m: float = 0.0
    zmp_inset_m: float = 0.01
    swing_ramp: float = 0.0
    swing_shape: SwingShape = SwingShape.BUMP
    swing_pitch_deg: float = 6.0
    start_s: float | None = None
    stop_s: float | None = None
    upper: JointCurves | None = None

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "upper":
                if v is not None and not isinstance(v, JointCurves):
                    raise GaitParamError(f"{type(v).__name__} is not a JointCurves",
                                         key=f.name)
                continue
            if f.name == "swing_shape":
                if not isinstance(v, SwingShape):
                    try:
                        object.__setattr__(self, f.name, SwingShape(v))
                    except ValueError:
                        valid = ", ".join(s.value for s in SwingShape)
                        raise GaitParamError(f"{v!r} is not a swing shape; valid: {valid}",
                                             key=f.name) from None
                continue
            if v is None and f.name in ("foot_spacing_m", "start_s", "stop_s"):
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise GaitParamError(f"{v!r} must be a finite number", key=f.name)
        rules = [
            ("period_s", self.period_s > 0, "must be > 0"),
            ("stride_m", self.stride_m >= 0, "must be >= 0 (forward walking)"),
            ("step_height_m", self.step_height_m >= 0, "must be >= 0"),
            ("double_support", 0.02 <= self.double_support <= 0.8, "valid: 0.02 .. 0.8"),
            ("crouch_m", self.crouch_m > 0.002, "must be > 0.002 (straight knees are "
                                                "singular)"),
            ("foot_spacing_m", self.foot_spacing_m is None or self.foot_spacing_m > 0,
             "must be > 0"),
            ("zmp_margin_m", self.zmp_margin_m >= 0, "must be >= 0"),
            ("zmp_roll_m", self.zmp_roll_m >= 0, "must be >= 0"),
            ("swing_ramp", 0 <= self.swing_ramp <= 0.5, "valid: 0 .. 0.5"),
            ("arm_abduction_deg", -30 <= self.arm_abduction_deg <= 180, "valid: -30 .. 180"),
            ("start_s", self.start_s is None or self.start_s > 0, "must be > 0"),
            ("stop_s", self.stop_s is None or self.stop_s > 0, "must be > 0"),
        ]
        for key, ok, rule in rules:
            if not ok:
                raise GaitParamError(f"{getattr(self, key)!r} {rule}", key=key)

    @property
    def single_support_s(self) -> float:
        """Duration of one single-support phase (one swing)."""
        return self.period_s * (1.0 - self.double_support) / 2.0

    @property
    def start_duration_s(self) -> float:
        return self.start_s if self.start_s is not None else max(self.period_s, 0.6)

    @property
    def stop_duration_s(self) -> float:
        return self.stop_s if self.stop_s is not None else max(self.period_s, 0.6)
