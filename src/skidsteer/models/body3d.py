"""``body3d``: the chassis as a free rigid body (6 DOF) on any terrain, wheels as discs.

The ``slip`` model's tyre, drive and wheel-spin physics (:mod:`skidsteer.physics.contact`,
:mod:`skidsteer.physics.drive`) on ground that need not be a plane: each wheel meets the terrain at its
own contact point with its own normal, the normal force comes from a compliant contact (the
tyre, and a suspension where the vehicle file has a ``[suspension]`` table), and a wheel can
leave the ground and land again. Derivations below are our own unless cited.

State (SI; world frame W of :mod:`skidsteer.physics.terrain`, REP-103, z up; body frame B at the CG)::

    x, y [m]              CG position in W (horizontal)
    vx, vy, vz [m/s]      CG velocity in B
    wx, wy, wz [rad/s]    body rates in B
    z [m]                 CG height in W
    qw, qx, qy, qz [1]    attitude: unit quaternion, scalar first, B → W (R_WB = R(q));
                          non-singular in every attitude (no gimbal lock at ±90° pitch)
    omega_left, omega_right [rad/s]   each side's wheel spin (two chained wheels a side)
    int_left, int_right [m]           integrals of the PI loop's rim-speed errors

(``x`` … ``omega_right`` are consecutive: the Rosenbrock method's Jacobian columns,
:func:`skidsteer.backends.compiled.jacobian_columns`, cover the contact's stiff modes in
``z``, the attitude and the position, which sets the ground height under each wheel. The
contact search reads only the position and the attitude (:data:`contact_states`), so the
compiled Jacobian's other columns reuse the unperturbed state's search,
:func:`rhs_contacts`, :func:`skidsteer.backends.compiled.jacobian_contacts`.)

Rigid body (Newton–Euler in B; Greenwood, "Principles of Dynamics", 2nd ed., 1988, 7.2)::

    m (v̇ + ω × v) = F_B + m Rᵀ g_W            g_W = (0, 0, −g)
    I ω̇ + ω × I ω = M_B − J (ω̇_L + ω̇_R) e_y    I = diag(ixx, iyy, izz)
    ṗ_W = R v,   q̇ = ½ q ⊗ (0, ω) + k_q (1 − |q|²) q

``F_B``, ``M_B``: the contact forces and their moments about the CG. The second term of the
Euler equation is the reaction of the wheels' spin acceleration (the sides' rotating inertia
``J``, ``[motor] side_inertia``, spins about body y; the wheels' gyroscopic moment
``ω × J ω_w e_y`` is neglected, 0.3 % of the body's at the P3-AT's 1 m/s). ``k_q = 1/s`` pulls
the quaternion back to unit length without changing the rotation (the rotation uses ``q/|q|``).

Contact geometry (one contact per wheel, derivation). Wheel ``i``'s centre ``c`` is fixed in
B at ``(xᵢ, yᵢ, −(h − r) − δ₀ᵢ)``; ``δ₀ᵢ`` is its compression under the static load split on
level ground, so that the CG stands at the vehicle's measured ``cg_height`` ``h`` there. The
wheel is a disc of radius ``r`` in the plane through ``c`` normal to its axle ``e_y``
(body y in W). In that plane take the orthonormal axes ``e₁ = (e_y × ẑ)/|e_y × ẑ|``
(horizontal, forward) and ``e₂ = e₁ × e_y`` (upward); the terrain ``z = S(x, y)`` cuts the
plane in the profile ``q(u) = c + u e₁ + v(u) e₂`` where ``v`` solves ``f(u, v) = c_z + v e₂z −
S(c_xy + u e₁xy + v e₂xy) = 0`` (Newton steps in ``v`` from ``v = 0``, or at the Gauss–Newton
search's next ``u`` below from the tangent line's ``v``, with ``∂f/∂v = e₂z − ∇S·e₂xy``, until
the point moves less than 1e-13 m, at most 8: exact after the first on a plane, which is linear
in ``v``, and on a level wheel, whose ``e₂`` is vertical; from the tangent line, exact at once
on a plane; a rolled wheel against a steep face needs several). The contact point is the point
of the profile nearest the centre (Wong, "Theory of Ground Vehicles", 4th ed., 2008, 5.1: a
rigid wheel on an obstacle is loaded along the line from the point of contact to its centre)::

    u* = argmin D(u),   D = u² + v(u)²,   d = √D(u*),   δ = r − d (penetration)
    n = (c − q(u*))/d   (contact normal, in the wheel plane, from the ground to the centre)

found by Gauss–Newton on the profile's tangent line, ``v ≈ vₖ + v′ₖ (u − uₖ)`` with
``v′ = ∇S·e₁xy / ∂f/∂v``, whose minimum of ``u² + v²`` is ``u = v′ (v′ uₖ − vₖ)/(1 + v′²)``
(exact in one step on a plane), a step taken only where it lowers ``D``. Against a step the
nearest point of the profile is the edge itself as soon as the edge is nearer than the ground
below the centre, so the edge pushes the wheel along the line from the edge to the centre,
not only up. Where the terrain has features sharper than the wheel (a curvature radius below
``r``, e.g. a sill's edge: :func:`sharpness`), the terrain itself cuts ``|u| ≤ r`` into the
smooth pieces of its profile (a step's flats, arcs and face, exactly; a heightmap's cells:
:func:`skidsteer.physics.terrain.kernel.next_break`), on each of which ``D`` has at most one
minimum (a cell: unless a crest sharper than the wheel lies inside it); every piece whose ends
bracket a sign change of ``D′`` from − to + holds one, refined by regula falsi
(:func:`wheel_contacts`), and each is a contact (the nearest three a wheel): a wheel against a
step bears on the ground below and on the edge at once, each with its own normal, force and
friction limit, and an edge ahead is found, at its geometric nearest point, as soon as it is
the nearest point of its piece (no samples to fall between: a contact appears at zero
penetration and does not vanish while it penetrates, as it did from 9 samples,
docs/notes/2026-12-24-body3d-sill-stall.md). On a smooth profile (curvature radius above ``r``
everywhere: planes, ramps, gentle bumps) the nearest point is unique within reach of the centre
and one contact, found from under the centre, is the wheel's.

Normal force (compliant contact). Without ``[suspension]`` the tyre is the only compliance:
Hunt & Crossley's (1975, ASME J. Appl. Mech. 42:440) contact with exponent 1, in the form of
Marhefka & Orin (1999, IEEE Trans. SMC-A 29:566)::

    N = max(0, k_t δ + λ δ δ̇)   for δ > 0, else 0,      δ̇ = −v_c · n

``v_c`` the wheel centre's velocity (the disc is round: rolling does not change ``δ``). The
damping vanishes at first touch (no sticky pull at separation) and grows with ``δ``.
``k_t = N_s / d_t`` with the tyre deflection ``d_t`` = :data:`TYRE_DEFLECTION` under the mean
static wheel load ``N_s = m g / 4`` (the assumption behind the preset's ``patch_length``), and
``λ = 2 ζ √(k_t m/4) / d_t`` gives damping ratio ζ = :data:`TYRE_DAMPING_RATIO` to a corner's
vertical mode at the static load. With ``[suspension]`` (stiffness ``k_s``, damping ``c_s``,
travel ``L_s``) the wheel's own mass is lumped with the chassis (no wheel hop) and the spring
and the tyre are in series; with ``k_t ≫ k_s`` the pair is the spring until the travel is
used, then the bump stop and the tyre::

    N = max(0, k_s min(δ, L_s) + c_s δ̇ [δ < L_s] + (k_t + λ δ̇) max(δ − L_s, 0))

so the static deflection is load / ``k_s`` within the travel. Its potential
``½ k_s min(δ, L_s)² + k_s L_s (δ − L_s)⁺ + ½ k_t ((δ − L_s)⁺)²`` is the ``contact_energy``
output.

Tyre forces, in the contact's own tangent plane: ``t₁ = (e_y × n)/|e_y × n|`` (rolling
direction) and ``t₂ = n × t₁``. The slip velocity of the contact (thesis 3.1.2 in 3D) is the
body's velocity at the contact point ``q`` less the rim's, ``s = (v_q·t₁ − u_side, v_q·t₂)``
with ``v_q = R v + ω_W × (q − p)`` and the rim speed ``u = ω_side r``; the force
``F = N µ_f f(s)`` is the vehicle's friction law (:func:`skidsteer.physics.contact.unit_force`, one
friction limit per contact) scaled by the terrain's local friction factor ``µ_f`` (the laws are
linear in µ). The contact applies ``N n + F₁ t₁ + F₂ t₂`` at ``q``. Each side's spin::

    j u̇ = τ/r − ΣF₁ − ρ,   ρ = f_r ΣN σ(u)        (:mod:`skidsteer.physics.contact`, j = J/r²)

with the drive torque ``τ`` of :func:`skidsteer.physics.contact.drive_torque` (torque and PI modes;
speed and hold modes prescribe ``u``). There is no exact stick: every mode uses the smoothed
law (the stick tests of :mod:`skidsteer.physics.contact` assume the body keeps its roll and pitch).

Tip-over. ``tip_margin`` (m) is the static stability margin: the smallest signed horizontal
distance from the CG's vertical projection to the edges of the wheels' footprint (the
quadrilateral of the wheels' lowest points at static compression; positive inside). Once it
is negative gravity's moment about the downhill edge overturns the robot: the backends log a
``tipover`` event at the first sample past it (:func:`skidsteer.backends.tipover_event`).
The chassis has no collision shape, so its motion after that is not physical; once the margin
is below minus half the track (the robot on its side) the state freezes (ẏ = 0): the run is
over, its samples hold the last pose.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from ..physics import contact
from ..physics.contact import (
    MODE_HOLD,
    MODE_PID,
    MODE_SPEED,
    MODE_TORQUE,
    ContactParams,
    drive_torque,
    unit_force,
)
from ..physics.friction import smooth_sign
from ..physics.loads import TYRE_DAMPING_RATIO, TYRE_DEFLECTION, tyre_spring
from ..physics.terrain import FLAT, Plane, surface
from ..physics.terrain.kernel import next_break
from ..vehicle import STANDARD_GRAVITY, Vehicle
from .options import ModelOptions

name = "body3d"
state_names = ("x", "y", "vx", "vy", "vz", "wx", "wy", "wz", "z", "qw", "qx", "qy", "qz",
               "omega_left", "omega_right", "int_left", "int_right")
state_units = ("m", "m", "m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s", "m", "1", "1", "1",
               "1", "rad/s", "rad/s", "m", "m")
output_names = contact.OUTPUT_NAMES[:-1] + (
    "contact_z1", "contact_z2", "contact_z3", "contact_z4", "tip_margin", "kinetic_energy",
    "potential_energy", "contact_energy", "min_load_ratio")
""":data:`skidsteer.physics.contact.OUTPUT_NAMES` (``Fx``/``Fy``: each contact's force along its own
``t₁``/``t₂``, N; ``stuck`` always 0) and: the contact points' terrain heights (m, W);
``tip_margin`` (m); kinetic energy (body, and the wheels' spin), potential energy ``m g z``
and the contacts' stored energy (J); last, ``min_load_ratio``: the smallest wheel load over the
weight, or a lifted wheel's clearance over ``r`` (negative: off the ground)."""
modes = ("torque", "hold", "speed", "pid")
any_terrain = True
"""Runs on any :class:`~skidsteer.physics.terrain.Terrain` (the plane models need a plane)."""
evaluation_rate = 100_000
"""Right-hand-side calls a simulated second before a run counts as stalled
(:func:`skidsteer.backends.evaluation_cap`): every landing of a wheel is an impact the
stiff solver resolves (the ``bumps`` run takes about 3,000 a second)."""
tolerances = (1e-6, 1e-6)
"""``(rtol, atol)``. The absolute tolerance is the plane models' 1e-9 raised to 1e-6: the
body's own states ring about zero after every torque step (pitch rate, heave: the tyres'
modes near 70 rad/s), and an atol of 1e-9 rad/s resolves that ringing to 1e-9 at 3.6 times
the evaluations (straight: 5,701 against 1,603) for no figure's sake. At 1e-6 (1 µm,
1 µm/s, 1 µrad/s) the figures stay as close to a 1e-10/1e-13 reference as ``slip``'s at its
1e-9 (straight distance 3e-9 against 3e-8 relative, incline 8e-9 against 8e-9; the curve's
circle 9e-6, 6 µm; ``benchmarks/bench_body3d.py accuracy``)."""

_GN_STEPS = 3  # Gauss–Newton steps of the nearest point: exact after 1 on a plane
_V_STEPS = 8  # most Newton steps of a profile point's v: exact after 1 on a level wheel
_SAME_POINT = 1e-13  # m: a point moved less than this is the same point (round-off of 0.1 m)
_BRACKET_STEPS = 40  # most regula falsi steps of a piece's local minimum (to 1e-12 m)
_QUAT_GAIN = 1.0  # k_q, 1/s

_EXTRA = ("ixx", "iyy", "k_tyre", "lam_tyre", "k_susp", "c_susp", "travel", "x_c1", "x_c2",
          "x_c3", "x_c4", "y_c1", "y_c2", "y_c3", "y_c4", "z_c1", "z_c2", "z_c3", "z_c4",
          "h_foot1", "h_foot2", "h_foot3", "h_foot4", "pieces", "grid")
Body3dParams = namedtuple("Body3dParams", ContactParams._fields + _EXTRA)
"""Flat parameters of :func:`rhs`: :class:`~skidsteer.physics.contact.ContactParams` (the
friction law's and the drive's) and the body's: inertia, contact compliance, the wheel centres
in B (m), the footprint's depth below each centre (m), whether the contact search goes piece by
piece (:func:`wheel_contacts`) and the terrain's kernel grid (``grid``, read by
:func:`surface`)."""

def sharpness(terrain, r: float) -> float:
    """The largest curvature of ``terrain``'s profiles times the wheel radius ``r`` (m): above
    1/2 the nearest point is searched by sampling (module docstring). Steps and ramps: their
    arcs' radii; bumps: ``Σ|a| k²``; a heightmap: its nodes' largest second difference over
    the cell size squared (the bicubic's curvature is of that size)."""
    from ..physics.terrain import Bumps, Heightmap, Ramp, Step

    if isinstance(terrain, Step):
        return r / terrain.edge_radius
    if isinstance(terrain, Ramp):
        return r / terrain.radius
    if isinstance(terrain, Bumps):
        w = terrain.grid(1.0).waves
        return r * float(np.sum(np.abs(w[:, 2]) * (w[:, 0] ** 2 + w[:, 1] ** 2)))
    if isinstance(terrain, Heightmap):
        return r * terrain.curvature()
    return 0.0


def _stiffness(vehicle: Vehicle) -> tuple[float, float]:
    """``(k_t N/m, λ N·s/m²)`` of the tyre (module docstring)."""
    k, c = tyre_spring(vehicle.mass.mass, TYRE_DEFLECTION, TYRE_DAMPING_RATIO)
    return k, c / TYRE_DEFLECTION  # Hunt-Crossley: λ δ δ̇ is c δ̇ at the static deflection


def compression(load: float, k_tyre: float, suspension) -> float:
    """Static compression ``δ`` (m) of a wheel carrying ``load`` (N): the inverse of the
    force law at rest."""
    if suspension is None:
        return load / k_tyre
    ks, travel = suspension.stiffness, suspension.travel
    if load <= ks * travel:
        return load / ks
    return travel + (load - ks * travel) / k_tyre


def params(vehicle: Vehicle, terrain, options: ModelOptions | None = None):
    """Flat parameters: those of :func:`skidsteer.models.slip.params` and the body's."""
    from . import slip

    base = slip.params(vehicle, FLAT, options)  # its plane fields are unused here
    g, ms = vehicle.geometry, vehicle.mass
    k_t, lam = _stiffness(vehicle)
    s = vehicle.suspension
    centres, dz = wheel_centres(vehicle)
    xs, ys, zc = centres.T
    return Body3dParams(
        *base, ms.ixx, ms.iyy, k_t, lam, 0.0 if s is None else s.stiffness,
        0.0 if s is None else s.damping, 0.0 if s is None else s.travel, *xs, *ys, *zc,
        *(g.wheel_radius - d for d in dz),
        1 if sharpness(terrain, g.wheel_radius) > 0.5 else 0,
        terrain.grid(vehicle.tyre.friction_coefficient))


def check_mode(vehicle: Vehicle, mode: str) -> None:
    """Every mode runs on a vehicle with ``[contact]`` and ``[motor]`` (checked by params)."""


def method_for(mode: str, vehicle, inputs=None) -> str:
    """LSODA (compiled: the Rosenbrock method) in every mode: the compliant contact is stiff
    (a corner's vertical mode at ``√(k_t/(m/4))`` ≈ 70 rad/s on the P3-AT's tyres, its
    tangential slip inside the band ε much faster)."""
    return "LSODA"


def rotation(qw, qx, qy, qz):
    """``R_WB`` (row-major 9-tuple) of the quaternion ``q/|q|`` (scalar first)."""
    s = 1.0 / math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    w, x, y, z = qw * s, qx * s, qy * s, qz * s
    return (1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
            2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
            2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y))


