"""Issue 25: laws every state of the contact model obeys, over a catalogue of states that
reaches each regime of :func:`skidsteer.physics.contact.dynamics` (sliding, rolling and
parked stick, the prescribed split, the Karnopp state at the contacts' limit and its blend
into sliding, a lifted axle or side, the sliding loads' fixed point with a wheel lifted).

Written from the survivors of the mutation run of docs/testing.md (2026-12-24): instead of
one closed form per regime, two properties that hold whatever the regime and that each
survivor broke somewhere:

* **Newton and the definitions.** The accelerations are the planar body's equations of
  motion with the outputs' own tyre forces (``m (v̇x − wz vy) = ΣFx + m gx``,
  ``m (v̇y + wz vx) = ΣFy + m gy``, ``Izz ẇz = Σ (xᵢ Fyᵢ − yᵢ Fxᵢ)``), the slips are
  ``vx ∓ wz t/2 − u``, the loads add up to the normal weight ``m g cos α``, a lifted wheel
  carries no force, every contact is inside its friction ellipse, and in a pure state (stuck,
  or every slip component outside the band) the loads are the product split at the load
  transfer the forces themselves cause, ``A = ΣF/m`` (thesis 3.1.1), and ``min_load_ratio`` its
  lightest raw load over the normal weight. These hold for a blend as well where they are
  linear in the state (the blend is a weighted mean of two states that obey them).
* **Mass scaling.** Scaling the mass, the yaw inertia, the rims' inertia and every torque
  (command, envelope, PI gains) by one factor λ scales every force by λ and leaves every
  acceleration and rim speed unchanged: the friction limits ``µ N`` and the rolling
  resistance ``fr N`` are proportional to the load, hence to ``m`` (dimensional analysis;
  the contact law has no force scale of its own). A robot of a few grams (λ = 1e-3: loads
  near 0.1 N) must therefore move exactly like the full-size one. The slip model's DC motor
  is replaced by the envelope drive for this (the motor's back-EMF ties torque to speed
  through constants that do not scale with m).

Then closed forms at the boundaries the catalogue does not pin by itself: the sliding loads'
three Newton passes sideways and on the small robot, the parked split on each of its four
rolling limits, a parked creep backwards under a forward torque (no positive work), the
state at the contacts' limit meeting the kinetic law at the band's edge, and the stick
test's helpers (``_feasible`` exactly on the ellipse, ``_powers``' dead zone,
``_decay_rate``, ``_lateral_at_limit``) on hand values.

Frames, wheel numbering and units as in ``test_model_terms.py``.
"""

import math

import numpy as np
import pytest
from test_model_terms import CONVERGED, gravity_body, loads

import skidsteer as ss
from skidsteer.models import coulomb, slip
from skidsteer.physics import contact
from skidsteer.physics.contact import (
    DRIVE_ENVELOPE,
    MODE_HOLD,
    MODE_PID,
    MODE_SPEED,
    MODE_TORQUE,
    OUTPUT_NAMES,
)
from skidsteer.physics.drive import envelope_clip
from skidsteer.physics.friction import smooth_sign
from skidsteer.vehicle import STANDARD_GRAVITY as G

SLOPE = ss.Plane.from_degrees(12.0, 40.0)
TIPPING = ss.Plane.from_degrees(42.0, 0.0)  # past the preset's tipping ratio sideways

# (name, model, vehicle changes, plane, heading, (vx, vy, wz), (u_L, u_R), (I_L, I_R),
#  (cmd_L, cmd_R), mode); the rims are states of the slip model only
GRIP = {"tyre.friction_coefficient": 0.9, "drive.max_side_torque": 30.0,
        "drive.no_load_speed": 100.0}
