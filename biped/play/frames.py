"""The walk's frames, sampled and mapped onto the servos a chunk at a time (numpy per chunk,
not per frame), each handed out with its own clamps and slow-downs so that only the frames
sent are counted."""

from __future__ import annotations

import numpy as np

from biped.play.protocols import PlayableWalk
from biped.play.schedule import ScheduledFrame
from biped.servo.mapping import Mapped

__all__ = ["LOOKAHEAD_S", "WalkFrames", "chunk_frames", "sampled_ahead_s"]

#: walking time sampled and mapped ahead in one go
LOOKAHEAD_S = 0.1


def chunk_frames(rate_hz: float, lookahead_s: float = LOOKAHEAD_S) -> int:
    """Frames sampled and mapped in one go: ``lookahead_s`` of walking, at least one."""
    return max(1, round(float(rate_hz) * lookahead_s))


def sampled_ahead_s(rate_hz: float, lookahead_s: float = LOOKAHEAD_S) -> float:
    """How far past frame k's time the walk has been sampled when frame k has been sent:
    the player prepares frame k + 1 while k is on the wire, and that may begin a chunk, so
    up to frame k + chunk.  A stop asked then must leave that much of the plan as it was
    (the robot gait's notice, :data:`biped.gait.track.STOP_NOTICE_S`, is more)."""
    return chunk_frames(rate_hz, lookahead_s) / float(rate_hz)


class WalkFrames:
    """Frame ``k`` is the walk at ``k / rate``.

    A chunk is mapped with the last sent frame as ``previous_deg``, so consecutive chunks
    are the same as one whole-trajectory map.  After skipped frames the buffered rows are
    still valid: their slew limit per frame is a limit per ``1 / rate`` of walking time, and
    the skipped time passed too.
    """

    def __init__(self, walk: PlayableWalk, servomap, rate_hz: float, *,
                 lookahead_s: float = LOOKAHEAD_S) -> None:
        self.walk = walk
        self.map = servomap
        self.rate_hz = float(rate_hz)
        self.chunk = chunk_frames(self.rate_hz, lookahead_s)
        self._start = 0
        self._frames: list[ScheduledFrame] = []
        self._mapped: Mapped | None = None

    def get(self, k: int, previous_deg: np.ndarray | None) -> tuple[ScheduledFrame, Mapped]:
        """Frame ``k`` and its mapping (one frame: arrays ``(S,)`` over every config servo);
        ``previous_deg`` (the last frame sent) is used when a new chunk is mapped."""
        i = k - self._start
        if self._mapped is None or not 0 <= i < len(self._frames):
            times = (k + np.arange(self.chunk)) / self.rate_hz
            self._frames = self.walk.at_many(times)
            angles = np.stack([f.angles for f in self._frames])
            # the paper's walk is in skeleton angles, the robot gait's already in servo angles
            to_servos = self.map.map_joints if self.walk.joint_space else self.map.map
            self._mapped = to_servos(angles, rate_hz=self.rate_hz, previous_deg=previous_deg)
            self._start, i = k, 0
        return self._frames[i], self._mapped.frame(i)
