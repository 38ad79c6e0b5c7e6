"""Issue 15: each term of the ``coulomb`` and ``slip`` models pinned by a closed form.

Every test evaluates a model's right-hand side ``rhs(y, cmd_left, cmd_right, mode, p)`` at one
state (no integration: milliseconds, so the mutation run can afford them) and compares the
accelerations and outputs with values derived in its docstring from the physics, written out
here again and not taken from the code:

* body axes REP-103 at the CG; wheels 1 FL, 2 FR, 3 RL, 4 RR at ``(xᵢ, yᵢ) = (a, t/2),
  (a, −t/2), (−b, t/2), (−b, −t/2)``;
* slip of contact i (contact point relative to the rim), ``sᵢ = (vx − wz yᵢ − u_side,
  vy + wz xᵢ)``, u the side's rim speed (0 for held wheels);
* a sliding contact (|sᵢ| beyond the smoothing band ε) carries the Coulomb force on the ellipse
  ``Fᵢ = −Nᵢ M² sᵢ/|M sᵢ|``, ``M = diag(µx, µy)`` (the circle for µx = µy);
* equations of motion of the planar body, ``m (v̇x − wz vy) = ΣFx + m gx``,
  ``m (v̇y + wz vx) = ΣFy + m gy``, ``Izz ẇz = Σ (xᵢ Fyᵢ − yᵢ Fxᵢ)``;
* a side's wheels, ``j u̇ = τ/r − X_side − fr N_side sign(u)``, ``j = J/r²`` (0 for coulomb);
* gravity in body axes on a plane of slope α rising towards azimuth β, at heading ψ
  (δ = ψ − β): ``g_B = (−g sin α cos δ, g sin α sin δ, −g cos α)``;
* loads: the thesis's product split (3.1.1) with load transfer from the tyre force per unit
  mass ``A = ΣF/m``: ``N_f = (b W_n − h m A_x)/L``, ``N_r = (a W_n + h m A_x)/L``,
  ``f_L = ½ − h m A_y/(t W_n)``, ``W_n = −m g_z``; ``N₁ = N_f f_L`` and so on.

Tolerances: the sliding loads and forces are a fixed point solved to 1e-12 g, the rim-speed
root to 1e-12 m/s; every comparison below is relative 1e-9 (or absolute 1e-9 of the quantity's
scale, 100 N and 10 m/s²), a thousand times that and a millionth of any planted bug's effect
(the smallest, Ixx for Izz or the lateral µ for µ, move their terms by 16 % or more).
"""

import math

import numpy as np
import pytest

import skidsteer as ss
from skidsteer.models import coulomb, slip
from skidsteer.physics.contact import MODE_CODES, OUTPUT_NAMES
from skidsteer.vehicle import STANDARD_GRAVITY as G

TORQUE, HOLD, SPEED, PID = (MODE_CODES[k] for k in ("torque", "hold", "speed", "pid"))
REL = 1e-9  # module docstring
ABS_N = 1e-7  # N: 1e-9 of the forces' scale (100 N)
ABS_A = 1e-8  # m/s², rad/s²: 1e-9 of 10


# ---- the physics written out again (module docstring) ---------------------------------------

def geometry(v):
    g = v.geometry
    a, b, ht = g.cg_to_front_axle, g.cg_to_rear_axle, g.track / 2
    return np.array([a, a, -b, -b]), np.array([ht, -ht, ht, -ht])


def gravity_body(plane, heading):
    d = heading - plane.uphill
    return np.array([-G * math.sin(plane.slope) * math.cos(d),
                     G * math.sin(plane.slope) * math.sin(d), -G * math.cos(plane.slope)])


def loads(v, gb, ax, ay):
    """The product split with load transfer (module docstring), wheels 1..4."""
    m, g = v.mass.mass, v.geometry
    a, b, t, h = g.cg_to_front_axle, g.cg_to_rear_axle, g.track, g.cg_height
    wn = -m * gb[2]
    nf = (b * wn - h * m * ax) / (a + b)
    nr = (a * wn + h * m * ax) / (a + b)
    fl = 0.5 - h * m * ay / (t * wn)
    return np.array([nf * fl, nf * (1 - fl), nr * fl, nr * (1 - fl)])


V_MIN = 0.01
"""m/s: the shear law's regularised rolling speed ``√(v_r² + v_min²)`` (friction module)."""


def sliding(v, gb, vx, vy, wz, rims, mux, muy, shear=False):
    """Loads and Coulomb forces of four sliding contacts, the loads' dependence on the forces
    (through A) solved by plain iteration (a contraction: h µ/L < 1 here). ``shear``: the
    Wong–Chiang law instead (Yu et al. 2010; the friction module's derivation): the same
    direction, magnitude ``1 − (1 − e^(−q))/q`` of the Coulomb force's, with
    ``q = |sᵢ| l/(K √(uᵢ² + v_min²))`` at the contact's own side's rim speed ``uᵢ``."""
    x, y = geometry(v)
    u = np.array([rims[0], rims[1], rims[0], rims[1]])
    sx, sy = vx - wz * y - u, vy + wz * x
    assert np.all(np.hypot(sx, sy) > 0.05)  # every contact slides, far beyond ε
    unit = -np.array([mux**2 * sx, muy**2 * sy]) / np.hypot(mux * sx, muy * sy)
    if shear:
        c = v.contact
        q = np.hypot(sx, sy) * c.patch_length / (c.shear_modulus * np.sqrt(u**2 + V_MIN**2))
        unit = unit * (1 - (1 - np.exp(-q)) / q)
    m = v.mass.mass
    n = loads(v, gb, 0.0, 0.0)
    for _ in range(200):
        f = unit * n
        n = loads(v, gb, f[0].sum() / m, f[1].sum() / m)
    return n, unit * n


def accelerations(v, gb, vx, vy, wz, fx, fy):
    """Equations of motion of the planar body (module docstring)."""
    x, y = geometry(v)
    m = v.mass.mass
    return (fx.sum() / m + gb[0] + wz * vy, fy.sum() / m + gb[1] - wz * vx,
            (x * fy - y * fx).sum() / v.mass.izz)


def named(out):
    return dict(zip(OUTPUT_NAMES, out))


def wheel(o, key):
    return np.array([o[f"{key}{i}"] for i in range(1, 5)])


def close(actual, expected, abs_tol):
    np.testing.assert_allclose(actual, expected, rtol=REL, atol=abs_tol)


# ---- the variants: model, vehicle, (µx, µy) ---------------------------------------------------

def low_cg(v):
    """The CG lowered to 0.12 m so that full traction (A_x = µg) keeps the front wheels down
    (the preset's h µ = 0.1221 m exceeds b = 0.122 m: its front axle lifts off)."""
    return v.with_changes(**{"geometry.cg_height": 0.12})


VARIANTS = ["coulomb", "slip-circle", "slip-anisotropic"]
SLIDING = [*VARIANTS, "slip-shear"]
"""The shear-displacement law only in sliding tests: it has no stick band (a continuous law)."""


CONVERGED = ss.ModelOptions(load_iterations=40)
"""Enough fixed-point passes for the sliding loads to converge within 1e-10 relative (the
slowest case here, a held spin on 12°, contracts by 0.55–0.7 a pass: 30 passes leave 1e-9,
40 under 1e-11); the former default of 6 stopped short (:func:`test_default_load_iterations_are_within_a_thousandth`).
Not more: a mutant that breaks the stop runs every pass."""


def variant(p3at, name, plane=ss.FLAT):
    """``(model module, vehicle, params, µx, µy)``, the sliding loads converged."""
    mu = p3at.tyre.friction_coefficient
    if name == "coulomb":
        return coulomb, p3at, coulomb.params(p3at, plane, CONVERGED), mu, mu
    law = name.split("-", 1)[1]
    law = {"circle": "friction-circle", "shear": "shear-displacement"}.get(law, law)
    v = p3at.with_changes(**{"contact.law": law})
    muy = mu if law == "friction-circle" else v.contact.lateral_friction_coefficient
    assert muy != mu or law == "friction-circle"  # the preset's lateral µ differs (0.588 vs 0.506)
    return slip, v, slip.params(v, plane, CONVERGED), mu, muy


def state(model, v, heading, vx, vy, wz, rims=(0.0, 0.0), integrals=(0.0, 0.0)):
    r = v.geometry.wheel_radius
    if model is coulomb:
        return [0.0, 0.0, heading, vx, vy, wz, *integrals]
    return [0.0, 0.0, heading, vx, vy, wz, rims[0] / r, rims[1] / r, *integrals, 0.0, 0.0]


# ---- held wheels: sliding contacts, the EOM, the contact velocities, yaw --------------------

SLOPED = ss.Plane.from_degrees(12.0, 40.0)


