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
    accelerations,
    assert_stuck_forces_dissipate,
    assert_stuck_rhs,
    close,
    geometry,
    gravity_body,
    loads,
    named,
    parked_split,
    shares,
    sigma,
    sliding,
    state,
    variant,
    wheel,
)

import skidsteer as ss
from skidsteer.models import coulomb, slip
from skidsteer.physics.drive import envelope_clip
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
    ``Σ X²/µN_side + Y²/µ_y N_axle + ρ²/(fr N_side)`` (contact module; ``parked_split`` of
    ``test_model_terms``), shares like the loads, loads from ``A = (v̇x − wz vy, v̇y + wz vx)``.
    The preset's drive is lossless and far from its limits, so τ is the command. Wheel speeds
    in the state are ``ω = u/r`` and decay at ``−k u/r``; torque drive runs no PI integral.
    Preconditions asserted: inside friction, ``|ρ| ≤ fr N_side``, no stuck element doing
    positive work."""
    model, v, p, mux, muy = variant(p3at, "slip-anisotropic")
    assert model is slip
    eps, k = p.eps, p.k_stick
    vx, vy, wz = rel_vx * eps, rel_vy * eps, rel_wz * eps
    ul, ur = rel_ul * eps, rel_ur * eps
    x, y = geometry(v)
    r, fr = v.geometry.wheel_radius, v.tyre.rolling_resistance
    j = v.motor.side_inertia / r**2
    acc, n, (xl, xr, yf, yb, rho_l, rho_r) = parked_split(
        v, k, vx, vy, wz, mux, muy, (tl / r + j * k * ul, tr / r + j * k * ur))
    nl, nr = n[0] + n[2], n[1] + n[3]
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
    assert tuple(dy[8:]) == (0.0,) * 4  # PI integrals and dig-in at rest


# ---- the drive inside the model: the motor's band, the PI law's gains, the envelope ---------

def lossy_slip(p3at, **motor):
    """The slip model's vehicle with a lossy drive (η = 0.8, motor friction 0.004 N·m)."""
    changes = {"motor.gear_efficiency": 0.8, "motor.friction_torque": 0.004}
    changes.update({f"motor.{k}": val for k, val in motor.items()})
    return p3at.with_changes(**changes)


@pytest.mark.parametrize("mode", [TORQUE, "pid"])
@pytest.mark.parametrize("rel_u", [0.4, -0.7])
def test_slip_motor_friction_is_smoothed_over_the_contacts_band(p3at, mode, rel_u):
    """Slip model, lossy drive, the rims turning slowly at ``u = rel_u ε`` (inside the
    contact band ε; the body at 0.3 m/s so that nothing is parked): the motor's Coulomb
    friction and the gear's direction of power flow take the sign of ω smoothed over the
    contact's band in wheel speed, ``ε/r`` (drive module; slip model), so the side torque is
    ``τ = τ_g η^(sign(τ_g) σ(u/ε))`` with ``τ_g = τ* − n G τ_f σ(u/ε)`` and σ the cubic
    ``1.5 s − 0.5 s³`` (the command τ* = 1 N·m in torque mode; under PI, ``τ* = kp e + ki I``
    with e = 0.2 − u, I = 0.001 m). Torque drive runs no integral; PI runs
    ``İ = e + (τ − τ*)/kp``."""
    v = lossy_slip(p3at.with_changes(**{"contact.law": "anisotropic"}))
    p = slip.params(v, ss.FLAT)
    mo, eps = v.motor, p.eps
    u = rel_u * eps
    pid = mode == "pid"
    cmd = 0.2 if pid else 1.0
    integral = 0.001 if pid else 0.0
    y = state(slip, v, 0.0, 0.3, 0.0, 0.0, rims=(u, u), integrals=(integral, integral))
    dy, out = slip.rhs(y, cmd, cmd, 3 if pid else TORQUE, p)
    o = named(out)
    wanted = mo.speed_kp * (cmd - u) + mo.speed_ki * integral if pid else cmd
    s = sigma(u, eps)
    tau_g = wanted - mo.motors_per_side * mo.gear_ratio * mo.friction_torque * s
    tau = tau_g * mo.gear_efficiency ** (math.copysign(1.0, tau_g) * s)
    assert abs(s) < 1.0  # inside the band: the smoothing matters
    assert o["tau_left"] == pytest.approx(tau, rel=REL)
    assert o["tau_right"] == pytest.approx(tau, rel=REL)
    rate = (cmd - u) + (tau - wanted) / mo.speed_kp if pid else 0.0
    assert dy[8] == pytest.approx(rate, rel=REL, abs=1e-15)
    assert dy[9] == pytest.approx(rate, rel=REL, abs=1e-15)


