"""``biped play``: stream a mood's walk to the servos at frame rate.

The parts, in the order a play uses them:

- :mod:`.session`: one play from its request (checks, config, walks, bus, servos, player);
- :mod:`.schedule`: moods in turn and the crossfades; :mod:`.clock`: the deadline scheduler,
  the virtual clock of ``--fast``, real-time priority;
- :mod:`.runner`: the :class:`Player`, the sequence on an open bus and its faults, built from
  :mod:`.servos` (the servos driven), :mod:`.start` (the start guard), :mod:`.torque`
  (torque on and off), :mod:`.ramp` (soft start and stop), :mod:`.frames` (the walk mapped
  ahead), :mod:`.loop` (one frame: send, read, record, housekeeping), :mod:`.reads` (the
  read-failure policy), :mod:`.recorder` (statistics, clamp tally, telemetry of the frames
  sent), :mod:`.stop` (signals and where the walk ends);
- :mod:`.telemetry` (the per-frame CSV), :mod:`.status` (status line, summary);
- :mod:`.calibration`: ``biped calibrate``.
"""

from biped.play.clock import FrameScheduler, RealClock, VirtualClock, realtime_priority
from biped.play.ramp import ramp_frames, smoothstep
from biped.play.runner import Player, PlayOptions, PlayResult
from biped.play.schedule import Schedule, ScheduleEntry, ScheduledWalk, parse_schedule, single_mood
from biped.play.session import PlayRequest, play
from biped.play.stop import EXIT_INTERRUPTED, StopControl
from biped.play.telemetry import Telemetry

__all__ = [
    "EXIT_INTERRUPTED",
    "FrameScheduler",
    "Player",
    "PlayOptions",
    "PlayRequest",
    "PlayResult",
    "RealClock",
    "Schedule",
    "ScheduleEntry",
    "ScheduledWalk",
    "StopControl",
    "Telemetry",
    "VirtualClock",
    "parse_schedule",
    "play",
    "ramp_frames",
    "realtime_priority",
    "single_mood",
    "smoothstep",
]
