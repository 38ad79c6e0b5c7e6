import math

import numpy as np
import pytest

import skidsteer as ss
from skidsteer.frames import matrix_from_rpy, rot_z, rpy_from_matrix


@pytest.mark.parametrize("slope,uphill,heading", [(10, 0, 0), (10, 0, 90), (15, 40, 200),
                                                  (-10, 0, 0), (0, 0, 33)])
def test_gravity_in_body_axes_is_the_rotated_world_gravity(slope, uphill, heading):
    plane = ss.Plane.from_degrees(slope, uphill)
    psi = math.radians(heading)
    r_wb = plane.rotation() @ rot_z(psi)
    expected = r_wb.T @ np.array([0.0, 0.0, -9.81])
    np.testing.assert_allclose(plane.gravity_body(psi, 9.81), expected, atol=1e-12)


def test_heading_on_a_slope_changes_pitch_and_roll():
    """REP-103: facing uphill on 10° is pitch −10° (nose up); facing across, with the uphill
    side on the robot's right, the left side is lower: roll −10°."""
    plane = ss.Plane.from_degrees(10.0)
    up = rpy_from_matrix(plane.rotation() @ rot_z(0.0))
    across = rpy_from_matrix(plane.rotation() @ rot_z(math.pi / 2))
    np.testing.assert_allclose(np.degrees(up), [0, -10, 0], atol=1e-9)
    np.testing.assert_allclose(np.degrees(across), [-10, 0, 90], atol=1e-9)


def test_flat_plane_is_the_world_frame():
    np.testing.assert_allclose(ss.Plane.from_degrees(0.0, 57.0).rotation(), np.eye(3),
                               atol=1e-15)


def test_rpy_round_trip():
    r = matrix_from_rpy(0.1, -0.2, 2.5)
    np.testing.assert_allclose(rpy_from_matrix(r), [0.1, -0.2, 2.5], atol=1e-12)


def test_turning_on_a_slope_changes_reported_attitude(p3at):
    tr = ss.simulate(p3at, inputs=ss.ConstantTorque(-4.0, 9.0), duration=3.0,
                     terrain=ss.Plane.from_degrees(10.0))
    roll, pitch = tr.pose[:, 3], tr.pose[:, 4]
    assert pitch[0] == pytest.approx(math.radians(-10.0))
    assert np.ptp(roll) > math.radians(2.0)  # the heading changed, so roll did too
    # tilt is always the plane's: the body z axis makes 10° with the vertical
    tilt = np.arccos(np.cos(roll) * np.cos(pitch))
    np.testing.assert_allclose(tilt, math.radians(10.0), atol=1e-9)


@pytest.mark.parametrize("bad", [95.0, float("nan")])
def test_bad_slope_is_rejected(bad):
    with pytest.raises(ss.ParameterError, match="terrain.slope"):
        ss.Plane.from_degrees(bad)