@pytest.mark.parametrize("model_name", ["coulomb", "slip"])
@pytest.mark.parametrize("kp", [0.0, 0.5])
def test_pi_integral_with_small_or_no_proportional_gain(p3at, model_name, kp):
    """The PI law's integral rate under saturation, ``İ = e + (τ − τ*)/kp`` (back-calculation,
    Åström & Hägglund 2006, 3.5), for a proportional gain under 1 N·m per m/s, and, with
    ``kp = 0`` (a pure integral controller), ``İ = e`` (no back-calculation is defined). The
    robot rolls at 0.3 m/s with its rims; the command 0.8 m/s and the integral 1 m ask
    ``τ* = kp e + ki I`` ≥ 60 N·m, far above both drives' limits, so τ is the limit: the
    envelope's ``τ_max (1 − u/v₀)`` (coulomb) or the motor's ``n Kt G min(i_max,
    (V − Kt G ω)/R)`` (slip; here its voltage line)."""
    v = p3at.with_changes(**{"motor.speed_kp": kp})
    model = coulomb if model_name == "coulomb" else slip
    p = model.params(v, ss.FLAT)
    mo = v.motor
    u, cmd, integral = 0.3, 0.8, 1.0
    y = state(model, v, 0.0, u, 0.0, 0.0, rims=(u, u), integrals=(integral, integral))
    dy, out = model.rhs(y, cmd, cmd, 3, p)
    o = named(out)
    e = cmd - u
    wanted = kp * e + mo.speed_ki * integral
    if model is coulomb:
        tau = v.drive.max_side_torque * (1 - u / v.drive.no_load_speed)
    else:
        ktg = mo.torque_constant * mo.gear_ratio
        i = min(mo.current_limit,
                (mo.battery_voltage - ktg * u / v.geometry.wheel_radius) / mo.winding_resistance)
        tau = mo.motors_per_side * ktg * i
    assert wanted > 2 * tau  # saturated
    assert o["tau_left"] == pytest.approx(tau, rel=REL)
    rate = e + (tau - wanted) / kp if kp > 0 else e
    i_dot = dy[6:8] if model is coulomb else dy[8:10]
    close(i_dot, (rate, rate), 1e-12)


@pytest.mark.parametrize("v0", [2.0, 0.5])
def test_envelope_lines_with_another_no_load_speed(v0):
    """The envelope's two lines, ``τ_hi = min(τ_max, τ_max (1 − v/v₀))`` and
    ``τ_lo = max(−τ_max, −τ_max (1 + v/v₀))`` (drive module), at a no-load speed other than
    the preset's 1 m/s (where ``v/v₀ = v v₀`` would pass unnoticed): a command beyond either
    line is cut to it, forwards at ``v = v₀/4`` and backwards at ``v = −v₀/4``; a command
    between them passes."""
    tmax = 10.0
    assert envelope_clip(50.0, v0 / 4, tmax, v0) == pytest.approx(tmax * 0.75, rel=1e-15)
    assert envelope_clip(-50.0, -v0 / 4, tmax, v0) == pytest.approx(-tmax * 0.75, rel=1e-15)
    assert envelope_clip(-50.0, v0 / 4, tmax, v0) == -tmax
    assert envelope_clip(3.0, -v0 / 4, tmax, v0) == 3.0