STICKY = {"tyre.friction_coefficient": 1.2, "contact.lateral_friction_coefficient": 1.1}
STATES = [
    # sliding, both models, every mode
    ("coulomb torque sliding", "coulomb", {}, SLOPE, 1.0, (0.4, -0.3, 1.2), None, (0, 0),
     (5.0, -3.0), MODE_TORQUE),
    ("coulomb pid sliding", "coulomb", {}, SLOPE, -2.3, (-0.5, 0.35, -0.8), None, (0.1, -0.2),
     (0.6, 0.2), MODE_PID),
    ("coulomb hold sliding", "coulomb", {}, ss.FLAT, 0.0, (0.0, 0.0, 2.0), None, (0, 0),
     (0.0, 0.0), MODE_HOLD),
    ("coulomb speed sliding", "coulomb", {}, SLOPE, 0.5, (0.3, 0.1, -0.5), None, (0, 0),
     (0.5, -0.2), MODE_SPEED),
    ("slip torque spinning", "slip", {}, SLOPE, 1.0, (0.3, -0.1, 0.4), (0.9, -0.4), (0, 0),
     (3.0, -2.0), MODE_TORQUE),
    ("slip pid spinning", "slip", {}, ss.FLAT, 0.0, (0.2, 0.05, 0.3), (0.5, -0.1), (0.1, 0.0),
     (0.6, 0.0), MODE_PID),
    ("slip hold sliding", "slip", {}, SLOPE, -2.3, (0.4, -0.3, 1.2), (0, 0), (0, 0),
     (0.0, 0.0), MODE_HOLD),
    ("coulomb pid braking", "coulomb", {}, ss.FLAT, 0.0, (0.8, 0.3, 0.5), None, (0.0, 0.0),
     (0.3, 0.3), MODE_PID),  # the PI torque brakes: τ* = kp (u* − u) < 0 while u* > 0
    ("coulomb creeping sideways", "coulomb", {}, SLOPE, 0.4, (0.3, 0.03, 0.0), None, (0, 0),
     (1.0, 1.0), MODE_TORQUE),  # lateral slip 3 ε: kinetic, though a stick would fit
    ("coulomb front axle sliding", "coulomb", {}, ss.FLAT, 0.0, (0.3, 0.005, 0.0507), None,
     (0, 0), (1.0, 1.0), MODE_TORQUE),  # σ_f = 1.2 ε, σ_b = −0.12 ε: the front slides
    ("slip creeping sideways", "slip", {}, SLOPE, 0.4, (0.3, 0.003, 0.0), (0.3, 0.3), (0, 0),
     (0.3, 0.3), MODE_SPEED),
    # stick: rolling, parked, prescribed
    ("coulomb rolling stick", "coulomb", {}, ss.FLAT, 0.0, (0.3, 0.0, 0.0), None, (0, 0),
     (2.0, 2.0), MODE_TORQUE),
    ("coulomb rolling stick turning", "coulomb", {}, SLOPE, 0.7, (0.3, 0.002, 0.01), None,
     (0, 0), (2.5, 1.5), MODE_TORQUE),
    ("coulomb parked stick", "coulomb", {}, SLOPE, 1.0, (0.002, 0.001, 0.004), None, (0, 0),
     (0.3, -0.2), MODE_TORQUE),
    ("coulomb parked rolling", "coulomb", {}, ss.FLAT, 0.0, (0.001, 0.0, 0.0), None, (0, 0),
     (1.2, 1.2), MODE_TORQUE),  # 2τ/r = 22 N past the hold's fr m g = 15 N
    ("slip parked stick", "slip", {}, ss.FLAT, 0.0, (0.0003, 0.0001, 0.0004),
     (0.0004, 0.0002), (0, 0), (0.05, -0.03), MODE_TORQUE),
    ("slip held stick", "slip", {}, SLOPE, 1.0, (0.0003, -0.0002, 0.0005), (0, 0), (0, 0),
     (0.0, 0.0), MODE_HOLD),
    ("slip speed stick", "slip", {}, SLOPE, -0.4, (0.3002, 0.0001, -0.0003), (0.3, 0.3),
     (0, 0), (0.3, 0.3), MODE_SPEED),
    ("slip speed sliding", "slip", {}, ss.FLAT, 0.0, (0.2, 0.0, 0.0), (0.3, 0.3), (0, 0),
     (0.3, 0.3), MODE_SPEED),
    # massless rims under the anisotropic and the shear-displacement law (dynamics' own API)
    ("massless anisotropic sliding", "coulomb",
     {"p.law": contact.LAW_ANISOTROPIC, "p.mu_y": 0.6}, SLOPE, 1.0, (0.4, -0.3, 1.2), None,
     (0, 0), (5.0, -3.0), MODE_TORQUE),
    ("massless shear sliding", "coulomb",
     {"p.law": contact.LAW_SHEAR, "p.mu_y": 0.6, "p.shear_modulus": 0.02,
      "p.patch_length": 0.05}, SLOPE, 1.0, (0.4, -0.3, 1.2), None, (0, 0), (5.0, -3.0),
     MODE_TORQUE),
    # the Karnopp state at the contacts' limit blended into sliding (opposite torques from
    # rest past the stick limit: weight 0.95 and 0.18; on the slope an axle on its bound)
    ("coulomb karnopp spin", "coulomb", {}, ss.FLAT, 0.0, (0.0, 0.0, 1e-3), None, (0, 0),
     (-6.0, 6.0), MODE_TORQUE),
    ("coulomb karnopp spin harder", "coulomb", {}, ss.FLAT, 0.0, (0.0, 0.0, 1e-3), None,
     (0, 0), (-10.0, 10.0), MODE_TORQUE),
    ("coulomb karnopp slope", "coulomb", {}, SLOPE, 2.0, (0.001, 0.002, 0.003), None, (0, 0),
     (-3.0, 4.0), MODE_TORQUE),
    # lifted: an axle while stuck (a wheelie), a side while sliding and while stuck
    ("coulomb wheelie stick", "coulomb", GRIP, ss.FLAT, 0.0, (0.3, 0.0, 0.0), None, (0, 0),
     (14.0, 14.0), MODE_TORQUE),
    ("coulomb wheelie sliding", "coulomb", GRIP, ss.FLAT, 0.0, (0.3, 0.2, 0.5), None, (0, 0),
     (14.0, 13.0), MODE_TORQUE),
    ("coulomb wheelie sliding backwards", "coulomb", GRIP, ss.FLAT, 0.0, (0.3, 0.2, 0.5), None,
     (0, 0), (14.0, -13.0), MODE_TORQUE),  # the lifted side spins back to −v₀
    ("slip tipping held", "slip", STICKY, TIPPING, math.pi / 2, (0.0, 0.0, 0.0), (0, 0),
     (0, 0), (0.0, 0.0), MODE_HOLD),
    ("slip tipping sliding", "slip", STICKY, TIPPING, math.pi / 2, (0.1, -0.3, 0.5), (0, 0),
     (0, 0), (0.0, 0.0), MODE_HOLD),
    ("coulomb tipping sliding", "coulomb", STICKY, TIPPING, -math.pi / 2, (0.1, 0.3, -0.5),
     None, (0, 0), (1.0, 2.0), MODE_TORQUE),
    # across a 50° slope, µ = 1.2: the stuck candidate's uphill (left) side lifted; without
    # torque on it the box holds the downhill contacts at their limit, with torque on it
    # the lifted rims spin up (sliding; before, the Karnopp state kept that side's traction
    # in the accelerations while the shares dropped it from the forces: Newton broken)
    ("coulomb karnopp side lifted", "coulomb", {"tyre.friction_coefficient": 1.2},
     ss.Plane.from_degrees(50.0, 0.0), -math.pi / 2, (0.0, 0.0, 0.0), None, (0, 0),
     (0.0, 1.5), MODE_TORQUE),
    ("coulomb lifted side driven", "coulomb", {"tyre.friction_coefficient": 1.2},
     ss.Plane.from_degrees(50.0, 0.0), -math.pi / 2, (0.0, 0.0, 0.0), None, (0, 0),
     (1.0, 1.5), MODE_TORQUE),
    ("slip held on one wheel", "slip", STICKY, ss.Plane.from_degrees(50.0, 0.0), 0.8,
     (0.0, 0.0, 0.0), (0, 0), (0, 0), (0.0, 0.0), MODE_HOLD),  # at rest only wheel 4 is down
    ("coulomb tipping parked", "coulomb", STICKY, TIPPING, -math.pi / 2, (0.0, 0.0, 0.0),
     None, (0, 0), (0.0, 0.0), MODE_TORQUE),
]
IDS = [s[0] for s in STATES]


