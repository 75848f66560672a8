"""The defaults that more than one module states, each said once.

The command line (``biped play``, ``dump``, ``plot``), the Python API
(:class:`biped.play.PlayRequest`, :class:`biped.play.PlayOptions`) and the checks in
:mod:`biped.validate` take them from here, so a default cannot differ between them.
"""

from __future__ import annotations

import enum
from typing import Final, Literal, Union

#: frames per second of ``biped play``: the ROBOTIS OP3 framework's 8 ms control cycle
#: (its ``op3_manager`` runs the motion modules every 8 ms)
RATE_HZ: Final = 125.0
#: the highest frame rate ``biped play`` takes (a frame must fit a sync write and a read)
MAX_RATE_HZ: Final = 1000.0

#: ``--speed auto``: as fast as the servos' speed limits let every shipped mood walk
#: (:func:`biped.gait.tempo.robot_speed`)
AUTO: Final = "auto"
#: a playback speed: a factor on the mood's own tempo, or :data:`AUTO`
Speed = Union[float, Literal["auto"]]
#: the default playback speed of ``play`` (and of ``dump`` / ``plot`` in servo space)
SPEED: Final[Speed] = AUTO
#: the largest speed factor taken: 4 x the mood's own tempo is far beyond any servo
MAX_SPEED: Final = 4.0

#: with ``--fast`` (no waiting) a walk is bounded to this much walking time, so that a
#: mistyped count cannot keep a core busy for hours: 10 minutes of walking is 75,000
#: frames at 125 Hz, about 1.5 minutes of one core (60 s of walking took 9.6 s here)
FAST_MAX_WALK_S: Final = 600.0

class Gait(enum.Enum):
    """Which walk is played: the balanced walk planned for the robot's body, or exactly the
    paper's (for plots, BVH, and a robot hung on a stand)."""

    ROBOT = "robot"
    PAPER = "paper"


#: the walk ``play`` and ``dump --space servo`` use
GAIT: Final = Gait.ROBOT

#: ramps (soft start and stop) move no joint faster than this fraction of its speed limit
RAMP_FRACTION: Final = 0.5
#: a servo whose reads fail this long in a row stops the walk
SILENT_S: Final = 0.5

__all__ = ["AUTO", "GAIT", "Gait", "FAST_MAX_WALK_S", "MAX_RATE_HZ", "MAX_SPEED", "RAMP_FRACTION", "RATE_HZ",
           "SILENT_S", "SPEED", "Speed"]