def profile_point(cx, cy, cz, u, v0, e1x, e1y, e2x, e2y, e2z, g):
    """``(v, v′, z, µ factor)`` of the wheel-plane profile at ``u`` (module docstring), its
    Newton steps from ``v = v0`` (m)."""
    bx, by = cx + u * e1x, cy + u * e1y
    v = v0
    zs = sx = sy = mu = 0.0
    lean = math.sqrt(e2x * e2x + e2y * e2y)  # metres the sample moves per metre of v
    for _ in range(_V_STEPS):
        zs, sx, sy, mu, _inside = surface(bx + v * e2x, by + v * e2y, g)
        fv = e2z - (sx * e2x + sy * e2y)
        step = (cz + v * e2z - zs) / fv
        v -= step
        if abs(step) * lean < _SAME_POINT:  # the next sample would be this one
            break
    fv = e2z - (sx * e2x + sy * e2y)
    return v, (sx * e1x + sy * e1y) / fv, zs, mu


def nearest_point(cx, cy, cz, e1x, e1y, e2x, e2y, e2z, r, g):
    """``(u*, v(u*), terrain height there, µ factor)``: the profile point nearest the centre
    on a smooth profile, by Gauss–Newton from under the centre (module docstring)."""
    u = 0.0
    v, dv, zs, mu = profile_point(cx, cy, cz, u, 0.0, e1x, e1y, e2x, e2y, e2z, g)
    best = v * v
    for _ in range(_GN_STEPS):
        un = dv * (dv * u - v) / (1.0 + dv * dv)
        un = min(max(un, -r), r)
        if abs(un - u) < _SAME_POINT:  # converged: the step would not move the point
            break
        # from the tangent line's v at un: exact on a plane, so its Newton stops at once
        vn, dvn, zn, mun = profile_point(cx, cy, cz, un, v + dv * (un - u), e1x, e1y, e2x, e2y,
                                         e2z, g)
        if un * un + vn * vn >= best:
            break
        u, v, dv, zs, mu, best = un, vn, dvn, zn, mun, un * un + vn * vn
    return u, v, zs, mu