@pytest.mark.parametrize("name", SLIDING)
@pytest.mark.parametrize("plane,heading", [(ss.FLAT, 0.0), (SLOPED, 1.0), (SLOPED, -2.3)])
@pytest.mark.parametrize("vel", [(0.0, 0.0, 2.0), (0.4, -0.3, 1.2), (-0.5, 0.35, -0.8)])
def test_held_wheels_slide_at_the_coulomb_force_of_each_contact(p3at, name, plane, heading,
                                                                 vel):
    """Wheels held (u = 0), the body sliding and spinning: every contact's slip is
    ``(vx − wz yᵢ, vy + wz xᵢ)`` (a ≠ b on the preset: 0.138 vs 0.122 m, so front and rear
    slide at different lateral speeds), its force the Coulomb force on the friction ellipse
    (lengthwise µx = µ of the tyre, sideways µy, the lateral µ of ``[contact]`` for the
    anisotropic law; for the shear-displacement law that force times its saturation
    ``1 − (1 − e^(−q))/q``, ``q = |s| l/(K v_min)`` ≈ 10³ at the held rims' ``u = 0``, so
    within 0.1 % of it), its load the product split with the transfer the forces cause, on a
    plane at a general uphill azimuth and heading (normal load ``m g cos α``). The
    accelerations are the planar body's equations of motion with Izz (0.4101 kg m², not Ixx
    0.1961); ``(0, 0, 2)`` is a held-wheel spin, which decays at the Coulomb moment
    ``Σ µNᵢ |rᵢ|`` over Izz on flat ground (isotropic friction). Locked wheels do not roll,
    so the brakes' torque is ``r X_side`` (no rolling resistance); the outputs report rims
    at 0, slips ``vx ∓ wz t/2``, no motor current (NaN) and no PI integral running."""
    model, v, p, mux, muy = variant(p3at, name, plane)
    gb = gravity_body(plane, heading)
    n, f = sliding(v, gb, *vel, (0.0, 0.0), mux, muy, shear=name == "slip-shear")
    dy, out = model.rhs(state(model, v, heading, *vel), 0.0, 0.0, HOLD, p)
    o = named(out)
    close(wheel(o, "N"), n, ABS_N)
    assert o["min_load_ratio"] == pytest.approx(min(wheel(o, "N")) / -(v.mass.mass * gb[2]),
                                              rel=REL)  # nothing lifts: raw = clipped
    close(wheel(o, "Fx"), f[0], ABS_N)
    close(wheel(o, "Fy"), f[1], ABS_N)
    assert sum(wheel(o, "N")) == pytest.approx(v.mass.mass * G * math.cos(plane.slope), rel=REL)
    close(dy[3:6], accelerations(v, gb, *vel, f[0], f[1]), ABS_A)
    if vel[:2] == (0.0, 0.0) and plane is ss.FLAT and mux == muy:
        x, y = geometry(v)
        moment = -math.copysign(1.0, vel[2]) * mux * (n * np.hypot(x, y)).sum()
        assert dy[5] == pytest.approx(moment / v.mass.izz, rel=REL)
    r = v.geometry.wheel_radius
    assert o["tau_left"] == pytest.approx(r * (f[0][0] + f[0][2]), rel=REL, abs=ABS_N)
    assert o["tau_right"] == pytest.approx(r * (f[0][1] + f[0][3]), rel=REL, abs=ABS_N)
    assert o["stuck"] == 0.0
    assert (o["rim_left"], o["rim_right"]) == (0.0, 0.0)
    ht = v.geometry.track / 2
    assert o["slip_left"] == pytest.approx(vel[0] - vel[2] * ht, rel=1e-15)
    assert o["slip_right"] == pytest.approx(vel[0] + vel[2] * ht, rel=1e-15)
    assert math.isnan(o["current_left"]) and math.isnan(o["current_right"])  # no motor runs
    # held: the rims do not accelerate and no PI integral runs
    assert tuple(dy[6:]) == ((0.0,) * 6 if model is slip else (0.0, 0.0))  # rims, PI, dig-in


@pytest.mark.parametrize("name", VARIANTS)
def test_default_load_iterations_are_within_a_thousandth(p3at, name):
    """The default fixed-point passes of the sliding loads (a numerical setting) leave the
    loads of a held-wheel spin on the 12° plane within 1e-3 of the converged ones (``contact``
    promises a stop at 1e-12 g). Found by this test: the former default of 6 passes stopped
    0.9-1.7 % short there (contraction 0.55-0.7 a pass, 30-50 passes to the stop); 60 passes
    reach it, and the published figures move under 5e-4."""
    model, v, p, _, _ = variant(p3at, name, SLOPED)
    y = state(model, v, 1.0, 0.0, 0.0, 2.0)
    default = model.params(v, SLOPED)
    n = wheel(named(model.rhs(y, 0.0, 0.0, HOLD, p)[1]), "N")
    n6 = wheel(named(model.rhs(y, 0.0, 0.0, HOLD, default)[1]), "N")
    np.testing.assert_allclose(n6, n, rtol=1e-3)


@pytest.mark.parametrize("name", SLIDING)
def test_sliding_loads_converge_quadratically(p3at, name):
    """The sliding loads' fixed point ``A = Σ Nᵢ(A) fᵢ/m`` is solved by Newton steps on the
    product split (bilinear in ``A``, contact module): from the static split, a held-wheel
    spin on the 12° plane is converged to round-off in three passes (one pass leaves about
    5e-4 of the loads, asserted above 1e-4; Newton squares that to 1e-9 and then 1e-18),
    where plain substitution, contracting by 0.55–0.7 a pass, would keep 0.3–0.5 of the
    one-pass error two passes later, over 3e-5 of the loads. Tolerance 1e-12 relative: a
    thousand round-offs, and under 1e-7 of what a first-order step would leave."""
    model, v, p, _, _ = variant(p3at, name, SLOPED)
    y = state(model, v, 1.0, 0.0, 0.0, 2.0)
    n = wheel(named(model.rhs(y, 0.0, 0.0, HOLD, p)[1]), "N")
    few = model.params(v, SLOPED, ss.ModelOptions(load_iterations=3))
    one = model.params(v, SLOPED, ss.ModelOptions(load_iterations=1))
    np.testing.assert_allclose(wheel(named(model.rhs(y, 0.0, 0.0, HOLD, few)[1]), "N"), n,
                               rtol=1e-12)
    first = wheel(named(model.rhs(y, 0.0, 0.0, HOLD, one)[1]), "N")
    assert np.abs(first - n).max() > 1e-4 * n.max()  # the first pass is not yet there


@pytest.mark.parametrize("name", VARIANTS)
@pytest.mark.parametrize("heading", [0.0, 1.0, 2.0, -2.6])
def test_held_wheels_hold_a_robot_at_rest_on_a_slope(p3at, name, heading):
    """Wheels held, at rest on 10° rising towards azimuth 0.7 rad, below every friction angle
    (tan 10° = 0.18 < µ): static friction holds, so the accelerations vanish, the tyre forces
    cancel the in-plane gravity (ΣFx = −m g_x, ΣFy = −m g_y) with no net moment about the CG,
    the loads are the static split (A = −g_B: m g cos α in total, front/rear and left/right
    shifted by the slope's components), and each side's and axle's force sums are shared by
    their two contacts in proportion to the loads (thesis 3.1.1)."""
    plane = ss.Plane.from_degrees(10.0, math.degrees(0.7))
    model, v, p, mux, muy = variant(p3at, name, plane)
    gb = gravity_body(plane, heading)
    dy, out = model.rhs(state(model, v, heading, 0.0, 0.0, 0.0), 0.0, 0.0, HOLD, p)
    o = named(out)
    m = v.mass.mass
    n, fx, fy = wheel(o, "N"), wheel(o, "Fx"), wheel(o, "Fy")
    assert o["stuck"] == 1.0
    close(dy[3:6], (0.0, 0.0, 0.0), ABS_A)
    close(n, loads(v, gb, -gb[0], -gb[1]), ABS_N)
    assert o["min_load_ratio"] == pytest.approx(min(wheel(o, "N")) / -(v.mass.mass * gb[2]),
                                              rel=REL)  # nothing lifts: raw = clipped
    assert fx.sum() == pytest.approx(-m * gb[0], rel=REL)
    assert fy.sum() == pytest.approx(-m * gb[1], rel=REL)
    x, y = geometry(v)
    assert (x * fy - y * fx).sum() == pytest.approx(0.0, abs=ABS_N)
    assert fx[0] / fx[2] == pytest.approx(n[0] / n[2], rel=REL)  # left side, like the loads
    assert fx[1] / fx[3] == pytest.approx(n[1] / n[3], rel=REL)
    assert fy[0] / fy[1] == pytest.approx(n[0] / n[1], rel=REL)  # front axle
    assert fy[2] / fy[3] == pytest.approx(n[2] / n[3], rel=REL)
    assert np.all(np.hypot(fx / mux, fy / muy) <= n)  # within each friction set


# ---- free wheels on a slope (coulomb: massless wheels, exact stick) -------------------------

@pytest.mark.parametrize("slope_deg,delta,holds", [
    (20.0, 1.5, True),     # |g_x| = g sin 20° cos 1.5 = 0.024 g < fr g cos 20° = 0.040 g
    (20.0, 1.0, False),    # g_x = −0.18 g: rolls backwards against fr g cos α
    (15.0, -2.2, False),   # g_x = +0.15 g: rolls forwards, across a roll slope
])
def test_free_wheels_parked_on_a_slope_hold_or_roll_against_rolling_resistance(
        p3at, slope_deg, delta, holds):
    """Coulomb model, free wheels, no torque, at rest on a plane at a general azimuth (0.4 rad)
    and heading (δ from uphill): the contacts stick laterally (|g_y| < µ g cos α), so
    ``v̇y = ẇz = 0``; lengthwise the wheels stand still while the downhill component g_x is
    within the static rolling resistance ``fr g cos α``, otherwise they roll at
    ``v̇x = g_x − sign(g_x) fr g cos α``, each side resisted by ``fr N_side`` of its own
    load (``X_side = −sign(g_x) fr N_side``, massless wheels, no torque). Loads: the split
    with ``A = (v̇x − g_x, −g_y)``."""
    plane = ss.Plane(math.radians(slope_deg), 0.4)
    heading = 0.4 + delta
    v, fr = p3at, p3at.tyre.rolling_resistance
    p = coulomb.params(v, plane)
    gb = gravity_body(plane, heading)
    dy, out = coulomb.rhs(state(coulomb, v, heading, 0.0, 0.0, 0.0), 0.0, 0.0, TORQUE, p)
    o = named(out)
    n, fx, fy = wheel(o, "N"), wheel(o, "Fx"), wheel(o, "Fy")
    m = v.mass.mass
    assert o["stuck"] == 1.0
    assert abs(gb[1]) < v.tyre.friction_coefficient * -gb[2]  # laterally within friction
    dvx = 0.0 if holds else gb[0] - math.copysign(fr * -gb[2], gb[0])
    close(dy[3:6], (dvx, 0.0, 0.0), ABS_A)
    close(n, loads(v, gb, dvx - gb[0], -gb[1]), ABS_N)
    assert o["min_load_ratio"] == pytest.approx(min(wheel(o, "N")) / -(v.mass.mass * gb[2]),
                                              rel=REL)  # nothing lifts: raw = clipped
    assert fy.sum() == pytest.approx(-m * gb[1], rel=REL)
    x, y = geometry(v)
    assert (x * fy - y * fx).sum() == pytest.approx(0.0, abs=ABS_N)
    if holds:
        assert fx.sum() == pytest.approx(-m * gb[0], rel=REL)
        assert abs(fx[0] + fx[2]) <= fr * (n[0] + n[2])  # static rolling resistance
        assert abs(fx[1] + fx[3]) <= fr * (n[1] + n[3])
    else:
        s = -math.copysign(fr, gb[0])
        assert fx[0] + fx[2] == pytest.approx(s * (n[0] + n[2]), rel=REL)
        assert fx[1] + fx[3] == pytest.approx(s * (n[1] + n[3]), rel=REL)
        assert n[0] + n[2] != pytest.approx(n[1] + n[3], rel=0.05)  # the sides' loads differ