def test_coulomb_params_are_floats_and_need_no_motor(p3at):
    """Every field of the coulomb model's :class:`ContactParams` is a number (the compiled
    backend types the kernel from them), the motor fields it does not use NaN; a vehicle
    without ``[motor]`` (only the PI mode needs its gains, ``check_mode``) still gets
    parameters, its PI gains NaN."""
    p = coulomb.params(p3at, ss.FLAT)
    for name, value in p._asdict().items():
        assert isinstance(value, (int, float)) and not isinstance(value, bool), name
    for name in ("shear_modulus", "patch_length", "battery_voltage", "torque_constant",
                 "winding_resistance", "gear_ratio", "current_limit", "motors_per_side",
                 "gear_efficiency", "friction_torque"):
        assert math.isnan(getattr(p, name)), name
    bare = ss.vehicle.from_dict({k: val for k, val in ss.vehicle.to_dict(p3at).items()
                                 if k != "motor"})
    q = coulomb.params(bare, ss.FLAT)
    assert math.isnan(q.speed_kp) and math.isnan(q.speed_ki)
    assert q._replace(speed_kp=p.speed_kp, speed_ki=p.speed_ki) == p._replace(
        **{n: q._asdict()[n] for n in p._fields if n not in ("speed_kp", "speed_ki")})


# ---- the massless sides' rim speed: the root, how fast it is found, rolling stick ------------

@pytest.mark.parametrize("vel,cmds,mode", [
    ((0.0, 0.0, 2.0), (0.0, 0.0), TORQUE),
    ((0.4, -0.3, 1.2), (2.0, 6.0), TORQUE),
    ((-0.3, 0.25, -1.5), (-3.0, 1.0), TORQUE),
    ((0.02, 0.3, 0.0), (1.0, -1.0), TORQUE),   # skidding sideways: the torque turns the rims
    ((0.4, -0.3, 1.2), (0.5, 0.2), 3),
    ((0.4, -0.3, 1.2), (-0.4, 0.3), 3),
])
def test_coulomb_rim_speed_root_is_found_superlinearly(p3at, monkeypatch, vel, cmds, mode):
    """Coulomb model, the contacts sliding: each massless side's rim speed is the root of its
    force balance ``g(u) = τ(u)/r − Σ_side Fxᵢ(u) − fr N_side σ(u)`` (contact module), which
    the model brackets by steps ε, 4ε, 16ε… from the side's ground speed and then finds by
    the Illinois variant of regula falsi (Dowell & Jarratt 1971: order 1.44) to 1e-12 m/s or
    1e-10 N. Pinned: the root (``|g(u)|`` under 1e-8 N, the balance written out again as in
    ``test_coulomb_rim_speed_balances_each_sides_torque_while_sliding``, with the PI torque
    ``τ* = kp (u* − u) + ki I`` through the envelope in PI mode), and the cost: at most 20
    evaluations of the balance per side and load pass. The roots here lie within 2.5 m/s of
    the ground speed, so bracketing takes at most ⌈log₄(2.5/ε)⌉ + 1 = 5 steps; plain
    bisection of the last bracket (up to 3/4 of 2.5 m/s) to 1e-12 m/s would take another 40
    halvings, the Illinois method some 6–10 (the order's digits doubling about every two
    steps), so 20 leaves room while any loss of superlinear convergence exceeds it."""
    from skidsteer.physics import contact
    model, v, p, mu, _ = variant(p3at, "coulomb")
    balance, root = contact._balance, contact._side_rim_speed
    counts = []

    def counted_balance(*args):
        counts[-1] += 1
        return balance(*args)

    def counted_root(*args):
        counts.append(0)
        return root(*args)

    monkeypatch.setattr(contact, "_balance", counted_balance)
    monkeypatch.setattr(contact, "_side_rim_speed", counted_root)
    integrals = (0.01, -0.02)
    _dy, out = model.rhs(state(model, v, 0.0, *vel, integrals=integrals), *cmds, mode, p)
    assert counts and max(counts) <= 20
    o = named(out)
    n = wheel(o, "N")
    x, y = geometry(v)
    vx, vy, wz = vel
    r, fr = v.geometry.wheel_radius, v.tyre.rolling_resistance
    tmax, v0 = v.drive.max_side_torque, v.drive.no_load_speed
    kp, ki = v.motor.speed_kp, v.motor.speed_ki
    for k, (w1, w2) in ((0, (0, 2)), (1, (1, 3))):
        u = o[("rim_left", "rim_right")[k]]
        wanted = kp * (cmds[k] - u) + ki * integrals[k] if mode == 3 else cmds[k]
        tau = (min(wanted, tmax * (1 - u / v0)) if wanted >= 0
               else max(wanted, -tmax * (1 + u / v0)))
        vxs = vx - wz * y[w1]
        sf, sr = math.hypot(vxs - u, vy + wz * x[w1]), math.hypot(vxs - u, vy + wz * x[w2])
        pull = -mu * (n[w1] / sf + n[w2] / sr) * (vxs - u)
        assert tau / r - pull - fr * (n[w1] + n[w2]) * sigma(u, p.eps) == pytest.approx(
            0.0, abs=1e-8)
        assert abs(u) > 1e-3  # the wheels turn


