"""Issue 9: one friction limit per contact, exact stick, no positive work by friction, and
published figures that do not depend on numerical settings. Every model, every law."""

import math

import numpy as np
import pytest

import skidsteer as ss
from skidsteer.models import coulomb
from skidsteer.vehicle import STANDARD_GRAVITY as G

VARIANTS = [("coulomb", None), ("slip", "friction-circle"), ("slip", "anisotropic"),
            ("slip", "shear-displacement")]


def variant(p3at, model, law):
    return p3at if law is None else p3at.with_changes(**{"contact.law": law})


def limits(v, model):
    """(µx, µy) of the model's friction set (the coulomb model and the friction circle are
    isotropic)."""
    mu = v.tyre.friction_coefficient
    if model == "coulomb" or v.contact.law == "friction-circle":
        return mu, mu
    return mu, v.contact.lateral_friction_coefficient


def utilisation(tr, mux, muy):
    """Largest ``√((Fx/µx)² + (Fy/µy)²)/N`` over the run's contacts and samples."""
    o = tr.outputs
    worst = 0.0
    for i in range(1, 5):
        n = o[f"N{i}"]
        u = np.hypot(o[f"Fx{i}"] / mux, o[f"Fy{i}"] / muy)
        worst = max(worst, float(np.max(u[n > 0] / n[n > 0])) if np.any(n > 0) else 0.0)
    return worst


@pytest.mark.parametrize("model,law", VARIANTS)
@pytest.mark.parametrize("slope_deg", [0.0, 15.0, 25.0, 35.0])
def test_no_contact_force_exceeds_its_friction_limit(p3at, fast_backend, model, law,
                                                     slope_deg):
    """With the drive limits lifted (30 N·m a side, no back-EMF limit) and torques that
    saturate every contact, on grades from 0 to 35° at a general heading, each contact's
    total tyre force (traction, lateral force and rolling resistance together) stays within
    its friction set: ``|F| ≤ µN`` (ellipse for the anisotropic laws). 1e-9: round-off of the
    stuck forces' shares (the limits are met with equality when saturated)."""
    v = variant(p3at, model, law).with_changes(**{"drive.max_side_torque": 30.0,
                                                   "drive.no_load_speed": math.inf})
    if model == "slip":
        v = v.with_changes(**{"motor.current_limit": 100.0, "motor.battery_voltage": 100.0})
    backend = fast_backend if model == "coulomb" else "scipy"
    tr = ss.simulate(v, inputs=ss.ConstantTorque(-14.0, 25.0), duration=1.5, model=model,
                     terrain=ss.Plane.from_degrees(slope_deg), output_dt=0.005,
                     initial=ss.InitialState(heading=0.7), backend=backend)
    assert utilisation(tr, *limits(v, model)) <= 1.0 + 1e-9
    assert abs(tr.state("yaw")[-1] - 0.7) > 0.1  # the drive really loaded the contacts


@pytest.mark.parametrize("model,law", VARIANTS)
@pytest.mark.parametrize("heading", [0.0, 1.1, math.pi / 2])
def test_held_wheels_hold_below_the_friction_angle_and_slide_above(p3at, model, law, heading):
    """Wheels held, robot at rest: below the friction angle of the direction it would slide
    in, it stays within 1 mm over 5 s (issue 9; in fact to round-off); above it, it slides
    down at ``g (sin α − µ cos α)``, measured from the velocity once past the smoothing band
    (1 % of that acceleration: the integration tolerance is far smaller)."""
    v = variant(p3at, model, law)
    mux, muy = limits(v, model)
    # the fall line in body axes at this heading: the friction set's radius along it
    d = np.array([math.cos(heading), math.sin(heading)])
    mu_dir = 1.0 / math.hypot(d[0] / mux, d[1] / muy)
    below = math.degrees(math.atan(mu_dir)) - 2.0
    tr = ss.simulate(v, inputs=ss.Hold(), terrain=ss.Plane.from_degrees(below), duration=5.0,
                     model=model, initial=ss.InitialState(heading=heading))
    assert np.hypot(*tr.plane_xy[-1]) < 1e-3
    if law == "shear-displacement" or (mux != muy and heading not in (0.0, math.pi / 2)):
        # the shear law reaches its set only at large slip; on an ellipse the sliding force
        # is not along the slip off its axes, so the body does not slide down the fall line
        return
    above = math.radians(math.degrees(math.atan(mu_dir)) + 5.0)
    tr = ss.simulate(v, inputs=ss.Hold(), terrain=ss.Plane(slope=above), duration=2.0,
                     model=model, initial=ss.InitialState(heading=heading))
    speed = np.hypot(tr.velocity[:, 0], tr.velocity[:, 1])
    late = tr.t > 1.0
    acc = np.polyfit(tr.t[late], speed[late], 1)[0]
    assert acc == pytest.approx(G * (math.sin(above) - mu_dir * math.cos(above)), rel=1e-2)