@pytest.mark.parametrize("plane,heading,tau", [
    (ss.FLAT, 0.0, 3.0),
    (ss.FLAT, 0.0, -2.0),
    (ss.Plane.from_degrees(8.0, 30.0), 2.0, 3.0),   # climbing obliquely, left side downhill
    (ss.Plane.from_degrees(8.0, 30.0), -0.6, 1.0),  # descending obliquely, right downhill
])
def test_coulomb_rolls_under_torque_with_each_sides_rolling_resistance(p3at, plane, heading,
                                                                       tau):
    """Coulomb model rolling straight at 0.5 m/s with τ per side, far below the friction
    limit: no slip (the thesis's rolling, rim speed = vx), lateral stick (``v̇y = ẇz = 0``,
    ``ΣFy = −m g_y``, no net moment), ``m v̇x = 2τ/r − fr W_n + m g_x``; each side's tyre
    force is its torque less the rolling resistance on its own load,
    ``X_side = τ/r − fr N_side`` (on the roll slope the two sides' loads differ by 10 % and
    more); loads from ``A = (v̇x − g_x, −g_y)``: longitudinal transfer ``h m A_x/L``."""
    v = p3at
    p = coulomb.params(v, plane)
    gb = gravity_body(plane, heading)
    m, r, fr = v.mass.mass, v.geometry.wheel_radius, v.tyre.rolling_resistance
    dy, out = coulomb.rhs(state(coulomb, v, heading, 0.5, 0.0, 0.0), tau, tau, TORQUE, p)
    o = named(out)
    n, fx, fy = wheel(o, "N"), wheel(o, "Fx"), wheel(o, "Fy")
    wn = -m * gb[2]
    dvx = (2 * tau / r - fr * wn) / m + gb[0]
    assert o["stuck"] == 1.0 and o["rim_left"] == o["rim_right"] == 0.5
    assert (o["tau_left"], o["tau_right"]) == (tau, tau)  # within the envelope τ_max (1 − v/v₀)
    close(dy[3:6], (dvx, 0.0, 0.0), ABS_A)
    close(n, loads(v, gb, dvx - gb[0], -gb[1]), ABS_N)
    assert o["min_load_ratio"] == pytest.approx(min(wheel(o, "N")) / -(v.mass.mass * gb[2]),
                                              rel=REL)  # nothing lifts: raw = clipped
    assert fx[0] + fx[2] == pytest.approx(tau / r - fr * (n[0] + n[2]), rel=REL)
    assert fx[1] + fx[3] == pytest.approx(tau / r - fr * (n[1] + n[3]), rel=REL)
    assert fy.sum() == pytest.approx(-m * gb[1], rel=REL, abs=ABS_N)
    x, y = geometry(v)
    assert (x * fy - y * fx).sum() == pytest.approx(0.0, abs=ABS_N)
    if plane is not ss.FLAT:
        assert abs(n[0] + n[2] - n[1] - n[3]) > 0.1 * (n[0] + n[2])


@pytest.mark.parametrize("vx,expected", [(0.0, 10.0), (0.5, 5.0), (1.0, 0.0), (1.2, -2.0)])
def test_coulomb_drive_is_the_thesis_envelope(p3at, vx, expected):
    """The thesis's torque controller (1.5.1): a command above the envelope delivers
    ``τ_max (1 − v/v₀)`` (τ_max = 10 N·m, v₀ = 1 m/s): the stall torque at rest, half at
    0.5 m/s, none at the no-load speed, braking beyond it. The wheels roll (stuck: at rest
    10 N·m a side puts the front axle almost off the ground, 3 N each, and the rear side's
    85.5 N stays within µ N_rear-side = 87 N), so the envelope is read at ``u = vx``."""
    p = coulomb.params(p3at, ss.FLAT)
    _dy, out = coulomb.rhs(state(coulomb, p3at, 0.0, vx, 0.0, 0.0), 100.0, 100.0, TORQUE, p)
    o = named(out)
    assert o["stuck"] == 1.0 and o["rim_left"] == vx
    assert o["tau_left"] == pytest.approx(expected, rel=REL, abs=1e-12)
    assert o["tau_right"] == pytest.approx(expected, rel=REL, abs=1e-12)


# ---- traction saturation: friction-limited acceleration --------------------------------------

def test_coulomb_traction_saturates_at_mu_g(p3at):
    """Coulomb model, CG lowered (:func:`low_cg`), a 30 N·m envelope with v₀ = 5 m/s and the
    full command, robot rolling at 0.2 m/s on flat ground: 30 N·m/r = 279 N a side exceeds
    µ N_side (89 N), so the massless wheels spin until the envelope passes what the side can:
    ``τ_max (1 − u/v₀)/r = (µ + fr) N_side``, ``N_side = W/2``, hence
    ``u = v₀ (1 − r (µ + fr) W/(2 τ_max))``. Every contact slides lengthwise at its full
    ``µ Nᵢ``, so ``v̇x = µ g`` (traction limited by friction; rolling resistance acts on the
    wheels, not the body) and the loads shift rearwards by ``h m µ g/L``."""
    v = low_cg(p3at).with_changes(**{"drive.max_side_torque": 30.0, "drive.no_load_speed": 5.0})
    p = coulomb.params(v, ss.FLAT)
    mu, fr, r = v.tyre.friction_coefficient, v.tyre.rolling_resistance, v.geometry.wheel_radius
    w = v.mass.mass * G
    dy, out = coulomb.rhs(state(coulomb, v, 0.0, 0.2, 0.0, 0.0), 30.0, 30.0, TORQUE, p)
    o = named(out)
    n = loads(v, gravity_body(ss.FLAT, 0.0), mu * G, 0.0)
    u = 5.0 * (1 - r * (mu + fr) * w / (2 * 30.0))
    assert o["stuck"] == 0.0
    close(wheel(o, "N"), n, ABS_N)
    close(wheel(o, "Fx"), mu * n, ABS_N)
    close(dy[3:6], (mu * G, 0.0, 0.0), ABS_A)
    assert o["rim_left"] == pytest.approx(u, rel=REL) and o["rim_right"] == pytest.approx(u,
                                                                                        rel=REL)
    assert o["tau_left"] == pytest.approx(r * (mu + fr) * w / 2, rel=REL)


def motor_line(mo, r, rim):
    """Current (A) and side torque (N·m) of the drive on its voltage line at rim speed ``rim``
    (m/s): ``i = (V − Kt G ω)/R``, ``τ = n Kt G i``, ``ω = rim/r``."""
    ktg = mo.torque_constant * mo.gear_ratio
    current = (mo.battery_voltage - ktg * rim / r) / mo.winding_resistance
    return current, mo.motors_per_side * ktg * current


@pytest.mark.parametrize("name", ["slip-circle", "slip-anisotropic"])
def test_slip_spinning_wheels_pull_at_mu_g(p3at, name):
    """Slip model, flat ground, CG lowered (:func:`low_cg`), wheels spinning at 1 m/s under
    a 5 N·m command with the body at 0.5 m/s: every contact slides lengthwise only, at its
    full ``µ Nᵢ`` with the tyre's µ (0.506) whatever the law (the lateral µ acts sideways
    only), so ``v̇x = µ g`` (traction limited by friction) and the loads shift rearwards by
    ``h m µ g/L``. The motor is on its voltage line at ω = 1/r: current
    ``(V − Kt G ω)/R`` (0.56 A, under the controller's 2.8 A), torque ``n Kt G`` times it.
    The wheels: ``j u̇ = τ/r − µ N_side − fr N_side``, ``j = J/r²``."""
    model, v, p, _mux, _muy = variant(low_cg(p3at), name)
    mo, r, fr = v.motor, v.geometry.wheel_radius, v.tyre.rolling_resistance
    mu = v.tyre.friction_coefficient
    dy, out = model.rhs(state(model, v, 0.0, 0.5, 0.0, 0.0, rims=(1.0, 1.0)), 5.0, 5.0,
                        TORQUE, p)
    o = named(out)
    n = loads(v, gravity_body(ss.FLAT, 0.0), mu * G, 0.0)
    close(wheel(o, "N"), n, ABS_N)
    close(wheel(o, "Fx"), mu * n, ABS_N)
    close(wheel(o, "Fy"), 0.0, ABS_N)
    close(dy[3:6], (mu * G, 0.0, 0.0), ABS_A)
    current, tau = motor_line(mo, r, 1.0)
    assert o["current_left"] == pytest.approx(current, rel=REL)
    assert o["tau_left"] == pytest.approx(tau, rel=REL)
    j = mo.side_inertia / r**2
    du = (tau / r - (mu + fr) * (n[0] + n[2])) / j
    assert dy[6] * r == pytest.approx(du, rel=REL)
    assert dy[7] * r == pytest.approx(du, rel=REL)


