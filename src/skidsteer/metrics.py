"""Path metrics: distance, path length, body-point tracks, fitted circles. Pure numpy/scipy.

All positions are in metres in the frame they are given in (plane coordinates for the
trajectory helpers). Circles of a turn are fitted to its steady part only
(:func:`steady_circle`; the rule and its constants are documented there and in
docs/validation.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MARKER = (-0.23, 0.0)
"""The thesis's pen marker, body axes (m): 0.23 m behind the CG (thesis 3.3.1)."""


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

    from scipy.optimize import least_squares

    res = least_squares(resid, np.array([*c0, r0 if r0 > 0 else scale]), x_scale=scale)
    c, r = res.x[:2], abs(float(res.x[2]))
    return c, r, float(np.sqrt(np.mean(res.fun**2)))


# ---- circles fitted to the steady part of a turn ---------------------------------------------

STEADY_TOLERANCE = 0.02
"""Relative band of the steady-state rule (:func:`steady_index`): 2 %.

Why 2 %: a body point's path radius is ``|u_P| / |ω|`` (speed of the point over yaw rate), so a
band of ±2 % on each bounds the radius anywhere in the window to within about ±4 % of its final
value, and the start of the window, where the remaining transient sits, is a small part of it;
the fitted diameter of an exponentially settling turn then moves by well under 1 % between a 2 %
and a 1 % band (tests/test_validate.py). A band much tighter than the models' settling (a few
tenths of a percent) would start the window at the end of a run whose output is sampled at
10 ms and leave nothing to fit."""

MIN_TURN = np.pi / 2
"""Least heading change (rad) over the fitted window for a circle to be reported: 90°.

Below a quarter turn an arc is too close to a straight line to fix a diameter (its sagitta,
``R (1 − cos(θ/2))``, falls under 8 % of R at 45°), and a path that turns that little in a
steady window is not what "drew a circle" describes. Within a steady window (radius constant to
the band above) a quarter turn fixes the diameter; a half turn is not needed."""

MAX_RELATIVE_RESIDUAL = 0.05
"""Largest RMS radial residual, as a fraction of the fitted radius, for a path to count as a
circle: 5 %. A window that passes the steady rule has its radius constant to about ±4 %, which
leaves an RMS residual of a few percent of the radius at most; above 5 % the path is a spiral,
a drift or noise, not a circle."""


def point_velocity_body(velocity: np.ndarray, point: tuple[float, float]) -> np.ndarray:
    """Velocity (N, 2) of a body point in body axes, m/s: ``u_P = v + ω × r_P``.

    ``velocity`` is (N, 3): the CG's vx, vy (m/s, body axes) and the yaw rate wz (rad/s);
    ``point`` is (x, y) in body axes, m. In the plane ``ω × r_P = (−ω y_P, ω x_P)``.
    """
    v = np.asarray(velocity, dtype=float)
    px, py = point
    return np.column_stack([v[:, 0] - v[:, 2] * py, v[:, 1] + v[:, 2] * px])


def steady_index(velocity: np.ndarray, point: tuple[float, float] = (0.0, 0.0),
                 tol: float = STEADY_TOLERANCE) -> int:
    """Index of the first sample after which the turn is steady.

    The rule: the point's velocity in body axes (:func:`point_velocity_body`) and the yaw rate
    stay within ``tol`` of their final values (the last sample) from that sample to the end:
    ``|u_P(t) − u_P(T)| ≤ tol |u_P(T)|`` and ``|ω(t) − ω(T)| ≤ tol |ω(T)|``. Both constant is
    what a steady circle is: the point then moves at constant speed on a path of constant
    curvature ``ω / |u_P|`` (a rigid body in plane motion with constant body-axis twist).

    Parameters
    ----------
    velocity : (N, 3) array
        vx, vy (m/s, body axes) and wz (rad/s) of the CG.
    point : (x, y)
        Body point whose circle is wanted, m (body axes).
    tol : float
        Relative band, > 0 (default :data:`STEADY_TOLERANCE`).

    Returns
    -------
    int
        Index into the samples; ``N − 1`` where only the last sample qualifies.
    """
    if not tol > 0:
        raise ValueError(f"steady tolerance = {tol!r}: must be positive")
    u = point_velocity_body(velocity, point)
    w = np.asarray(velocity, dtype=float)[:, 2]
    ok = (np.linalg.norm(u - u[-1], axis=1) <= tol * np.linalg.norm(u[-1])) & (
        np.abs(w - w[-1]) <= tol * abs(w[-1]))
    ok[-1] = True
    bad = np.flatnonzero(~ok)
    return 0 if bad.size == 0 else int(bad[-1] + 1)