@pytest.mark.parametrize("cmd,turns", [(0.01, False), (0.1, True), (-0.1, True)])
def test_coulomb_pi_drive_turns_skidding_wheels_only_past_their_rolling_resistance(p3at, cmd,
                                                                                    turns):
    """Coulomb model under PI speed control, the body skidding sideways at 0.3 m/s (both
    contacts of each side slide beyond ε), the rims at rest and the integrals empty: the
    drive asks ``τ* = kp (u* − 0)`` at rest (20 N·m per m/s × the command: 0.2 N·m or
    2 N·m). The contacts pull nothing lengthwise at ``u = 0`` (their slip is sideways), so
    the wheels stay still (Karnopp on the rotation) while ``|τ*|/r`` is within the static
    rolling resistance ``fr N_side`` (1.9 N against 3.8 N), and turn, towards the command,
    once it is beyond (19 N)."""
    model, v, p, _mu, _ = variant(p3at, "coulomb")
    _dy, out = model.rhs(state(model, v, 0.0, 0.0, 0.3, 0.0), cmd, cmd, 3, p)
    o = named(out)
    n = wheel(o, "N")
    r, fr, kp = v.geometry.wheel_radius, v.tyre.rolling_resistance, v.motor.speed_kp
    assert (abs(kp * cmd) / r > fr * (n[0] + n[2])) == turns
    for u in (o["rim_left"], o["rim_right"]):
        if turns:
            assert u * cmd > 0.0
        else:
            assert u == 0.0
    assert o["stuck"] == 0.0


# ---- prescribed rims while the contacts slide ------------------------------------------------

@pytest.mark.parametrize("name", ["coulomb", "slip-circle", "slip-anisotropic", "slip-shear"])
def test_prescribed_rims_need_their_tyre_force_and_rolling_resistance_while_sliding(p3at, name):
    """Rims prescribed at 0.15 and 0.05 m/s while the body slides forwards, to the left and
    turns left, ``(vx, vy, wz) = (0.5, 0.35, 0.8)``, on flat ground: every contact slides
    (the sliding forces and loads of ``test_model_terms``: ``sliding``), so the forces push
    backwards and to the right: ``A_x < 0`` moves load to the front, ``A_y < 0`` to the left
    (``f_R = ½ + h m A_y/(t W_n)``), and the rear right wheel is the lightest (asserted),
    which ``min_load_ratio`` reports. Each side's wheels need the torque that keeps them at
    their speed, ``τ_side = r (X_side + fr N_side sign u)`` (rolling resistance opposing
    the rims' rotation), and the body's accelerations are the equations of motion."""
    model, v, p, mux, muy = variant(p3at, name)
    gb = gravity_body(ss.FLAT, 0.0)
    vel, rims = (0.5, 0.35, 0.8), (0.15, 0.05)
    n, f = sliding(v, gb, *vel, rims, mux, muy, shear=name == "slip-shear")
    assert n.argmin() == 3  # the rear right wheel is the lightest
    dy, out = model.rhs(state(model, v, 0.0, *vel, rims=rims), *rims, SPEED, p)
    o = named(out)
    close(wheel(o, "N"), n, ABS_N)
    close(wheel(o, "Fx"), f[0], ABS_N)
    close(wheel(o, "Fy"), f[1], ABS_N)
    close(dy[3:6], accelerations(v, gb, *vel, f[0], f[1]), ABS_A)
    r, fr = v.geometry.wheel_radius, v.tyre.rolling_resistance
    assert o["tau_left"] == pytest.approx(r * (f[0][0] + f[0][2] + fr * (n[0] + n[2])), rel=REL)
    assert o["tau_right"] == pytest.approx(r * (f[0][1] + f[0][3] + fr * (n[1] + n[3])),
                                           rel=REL)
    assert o["min_load_ratio"] == pytest.approx(n[3] / (v.mass.mass * G), rel=REL)
    assert o["stuck"] == 0.0