@pytest.mark.parametrize("name", ["slip-circle", "slip-anisotropic", "slip-shear"])
@pytest.mark.parametrize("heading,vel", [(1.9, (0.5, 0.3, 0.4)), (-1.2, (0.2, -0.25, -0.6))])
def test_slip_wheels_spin_against_their_own_sides_load(p3at, name, heading, vel):
    """Slip model on a 15° plane (uphill azimuth 0), the body sliding sideways and turning
    while the rims spin (left 1.2 m/s under 4 N·m, right 0.9 m/s under 2 N·m): the contacts
    slide (forces and loads as in the held-wheel test, with the rims' speeds in the slip),
    the lateral forces shift load to one side (the shear-displacement law at each contact's
    own side's rim speed: ``q = |s| l/(K √(u² + v_min²))`` ≈ 20–40 here, a saturation of
    0.95–0.98, so a rim speed or slip taken from the wheel on the other side moves the force
    by 0.1 % and more), and each side's wheels obey
    ``j u̇ = τ_side/r − X_side − fr N_side`` with its own side's tyre forces and load
    (the two sides' loads differ by 10 % and more); the drive torque on the voltage line or
    the command, whichever is less."""
    plane = ss.Plane.from_degrees(15.0, 0.0)
    model, v, p, mux, muy = variant(p3at, name, plane)
    gb = gravity_body(plane, heading)
    mo, r, fr = v.motor, v.geometry.wheel_radius, v.tyre.rolling_resistance
    rims, cmds = (1.2, 0.9), (4.0, 2.0)
    n, f = sliding(v, gb, *vel, rims, mux, muy, shear=name == "slip-shear")
    dy, out = model.rhs(state(model, v, heading, *vel, rims=rims), *cmds, TORQUE, p)
    o = named(out)
    close(wheel(o, "N"), n, ABS_N)
    close(wheel(o, "Fx"), f[0], ABS_N)
    close(wheel(o, "Fy"), f[1], ABS_N)
    close(dy[3:6], accelerations(v, gb, *vel, f[0], f[1]), ABS_A)
    j = mo.side_inertia / r**2
    for k, (w1, w2) in ((0, (0, 2)), (1, (1, 3))):
        tau = min(cmds[k], motor_line(mo, r, rims[k])[1])
        assert o[("tau_left", "tau_right")[k]] == pytest.approx(tau, rel=REL)
        du = (tau / r - f[0][w1] - f[0][w2] - fr * (n[w1] + n[w2])) / j
        assert dy[6 + k] * r == pytest.approx(du, rel=REL)
    assert abs(n[0] + n[2] - n[1] - n[3]) > 0.1 * min(n[0] + n[2], n[1] + n[3])


# ---- prescribed rim speeds: the torque the wheels need ---------------------------------------

@pytest.mark.parametrize("name", VARIANTS)
def test_prescribed_speed_needs_each_sides_rolling_resistance(p3at, name):
    """Rims prescribed at 0.4 m/s, the robot rolling with them across a 15° roll slope at a
    general heading: the contacts stick (ΣF = −m g_B in plane, no moment, v̇ = 0), and each
    side's wheels need ``τ_side = r (X_side + fr N_side)``, the rolling resistance on the
    side's own load (the downhill side carries 30 % more)."""
    plane = ss.Plane.from_degrees(15.0, 10.0)
    heading = math.radians(10.0) + 1.4
    model, v, p, _mux, _muy = variant(p3at, name, plane)
    gb = gravity_body(plane, heading)
    m, r, fr = v.mass.mass, v.geometry.wheel_radius, v.tyre.rolling_resistance
    dy, out = model.rhs(state(model, v, heading, 0.4, 0.0, 0.0, rims=(0.4, 0.4)), 0.4, 0.4,
                        SPEED, p)
    o = named(out)
    n, fx, fy = wheel(o, "N"), wheel(o, "Fx"), wheel(o, "Fy")
    assert o["stuck"] == 1.0
    close(dy[3:6], (0.0, 0.0, 0.0), ABS_A)
    close(n, loads(v, gb, -gb[0], -gb[1]), ABS_N)
    assert o["min_load_ratio"] == pytest.approx(min(wheel(o, "N")) / -(v.mass.mass * gb[2]),
                                              rel=REL)  # nothing lifts: raw = clipped
    assert fx.sum() == pytest.approx(-m * gb[0], rel=REL)
    assert fy.sum() == pytest.approx(-m * gb[1], rel=REL)
    assert o["tau_left"] == pytest.approx(r * (fx[0] + fx[2] + fr * (n[0] + n[2])), rel=REL)
    assert o["tau_right"] == pytest.approx(r * (fx[1] + fx[3] + fr * (n[1] + n[3])), rel=REL)
    assert (n[0] + n[2]) / (n[1] + n[3]) > 1.3  # heading 1.4 rad from uphill: left downhill


# ---- the motor and the PI loop ----------------------------------------------------------------

def test_slip_motor_stall_torque_and_no_load_speed(p3at):
    """The DC drive on its voltage limit (current limit lifted to 100 A): at rest the side
    torque is the stall torque ``τ_s = n Kt G V/R`` (11.4 N·m), at rim speed ``u`` it falls
    on the line ``τ_s (1 − ω/ω₀)``, and at the no-load speed ``ω₀ = V/(Kt G)`` (10.3 rad/s,
    1.1 m/s of rim) no current flows and no torque is delivered."""
    v = p3at.with_changes(**{"motor.current_limit": 100.0})
    p = slip.params(v, ss.FLAT)
    mo, r = v.motor, v.geometry.wheel_radius
    ktg = mo.torque_constant * mo.gear_ratio
    stall = mo.motors_per_side * ktg * mo.battery_voltage / mo.winding_resistance
    w0 = mo.battery_voltage / ktg
    for omega in (0.0, 0.3 * w0, w0):
        y = state(slip, v, 0.0, omega * r, 0.0, 0.0, rims=(omega * r, omega * r))
        o = named(slip.rhs(y, 1000.0, 1000.0, TORQUE, p)[1])
        assert o["tau_left"] == pytest.approx(stall * (1 - omega / w0), rel=REL, abs=1e-12)
        assert o["current_left"] == pytest.approx(
            mo.battery_voltage / mo.winding_resistance * (1 - omega / w0), rel=REL, abs=1e-12)


@pytest.mark.parametrize("cmd,integral,rim,saturated", [
    (0.1, 0.0, 0.0, False),    # τ* = 2 N·m: passes
    (0.35, 0.004, 0.3, False),  # τ* = 1.24 N·m: passes at speed
    (2.0, 0.01, 0.0, True),    # τ* = 40.6 N·m: the 5.7 A current limit, 10.04 N·m
    (-2.0, -0.2, 0.3, True),   # τ* = −52 N·m: the current limit backwards
])
def test_slip_pi_law_and_its_back_calculation_anti_windup(p3at, cmd, integral, rim, saturated):
    """The PI wheel-speed loop (Yu et al. 2010) with back-calculation anti-windup (Åström &
    Hägglund 2006, 3.5): error ``e = u* − u``, wanted ``τ* = kp e + ki I``, delivered τ (the
    motor's limits: ``n Kt G min(i_max, (V − Kt G ω)/R)`` forwards, ``−n Kt G i_max``
    backwards here), integral rate ``İ = e + (τ − τ*)/kp``: ``e`` exactly while the drive
    passes the command, pulled back by the saturation's excess otherwise. Robot rolling with
    its rims (u = vx)."""
    p = slip.params(p3at, ss.FLAT)
    mo, r = p3at.motor, p3at.geometry.wheel_radius
    y = state(slip, p3at, 0.0, rim, 0.0, 0.0, rims=(rim, rim), integrals=(integral, integral))
    dy, out = slip.rhs(y, cmd, cmd, PID, p)
    o = named(out)
    e = cmd - rim
    wanted = mo.speed_kp * e + mo.speed_ki * integral
    ktg = mo.torque_constant * mo.gear_ratio
    if saturated:
        i = mo.current_limit if wanted > 0 else -mo.current_limit
        i = min(i, (mo.battery_voltage - ktg * rim / r) / mo.winding_resistance)
        tau = mo.motors_per_side * ktg * i
    else:
        tau = wanted
    assert o["tau_left"] == pytest.approx(tau, rel=REL)
    assert dy[8] == pytest.approx(e + (tau - wanted) / mo.speed_kp, rel=REL)
    assert dy[9] == dy[8]
    if not saturated:
        assert dy[8] == pytest.approx(e, rel=1e-12)


def test_coulomb_pi_law_through_the_envelope(p3at):
    """The same PI law drives the coulomb model's envelope: rolling at 0.5 m/s, command
    0.6 m/s, integral 0.2 m: ``τ* = 20·0.1 + 60·0.2 = 14`` N·m above the envelope's
    ``10 (1 − 0.5) = 5`` N·m, so τ = 5 N·m (within the friction limit: the wheels roll) and
    ``İ = 0.1 + (5 − 14)/20 = −0.35`` m/s."""
    p = coulomb.params(p3at, ss.FLAT)
    y = state(coulomb, p3at, 0.0, 0.5, 0.0, 0.0, integrals=(0.2, 0.2))
    dy, out = coulomb.rhs(y, 0.6, 0.6, PID, p)
    o = named(out)
    assert o["stuck"] == 1.0 and o["tau_left"] == pytest.approx(5.0, rel=REL)
    assert dy[6] == pytest.approx(0.1 + (5.0 - 14.0) / 20.0, rel=REL)


# ---- coulomb: the massless wheels' rim speed while the contacts slide ------------------------

def circle_side(u, vxs, vyf, vyr, nf, nr, mu):
    """Lengthwise Coulomb forces of a side's two sliding contacts at rim speed ``u``
    (``−µN (vxs − u)/|s|``) and their lateral ones, front then rear."""
    sf, sr = np.hypot(vxs - u, vyf), np.hypot(vxs - u, vyr)
    return (-mu * nf * (vxs - u) / sf, -mu * nr * (vxs - u) / sr, -mu * nf * vyf / sf,
            -mu * nr * vyr / sr)


@pytest.mark.parametrize("vel,cmds", [((0.0, 0.0, 2.0), (0.0, 0.0)),
                                      ((0.4, -0.3, 1.2), (2.0, 6.0)),
                                      ((-0.3, 0.25, -1.5), (-3.0, 1.0))])
