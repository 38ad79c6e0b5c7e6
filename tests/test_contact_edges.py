"""Issue 15: the contact model's boundary cases, each at one state of a model's ``rhs``.

The terms that the ordinary states of ``test_model_terms.py`` never reach, found by mutation
testing (docs/testing.md): an axle or a side whose wheels have lifted off while the contacts
stick, the parked stick of the slip model's wheels with inertia, and the drive's and motor's
limits away from the preset's numbers. Conventions, helpers and tolerances are those of
``test_model_terms.py`` (its module docstring): body axes REP-103 at the CG, wheels 1 FL,
2 FR, 3 RL, 4 RR, SI units; comparisons relative 1e-9 or absolute 1e-7 N / 1e-8 m/s².
"""

import math

import numpy as np
import pytest
from test_model_terms import (
    ABS_A,
    ABS_N,
    CONVERGED,
    HOLD,
    REL,
    SPEED,
    TORQUE,
    close,
    gravity_body,
    named,
    state,
    variant,
    wheel,
)

import skidsteer as ss
from skidsteer.models import coulomb
from skidsteer.vehicle import STANDARD_GRAVITY as G

# ---- stick with an axle or a side lifted off --------------------------------------------------


@pytest.mark.parametrize("tau", [11.0, 14.0, -14.0])
def test_rolling_stick_with_an_axle_lifted(p3at, tau):
    """Coulomb model rolling straight at 0.3 m/s (no yaw, no side slip) under equal torques
    τ per side, µ = 0.9 and the envelope lifted (30 N·m, v₀ = 100 m/s): the wheels roll
    without slip, so (massless sides) ``X_side = τ/r − fr N_side`` and
    ``m v̇x = 2τ/r − fr m g``: 5.29 and 6.85 m/s² for τ = 11 and 14 N·m, above the wheelie
    threshold ``b g/h = 4.96 m/s²``, and −7.69 m/s² for −14 N·m (braking), beyond the
    stoppie threshold ``−a g/h = −5.61 m/s²``. The raw loads of the light axle,
    ``(b W − h m A_x)/(2L)`` (front) or ``(a W + h m A_x)/(2L)`` (rear), are negative: that
    axle is clipped to 0 and the other carries ``W/2`` per wheel (the total kept, left/right
    even with ``A_y = 0``). No lateral force is needed (``Y_f = Y_b = 0``), so stick holds
    on the two loaded contacts alone (``|X|/(µ N)`` 0.60, 0.83, 0.87 < 1): all of each
    side's force on its loaded wheel, none on the lifted ones, and ``min_load_ratio`` is the
    light axle's raw load over W, ``(b − h A_x/g)/(2L)`` or ``(a + h A_x/g)/(2L)``."""
    v = p3at.with_changes(**{"tyre.friction_coefficient": 0.9, "drive.max_side_torque": 30.0,
                             "drive.no_load_speed": 100.0})
    p = coulomb.params(v, ss.FLAT, CONVERGED)
    g = v.geometry
    m, r, fr = v.mass.mass, g.wheel_radius, v.tyre.rolling_resistance
    a, b, h = g.cg_to_front_axle, g.cg_to_rear_axle, g.cg_height
    w = m * G
    dvx = 2 * tau / (m * r) - fr * G
    front_lifts = tau > 0
    assert (dvx > b * G / h) if front_lifts else (dvx < -a * G / h)  # beyond the threshold
    dy, out = coulomb.rhs(state(coulomb, v, 0.0, 0.3, 0.0, 0.0), tau, tau, TORQUE, p)
    o = named(out)
    down = (0.0, 0.0, 1.0, 1.0) if front_lifts else (1.0, 1.0, 0.0, 0.0)
    x_side = tau / r - fr * w / 2
    assert abs(x_side) < 0.9 * w / 2  # within the loaded contacts' friction
    assert o["stuck"] == 1.0
    close(wheel(o, "N"), np.array(down) * w / 2, ABS_N)
    close(wheel(o, "Fx"), np.array(down) * x_side, ABS_N)
    close(wheel(o, "Fy"), 0.0, ABS_N)
    close(dy[3:6], (dvx, 0.0, 0.0), ABS_A)
    ratio = (b - h * dvx / G) if front_lifts else (a + h * dvx / G)
    assert o["min_load_ratio"] == pytest.approx(ratio / (2 * (a + b)), rel=REL)