def local_minimum(cx, cy, cz, lo, hi, glo, ghi, e1x, e1y, e2x, e2y, e2z, g):
    """``(u*, v, z, µ factor)`` of the stationary point of ``D(u) = u² + v²`` between ``lo``
    and ``hi`` (m), where ``D′/2 = u + v v′`` is ``glo < 0`` and ``ghi > 0``: the Illinois
    variant of regula falsi (Dowell & Jarratt 1971, BIT 11:168), which keeps the bracket."""
    u = 0.5 * (lo + hi)
    side = 0
    for _ in range(_BRACKET_STEPS):
        u = (lo * ghi - hi * glo) / (ghi - glo)
        v, dv, zs, mu = profile_point(cx, cy, cz, u, 0.0, e1x, e1y, e2x, e2y, e2z, g)
        gu = u + v * dv
        if abs(gu) < 1e-13:
            break
        if gu < 0.0:
            lo, glo = u, gu
            if side == -1:
                ghi *= 0.5
            side = -1
        else:
            hi, ghi = u, gu
            if side == 1:
                glo *= 0.5
            side = 1
        if hi - lo < 1e-12:
            break
    v, dv, zs, mu = profile_point(cx, cy, cz, u, 0.0, e1x, e1y, e2x, e2y, e2z, g)
    return u, v, zs, mu