def test_coulomb_rim_speed_balances_each_sides_torque_while_sliding(p3at, vel, cmds):
    """Coulomb model, free massless wheels, the contacts sliding sideways (a spin or a skid):
    each side's rim speed ``u`` is where the drive balances its tyre forces and rolling
    resistance, ``τ_env(u)/r = Σ_side Fxᵢ(u) + fr N_side sign(u)`` with the friction circle's
    ``Fxᵢ = −µNᵢ (v_side − u)/|sᵢ|`` (v_side = vx ∓ wz t/2) and the envelope
    ``min(cmd, τ_max (1 − u/v₀))`` for a positive command (``max(cmd, −τ_max (1 + u/v₀))``
    for a negative one). The forces at that ``u``, the loads (product split with the
    transfer) and the body's equations of motion follow. Residual tolerance 1e-8 N: the
    root is found to 1e-10 N or 1e-12 m/s."""
    model, v, p, mu, _ = variant(p3at, "coulomb")
    gb = gravity_body(ss.FLAT, 0.0)
    vx, vy, wz = vel
    dy, out = model.rhs(state(model, v, 0.0, *vel), *cmds, TORQUE, p)
    o = named(out)
    n, fx, fy = wheel(o, "N"), wheel(o, "Fx"), wheel(o, "Fy")
    x, y = geometry(v)
    r, fr = v.geometry.wheel_radius, v.tyre.rolling_resistance
    tmax, v0 = v.drive.max_side_torque, v.drive.no_load_speed
    for k, (w1, w2) in ((0, (0, 2)), (1, (1, 3))):
        u = o[("rim_left", "rim_right")[k]]
        vxs = vx - wz * y[w1]
        env = (min(cmds[k], tmax * (1 - u / v0)) if cmds[k] >= 0
               else max(cmds[k], -tmax * (1 + u / v0)))
        f1, f2, g1, g2 = circle_side(u, vxs, vy + wz * x[w1], vy + wz * x[w2], n[w1], n[w2],
                                     mu)
        assert env / r - f1 - f2 - fr * (n[w1] + n[w2]) * math.copysign(1.0, u) == (
            pytest.approx(0.0, abs=1e-8))
        assert o[("tau_left", "tau_right")[k]] == pytest.approx(env, rel=REL, abs=1e-12)
        close((fx[w1], fx[w2], fy[w1], fy[w2]), (f1, f2, g1, g2), ABS_N)
        assert abs(u) > 1e-3  # the wheels turn
    m = v.mass.mass
    close(n, loads(v, gb, fx.sum() / m, fy.sum() / m), ABS_N)
    close(dy[3:6], accelerations(v, gb, *vel, fx, fy), ABS_A)


@pytest.mark.parametrize("cmds,integrals", [((0.5, 0.2), (0.01, -0.02)),
                                             ((-0.4, 0.3), (-0.05, 0.1))])
def test_coulomb_pi_drive_balances_each_sliding_side(p3at, cmds, integrals):
    """Coulomb model under the PI speed loop, the contacts sliding (the body at
    ``(0.4, −0.3, 1.2)``): each massless side's rim speed ``u`` is where the PI torque
    through the envelope balances the side's tyre forces and rolling resistance,
    ``τ(u)/r = Σ_side Fxᵢ(u) + fr N_side sign(u)``, with ``τ* = kp (u* − u) + ki I`` and
    ``τ = min(τ*, τ_max (1 − u/v₀))`` for ``τ* ≥ 0`` (``max(τ*, −τ_max (1 + u/v₀))``
    below), the friction circle's ``Fxᵢ`` as in the torque test above; the integral runs at
    ``İ = (u* − u) + (τ − τ*)/kp`` (back-calculation). Residual 1e-8 N: the root is found to
    1e-10 N or 1e-12 m/s."""
    model, v, p, mu, _ = variant(p3at, "coulomb")
    vx, vy, wz = 0.4, -0.3, 1.2
    dy, out = model.rhs(state(model, v, 0.0, vx, vy, wz, integrals=integrals), *cmds, PID, p)
    o = named(out)
    n = wheel(o, "N")
    x, y = geometry(v)
    r, fr = v.geometry.wheel_radius, v.tyre.rolling_resistance
    tmax, v0 = v.drive.max_side_torque, v.drive.no_load_speed
    kp, ki = v.motor.speed_kp, v.motor.speed_ki
    for k, (w1, w2) in ((0, (0, 2)), (1, (1, 3))):
        u = o[("rim_left", "rim_right")[k]]
        wanted = kp * (cmds[k] - u) + ki * integrals[k]
        tau = (min(wanted, tmax * (1 - u / v0)) if wanted >= 0
               else max(wanted, -tmax * (1 + u / v0)))
        f1, f2, _, _ = circle_side(u, vx - wz * y[w1], vy + wz * x[w1], vy + wz * x[w2],
                                   n[w1], n[w2], mu)
        assert tau / r - f1 - f2 - fr * (n[w1] + n[w2]) * math.copysign(1.0, u) == (
            pytest.approx(0.0, abs=1e-8))
        assert o[("tau_left", "tau_right")[k]] == pytest.approx(tau, rel=REL, abs=1e-12)
        assert dy[6 + k] == pytest.approx(cmds[k] - u + (tau - wanted) / kp, rel=REL,
                                          abs=1e-12)
        assert abs(u) > 1e-3  # the wheels turn
    assert o["stuck"] == 0.0


@pytest.mark.parametrize("vx", [0.0, 0.02, -0.015])
def test_coulomb_free_wheels_stand_still_while_their_contacts_skid_sideways(p3at, vx):
    """Coulomb model, no torque, the body skidding sideways at 0.3 m/s with a small lengthwise
    speed: at rest the wheels' rolling resistance is static, up to ``fr N_side``; the contacts'
    lengthwise pull ``µ N vx/|s|`` (at most 0.067 µN = 0.034 N per newton, under fr = 0.043)
    cannot turn them, so the rims stand still (Karnopp on the rotation), each contact's slip
    is the body's velocity and its force the full ``−µ N s/|s|``."""
    model, v, p, mu, _ = variant(p3at, "coulomb")
    gb = gravity_body(ss.FLAT, 0.0)
    vel = (vx, 0.3, 0.0)
    dy, out = model.rhs(state(model, v, 0.0, *vel), 0.0, 0.0, TORQUE, p)
    o = named(out)
    n, f = sliding(v, gb, *vel, (0.0, 0.0), mu, mu) if vx else (None, None)
    assert o["rim_left"] == 0.0 and o["rim_right"] == 0.0
    assert o["stuck"] == 0.0
    if vx:
        close(wheel(o, "N"), n, ABS_N)
        close(wheel(o, "Fx"), f[0], ABS_N)
        close(wheel(o, "Fy"), f[1], ABS_N)
        close(dy[3:6], accelerations(v, gb, *vel, f[0], f[1]), ABS_A)
    else:
        close(wheel(o, "Fx"), 0.0, ABS_N)
        close(wheel(o, "Fy"), -mu * wheel(o, "N"), ABS_N)


def sigma(v, eps):
    """The regularised sign (friction module): ``1.5 s − 0.5 s³``, ``s = v/ε``, inside ε."""
    s = min(max(v / eps, -1.0), 1.0)
    return 1.5 * s - 0.5 * s**3


@pytest.mark.parametrize("tau,w", [(0.2, 0.5), (-0.3, -0.6)])
def test_coulomb_side_with_one_contact_inside_the_band_is_held_by_static_rolling(p3at, tau, w):
    """Coulomb model, the body turning at ``w`` rad/s about a point under the left front
    wheel (``vx = w t/2``, ``vy = −w a``, so at rest rims that wheel's slip is zero and the
    left rear's ``(0, −w L)`` is far outside ε), a small torque on the left (``|τ|/r`` under
    the side's static rolling resistance ``fr N_L``), none on the right. At ``u = 0`` the
    side's contacts pass no longitudinal force (their slips have no x component), so the
    wheel's balance needs ``ρ = τ/r``, within ``fr N_L``: Coulomb's static rolling resistance
    holds the wheels still, whatever the contacts' slip speeds. (The rolling stick was once
    tried only where both contacts slid beyond ε; with one inside, the side crept at a rim
    speed inside ε on the smoothed rolling resistance, and the rim jumped between that creep
    and 0 where a contact's slip crossed ε: a stall, issue 25.) The left contacts' forces are
    the regularised circle's at ``u = 0`` (no x component; round-off only)."""
    model, v, p, _, _ = variant(p3at, "coulomb")
    x, y = geometry(v)
    a, ht = x[0], y[0]
    vx, vy, wz = w * ht, -w * a, w
    _dy, out = model.rhs(state(model, v, 0.0, vx, vy, wz), tau, 0.0, TORQUE, p)
    o = named(out)
    n, fx = wheel(o, "N"), wheel(o, "Fx")
    r, fr = v.geometry.wheel_radius, v.tyre.rolling_resistance
    assert abs(tau) / r < fr * (n[0] + n[2])  # the static rolling resistance can hold it
    assert o["rim_left"] == 0.0
    assert fx[0] == pytest.approx(0.0, abs=ABS_N) and fx[2] == pytest.approx(0.0, abs=ABS_N)
    assert o["stuck"] == 0.0


# ---- stick with a residual slip that the holding force would push ----------------------------

@pytest.mark.parametrize("name", VARIANTS)
@pytest.mark.parametrize("heading", [0.0, 2.0])
def test_held_creep_up_a_slope_is_stopped_without_positive_work(p3at, name, heading):
    """Wheels held on 10°, the body creeping at ε/2 along its heading (uphill at heading 0):
    the holding force (up the slope) would push the creep where it points uphill, i.e. do
    positive work; static friction never adds energy, so the stick model takes the least
    decay rate ``k`` of the creep, ``v̇ = −k σ``, at which no contact does: the holding
    force along the creep then vanishes and the creep decays at the slope's own
    ``−g sin α cos δ`` (times 1 + 1e-9, the margin the code keeps; the lateral stuck force
    still holds the cross-slope part). Where the creep points downhill (heading 2.0: cos δ
    < 0) friction opposes it and the default decay ``k₀ = 1/τ_s`` applies,
    ``v̇ = −k₀ ε/2``."""
    plane = ss.Plane.from_degrees(10.0)
    model, v, p, _, _ = variant(p3at, name, plane)
    gb = gravity_body(plane, heading)
    creep = 0.5 * p.eps
    dy, out = model.rhs(state(model, v, heading, creep, 0.0, 0.0), 0.0, 0.0, HOLD, p)
    o = named(out)
    n, fx, fy = wheel(o, "N"), wheel(o, "Fx"), wheel(o, "Fy")
    assert o["stuck"] == 1.0
    assert np.all(fx * creep <= 0.0)  # no contact pushes along its slip
    if gb[0] < 0.0:  # creeping uphill
        assert dy[3] == pytest.approx(gb[0] * (1 + 1e-9), rel=1e-12)
        assert np.abs(fx).max() < 1e-8 * v.mass.mass * G
    else:
        assert dy[3] == pytest.approx(-p.k_stick * creep, rel=REL)
    m = v.mass.mass
    assert fy.sum() == pytest.approx(-m * gb[1], rel=REL, abs=ABS_N)
    wn = -m * gb[2]
    assert o["min_load_ratio"] == pytest.approx(n.min() / wn, rel=REL)


