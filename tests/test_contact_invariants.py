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

Frames, wheel numbering and units as in ``test_model_terms.py``.
"""

import math

import numpy as np
import pytest
from test_model_terms import CONVERGED, gravity_body, loads

import skidsteer as ss
from skidsteer.models import coulomb, slip
from skidsteer.physics import contact
from skidsteer.vehicle import STANDARD_GRAVITY as G
from skidsteer.physics.drive import envelope_clip
from skidsteer.physics.friction import smooth_sign
from skidsteer.physics.contact import (
    DRIVE_ENVELOPE,
    MODE_HOLD,
    MODE_PID,
    MODE_SPEED,
    MODE_TORQUE,
    OUTPUT_NAMES,
)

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
