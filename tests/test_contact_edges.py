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


@pytest.mark.parametrize("tau", [11.0, 14.0])
def test_rolling_stick_with_the_front_axle_lifted(p3at, tau):
    """Coulomb model rolling straight at 0.3 m/s (no yaw, no side slip) under equal torques
    τ = 11 or 14 N·m per side, µ = 0.9 and the envelope lifted (30 N·m, v₀ = 100 m/s): the
    wheels roll without slip, so (massless sides) ``X_side = τ/r − fr N_side`` and
    ``m v̇x = 2τ/r − fr m g`` (5.29 and 6.85 m/s²), above the wheelie threshold
    ``b g/h = 4.96 m/s²``: the raw front loads ``(b W − h m A_x)/(2L)`` are negative, the front
    axle is clipped to 0 and the rear wheels carry ``W/2`` each (the total kept, left/right
    even with ``A_y = 0``). No lateral force is needed (``Y_f = Y_b = 0``), so stick holds on
    the rear contacts alone (``X/(µ N) = 0.60``, 0.83 < 1): all of each side's force on its
    rear wheel, none on the lifted ones, and ``min_load_ratio`` is the raw front load over
    W, ``(b − h A_x/g)/(2L)``."""
    v = p3at.with_changes(**{"tyre.friction_coefficient": 0.9, "drive.max_side_torque": 30.0,
                             "drive.no_load_speed": 100.0})
    p = coulomb.params(v, ss.FLAT, CONVERGED)
    g = v.geometry
    m, r, fr = v.mass.mass, g.wheel_radius, v.tyre.rolling_resistance
    a, b, h = g.cg_to_front_axle, g.cg_to_rear_axle, g.cg_height
    w = m * G
    dvx = 2 * tau / (m * r) - fr * G
    assert dvx > b * G / h  # beyond the wheelie threshold: the front axle lifts
    dy, out = coulomb.rhs(state(coulomb, v, 0.0, 0.3, 0.0, 0.0), tau, tau, TORQUE, p)
    o = named(out)
    n = np.array([0.0, 0.0, w / 2, w / 2])
    x_side = tau / r - fr * w / 2
    assert x_side < 0.9 * w / 2  # within the rear contacts' friction
    assert o["stuck"] == 1.0
    close(wheel(o, "N"), n, ABS_N)
    close(wheel(o, "Fx"), (0.0, 0.0, x_side, x_side), ABS_N)
    close(wheel(o, "Fy"), 0.0, ABS_N)
    close(dy[3:6], (dvx, 0.0, 0.0), ABS_A)
    assert o["min_load_ratio"] == pytest.approx((b - h * dvx / G) / (2 * (a + b)), rel=REL)


TIPPING = ss.Plane.from_degrees(42.0, 0.0)
"""42°: ``tan α = 0.90`` beyond the preset's static tipping ratio ``t/(2h) = 0.82``."""


@pytest.mark.parametrize("name", ["coulomb", "slip-circle", "slip-anisotropic"])
@pytest.mark.parametrize("mode", [HOLD, SPEED, TORQUE])
def test_parked_across_a_tipping_slope_the_uphill_side_holds_nothing(p3at, name, mode):
    """At rest across a 42° slope (heading π/2 from uphill: gravity pulls to the left, body
    ``g_y = g sin α``, ``g_x = 0``), µ = 1.2 and the lateral µ 1.1 (both above tan α = 0.90),
    wheels held, prescribed at rest or free without torque: the raw right (uphill) loads
    ``N_axle (½ − h tan α/t)`` are negative (the robot is past its tipping ratio; the
    planar model reports it through ``min_load_ratio``, the rear right's, the lightest as
    a > b), so the left wheels carry all the
    normal load, ``N₁ = W_n b/L``, ``N₃ = W_n a/L`` (``W_n = m g cos α``). Static friction
    holds the robot: nothing moves (the slips are zero, so no decay), the lateral sums
    balance the slope, ``Y_f + Y_b = −m g sin α``, with no yaw moment, ``a Y_f = b Y_b``, all
    on the left contacts; no longitudinal force anywhere; the lifted wheels carry nothing.
    The wheels need no torque (held: locked wheels do not roll; prescribed or free at rest:
    no rolling)."""
    v = p3at.with_changes(**{"tyre.friction_coefficient": 1.2,
                             "contact.lateral_friction_coefficient": 1.1})
    model, v, p, _mux, _muy = variant(v, name, TIPPING)
    heading = math.pi / 2
    gb = gravity_body(TIPPING, heading)
    g = v.geometry
    m, a, b, h, t = v.mass.mass, g.cg_to_front_axle, g.cg_to_rear_axle, g.cg_height, g.track
    wn = -m * gb[2]
    tan = math.tan(TIPPING.slope)
    assert 0.5 - h * tan / t < 0  # the right side lifts
    dy, out = model.rhs(state(model, v, heading, 0.0, 0.0, 0.0), 0.0, 0.0, mode, p)
    o = named(out)
    n = wn * np.array([b, 0.0, a, 0.0]) / (a + b)
    sy = -m * gb[1]
    assert o["stuck"] == 1.0
    close(wheel(o, "N"), n, ABS_N)
    close(wheel(o, "Fx"), 0.0, ABS_N)
    close(wheel(o, "Fy"), (sy * b / (a + b), 0.0, sy * a / (a + b), 0.0), ABS_N)
    close(dy[3:6], 0.0, ABS_A)
    # the lightest raw load is the rear right one (a > b): ``(½ − h tan α/t) a/L`` of W_n
    assert o["min_load_ratio"] == pytest.approx((0.5 - h * tan / t) * a / (a + b), rel=REL)
    assert o["tau_left"] == pytest.approx(0.0, abs=ABS_N)
    assert o["tau_right"] == pytest.approx(0.0, abs=ABS_N)