def wheel_contacts(cx, cy, cz, e1x, e1y, e2x, e2y, e2z, r, pieces, g):
    """The wheel's contact candidates: ``(count, (u, v, z, µ factor) × 3)``.

    A smooth profile (``pieces`` = 0): one, the nearest point (:func:`nearest_point`). A
    sharper one: the terrain cuts ``|u| ≤ r`` into its smooth pieces
    (:func:`skidsteer.physics.terrain.kernel.next_break`), on each of which the distance has
    at most one minimum; a piece whose ends have ``D′ < 0`` and ``D′ ≥ 0`` holds one,
    refined by :func:`local_minimum`; the nearest three are kept (module docstring: a wheel
    against a step's face bears on the ground and on the edge at once)."""
    if pieces == 0:
        u, v, zs, mu = nearest_point(cx, cy, cz, e1x, e1y, e2x, e2y, e2z, r, g)
        return 1, (u, v, zs, mu), (0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0)
    found = [(0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0)]
    dist = [math.inf, math.inf, math.inf]
    lo = -r
    vlo, dvlo, _z, _m = profile_point(cx, cy, cz, lo, 0.0, e1x, e1y, e2x, e2y, e2z, g)
    glo = lo + vlo * dvlo
    count = 0
    while lo < r:
        hi = min(next_break(cx, cy, cz, e1x, e1y, e2x, e2y, e2z, r, lo, g), r)
        vhi, dvhi, zhi, mhi = profile_point(cx, cy, cz, hi, 0.0, e1x, e1y, e2x, e2y, e2z, g)
        ghi = hi + vhi * dvhi
        if glo < 0.0 <= ghi:
            if ghi == 0.0:
                c = (hi, vhi, zhi, mhi)
            else:
                c = local_minimum(cx, cy, cz, lo, hi, glo, ghi, e1x, e1y, e2x, e2y, e2z, g)
            dc = c[0] * c[0] + c[1] * c[1]
            # keep the nearest three, nearest first
            if dc < dist[2]:
                j = 2
                while j > 0 and dc < dist[j - 1]:
                    dist[j], found[j] = dist[j - 1], found[j - 1]
                    j -= 1
                dist[j], found[j] = dc, c
                count = min(count + 1, 3)
        lo, glo = hi, ghi
    if count == 0:  # off the ground: the nearest point still gives the clearance
        found[0] = nearest_point(cx, cy, cz, e1x, e1y, e2x, e2y, e2z, r, g)
        count = 1
    return count, found[0], found[1], found[2]


def normal_force(delta, rate, p):
    """``(N, stored energy)`` of a wheel at penetration ``delta`` (m) and its rate (m/s)."""
    if delta <= 0.0:
        return 0.0, 0.0
    ls = p.travel
    over = max(delta - ls, 0.0)
    inner = min(delta, ls)
    n = p.k_susp * inner + p.k_tyre * over + p.lam_tyre * over * rate
    if delta < ls:
        n += p.c_susp * rate
    energy = 0.5 * p.k_susp * inner * inner + p.k_susp * ls * over + 0.5 * p.k_tyre * over * over
    return max(n, 0.0), energy


def wheel_search(centre, pos, rot, axes, p):
    """The contact candidates (:func:`wheel_contacts`) of the wheel whose centre is at
    ``centre`` (m, B), the body at ``pos`` (CG, m, W) with ``rot`` and ``axes`` as
    :func:`wheel`: they depend on the position and the attitude only."""
    bx, by, bz = centre
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rot
    _eyx, _eyy, _eyz, e1x, e1y, e2x, e2y, e2z = axes
    ox = r00 * bx + r01 * by + r02 * bz  # the centre's offset from the CG, W
    oy = r10 * bx + r11 * by + r12 * bz
    oz = r20 * bx + r21 * by + r22 * bz
    cx, cy, cz = pos[0] + ox, pos[1] + oy, pos[2] + oz
    return wheel_contacts(cx, cy, cz, e1x, e1y, e2x, e2y, e2z, p.r, p.pieces, p.grid)


def wheel(centre, rim, vel, rate, rot, axes, found, p):
    """One wheel's contacts (module docstring), its centre at ``centre`` (m, B) and its
    side's rim speed ``rim`` (m/s), the body with velocity ``vel`` (m/s) and rates ``rate``
    (rad/s) in W, ``rot`` = R_WB (row-major 9-tuple), ``axes`` the axle's and the wheel
    plane's directions ``(e_y, e₁xy, e₂)`` (W, 8 numbers) and ``found`` its contact
    candidates (:func:`wheel_search`): ``(N, F₁, F₂, terrain z under it, force on the body
    in W (3), its moment about the CG in W (3), stored energy, deepest penetration)`` summed
    over the wheel's contacts (SI; ``F₁``, ``F₂`` along each contact's own ``t₁``, ``t₂``).
    Tuples, not scalars, so that a call takes fewer than 30 arguments (CPython passes more
    as ``*args``, which numba cannot inline: ``backends.compiled.INLINE``)."""
    bx, by, bz = centre
    vwx, vwy, vwz = vel
    owx, owy, owz = rate
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rot
    eyx, eyy, eyz, e1x, e1y, e2x, e2y, e2z = axes
    r = p.r
    # wheel centre offset from the CG in W
    ox = r00 * bx + r01 * by + r02 * bz
    oy = r10 * bx + r11 * by + r12 * bz
    oz = r20 * bx + r21 * by + r22 * bz
    count, c0, c1, c2 = found
    # centre velocity in W (ω × offset)
    vcx = vwx + owy * oz - owz * oy
    vcy = vwy + owz * ox - owx * oz
    vcz = vwz + owx * oy - owy * ox
    n_sum = f1_sum = f2_sum = 0.0
    fwx = fwy = fwz = mwx = mwy = mwz = 0.0
    e_contact = 0.0
    deepest = -math.inf
    for j in range(count):
        u, v, _zs, muf = c0 if j == 0 else (c1 if j == 1 else c2)
        dx, dy, dz = u * e1x + v * e2x, u * e1y + v * e2y, v * e2z  # q − c
        d = math.sqrt(dx * dx + dy * dy + dz * dz)
        delta = r - d
        deepest = max(deepest, delta)
        if delta <= 0.0:
            continue
        nx, ny, nz = -dx / d, -dy / d, -dz / d
        rate = -(vcx * nx + vcy * ny + vcz * nz)
        nf, energy = normal_force(delta, rate, p)
        e_contact += energy
        qox, qoy, qoz = ox + dx, oy + dy, oz + dz  # contact point − CG
        vqx = vwx + owy * qoz - owz * qoy
        vqy = vwy + owz * qox - owx * qoz
        vqz = vwz + owx * qoy - owy * qox
        # tangent plane: t1 = e_y × n (rolling direction), t2 = n × t1
        t1x, t1y, t1z = eyy * nz - eyz * ny, eyz * nx - eyx * nz, eyx * ny - eyy * nx
        tn = math.sqrt(t1x * t1x + t1y * t1y + t1z * t1z)
        t1x, t1y, t1z = t1x / tn, t1y / tn, t1z / tn
        t2x, t2y, t2z = ny * t1z - nz * t1y, nz * t1x - nx * t1z, nx * t1y - ny * t1x
        sx = vqx * t1x + vqy * t1y + vqz * t1z - rim
        sy = vqx * t2x + vqy * t2y + vqz * t2z
        fu = unit_force(sx, sy, rim, p.mu_y, p.eps, p)
        f1, f2 = nf * muf * fu[0], nf * muf * fu[1]
        n_sum += nf
        f1_sum += f1
        f2_sum += f2
        fcx = nf * nx + f1 * t1x + f2 * t2x
        fcy = nf * ny + f1 * t1y + f2 * t2y
        fcz = nf * nz + f1 * t1z + f2 * t2z
        fwx += fcx
        fwy += fcy
        fwz += fcz
        mwx += qoy * fcz - qoz * fcy
        mwy += qoz * fcx - qox * fcz
        mwz += qox * fcy - qoy * fcx
    return (n_sum, f1_sum, f2_sum, c0[2], fwx, fwy, fwz, mwx, mwy, mwz, e_contact, deepest)


