"""Rotation helpers, vectorised over leading axes (numpy only).

Quaternions are (w, x, y, z) as in MJCF; matrices act on column vectors, so a frame's
rotation matrix has the frame's x, y, z axes in its columns.
"""

from __future__ import annotations

import numpy as np

__all__ = ["quat_to_matrix", "axis_angle_matrix", "rpy_matrix", "rotation_vector",
           "matrix_rpy"]


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """(..., 4) quaternions (w, x, y, z), normalised here, -> (..., 3, 3)."""
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def axis_angle_matrix(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotation by ``angle`` (...,) radians about unit ``axis`` (3,) or (..., 3) (Rodrigues)."""
    a = np.asarray(axis, dtype=float)
    t = np.asarray(angle, dtype=float)
    a = np.broadcast_to(a, t.shape + (3,))
    c, s = np.cos(t)[..., None, None], np.sin(t)[..., None, None]
    x, y, z = a[..., 0], a[..., 1], a[..., 2]
    zero = np.zeros_like(x)
    k = np.stack([np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1),
                  np.stack([-y, x, zero], -1)], -2)
    outer = a[..., :, None] * a[..., None, :]
    return c * np.eye(3) + s * k + (1 - c) * outer


def rpy_matrix(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Rz(yaw) @ Ry(pitch) @ Rx(roll) for arrays of angles (radians) of one shape."""
    r, p, y = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (roll, pitch, yaw)))
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.stack([
        np.stack([cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr], -1),
        np.stack([sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr], -1),
        np.stack([-sp, cp * sr, cp * cr], -1),
    ], -2)


def matrix_rpy(m: np.ndarray) -> np.ndarray:
    """(..., 3, 3) -> (..., 3) roll, pitch, yaw with m = Rz(yaw) Ry(pitch) Rx(roll)."""
    roll = np.arctan2(m[..., 2, 1], m[..., 2, 2])
    pitch = np.arcsin(np.clip(-m[..., 2, 0], -1.0, 1.0))
    yaw = np.arctan2(m[..., 1, 0], m[..., 0, 0])
    return np.stack([roll, pitch, yaw], -1)


def rotation_vector(m: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrices -> (..., 3) rotation vectors (axis * angle, the log map).
    Accurate near the identity (the use here: orientation errors of an IK)."""
    m = np.asarray(m, dtype=float)
    v = np.stack([m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0],
                  m[..., 1, 0] - m[..., 0, 1]], -1) * 0.5  # sin(angle) * axis
    s = np.linalg.norm(v, axis=-1)
    c = np.clip((np.trace(m, axis1=-2, axis2=-1) - 1.0) * 0.5, -1.0, 1.0)
    angle = np.arctan2(s, c)
    scale = np.where(s > 1e-12, angle / np.where(s > 1e-12, s, 1.0), 1.0)
    out = v * scale[..., None]
    # angle near pi: sin ~ 0 loses the axis; take it from the symmetric part
    big = angle > np.pi - 1e-6
    if np.any(big):
        mb = m[big]
        sym = (mb + np.swapaxes(mb, -1, -2)) * 0.5 - np.eye(3) * c[big][:, None, None]
        k = np.argmax(np.abs(np.diagonal(sym, axis1=-2, axis2=-1)), axis=-1)
        ax = sym[np.arange(len(k)), :, k]
        ax /= np.linalg.norm(ax, axis=-1, keepdims=True)
        out[big] = ax * angle[big][:, None]
    return out