@pytest.mark.parametrize("model,law", VARIANTS)
def test_parked_across_the_slope_with_free_wheels_holds(p3at, model, law):
    """Free wheels, no torque (the slip model's motors shorted: zero voltage), parked across
    a slope (gravity along the axles) 2° below the lateral friction angle: lateral static
    friction holds it, under 1 mm over 5 s (issue 9). With wheel inertia the rims are states
    and the stick is the parked one (body and rims at rest, static rolling resistance). 5°
    above that angle it slides sideways, more than 10 cm in 2 s (g (sin α − µ cos α) ≈
    0.6 m/s² for µ = 0.59; for the shear law the set is reached only at large slip, so the
    bound is only that it moves)."""
    v = variant(p3at, model, law)
    muy = limits(v, model)[1]
    start = ss.InitialState(heading=math.pi / 2)
    below = math.degrees(math.atan(muy)) - 2.0
    tr = ss.simulate(v, inputs=ss.ConstantTorque(0.0, 0.0), duration=5.0, model=model,
                     terrain=ss.Plane.from_degrees(below), initial=start)
    assert np.linalg.norm(tr.plane_xy - tr.plane_xy[0], axis=1).max() < 1e-3
    above = math.degrees(math.atan(muy)) + 5.0
    tr = ss.simulate(v, inputs=ss.ConstantTorque(0.0, 0.0), duration=2.0, model=model,
                     terrain=ss.Plane.from_degrees(above), initial=start)
    assert np.hypot(*tr.plane_xy[-1]) > 0.1


def _energy(tr, v, model):
    m, izz = v.mass.mass, v.mass.izz
    vel = tr.velocity
    e = (0.5 * m * (vel[:, 0] ** 2 + vel[:, 1] ** 2) + 0.5 * izz * vel[:, 2] ** 2
         + m * G * tr.pose[:, 2])
    if model == "slip":
        e = e + 0.5 * v.motor.side_inertia * (tr.state("omega_left") ** 2
                                              + tr.state("omega_right") ** 2)
    return e


@pytest.mark.parametrize("model,law", VARIANTS)
@pytest.mark.parametrize("slope_deg", [0.0, 10.0])
@pytest.mark.parametrize("held", [True, False])
def test_energy_never_rises_with_the_drive_off(p3at, model, law, slope_deg, held):
    """Drive off (wheels held, or free with zero torque), launched sliding and spinning on
    flat ground and on 10°, through the stick–slip transitions to rest: kinetic + potential
    (+ wheel spin) energy never rises between samples by more than 1e-5 J. That bound:
    static friction's allowed work on a residual slip below 1e-3 ε is under 1e-5 J per
    stop (skidsteer.physics.contact), and the integration error is rtol 1e-6 of ~100 J, 1e-4 J, per
    run, not per sample; planted positive work (a stick force along the slip) gives mJ."""
    v = variant(p3at, model, law)
    inputs = ss.Hold() if held else ss.ConstantTorque(0.0, 0.0)
    for init in (ss.InitialState(heading=0.3, vx=0.5, vy=0.2, yaw_rate=1.0),
                 ss.InitialState(heading=2.0, vx=-0.3, vy=0.1, yaw_rate=-2.0)):
        tr = ss.simulate(v, inputs=inputs, duration=3.0, model=model, initial=init,
                         terrain=ss.Plane.from_degrees(slope_deg), output_dt=0.002)
        e = _energy(tr, v, model)
        assert np.max(np.diff(e)) <= 1e-5
        assert e[-1] < e[0]


# ---- numerics: published figures independent of smoothing and tolerances -------------------

def _figure(tr, run):
    return tr.circle_diameter(ss.MARKER) if run == "curve" else tr.distance()


@pytest.mark.parametrize("model,law", VARIANTS)
@pytest.mark.parametrize("run", ["straight", "curve", "incline"])
def test_published_figures_stay_put_at_eps_over_10_and_tolerances_over_100(
        p3at, fast_backend, model, law, run):
    """Issue 9: every figure validate publishes moves by under 1 % when the smoothing band ε
    is divided by 10 and when the tolerances are tightened 100×.

    The ``coulomb`` runs are validate's runs on ``fast_backend`` (``conftest.py``); the
    ``slip`` runs keep scipy's LSODA, which validate uses and the compiled backend does not
    have."""
    v = variant(p3at, model, law)
    eps = coulomb.DEFAULT_SLIP_VELOCITY if model == "coulomb" else v.contact.slip_velocity
    kw = {"model": model, "backend": fast_backend if model == "coulomb" else "scipy"}
    base = _figure(ss.simulate(v, run, **kw), run)
    small = _figure(ss.simulate(v, run, **kw, options=ss.ModelOptions(slip_velocity=eps / 10)),
                    run)
    tight = _figure(ss.simulate(v, run, **kw, rtol=1e-8, atol=1e-11,
                                max_evaluations=2_000_000), run)
    assert math.isfinite(base)
    assert small == pytest.approx(base, rel=1e-2)
    assert tight == pytest.approx(base, rel=1e-2)


def test_listing_figure_stays_put_at_tolerances_over_100(p3at):
    """The listing's published run (its own ode45 settings, 2.517 m) at tolerances / 100."""
    base = ss.simulate(p3at, "listing-incline", model="thesis-listing").distance()
    tight = ss.simulate(p3at, "listing-incline", model="thesis-listing", rtol=1e-5,
                        atol=1e-8).distance()
    assert tight == pytest.approx(base, rel=1e-2)


def test_bad_numerical_settings_are_clear_errors(p3at):
    for bad in (0.0, -0.01, math.nan):
        with pytest.raises(ss.ParameterError, match="slip_velocity"):
            ss.ModelOptions(slip_velocity=bad)
    with pytest.raises(ss.ParameterError, match="friction_coefficient"):
        p3at.with_changes(**{"tyre.friction_coefficient": 0.0})