def load_ratio(n, deepest, weight, r):
    """A wheel's load over the weight, or, off the ground, its clearance over ``r`` (< 0)."""
    return n / weight if n > 0.0 else min(deepest, 0.0) / r


def foot(bx, by, bz, r00, r01, r02, r10, r11, r12):
    """Horizontal world offset ``(x, y)`` (m) from the CG of the body point ``(bx, by, bz)``
    (B)."""
    return r00 * bx + r01 * by + r02 * bz, r10 * bx + r11 * by + r12 * bz


def edge_margin(a, b):
    """Signed horizontal distance (m) of the CG (the origin of the offsets ``a``, ``b``) left
    of the footprint edge from ``a`` to ``b``: positive inside a counter-clockwise footprint
    (``inf`` for a degenerate edge)."""
    ex, ey = b[0] - a[0], b[1] - a[1]
    le = math.sqrt(ex * ex + ey * ey)
    if le > 0.0:
        return (ex * (0.0 - a[1]) - ey * (0.0 - a[0])) / le
    return math.inf


_NO_CONTACT = (0, (0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0))
NO_CONTACTS = (_NO_CONTACT, _NO_CONTACT, _NO_CONTACT, _NO_CONTACT)
"""The four wheels' contact candidates (:func:`wheel_search`) of none: :func:`rhs_contacts`'s
placeholder where it searches."""

contact_states = ("x", "y", "z", "qw", "qx", "qy", "qz")
"""The states the contact search reads (the position and the attitude): the other states'
Jacobian columns reuse the search of the unperturbed state
(:func:`skidsteer.backends.compiled.jacobian_contacts`)."""


def rhs(y, cmd_left, cmd_right, mode, p):
    """``(ẏ, outputs)`` of the 3D body (module docstring)."""
    xd, out, _found = rhs_contacts(y, cmd_left, cmd_right, mode, p, NO_CONTACTS, True)
    return xd, out


def rhs_contacts(y, cmd_left, cmd_right, mode, p, found, search):
    """``(ẏ, outputs, contacts)``: :func:`rhs` and the four wheels' contact candidates
    (:func:`wheel_search`, wheels 1–4), searched where ``search`` is true, else ``found``
    (those of a state with the same :data:`contact_states`)."""
    px, py, pz = y[0], y[1], y[8]
    vx, vy, vz, wx, wy, wz = y[2], y[3], y[4], y[5], y[6], y[7]
    qw, qx, qy, qz = y[9], y[10], y[11], y[12]
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation(qw, qx, qy, qz)
    r, eps, m = p.r, p.eps, p.m
    # velocity and rates in W
    vwx = r00 * vx + r01 * vy + r02 * vz
    vwy = r10 * vx + r11 * vy + r12 * vz
    vwz = r20 * vx + r21 * vy + r22 * vz
    owx = r00 * wx + r01 * wy + r02 * wz
    owy = r10 * wx + r11 * wy + r12 * wz
    owz = r20 * wx + r21 * wy + r22 * wz
    # rim speeds by mode
    ul, ur = y[13] * r, y[14] * r
    if mode == MODE_HOLD:
        ul = ur = 0.0
    elif mode == MODE_SPEED:
        ul, ur = cmd_left, cmd_right
    free = mode == MODE_TORQUE or mode == MODE_PID
    nan = math.nan
    tl = tr = 0.0
    cur_l = cur_r = nan
    dil = dir_ = 0.0
    if free:
        tl, cur_l, dil = drive_torque(cmd_left, y[15], ul, mode, p)
        tr, cur_r, dir_ = drive_torque(cmd_right, y[16], ur, mode, p)
    # axle direction e_y (body y in W) and the wheel-plane axes e1 (forward, level), e2 (up)
    eyx, eyy, eyz = r01, r11, r21
    h1 = math.sqrt(eyy * eyy + eyx * eyx)
    if h1 < 1e-9:  # the axle vertical (a robot on its side): body x's heading instead
        eyx, eyy, h1 = eyx + 1e-9 * r10, eyy - 1e-9 * r00, 1e-9 * math.hypot(r00, r10)
    e1x, e1y = eyy / h1, -eyx / h1
    e2x, e2y, e2z = e1y * eyz, -e1x * eyz, e1x * eyy - e1y * eyx
    # each wheel's contacts (1 FL, 2 FR, 3 RL, 4 RR: wheels 1 and 3 on the left side)
    pos, vel, rate = (px, py, pz), (vwx, vwy, vwz), (owx, owy, owz)
    rot = (r00, r01, r02, r10, r11, r12, r20, r21, r22)
    axes = (eyx, eyy, eyz, e1x, e1y, e2x, e2y, e2z)
    xs, ys, zs = (p.x_c1, p.x_c2, p.x_c3, p.x_c4), (p.y_c1, p.y_c2, p.y_c3, p.y_c4), (
        p.z_c1, p.z_c2, p.z_c3, p.z_c4)
    w1 = w2 = w3 = w4 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    k1, k2, k3, k4 = found
    for i in range(4):  # one call site each: compiled, the wheel is inlined once (INLINE)
        centre = (xs[i], ys[i], zs[i])
        k = found[i]
        if search:
            k = wheel_search(centre, pos, rot, axes, p)
        w = wheel(centre, ul if i % 2 == 0 else ur, vel, rate, rot, axes, k, p)
        if i == 0:
            w1, k1 = w, k
        elif i == 1:
            w2, k2 = w, k
        elif i == 2:
            w3, k3 = w, k
        else:
            w4, k4 = w, k
    fwx = w1[4] + w2[4] + w3[4] + w4[4]
    fwy = w1[5] + w2[5] + w3[5] + w4[5]
    fwz = w1[6] + w2[6] + w3[6] + w4[6]
    mwx = w1[7] + w2[7] + w3[7] + w4[7]
    mwy = w1[8] + w2[8] + w3[8] + w4[8]
    mwz = w1[9] + w2[9] + w3[9] + w4[9]
    e_contact = w1[10] + w2[10] + w3[10] + w4[10]
    side_x = (w1[1] + w3[1], w2[1] + w4[1])
    side_n = (w1[0] + w3[0], w2[0] + w4[0])
    weight = m * p.g
    min_ratio = min(load_ratio(w1[0], w1[11], weight, r), load_ratio(w2[0], w2[11], weight, r),
                    load_ratio(w3[0], w3[11], weight, r), load_ratio(w4[0], w4[11], weight, r))
    # wheel spin (rim speed rates) and the torques
    rho_l = rho_r = 0.0
    if mode != MODE_HOLD:
        rho_l = p.fr * side_n[0] * smooth_sign(ul, eps)
        rho_r = p.fr * side_n[1] * smooth_sign(ur, eps)
    dul = dur = 0.0
    if free:
        dul = (tl / r - side_x[0] - rho_l) / p.j
        dur = (tr / r - side_x[1] - rho_r) / p.j
    else:
        tl, tr = r * (side_x[0] + rho_l), r * (side_x[1] + rho_r)
    # forces and moments in B
    fbx = r00 * fwx + r10 * fwy + r20 * fwz
    fby = r01 * fwx + r11 * fwy + r21 * fwz
    fbz = r02 * fwx + r12 * fwy + r22 * fwz
    mbx = r00 * mwx + r10 * mwy + r20 * mwz
    mby = r01 * mwx + r11 * mwy + r21 * mwz - p.j * r * (dul + dur)  # J ω̇ = j r u̇
    mbz = r02 * mwx + r12 * mwy + r22 * mwz
    gbx, gby, gbz = -p.g * r20, -p.g * r21, -p.g * r22  # Rᵀ (0, 0, −g)
    dvx = fbx / m + gbx - (wy * vz - wz * vy)
    dvy = fby / m + gby - (wz * vx - wx * vz)
    dvz = fbz / m + gbz - (wx * vy - wy * vx)
    ix, iy, iz = p.ixx, p.iyy, p.izz
    dwx = (mbx - (iz - iy) * wy * wz) / ix
    dwy = (mby - (ix - iz) * wz * wx) / iy
    dwz = (mbz - (iy - ix) * wx * wy) / iz
    nq = 1.0 - (qw * qw + qx * qx + qy * qy + qz * qz)
    k = _QUAT_GAIN * nq
    dqw = -0.5 * (qx * wx + qy * wy + qz * wz) + k * qw
    dqx = 0.5 * (qw * wx + qy * wz - qz * wy) + k * qx
    dqy = 0.5 * (qw * wy + qz * wx - qx * wz) + k * qy
    dqz = 0.5 * (qw * wz + qx * wy - qy * wx) + k * qz
    # tip margin: signed distance of the CG's vertical projection inside the footprint
    f1 = foot(p.x_c1, p.y_c1, p.z_c1 - p.h_foot1, r00, r01, r02, r10, r11, r12)
    f2 = foot(p.x_c2, p.y_c2, p.z_c2 - p.h_foot2, r00, r01, r02, r10, r11, r12)
    f3 = foot(p.x_c3, p.y_c3, p.z_c3 - p.h_foot3, r00, r01, r02, r10, r11, r12)
    f4 = foot(p.x_c4, p.y_c4, p.z_c4 - p.h_foot4, r00, r01, r02, r10, r11, r12)
    # edges FL→RL→RR→FR→FL (counter-clockwise seen from above when upright)
    margin = min(edge_margin(f1, f3), edge_margin(f3, f4), edge_margin(f4, f2),
                 edge_margin(f2, f1))
    ke = 0.5 * (m * (vx * vx + vy * vy + vz * vz) + ix * wx * wx + iy * wy * wy
                + iz * wz * wz + p.j * (ul * ul + ur * ur))
    out = (w1[0], w2[0], w3[0], w4[0], w1[1], w2[1], w3[1], w4[1], w1[2], w2[2], w3[2], w4[2],
           tl, tr, cur_l, cur_r, ul, ur, vx - wz * p.half_track - ul,
           vx + wz * p.half_track - ur, 0.0, w1[3], w2[3], w3[3], w4[3], margin, ke,
           m * p.g * pz, e_contact, min_ratio)
    found = (k1, k2, k3, k4)
    if margin < -p.half_track:  # on its side, past the footprint by half a track: over
        return (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                0.0), out, found
    return (vwx, vwy, dvx, dvy, dvz, dwx, dwy, dwz, vwz, dqw, dqx, dqy, dqz, dul / r,
            dur / r, dil, dir_), out, found