@pytest.mark.parametrize("tl,tr,rel_vx,rel_vy,rel_wz,rel_ul,rel_ur", [
    (0.05, -0.03, 0.3, 0.0, 0.0, 0.4, 0.2),     # straight, the rims a little apart
    (0.05, -0.03, 0.3, 0.1, 0.3, 0.5, -0.2),    # creeping sideways and turning
    (0.01, 0.03, -0.2, 0.1, 0.3, 0.4, 0.2),     # backwards
])
def test_slip_stick_without_rolling_resistance_spins_the_wheels_up_with_the_body(
        p3at, tl, tr, rel_vx, rel_vy, rel_wz, rel_ul, rel_ur):
    """Slip model with no rolling resistance (fr = 0), torque drive, the body and the rims
    inside the band ε at rest: with nothing to hold the wheels' rotation statically, the rims
    are free and only the contacts stick. Nine unknowns, ``v̇x, v̇y, ẇz, u̇_L, u̇_R`` and the
    sums ``X_L, X_R, Y_f, Y_b``, meet nine linear equations, solved here as one system: the
    four slip rows ``σ̇ = −k σ`` (``σ_L,R = vx ∓ wz t/2 − u_L,R``, ``σ_f = vy + wz a``,
    ``σ_b = vy − wz b``), the body's three equations of motion,
    ``m (v̇x − wz vy) = X_L + X_R``, ``m (v̇y + wz vx) = Y_f + Y_b``,
    ``Izz ẇz = a Y_f − b Y_b + (t/2)(X_R − X_L)``, and the wheels',
    ``j u̇_side = τ_side/r − X_side`` (``j = J/r²``). Shares like the loads, loads from
    ``A = (v̇x − wz vy, v̇y + wz vx)``; the lossless drive passes the commands. Preconditions
    asserted: inside friction, no stuck force doing positive work."""
    v = p3at.with_changes(**{"tyre.rolling_resistance": 0.0, "contact.law": "anisotropic"})
    p = slip.params(v, ss.FLAT)
    mux, muy = v.tyre.friction_coefficient, v.contact.lateral_friction_coefficient
    eps, k = p.eps, p.k_stick
    vx, vy, wz = rel_vx * eps, rel_vy * eps, rel_wz * eps
    ul, ur = rel_ul * eps, rel_ur * eps
    x, y = geometry(v)
    a, b, ht = x[0], -x[2], y[0]
    m, izz, r = v.mass.mass, v.mass.izz, v.geometry.wheel_radius
    j = v.motor.side_inertia / r**2
    sl, sr, sf, sb = vx - wz * ht - ul, vx + wz * ht - ur, vy + wz * a, vy - wz * b
    # unknowns: dvx, dvy, dwz, dul, dur, X_L, X_R, Y_f, Y_b
    rows = [
        ([1, 0, -ht, -1, 0, 0, 0, 0, 0], -k * sl),
        ([1, 0, ht, 0, -1, 0, 0, 0, 0], -k * sr),
        ([0, 1, a, 0, 0, 0, 0, 0, 0], -k * sf),
        ([0, 1, -b, 0, 0, 0, 0, 0, 0], -k * sb),
        ([m, 0, 0, 0, 0, -1, -1, 0, 0], m * wz * vy),
        ([0, m, 0, 0, 0, 0, 0, -1, -1], -m * wz * vx),
        ([0, 0, izz, 0, 0, ht, -ht, -a, b], 0.0),
        ([0, 0, 0, j, 0, 1, 0, 0, 0], tl / r),
        ([0, 0, 0, 0, j, 0, 1, 0, 0], tr / r),
    ]
    sol = np.linalg.solve([row for row, _ in rows], [rhs for _, rhs in rows])
    dvx, dvy, dwz, dul, dur, xl, xr, yf, yb = sol
    n = loads(v, gravity_body(ss.FLAT, 0.0), dvx - wz * vy, dvy + wz * vx)
    fx, fy = shares(n, xl, xr, yf, yb)
    u = np.array([ul, ur, ul, ur])
    assert_stuck_forces_dissipate(v, n, fx, fy, vx - wz * y - u, vy + wz * x, mux, muy, eps)
    dy, out = slip.rhs(state(slip, v, 0.0, vx, vy, wz, rims=(ul, ur)), tl, tr, TORQUE, p)
    o = named(out)
    assert_stuck_rhs(dy, o, (dvx, dvy, dwz), n, fx, fy)
    assert dy[6] * r == pytest.approx(dul, rel=REL, abs=ABS_A)
    assert dy[7] * r == pytest.approx(dur, rel=REL, abs=ABS_A)
    assert tuple(dy[8:]) == (0.0,) * 4  # PI integrals and dig-in at rest