def _params(p3at, name, changes, plane):
    """Vehicle and contact parameters; keys ``p.<field>`` of ``changes`` replace a field of
    :class:`ContactParams` (``dynamics`` is public: massless rims with another law)."""
    vehicle = {k: x for k, x in changes.items() if not k.startswith("p.")}
    fields = {k[2:]: x for k, x in changes.items() if k.startswith("p.")}
    v = p3at.with_changes(**vehicle) if vehicle else p3at
    model = coulomb if name == "coulomb" else slip
    return v, model.params(v, plane, CONVERGED)._replace(**fields)


def _run(p, case):
    _, _, _, _, heading, (vx, vy, wz), rims, (il, ir), (cl, cr), mode = case
    ul, ur = rims if rims is not None else (0.0, 0.0)
    der, out = contact.dynamics(heading, vx, vy, wz, ul, ur, il, ir, 0.0, 0.0, cl, cr, mode, p)
    return np.array(der), dict(zip(OUTPUT_NAMES, out))


def _clipped(raw):
    """Lift-off: the product split's front and left fractions clipped to [0, 1], the total
    kept (the body pivots on the axle or side that stays down; thesis 3.1.1's split)."""
    total = raw.sum()
    front = min(max((raw[0] + raw[1]) / total, 0.0), 1.0)
    left = min(max((raw[0] + raw[2]) / total, 0.0), 1.0)
    return total * np.array([front * left, front * (1 - left), (1 - front) * left,
                             (1 - front) * (1 - left)])


def _wheels(o, key):
    return np.array([o[f"{key}{i}"] for i in range(1, 5)])


def pure_slips(p, o, vx, vy, wz):
    """Every slip component outside the band ε: the kinetic law alone, no stick candidate."""
    ht = p.half_track
    slips = (vx - wz * ht - o["rim_left"], vx + wz * ht - o["rim_right"], vy + wz * p.a,
             vy - wz * p.b)
    return min(abs(s) for s in slips) >= p.eps