def liftoff(outputs) -> float:
    """The smallest wheel load over weight, or a lifted wheel's clearance over ``r``."""
    return outputs[-1]


def _level_pose(terrain, vehicle, x, y, heading):
    """``(z of the CG, R_WB)`` of the body standing with its wheels' static compression on
    the terrain at ``(x, y)``, heading ``heading`` (rad): the plane through the terrain
    under the four wheels (least squares), the CG ``cg_height`` above it along its normal."""
    g = vehicle.geometry
    grid = terrain.grid(vehicle.tyre.friction_coefficient)
    c, s = math.cos(heading), math.sin(heading)
    pts = []
    for i, (bx, by) in enumerate(vehicle.wheel_positions()):
        wx_, wy_ = x + c * bx - s * by, y + s * bx + c * by
        zs, _, _, _, inside = surface(wx_, wy_, grid)
        if not inside:
            raise terrain.off_map_error(wx_, wy_, f"wheel {i + 1} at the start:")
        pts.append((wx_, wy_, zs))
    a = np.array([[1.0, px_ - x, py_ - y] for px_, py_, _ in pts])
    z0, gx, gy = np.linalg.lstsq(a, np.array([p_[2] for p_ in pts]), rcond=None)[0]
    n = np.array([-gx, -gy, 1.0]) / math.sqrt(1 + gx * gx + gy * gy)
    # body x: the heading's horizontal direction projected onto the plane
    fwd = np.array([c, s, c * gx + s * gy])
    fwd /= np.linalg.norm(fwd)
    side = np.array([n[1] * fwd[2] - n[2] * fwd[1], n[2] * fwd[0] - n[0] * fwd[2],
                     n[0] * fwd[1] - n[1] * fwd[0]])  # n × fwd (np.cross: 50 µs)
    rot = np.column_stack([fwd, side, n])
    return z0 + g.cg_height * n[2], rot, (n * g.cg_height)[:2]


