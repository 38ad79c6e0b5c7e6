"""The wheel-slip model (issue 4): drive modes, turning, spin, energy."""

import itertools
import math

import numpy as np
import pytest

import skidsteer as ss
from skidsteer.physics.drive import PrescribedSpeed, SpeedCommand, motor_side_torque
from skidsteer.vehicle import CONTACT_LAWS, STANDARD_GRAVITY


def with_law(v, law):
    return v.with_changes(**{"contact.law": law})


def symmetric(v):
    return v.with_changes(**{"geometry.cg_to_front_axle": 0.13,
                             "geometry.cg_to_rear_axle": 0.13})


@pytest.mark.parametrize("law", CONTACT_LAWS)
def test_pi_speed_mode_settles_at_the_commanded_speed(p3at, law):
    tr = ss.simulate(with_law(p3at, law), inputs=SpeedCommand.constant(0.5, 0.5), duration=4.0,
                     model="slip")
    # Steady state on the flat: rolling resistance acts on the wheels, so no net tyre force
    # and no slip; the integral action removes the speed error. 1e-3 m/s: what 4 s of a
    # 0.1 s closed loop leaves of the start-up transient.
    assert tr.velocity[-1, 0] == pytest.approx(0.5, abs=1e-3)
    # Straight on by symmetry. With the shear law the yaw mode is barely damped during the
    # start-up and LSODA's one-sided Jacobian seeds an asymmetry of ~1e-5 (README, "left
    # alone"): it stays below 1 cm and 0.5° over the 2 m; the Coulomb laws keep it at 0.
    assert abs(tr.velocity[-1, 2]) < 1e-4
    assert abs(tr.state("y")[-1]) < 0.01 and abs(tr.state("yaw")[-1]) < 0.01


@pytest.mark.parametrize("law", CONTACT_LAWS)
def test_turning_radius_shrinks_as_the_speed_ratio_grows(p3at, law):
    """Right side k times the left's 0.1 m/s (slow enough that the motors track every
    command; faster, the right side saturates and the ratio stops growing). 16 s: with the
    shear law's stiff 1 mm patch the yaw builds up over ~10 s before the PI loop settles."""
    radii = []
    for k in (1.5, 2.0, 3.0, 4.0):
        tr = ss.simulate(with_law(p3at, law), inputs=SpeedCommand.constant(0.1, 0.1 * k),
                         duration=16.0, model="slip")
        assert tr.state("omega_right")[-1] * p3at.geometry.wheel_radius == pytest.approx(
            0.1 * k, rel=1e-4)  # the PI loop tracks the command
        late = tr.t > 12.0  # after the transient
        speed = np.hypot(tr.velocity[late, 0], tr.velocity[late, 1])
        radii.append(float(np.mean(speed / tr.velocity[late, 2])))
    assert all(r > 0 for r in radii)  # right side faster: left turns
    assert all(b < a for a, b in itertools.pairwise(radii))


@pytest.mark.parametrize("law", CONTACT_LAWS)
def test_spin_in_place_keeps_the_cg_of_a_symmetric_robot(p3at, law):
    tr = ss.simulate(with_law(symmetric(p3at), law), inputs=SpeedCommand.constant(-0.3, 0.3),
                     duration=4.0, model="slip")
    assert tr.velocity[-1, 2] > 0.5
    # Exactly zero by symmetry. The Coulomb laws keep it to round-off; the shear law's
    # translation is only weakly damped in a spin, so the integrator's own error (rtol 1e-6
    # on ~10⁴ steps) shows as a fraction of a millimetre. 1 mm bounds either.
    assert np.abs(tr.plane_xy).max() < 1e-3