def _assert_each_side_balances(p, der, o, case, sliding):
    """Each side's wheel equation ``j u̇ = τ/r − X_side − ρ`` (module docstring of
    ``test_model_terms.py``) with the rolling resistance ρ it allows: locked wheels none, a
    turning rim the kinetic ``fr N_side σ(u)`` (the smoothed sign over ε), a massless rim
    ``fr N_side sign(u)`` once it turns (Coulomb's, unsmoothed: the balance's root) and any
    ``|ρ| ≤ fr N_side`` while it stands or sticks; the delivered torque is the drive law at
    the rim's speed (the envelope, under the PI law ``kp (u* − u) + ki I`` in PI mode;
    the DC motor has its own tests, ``test_motor.py``).
    Tolerance 1e-7 N: the rim's root is found to 1e-10 N or 1e-12 m/s."""
    mode, (il, ir), cmds = case[-1], case[7], case[8]
    r = p.r
    free = mode in (MODE_TORQUE, MODE_PID)
    for side, (i, k) in enumerate(((1, 3), (2, 4))):
        key = ("left", "right")[side]
        tau, u = o[f"tau_{key}"], o[f"rim_{key}"]
        x_side = o[f"Fx{i}"] + o[f"Fx{k}"]
        cap = p.fr * (o[f"N{i}"] + o[f"N{k}"])
        rho = tau / r - x_side - p.j * der[3 + side]
        if mode == MODE_HOLD:
            assert rho == pytest.approx(0.0, abs=1e-7)
        elif mode == MODE_SPEED or p.j > 0.0 and sliding:
            assert rho == pytest.approx(cap * smooth_sign(u, p.eps), abs=1e-7)
        else:
            assert abs(rho) <= cap + 1e-7
            if sliding and u != 0.0 and p.j == 0.0:
                assert rho == pytest.approx(math.copysign(cap, u), abs=1e-7)
        if free and p.drive == DRIVE_ENVELOPE and (sliding or o["stuck"] == 1.0):
            integral = (il, ir)[side]
            wanted = (cmds[side] if mode == MODE_TORQUE
                      else p.speed_kp * (cmds[side] - u) + p.speed_ki * integral)
            assert tau == pytest.approx(envelope_clip(wanted, u, p.tau_max, p.v0), abs=1e-9)
            if mode == MODE_PID:
                rate = cmds[side] - u + (tau - wanted) / p.speed_kp
                assert der[5 + side] == pytest.approx(rate, abs=1e-9)


@pytest.mark.parametrize("case", STATES, ids=IDS)
def test_every_state_obeys_newton_and_the_contact_definitions(p3at, case):
    """The module docstring's first property, at each state of the catalogue. Tolerances:
    the equations are sums of the outputs, exact to round-off (1e-9 of the 10 m/s² and
    100 N scales); the stuck loads come from 3 passes of the rolling resistance's load
    dependence (``_STICK_LOAD_PASSES``, 1e-9 relative) and the sliding ones from the fixed
    point stopped at 1e-12 g, so the product split at ``A = ΣF/m`` is met to 1e-7 N."""
    name, model_name, changes, plane = case[:4]
    heading, (vx, vy, wz) = case[4], case[5]
    v, p = _params(p3at, model_name, changes, plane)
    der, o = _run(p, case)
    gb = gravity_body(plane, heading)
    m, izz = p.m, p.izz
    x = np.array([p.a, p.a, -p.b, -p.b])
    y = np.array([p.half_track, -p.half_track, p.half_track, -p.half_track])
    n, fx, fy = _wheels(o, "N"), _wheels(o, "Fx"), _wheels(o, "Fy")
    # Newton's three equations of the planar body with the outputs' own forces
    np.testing.assert_allclose(der[0], fx.sum() / m + gb[0] + wz * vy, atol=1e-8)
    np.testing.assert_allclose(der[1], fy.sum() / m + gb[1] - wz * vx, atol=1e-8)
    np.testing.assert_allclose(der[2], (x * fy - y * fx).sum() / izz, atol=1e-8)
    # the longitudinal slips' definition and the normal weight
    ht = p.half_track
    assert o["slip_left"] == pytest.approx(vx - wz * ht - o["rim_left"], abs=1e-12)
    assert o["slip_right"] == pytest.approx(vx + wz * ht - o["rim_right"], abs=1e-12)
    assert n.sum() == pytest.approx(m * G * math.cos(plane.slope), rel=1e-9)
    assert np.all(n >= 0.0)
    # a lifted wheel carries nothing; every contact inside its friction ellipse
    mux = p.mu
    muy = p.mu if p.law == contact.LAW_CIRCLE else p.mu_y
    for i in range(4):
        if n[i] == 0.0:
            assert fx[i] == 0.0 and fy[i] == 0.0, f"{name}: lifted wheel {i + 1} pulls"
        else:
            assert math.hypot(fx[i] / (mux * n[i]), fy[i] / (muy * n[i])) <= 1.0 + 1e-9
    _assert_each_side_balances(p, der, o, case, pure_slips(p, o, vx, vy, wz))
    # outside the band (no stick candidate, no blend) a contact that slides by ε or more
    # carries the kinetic Coulomb force on its ellipse, F = −N M² s/|M s|, M = diag(µx, µy)
    ht = p.half_track
    sx = np.array([vx - wz * ht - o["rim_left"], vx + wz * ht - o["rim_right"]] * 2)
    sy = np.array([vy + wz * p.a] * 2 + [vy - wz * p.b] * 2)
    if max(np.abs(sx).max(), np.abs(sy).max()) >= p.eps and p.law != contact.LAW_SHEAR:
        muy = p.mu if p.law == contact.LAW_CIRCLE else p.mu_y
        for i in range(4):
            if math.hypot(sx[i], sy[i]) >= p.eps:
                size = math.hypot(p.mu * sx[i], muy * sy[i])
                kinetic = (-n[i] * p.mu**2 * sx[i] / size, -n[i] * muy**2 * sy[i] / size)
                np.testing.assert_allclose((fx[i], fy[i]), kinetic, rtol=1e-9, atol=1e-7)
    # pure states: loads at the transfer the forces cause, the lightest raw load reported
    if o["stuck"] == 1.0 or pure_slips(p, o, vx, vy, wz):
        raw = loads(v, gb, fx.sum() / m, fy.sum() / m)
        np.testing.assert_allclose(n, _clipped(raw), atol=1e-7)
        assert o["min_load_ratio"] == pytest.approx(raw.min() / (m * G * math.cos(plane.slope)),
                                                  rel=1e-7, abs=1e-9)


