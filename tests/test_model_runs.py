"""Issue 15: terms of the models that need a run (a steady state or a loop over time), each
against a closed form or a hand-integrated scalar reference derived in its docstring.

Short runs (≤ 3 s, samples every 0.05 s); frames, symbols and the load split as in
``tests/test_model_terms.py``.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import skidsteer as ss
from skidsteer.vehicle import STANDARD_GRAVITY as G

CONVERGED = ss.ModelOptions(load_iterations=200)
"""Sliding loads solved to the code's 1e-12 g stop: with the default 6 passes the slip
model's steady-turn lateral transfer is 3.4 % short of ``2 h ΣFy/t`` (see
``test_model_terms.test_default_load_iterations_are_within_a_thousandth``)."""


def wheels(tr, key, k=-1):
    return np.array([tr.outputs[f"{key}{i}"][k] for i in range(1, 5)])


@pytest.mark.parametrize("model", ["coulomb", "slip"])
def test_steady_turn_balances_lateral_force_moment_and_load_transfer(p3at, model):
    """A steady left turn (rim speeds 0.2 and 0.6 m/s under the PI loop, through the torque
    envelope for coulomb, the motor for slip; 6 s, settled: |v̇| below 1e-4 m/s² over the
    last 0.5 s).
    In a steady turn the body's equations of motion reduce to ``ΣFy = m vx wz``,
    ``ΣFx = −m wz vy`` and no net moment about the CG, ``a Y_f − b Y_b + (t/2)(X_R − X_L)
    = 0``; the lateral load transfer is ``N_L − N_R = −2 h m A_y/t`` with ``A_y = vx wz``
    (the centripetal acceleration: the inner, left wheels unload), the longitudinal
    ``N_f − N_r = ((b − a) W − 2 h m A_x)/L`` with ``A_x = −wz vy``. Tolerance: the residual
    acceleration, 1e-4 m/s² × m = 4e-3 N (and its moment), with 10× margin."""
    inputs = ss.SpeedCommand.constant(0.2, 0.6)
    tr = ss.simulate(p3at, inputs=inputs, duration=6.0, model=model, output_dt=0.05,
                     options=CONVERGED)
    vel = tr.velocity
    late = tr.t > 5.5
    assert np.ptp(vel[late], axis=0).max() < 0.5 * 1e-4  # settled (0.5 s × 1e-4 m/s²)
    vx, vy, wz = vel[-1]
    assert wz > 0.3 and vx > 0.1  # a real left turn
    g, m = p3at.geometry, p3at.mass.mass
    a, b, ht, h = g.cg_to_front_axle, g.cg_to_rear_axle, g.track / 2, g.cg_height
    n, fx, fy = wheels(tr, "N"), wheels(tr, "Fx"), wheels(tr, "Fy")
    tol = 10 * 1e-4 * m
    assert fy.sum() == pytest.approx(m * vx * wz, abs=tol)
    assert fx.sum() == pytest.approx(-m * wz * vy, abs=tol)
    moment = a * (fy[0] + fy[1]) - b * (fy[2] + fy[3]) + ht * (fx[1] + fx[3] - fx[0] - fx[2])
    assert moment == pytest.approx(0.0, abs=tol * 0.3)
    w = m * G
    assert n[0] + n[2] - n[1] - n[3] == pytest.approx(-2 * h * m * vx * wz / g.track, abs=tol)
    assert n[0] + n[1] - n[2] - n[3] == pytest.approx(
        ((b - a) * w + 2 * h * m * wz * vy) / (a + b), abs=tol)
    assert n[0] + n[2] < n[1] + n[3] - 1.0  # the transfer is real: over 1 N


def test_slip_accelerates_with_its_wheels_inertia_and_transfers_load(p3at):
    """Slip model, 3 N·m a side from rest on flat ground, below the friction limit: the
    contacts creep inside ε, so wheel and body move together, ``(m + 2j) v̇ = 2τ/r − fr W``
    with the sides' rotating inertia ``j = J/r²`` (2.9 kg each: 16 % of the mass), and the
    loads carry the longitudinal transfer ``N_f = (b W − h m A_x)/(2L)`` a wheel with
    ``A_x = v̇``. Measured from the velocity over 0.3–0.8 s (well below the voltage line:
it leaves 2.6 A where 1.7 A are asked). Tolerance 1e-3 relative: the creep settles at a
constant 0.13 mm/s within the first 0.3 s (so it adds nothing to the slope; measured error
2e-12), and j alone moves the acceleration by 14 %, the transfer the front loads by 6 %."""
    tau = 3.0
    tr = ss.simulate(p3at, inputs=ss.ConstantTorque(tau, tau), duration=0.8, model="slip",
                     output_dt=0.05)
    g, mo, m = p3at.geometry, p3at.motor, p3at.mass.mass
    r, fr = g.wheel_radius, p3at.tyre.rolling_resistance
    j = mo.side_inertia / r**2
    acc = (2 * tau / r - fr * m * G) / (m + 2 * j)
    win = (tr.t >= 0.3 - 1e-9)
    slope = np.polyfit(tr.t[win], tr.velocity[win, 0], 1)[0]
    assert slope == pytest.approx(acc, rel=1e-3)
    a, b, h = g.cg_to_front_axle, g.cg_to_rear_axle, g.cg_height
    nf = (b * m * G - h * m * acc) / (a + b) / 2
    assert tr.outputs["N1"][-1] == pytest.approx(nf, rel=1e-3)
    assert tr.outputs["N2"][-1] == pytest.approx(nf, rel=1e-3)


@pytest.mark.parametrize("delta", [2.5, -0.9])
def test_slip_free_wheels_roll_down_a_general_slope(p3at, delta):
    """Slip model, no torque, rolling downhill at 0.1 m/s on a 12° plane rising towards azimuth 0.5
    rad, heading δ from uphill (a general heading: both along and across the fall line):
    the lateral forces hold the body on its line (creep inside ε) and lengthwise wheel and
    body roll together against each side's rolling resistance,
    ``(m + 2j) v̇x = m g_x − fr (N_L + N_R) sign(vx)``, ``g_x = −g sin α cos δ``,
    ``N_L + N_R = m g cos α``; 0.8 s, ending below 1 m/s, short of the motors' no-load rim
