"""Soft start and soft stop: a ramp between two poses at a safe speed, never a jump.

All joints move together along a straight line in joint space with a smoothstep profile
(zero speed at both ends).  The duration is chosen so that no joint exceeds
``fraction`` of its own speed limit; the profile's peak speed is 1.5 times its mean, which
the duration accounts for.  Rounding to whole frames only lengthens the ramp.
"""

from __future__ import annotations

import math

import numpy as np

#: the profile's peak speed over its mean speed (smoothstep: 3/2)
PEAK_OVER_MEAN = 1.5


def smoothstep(s):
    """``3 s^2 - 2 s^3`` of ``s`` clipped to [0, 1]: from 0 to 1 with zero slope at both
    ends (the ramps' speed profile, the schedule's crossfade weight); a number or an array."""
    s = np.clip(s, 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s)


def ramp_frames(
    start_deg: np.ndarray,
    end_deg: np.ndarray,
    speed_limit_dps: np.ndarray,
    rate_hz: float,
    *,
    fraction: float = 0.5,
    min_duration_s: float = 0.25,
) -> np.ndarray:
    """Poses (F, S) in joint degrees from ``start_deg`` (exclusive) to ``end_deg`` (inclusive).

    Frame ``f`` (1-based) is the pose at ``f / rate`` after the start; the last one is
    exactly ``end_deg``.  No joint moves faster than ``fraction * speed_limit_dps``
    (deg/s) between frames.  Returns at least one frame (the end pose).
    """
    start = np.asarray(start_deg, dtype=float)
    end = np.asarray(end_deg, dtype=float)
    limit = np.asarray(speed_limit_dps, dtype=float)
    if start.shape != end.shape or start.shape != limit.shape:
        raise ValueError("start, end and speed limits must have one value per servo")
    if not (0 < fraction <= 1):
        raise ValueError("fraction must be in (0, 1]")
    delta = end - start
    allowed = fraction * np.where(limit > 0, limit, np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        per_joint = np.where(np.abs(delta) > 0, PEAK_OVER_MEAN * np.abs(delta) / allowed, 0.0)
    duration = max(float(np.max(per_joint, initial=0.0)), min_duration_s)
    n = max(1, int(math.ceil(duration * rate_hz - 1e-9)))
    s = smoothstep(np.arange(1, n + 1) / n)
    frames = start[None, :] + s[:, None] * delta[None, :]
    frames[-1] = end
    return frames
