"""Closed-form checks of the rotations (:mod:`skidsteer.physics.frames`), REP-103 conventions.

Expected values come from the right-hand rule, not from the module: a rotation by +90° about
z takes x to y and y to −x; about x takes y to z; about y takes z to x (cyclic x → y → z).
REP-103 roll–pitch–yaw is fixed-axis: roll about x first, then pitch about the (fixed) y,
then yaw about z, so the matrix acting on body vectors is Rz(yaw) Ry(pitch) Rx(roll).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.physics.frames import matrix_from_rpy, rot_x, rot_y, rot_z, rpy_from_matrix

EX, EY, EZ = np.eye(3)
Q = math.pi / 2
ANGLES = (0.3, -1.2, 2.9)
# Products of a few sines and cosines: round-off of order 1e-16.
EXACT = 1e-14


@pytest.mark.parametrize(("rot", "moves", "to", "fixed"), [
    (rot_x, EY, EZ, EX), (rot_y, EZ, EX, EY), (rot_z, EX, EY, EZ)])
def test_quarter_turns_follow_the_right_hand_rule(rot, moves, to, fixed):
    r = rot(Q)
    np.testing.assert_allclose(r @ moves, to, atol=EXACT)
    np.testing.assert_allclose(r @ to, -moves, atol=EXACT)
    np.testing.assert_allclose(r @ fixed, fixed, atol=EXACT)


@pytest.mark.parametrize("rot", [rot_x, rot_y, rot_z])
@pytest.mark.parametrize("angle", ANGLES)
def test_general_angle_rotates_by_that_angle_in_its_plane(rot, angle):
    """About axis k, the vector e_i (i the next axis cyclically) goes to
    cos θ e_i + sin θ e_j (j the one after), and k stays put."""
    k = {rot_x: 0, rot_y: 1, rot_z: 2}[rot]
    i, j = (k + 1) % 3, (k + 2) % 3
    r = rot(angle)
    e = np.eye(3)
    np.testing.assert_allclose(r @ e[i], math.cos(angle) * e[i] + math.sin(angle) * e[j],
                               atol=EXACT)
    np.testing.assert_allclose(r @ e[j], -math.sin(angle) * e[i] + math.cos(angle) * e[j],
                               atol=EXACT)
    np.testing.assert_allclose(r @ e[k], e[k], atol=EXACT)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=EXACT)
    assert np.linalg.det(r) == pytest.approx(1.0, abs=EXACT)


@pytest.mark.parametrize("slope_deg,uphill", [(0.0, 0.0), (12.0, 0.7), (35.0, -2.5)])
def test_plane_pose_is_the_attitude_of_the_plane_times_the_heading(slope_deg, uphill):
    """The closed form of :func:`skidsteer.models.base.plane_pose` against the matrices it
    abbreviates: position ``P (x, y, h)``, attitude ``rpy(P Rz(ψ))``, one sample at a time
    (1e-12: round-off of the two orders of the same products)."""
    from skidsteer.models.base import plane_pose
    from skidsteer.physics.terrain import Plane

    plane = Plane(slope=math.radians(slope_deg), uphill=uphill)
    rng = np.random.default_rng(4)
    xy, heading = rng.normal(size=(20, 2)), rng.uniform(-4.0, 4.0, 20)
    pose = plane_pose(plane, xy, heading, 0.24)
    p = plane.rotation()
    for i in range(20):
        np.testing.assert_allclose(pose[i, :3], p @ np.array([*xy[i], 0.24]), atol=1e-12)
        np.testing.assert_allclose(pose[i, 3:], rpy_from_matrix(p @ rot_z(heading[i])),
                                   atol=1e-12)


def test_positive_pitch_is_nose_down_and_positive_roll_lowers_the_right_side():
    """REP-103 (y left): pitch +θ about y takes the nose (body x) to (cos θ, 0, −sin θ);
    roll +φ about x lifts the left side (body y) to (0, cos φ, sin φ)."""
    th = math.radians(10.0)
    np.testing.assert_allclose(matrix_from_rpy(0.0, th, 0.0) @ EX,
                               [math.cos(th), 0.0, -math.sin(th)], atol=EXACT)
    np.testing.assert_allclose(matrix_from_rpy(th, 0.0, 0.0) @ EY,
                               [0.0, math.cos(th), math.sin(th)], atol=EXACT)


def test_rpy_is_fixed_axis_roll_then_pitch_then_yaw():
    """Roll 90°, pitch 90°, yaw 0: body y goes by roll to z, by pitch about y to x; body z
    goes by roll to −y, which pitch (about y) leaves alone. The other order (pitch first)
    would give y → y → z."""
    r = matrix_from_rpy(Q, Q, 0.0)
    np.testing.assert_allclose(r @ EY, EX, atol=EXACT)
    np.testing.assert_allclose(r @ EZ, -EY, atol=EXACT)
    r = matrix_from_rpy(0.0, Q, Q)  # x → (pitch) −z → (yaw) −z; z → x → y
    np.testing.assert_allclose(r @ EX, -EZ, atol=EXACT)
    np.testing.assert_allclose(r @ EZ, EY, atol=EXACT)


def test_rpy_from_matrix_inverts_for_each_angle_alone_and_together():
    for rpy in ([0.3, 0.0, 0.0], [0.0, -0.7, 0.0], [0.0, 0.0, 2.5], [0.1, -0.2, -3.0],
                [-2.8, 1.2, 0.4]):
        np.testing.assert_allclose(rpy_from_matrix(matrix_from_rpy(*rpy)), rpy, atol=1e-12)


def test_rpy_from_matrix_takes_a_stack():
    rpys = np.array([[0.1, 0.2, 0.3], [-0.4, 0.5, -0.6]])
    stack = np.stack([matrix_from_rpy(*r) for r in rpys])
    out = rpy_from_matrix(stack)
    assert out.shape == (2, 3)
    np.testing.assert_allclose(out, rpys, atol=1e-12)


def test_pitch_of_a_matrix_just_past_the_pole_is_clipped_not_nan():
    """Round-off can push −R[2,0] a hair beyond ±1 at pitch ±90°; arcsin would give NaN.
    The clip must hold it at exactly ±π/2 on both sides."""
    for sign in (1.0, -1.0):
        r = np.zeros((3, 3))
        r[2, 0] = -sign * (1.0 + 1e-15)
        r[0, 2] = sign
        r[1, 1] = 1.0
        assert rpy_from_matrix(r)[1] == sign * Q
