"""The support polygon and the ZMP's margin inside it, one rule for the planner, the track
and the mood's factors: the hull of the soles on the ground (each sole's hull about its
centre, turned by its heading), and the signed distance of a point inside it (negative:
outside; -inf with no foot down)."""

from __future__ import annotations

import math

import numpy as np

from biped.gait.body import convex_hull
from biped.gait.zmp import polygon_margin

__all__ = ["support_polygons", "support_margins"]


def _turned(polygon: np.ndarray, yaw: float) -> np.ndarray:
    if yaw == 0.0:
        return polygon
    c, s = math.cos(yaw), math.sin(yaw)
    return polygon @ np.array([[c, s], [-s, c]])


def support_polygons(polygons: tuple[np.ndarray, np.ndarray], feet: np.ndarray,
                     contact: np.ndarray, yaw: np.ndarray | None = None
                     ) -> list[np.ndarray]:
    """Each frame's support polygon (K_i, 2), counter-clockwise; (0, 2) with no foot down.
    ``polygons``: the soles' hulls [left, right] about their centres; ``feet`` (N, 2, >=2)
    the sole centres, ``contact`` (N, 2), ``yaw`` (N, 2) the soles' headings in radians
    (default 0).  Frames with the same feet down at the same places share one hull."""
    n = len(feet)
    yaw = np.zeros((n, 2)) if yaw is None else yaw
    out: list[np.ndarray] = []
    hulls: dict = {}
    for i in range(n):
        down = tuple(k for k in range(2) if contact[i, k])
        key = (down,) + tuple(np.round(feet[i, list(down), :2], 9).ravel()) \
            + tuple(np.round(yaw[i, list(down)], 9))
        if key not in hulls:
            pts = [_turned(polygons[k], yaw[i, k]) + feet[i, k, :2] for k in down]
            hulls[key] = convex_hull(np.concatenate(pts)) if len(pts) > 1 else \
                (pts[0] if pts else np.zeros((0, 2)))
        out.append(hulls[key])
    return out


def support_margins(polygons: tuple[np.ndarray, np.ndarray], feet: np.ndarray,
                    contact: np.ndarray, points: np.ndarray, yaw: np.ndarray | None = None
                    ) -> tuple[list[np.ndarray], np.ndarray]:
    """The support polygons (:func:`support_polygons`) and the signed distance (N,) of
    ``points`` (N, 2) inside each (-inf with no foot down)."""
    polys = support_polygons(polygons, feet, contact, yaw)
    margin = np.full(len(points), -np.inf)
    for i, poly in enumerate(polys):
        if len(poly) >= 3:
            margin[i] = polygon_margin(points[i:i + 1], poly)[0]
    return polys, margin
