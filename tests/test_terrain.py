import math

import numpy as np
import pytest

import skidsteer as ss
from skidsteer.physics.frames import matrix_from_rpy, rot_z, rpy_from_matrix
from skidsteer.physics.terrain import FrictionMap, Heightmap

ICE = FrictionMap(np.array([[0.8, 0.1], [0.8, 0.8]]), 1.0, (0.0, 0.0))
"""µ 0.8 with one cell of ice (0.1) at x in (0.5, 1.5) m, y near 0."""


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


# --------------------------------------------------------------------------------------------
# closed forms from the slope's geometry (independent of frames.py)


def slope_axes(slope, uphill):
    """World-axis normal n, in-plane uphill u and level contour c (n × u) of the plane
    z = tan α (x cos β + y sin β): n ∝ (−tan α cos β, −tan α sin β, 1), u the unit vector
    along the horizontal uphill direction lifted onto the plane, c horizontal, to the left
    when facing uphill."""
    sa, ca, sb, cb = math.sin(slope), math.cos(slope), math.sin(uphill), math.cos(uphill)
    return (np.array([-sa * cb, -sa * sb, ca]), np.array([ca * cb, ca * sb, sa]),
            np.array([-sb, cb, 0.0]))


@pytest.mark.parametrize(("slope", "uphill", "heading"), [
    (10.0, 0.0, 0.0), (15.0, 40.0, 95.0), (-12.0, 200.0, 330.0), (25.0, -70.0, 160.0),
    (5.0, 123.0, 123.0)])
def test_gravity_in_body_axes_from_the_slope_geometry(slope, uphill, heading):
    """The plane frame is world turned about the contour line c (the smallest rotation taking
    z to n), which keeps angles from the uphill direction; so a robot at heading ψ faces
    δ = ψ − β from uphill, its x axis is cos δ u + sin δ c, its z axis n, and
    g_B = (0, 0, −g)·(x, n × x, n) = (−g sin α cos δ, g sin α sin δ, −g cos α)."""
    plane = ss.Plane.from_degrees(slope, uphill)
    n, u, c = slope_axes(plane.slope, plane.uphill)
    d = math.radians(heading - uphill)
    x = math.cos(d) * u + math.sin(d) * c
    g_w = np.array([0.0, 0.0, -9.80665])
    expected = [g_w @ x, g_w @ np.cross(n, x), g_w @ n]
    np.testing.assert_allclose(plane.gravity_body(math.radians(heading), 9.80665), expected,
                               atol=1e-12)  # a few products of sines: round-off


@pytest.mark.parametrize(("slope", "uphill"), [(10.0, 0.0), (15.0, 40.0), (-12.0, 200.0)])
def test_plane_rotation_is_the_smallest_one_onto_the_normal(slope, uphill):
    """R_WP takes world z to the normal, leaves the contour line (the rotation axis) alone,
    and takes the horizontal uphill direction to the in-plane uphill one."""
    plane = ss.Plane.from_degrees(slope, uphill)
    n, u, c = slope_axes(plane.slope, plane.uphill)
    r = plane.rotation()
    b = plane.uphill
    np.testing.assert_allclose(r @ [0.0, 0.0, 1.0], n, atol=1e-12)
    np.testing.assert_allclose(r @ c, c, atol=1e-12)
    np.testing.assert_allclose(r @ [math.cos(b), math.sin(b), 0.0], u, atol=1e-12)


@pytest.mark.parametrize("uphill", [0.0, 40.0, -135.0])
def test_climbing_a_10_degree_slope_is_pitch_minus_10_at_any_azimuth(uphill):
    """Heading = uphill azimuth: R_WB = Rz(β) Ry(−α) Rz(−β) Rz(β) = Rz(β) Ry(−α), i.e. roll 0,
    pitch −α (REP-103 nose-up is negative), yaw β."""
    plane = ss.Plane.from_degrees(10.0, uphill)
    rpy = rpy_from_matrix(plane.rotation() @ rot_z(plane.uphill))
    np.testing.assert_allclose(np.degrees(rpy), [0.0, -10.0, uphill], atol=1e-9)