@pytest.mark.parametrize("lowered", [False, True])
def test_min_load_ratio_is_the_lightest_raw_load_over_the_normal_weight(p3at, lowered):
    """``min_load_ratio`` is the smallest raw (unclipped) load over ``m g cos α``, negative
    once a wheel would lift off. Slip model, wheels spinning on flat ground (the state of
    :func:`test_slip_spinning_wheels_pull_at_mu_g`): ``A_x = µ g``, so the raw front loads
    are ``(b − h µ) W/(2L)``, which for the preset (h µ = 0.12210 m > b = 0.122 m) is just
    below zero: the front wheels are clipped to 0, the rear carry all ``W`` and still pull
    ``µ N``, and the ratio is ``(b − h µ)/(2L) = −1.9e-4``; with the CG lowered it is
    ``(b − h µ)/(2L) > 0`` and nothing is clipped."""
    v = low_cg(p3at) if lowered else p3at
    model, v, p, _, _ = variant(v, "slip-anisotropic")
    g = v.geometry
    mu, w = v.tyre.friction_coefficient, v.mass.mass * G
    dy, out = model.rhs(state(model, v, 0.0, 0.5, 0.0, 0.0, rims=(1.0, 1.0)), 5.0, 5.0,
                        TORQUE, p)
    o = named(out)
    a, b, h = g.cg_to_front_axle, g.cg_to_rear_axle, g.cg_height
    ratio = (b - h * mu) / (2 * (a + b))
    assert o["min_load_ratio"] == pytest.approx(ratio, rel=1e-6)
    assert (ratio < 0) != lowered
    n = wheel(o, "N")
    assert n.sum() == pytest.approx(w, rel=REL)
    if not lowered:
        assert (n[0], n[1]) == (0.0, 0.0)
        assert n[2] == pytest.approx(w / 2, rel=REL)
    close(wheel(o, "Fx"), mu * n, ABS_N)
    assert dy[3] == pytest.approx(mu * G, rel=REL)


# ---- stick with a small yaw rate: every slip decays, the sums at least weighted norm ---------

def least_norm(caps, rows, rhs):
    """The ``x`` of least ``Σ xᵢ²/capᵢ`` with ``rows · x = rhs``: stationary Lagrangian,
    ``2 xᵢ/capᵢ = (rowsᵀ λ)ᵢ``, so ``x = C Rᵀ (R C Rᵀ)⁻¹ rhs`` with ``C = diag(caps)``."""
    c, rows = np.diag(caps), np.array(rows, dtype=float)
    return c @ rows.T @ np.linalg.solve(rows @ c @ rows.T, np.array(rhs, dtype=float))


def shares(n, xl, xr, yf, yb):
    """Each side's and axle's force sum shared by its two contacts like their loads (thesis
    3.1.1), wheels 1..4."""
    nl, nr, nf, nb = n[0] + n[2], n[1] + n[3], n[0] + n[1], n[2] + n[3]
    return (np.array([xl * n[0] / nl, xr * n[1] / nr, xl * n[2] / nl, xr * n[3] / nr]),
            np.array([yf * n[0] / nf, yf * n[1] / nf, yb * n[2] / nb, yb * n[3] / nb]))


def parked_split(v, k, vx, vy, wz, mux, muy, side_forces):
    """The stuck split of a robot parked on flat ground whose every velocity decays,
    ``v̇ = −k v`` (k = 1/τ_s): the accelerations ``acc = −k (vx, vy, wz)``, the loads ``n``
    from ``A = (v̇x − wz vy, v̇y + wz vx)``, and the six sums ``(X_L, X_R, Y_f, Y_b, ρ_L, ρ_R)``
    of least ``Σ X²/µx N_side + Y²/µy N_axle + ρ²/(fr N_side)`` (:func:`least_norm`) meeting
    the body's three equations, ``X_L + X_R = m A_x``, ``Y_f + Y_b = m A_y``,
    ``(t/2)(X_R − X_L) + a Y_f − b Y_b = Izz ẇz``, and each side's balance
    ``X_side + ρ_side = side_forces[side]`` (N). Returns ``(acc, n, sums)``."""
    x, y = geometry(v)
    a, b, ht = x[0], -x[2], y[0]
    m, izz, fr = v.mass.mass, v.mass.izz, v.tyre.rolling_resistance
    acc = (-k * vx, -k * vy, -k * wz)
    ax, ay = acc[0] - wz * vy, acc[1] + wz * vx
    n = loads(v, gravity_body(ss.FLAT, 0.0), ax, ay)
    nl, nr, nf, nb = n[0] + n[2], n[1] + n[3], n[0] + n[1], n[2] + n[3]
    sums = least_norm(
        (mux * nl, mux * nr, muy * nf, muy * nb, fr * nl, fr * nr),
        [(1, 1, 0, 0, 0, 0), (0, 0, 1, 1, 0, 0), (-ht, ht, a, -b, 0, 0), (1, 0, 0, 0, 1, 0),
         (0, 1, 0, 0, 0, 1)],
        (m * ax, m * ay, izz * acc[2], *side_forces))
    return acc, n, sums


def assert_stuck_forces_dissipate(v, n, fx, fy, sx, sy, mux, muy, eps):
    """Precondition of the default decay rate: every slip component within ε (the stick
    band), every contact inside its friction set and no stuck force doing positive work on
    its residual slip (otherwise the model raises the decay rate, a case of its own,
    :func:`test_held_creep_up_a_slope_is_stopped_without_positive_work`)."""
    assert np.all(np.abs(sx) < eps) and np.all(np.abs(sy) < eps)
    assert np.all(np.hypot(fx / mux, fy / muy) < n)
    assert np.all(fx * sx + fy * sy <= 0.0)


def assert_stuck_rhs(dy, o, acc, n, fx, fy):
    """The model reported stick, its accelerations are ``acc`` and its per-wheel loads and
    forces ``n``, ``fx``, ``fy`` (the module's round-off tolerances)."""
    assert o["stuck"] == 1.0
    close(dy[3:6], acc, ABS_A)
    close(wheel(o, "N"), n, ABS_N)
    close(wheel(o, "Fx"), fx, ABS_N)
    close(wheel(o, "Fy"), fy, ABS_N)


@pytest.mark.parametrize("name", ["coulomb", "slip-circle", "slip-anisotropic"])
@pytest.mark.parametrize("mode,rim,rel_vx,rel_vy,rel_wz", [
    (HOLD, 0.0, 0.0, 0.05, 2.0),     # a held spin: slips ±wz t/2 lengthwise, wz a, −wz b sideways
    (HOLD, 0.0, 0.0, -0.1, -1.6),
    (HOLD, 0.0, 0.5, 0.0, -1.0),     # creeping forwards while turning: σ_L, σ_R both > 0
    (SPEED, 0.4, 0.5, 0.05, 1.0),    # rolling at the prescribed 0.4 m/s, turning a little
    (SPEED, -0.3, -0.5, 0.0, -1.0),
])
def test_prescribed_stick_with_a_small_yaw_rate_decays_every_slip(p3at, name, mode, rim,
                                                                 rel_vx, rel_vy, rel_wz):
    """Rims held or prescribed at ``u`` on both sides, flat ground, the body within the stick
    band with a small yaw rate (``vx = u + rel_vx ε``, ``vy = rel_vy ε``, ``wz = rel_wz ε``
    rad/s, ε the model's band): every slip component (``σ_L,R = vx ∓ wz t/2 − u``,
    ``σ_f = vy + wz a``, ``σ_b = vy − wz b``) is inside ε, so static friction makes each
    decay, ``σ̇ = −k σ`` with ``k = 1/τ_s``; with ``u̇ = 0`` that is ``v̇x = −k (vx − u)``,
    ``v̇y = −k vy``, ``ẇz = −k wz``. The equations of motion then fix three combinations of
    the four force sums, ``X_L + X_R = m (v̇x − wz vy)``, ``Y_f + Y_b = m (v̇y + wz vx)``,
    ``(t/2)(X_R − X_L) + a Y_f − b Y_b = Izz ẇz``, and the model takes the sums of least
    ``Σ sum²/capacity`` (capacities µ N of the side or axle: the thesis's "reactions split
    like the loads", contact module), each shared like the loads, with the loads from
    ``A = (v̇x − wz vy, v̇y + wz vx)``. The brakes' or drives' torque per side is
    ``r X_side`` (held: locked wheels do not roll) or ``r (X_side + fr N_side sign u)``;
    prescribed rims do not accelerate, no PI integral runs and no motor current is modelled
    (NaN). Tolerances: module docstring (no iteration enters: the slip rows are exact)."""
    model, v, p, mux, muy = variant(p3at, name)
    eps, k = p.eps, p.k_stick
    vx, vy, wz = rim + rel_vx * eps, rel_vy * eps, rel_wz * eps
    x, y = geometry(v)
    a, b, ht = x[0], -x[2], y[0]
    m, izz, r, fr = v.mass.mass, v.mass.izz, v.geometry.wheel_radius, v.tyre.rolling_resistance
    acc = (-k * (vx - rim), -k * vy, -k * wz)
    ax, ay = acc[0] - wz * vy, acc[1] + wz * vx
    n = loads(v, gravity_body(ss.FLAT, 0.0), ax, ay)
    nl, nr, nf, nb = n[0] + n[2], n[1] + n[3], n[0] + n[1], n[2] + n[3]
    sums = least_norm((mux * nl, mux * nr, muy * nf, muy * nb),
                      [(1, 1, 0, 0), (0, 0, 1, 1), (-ht, ht, a, -b)],
                      (m * ax, m * ay, izz * acc[2]))
    fx, fy = shares(n, *sums)
    sx, sy = vx - wz * y - rim, vy + wz * x
    assert_stuck_forces_dissipate(v, n, fx, fy, sx, sy, mux, muy, eps)
    dy, out = model.rhs(state(model, v, 0.0, vx, vy, wz, rims=(rim, rim)), rim, rim, mode, p)
    o = named(out)
    assert_stuck_rhs(dy, o, acc, n, fx, fy)
    roll = fr * math.copysign(1.0, rim) if mode == SPEED else 0.0
    assert o["tau_left"] == pytest.approx(r * (sums[0] + roll * nl), rel=REL, abs=ABS_N)
    assert o["tau_right"] == pytest.approx(r * (sums[1] + roll * nr), rel=REL, abs=ABS_N)
    assert (o["rim_left"], o["rim_right"]) == (rim, rim)
    assert o["slip_left"] == pytest.approx(vx - wz * ht - rim, rel=REL, abs=1e-15)
    assert o["slip_right"] == pytest.approx(vx + wz * ht - rim, rel=REL, abs=1e-15)
    assert math.isnan(o["current_left"]) and math.isnan(o["current_right"])
    assert o["min_load_ratio"] == pytest.approx(n.min() / (m * G), rel=REL)
    assert tuple(dy[6:]) == ((0.0,) * 6 if model is slip else (0.0, 0.0))  # rims, PI, dig-in