SCALE = 1e-3
"""λ of the mass-scaling test: a 36 g robot, its wheel loads 0.05–0.3 N (below 1 N, so a
threshold written as a force in newtons instead of a fraction of a load would show)."""
FORCES = ("N1", "N2", "N3", "N4", "Fx1", "Fx2", "Fx3", "Fx4", "Fy1", "Fy2", "Fy3", "Fy4",
          "tau_left", "tau_right")


@pytest.mark.parametrize("case", STATES, ids=IDS)
def test_scaling_the_mass_and_the_torques_scales_every_force_and_no_motion(p3at, case):
    """The module docstring's second property: ``m, Izz, j, τ_max, kp, ki`` and the torque
    commands times λ = 1e-3 (the envelope drive in both runs; speed commands unchanged):
    the same derivatives (accelerations, rim accelerations, the PI integrals' rates), the
    same rims, slips, ``stuck`` and ``min_load_ratio``, every force and torque times λ.
    Tolerance 1e-7 relative (abs 1e-9 in m/s², m/s and N/λ): the solvers stop at relative
    or acceleration-scaled tests (1e-12 g, 1e-12 m/s) except the rim balance's 1e-10 N, which
    on the small robot's 0.1 N forces is 1e-9 of them; a term that does not scale moves a
    result by the size of that term (the weakest checked here, a 1 N threshold on 0.1 N
    loads, by all of it)."""
    _, model_name, changes, plane = case[:4]
    _, p = _params(p3at, model_name, changes, plane)
    p = p._replace(drive=DRIVE_ENVELOPE)
    s = p._replace(m=SCALE * p.m, izz=SCALE * p.izz, j=SCALE * p.j,
                   tau_max=SCALE * p.tau_max, speed_kp=SCALE * p.speed_kp,
                   speed_ki=SCALE * p.speed_ki)
    mode = case[-1]
    cmds = case[-2] if mode != MODE_TORQUE else tuple(SCALE * c for c in case[-2])
    der, o = _run(p, case)
    der_s, o_s = _run(s, (*case[:-2], cmds, mode))
    np.testing.assert_allclose(der_s, der, rtol=1e-7, atol=1e-9)
    for key in OUTPUT_NAMES:
        if key.startswith("current"):
            assert math.isnan(o[key]) and math.isnan(o_s[key])  # no motor: no current
        elif key in FORCES:
            assert o_s[key] / SCALE == pytest.approx(o[key], rel=1e-7, abs=1e-9), key
        else:
            assert o_s[key] == pytest.approx(o[key], rel=1e-7, abs=1e-9), key


@pytest.mark.parametrize("scale", [1.0, SCALE])
@pytest.mark.parametrize("vel,heading", [((0.1, -0.4, 0.3), 1.0), ((-0.3, 0.5, -0.6), -2.0),
                                         ((0.5, 0.2, 0.8), 0.3)])
