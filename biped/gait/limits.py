"""The joints' limits, one rule: the body model's ranges, narrowed by the limits given (a
plan's ``limits_deg``, or the config's servo limits).  The planner reports against them,
the track refuses a walk beyond them, and the mood's arm and head curves are placed inside
them, so all three mean the same limits."""

from __future__ import annotations

from typing import Mapping

import numpy as np

from biped.gait.body import Body
from biped.gait.errors import GaitPlanError

__all__ = ["joint_limits_deg", "config_limits", "limit_arrays"]

Limits = dict[str, tuple[float, float]]


def joint_limits_deg(body: Body, limits_deg: Mapping[str, tuple[float, float]] | None = None,
                     *, strict: bool = True) -> Limits:
    """The model's joint ranges (degrees) within ``limits_deg`` (joint name -> (min, max));
    a name the body lacks is refused (``strict``) or left out."""
    out = {n: (float(np.degrees(r[0])), float(np.degrees(r[1])))
           for n, r in zip(body.joint_names, body.range_rad) if r is not None}
    for name, (lo, hi) in (limits_deg or {}).items():
        if name not in body.joint_index:
            if strict:
                raise GaitPlanError(f"no joint {name!r} in {body.file}", key="limits_deg")
            continue
        a, b = out.get(name, (-np.inf, np.inf))
        out[name] = (max(a, float(lo)), min(b, float(hi)))
    return out


def config_limits(body: Body, config) -> tuple[Limits, np.ndarray | None]:
    """The joint limits within the config's servo limits, and the config's speed limits
    (deg/s) per joint in the body's order (inf for a joint without a servo; None without a
    config)."""
    if config is None:
        return joint_limits_deg(body), None
    from biped.servo.mapping import ServoMap

    smap = ServoMap(config)
    given = {name: (float(smap.lower_deg[i]), float(smap.upper_deg[i]))
             for i, name in enumerate(smap.joints)}
    speed = np.full(body.n_joints, np.inf)
    for i, name in enumerate(smap.joints):
        if name in body.joint_index:
            speed[body.joint_index[name]] = float(smap.speed_limit_dps[i])
    return joint_limits_deg(body, given, strict=False), speed


def limit_arrays(limits: Mapping[str, tuple[float, float]], names: tuple[str, ...]
                 ) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) per joint of ``names`` (degrees; -inf / inf where unlimited)."""
    lo = np.array([limits.get(n, (-np.inf, np.inf))[0] for n in names])
    hi = np.array([limits.get(n, (-np.inf, np.inf))[1] for n in names])
    return lo, hi
