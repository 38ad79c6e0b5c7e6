"""Tier 1: closed-form results (DESIGN.md tests in tiers)."""

import math

import numpy as np
import pytest

import skidsteer as ss
from skidsteer.models import coulomb
from skidsteer.physics.loads import static_loads
from skidsteer.vehicle import STANDARD_GRAVITY as G

MU, FR = 0.506, 0.043  # the preset's measured coefficients (thesis 2.3)


def no_speed_limit(v, **changes):
    return v.with_changes(**{"drive.max_side_torque": math.inf, "drive.no_load_speed": math.inf},
                          **changes)


def test_constant_traction_frictionless_rolling_is_uniform_acceleration(p3at):
    """fr = 0, no speed limit: ΣFx = 2τ/r exactly, so x = a t²/2 with a = 2τ/(r m)."""
    v = no_speed_limit(p3at, **{"tyre.rolling_resistance": 0.0})
    tau = 3.0
    tr = ss.simulate(v, inputs=ss.ConstantTorque(tau, tau), duration=3.0)
    a = 2 * tau / (v.geometry.wheel_radius * v.mass.mass)
    # rtol 1e-6 of the integrator; a quadratic is integrated exactly by RK45 up to round-off
    np.testing.assert_allclose(tr.state("x"), a * tr.t**2 / 2, rtol=1e-6, atol=1e-9)
    assert np.all(np.abs(tr.state("y")) < 1e-12) and np.all(np.abs(tr.state("yaw")) < 1e-12)


def test_constant_traction_with_rolling_resistance(p3at):
    """a = (2τ/r − fr m g)/m. Coulomb's sign is smoothed below ε, so during the first ε/a
    seconds the rolling resistance is below fr·N: the robot gains at most fr·g·ε/a of speed,
    i.e. at most fr·g·(ε/a)·t of distance by time t — that bound is the tolerance."""
    v = no_speed_limit(p3at)
    tau = 3.4362
    tr = ss.simulate(v, inputs=ss.ConstantTorque(tau, tau), duration=5.0)
    a = (2 * tau / v.geometry.wheel_radius - FR * v.mass.mass * G) / v.mass.mass
    eps = coulomb.DEFAULT_SLIP_VELOCITY
    bound = FR * G * (eps / a) * tr.t + 1e-9
    err = tr.state("x") - a * tr.t**2 / 2
    assert np.all(np.abs(err) <= bound)
    # and the acceleration itself, once past ε, is the closed form to solver accuracy
    late = tr.t > 1.0
    acc = np.gradient(tr.state("vx")[late], tr.t[late])
    np.testing.assert_allclose(acc, a, rtol=1e-5)


@pytest.mark.parametrize("inputs,heading_deg,coeff", [
    (ss.ConstantTorque(0.0, 0.0), 90.0, MU),   # parked across the slope, wheels free
    (ss.Hold(), 0.0, MU),                      # facing uphill, wheels held
    (ss.Hold(), 90.0, MU),                     # across, wheels held
    (ss.ConstantTorque(0.0, 0.0), 180.0, FR),  # facing downhill, free wheels: rolling only
])
def test_static_friction_holds_below_the_friction_angle(p3at, inputs, heading_deg, coeff):
    """Below atan(coeff) the robot must stay put: drift under 1 mm over 5 s (issue 2)."""
    slope = math.degrees(math.atan(0.9 * coeff))
    tr = ss.simulate(p3at, inputs=inputs, terrain=ss.Plane.from_degrees(slope, 30.0),
                     duration=5.0,
                     initial=ss.InitialState(heading=math.radians(30.0 + heading_deg)))
    drift = np.linalg.norm(tr.plane_xy - tr.plane_xy[0], axis=1).max()
    assert drift < 1e-3
    assert abs(tr.state("yaw")[-1] - tr.state("yaw")[0]) < 1e-6


@pytest.mark.parametrize("inputs,heading_deg,coeff", [
    (ss.ConstantTorque(0.0, 0.0), 90.0, MU),
    (ss.Hold(), 0.0, MU),
    (ss.ConstantTorque(0.0, 0.0), 180.0, FR),
])
def test_slides_at_g_sin_minus_mu_cos_above_the_friction_angle(p3at, inputs, heading_deg, coeff):
    """Above the friction angle the robot slides (or rolls) at g (sin α − c cos α)."""
    alpha = math.atan(1.3 * coeff)
    tr = ss.simulate(p3at, inputs=inputs, terrain=ss.Plane(alpha), duration=4.0,
                     initial=ss.InitialState(heading=math.radians(heading_deg)))
    expected = G * (math.sin(alpha) - coeff * math.cos(alpha))
    speed = np.hypot(tr.velocity[:, 0], tr.velocity[:, 1])
    late = tr.t > 2.0  # well past the ε band of the smoothed sign
    acc = np.gradient(speed[late], tr.t[late])
    np.testing.assert_allclose(acc, expected, rtol=1e-5)  # solver rtol 1e-6, gradient on 0.01 s
    # downhill is -x in plane coordinates for a plane rising along +x
    assert tr.plane_xy[-1, 0] < -0.5 * expected * 4.0**2 * 0.9


def thesis_loads(weight, a, b, t, h, gx, gy, c):
    """Thesis 3.1.1 as restated in SPEC.md (SAE axes): Z1+Z2 = W/L (b cθcφ + h gx) etc."""
    L = a + b
    front = weight / L * (b * c + h * gx)
    rear = weight / L * (a * c - h * gx)
    left = 0.5 - h * gy / (t * c)
    right = 0.5 + h * gy / (t * c)
    return np.array([front * left, front * right, rear * left, rear * right])


@pytest.mark.parametrize("heading_deg", [0, 37, 90, 180, 251])
def test_static_load_split_matches_thesis_formula(p3at, heading_deg):
    plane = ss.Plane.from_degrees(10.0, 20.0)
    heading = math.radians(heading_deg)
    n = np.array(static_loads(p3at, plane, heading))
    # thesis gravity direction cosines in SAE body axes, from our REP-103 gravity
    gx, gy, gz = (np.array(plane.gravity_body(heading, G)) / G) * [1, -1, -1]
    g = p3at.geometry
    ref = thesis_loads(p3at.weight, g.cg_to_front_axle, g.cg_to_rear_axle, g.track,
                       g.cg_height, gx, gy, gz)
    np.testing.assert_allclose(n, ref, rtol=1e-12)
    assert n.sum() == pytest.approx(p3at.weight * math.cos(math.radians(10.0)), rel=1e-12)


def test_flat_static_split_is_the_scale_readings(p3at):
    """Flat ground: front/rear axle loads W b/L and W a/L (thesis 2.1.1, 37/42 lb)."""
    n = static_loads(p3at, ss.FLAT, 0.0)
    g = p3at.geometry
    assert n[0] + n[1] == pytest.approx(p3at.weight * g.cg_to_rear_axle / g.wheelbase)
    assert (n[0] + n[1]) / sum(n) == pytest.approx(37 / 79, abs=0.002)  # thesis rounding