@pytest.mark.parametrize("heading", [0.0, math.pi])
def test_free_wheels_creeping_up_a_slope_are_stopped_without_positive_work(p3at, heading):
    """Coulomb model, no torque, parked on a 2° slope (inside the rolling-resistance angle
    ``atan fr = 2.5°``: static rolling resistance holds the robot) and creeping at ε/2 along
    its heading, rolling with the creep (``u = vx``): the static rolling resistance that
    holds the robot points uphill, so where the creep points uphill (heading 0) it would
    push it, positive work, which static friction never does; the model takes the least
    decay rate at which no element does positive work, so the holding force along the creep
    vanishes and the creep decays at the slope's own ``g_x = −g sin α`` (times 1 + 1e-9, the
    margin the code keeps; as for held wheels, ``test_model_terms``). Creeping downhill
    (heading π) the holding force would oppose the creep, but the default decay
    ``v̇x = −k₀ vx`` would need ``m (g sin α + k₀ vx)`` = 21 N of it, beyond the static
    rolling resistance ``fr m g cos α`` = 15 N: the wheels roll on (contacts still stuck)
    against the full rolling resistance (Karnopp's, the static limit on the side the hold
    needed) faded into the smoothed kinetic one over the rotation's band, by
    ``f = 1 − |u|/ε = 1/2``: ``ρ_side = fr N_side (f + (1 − f) σ(1/2))`` with the smoothed
    sign ``σ(1/2) = 1.5/2 − 0.5/8 = 0.6875``, so ``v̇x = g sin α − 0.84375 fr g cos α`` and
    each side's contacts carry ``X_side = −ρ_side``."""
    plane = ss.Plane.from_degrees(2.0)
    model, v, p, _mu, _ = variant(p3at, "coulomb", plane)
    gb = gravity_body(plane, heading)
    creep = 0.5 * p.eps
    dy, out = model.rhs(state(model, v, heading, creep, 0.0, 0.0), 0.0, 0.0, TORQUE, p)
    o = named(out)
    fx = wheel(o, "Fx")
    assert o["stuck"] == 1.0
    assert (o["rim_left"], o["rim_right"]) == (creep, creep)
    if gb[0] < 0.0:  # creeping uphill
        assert dy[3] == pytest.approx(gb[0] * (1 + 1e-9), rel=1e-12)
        assert np.abs(fx).max() < 1e-8 * v.mass.mass * G
    else:
        fr, m = v.tyre.rolling_resistance, v.mass.mass
        assert m * (gb[0] + p.k_stick * creep) > fr * m * -gb[2]  # cannot be held
        share = 0.5 + 0.5 * 0.6875
        assert dy[3] == pytest.approx(gb[0] + share * fr * gb[2], rel=REL)
        n = wheel(o, "N")
        close((fx[0] + fx[2], fx[1] + fx[3]),
              (-share * fr * (n[0] + n[2]), -share * fr * (n[1] + n[3])), ABS_N)


# ---- the band's blend and the small solvers, closed forms (survivors of the 2026-12-24 run) ----

def test_band_blend_is_the_weighted_mean_of_every_component():
    """``_mix9``/``_mix22`` (the stick candidate blended into sliding inside the band):
    ``w a + (1 − w) b`` component by component. Distinct values in every slot (a_k = k + 2,
    b_k = −10 (k + 2)) and w = 0.25, so a dropped, swapped or mis-weighted slot changes
    that slot; exact in binary floating point (quarters of integers; none is 1, where
    ``w a`` and ``w / a`` agree)."""
    from skidsteer.physics import contact
    for mix, size in ((contact._mix9, 9), (contact._mix22, 22)):
        a = tuple(float(k + 2) for k in range(size))
        b = tuple(-10.0 * (k + 2) for k in range(size))
        got = mix(0.25, a, b)
        assert got == tuple(0.25 * x + 0.75 * y for x, y in zip(a, b))
        assert mix(1.0, a, b) == a and mix(0.0, a, b) == b