speed (1.1 m/s), beyond which their back-EMF would brake. Tolerance 2e-3 relative of the acceleration (0.9 to 1.6 m/s²):
    the lateral creep's slow yaw (|wz| < 0.05 rad/s here) turns the heading by under 0.03
    rad over the 1 s, moving ``cos δ`` by under 2e-3 for these δ; wz is checked too."""
    plane = ss.Plane(math.radians(12.0), 0.5)
    heading = 0.5 + delta
    gx = -G * math.sin(plane.slope) * math.cos(delta)
    sign = math.copysign(1.0, gx)
    tr = ss.simulate(p3at, inputs=ss.ConstantTorque(0.0, 0.0), duration=0.8, model="slip",
                     terrain=plane, output_dt=0.05,
                     initial=ss.InitialState(heading=heading, vx=0.1 * sign))
    m, r, fr = p3at.mass.mass, p3at.geometry.wheel_radius, p3at.tyre.rolling_resistance
    j = p3at.motor.side_inertia / r**2
    vx = tr.velocity[:, 0]
    win = tr.t >= 0.2 - 1e-9
    assert np.all(vx * sign > 0.05) and np.abs(vx).max() < 1.0  # rolling downhill throughout
    expected = (m * gx - fr * m * G * math.cos(plane.slope) * sign) / (m + 2 * j)
    slope = np.polyfit(tr.t[win], vx[win], 1)[0]
    assert slope == pytest.approx(expected, rel=2e-3)
    assert np.abs(tr.velocity[:, 2]).max() < 0.05
    assert np.abs(tr.velocity[win, 1]).max() < 2 * p3at.contact.slip_velocity


# ---- the PI loop under saturation, against a hand-integrated scalar PI -----------------------

def scalar_pi(v, target, duration, anti_windup):
    """The robot's straight-line speed under the PI loop, reduced to one scalar plant: both
    sides commanded alike, the contacts creeping inside ε so ``u = vx``, hence
    ``(m + 2j) u̇ = 2τ/r − fr m g``; the PI law ``τ* = kp e + ki I``, ``e = u* − u``, the
    DC drive's limits ``τ = n Kt G clip(τ*/(n Kt G), ±i_max, [(−V − e_b)/R, (V − e_b)/R])``
    with back-EMF ``e_b = Kt G u/r``, and ``İ = e + (τ − τ*)/kp`` (back-calculation) or
    ``İ = e`` (no anti-windup). Integrated here with solve_ivp (Radau, tolerance 1e-10)."""
    mo, g, m = v.motor, v.geometry, v.mass.mass
    r, fr = g.wheel_radius, v.tyre.rolling_resistance
    j = mo.side_inertia / r**2
    nktg = mo.motors_per_side * mo.torque_constant * mo.gear_ratio

    def f(t, s):
        u, i_state = s
        e = target - u
        wanted = mo.speed_kp * e + mo.speed_ki * i_state
        back = mo.torque_constant * mo.gear_ratio * u / r
        cur = min(max(wanted / nktg, -mo.current_limit), mo.current_limit)
        cur = min(max(cur, (-mo.battery_voltage - back) / mo.winding_resistance),
                  (mo.battery_voltage - back) / mo.winding_resistance)
        tau = nktg * cur
        rate = e + (tau - wanted) / mo.speed_kp if anti_windup else e
        return [(2 * tau / r - fr * m * G * math.tanh(u / 1e-4)) / (m + 2 * j), rate]

    t = np.arange(0.0, duration + 1e-9, 0.05)
    sol = solve_ivp(f, (0.0, duration), [0.0, 0.0], method="Radau", t_eval=t, rtol=1e-10,
                    atol=1e-12, max_step=0.01)
    return sol.y[0]


def test_slip_pi_loop_under_saturation_is_the_scalar_pi_with_anti_windup(p3at):
    """A 0.8 m/s step from rest with the current limit at 3 A (5.3 N·m a side: 98 N of
    drive, under the 178 N the contacts can pass, so the contacts only creep): the loop
    saturates on the current limit for the first ~0.4 s. The slip model's rim speed follows
    the hand-integrated scalar PI with back-calculation anti-windup (:func:`scalar_pi`)
    within 3e-3 m/s (the contacts' creep, below ε = 1 mm/s, and the solvers' tolerances);
    without anti-windup the same scalar loop winds up and overshoots: it differs from the
    model by over 30× that bound (a test that cannot tell the two apart would be void)."""
    v = p3at.with_changes(**{"motor.current_limit": 3.0})
    duration = 2.0
    tr = ss.simulate(v, inputs=ss.SpeedCommand.constant(0.8, 0.8), duration=duration,
                     model="slip", output_dt=0.05)
    u = tr.outputs["rim_left"]
    with_aw = scalar_pi(v, 0.8, duration, True)
    without = scalar_pi(v, 0.8, duration, False)
    assert len(u) == len(with_aw)
    np.testing.assert_allclose(u, with_aw, atol=3e-3)
    np.testing.assert_allclose(tr.outputs["rim_right"], with_aw, atol=3e-3)
    assert np.abs(u - without).max() > 30 * 3e-3
    assert np.abs(tr.outputs["tau_left"][:4] - 3.0 * 0.023 * 38.3 * 2).max() < 1e-6  # limit
