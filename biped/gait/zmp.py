"""The zero-moment point of a multi-body trajectory and the support polygon's margin.

For links i with mass m_i, centre of mass c_i and angular momentum L_i about c_i, the
ground reaction's moment about a point on the ground (z = 0) has no horizontal part at

    p_x = (sum m_i (z_i'' + g) x_i - sum m_i x_i'' z_i - sum L_i,y') / sum m_i (z_i'' + g)
    p_y = (sum m_i (z_i'' + g) y_i - sum m_i y_i'' z_i + sum L_i,x') / sum m_i (z_i'' + g)

(Kajita et al., Introduction to Humanoid Robotics, ch. 3).  Accelerations and momentum
rates come from central differences of three samples of the forward kinematics h apart.
"""

from __future__ import annotations

import numpy as np

from biped.gait.body import Body, Frames
from biped.gait.lipm import GRAVITY
from biped.gait.rotation import axis_angle_matrix, rotation_vector

__all__ = ["zmp_from_links", "multibody_zmp", "polygon_margin", "half_step_momentum"]


def half_step_momentum(r0: np.ndarray, r1: np.ndarray, inertia: np.ndarray,
                       h: float) -> np.ndarray:
    """Angular momentum about the link's COM midway between orientations r0 -> r1."""
    w = rotation_vector(r1 @ np.swapaxes(r0, -1, -2))  # world rotation over h
    norm = np.linalg.norm(w, axis=-1)
    unit = w / np.where(norm > 0, norm, 1.0)[..., None]
    rm = axis_angle_matrix(unit, 0.5 * norm) @ r0
    iw = rm @ inertia @ np.swapaxes(rm, -1, -2)
    return np.einsum("...ab,...b->...a", iw, w / h)


def zmp_from_links(com: np.ndarray, rot: np.ndarray | None, mass: np.ndarray,
                   inertia: np.ndarray | None, h: float,
                   gravity: float = GRAVITY) -> np.ndarray:
    """ZMP (N, 2) from three samples h apart: ``com`` (3, N, L, 3) link centres of mass at
    t-h, t, t+h; ``rot`` (3, N, L, 3, 3) link orientations (None: no rotation term);
    ``mass`` (L,), ``inertia`` (L, 3, 3) about each link's COM in its own frame."""
    c = com[1]
    acc = (com[0] - 2.0 * com[1] + com[2]) / (h * h)
    fz = mass * (acc[..., 2] + gravity)  # (N, L)
    den = fz.sum(axis=1)
    num_x = (fz * c[..., 0] - mass * acc[..., 0] * c[..., 2]).sum(axis=1)
    num_y = (fz * c[..., 1] - mass * acc[..., 1] * c[..., 2]).sum(axis=1)
    if rot is not None and inertia is not None:
        lo = half_step_momentum(rot[0], rot[1], inertia, h)
        hi = half_step_momentum(rot[1], rot[2], inertia, h)
        dl = ((hi - lo) / h).sum(axis=1)  # (N, 3)
        num_x -= dl[:, 1]
        num_y += dl[:, 0]
    return np.stack([num_x / den, num_y / den], axis=1)


def multibody_zmp(body: Body, frames: tuple[Frames, Frames, Frames], h: float) -> np.ndarray:
    """ZMP (N, 2) of ``body`` from its frames at t-h, t, t+h (every link's mass, COM
    acceleration and rate of angular momentum)."""
    com = np.stack([body.link_com(f) for f in frames])
    rot = np.stack([f.rot for f in frames])
    return zmp_from_links(com, rot, body.mass, body.inertia_local, h)


def polygon_margin(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Signed distance (N,) of 2-D ``points`` (N, 2) from the edges of a convex polygon
    (K, 2) given counter-clockwise: positive inside (the distance to the nearest edge),
    negative outside."""
    a = polygon
    b = np.roll(polygon, -1, axis=0)
    e = b - a
    n = np.stack([-e[:, 1], e[:, 0]], axis=1) / np.linalg.norm(e, axis=1)[:, None]  # inward
    d = np.einsum("nkd,kd->nk", points[:, None, :] - a[None], n)
    return d.min(axis=1)
