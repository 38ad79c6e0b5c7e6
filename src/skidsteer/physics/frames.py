"""Rotations and body↔world transforms (REP-103: x forward, y left, z up), nothing else.

Euler angles follow REP-103 / ROS ``tf``: fixed-axis roll–pitch–yaw, ``R = Rz(yaw) Ry(pitch)
Rx(roll)``. Positive pitch is nose *down* (rotation about the left-pointing y axis), positive
yaw is counter-clockwise seen from above. All angles in radians.
"""

from __future__ import annotations

import numpy as np


def rot_x(angle: float) -> np.ndarray:
    """Rotation by ``angle`` (rad) about x."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: float) -> np.ndarray:
    """Rotation by ``angle`` (rad) about y."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> np.ndarray:
    """Rotation by ``angle`` (rad) about z."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def matrix_from_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """``Rz(yaw) Ry(pitch) Rx(roll)``."""
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


def rpy_from_matrix(r: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw (rad) of rotation matrices, shape (..., 3, 3) -> (..., 3).

    Inverse of :func:`matrix_from_rpy` for ``|pitch| < π/2``.
    """
    r = np.asarray(r)
    yaw = np.arctan2(r[..., 1, 0], r[..., 0, 0])
    pitch = np.arcsin(np.clip(-r[..., 2, 0], -1.0, 1.0))
    roll = np.arctan2(r[..., 2, 1], r[..., 2, 2])
    return np.stack([roll, pitch, yaw], axis=-1)
