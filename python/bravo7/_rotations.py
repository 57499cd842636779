"""Rotation matrices as unit quaternions, for the MCAP logs' /tf (x, y, z, w, as ROS orders them)
and the viewer's scene nodes (w, x, y, z, as viser does): one method for both."""

from __future__ import annotations

import numpy as np


def quaternions(rotations: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) as x, y, z, w with w >= 0 of rotation matrices (..., 3, 3), by
    Shepperd's method: each from the largest of w, x, y, z (chosen by the trace and the diagonal),
    accurate at every angle, half-turns included."""
    m = rotations
    m00, m11, m22 = m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]
    # 4 w^2, 4 x^2, 4 y^2, 4 z^2; the off-diagonal sums and differences are 4 times the products.
    squares = np.stack([1.0 + m00 + m11 + m22, 1.0 + m00 - m11 - m22, 1.0 - m00 + m11 - m22, 1.0 - m00 - m11 + m22], axis=-1)
    wx, wy, wz = m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0], m[..., 1, 0] - m[..., 0, 1]
    xy, xz, yz = m[..., 0, 1] + m[..., 1, 0], m[..., 0, 2] + m[..., 2, 0], m[..., 1, 2] + m[..., 2, 1]
    largest = np.argmax(squares, axis=-1)
    s = 2.0 * np.sqrt(np.maximum(np.take_along_axis(squares, largest[..., None], axis=-1)[..., 0], 1e-300))  # 4 |largest|
    # Each row: (x, y, z, w) times s, for the largest being w, x, y, z.
    times_s = np.stack(
        [
            np.stack([wx, wy, wz, 0.25 * s * s], axis=-1),
            np.stack([0.25 * s * s, xy, xz, wx], axis=-1),
            np.stack([xy, 0.25 * s * s, yz, wy], axis=-1),
            np.stack([xz, yz, 0.25 * s * s, wz], axis=-1),
        ],
        axis=-2,
    )
    q = np.take_along_axis(times_s, largest[..., None, None], axis=-2)[..., 0, :] / s[..., None]
    q *= np.where(q[..., 3:4] < 0, -1.0, 1.0)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)