def test_slope_in_degrees_round_trips():
    plane = ss.Plane.from_degrees(12.5, -30.0)
    assert plane.slope == math.radians(12.5) and plane.uphill == math.radians(-30.0)
    assert plane.slope_deg == pytest.approx(12.5, rel=1e-15)
    assert ss.FLAT == ss.Plane(0.0, 0.0) == ss.Plane.from_degrees()


def test_steep_but_valid_slopes_are_accepted():
    """Any |α| < 90° is a plane (a 75° wall is steep, not invalid)."""
    for deg in (75.0, -89.0):
        assert ss.Plane.from_degrees(deg).slope == math.radians(deg)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"slope": True}, "terrain.slope = True: must be a finite number (rad)"),
    ({"slope": "10"}, "terrain.slope = '10': must be a finite number (rad)"),
    ({"uphill": float("inf")}, "terrain.uphill = inf: must be a finite number (rad)"),
    ({"slope": math.pi / 2}, "terrain.slope = 90 deg: must be in (-90, 90) deg"),
    ({"slope": -math.pi / 2}, "terrain.slope = -90 deg: must be in (-90, 90) deg"),
])
def test_bad_plane_names_the_field_and_the_rule(kwargs, message):
    with pytest.raises(ss.ParameterError) as err:
        ss.Plane(**kwargs)
    assert str(err.value) == message


@pytest.mark.parametrize("bad", [True, "3", float("nan"), float("-inf")])
@pytest.mark.parametrize("field", ["slope_deg", "uphill_deg"])
def test_bad_degrees_name_the_field(bad, field):
    with pytest.raises(ss.ParameterError) as err:
        ss.Plane.from_degrees(**{field: bad})
    assert str(err.value) == f"terrain.{field} = {bad!r}: must be a finite number (degrees)"


def test_a_heightmap_keeps_its_grid_and_its_heights_cannot_change_under_it():
    # grid() builds the padded kernel grid once and keeps it (a run asks for it four times),
    # so the heights it came from must not change in place: the map holds its own read-only
    # copy, and the caller's array stays theirs
    z = np.zeros((4, 5))
    hm = Heightmap(z, 0.5)
    z[1, 1] = 1.0  # the caller's array, not the map's
    assert hm.height(0.5, 0.5) == 0.0
    assert hm.grid(1.0) is hm.grid(0.8)  # no friction map: one grid for any µ
    with pytest.raises(ValueError):
        hm.z[1, 1] = 1.0


def test_plane_grid_is_the_plane_through_the_origin_with_its_friction_map():
    """The kernel grid of a plane: its height at world (x, y) lies on the plane through the
    origin with the normal ``n = R_WP e_z`` (``n · (x, y, z) = 0``, so ``z = −(n_x x + n_y y)/n_z``,
    from :meth:`Plane.rotation`, pinned above against gravity), its gradient that plane's slope;
    a friction map's cells enter as µ/µ₀ of the vehicle's µ₀ (0.1/0.5 on the ice)."""
    from skidsteer.physics.terrain.kernel import surface

    for plane in (ss.Plane.from_degrees(20.0, 50.0), ss.Plane.from_degrees(-8.0, 200.0),
                  ss.Plane(0.3, 2.0, friction_map=ICE)):
        n = plane.rotation()[:, 2]
        g = plane.grid(0.5)
        for x, y in ((1.0, 0.0), (0.0, 1.0), (-1.3, 2.7)):
            z, zx, zy = surface(x, y, g)[:3]
            # z of order 1 m from a few products: rounding of a few ulp
            assert z == pytest.approx(-(n[0] * x + n[1] * y) / n[2], rel=1e-12, abs=1e-15)
            assert (zx, zy) == pytest.approx((-n[0] / n[2], -n[1] / n[2]), rel=1e-12, abs=1e-15)
        # the ice cell's µ/µ₀: one division, an ulp
        assert surface(1.0, 0.0, g)[3] == (pytest.approx(0.1 / 0.5, rel=1e-15)
                                           if plane.friction_map else 1.0)


def test_plane_describes_its_slope_uphill_and_friction_map():
    assert ss.Plane.from_degrees(12.5, -30.0).describe() == (
        "plane, slope 12.5 deg, uphill -30 deg")
    assert ss.Plane(math.radians(3.0), 0.0, friction_map=ICE).describe() == (
        "plane, slope 3 deg, uphill 0 deg, with a friction map")
