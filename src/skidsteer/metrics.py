"""Path metrics: distance, path length, body-point tracks, fitted circles. Pure numpy/scipy.

All positions are in metres in the frame they are given in (plane coordinates for the
trajectory helpers).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares


def path_length(points: np.ndarray) -> float:
    """Sum of segment lengths of a polyline, shape (N, d), m."""
    p = np.asarray(points, dtype=float)
    if len(p) < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


def displacement(points: np.ndarray) -> float:
    """Straight-line distance from first to last point, m."""
    p = np.asarray(points, dtype=float)
    return float(np.linalg.norm(p[-1] - p[0]))


def body_point_track(xy: np.ndarray, yaw: np.ndarray, point: tuple[float, float]) -> np.ndarray:
    """Plane path (N, 2) of a point fixed to the body at ``point = (x, y)`` in body axes.

    ``xy`` is the CG path in plane coordinates, ``yaw`` the heading (rad). The thesis's
    marker is at ``(-0.23, 0)``: 0.23 m behind the CG.
    """
    c, s = np.cos(yaw), np.sin(yaw)
    px, py = point
    return np.column_stack([xy[:, 0] + c * px - s * py, xy[:, 1] + s * px + c * py])


def fit_circle(points: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Least-squares circle through planar points: ``(centre, radius, rms residual)``, m.

    Algebraic (Kåsa) fit for the start, refined by minimising the geometric distances
    ``|p − c| − R`` (``scipy.optimize.least_squares``).
    """
    p = np.asarray(points, dtype=float)
    if len(p) < 3:
        raise ValueError("fit_circle: needs at least 3 points")
    x, y = p[:, 0], p[:, 1]
    a = np.column_stack([2 * x, 2 * y, np.ones_like(x)])
    sol, *_ = np.linalg.lstsq(a, x * x + y * y, rcond=None)
    c0 = sol[:2]
    r0 = float(np.sqrt(max(sol[2] + c0 @ c0, 0.0)))
    scale = max(float(np.ptp(p, axis=0).max()), 1e-12)

    def resid(q):
        return np.hypot(x - q[0], y - q[1]) - q[2]

    res = least_squares(resid, np.array([*c0, r0 if r0 > 0 else scale]), x_scale=scale)
    c, r = res.x[:2], abs(float(res.x[2]))
    return c, r, float(np.sqrt(np.mean(res.fun**2)))