@dataclass(frozen=True)
class CircleFit:
    """A least-squares circle through a body point's path over a window, and whether it is one.

    Attributes
    ----------
    fit_diameter : float or None
        Diameter of the least-squares circle through the window's points, m (None where the
        window holds fewer than 3 points or the point does not move).
    residual : float or None
        RMS radial distance of the window's points from that circle, m.
    centre : (2,) array or None
        Its centre, plane coordinates, m.
    centre_body : (2,) array or None
        The centre relative to the CG in body axes (x forward, y left), m, averaged over the
        window: (0, ±R) for a turn about a centre abeam the CG.
    t_from : float
        Start of the window, s.
    turn : float
        Heading change over the window, rad (signed, positive turning left).
    reason : str
        Empty where the path is a circle; else why none is reported.
    """

    fit_diameter: float | None
    residual: float | None
    centre: np.ndarray | None
    centre_body: np.ndarray | None
    t_from: float
    turn: float
    reason: str = ""

    @property
    def diameter(self) -> float | None:
        """The circle's diameter, m; None where the path is no circle (see :attr:`reason`)."""
        return None if self.reason else self.fit_diameter


def steady_circle(t: np.ndarray, xy: np.ndarray, heading: np.ndarray, velocity: np.ndarray,
                  point: tuple[float, float] = (0.0, 0.0), t_from: float | None = None,
                  tol: float = STEADY_TOLERANCE, min_turn: float = MIN_TURN,
                  max_relative_residual: float = MAX_RELATIVE_RESIDUAL) -> CircleFit:
    """Circle through a body point's path over the steady part of a run.

    The window starts at ``t_from`` if given, else at the steady-state rule's first sample
    (:func:`steady_index`: point velocity and yaw rate within ``tol`` of their final values
    from there on) and runs to the end. A least-squares circle (:func:`fit_circle`) is fitted
    to the point's path in the window; no circle is reported (``reason`` says why) where the
    window has fewer than 3 samples, the point does not move, the heading changes by less than
    ``min_turn`` over it, or the RMS radial residual exceeds ``max_relative_residual`` of the
    radius.

    Parameters
    ----------
    t : (N,) array
        Time, s.
    xy : (N, 2) array
        CG path, plane coordinates, m.
    heading : (N,) array
        In-plane heading, rad (wrapped or not).
    velocity : (N, 3) array
        CG vx, vy (m/s, body axes) and yaw rate (rad/s).
    point : (x, y)
        Body point, m (body axes); the thesis's marker is (−0.23, 0).
    t_from : float, optional
        Start of the window, s, instead of the steady-state rule.
    tol, min_turn, max_relative_residual : float
        The rule's constants (:data:`STEADY_TOLERANCE`, :data:`MIN_TURN` in rad,
        :data:`MAX_RELATIVE_RESIDUAL`).

    Returns
    -------
    CircleFit
    """
    t = np.asarray(t, dtype=float)
    i0 = steady_index(velocity, point, tol) if t_from is None else int(
        np.searchsorted(t, t_from - 1e-12))
    i0 = min(i0, len(t) - 1)
    psi = np.unwrap(np.asarray(heading, dtype=float))[i0:]
    turn = float(psi[-1] - psi[0])
    start = float(t[i0])
    p = body_point_track(np.asarray(xy, dtype=float)[i0:], psi, point)
    where = f"steady part from t = {start:.2f} s" if t_from is None else f"from t = {start:.2f} s"
    if len(p) < 3:
        return CircleFit(None, None, None, None, start, turn,
                         f"no steady part: the turn settles only at the end of the run ({where})")
    if float(np.ptp(p, axis=0).max()) < 1e-9:
        return CircleFit(None, None, None, None, start, turn,
                         f"the point does not move ({where})")
    c, r, rms = fit_circle(p)
    rel = (c - np.asarray(xy, dtype=float)[i0:])
    cb = np.column_stack([np.cos(psi) * rel[:, 0] + np.sin(psi) * rel[:, 1],
                          -np.sin(psi) * rel[:, 0] + np.cos(psi) * rel[:, 1]]).mean(axis=0)
    reason = ""
    if abs(turn) < min_turn:
        reason = (f"turns only {np.degrees(abs(turn)):.0f}° in the {where}; a circle needs "
                  f"{np.degrees(min_turn):.0f}°")
    elif rms > max_relative_residual * r:
        reason = (f"not a circle: RMS residual {rms:.3g} m is {100 * rms / r:.0f}% of the "
                  f"radius {r:.3g} m ({where}; limit {100 * max_relative_residual:.0f}%)")
    return CircleFit(2 * r, rms, c, cb, start, turn, reason)