def test_sliding_loads_take_three_newton_passes_sideways_and_on_a_small_robot(p3at, vel,
                                                                               heading, scale):
    """``test_model_terms.py``'s quadratic convergence of the sliding loads (Newton on the
    bilinear product split, exact for the slip model, whose rims are states) with both load
    transfers at work: held wheels sliding sideways and lengthwise on the 12° plane, so that
    the lateral rows of the Jacobian count (``A_y`` moves the left/right split as much as
    ``A_x`` the front/rear one), and on the 36 g robot (λ = 1e-3, loads under 1 N). Three
    passes from the static split match 40 passes to 1e-12 relative (Newton squares a first
    error of ~1e-3 to ~1e-6 and ~1e-12 of it; substitution, contracting by 0.5–0.7, or a
    Newton step with a wrong Jacobian row, converging linearly, would keep over 1e-5)."""
    v = p3at.with_changes(**{"contact.law": "anisotropic"})
    p = slip.params(v, SLOPE, CONVERGED)
    p = p._replace(m=scale * p.m, izz=scale * p.izz, j=scale * p.j)
    few = p._replace(n_iter=3)
    args = (heading, *vel, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, MODE_HOLD)
    n = np.array(contact.dynamics(*args, p)[1][:4])
    n3 = np.array(contact.dynamics(*args, few)[1][:4])
    one = np.array(contact.dynamics(*args, p._replace(n_iter=1))[1][:4])
    assert np.abs(one - n).max() > 1e-5 * n.max()  # one pass is not there yet
    np.testing.assert_allclose(n3, n, rtol=1e-12)


# ---- the stick test's helpers at their boundaries (hand values) ---------------------------

def _flat(p3at, **fields):
    return coulomb.params(p3at, ss.FLAT, CONVERGED)._replace(**fields)


@pytest.mark.parametrize("scale", [1.0, 2.0**-10])
def test_feasible_reads_each_contacts_own_ellipse_exactly_at_its_limit(p3at, scale):
    """``_feasible``: contact i is within its limit iff
    ``(X_side/(µ N_side))² + (Y_axle/(µy N_axle))² ≤ 1`` (its side's traction and its axle's
    lateral force, shared like the loads). Loads 16, 32, 64, 128 N (times 2⁻¹⁰ as well: a
    30 g robot, loads under 1 N; powers of two keep every ratio exact), µ = 0.5, µy = 0.25.
    For each contact alone: its side's traction and its axle's lateral force at 0.71 of
    their limits (utilisation 1.004) is refused, at 0.70 (0.990) held, while every other
    contact carries at most one of the two (0.71 < 1). Traction exactly µ N_side with no
    lateral force is on the ellipse: held. A lifted side (N_L = 0) may keep a force sum
    only at round-off, 1e-12 of the weight: 0.5e-12 m g held, 2e-12 m g refused."""
    p = _flat(p3at, mu=0.5, mu_y=0.25)
    n = tuple(scale * x for x in (16.0, 32.0, 64.0, 128.0))
    side_load = (n[0] + n[2], n[1] + n[3])
    axle_load = (n[0] + n[1], n[2] + n[3])
    for contact_i, (side, axle) in enumerate(((0, 0), (1, 0), (0, 1), (1, 1))):
        for f, held in ((0.71, False), (0.70, True)):
            x = [0.0, 0.0]
            y = [0.0, 0.0]
            x[side] = f * p.mu * side_load[side]
            y[axle] = f * p.mu_y * axle_load[axle]
            assert contact._feasible(n, x[0], x[1], y[0], y[1], p) is held, (contact_i, f)
    for side in (0, 1):
        x = [0.0, 0.0]
        x[side] = p.mu * side_load[side]  # exactly on the ellipse
        assert contact._feasible(n, x[0], x[1], 0.0, 0.0, p)
        x[side] *= 1.0 + 2.0**-40
        assert not contact._feasible(n, x[0], x[1], 0.0, 0.0, p)
    lifted = (0.0, 32.0, 0.0, 128.0)
    w = p.m * p.g
    assert contact._feasible(lifted, 0.5e-12 * w, 0.0, 0.0, 0.0, p)
    assert not contact._feasible(lifted, 2e-12 * w, 0.0, 0.0, 0.0, p)
    assert contact._feasible(lifted, 0.0, 0.3 * p.mu * 160.0, 0.1 * p.mu_y * 32.0,
                             0.1 * p.mu_y * 128.0, p)