TIPPING = ss.Plane.from_degrees(42.0, 0.0)
"""42°: ``tan α = 0.90`` beyond the preset's static tipping ratio ``t/(2h) = 0.82``."""


@pytest.mark.parametrize("name", ["coulomb", "slip-circle", "slip-anisotropic"])
@pytest.mark.parametrize("mode", [HOLD, SPEED, TORQUE])
@pytest.mark.parametrize("side", [1, -1])
def test_parked_across_a_tipping_slope_the_uphill_side_holds_nothing(p3at, name, mode, side):
    """At rest across a 42° slope (heading ±π/2 from uphill: gravity pulls to the left or the
    right, body ``g_y = ±g sin α``, ``g_x = 0``), µ = 1.2 and the lateral µ 1.1 (both above tan α = 0.90),
    wheels held, prescribed at rest or free without torque: the raw uphill side's loads
    ``N_axle (½ − h tan α/t)`` are negative (the robot is past its tipping ratio; the
    planar model reports it through ``min_load_ratio``, the uphill rear wheel's, the lightest as
    a > b), so the downhill wheels carry all the
    normal load, ``W_n b/L`` front and ``W_n a/L`` rear (``W_n = m g cos α``). Static friction
    holds the robot: nothing moves (the slips are zero, so no decay), the lateral sums
    balance the slope, ``Y_f + Y_b = −m g sin α``, with no yaw moment, ``a Y_f = b Y_b``, all
    on the downhill contacts; no longitudinal force anywhere; the lifted wheels carry nothing.
    The wheels need no torque (held: locked wheels do not roll; prescribed or free at rest:
    no rolling)."""
    v = p3at.with_changes(**{"tyre.friction_coefficient": 1.2,
                             "contact.lateral_friction_coefficient": 1.1})
    model, v, p, _mux, _muy = variant(v, name, TIPPING)
    heading = side * math.pi / 2
    gb = gravity_body(TIPPING, heading)
    g = v.geometry
    m, a, b, h, t = v.mass.mass, g.cg_to_front_axle, g.cg_to_rear_axle, g.cg_height, g.track
    wn = -m * gb[2]
    tan = math.tan(TIPPING.slope)
    assert 0.5 - h * tan / t < 0  # the uphill side lifts
    dy, out = model.rhs(state(model, v, heading, 0.0, 0.0, 0.0), 0.0, 0.0, mode, p)
    o = named(out)
    down = np.array([1.0, 0.0, 1.0, 0.0] if side > 0 else [0.0, 1.0, 0.0, 1.0])
    n = wn * down * np.array([b, b, a, a]) / (a + b)
    sy = -m * gb[1]
    assert o["stuck"] == 1.0
    close(wheel(o, "N"), n, ABS_N)
    close(wheel(o, "Fx"), 0.0, ABS_N)
    close(wheel(o, "Fy"), sy * down * np.array([b, b, a, a]) / (a + b), ABS_N)
    close(dy[3:6], 0.0, ABS_A)
    # the lightest raw load is the uphill rear one (a > b): ``(½ − h tan α/t) a/L`` of W_n
    assert o["min_load_ratio"] == pytest.approx((0.5 - h * tan / t) * a / (a + b), rel=REL)
    assert o["tau_left"] == pytest.approx(0.0, abs=ABS_N)
    assert o["tau_right"] == pytest.approx(0.0, abs=ABS_N)


# ---- the slip model parked: stick of the wheels with inertia ---------------------------------