def test_solve3_solves_the_stick_system_and_refuses_a_singular_one():
    """``_solve3``: the symmetric system ``[[s11, 0, s13], [0, s22, s23], [s13, s23, s33]]``
    against numpy's solve (1e-12: a 3×3 of order-one entries); singular where a capacity sum
    is zero (a lifted pair of wheels: s11 or s22 = 0) or the Schur complement vanishes."""
    from skidsteer.physics import contact
    # s11, s22 under 1: a guard against 1 instead of 0 refuses it
    s11, s13, s22, s23, s33, q = 0.5, 0.3, 0.75, -0.4, 3.0, (1.0, -2.0, 0.5)
    ok, l1, l2, l3 = contact._solve3(s11, s13, s22, s23, s33, *q)
    want = np.linalg.solve([[s11, 0.0, s13], [0.0, s22, s23], [s13, s23, s33]], q)
    assert ok
    np.testing.assert_allclose((l1, l2, l3), want, rtol=1e-12)
    assert not contact._solve3(0.0, s13, s22, s23, s33, *q)[0]
    assert not contact._solve3(s11, s13, 0.0, s23, s33, *q)[0]
    assert not contact._solve3(s11, s13, -1.0, s23, s33, *q)[0]
    # s33 = s13²/s11 + s23²/s22 exactly: the Schur complement is 0
    assert not contact._solve3(2.0, 1.0, 2.0, 1.0, 1.0, *q)[0]
    # 1e-13 s33 of Schur complement, under the 1e-12 s33 guard: singular; 1e-11 is solved
    assert not contact._solve3(2.0, 1.0, 2.0, 1.0, 1.0 + 1e-13, *q)[0]
    assert contact._solve3(2.0, 1.0, 2.0, 1.0, 1.0 + 1e-11, *q)[0]


def test_lateral_at_limit_closed_forms(p3at):
    """``_lateral_at_limit``: equal loads N = 50 on the four contacts, so each contact's
    utilisation is ``(X/(µ 2N))² + (λ Y/(µy 2N))²``: with traction at ux = 0.6 of the limit
    and lateral at uy = 1.0, the largest λ is ``√(1 − 0.36)/1.0 = 0.8``. Traction exactly
    at the limit (ux = 1: no room) or past it: −1 (the wheels spin). Fitting already
    (uy² = room exactly: λ would be 1): −1. A contact with no load is skipped, the others
    still decide (a lifted front-left wheel, the rest as above: 0.8)."""
    from skidsteer.physics import contact
    p = coulomb.params(p3at, ss.FLAT, None)
    n = (50.0, 50.0, 50.0, 50.0)
    cx, cy = p.mu * 100.0, p.mu_y * 100.0
    assert contact._lateral_at_limit(n, 0.6 * cx, 0.6 * cx, cy, cy, p) == pytest.approx(0.8)
    assert contact._lateral_at_limit(n, cx, cx, 0.1 * cy, 0.1 * cy, p) == -1.0
    assert contact._lateral_at_limit(n, 1.1 * cx, 0.0, 0.1 * cy, 0.1 * cy, p) == -1.0
    assert contact._lateral_at_limit(n, 0.6 * cx, 0.6 * cx, 0.8 * cy, 0.8 * cy, p) == -1.0
    lifted = (0.0, 50.0, 50.0, 50.0)  # left side 50, right 100; front axle 50, rear 100
    # front-right: X_R/(µ 100) = 0.6, Y_f/(µy 50) = 1 -> λ = 0.8; the lifted one is skipped
    got = contact._lateral_at_limit(lifted, 0.0, 0.6 * cx, 0.5 * cy, 0.1 * cy, p)
    assert got == pytest.approx(0.8)


@pytest.mark.parametrize("slot", [0, 1, 2, 3])
def test_band_weight_reads_every_slip_component(slot):
    """``_band_weight`` takes the largest of the four slip components (σ_L, σ_R, σ_f, σ_b):
    the same slip x ε = ε/2 in any one slot gives λ (1 − x⁴) = 0.5 (1 − 1/16)."""
    from skidsteer.physics import contact
    eps = 0.01
    slips = [0.0, 0.0, 0.0, 0.0]
    slips[slot] = -0.5 * eps
    assert contact._band_weight(0.5, *slips, eps) == pytest.approx(0.5 * 15 / 16, rel=1e-12)