def _quaternion(rot: np.ndarray) -> np.ndarray:
    """Unit quaternion (scalar first) of a rotation matrix (Shepperd's method)."""
    tr = np.trace(rot)
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = [0.25 * s, (rot[2, 1] - rot[1, 2]) / s, (rot[0, 2] - rot[2, 0]) / s,
             (rot[1, 0] - rot[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(rot)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + rot[i, i] - rot[j, j] - rot[k, k])
        q = [0.0, 0.0, 0.0, 0.0]
        q[0] = (rot[k, j] - rot[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (rot[j, i] + rot[i, j]) / s
        q[1 + k] = (rot[k, i] + rot[i, k]) / s
    q = np.array(q)
    return q / np.linalg.norm(q)


def static_loads_3d(vehicle, rot: np.ndarray) -> np.ndarray:
    """Static wheel loads (N, wheels 1..4) of the body at attitude ``rot`` (R_WB) on a plane
    normal to its z axis: the thesis's split (:func:`skidsteer.physics.loads.wheel_loads`) less its
    warp ``W = N₁ − N₂ − N₃ + N₄``, which four equal springs under a rigid body cannot
    carry (their loads are linear in the wheel positions): ``Nᵢ ∓ W/4``, − for 1 and 4."""
    from ..physics.loads import wheel_loads

    g, gb = vehicle.geometry, rot.T @ np.array([0.0, 0.0, -STANDARD_GRAVITY])
    n = np.array(wheel_loads(vehicle.mass.mass, g.cg_to_front_axle, g.cg_to_rear_axle,
                             g.track, g.cg_height, gb[2], -gb[0], -gb[1]))
    warp = n[0] - n[1] - n[2] + n[3]
    return n - warp / 4 * np.array([1.0, -1.0, -1.0, 1.0])


def _static_pose(vehicle, rot: np.ndarray, pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The attitude and CG of the body standing at rest on the plane under it: each wheel
    compressed by its static load (:func:`static_loads_3d`, :func:`compression`) instead of
    the level ground's, by lowering the CG along the plane's normal by ``dz`` and turning the
    body by ``(ax, ay)``: wheel ``i`` sinks ``dz + ax xᵢ − ay yᵢ`` deeper for a pitch ``ax``
    and a roll ``ay`` (small angles), fitted by least squares (exact for linear springs)."""
    k_t, _ = _stiffness(vehicle)
    s = vehicle.suspension
    loads = static_loads_3d(vehicle, rot)
    flat = static_loads_3d(vehicle, np.eye(3))
    extra = np.array([compression(max(n, 0.0), k_t, s) - compression(f, k_t, s)
                      for n, f in zip(loads, flat)])
    xy = np.array(vehicle.wheel_positions())
    a = np.column_stack([np.ones(4), xy[:, 0], -xy[:, 1]])
    dz, ax, ay = np.linalg.lstsq(a, extra, rcond=None)[0]
    ca, sa, cb, sb = math.cos(ax), math.sin(ax), math.cos(ay), math.sin(ay)
    turn = np.array([[1.0, 0.0, 0.0], [0.0, cb, -sb], [0.0, sb, cb]]) @ np.array(
        [[ca, 0.0, sa], [0.0, 1.0, 0.0], [-sa, 0.0, ca]])
    return rot @ turn, pos - dz * rot[:, 2]


def initial_state(initial, terrain, vehicle) -> np.ndarray:
    """The body at rest on the terrain (static compression) at the initial position and
    heading, moving at the initial body velocity and yaw rate; wheels as in ``slip``.

    On a :class:`~skidsteer.physics.terrain.Plane` the initial ``x, y`` and heading are plane
    coordinates (as ``slip`` reads them) and are mapped to the world."""
    x, y, heading = initial.x, initial.y, initial.heading
    if isinstance(terrain, Plane):
        w = terrain.rotation() @ np.array([x, y, 0.0])
        x, y = w[0], w[1]
        rot = terrain.rotation() @ np.array([[math.cos(heading), -math.sin(heading), 0.0],
                                             [math.sin(heading), math.cos(heading), 0.0],
                                             [0.0, 0.0, 1.0]])
        pos = w + rot[:, 2] * vehicle.geometry.cg_height
    else:
        z, rot, off = _level_pose(terrain, vehicle, x, y, heading)
        pos = np.array([x + off[0], y + off[1], z])
    ht, r = vehicle.geometry.track / 2, vehicle.geometry.wheel_radius
    ul = initial.vx - initial.yaw_rate * ht if initial.rim_left is None else initial.rim_left
    ur = initial.vx + initial.yaw_rate * ht if initial.rim_right is None else initial.rim_right
    rot, pos = _static_pose(vehicle, rot, pos)
    q = _quaternion(rot)
    return np.array([pos[0], pos[1], initial.vx, initial.vy, 0.0, 0.0, 0.0, initial.yaw_rate,
                     pos[2], *q, ul / r, ur / r, 0.0, 0.0])


def _rotation_form() -> np.ndarray:
    """``C`` (16, 9) with ``R_WB(q/|q|).ravel() = (q ⊗ q).ravel() @ C / |q|²``: the rotation of
    a quaternion ``(w, x, y, z)`` as a quadratic form (:func:`rotation`'s entries, each
    ``1 − 2(…)`` written ``(w² + x² + y² + z² − 2(…))/|q|²``)."""
    c = np.zeros((4, 4, 9))
    w, x, y, z = range(4)
    terms = (  # entry: (sign, a, b) of q_a q_b
        ((1, w, w), (1, x, x), (-1, y, y), (-1, z, z)), ((2, x, y), (-2, w, z)),
        ((2, x, z), (2, w, y)), ((2, x, y), (2, w, z)), ((1, w, w), (-1, x, x), (1, y, y),
                                                         (-1, z, z)),
        ((2, y, z), (-2, w, x)), ((2, x, z), (-2, w, y)), ((2, y, z), (2, w, x)),
        ((1, w, w), (-1, x, x), (-1, y, y), (1, z, z)))
    for k, entry in enumerate(terms):
        for sign, a, b in entry:
            c[a, b, k] += sign
    return c.reshape(16, 9)


_ROTATION_FORM = _rotation_form()


def rotations(states: np.ndarray) -> np.ndarray:
    """``R_WB`` of every sample, (N, 3, 3): :func:`rotation` of each (to round-off), as one
    product (:func:`_rotation_form`; 31 µs over 501 samples against 63 µs for the entries
    one by one, 2026-12-24)."""
    q = np.ascontiguousarray(states[:, 9:13].T)  # (4, N): the products below on rows
    rot = (_ROTATION_FORM.T @ (q[:, None, :] * q[None, :, :]).reshape(16, -1)) / np.einsum(
        "in,in->n", q, q)
    return rot.T.reshape(-1, 3, 3)


def off_map(t: np.ndarray, states: np.ndarray, terrain, vehicle) -> str | None:
    """Why the run is not on ``terrain``'s map, or None: the first sample at which a wheel's
    profile (its centre ± ``r`` along the body's x axis, the reach of the contact search,
    module docstring) leaves the map (a heightmap covers the rectangle of its nodes; off it
    the kernel extends the edge's height, which is not the user's ground)."""
    if terrain.is_plane or not hasattr(terrain, "extent"):
        return None
    r = vehicle.geometry.wheel_radius
    x0, x1, y0, y1 = terrain.extent
    centres = wheel_centres(vehicle)[0]
    reach = float(np.linalg.norm(centres, axis=1).max()) + r  # no profile point is farther
    lo, hi = states[:, :2].min(axis=0), states[:, :2].max(axis=0)
    if lo[0] - reach >= x0 and hi[0] + reach <= x1 and lo[1] - reach >= y0 and (
            hi[1] + reach <= y1):
        return None
    rot = rotations(states)
    first = None  # (sample, wheel, x, y) of the earliest point off the map
    for i, c in enumerate(centres):
        centre = states[:, [0, 1, 8]] + rot @ c
        for sgn in (-1.0, 0.0, 1.0):
            pts = centre + sgn * r * rot[:, :, 0]
            off = (pts[:, 0] < x0) | (pts[:, 0] > x1) | (pts[:, 1] < y0) | (pts[:, 1] > y1)
            if off.any():
                k = int(np.argmax(off))
                if first is None or k < first[0]:
                    first = (k, i + 1, pts[k, 0], pts[k, 1])
    if first is None:
        return None
    k, wheel, x, y = first
    return (f"wheel {wheel} left the terrain map at t = {t[k]:.3f} s, at (x, y) = ({x:.3f}, "
            f"{y:.3f}) m; the map covers x in [{x0:g}, {x1:g}] m, y in [{y0:g}, {y1:g}] m: "
            "extend the map or shorten the run")


def wheel_centres(vehicle) -> tuple[np.ndarray, list[float]]:
    """The wheel centres in B (m, (4, 3)), each ``δ₀ᵢ`` below its uncompressed place (module
    docstring), and the static compressions ``δ₀ᵢ`` (m) of the level ground's load split."""
    from ..physics.loads import static_loads

    g = vehicle.geometry
    k_t, _ = _stiffness(vehicle)
    dz = [compression(n, k_t, vehicle.suspension) for n in static_loads(vehicle, FLAT, 0.0)]
    return np.array([(x, y, -(g.cg_height - g.wheel_radius) - d)
                     for (x, y), d in zip(vehicle.wheel_positions(), dz)]), dz


def geometry(states: np.ndarray, terrain, vehicle) -> tuple:
    """Plane coordinates and heading (on a :class:`~skidsteer.physics.terrain.Plane`: in its frame
    P, as ``slip`` reports them; else world x, y and yaw), the world pose (X, Y, Z; ZYX roll,
    pitch, yaw of ``R_WB``) and the body velocity (vx, vy, wz)."""
    rot = rotations(states)
    pos = states[:, [0, 1, 8]]
    roll = np.arctan2(rot[:, 2, 1], rot[:, 2, 2])
    pitch = np.arcsin(np.clip(-rot[:, 2, 0], -1.0, 1.0))
    yaw = np.arctan2(rot[:, 1, 0], rot[:, 0, 0])
    if isinstance(terrain, Plane):
        r_wp = terrain.rotation()
        local = pos @ r_wp  # R_WPᵀ p
        in_plane = np.einsum("ji,njk->nik", r_wp, rot)  # R_WPᵀ R_WB
        xy = local[:, :2]
        heading = np.unwrap(np.arctan2(in_plane[:, 1, 0], in_plane[:, 0, 0]))
    else:
        xy = pos[:, :2]
        heading = np.unwrap(yaw)
    pose = np.column_stack([pos, roll, pitch, yaw])
    return xy, heading, pose, states[:, [2, 3, 7]]


def _sill_feasible(h, rear, vehicle, mu, mu_edge, torque_limit, rho=0.0, delta=0.0):
    """``(climbable, N_e)``: whether an axle of wheels can start up a sill of height ``h``
    (m) whose top edge is rounded with radius ``rho`` (m; 0: sharp) at a crawl, each wheel
    pressed ``delta`` (m; 0: rigid) into the edge, and the edge's load ``N_e`` (N, the axle's)
    at the edge friction ``µ_e`` (what the tyre's deflection follows). ``rear`` False: the
    front axle against the edge with the rear on the ground below; True: the rear against it
    with the front on the top. docs/terrain.md derives it."""
    g = vehicle.geometry
    r, big_l, w = g.wheel_radius, g.wheelbase, vehicle.weight
    if not 0.0 < h < r:
        return h <= 0.0, 0.0
    # the wheel centre (height r) is r + ρ − δ from the edge arc's centre (height h − ρ)
    cos_t = (r - h + rho) / (r + rho - delta)
    sin_t = math.sqrt(1.0 - cos_t * cos_t)
    if rear:  # rear centre on the ground, front centre on the top, wheelbase apart
        run = math.sqrt(big_l * big_l - h * h)
        c_climb, c_other = np.array([0.0, r]), np.array([run, h + r])
        cg_along, beta = g.cg_to_rear_axle, math.atan2(h, run)
        ahead = 1.0
    else:  # front centre on the ground level, rear centre on the ground
        c_other, c_climb = np.array([0.0, r]), np.array([big_l, r])
        cg_along, beta = g.cg_to_rear_axle, 0.0
        ahead = 1.0
    rear_centre = c_climb if rear else c_other
    cg = (rear_centre + cg_along * np.array([math.cos(beta), math.sin(beta)])
          + (g.cg_height - r) * np.array([-math.sin(beta), math.cos(beta)]))
    edge = c_climb + (r - delta) * np.array([ahead * sin_t, -cos_t])
    foot = c_other + np.array([0.0, -r])  # the other axle's ground contact
    n_dir = np.array([-ahead * sin_t, cos_t])
    t_dir = np.array([ahead * cos_t, sin_t])

    def moment(point, force):  # about the other axle's contact, nose-up positive
        d = point - foot
        return d[0] * force[1] - d[1] * force[0]

    n_e = 0.0
    for t in np.linspace(-mu_edge, mu_edge, 81):
        f_edge = n_dir + t * t_dir  # per newton of N_e
        # unknowns N_o (up), F_o (forward), N_e: Σx, Σz, Σ moments about the foot
        a = np.array([[0.0, 1.0, f_edge[0]], [1.0, 0.0, f_edge[1]],
                      [0.0, 0.0, moment(edge, f_edge)]])
        rhs_ = np.array([0.0, w, -moment(cg, np.array([0.0, -w]))])
        try:
            n_o, f_o, n_e = np.linalg.solve(a, rhs_)
        except np.linalg.LinAlgError:
            continue
        torque = r * (f_o + t * n_e)
        if n_o >= 0 and n_e >= 0 and abs(f_o) <= mu * n_o and torque <= torque_limit:
            return True, n_e
    return False, n_e


def _sill_climbable(h, rear, vehicle, mu, mu_edge, torque_limit, rho, stiffness):
    """:func:`_sill_feasible` with the tyre's deflection at the edge ``δ = N_e/(2k)`` (two
    wheels share it; ``stiffness`` k in N/m, None: rigid) found by fixed-point iteration."""
    delta = 0.0
    ok, n_e = _sill_feasible(h, rear, vehicle, mu, mu_edge, torque_limit, rho)
    if stiffness is None:
        return ok
    for _ in range(50):
        new = max(n_e, 0.0) / (2.0 * stiffness)
        ok, n_e = _sill_feasible(h, rear, vehicle, mu, mu_edge, torque_limit, rho, new)
        if abs(new - delta) < 1e-10:
            break
        delta = new
    return ok


def climbable_sill(vehicle, mu: float | None = None, mu_edge: float | None = None,
                   edge_radius: float = 0.0, tyre_stiffness: float | None = None) -> dict:
    """The highest sill (m) a four-wheel skid-steer of rigid wheels climbs quasi-statically:
    ``{"front": h_f, "rear": h_r, "limit": min}``, for the front axle starting up with the rear
    on the ground, and the rear starting up with the front on the top (docs/terrain.md,
    "Contact geometry, suspension and the climbable sill", derives the conditions). ``mu``:
    the ground's µ under the other axle (default the vehicle's), ``mu_edge``: at the edge
    (default ``mu``), ``edge_radius``: the top edge's radius (m; 0, sharp; a
    :class:`~skidsteer.physics.terrain.Step`'s ``edge_radius``), ``tyre_stiffness``: the
    climbing wheels' radial stiffness (N/m; None: rigid wheels), with which each is pressed
    ``N_e/(2k)`` into the edge and meets it at a smaller angle; every wheel driven, the
    drive's torque limit of both sides together."""
    mu = vehicle.tyre.friction_coefficient if mu is None else mu
    mu_edge = mu if mu_edge is None else mu_edge
    limit = 2 * vehicle.drive.max_side_torque
    out = {}
    for name, rear in (("front", False), ("rear", True)):
        lo, hi = 0.0, vehicle.geometry.wheel_radius * (1 - 1e-9)
        if _sill_climbable(hi, rear, vehicle, mu, mu_edge, limit, edge_radius, tyre_stiffness):
            out[name] = hi
            continue
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            ok = _sill_climbable(mid, rear, vehicle, mu, mu_edge, limit, edge_radius,
                                 tyre_stiffness)
            lo, hi = (mid, hi) if ok else (lo, mid)
        out[name] = lo
    out["limit"] = min(out["front"], out["rear"])
    return out