@pytest.mark.parametrize("tl,tr,rel_vx,rel_vy,rel_wz,rel_ul,rel_ur", [
    (0.05, -0.03, 0.3, 0.0, 0.0, 0.4, 0.2),     # creeping straight, the rims a little apart
    (0.02, 0.02, -0.2, 0.1, 0.3, 0.4, 0.2),     # creeping back and sideways, turning
    (-0.03, -0.03, 0.3, 0.1, 0.3, -0.1, 0.3),   # the rims turning opposite ways
])
def test_slip_parked_stick_decays_the_wheels_against_their_inertia(p3at, tl, tr, rel_vx,
                                                                    rel_vy, rel_wz, rel_ul,
                                                                    rel_ur):
    """Slip model (side inertia ``j = J/r²``), torque drive, flat ground, parked: the body
    (``vx = rel_vx ε``, ``vy = rel_vy ε``, ``wz = rel_wz ε`` rad/s) and both rims
    (``u = rel_u ε``) inside the band ε. The rotation sticks with the contacts: every
    velocity decays, ``v̇ = −k v`` and ``u̇ = −k u`` (k = 1/τ_s), so each side's wheel
    equation ``j u̇ = τ/r − X_side − ρ_side`` asks ``X_side + ρ_side = τ/r + j k u`` (the
    wheels' inertia helps hold them), the body's ``X_L + X_R = m (v̇x − wz vy)``,
    ``Y_f + Y_b = m (v̇y + wz vx)``, ``(t/2)(X_R − X_L) + a Y_f − b Y_b = Izz ẇz``; the
    statically indeterminate split is the one of least
    ``Σ X²/µN_side + Y²/µ_y N_axle + ρ²/(fr N_side)`` (contact module; ``least_norm`` of
    ``test_model_terms``), shares like the loads, loads from ``A = (v̇x − wz vy, v̇y + wz vx)``.
    The preset's drive is lossless and far from its limits, so τ is the command. Wheel speeds
    in the state are ``ω = u/r`` and decay at ``−k u/r``; torque drive runs no PI integral.
    Preconditions asserted: inside friction, ``|ρ| ≤ fr N_side``, no stuck element doing
    positive work."""
    from test_model_terms import (
        assert_stuck_forces_dissipate,
        assert_stuck_rhs,
        geometry,
        least_norm,
        loads,
        shares,
    )
    from skidsteer.models import slip
    model, v, p, mux, muy = variant(p3at, "slip-anisotropic")
    assert model is slip
    eps, k = p.eps, p.k_stick
    vx, vy, wz = rel_vx * eps, rel_vy * eps, rel_wz * eps
    ul, ur = rel_ul * eps, rel_ur * eps
    x, y = geometry(v)
    a, b, ht = x[0], -x[2], y[0]
    m, izz, r, fr = v.mass.mass, v.mass.izz, v.geometry.wheel_radius, v.tyre.rolling_resistance
    j = v.motor.side_inertia / r**2
    acc = (-k * vx, -k * vy, -k * wz)
    ax, ay = acc[0] - wz * vy, acc[1] + wz * vx
    n = loads(v, gravity_body(ss.FLAT, 0.0), ax, ay)
    nl, nr, nf, nb = n[0] + n[2], n[1] + n[3], n[0] + n[1], n[2] + n[3]
    xl, xr, yf, yb, rho_l, rho_r = least_norm(
        (mux * nl, mux * nr, muy * nf, muy * nb, fr * nl, fr * nr),
        [(1, 1, 0, 0, 0, 0), (0, 0, 1, 1, 0, 0), (-ht, ht, a, -b, 0, 0), (1, 0, 0, 0, 1, 0),
         (0, 1, 0, 0, 0, 1)],
        (m * ax, m * ay, izz * acc[2], tl / r + j * k * ul, tr / r + j * k * ur))
    assert abs(rho_l) <= fr * nl and abs(rho_r) <= fr * nr
    assert rho_l * ul >= 0.0 and rho_r * ur >= 0.0
    fx, fy = shares(n, xl, xr, yf, yb)
    u = np.array([ul, ur, ul, ur])
    assert_stuck_forces_dissipate(v, n, fx, fy, vx - wz * y - u, vy + wz * x, mux, muy, eps)
    dy, out = model.rhs(state(model, v, 0.0, vx, vy, wz, rims=(ul, ur)), tl, tr, TORQUE, p)
    o = named(out)
    assert_stuck_rhs(dy, o, acc, n, fx, fy)
    assert (o["tau_left"], o["tau_right"]) == pytest.approx((tl, tr), rel=REL)
    assert dy[6] * r == pytest.approx(-k * ul, rel=REL)
    assert dy[7] * r == pytest.approx(-k * ur, rel=REL)
    assert tuple(dy[8:]) == (0.0, 0.0)