@pytest.mark.parametrize("tl,tr,rel_vy,rel_wz", [
    (3.0, 1.0, 0.05, -2.0),    # left pushes harder: the lateral sticks hold the turn-right moment
    (-0.5, 2.0, -0.1, 2.5),
])
def test_coulomb_rolling_stick_with_a_small_yaw_rate(p3at, tl, tr, rel_vy, rel_wz):
    """Coulomb model (massless wheels), flat ground, rolling at 0.5 m/s with side torques
    ``τ_L ≠ τ_R`` inside the envelope and the friction limit, the body turning a little
    (``vy = rel_vy ε``, ``wz = rel_wz ε`` rad/s): the wheels roll without slip
    (``u = vx ∓ wz t/2``, the thesis's rolling), the lateral slips decay, ``v̇y = −k vy``,
    ``ẇz = −k wz``; each side's force balance (massless) gives ``X_side = τ/r − fr N_side``
    (both rims ≫ ε: kinetic rolling resistance), so, with ``N_L + N_R = m g``,
    ``m (v̇x − wz vy) = (τ_L + τ_R)/r − fr m g``. The lateral sums follow from the y and yaw
    equations, ``Y_f + Y_b = m (v̇y + wz vx)``,
    ``a Y_f − b Y_b = Izz ẇz + (t/2)(X_L − X_R)``; loads from
    ``A = (v̇x − wz vy, v̇y + wz vx)`` (the centripetal ``wz vx`` moves load sideways), shares
    like the loads. The envelope passes the commands (``τ_max (1 − u/v₀) ≈ 5`` N·m), no PI
    integral runs, no current is modelled (NaN). Tolerances: module docstring."""
    model, v, p, mu, _ = variant(p3at, "coulomb")
    eps, k = p.eps, p.k_stick
    vx, vy, wz = 0.5, rel_vy * eps, rel_wz * eps
    x, y = geometry(v)
    a, b, ht = x[0], -x[2], y[0]
    m, izz, r, fr = v.mass.mass, v.mass.izz, v.geometry.wheel_radius, v.tyre.rolling_resistance
    dvy, dwz = -k * vy, -k * wz
    dvx = wz * vy + (tl + tr) / (m * r) - fr * G
    ax, ay = dvx - wz * vy, dvy + wz * vx
    n = loads(v, gravity_body(ss.FLAT, 0.0), ax, ay)
    nl, nr = n[0] + n[2], n[1] + n[3]
    xl, xr = tl / r - fr * nl, tr / r - fr * nr
    yf, yb = np.linalg.solve([[1.0, 1.0], [a, -b]], [m * ay, izz * dwz + ht * (xl - xr)])
    fx, fy = shares(n, xl, xr, yf, yb)
    assert_stuck_forces_dissipate(v, n, fx, fy, np.zeros(4), vy + wz * x, mu, mu, eps)
    dy, out = model.rhs(state(model, v, 0.0, vx, vy, wz), tl, tr, TORQUE, p)
    o = named(out)
    assert_stuck_rhs(dy, o, (dvx, dvy, dwz), n, fx, fy)
    assert (o["tau_left"], o["tau_right"]) == (tl, tr)
    assert o["rim_left"] == pytest.approx(vx - wz * ht, rel=1e-15)
    assert o["rim_right"] == pytest.approx(vx + wz * ht, rel=1e-15)
    assert (o["slip_left"], o["slip_right"]) == (0.0, 0.0)
    assert math.isnan(o["current_left"]) and math.isnan(o["current_right"])
    assert o["min_load_ratio"] == pytest.approx(n.min() / (m * G), rel=REL)
    assert tuple(dy[6:]) == (0.0, 0.0)


@pytest.mark.parametrize("tl,tr,rel_vx,rel_vy,rel_wz", [
    (0.0, 0.0, 0.0, 0.0, 2.0),     # a parked robot's spin creep
    (-0.2, 0.3, -0.02, 0.05, 1.5),  # under small torques, creeping in all three
])
def test_coulomb_parked_stick_with_a_small_yaw_rate(p3at, tl, tr, rel_vx, rel_vy, rel_wz):
    """Coulomb model parked on flat ground (both rolling rim speeds ``vx ∓ wz t/2`` inside
    ε), small side torques, the body creeping (``vx = rel_vx ε``, ``vy = rel_vy ε``,
    ``wz = rel_wz ε`` rad/s): the rotation sticks too, so every velocity decays,
    ``v̇ = −k v``, and the rolling resistance is static. Six unknowns (``X_L, X_R, Y_f, Y_b,
    ρ_L, ρ_R``) meet five equations: the body's three, ``X_L + X_R = m (v̇x − wz vy)``,
    ``Y_f + Y_b = m (v̇y + wz vx)``, ``(t/2)(X_R − X_L) + a Y_f − b Y_b = Izz ẇz``, and each
    massless side's balance ``X_side + ρ_side = τ_side/r``; the model takes the solution of
    least ``Σ X²/µN_side + Y²/µN_axle + ρ²/(fr N_side)`` (contact module, :func:`least_norm`
    here), shares like the loads, loads from ``A = (v̇x − wz vy, v̇y + wz vx)``. Preconditions
    asserted: within friction and ``|ρ| ≤ fr N_side``, and no stuck element doing positive
    work (``ρ u ≥ 0``). Tolerances: module docstring."""
    model, v, p, mu, _ = variant(p3at, "coulomb")
    eps, k = p.eps, p.k_stick
    vx, vy, wz = rel_vx * eps, rel_vy * eps, rel_wz * eps
    x, y = geometry(v)
    ht, r, fr = y[0], v.geometry.wheel_radius, v.tyre.rolling_resistance
    acc, n, (xl, xr, yf, yb, rho_l, rho_r) = parked_split(v, k, vx, vy, wz, mu, mu,
                                                          (tl / r, tr / r))
    nl, nr = n[0] + n[2], n[1] + n[3]
    ul, ur = vx - wz * ht, vx + wz * ht
    assert abs(ul) < eps and abs(ur) < eps
    assert abs(rho_l) <= fr * nl and abs(rho_r) <= fr * nr
    assert rho_l * ul >= 0.0 and rho_r * ur >= 0.0
    fx, fy = shares(n, xl, xr, yf, yb)
    assert_stuck_forces_dissipate(v, n, fx, fy, np.zeros(4), vy + wz * x, mu, mu, eps)
    dy, out = model.rhs(state(model, v, 0.0, vx, vy, wz), tl, tr, TORQUE, p)
    o = named(out)
    assert_stuck_rhs(dy, o, acc, n, fx, fy)
    assert (o["tau_left"], o["tau_right"]) == (tl, tr)
    assert (o["rim_left"], o["rim_right"]) == (ul, ur)
    assert tuple(dy[6:]) == (0.0, 0.0)


# ---- the models' plumbing: parameters, start state, modes -------------------------------------

@pytest.mark.parametrize("model", [coulomb, slip])
def test_params_carry_the_vehicle_terrain_and_options(p3at, model):
    """Every physical parameter reaches :class:`ContactParams` in SI from its table (half
    track t/2, slope as sin/cos, wheel inertia j = J/r² for slip and 0 for the massless
    coulomb wheels, stick rate 1/τ_s); coulomb's friction set is the isotropic circle on the
    tyre's µ, its ε 1 cm/s unless the options say; slip's ε is the vehicle's."""
    plane = ss.Plane(0.2, 0.7)
    opts = ss.ModelOptions(slip_velocity=0.004, stick_time_constant=0.05, load_iterations=9)
    v = p3at
    g, mo = v.geometry, v.motor
    p = model.params(v, plane, opts)
    assert (p.m, p.izz, p.a, p.b) == (v.mass.mass, v.mass.izz, g.cg_to_front_axle,
                                      g.cg_to_rear_axle)
    assert (p.half_track, p.h, p.r) == (g.track / 2, g.cg_height, g.wheel_radius)
    assert (p.mu, p.fr, p.g) == (v.tyre.friction_coefficient, v.tyre.rolling_resistance, G)
    assert (p.sin_slope, p.cos_slope, p.uphill) == (math.sin(0.2), math.cos(0.2), 0.7)
    assert (p.eps, p.k_stick, p.n_iter) == (0.004, 1 / 0.05, 9)
    assert (p.tau_max, p.v0) == (v.drive.max_side_torque, v.drive.no_load_speed)
    assert (p.speed_kp, p.speed_ki) == (mo.speed_kp, mo.speed_ki)
    default = model.params(v, ss.FLAT)
    assert (default.sin_slope, default.cos_slope, default.k_stick, default.n_iter) == (
        0.0, 1.0, 1 / 0.02, 60)
    if model is coulomb:
        assert (p.mu_y, p.law, p.j, p.drive) == (p.mu, 0, 0.0, 0)  # circle, envelope
        assert default.eps == 0.01
        assert math.isnan(p.battery_voltage) and math.isnan(p.shear_modulus)
    else:
        c = v.contact
        assert (p.mu_y, p.law, p.drive) == (c.lateral_friction_coefficient, 1, 1)
        assert p.j == pytest.approx(mo.side_inertia / g.wheel_radius**2, rel=1e-15)
        assert (p.shear_modulus, p.patch_length) == (c.shear_modulus, c.patch_length)
        assert default.eps == c.slip_velocity
        assert (p.battery_voltage, p.torque_constant, p.winding_resistance, p.gear_ratio) == (
            mo.battery_voltage, mo.torque_constant, mo.winding_resistance, mo.gear_ratio)
        assert (p.current_limit, p.motors_per_side, p.gear_efficiency, p.friction_torque) == (
            mo.current_limit, mo.motors_per_side, mo.gear_efficiency, mo.friction_torque)


