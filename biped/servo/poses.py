"""The robot's named poses, named apart.

"Zero pose" means two things.  In ROBOTIS's terms it is the pose where every servo stands at
its zero position (2048 on an XM430): the OP3 standing straight with its arms stretched out
sideways.  biped calls that the **home pose (T pose)**.  ``biped calibrate`` needs another one,
the **calibration pose**: standing straight, arms hanging, feet flat, head level -- the pose
where every skeleton angle is 0, so that each servo's angle there is its ``offset``.  On the
OP3 the two differ in the shoulder rolls (offsets -90 / +90): calibrating in the home pose
would set them to 0.
"""

from __future__ import annotations

from enum import Enum

__all__ = ["Pose", "CALIBRATION_POSE", "HOME_POSE", "REST_POSE"]


class Pose(str, Enum):
    """Where an emulated or simulated robot stands at start."""

    REST = "rest"  # the config's rest_pose: knees bent, where a walk starts and ends
    HOME = "home"  # every servo at its zero position: ROBOTIS's zero pose, the T pose
    CALIBRATION = "calibration"  # every servo at its offset: standing, arms hanging

    @classmethod
    def parse(cls, name: str) -> "Pose":
        """A pose by name; "zero" is ROBOTIS's word for the home pose."""
        return cls.HOME if name == "zero" else cls(name)


#: how each pose is named to the user
HOME_POSE = "home pose (T pose: standing straight, arms out sideways; ROBOTIS's zero pose)"
CALIBRATION_POSE = "calibration pose (standing straight, arms hanging, feet flat, head level)"
REST_POSE = "rest pose (the config's rest_pose: knees bent, where a walk starts and ends)"