@pytest.mark.parametrize("law", CONTACT_LAWS)
def test_spin_in_place_centre_does_not_drift(p3at, law):
    """With a ≠ b the preset spins about a point a little off the CG, so the CG draws a small
    circle; that centre must stay put (no drift) over successive revolutions."""
    tr = ss.simulate(with_law(p3at, law), inputs=SpeedCommand.constant(-0.3, 0.3),
                     duration=14.0, model="slip")
    from skidsteer.metrics import fit_circle

    period = 2 * math.pi / tr.velocity[-1, 2]
    t1 = 2.0  # past the spin-up
    first = (tr.t >= t1) & (tr.t < t1 + period)
    second = (tr.t >= t1 + period) & (tr.t < t1 + 2 * period)
    assert second.sum() > 50
    c1, r1, _ = fit_circle(tr.plane_xy[first])
    c2, _r2, _ = fit_circle(tr.plane_xy[second])
    assert r1 < 0.05  # within a few cm of the CG
    assert np.linalg.norm(c2 - c1) < 1e-3


@pytest.mark.parametrize("law", CONTACT_LAWS)
@pytest.mark.parametrize("slope_deg", [0.0, 5.0])
def test_mechanical_energy_never_rises_with_the_drive_off(p3at, law, slope_deg):
    v = with_law(p3at, law)
    plane = ss.Plane.from_degrees(slope_deg)
    tr = ss.simulate(v, inputs=ss.ConstantTorque(0.0, 0.0), duration=3.0, model="slip",
                     terrain=plane, initial=ss.InitialState(vx=1.0, vy=0.2, yaw_rate=1.5,
                                                            heading=0.4))
    m, izz, j = v.mass.mass, v.mass.izz, v.motor.side_inertia
    vel = tr.velocity
    energy = (0.5 * m * (vel[:, 0] ** 2 + vel[:, 1] ** 2) + 0.5 * izz * vel[:, 2] ** 2
              + 0.5 * j * (tr.state("omega_left") ** 2 + tr.state("omega_right") ** 2)
              + m * STANDARD_GRAVITY * tr.pose[:, 2])
    # solver error per sample: rtol 1e-6 of the initial kinetic energy
    assert np.all(np.diff(energy) <= 1e-6 * (energy[0] - energy.min() + 1.0))
    assert energy[-1] < energy[0]


def test_motor_envelope_gives_a_load_dependent_plateau(p3at):
    """Constant torque: the speed plateau emerges from the motor (back-EMF), lower uphill."""
    flat = ss.simulate(p3at, "straight", model="slip")
    up = ss.simulate(p3at, "incline", model="slip")
    acc = np.gradient(flat.velocity[:, 0], flat.t)
    assert abs(acc[-1]) < 0.01 and flat.velocity[-1, 0] > 0.5  # it levelled off
    assert up.velocity[-1, 0] < flat.velocity[-1, 0]


def test_motor_side_torque_limits(p3at):
    mo = p3at.motor
    ktg = mo.torque_constant * mo.gear_ratio
    # below every limit the command passes through
    assert motor_side_torque(1.0, 0.0, mo)[0] == pytest.approx(1.0)
    # current clamp
    big = motor_side_torque(100.0, 0.0, mo)
    assert big[1] == pytest.approx(min(mo.current_limit, mo.battery_voltage /
                                       mo.winding_resistance))
    # at the no-load speed the battery can drive no forward current
    w0 = mo.battery_voltage / ktg
    assert motor_side_torque(5.0, w0, mo)[0] == pytest.approx(0.0, abs=1e-12)


def test_prescribed_speed_moves_the_robot_at_the_wheel_speed(p3at):
    tr = ss.simulate(p3at, inputs=PrescribedSpeed.constant(0.4, 0.4), duration=3.0,
                     model="slip")
    assert tr.velocity[-1, 0] == pytest.approx(0.4, abs=1e-3)  # no net force, no slip
    assert tr.outputs["tau_left"][-1] > 0  # the wheels need torque against rolling resistance


def test_speed_modes_are_rejected_by_the_listing(p3at):
    with pytest.raises(ss.ParameterError, match="not available in model 'thesis-listing'"):
        ss.simulate(p3at, inputs=SpeedCommand.constant(0.3, 0.3), duration=1.0,
                    model="thesis-listing")


def test_slip_model_needs_its_tables(p3at):
    from skidsteer import vehicle as vh

    d = vh.to_dict(p3at)
    del d["motor"]
    bare = vh.from_dict(d)
    with pytest.raises(ss.ParameterError, match=r"the slip model needs the table \[motor\]"):
        ss.simulate(bare, "straight", model="slip")