def test_powers_count_each_slip_component_outside_the_dead_zone(p3at):
    """``_powers``: contact i's stuck force on its residual slip, per newton of load,
    ``X_side/N_side σ_side + Y_axle/N_axle σ_axle`` (load-proportional shares), a component
    under ``δ = 1e-3 ε`` counted as 0. Loads 16, 32, 64, 128 N and sums giving ±0.1 N per
    newton on each side and axle (X_L = 8, X_R = −16, Y_f = 4.8, Y_b = −19.2 N); slips at
    2δ or 3δ (counted) and ±δ/2 (not), each component in turn inside and outside. Exact to
    round-off (1e-12 relative)."""
    p = _flat(p3at)
    d = 1e-3 * p.eps
    n = (16.0, 32.0, 64.0, 128.0)
    sums = (8.0, -16.0, 4.8, -19.2)
    per = (0.1, -0.1, 0.1, -0.1)  # X_L/N_L, X_R/N_R, Y_f/N_f, Y_b/N_b
    for slips in ((2 * d, 0.5 * d, -0.5 * d, 3 * d), (0.5 * d, 2 * d, 3 * d, -0.5 * d)):
        kept = [s if abs(s) >= d else 0.0 for s in slips]
        px = (per[0] * kept[0], per[1] * kept[1])
        py = (per[2] * kept[2], per[3] * kept[3])
        expected = (px[0] + py[0], px[1] + py[0], px[0] + py[1], px[1] + py[1])
        got = contact._powers(n, *sums, *slips, p)
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-20)


def test_decay_rate_is_where_each_stuck_element_stops_working(p3at):
    """``_decay_rate``: each element's power is linear in the decay rate,
    ``P(k) = P(0) + k (P(k0) − P(0))/k0``; an element doing work above the tolerance
    ``1e-9 g ε`` per newton at ``k0`` needs ``k = −P(0)/slope`` (zero work), the largest
    over the elements; a slope ≥ 0 (faster decay does not help) has no such rate: negative.
    Here k0 = 1/s, ε = 0.01 m/s, g = 9.80665: tolerance 9.8e-11 W/N."""
    p = _flat(p3at)
    zeros = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

    def rate(w0, w1):
        return contact._decay_rate(1.0, w0 + zeros[len(w0):], w1 + zeros[len(w1):], p)

    assert rate((2e-3,), (1e-3,)) == pytest.approx(2.0, rel=1e-8)  # P(k) = 2e-3 − 1e-3 k
    assert rate((2e-3, 5e-3), (1e-3, 3e-3)) == pytest.approx(2.5, rel=1e-8)  # the larger
    assert rate((1e-3,), (1e-3,)) < 0.0  # slope 0
    assert rate((0.5e-3,), (1e-3,)) < 0.0  # slope 5e-4 > 0
    assert rate((2e-9,), (1e-9,)) == pytest.approx(2.0, rel=1e-8)  # 1e-9: ten tolerances
    assert rate((1e-10,), (5e-11,)) == 1.0  # half the tolerance: not working, k0 kept


def test_lateral_at_limit_with_a_contact_without_lateral_force_or_on_a_lifted_side(p3at):
    """``_lateral_at_limit`` as in ``test_contact_edges.py``'s closed forms (equal loads 50 N,
    traction at ux = 0.6, the front axle's lateral at uy = 1: λ = √(1 − 0.36) = 0.8) with
    the rear axle carrying no lateral force (those contacts decide nothing), and with the
    left side lifted: its wheels carry no traction (then the right side decides) or are
    left one (−1: its free rims would spin, the state slides)."""
    p = _flat(p3at)
    n = (50.0, 50.0, 50.0, 50.0)
    cx, cy = p.mu * 100.0, p.mu_y * 100.0
    assert contact._lateral_at_limit(n, 0.6 * cx, 0.6 * cx, cy, 0.0, p) == pytest.approx(0.8)
    lifted = (0.0, 50.0, 0.0, 50.0)
    cy_lifted = p.mu_y * 50.0
    got = contact._lateral_at_limit(lifted, 0.0, 0.6 * cx, cy_lifted, cy_lifted, p)
    assert got == pytest.approx(0.8)
    assert contact._lateral_at_limit(lifted, 1.0, 0.6 * cx, cy_lifted, cy_lifted, p) == -1.0


@pytest.mark.parametrize("tau_l,share,clipped", [(3.0, 0.5, "L+"), (3.0, -0.5, "R-"),
                                                 (-3.0, 0.5, "R+"), (-3.0, -0.5, "L-")])
