"""The paper's skeleton: 21 objects in one hierarchy rooted at the pelvis.

Every joint turns about x, y and z of its local frame except the knees (``*_shin``) and
elbows (``*_forearm``), which have x only.  A degree of freedom is named
``<object>.<axis>``.  Angles are degrees with clinical signs, the same for both sides:

=================  ===========================================
dof                positive direction
=================  ===========================================
``thigh.x``        hip flexion (thigh forward)
``thigh.y``        hip abduction (thigh out to the side)
``thigh.z``        hip internal rotation
``shin.x``         knee flexion
``heel.x``         ankle dorsiflexion (toes up)
``heel.y``         ankle inversion (sole turned inward)
``heel.z``         foot adduction (toes inward)
``toe.x``          toes up (metatarsophalangeal extension)
``upper_arm.x``    shoulder flexion (arm forward)
``upper_arm.y``    shoulder abduction
``upper_arm.z``    shoulder internal rotation
``forearm.x``      elbow flexion
``pelvis.x``       anterior tilt
``pelvis.y``       obliquity: right hip higher than left
``pelvis.z``       rotation: right hip ahead of left
``abdomen/chest/neck/head.x``  forward bend (flexion)
``abdomen/chest/neck/head.y``  as pelvis.y: the right side up (lean left)
``abdomen/chest/neck/head.z``  as pelvis.z: turn to the left
``clavicle.y/.z``  elevation / protraction (shoulder forward)
=================  ===========================================

On a robot's ``pitch-roll`` arm (the OP3's, :class:`biped.synthesis.proportions.ArmKind`)
``upper_arm.x`` is the shoulder pitch, ``upper_arm.y`` the roll out of hanging and
``forearm.x`` the elbow's bend toward the body.

World frame: x forward, y left, z up, ground at z = 0.  A dof's letter is the paper's
anatomical axis: ``.x`` turns about the lateral axis (world y in the rest pose), ``.y``
about the forward axis (world x), ``.z`` about the long/vertical axis (world z); see
:mod:`biped.synthesis.kinematics` for the order of the rotations inside a joint.
"""

from __future__ import annotations

from typing import Mapping

# Objects in hierarchy order (a parent always comes before its children).
OBJECTS: tuple[str, ...] = (
    "pelvis",
    "abdomen",
    "chest",
    "neck",
    "head",
    "right_clavicle",
    "right_upper_arm",
    "right_forearm",
    "right_hand",
    "left_clavicle",
    "left_upper_arm",
    "left_forearm",
    "left_hand",
    "right_thigh",
    "right_shin",
    "right_heel",
    "right_toe",
    "left_thigh",
    "left_shin",
    "left_heel",
    "left_toe",
)

PARENT: Mapping[str, str | None] = {
    "pelvis": None,
    "abdomen": "pelvis",
    "chest": "abdomen",
    "neck": "chest",
    "head": "neck",
    "right_clavicle": "chest",
    "right_upper_arm": "right_clavicle",
    "right_forearm": "right_upper_arm",
    "right_hand": "right_forearm",
    "left_clavicle": "chest",
    "left_upper_arm": "left_clavicle",
    "left_forearm": "left_upper_arm",
    "left_hand": "left_forearm",
    "right_thigh": "pelvis",
    "right_shin": "right_thigh",
    "right_heel": "right_shin",
    "right_toe": "right_heel",
    "left_thigh": "pelvis",
    "left_shin": "left_thigh",
    "left_heel": "left_shin",
    "left_toe": "left_heel",
}

_HINGES = {"right_shin", "left_shin", "right_forearm", "left_forearm"}


def axes_of(obj: str) -> tuple[str, ...]:
    """The rotation axes of one object: ("x",) for knees and elbows, else x, y, z."""
    if obj not in PARENT:
        raise KeyError(obj)
    return ("x",) if obj in _HINGES else ("x", "y", "z")


# Every degree of freedom, in the order used for columns and arrays.
DOFS: tuple[str, ...] = tuple(f"{o}.{a}" for o in OBJECTS for a in axes_of(o))
DOF_INDEX: Mapping[str, int] = {d: i for i, d in enumerate(DOFS)}

# Rotational limits in degrees, clinical signs (Hamill & Knutzen, Biomechanical Basis of
# Human Movement; AAOS ranges of motion).  Same for both sides; keyed by the object's
# name without its side.
_LIMITS_BY_PART: Mapping[str, tuple[float, float]] = {
    "pelvis.x": (-15.0, 25.0),
    "pelvis.y": (-15.0, 15.0),
    "pelvis.z": (-20.0, 20.0),
    "abdomen.x": (-15.0, 40.0),
    "abdomen.y": (-20.0, 20.0),
    "abdomen.z": (-20.0, 20.0),
    "chest.x": (-10.0, 30.0),
    "chest.y": (-15.0, 15.0),
    "chest.z": (-20.0, 20.0),
    "neck.x": (-40.0, 40.0),
    "neck.y": (-25.0, 25.0),
    "neck.z": (-45.0, 45.0),
    "head.x": (-30.0, 30.0),
    "head.y": (-20.0, 20.0),
    "head.z": (-35.0, 35.0),
    "clavicle.x": (-15.0, 15.0),
    "clavicle.y": (-10.0, 30.0),
    "clavicle.z": (-15.0, 15.0),
    "upper_arm.x": (-60.0, 180.0),
    "upper_arm.y": (-30.0, 180.0),
    "upper_arm.z": (-90.0, 70.0),
    "forearm.x": (0.0, 150.0),
    "hand.x": (-70.0, 80.0),
    "hand.y": (-20.0, 35.0),
    "hand.z": (-80.0, 80.0),
    "thigh.x": (-30.0, 125.0),
    "thigh.y": (-30.0, 45.0),
    "thigh.z": (-45.0, 45.0),
    "shin.x": (-5.0, 140.0),
    "heel.x": (-50.0, 30.0),
    "heel.y": (-25.0, 35.0),
    "heel.z": (-30.0, 30.0),
    "toe.x": (-40.0, 80.0),
    "toe.y": (-10.0, 10.0),
    "toe.z": (-10.0, 10.0),
}


def _part(dof: str) -> str:
    obj, axis = dof.split(".")
    for side in ("right_", "left_"):
        if obj.startswith(side):
            obj = obj[len(side):]
    return f"{obj}.{axis}"


JOINT_LIMITS: Mapping[str, tuple[float, float]] = {d: _LIMITS_BY_PART[_part(d)] for d in DOFS}