def test_start_states_methods_modes_and_liftoff(p3at):
    """Coulomb starts with empty PI integrals; slip's wheels start rolling without slip,
    ``ω = (vx ∓ wz t/2)/r``, its dig-in on fresh ground unless given; slip integrates torque and PI runs with LSODA (stiff creep),
    held and prescribed ones with RK45; coulomb always RK45; only the PI mode needs the
    motor's gains on coulomb; lift-off is the last output."""
    init = ss.InitialState(x=1.0, y=-2.0, heading=0.3, vx=0.5, vy=0.1, yaw_rate=0.8)
    np.testing.assert_array_equal(coulomb.initial_state(init, ss.FLAT, p3at),
                                  [1.0, -2.0, 0.3, 0.5, 0.1, 0.8, 0.0, 0.0])
    ht, r = p3at.geometry.track / 2, p3at.geometry.wheel_radius
    np.testing.assert_allclose(slip.initial_state(init, ss.FLAT, p3at),
                               [1.0, -2.0, 0.3, 0.5, 0.1, 0.8, (0.5 - 0.8 * ht) / r,
                                (0.5 + 0.8 * ht) / r, 0.0, 0.0, 0.0, 0.0], rtol=1e-15)
    dug = ss.InitialState(dig_left=0.2, dig_right=0.7)  # the dig-in starts where it is told
    assert tuple(slip.initial_state(dug, ss.FLAT, p3at)[10:]) == (0.2, 0.7)
    assert [slip.method_for(m, p3at) for m in ("torque", "pid", "hold", "speed")] == [
        "LSODA", "LSODA", "RK45", "RK45"]
    # lagged treads or a dig-in keep the contacts on the smoothed law: stiff in every mode
    for change in ({"contact.tread_lag": 0.2}, {"contact.dig_length": 0.5}):
        v = p3at.with_changes(**change)
        assert {slip.method_for(m, v) for m in slip.modes} == {"LSODA"}, change
    # coulomb's driven rims creep inside their stick fades (stiff); held rims stick exactly
    assert [coulomb.method_for(m, p3at) for m in ("torque", "pid", "hold", "speed")] == [
        "LSODA", "LSODA", "RK45", "LSODA"]
    bare = ss.vehicle.from_dict({k: val for k, val in ss.vehicle.to_dict(p3at).items()
                                 if k != "motor"})
    with pytest.raises(ss.ParameterError, match=r"^vehicle 'pioneer3at': has no \[motor\] "
                                                r"table, whose speed_kp and speed_ki the PI"):
        coulomb.check_mode(bare, "pid")
    for mode in ("torque", "hold", "speed"):
        coulomb.check_mode(bare, mode)
    slip.check_mode(p3at, "pid")
    out = tuple(range(len(OUTPUT_NAMES)))
    assert coulomb.liftoff(out) == slip.liftoff(out) == len(OUTPUT_NAMES) - 1
    assert OUTPUT_NAMES[-1] == "min_load_ratio"


def test_models_refuse_what_they_cannot_run_naming_themselves(p3at):
    """A plane with a friction map needs the 3D body: each plane model refuses it by its own
    name; the slip model names each missing table with the keys it needs (those of
    :func:`skidsteer.vehicle.keys.table_needs`, up to its ``;``) and the template that writes
    them, "table" or "tables" by their number."""
    from skidsteer.physics.terrain import FrictionMap
    from skidsteer.vehicle.keys import table_needs

    iced = ss.Plane(friction_map=FrictionMap(np.array([[0.8, 0.1], [0.8, 0.8]]), 1.0))
    for model in (coulomb, slip):
        with pytest.raises(ss.ParameterError, match=rf"model '{model.name}' runs on a plane"):
            model.params(p3at, iced)
    whole = ss.vehicle.to_dict(p3at)
    need = {t: f"[{t}] ({table_needs(t).split('; ')[0]})" for t in ("contact", "motor")}
    tail = "; `skidsteer vehicle template --like pioneer3at` writes them with comments"
    for drop, tables in ((("motor",), "table " + need["motor"]),
                         (("contact", "motor"),
                          "tables " + need["contact"] + "; " + need["motor"])):
        bare = ss.vehicle.from_dict({k: val for k, val in whole.items() if k not in drop})
        with pytest.raises(ss.ParameterError) as err:
            slip.params(bare, ss.FLAT)
        assert str(err.value) == f"vehicle 'pioneer3at': the slip model needs the {tables}{tail}"


def test_slip_starts_at_given_rim_speeds_and_integrates_prescribed_turns_stiffly(p3at):
    """Rim speeds given in the initial state are the wheels' start (ω = u/r), whatever the
    body's velocity; prescribed rim speeds that differ between the sides in some segment
    (a turn: it creeps inside the band, module docstring of :func:`slip.method_for`) take
    LSODA, equal ones RK45."""
    r = p3at.geometry.wheel_radius
    init = ss.InitialState(vx=0.5, yaw_rate=0.8, rim_left=0.3, rim_right=-0.1)
    assert tuple(slip.initial_state(init, ss.FLAT, p3at)[6:8]) == (0.3 / r, -0.1 / r)
    straight = ss.PrescribedSpeed((0.0, 1.0), (0.2, 0.4), (0.2, 0.4))
    turn = ss.PrescribedSpeed((0.0, 1.0), (0.2, 0.4), (0.2, 0.3))
    assert [slip.method_for("speed", p3at, i) for i in (None, straight, turn)] == [
        "RK45", "RK45", "LSODA"]


def test_slip_pi_loop_keeps_each_sides_integral(p3at):
    """The two sides' PI loops at once, left passing its command and right saturated (the
    cases of :func:`test_slip_pi_law_and_its_back_calculation_anti_windup`): each side's
    torque is its own ``kp e + ki I`` and each integral's rate its own, so swapping the
    integrals between the sides shows (robot at rest, rims still)."""
    p = slip.params(p3at, ss.FLAT)
    mo = p3at.motor
    y = state(slip, p3at, 0.0, 0.0, 0.0, 0.0, integrals=(0.0, 0.01))
    dy, out = slip.rhs(y, 0.1, 2.0, PID, p)
    o = named(out)
    ktg = mo.torque_constant * mo.gear_ratio
    assert o["tau_left"] == pytest.approx(mo.speed_kp * 0.1, rel=REL)  # τ* = 2 N·m passes
    assert dy[8] == pytest.approx(0.1, rel=1e-12)  # İ = e while the drive passes τ*
    wanted = mo.speed_kp * 2.0 + mo.speed_ki * 0.01
    tau = mo.motors_per_side * ktg * mo.current_limit  # the current limit at rest
    assert o["tau_right"] == pytest.approx(tau, rel=REL)
    assert dy[9] == pytest.approx(2.0 + (tau - wanted) / mo.speed_kp, rel=REL)


@pytest.mark.parametrize("model", [coulomb, slip])
def test_rhs_kinematics_on_the_plane(p3at, model):
    """``ẋ = vx cos ψ − vy sin ψ``, ``ẏ = vx sin ψ + vy cos ψ``, ``ψ̇ = wz`` (plane frame)."""
    p = model.params(p3at, ss.FLAT)
    y = state(model, p3at, 0.9, 0.4, -0.2, 0.3, rims=(0.2, 0.6))
    dy, _ = model.rhs(y, 0.0, 0.0, HOLD, p)
    assert dy[0] == pytest.approx(0.4 * math.cos(0.9) + 0.2 * math.sin(0.9), rel=1e-15)
    assert dy[1] == pytest.approx(0.4 * math.sin(0.9) - 0.2 * math.cos(0.9), rel=1e-15)
    assert dy[2] == 0.3


def test_stick_never_holds_a_force_on_a_lifted_axle(p3at):
    """The defect found by mutation testing: rolling at 0.3 m/s under 13/11 N·m with µ = 0.9
    and the envelope lifted (30 N·m, 100 m/s), the traction's pitch moment lifts the front
    axle (A_x ≈ τ/(r m) = 4.2 m/s², above the wheelie threshold b g/h = 4.96 m/s² once the
    stick's lateral terms add). Stick would need a lateral force on that axle, which has no
    load, so it must not be taken: whatever branch the model takes, its reported
    accelerations are the equations of motion of its reported forces (the planar EOM written
    out in :func:`accelerations`; tolerance: the module's 1e-9 relative round-off) and no
    unloaded contact carries a force."""
    v = p3at.with_changes(**{"tyre.friction_coefficient": 0.9, "drive.max_side_torque": 30.0,
                             "drive.no_load_speed": 100.0})
    p = coulomb.params(v, ss.FLAT, CONVERGED)
    gb = gravity_body(ss.FLAT, 0.0)
    # a small yaw rate inside the band: the stick candidate is asked to turn the body
    eps = p.eps
    y = state(coulomb, v, 0.0, 0.3, 0.2 * eps, 0.5 * eps)
    xd, out = coulomb.rhs(y, 13.0, 11.0, MODE_CODES["torque"], p)
    o = named(out)
    n, fx, fy = wheel(o, "N"), wheel(o, "Fx"), wheel(o, "Fy")
    assert np.all(np.hypot(fx, fy)[n <= 0.0] == 0.0)
    expected = accelerations(v, gb, y[3], y[4], y[5], fx, fy)
    close(np.array(xd[3:6]), np.array(expected), ABS_A)