def test_parked_split_meets_each_of_its_four_rolling_limits_on_unequal_sides(p3at, tau_l,
                                                                              share, clipped):
    """The coulomb model parked across a 10° slope (g_y = g sin α: the downhill side carries
    more, so the sides' static rolling limits ``c = fr N_side`` differ, c_L = 9.0 N,
    c_R = 5.8 N), torques ``τ_L/r = ±3 c_L`` and ``τ_R/r = S − τ_L/r``: the hold needs
    ``ρ_L + ρ_R = S`` (the wheel equations with the body at rest, ``X_L + X_R = 0``), here
    ``S = ±0.5 (c_L + c_R)``. The least-norm split leans ρ of the side with the big torque
    its way and ρ of the other side against it (each cuts its own side's traction), so it
    is clipped at the first of the two limits it reaches: ``ρ_L = ±c_L`` where that leaves
    the other side within its own, ``|S ∓ c_L| ≤ c_R``, else the other side's ``ρ_R = ∓c_R``
    (the norm is convex in the split, so the constrained minimum is the clipped one). The
    four cases put the split on each of the four bounds; still held (``ok``). Exact to
    round-off: 1e-12 relative."""
    p = _flat(p3at)
    plane = ss.Plane.from_degrees(10.0, 0.0)
    gb = gravity_body(plane, math.pi / 2)  # heading across the slope: gravity to the left
    v = p3at
    n = loads(v, gb, 0.0, -gb[1])  # at rest: A = −g in the plane
    c_l, c_r = p.fr * (n[0] + n[2]), p.fr * (n[1] + n[3])
    assert c_l > 1.5 * c_r  # the sides differ
    s = share * (c_l + c_r)
    tl = tau_l * c_l * p.r
    tr = (s - tau_l * c_l) * p.r
    ok, acc, _, rho, _, _ = contact._stick_free(0.0, 0.0, 0.0, 0.0, 0.0, tl, tr, *gb, p.k_stick,
                                                p)
    expected = {"L+": (c_l, s - c_l), "L-": (-c_l, s + c_l), "R+": (s - c_r, c_r),
                "R-": (s + c_r, -c_r)}[clipped]
    assert ok
    np.testing.assert_allclose(rho, expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(acc, 0.0, atol=1e-12)  # at rest: nothing to decay


@pytest.mark.parametrize("vx", [-5e-4, -2e-3])
@pytest.mark.parametrize("tau", [0.3, 0.5])
def test_parked_wheels_rolling_back_under_a_forward_torque_do_no_positive_work(p3at, vx, tau):
    """The coulomb model parked on the flat, creeping backwards (vx < 0, inside ε: the wheels
    turn back at u = vx, more than the dead zone 1e-3 ε) under equal forward torques below
    the hold (2τ/r < fr m g): the stuck candidate's rolling resistance must not push the
    rotation, ``ρ u ≥ 0``, so with ``u < 0`` each side's ``ρ ≤ 0``. The hold needs
    ``ρ_L + ρ_R = 2τ/r + m k vx`` (the wheel equations with ``m v̇x = X_L + X_R = −m k vx``),
    positive at the preset's decay rate k = 50/s (``m k |vx|`` 0.9–3.6 N, ``2τ/r`` 5.6–9.3 N):
    the decay is raised until the rolling resistance does no work, ``ρ = 0``, so
    ``m v̇x = 2τ/r`` (the torques alone decelerate the creep; ``X_side = τ/r``). Tolerance
    1e-8 relative: the raised rate carries a 1e-9 margin (``_decay_rate``)."""
    p = _flat(p3at)
    der, out = contact.dynamics(0.0, vx, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, tau, tau,
                                MODE_TORQUE, p)
    o = dict(zip(OUTPUT_NAMES, out))
    assert p.m * p.k_stick * abs(vx) < 2 * tau / p.r  # the decay alone would need ρ > 0
    assert o["stuck"] == 1.0
    assert der[0] == pytest.approx(2 * tau / (p.r * p.m), rel=1e-8)
    assert o["Fx1"] + o["Fx3"] == pytest.approx(tau / p.r, rel=1e-8)
    assert o["Fx2"] + o["Fx4"] == pytest.approx(tau / p.r, rel=1e-8)


@pytest.mark.parametrize("tau", [6.0, 10.0])
def test_the_state_at_the_contacts_limit_meets_the_kinetic_law_at_the_bands_edge(p3at, tau):
    """Opposite torques ∓τ on the coulomb model at rest on the flat, turning at a residual yaw
    rate that puts the front axle's lateral slip ``wz a`` at the band's edge ε (1 ∓ 1e-9):
    the stuck forces do not fit beside the traction, so inside the band the contacts are
    held at their limit and that state is blended with the kinetic law by ``λ (1 − x⁴)``
    (``x = max|σ|/ε``), 0 at ``x = 1``; just outside, the kinetic law alone. The two meet:
    every derivative and output within 1e-6 (the weight at ``x = 1 − 1e-9`` is 4e-9 λ, times
    differences of at most 60 rad/s² or 100 N). Without the blend the state jumped there
    (issue 25: the solver chattered on the band's edge)."""
    p = _flat(p3at)
    runs = []
    for f in (1.0 - 1e-9, 1.0 + 1e-9):
        wz = p.eps * f / p.a  # a > b: the front axle's slip is the largest component
        der, out = contact.dynamics(0.0, 0.0, 0.0, wz, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -tau, tau,
                                    MODE_TORQUE, p)
        runs.append((np.array(der), np.array(out)))
    assert runs[0][1][OUTPUT_NAMES.index("stuck")] == 0.0  # not held: at the limit
    np.testing.assert_allclose(runs[0][0], runs[1][0], atol=1e-6)
    np.testing.assert_allclose(runs[0][1], runs[1][1], atol=1e-6)