def cg_circle_abeam(marker_diameter: float, offset: float) -> float:
    """CG circle diameter implied by a marker circle when the turning centre is abeam the CG.

    A rigid body turning steadily about a centre C at body coordinates (x_c, y_c) from the
    CG: the CG's circle has radius ``√(x_c² + y_c²)`` and a marker on the centreline at
    (−d, 0) one of ``√((x_c + d)² + y_c²)``, so in general ``R_cg² = R_m² − 2 x_c d − d²``.
    The CG's velocity is ``ω ẑ × (CG − C) = ω (y_c, −x_c)`` in body axes: x_c = −v_y/ω. With C
    abeam the CG (x_c = 0: the CG moves straight ahead in body axes, no side-slip, which is
    where the front and rear lateral forces balance in a slow steady turn, and where every
    model's path puts it: see ``CircleFit.centre_body``) the radii obey
    ``R_m² = R_cg² + d²``, so ``D_cg = 2 √((D_m/2)² − d²)``: 2·√(0.39² − 0.23²) ≈ 0.63 m for
    the thesis's 0.78 m marker circle and d = 0.23 m (docs/validation.md).
    """
    r = marker_diameter / 2
    if not (np.isfinite(r) and r >= abs(offset)):
        raise ValueError(f"marker diameter {marker_diameter!r} m: must be at least twice the "
                         f"marker offset {abs(offset)} m for a centre abeam the CG")
    return float(2 * np.sqrt(r * r - offset * offset))


def cg_circle_on_centreline(marker_diameter: float, offset: float) -> float:
    """CG circle diameter implied by a marker circle when the turning centre lies on the body's
    centreline ahead of the CG (y_c = 0, x_c > 0, same notation as :func:`cg_circle_abeam`):
    then ``R_m = x_c + d`` and ``R_cg = x_c``, so ``D_cg = D_m − 2d``. This is the thesis's
    inference: 0.78 − 2·0.23 = 0.32 m. It makes the CG's velocity ``ω (0, −x_c)`` purely
    sideways in body axes: the robot would crab, not drive forward."""
    if not (np.isfinite(marker_diameter) and marker_diameter >= 2 * abs(offset)):
        raise ValueError(f"marker diameter {marker_diameter!r} m: must be at least twice the "
                         f"marker offset {abs(offset)} m")
    return float(marker_diameter - 2 * abs(offset))
