"""Tyre–ground contact of a four-wheel skid-steer: one friction limit per contact, exact stick.

This module is the physics that the ``coulomb`` and ``slip`` models share
(:mod:`skidsteer.models`); each model is a parametrisation of :func:`dynamics` (``coulomb``:
massless wheels, the isotropic friction circle and the thesis's torque envelope; ``slip``: the
sides' rotating inertia, a chosen friction law and the DC motor). Everything is plain scalar
arithmetic so that the same source is the pure-Python reference and, compiled with numba, the
fast path.

Frames and variables (REP-103 body axes at the CG, SI)
------------------------------------------------------
Wheels 1 front-left, 2 front-right, 3 rear-left, 4 rear-right at ``(xᵢ, yᵢ) = (a, t/2),
(a, −t/2), (−b, t/2), (−b, −t/2)``. Body velocities ``vx, vy`` (m/s) and yaw rate ``wz``
(rad/s); each side's two chained wheels turn together at rim speed ``u = ω r`` (m/s). The slip
velocity of contact ``i`` (ground-contact point of the body relative to the wheel's rim) is::

    sᵢ = (vx − wz yᵢ − u_side,  vy + wz xᵢ)                                    (thesis 3.1.2)

and only four distinct components exist: ``σ_L = vx − wz t/2 − u_L`` (wheels 1, 3),
``σ_R = vx + wz t/2 − u_R`` (2, 4), ``σ_f = vy + wz a`` (1, 2) and ``σ_b = vy − wz b`` (3, 4),
conjugate to the force sums ``X_L = Fx₁+Fx₃``, ``X_R``, ``Y_f = Fy₁+Fy₂``, ``Y_b``.

Equations of motion (own derivation; thesis 3.1.3 with wheel spin added)::

    m (v̇x − wz vy) = X_L + X_R + m g_x
    m (v̇y + wz vx) = Y_f + Y_b + m g_y
    Izz ẇz         = a Y_f − b Y_b − (t/2) X_L + (t/2) X_R
    j u̇_side       = τ_side / r − X_side − ρ_side                 j = J / r²  (kg)

with ``g_B`` gravity in body axes (:mod:`skidsteer.physics.terrain`), ``τ`` the side's drive torque
(N·m), ``J`` the side's rotating inertia (kg·m²) and ``ρ = fr N_side σ(u)`` the rolling
resistance, a moment ``fr N r`` on the wheel opposing its rotation expressed as a rim force (it
reaches the body only through the tyre force, so it shares that contact's friction limit).
``j = 0`` (the ``coulomb`` model) makes ``u`` algebraic: the side force balance
``τ(u)/r = X_side(u) + ρ(u)`` is solved for ``u`` (:func:`_side_rim_speed`; unique, since the
left side decreases and the right side increases with ``u``).

Sliding: every tyre force comes from its contact's slip through the friction law
(:mod:`skidsteer.physics.friction`), ``Fᵢ = Nᵢ f(sᵢ)``: one friction limit per contact, shared by
traction, lateral force and rolling resistance; the force opposes the slip, so ``F·s ≤ 0``.

Stick (Karnopp 1985, ASME J. Dyn. Sys. Meas. Control 107:100, generalised to the contacts):
while every slip component is below the smoothing band ``ε``, the model asks for the forces that
make each slip decay, ``σ̇ = −σ/τ_s``. With the rim speeds free (torque or PI drive) the four
slip rows and five equations of motion determine the accelerations and the four force sums
uniquely (:func:`_stick_free`); with the rim speeds prescribed (wheels held or driven at equal
speeds) three equations share four force sums, and the capacity-weighted minimum-norm solution
is taken (:func:`_stick_prescribed`, the thesis's "reactions split like the loads", 3.1.1).
Each sum is shared by its two contacts in proportion to their loads (the thesis's split), so
contact ``i``'s utilisation is ``√((X_side/(µx N_side))² + (Y_axle/(µy N_axle))²)``. The stuck
forces are used only if every contact is within its friction limit and they do no positive
work on the residual slip (``Fᵢ·sᵢ ≤ 0`` at every contact and ``ρ u ≥ 0`` on every side:
static friction never adds energy);
otherwise the contacts slide. With massless rims, where the stuck forces fail only because a
contact's lateral share does not fit beside its traction, the contacts are held at their limit
inside the band as in Karnopp's model (the applied force, not the residual slip, decides): the
traction kept, each axle's lateral sum is stuck where it fits and on its limit where it does
not, the box-constrained complementarity problem of the two lateral rows
(:func:`_lateral_box`), and the body turns under the remainder. That state is blended with
the kinetic law by ``λ (1 − x⁴)``, ``x = max|slip|/ε``, ``λ < 1`` the scale that would put
the worst contact's stuck force on its ellipse (:func:`_lateral_at_limit`,
:func:`_band_weight`), so the contact force is continuous at the band's edge and where
traction alone reaches the limit (``λ → 0``), and within ``x⁴`` of continuous at the stick
limit (``λ → 1``): a switch between the stuck forces and the smoothed law's, nearly zero at
slips far inside ``ε``, made the solver chatter on the boundary (issue 25). A parked robot
with free wheels also sticks in rolling: its rolling resistance is then static,
``|ρ| ≤ fr N_side``, and the body's velocity decays; where the wheels cannot hold it, they
roll against a static rolling resistance within each side's range that does no positive
work on its residual rotation (:func:`_rolling_range`; at the range's bound on the side
the hold needed where the hold's sum passes the limits, faded into the kinetic value over
the rotation's band), continuous as a residual rotation crosses zero. The
rotation of a massless side whose contacts slide sticks the same way
(:func:`_side_rim_speed`): in the thesis's curve the inner wheels stand still while their
contacts skid. The parked split of least norm is taken within the static rolling limits, so
a robot the wheels can hold is not refused because the unconstrained split would not.

Where the stick test applies: with massless wheels (the ``coulomb`` model) in every mode, and
with held or prescribed rim speeds in both models; not with wheel inertia under torque or PI
drive, nor with a tread lag (:func:`tread_relaxation`: the lagging treads are states, never
exactly equal, so they use the smoothed law as the spinning wheels do), nor with a dig-in
(:func:`dig_rate`, :func:`dug_in_lateral`: each side's lateral coefficient moves with its
state, so the stick capacities of the fixed ``µ_y`` do not apply). There a memoryless
switch between stick and slip on a spinning wheel chatters on the switching surface (e.g.
the PI controller winds the torque up against a stuck contact until it breaks away at
utilisation exactly 1; the solver stalls; an event-driven hybrid integrator would be
needed). Those runs use the smoothed law throughout, whose creep inside the band is
the regularisation's (a stiff mode, so the slip model picks LSODA for them).

Loads: the static split plus load transfer of :mod:`skidsteer.physics.loads` with the tyre force per
unit mass ``A = ΣF/m``; in sliding the loads and forces are solved together by fixed-point
iteration (a Newton step on the product split, :func:`_load_step`, stopping once ``A`` is
consistent to 1e-12 g; with massless rims, re-solved each pass, a step that does not reduce
the residual is halved and the best iterate is kept), in stick ``A`` follows from the
accelerations.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from .drive import envelope_clip, motor_side_torque, pi_speed_torque
from .friction import anisotropic, friction_circle, shear_displacement, smooth_sign
from .loads import clip_liftoff, wheel_loads

MODE_TORQUE, MODE_HOLD, MODE_SPEED, MODE_PID = 0, 1, 2, 3
"""Input modes: commanded side torques (N·m); wheels held; prescribed rim speeds (m/s);
PI-tracked rim speeds (m/s)."""
MODE_CODES = {"torque": MODE_TORQUE, "hold": MODE_HOLD, "speed": MODE_SPEED, "pid": MODE_PID}

LAW_CIRCLE, LAW_ANISOTROPIC, LAW_SHEAR = 0, 1, 2
LAW_CODES = {"friction-circle": LAW_CIRCLE, "anisotropic": LAW_ANISOTROPIC,
             "shear-displacement": LAW_SHEAR}

DRIVE_ENVELOPE, DRIVE_MOTOR = 0, 1
"""Drive laws: the thesis's torque envelope (:func:`skidsteer.physics.drive.envelope_clip`) or the DC
motor model (:func:`skidsteer.physics.drive.motor_side_torque`)."""

OUTPUT_NAMES = (
    "N1", "N2", "N3", "N4", "Fx1", "Fx2", "Fx3", "Fx4", "Fy1", "Fy2", "Fy3", "Fy4",
    "tau_left", "tau_right", "current_left", "current_right", "rim_left", "rim_right",
    "slip_left", "slip_right", "stuck", "min_load_ratio",
)
"""Outputs of :func:`dynamics`: normal loads N (N, after lift-off clipping); tyre forces on the
body, body axes (N); delivered side torques (N·m; with prescribed or held wheels, the torque
the wheels need); motor current per motor (A; NaN where no motor model runs: the torque
envelope, held or prescribed wheels); rim speeds ``u`` (m/s); longitudinal slips ``σ_L, σ_R``
(m/s); ``stuck`` (1 while static friction holds every contact); smallest raw load / weight
(< 0 after lift-off)."""

_POWER_TOL = 1e-9
"""Round-off allowance of the no-positive-work test, as a fraction of weight × ε (W)."""
_DEAD_SLIP = 1e-3
"""Residual slip (fraction of ε) below which the no-positive-work test treats it as zero."""
_STICK_LOAD_PASSES = 3  # stick: loads enter only through rolling resistance; 3 passes reach 1e-9


class ContactParams(NamedTuple):
    """Flat parameters of :func:`dynamics` (SI). The motor fields carry the names of
    :class:`skidsteer.vehicle.Motor` so that :func:`skidsteer.physics.drive.motor_side_torque` reads
    them directly."""

    m: float
    izz: float
    a: float
    b: float
    half_track: float
    h: float
    r: float
    mu: float
    mu_y: float
    fr: float
    law: int
    shear_modulus: float
    patch_length: float
    eps: float
    g: float
    sin_slope: float
    cos_slope: float
    uphill: float
    j: float
    k_stick: float
    drive: int
    tau_max: float
    v0: float
    battery_voltage: float
    torque_constant: float
    winding_resistance: float
    gear_ratio: float
    current_limit: float
    motors_per_side: float
    gear_efficiency: float
    friction_torque: float
    speed_kp: float
    speed_ki: float
    n_iter: int
    tread_lag: float = 0.0
    dig_length: float = 0.0


def unit_force(sx: float, sy: float, rim: float, muy: float, eps: float,
               p: ContactParams) -> tuple[float, float]:
    """Tyre force per newton of load (body axes) for slip ``(sx, sy)`` m/s at rim speed
    ``rim``, the law's sign smoothed over ``eps`` (m/s); ``muy`` is the contact's lateral
    coefficient (``p.mu_y``, or raised by the dig-in, :func:`dug_in_lateral`; the friction
    circle uses ``p.mu`` both ways)."""
    if p.law == LAW_CIRCLE:
        return friction_circle(sx, sy, 1.0, p.mu, eps)
    if p.law == LAW_ANISOTROPIC:
        return anisotropic(sx, sy, 1.0, p.mu, muy, eps)
    return shear_displacement(sx, sy, rim, 1.0, p.mu, muy, p.shear_modulus, p.patch_length,
                              eps)


def drive_torque(cmd: float, integral: float, u: float, mode: int,
                 p: ContactParams) -> tuple[float, float, float]:
    """Side torque (N·m), motor current (A per motor, NaN for the envelope) and the PI
    integrator's rate (m/s) at rim speed ``u`` (m/s), for torque or PI modes.

    The motor drive is :func:`skidsteer.physics.drive.motor_side_torque` (its speed smoothing over
    the contact's band ``ε/r``), under the PI loop :func:`skidsteer.physics.drive.pi_speed_torque`.
    The envelope drive (:func:`skidsteer.physics.drive.envelope_clip`) takes the same PI law:
    ``τ* = kp (u* − u) + ki ∫(u* − u)``, back-calculation anti-windup ``İ = e + (τ − τ*)/kp``.
    """
    if p.drive == DRIVE_MOTOR:
        band = p.eps / p.r
        if mode == MODE_PID:
            return pi_speed_torque(cmd, integral, u / p.r, p.r, p, band)
        tau, current = motor_side_torque(cmd, u / p.r, p, band)
        return tau, current, 0.0
    if mode == MODE_PID:
        err = cmd - u
        wanted = p.speed_kp * err + p.speed_ki * integral
        tau = envelope_clip(wanted, u, p.tau_max, p.v0)
        rate = err + (tau - wanted) / p.speed_kp if p.speed_kp > 0.0 else err
        return tau, math.nan, rate
    return envelope_clip(cmd, u, p.tau_max, p.v0), math.nan, 0.0


def _side_force(u, vxs, vyf, vyr, nf, nr, p):
    """Longitudinal tyre forces of one side's front and rear contact at rim speed ``u`` (N, body
    x: ``(Fx_front, Fx_rear)``)."""
    ff = unit_force(vxs - u, vyf, u, p.mu_y, p.eps, p)
    fb = unit_force(vxs - u, vyr, u, p.mu_y, p.eps, p)
    return nf * ff[0], nr * fb[0]


def tread_relaxation(u, cmd, p):
    """Rate (m/s²) of a side's tread speed on the ground ``u`` toward its prescribed rim speed
    ``cmd`` (m/s), with the tread lag ``τ`` = ``p.tread_lag`` (s)::

        u̇ = (cmd − u)/τ

    With the rim speeds prescribed (the encoders' readings of a drive log,
    :mod:`skidsteer.logs`), the tread in the contact follows the rim through the compliance
    of the tyre carcass and the drivetrain (chain, gearbox) rather than at once: a rim-to-tread
    torsional spring ``k`` with damping ``c`` and the tread's own inertia neglected is the
    first-order lag ``τ = c/k`` (a Kelvin–Voigt element). It is the first-order transient
    slip of a tyre's relaxation length σ (Pacejka, "Tire and Vehicle Dynamics", 3rd ed.,
    2012, 7.2: ``τ = σ/V`` at rolling speed V) held at one time constant: on the BorealTC
    logs the speed-dependent form, whose lag grows without bound as a wheel slows down,
    predicts the held-out runs worse than a fixed τ (docs/logs.md, section 4). A rim-speed
    step reaches the contact as ``1 − e^(−t/τ)``; the steady state (``u = cmd``) is unchanged,
    so the option moves transients only. ``τ = 0`` (the default) prescribes ``u = cmd``.
    """
    return (cmd - u) / p.tread_lag


DIG_MIN_SPEED = 0.01
"""``v_min``, m/s: the floor of a slipping side's climb-out speed in :func:`dig_rate`, so that
a wheel spinning on a robot that does not move at all digs in to ``|σ|/(|σ| + v_min)``
(0.97 at 0.3 m/s of slip), not straight to ``z = 1`` (a modelling choice, as
:data:`skidsteer.physics.friction.SHEAR_MIN_ROLLING_SPEED` is). It acts only while the side slips
(``min(|σ|, v_min)``): a side that neither slips nor travels keeps its rut."""


def dig_rate(z, slip, ground, p):
    """Rate (1/s) of a side's dig-in ``z`` (dimensionless, ``0 ≤ z < 1``), with the dig length
    ``L`` = ``p.dig_length`` (m; 0: no dig-in, rate 0)::

        ż = (|σ| (1 − z) − (|g| + min(|σ|, v_min)) z) / L

    ``σ = v_x ∓ ω t/2 − u`` (m/s) is the side's longitudinal slip speed and ``g = v_x ∓ ω t/2``
    (m/s) its contacts' ground speed, both along body x; ``v_min`` is :data:`DIG_MIN_SPEED`.

    Derivation. The sinkage of a slipping wheel on soft ground grows with its slip ratio
    (slip sinkage: Lyasko, "Slip sinkage effect in soil–vehicle mechanics", J. Terramechanics
    47(1):21–31, 2010; Wong, "Theory of Ground Vehicles", 4th ed., 2008, 2.4), because the
    slipping tread carries soil out from under the wheel. It does not happen at once: the
    wheel must slip over the ground to dig, and travel onto fresh ground to climb out. So
    ``z`` relaxes towards the slip ratio ``|σ|/(|σ| + |g|)`` (0 rolling, 1 spinning in place)
    with a rate proportional to the side's travel ``|σ| + |g|`` over a length ``L``: the
    relaxation-length form of Pacejka's transient tyre ("Tire and Vehicle Dynamics", 3rd
    ed., 2012, 7.2), applied to the sinkage. A side spinning at a constant speed digs in
    over a slip travel of about ``L``. On the BorealTC snow runs the gyro shows it: spinning
    in place at constant rim speeds, the robot's yaw rate decays over seconds
    (docs/logs.md, section 3, and docs/notes/2026-12-23-drive-logs.md).

    Standing still (``σ = g = 0``) the rate is 0: the rut does not heal. A soil's sinkage
    under a wheel is mostly plastic, and its small elastic rebound needs the load taken off
    (Wong 2008, 2.3, repetitive loading: unloading follows a steep line with little
    recovery); a standing wheel keeps its load, so nothing restores the ground under it.
    """
    if p.dig_length == 0.0:
        return 0.0
    a = abs(slip)
    return (a * (1.0 - z) - (abs(ground) + min(a, DIG_MIN_SPEED)) * z) / p.dig_length


def dig_lateral_limit(p):
    """Largest lateral friction coefficient a dug-in side reaches: ``µ_y K_p``.

    ``K_p = tan²(45° + φ/2)`` is Rankine's passive earth-pressure coefficient (Rankine 1857;
    Terzaghi, "Theoretical Soil Mechanics", 1943, ch. 2), the most horizontal stress a soil
    wall can push back with per unit of vertical stress before it fails in a passive wedge;
    Wong ("Theory of Ground Vehicles", 4th ed., 2008, 2.6) takes the bulldozing resistance of
    a sunken wheel from it. The rut's wall is loaded by the soil the wheel stands on, so the
    wall adds at most ``K_p`` times the tread's friction on the floor: the coefficient rises
    from ``µ_y`` on fresh ground to ``µ_y K_p`` when the rut holds the wheel entirely. The
    soil's friction angle is taken as the tread's, ``φ = atan µ_y`` (the one friction angle
    the model knows; a soil that shears more easily than the tread slides would fail first).
    With ``µ_y = 0.58775`` (the Pioneer 3-AT file): ``K_p`` = 3.05, the limit 1.80.
    """
    phi = math.atan(p.mu_y)
    k_p = math.tan(0.25 * math.pi + 0.5 * phi) ** 2
    return p.mu_y * k_p


def dug_in_lateral(z, p):
    """Lateral friction coefficient of a side's contacts at dig-in ``z``:
    ``min(µ_y/(1 − z), µ_y K_p)`` (:func:`dig_lateral_limit`).

    A sunken wheel moved sideways pushes the wall of its own rut: the bulldozing resistance,
    which grows with the sinkage (Bekker; Wong, "Theory of Ground Vehicles", 4th ed., 2.6),
    adds to the tread's friction. Its coefficient at ``z`` is modelled as ``µ_y z/(1 − z)``,
    so the total is ``µ_y/(1 − z)``: ``µ_y`` on fresh ground, rising as the wheel digs in,
    until the rut's wall gives way at Rankine's passive limit ``µ_y K_p`` (reached at
    ``z = 1 − 1/K_p``; also past ``z = 1``, where a solver's step may overshoot). This form adds
    no parameter to fit beyond ``L``. Without a dig-in (``L = 0``) ``z`` stays 0 and this is
    ``µ_y``.
    """
    limit = dig_lateral_limit(p)
    if p.mu_y >= limit * (1.0 - z):
        return limit
    return p.mu_y / (1.0 - z)


def _balance(u, cmd, integral, mode, vxs, vyf, vyr, nf, nr, p):
    """``τ(u)/r − X_side(u) − ρ(u)``: the massless wheel's force balance (N), decreasing in u.

    ``ρ(u) = fr N_side sign(u)``, Coulomb's rolling resistance unsmoothed: the rim turns only
    where :func:`_side_rim_speed`'s rolling stick (``|ρ| ≤ fr N_side`` at ``u = 0``) cannot
    hold, and a set-valued ``ρ`` that is ``fr N`` at the stick's limit and the kinetic
    ``fr N`` beyond ``ε`` is monotone only if it is ``fr N`` in between (own derivation), so
    the root leaves 0 continuously as the need passes ``fr N``. The smoothed sign (≈ 0 near
    ``u = 0``) put the root 5–9 mm/s away at that limit: the sliding loads' fixed point
    alternated across it and its result was the iteration's parity (issue 25).
    """
    tau = drive_torque(cmd, integral, u, mode, p)[0]
    xf, xr = _side_force(u, vxs, vyf, vyr, nf, nr, p)
    turning = 1.0 if u > 0.0 else (-1.0 if u < 0.0 else 0.0)
    return tau / p.r - xf - xr - p.fr * (nf + nr) * turning


def _side_rim_speed(cmd, integral, mode, vxs, vyf, vyr, nf, nr, p):
    """Rim speed (m/s) at which a massless side's drive torque balances its tyre forces.

    Rolling stick first (Karnopp on the wheels' rotation): at ``u = 0`` the rolling
    resistance is static, any ``|ρ| ≤ fr N_side``; if ``τ(0)/r − X_side(0)`` is within that,
    the wheels stand still while their contacts slide, whatever the contacts' slip speed (a
    test on it, ``|sᵢ| ≥ ε``, made the rim jump between 0 and the balance's root on that
    surface and the solver chatter there). Otherwise the balance is
    non-increasing in ``u`` (the drive's torque falls or stays with speed, tyre force and
    rolling resistance rise), so the root is bracketed by expanding steps from the contact's
    own speed and found by the Illinois variant of regula falsi (superlinear, never leaves the
    bracket), to 1e-12 m/s or 1e-10 N.
    """
    tau0 = drive_torque(cmd, integral, 0.0, mode, p)[0]
    xf0, xr0 = _side_force(0.0, vxs, vyf, vyr, nf, nr, p)
    need = tau0 / p.r - xf0 - xr0
    if abs(need) <= p.fr * (nf + nr):
        return 0.0
    lo = hi = vxs
    g0 = _balance(vxs, cmd, integral, mode, vxs, vyf, vyr, nf, nr, p)
    if g0 == 0.0:
        return vxs
    step = p.eps
    glo = ghi = g0
    if g0 > 0.0:  # wheel must turn faster than the ground: search upwards
        for _ in range(60):
            hi = vxs + step
            ghi = _balance(hi, cmd, integral, mode, vxs, vyf, vyr, nf, nr, p)
            if ghi <= 0.0:
                break
            lo, glo = hi, ghi
            step *= 4.0
        if ghi > 0.0:
            return hi  # no balance within 1e34 m/s: unbounded drive (v0 = inf)
    else:
        for _ in range(60):
            lo = vxs - step
            glo = _balance(lo, cmd, integral, mode, vxs, vyf, vyr, nf, nr, p)
            if glo >= 0.0:
                break
            hi, ghi = lo, glo
            step *= 4.0
        if glo < 0.0:
            return lo
    side = 0
    for _ in range(200):
        if ghi == glo:
            break
        u = (lo * ghi - hi * glo) / (ghi - glo)
        if not (lo < u < hi):
            u = 0.5 * (lo + hi)
        gu = _balance(u, cmd, integral, mode, vxs, vyf, vyr, nf, nr, p)
        if gu == 0.0 or hi - lo < 1e-12 or abs(gu) < 1e-10:
            return u
        if gu > 0.0:
            lo, glo = u, gu
            if side == 1:
                ghi *= 0.5
            side = 1
        else:
            hi, ghi = u, gu
            if side == -1:
                glo *= 0.5
            side = -1
    return 0.5 * (lo + hi)


def _contact_ok(x_side, y_axle, n_side, n_axle, p):
    """Utilisation ``√((X/(µx N_side))² + (Y/(µy N_axle))²)`` of the sums' shares (≤ 1 holds),
    of a loaded contact (its side's and axle's loads include its own, so both are > 0)."""
    return math.hypot(x_side / (p.mu * n_side), y_axle / (p.mu_y * n_axle))


def _shares(n, xl, xr, yf, yb):
    """Per-contact forces from the four sums, each shared in proportion to the loads."""
    n1, n2, n3, n4 = n
    nl, nr_, nf, nb = n1 + n3, n2 + n4, n1 + n2, n3 + n4
    fx = (xl * n1 / nl if nl > 0 else 0.0, xr * n2 / nr_ if nr_ > 0 else 0.0,
          xl * n3 / nl if nl > 0 else 0.0, xr * n4 / nr_ if nr_ > 0 else 0.0)
    fy = (yf * n1 / nf if nf > 0 else 0.0, yf * n2 / nf if nf > 0 else 0.0,
          yb * n3 / nb if nb > 0 else 0.0, yb * n4 / nb if nb > 0 else 0.0)
    return fx, fy


def _feasible(n, xl, xr, yf, yb, p):
    """Every contact within its friction limit (a lifted wheel carries nothing, so a force
    sum on a side or an axle whose wheels have both lifted cannot be held: the shares would
    drop it and the stuck accelerations would disagree with the forces)."""
    n1, n2, n3, n4 = n
    nl, nr_, nf, nb = n1 + n3, n2 + n4, n1 + n2, n3 + n4
    tiny = 1e-12 * p.m * p.g
    for total, load in ((xl, nl), (xr, nr_), (yf, nf), (yb, nb)):
        if load <= 0.0 and abs(total) > tiny:
            return False
    worst = max(_contact_ok(xl, yf, nl, nf, p) if n1 > 0 else 0.0,
                _contact_ok(xr, yf, nr_, nf, p) if n2 > 0 else 0.0,
                _contact_ok(xl, yb, nl, nb, p) if n3 > 0 else 0.0,
                _contact_ok(xr, yb, nr_, nb, p) if n4 > 0 else 0.0)
    return worst <= 1.0


def _powers(n, xl, xr, yf, yb, sl, sr, sf, sb, p):
    """Power of each contact's stuck force on its residual slip, per newton of load (W/N).

    With load-proportional shares, ``Fᵢ·sᵢ = Nᵢ (X_side/N_side σ_side + Y_axle/N_axle σ_axle)``.
    A slip component that has decayed below ``1e-3 ε`` counts as zero: an integrator's
    overshoot of the decay through zero must not throw a held contact out of stick (adaptive
    steps grow until the decay overshoots by about the absolute tolerance, far below this).
    """
    dz = _DEAD_SLIP * p.eps
    sl = 0.0 if abs(sl) < dz else sl
    sr = 0.0 if abs(sr) < dz else sr
    sf = 0.0 if abs(sf) < dz else sf
    sb = 0.0 if abs(sb) < dz else sb
    n1, n2, n3, n4 = n
    nl, nr_, nf, nb = n1 + n3, n2 + n4, n1 + n2, n3 + n4
    px_l = xl / nl * sl if nl > 0 else 0.0
    px_r = xr / nr_ * sr if nr_ > 0 else 0.0
    py_f = yf / nf * sf if nf > 0 else 0.0
    py_b = yb / nb * sb if nb > 0 else 0.0
    return (px_l + py_f, px_r + py_f, px_l + py_b, px_r + py_b)


def _decay_rate(k0, w0, w1, p):
    """Smallest decay rate ``k ≥ k0`` (1/s) at which no stuck element does positive work.

    Every element's power is linear in the decay rate (the accelerations, hence the stuck
    forces, are; the loads barely move), ``P(k) = P(0) + k (P(k0) − P(0))/k0``, from its
    values ``w0`` at ``k = 0`` and ``w1`` at ``k0``. An element doing positive work at
    ``k0`` is brought to zero work by a faster decay where the decay's own work is
    dissipative (``P(k0) < P(0)``): the residual slip is then killed in finite time, at a
    deceleration below the holding force over the mass, as Coulomb friction would. Returns
    ``-1`` where no decay rate makes every element dissipative.
    """
    tol = _POWER_TOL * p.g * p.eps
    k = k0
    for i in range(len(w1)):
        if w1[i] > tol:
            slope = (w1[i] - w0[i]) / k0
            if slope >= 0.0:
                return -1.0
            k = max(k, -w0[i] / slope * (1.0 + 1e-9))
    return k


def _rolling_range(cap, u, p):
    """Range ``[lo, hi]`` (N) of a parked side's static rolling resistance ρ at residual rim
    speed ``u`` (m/s), ``cap = fr N_side``: ``|ρ| ≤ cap`` (Coulomb) and no positive work on
    the residual rotation, ``ρ u ≥ 0``, faded in over the dead zone ``δ = 10⁻³ ε`` of
    :func:`_powers`: the bound on the side against ``u`` is ``cap (1 − |u|/δ)``, 0 from
    ``|u| = δ``. Continuous in ``u``, so the rolling resistance of a side not held moves
    continuously as a residual rotation crosses zero (a switch there, of the full ``cap``,
    made the solver chatter, issue 25); the work it allows, at most ``cap δ/4`` W, is within
    :func:`_powers`' dead zone, which counts it as none.
    """
    fade = max(0.0, 1.0 - abs(u) / (_DEAD_SLIP * p.eps))
    if u > 0.0:
        return -cap * fade, cap
    if u < 0.0:
        return -cap, cap * fade
    return -cap, cap


def _stick_free(vx, vy, wz, ul, ur, tl, tr, gx, gy, gz, k, p):
    """Stick with free rim speeds (torque or PI drive): accelerations and force sums.

    Slip rows decay, ``σ̇ = −k σ`` (``k`` in 1/s)::

        ẇz = k (σ_b − σ_f)/L,   v̇y = −k σ_f − a ẇz                       (lateral rows)
        (m + 2j) v̇x = m wz vy + m g_x + (τ_L + τ_R)/r − ρ_L − ρ_R − j k (σ_L + σ_R)
        X_side = τ_side/r − ρ_side − j u̇_side,   u̇_side = v̇x ∓ (t/2) ẇz + k σ_side
        Y_f = (b S_y + M)/L,  Y_b = (a S_y − M)/L,  S_y = m (v̇y + wz vx − g_y),
        M = Izz ẇz + (t/2)(X_L − X_R)

    (the x rows eliminated with the wheel equations, then the body's x equation; y and yaw
    equations for the lateral sums), with kinetic rolling resistance ``ρ = fr N σ(u)``.

    Parked (both rim speeds inside ε) the rotation sticks too and the rolling resistance is
    static: every velocity decays (``v̇x = −k vx``, ``u̇ = −k u``), the wheel equations give
    ``X_side + ρ_side = τ_side/r + j k u_side`` and the body's x equation ``X_L + X_R``; the
    split ``d = X_L − X_R`` left free (the problem is statically indeterminate) is the one of
    least capacity-weighted norm ``Σ X²/µN + Y²/µN + ρ²/(fr N)`` (closed form: every force is
    affine in d), taken within the static limits ``|ρ_side| ≤ fr N_side`` where that
    interval of d is not empty. Feasible while those hold too; where they do not, the wheels
    roll against kinetic rolling resistance while the contacts may still stick.

    Returns ``(ok, (v̇x, v̇y, ẇz, u̇_L, u̇_R), (X_L, X_R, Y_f, Y_b), (ρ_L, ρ_R), loads,
    powers)``: ``ok`` where every contact is within its friction limit, the powers per
    newton of load of each stuck element (:func:`_powers`, then the two sides' static
    rolling resistance).
    """
    m, j, r, ht = p.m, p.j, p.r, p.half_track
    length = p.a + p.b
    sl, sr = vx - wz * ht - ul, vx + wz * ht - ur
    sf, sb = vy + wz * p.a, vy - wz * p.b
    dwz = k * (sb - sf) / length
    dvy = -k * sf - p.a * dwz
    ay = dvy + wz * vx - gy
    sy = m * ay
    if abs(ul) < p.eps and abs(ur) < p.eps and p.fr > 0.0:
        dvx = -k * vx
        dul, dur = -k * ul, -k * ur
        ax = dvx - wz * vy - gx
        n = clip_liftoff(wheel_loads(m, p.a, p.b, 2 * ht, p.h, gz, ax, ay))
        nl, nr_, nf, nb = n[0] + n[2], n[1] + n[3], n[0] + n[1], n[2] + n[3]
        px = m * ax
        t_l, t_r = tl / r + j * k * ul, tr / r + j * k * ur
        # (q0, q1) of X_L, X_R, Y_f, Y_b, ρ_L, ρ_R = q0 + q1 d, and their weights 1/capacity
        yf0 = (p.b * sy + p.izz * dwz) / length
        yb0 = (p.a * sy - p.izz * dwz) / length
        q0 = (0.5 * px, 0.5 * px, yf0, yb0, t_l - 0.5 * px, t_r - 0.5 * px)
        q1 = (0.5, -0.5, ht / length, -ht / length, -0.5, 0.5)
        caps = (p.mu * nl, p.mu * nr_, p.mu_y * nf, p.mu_y * nb, p.fr * nl, p.fr * nr_)
        # an element of zero capacity (a lifted side or axle) has an infinite weight: it must
        # vanish, which fixes d (and _feasible rejects the split if another such one is left)
        num = den = 0.0
        d = math.nan
        for i in range(6):
            if caps[i] > 0.0:
                num += q0[i] * q1[i] / caps[i]
                den += q1[i] * q1[i] / caps[i]
            elif q1[i] != 0.0:
                d = -q0[i] / q1[i]
        rolling = False
        if math.isnan(d):
            d = -num / den if den > 0.0 else 0.0
            # the least norm within the static rolling limits |ρ_side| ≤ fr N_side (the norm
            # is convex in d, so the constrained minimum is the clipped one): a split that
            # holds the wheels is not refused because the unconstrained one would not
            lo = max(2.0 * (q0[4] - caps[4]), -2.0 * (caps[5] + q0[5]))
            hi = min(2.0 * (q0[4] + caps[4]), 2.0 * (caps[5] - q0[5]))
            if lo <= hi:
                d = min(max(d, lo), hi)
            else:
                # the sum ρ_L + ρ_R = q0[4] + q0[5] the hold needs passes the limits' sum
                rolling = True
        xl, xr = q0[0] + q1[0] * d, q0[1] + q1[1] * d
        yf, yb = q0[2] + q1[2] * d, q0[3] + q1[3] * d
        rho_l, rho_r = q0[4] + q1[4] * d, q0[5] + q1[5] * d
        slack = 1.0 + 1e-12  # the clipped split puts ρ on its limit up to round-off
        ok = abs(rho_l) <= p.fr * nl * slack and abs(rho_r) <= p.fr * nr_ * slack
        ok = ok and _feasible(n, xl, xr, yf, yb, p)
        dz = _DEAD_SLIP * p.eps
        w = _powers(n, xl, xr, yf, yb, sl, sr, sf, sb, p) + (
            (-rho_l * ul / nl if nl > 0 and abs(ul) >= dz else 0.0),
            (-rho_r * ur / nr_ if nr_ > 0 and abs(ur) >= dz else 0.0))
        if ok or p.j > 0.0:
            return ok, (dvx, dvy, dwz, dul, dur), (xl, xr, yf, yb), (rho_l, rho_r), n, w
        # not held: the wheels keep a static rolling resistance while the contacts may still
        # stick, within each side's range that does no positive work on its residual
        # rotation (_rolling_range, continuous as the rotation crosses zero; a sign test
        # there, of the full fr N, made the solver chatter, issue 25)
        lo_l, hi_l = _rolling_range(caps[4], ul, p)
        lo_r, hi_r = _rolling_range(caps[5], ur, p)
        if rolling:
            # the rotation cannot be held: with the contacts stuck both massless sides turn
            # together (u̇_L − u̇_R is fixed by the lateral rows), so both roll against their
            # range's bound on the side the hold needed (Karnopp: the applied force decides,
            # continuous where the hold reaches its limit), faded into the kinetic law over
            # the rotation's band by the side nearer its edge, continuous where a rim speed
            # leaves the band
            up = q0[4] + q0[5] > 0.0
            static = (hi_l if up else lo_l, hi_r if up else lo_r)
            fade = 1.0 - max(abs(ul), abs(ur)) / p.eps
        else:
            # held, but the contacts cannot be: the hold's split, faded into the kinetic
            # law by 1 − x⁴ over the rotation's band, x = max|u|/ε (undimmed, it met the
            # kinetic value with a jump where a rim speed leaves the band, on which runs
            # chattered, issue 25); within x⁴ of the held state at the contacts' limit, as
            # _band_weight is at the stick limit (1 − x jumped by x there)
            static = (min(max(rho_l, lo_l), hi_l), min(max(rho_r, lo_r), hi_r))
            x2 = (max(abs(ul), abs(ur)) / p.eps) ** 2
            fade = 1.0 - x2 * x2
    else:
        static = (math.nan, math.nan)
        fade = 0.0
    ax = -gx  # first guess for the loads: static split
    n = clip_liftoff(wheel_loads(m, p.a, p.b, 2 * ht, p.h, gz, ax, ay))
    dvx = rho_l = rho_r = 0.0
    for _ in range(_STICK_LOAD_PASSES):
        rho_l = p.fr * (n[0] + n[2]) * smooth_sign(ul, p.eps)
        rho_r = p.fr * (n[1] + n[3]) * smooth_sign(ur, p.eps)
        if static[0] == static[0]:
            rho_l = fade * static[0] + (1.0 - fade) * rho_l
        if static[1] == static[1]:
            rho_r = fade * static[1] + (1.0 - fade) * rho_r
        drive = m * wz * vy + m * gx + (tl + tr) / r - j * k * (sl + sr)
        dvx = (drive - rho_l - rho_r) / (m + 2 * j)
        ax = dvx - wz * vy - gx
        n = clip_liftoff(wheel_loads(m, p.a, p.b, 2 * ht, p.h, gz, ax, ay))
    dul = dvx - ht * dwz + k * sl
    dur = dvx + ht * dwz + k * sr
    xl = tl / r - rho_l - j * dul
    xr = tr / r - rho_r - j * dur
    mz = p.izz * dwz + ht * (xl - xr)
    yf = (p.b * sy + mz) / length
    yb = (p.a * sy - mz) / length
    ok = _feasible(n, xl, xr, yf, yb, p)
    w = _powers(n, xl, xr, yf, yb, sl, sr, sf, sb, p) + (0.0, 0.0)
    return ok, (dvx, dvy, dwz, dul, dur), (xl, xr, yf, yb), (rho_l, rho_r), n, w


def _lateral_at_limit(n, xl, xr, yf, yb, p):
    """Scale ``λ ∈ [0, 1)`` of the lateral sums that puts the worst contact on its limit.

    Stick with free, massless rims failed only because a contact's lateral share does not fit
    beside its traction: ``(X_side/(µx N_side))² + (λ Y_axle/(µy N_axle))² ≤ 1`` at every
    loaded contact, the traction ``X`` kept (the massless wheel's balance fixes it). Returns
    the largest such ``λ`` below 1, or ``-1`` where a contact's traction alone passes its
    limit (the wheels then spin: sliding), where a side whose wheels have both lifted is
    left a traction (its limit is 0: the free rims spin up, as in sliding, and the shares
    would drop the force the stuck accelerations count) or the stuck forces fit (``λ``
    would be 1).
    """
    n1, n2, n3, n4 = n
    nl, nr_, nf, nb = n1 + n3, n2 + n4, n1 + n2, n3 + n4
    tiny = 1e-12 * p.m * p.g  # round-off of a force sum, as in _feasible
    if (nl <= 0.0 and abs(xl) > tiny) or (nr_ <= 0.0 and abs(xr) > tiny):
        return -1.0
    lam = 1.0
    for ni, x, y, ns, na in ((n1, xl, yf, nl, nf), (n2, xr, yf, nr_, nf),
                             (n3, xl, yb, nl, nb), (n4, xr, yb, nr_, nb)):
        if ni <= 0.0:
            continue
        ux = x / (p.mu * ns)
        uy = abs(y) / (p.mu_y * na)
        room = 1.0 - ux * ux
        if room <= 0.0:
            return -1.0
        if uy * uy > room:
            lam = min(lam, math.sqrt(room) / uy)
    return lam if lam < 1.0 else -1.0


def _lateral_box(n, xl, xr, vx, vy, wz, gy, k, p):
    """Lateral sums ``(Y_f, Y_b)`` (N) of free, massless rims held at the contacts' limit
    inside the band: each axle stuck where its force fits, at its limit where it does not.

    With the traction sums ``X_L, X_R`` fixed (the massless wheels' balance) and the loads
    ``n`` those of the stuck state, the lateral slip rows are affine in the two sums::

        σ̇ + k σ = W Y + c,   W = [[1/m + a²/Izz, 1/m − a b/Izz], [1/m − a b/Izz, 1/m + b²/Izz]]
        c_f = g_y − wz vx + a (t/2)(X_R − X_L)/Izz + k σ_f,   c_b = the same with −b for a

    (the body's y and yaw equations, :func:`_stick_free`'s lateral rows; ``W`` is the Delassus
    operator of the two lateral contacts, symmetric positive definite). Each axle's sum may
    take ``|Y| ≤ L``, ``L = µy N_axle √(1 − max ux²)`` over its loaded contacts (``ux`` the
    side's traction share of its limit: the room the friction ellipse leaves beside it), and
    no positive work on its residual slip, ``Y σ ≤ 0``, faded in over the dead zone of
    :func:`_powers` as :func:`_rolling_range` does for the wheels (continuous in σ; a switch
    there, of the stuck axle's force crossing zero, made the solver chatter). Coulomb's law
    per axle, stuck (``σ̇ + kσ = 0`` inside its range) or on a bound against the slip's
    acceleration, is the box-constrained linear complementarity problem of Moreau's and
    Stewart–Trinkle's time stepping (Moreau 1988, "Unilateral contact and dry friction in
    finite freedom dynamics", CISM 302; Stewart and Trinkle 1996, Int. J. Numer. Meth. Eng.
    39:2673), with the slips' decay ``−kσ`` as the target instead of a step's velocity. With
    ``W`` positive definite it is the minimum of ``½ Yᵀ W Y + cᵀ Y`` over the box (its
    gradient is ``σ̇ + kσ``): unique and Lipschitz in ``c`` and the bounds (own derivation of
    the 2×2 case: the unconstrained minimum, the full stick, where it lies in the box;
    otherwise the best of the four edges' clipped 1-D minima). So the state moves
    continuously as an axle reaches or leaves its limit. Scaling both sums by the worst
    contact's ``λ`` instead (before) let the axle that was not at its limit drift under a
    force it could have held until its residual slip left the positive-work test's dead zone,
    where the state switched to sliding (issue 25: `coulomb` PI stalls of
    ``benchmarks/bench_stalls.py``, σ_b at ±1e-5 m/s).
    """
    m, izz, a, b, ht = p.m, p.izz, p.a, p.b, p.half_track
    nl, nr_, nf, nb = n[0] + n[2], n[1] + n[3], n[0] + n[1], n[2] + n[3]
    ul2 = (xl / (p.mu * nl)) ** 2 if nl > 0.0 else 0.0
    ur2 = (xr / (p.mu * nr_)) ** 2 if nr_ > 0.0 else 0.0
    # each axle's room beside the traction of its loaded contacts: a lifted contact's side has
    # lifted (its share ul2 or ur2 is 0) or its axle has (its limit µy N_axle is 0), the
    # lift-off split being a front fraction times a left one (loads.clip_liftoff)
    room = math.sqrt(max(0.0, 1.0 - max(ul2, ur2)))
    lf, lb = p.mu_y * nf * room, p.mu_y * nb * room
    sf, sb = vy + wz * a, vy - wz * b
    # the force's range is the negated resistance range: Y σ ≤ 0 is ρ σ ≥ 0 for ρ = −Y
    neg_hi, neg_lo = _rolling_range(lf, sf, p)
    lo_f, hi_f = -neg_lo, -neg_hi
    neg_hi, neg_lo = _rolling_range(lb, sb, p)
    lo_b, hi_b = -neg_lo, -neg_hi
    w11, w22, w12 = 1.0 / m + a * a / izz, 1.0 / m + b * b / izz, 1.0 / m - a * b / izz
    turn = ht * (xr - xl) / izz
    cf = gy - wz * vx + a * turn + k * sf
    cb = gy - wz * vx - b * turn + k * sb
    det = w11 * w22 - w12 * w12
    yf, yb = (w12 * cb - w22 * cf) / det, (w12 * cf - w11 * cb) / det
    if lo_f <= yf <= hi_f and lo_b <= yb <= hi_b:
        return yf, yb
    best = math.inf
    for edge in range(4):
        if edge < 2:  # Y_f on a bound, Y_b its clipped minimum
            ef = hi_f if edge == 0 else lo_f
            eb = min(hi_b, max(lo_b, -(cb + w12 * ef) / w22))
        else:
            eb = hi_b if edge == 2 else lo_b
            ef = min(hi_f, max(lo_f, -(cf + w12 * eb) / w11))
        val = 0.5 * (w11 * ef * ef + 2.0 * w12 * ef * eb + w22 * eb * eb) + cf * ef + cb * eb
        if val < best:
            best, yf, yb = val, ef, eb
    return yf, yb


def _band_weight(lam, sl, sr, sf, sb, eps):
    """Weight of a contact state held at its limit inside the band against the kinetic law:
    ``λ (1 − x⁴)`` with ``x = max|slip component|/ε`` (clipped at 1) and ``λ`` the lateral
    scale of :func:`_lateral_at_limit`. 0 at the band's edge (``x = 1``), where the smoothed
    law is exactly the kinetic one, and where a contact's traction alone reaches its limit
    (``λ = 0``); at the stick limit (``λ → 1``) ``1 − x⁴``, within 1.6e-7 of the stuck state's
    1 while the residual slips that stick leaves are under ε/50 (Karnopp 1985: there the
    saturated force is the stuck one). So the friction force is continuous across the band's
    edge and nearly so across the stick limit (``λ (1 − x)`` left a jump of ``x`` there, 2 %
    at a residual slip of ε/50, on which a PI-driven run chattered, issue 25), with a slope
    in x bounded by 4 (a weight exact at the stick limit must be discontinuous where it
    meets the band's edge, and its slope near there amplified the round-off by which the
    compiled model differs from Python's into different steps, tests/test_fast.py)."""
    x = min(1.0, max(abs(sl), abs(sr), abs(sf), abs(sb)) / eps)
    x2 = x * x
    return lam * (1.0 - x2 * x2)


def _mix9(w, a, b):
    """``w a + (1 − w) b`` for two 9-tuples (the derivatives of :func:`dynamics`)."""
    c = 1.0 - w
    return (w * a[0] + c * b[0], w * a[1] + c * b[1], w * a[2] + c * b[2],
            w * a[3] + c * b[3], w * a[4] + c * b[4], w * a[5] + c * b[5],
            w * a[6] + c * b[6], w * a[7] + c * b[7], w * a[8] + c * b[8])


def _mix22(w, a, b):
    """``w a + (1 − w) b`` for two 22-tuples (the outputs, :data:`OUTPUT_NAMES`)."""
    c = 1.0 - w
    return (w * a[0] + c * b[0], w * a[1] + c * b[1], w * a[2] + c * b[2],
            w * a[3] + c * b[3], w * a[4] + c * b[4], w * a[5] + c * b[5],
            w * a[6] + c * b[6], w * a[7] + c * b[7], w * a[8] + c * b[8],
            w * a[9] + c * b[9], w * a[10] + c * b[10], w * a[11] + c * b[11],
            w * a[12] + c * b[12], w * a[13] + c * b[13], w * a[14] + c * b[14],
            w * a[15] + c * b[15], w * a[16] + c * b[16], w * a[17] + c * b[17],
            w * a[18] + c * b[18], w * a[19] + c * b[19], w * a[20] + c * b[20],
            w * a[21] + c * b[21])


def _solve3(s11, s13, s22, s23, s33, q1, q2, q3):
    """Solve the symmetric system ``[[s11, 0, s13], [0, s22, s23], [s13, s23, s33]] λ = q``
    by eliminating λ₁, λ₂ (Schur complement); ``ok`` False where it is singular."""
    if s11 <= 0.0 or s22 <= 0.0:
        return False, 0.0, 0.0, 0.0
    schur = s33 - s13 * s13 / s11 - s23 * s23 / s22
    if schur <= 1e-12 * s33:
        return False, 0.0, 0.0, 0.0
    l3 = (q3 - s13 * q1 / s11 - s23 * q2 / s22) / schur
    return True, (q1 - s13 * l3) / s11, (q2 - s23 * l3) / s22, l3


def _stick_prescribed(vx, vy, wz, ul, ur, gx, gy, gz, k, p):
    """Stick with prescribed, equal rim speeds (held wheels or equal speed commands).

    The slip rows fix the accelerations, ``v̇x = −k (σ_L + σ_R)/2``, ``ẇz = k (σ_b − σ_f)/L``,
    ``v̇y = −k σ_f − a ẇz`` (consistent because ``u_L = u_R``); three equations of motion share
    the four sums, so take the one of least ``Σ sum²/capacity`` (capacities ``c = µ N`` of the
    side or axle): ``X_L = c_L (λx − (t/2) λz)``, ``X_R = c_R (λx + (t/2) λz)``,
    ``Y_f = c_f (λy + a λz)``, ``Y_b = c_b (λy − b λz)`` with λ from the three equations.

    Returns ``(ok, (v̇x, v̇y, ẇz), (X_L, X_R, Y_f, Y_b), loads)``.
    """
    m, ht = p.m, p.half_track
    length = p.a + p.b
    sl, sr = vx - wz * ht - ul, vx + wz * ht - ur
    sf, sb = vy + wz * p.a, vy - wz * p.b
    dvx = -0.5 * k * (sl + sr)
    dwz = k * (sb - sf) / length
    dvy = -k * sf - p.a * dwz
    ax, ay = dvx - wz * vy - gx, dvy + wz * vx - gy
    n = clip_liftoff(wheel_loads(m, p.a, p.b, 2 * ht, p.h, gz, ax, ay))
    cl, cr = p.mu * (n[0] + n[2]), p.mu * (n[1] + n[3])
    cf, cb = p.mu_y * (n[0] + n[1]), p.mu_y * (n[2] + n[3])
    s13 = ht * (cr - cl)
    s23 = p.a * cf - p.b * cb
    s33 = ht * ht * (cl + cr) + p.a * p.a * cf + p.b * p.b * cb
    solved, lx, ly, lz = _solve3(cl + cr, s13, cf + cb, s23, s33, m * ax, m * ay, p.izz * dwz)
    if not solved:
        return False, (dvx, dvy, dwz), (0.0, 0.0, 0.0, 0.0), n, (0.0, 0.0, 0.0, 0.0)
    xl, xr = cl * (lx - ht * lz), cr * (lx + ht * lz)
    yf, yb = cf * (ly + p.a * lz), cb * (ly - p.b * lz)
    ok = _feasible(n, xl, xr, yf, yb, p)
    return ok, (dvx, dvy, dwz), (xl, xr, yf, yb), n, _powers(n, xl, xr, yf, yb, sl, sr, sf, sb, p)


def _load_step(ax, ay, res_x, res_y, raw, u1, u2, u3, u4, gz, p):
    """Next iterate of the sliding loads' fixed point ``A = Σ Nᵢ(A) fᵢ / m``.

    With the contact's force per newton ``fᵢ`` frozen (exact for the slip model, whose rim
    speeds are states; for massless wheels the rims are re-solved each pass), the map is the
    thesis's product split, bilinear in ``(A_x, A_y)`` (:func:`skidsteer.physics.loads.wheel_loads`:
    ``N₁ = N_f(A_x) f_L(A_y)``…), so a Newton step with its exact 2×2 Jacobian converges
    quadratically where plain substitution contracts by only 0.55–0.7 a pass (both sides
    friction-limited). Where a wheel has lifted off (clipped loads) or the Jacobian is
    singular, the plain substitution step is taken.
    """
    if min(raw[0], raw[1], raw[2], raw[3]) <= 0.0:
        return ax + res_x, ay + res_y
    m, h, length, track = p.m, p.h, p.a + p.b, 2 * p.half_track
    wn = -m * gz
    nf = (p.b * wn - h * m * ax) / length
    nr = (p.a * wn + h * m * ax) / length
    d = h * m * ay / (track * wn)
    fl, frr = 0.5 - d, 0.5 + d
    dnf, dnr = -h * m / length, h * m / length  # ∂N_f/∂A_x, ∂N_r/∂A_x
    dfl, dfr = -h * m / (track * wn), h * m / (track * wn)  # ∂f_L/∂A_y, ∂f_R/∂A_y
    # ∂Nᵢ/∂A_x and ∂Nᵢ/∂A_y for wheels 1..4 (FL, FR, RL, RR)
    jx = (dnf * fl, dnf * frr, dnr * fl, dnr * frr)
    jy = (nf * dfl, nf * dfr, nr * dfl, nr * dfr)
    u = (u1, u2, u3, u4)
    j11 = j12 = j21 = j22 = 0.0
    for i in range(4):
        j11 += jx[i] * u[i][0]
        j12 += jy[i] * u[i][0]
        j21 += jx[i] * u[i][1]
        j22 += jy[i] * u[i][1]
    j11, j12, j21, j22 = j11 / m - 1.0, j12 / m, j21 / m, j22 / m - 1.0
    det = j11 * j22 - j12 * j21
    if abs(det) < 1e-12:
        return ax + res_x, ay + res_y
    return (ax - (j22 * res_x - j12 * res_y) / det, ay - (-j21 * res_x + j11 * res_y) / det)


def dynamics(psi, vx, vy, wz, ul, ur, il, ir, zl, zr, cmd_l, cmd_r, mode, p: ContactParams):
    """Accelerations and outputs of the skid-steer at one instant (module docstring).

    Parameters
    ----------
    psi : heading on the plane, rad. vx, vy, wz : body velocities, m/s and rad/s.
    ul, ur : side rim speeds, m/s (read when ``p.j > 0`` in torque or PI mode; otherwise the
        rim speeds are solved for or prescribed). il, ir : PI integrals, m.
    zl, zr : the sides' dig-in (dimensionless, :func:`dig_rate`; 0 without one).
    cmd_l, cmd_r : side commands: torques (N·m) or rim speeds (m/s), by ``mode``.
    mode : one of :data:`MODE_CODES`' values. p : :class:`ContactParams`.

    Returns
    -------
    ``(v̇x, v̇y, ẇz, u̇_L, u̇_R, i̇_L, i̇_R, ż_L, ż_R)`` and the outputs (:data:`OUTPUT_NAMES`).
    """
    d = psi - p.uphill
    gx = -p.g * p.sin_slope * math.cos(d)
    gy = p.g * p.sin_slope * math.sin(d)
    gz = -p.g * p.cos_slope
    m, r, ht, eps = p.m, p.r, p.half_track, p.eps
    vxl, vxr = vx - wz * ht, vx + wz * ht
    vyf, vyr = vy + wz * p.a, vy - wz * p.b
    free = mode == MODE_TORQUE or mode == MODE_PID
    massless = free and p.j == 0.0
    if mode == MODE_HOLD:
        ul = ur = 0.0
    elif mode == MODE_SPEED and p.tread_lag == 0.0:
        ul, ur = cmd_l, cmd_r  # prescribed exactly (else the states relax to them)
    elif massless:
        ul, ur = vxl, vxr  # rolling without slip: the stick candidate
    nan = math.nan
    dil = dir_ = 0.0
    tl = tr = 0.0
    cur_l = cur_r = nan
    if free:
        tl, cur_l, dil = drive_torque(cmd_l, il, ul, mode, p)
        tr, cur_r, dir_ = drive_torque(cmd_r, ir, ur, mode, p)

    band = 0.0  # weight of the Karnopp candidate (held, held_out) blended into sliding
    held = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    held_out = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    slow = (abs(vyf) < eps and abs(vyr) < eps and abs(vxl - ul) < eps and abs(vxr - ur) < eps)
    tol = _POWER_TOL * p.g * eps
    dig = p.dig_length > 0.0  # dig-in: the smoothed law throughout (its µ_y moves)
    if slow and not dig and (massless or (mode == MODE_TORQUE and abs(vx) < eps
                                          and abs(ul) < eps and abs(ur) < eps)):
        k = p.k_stick
        ok, acc, sums, _, n, w = _stick_free(vx, vy, wz, ul, ur, tl, tr, gx, gy, gz, k, p)
        if ok and max(w) > tol:
            w0 = _stick_free(vx, vy, wz, ul, ur, tl, tr, gx, gy, gz, 0.0, p)[5]
            k = _decay_rate(k, w0, w, p)
            if k > 0.0:
                ok, acc, sums, _, n, w = _stick_free(vx, vy, wz, ul, ur, tl, tr, gx, gy, gz,
                                                       k, p)
        karnopp = False
        lam = 1.0
        if not ok and massless:
            # Karnopp inside the band: where the stuck lateral forces pass a contact's limit
            # they saturate there (the applied force, not the residual slip, decides), and
            # the body turns under the remainder; blended into the kinetic law over the band
            # below (_band_weight)
            lam = _lateral_at_limit(n, sums[0], sums[1], sums[2], sums[3], p)
            if lam >= 0.0:
                yf, yb = _lateral_box(n, sums[0], sums[1], vx, vy, wz, gy, k, p)
                sums = (sums[0], sums[1], yf, yb)
                dwz = (p.a * yf - p.b * yb + ht * (sums[1] - sums[0])) / p.izz
                acc = (acc[0], (yf + yb) / m + gy - wz * vx, dwz, acc[3], acc[4])
                w = _powers(n, sums[0], sums[1], yf, yb, vxl - ul, vxr - ur, vyf, vyr,
                            p) + (0.0, 0.0)
                ok = karnopp = True
        if ok and max(w) <= tol:
            fx, fy = _shares(n, sums[0], sums[1], sums[2], sums[3])
            raw = wheel_loads(m, p.a, p.b, 2 * ht, p.h, gz, acc[0] - wz * vy - gx,
                              acc[1] + wz * vx - gy)
            out = n + fx + fy + (tl, tr, cur_l, cur_r, ul, ur, vxl - ul, vxr - ur,
                                 0.0 if karnopp else 1.0,
                                 min(raw[0], raw[1], raw[2], raw[3]) / (-m * gz))
            der = (acc[0], acc[1], acc[2], acc[3], acc[4], dil, dir_, 0.0, 0.0)
            # 1 at the stick limit, 0 at the band's edge and where a contact's traction
            # alone reaches its limit (the wheels spin: the kinetic law), continuous at each
            band = _band_weight(lam, vxl - ul, vxr - ur, vyf, vyr, eps) if karnopp else 1.0
            if band >= 1.0:
                return der, out
            held, held_out = der, out
    elif slow and not free and not dig and ul == ur and p.tread_lag == 0.0:
        k = p.k_stick
        ok, acc, sums, n, w = _stick_prescribed(vx, vy, wz, ul, ur, gx, gy, gz, k, p)
        if ok and max(w) > tol:
            w0 = _stick_prescribed(vx, vy, wz, ul, ur, gx, gy, gz, 0.0, p)[4]
            k = _decay_rate(k, w0, w, p)
            if k > 0.0:
                ok, acc, sums, n, w = _stick_prescribed(vx, vy, wz, ul, ur, gx, gy, gz, k, p)
        if ok and max(w) <= tol:
            fx, fy = _shares(n, sums[0], sums[1], sums[2], sums[3])
            rl = rr = 0.0
            if mode == MODE_SPEED:
                rl = p.fr * (n[0] + n[2]) * smooth_sign(ul, eps)
                rr = p.fr * (n[1] + n[3]) * smooth_sign(ur, eps)
            raw = wheel_loads(m, p.a, p.b, 2 * ht, p.h, gz, acc[0] - wz * vy - gx,
                              acc[1] + wz * vx - gy)
            tl, tr = r * (fx[0] + fx[2] + rl), r * (fx[1] + fx[3] + rr)
            out = n + fx + fy + (tl, tr, nan, nan, ul, ur, vxl - ul, vxr - ur, 1.0,
                                 min(raw[0], raw[1], raw[2], raw[3]) / (-m * gz))
            return (acc[0], acc[1], acc[2], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0), out

    # ---- sliding: forces from the friction law, loads and forces solved together
    ax, ay = -gx, -gy
    fx = fy = (0.0, 0.0, 0.0, 0.0)
    raw = n = (0.0, 0.0, 0.0, 0.0)
    # the force per newton of each contact: with the rims given (states, held or prescribed)
    # it does not depend on the loads, so it is computed once; massless rims are re-solved
    # on every pass below
    u1 = u2 = u3 = u4 = (0.0, 0.0)
    muy_l = dug_in_lateral(zl, p) if dig else p.mu_y
    muy_r = dug_in_lateral(zr, p) if dig else p.mu_y
    if not massless:
        u1 = unit_force(vxl - ul, vyf, ul, muy_l, eps, p)
        u2 = unit_force(vxr - ur, vyf, ur, muy_r, eps, p)
        u3 = unit_force(vxl - ul, vyr, ul, muy_l, eps, p)
        u4 = unit_force(vxr - ur, vyr, ur, muy_r, eps, p)
    best_size, best_ax, best_ay = math.inf, ax, ay
    best_n = best_raw = best_fx = best_fy = (0.0, 0.0, 0.0, 0.0)
    best_ul, best_ur = ul, ur
    for it in range(p.n_iter + 1):
        raw = wheel_loads(m, p.a, p.b, 2 * ht, p.h, gz, ax, ay)
        n = clip_liftoff(raw)
        if massless:
            ul = _side_rim_speed(cmd_l, il, mode, vxl, vyf, vyr, n[0], n[2], p)
            ur = _side_rim_speed(cmd_r, ir, mode, vxr, vyf, vyr, n[1], n[3], p)
            u1 = unit_force(vxl - ul, vyf, ul, muy_l, eps, p)
            u2 = unit_force(vxr - ur, vyf, ur, muy_r, eps, p)
            u3 = unit_force(vxl - ul, vyr, ul, muy_l, eps, p)
            u4 = unit_force(vxr - ur, vyr, ur, muy_r, eps, p)
        fx = (n[0] * u1[0], n[1] * u2[0], n[2] * u3[0], n[3] * u4[0])
        fy = (n[0] * u1[1], n[1] * u2[1], n[2] * u3[1], n[3] * u4[1])
        res_x = (fx[0] + fx[1] + fx[2] + fx[3]) / m - ax
        res_y = (fy[0] + fy[1] + fy[2] + fy[3]) / m - ay
        size = abs(res_x) + abs(res_y)
        if massless and size >= best_size and it > 0:
            # the step from the best iterate did not reduce the residual: halve it (a
            # backtracking line search, Dennis and Schnabel 1983, 6.3; the frozen forces'
            # Newton step ignores how the re-solved rims move with the loads), and end on
            # the best iterate, not on whichever the pass count stops at (the iterates
            # alternated there and the result was the count's parity, issue 25)
            if it == p.n_iter:
                n, raw, ul, ur, fx, fy = best_n, best_raw, best_ul, best_ur, best_fx, best_fy
                break
            ax, ay = 0.5 * (best_ax + ax), 0.5 * (best_ay + ay)
            continue
        if size <= 1e-12 * p.g or it == p.n_iter:
            break
        best_size, best_ax, best_ay = size, ax, ay
        best_n, best_raw, best_ul, best_ur, best_fx, best_fy = n, raw, ul, ur, fx, fy
        ax, ay = _load_step(ax, ay, res_x, res_y, raw, u1, u2, u3, u4, gz, p)
    xl, xr = fx[0] + fx[2], fx[1] + fx[3]
    # kinetic rolling resistance on each side's load (locked wheels do not roll); a massless
    # side needs none here: its balance was solved with it in _side_rim_speed
    rho_l = rho_r = 0.0
    if mode != MODE_HOLD:
        rho_l = p.fr * (n[0] + n[2]) * smooth_sign(ul, eps)
        rho_r = p.fr * (n[1] + n[3]) * smooth_sign(ur, eps)
    if free:
        if massless:
            tl, cur_l, dil = drive_torque(cmd_l, il, ul, mode, p)
            tr, cur_r, dir_ = drive_torque(cmd_r, ir, ur, mode, p)
            dul = dur = 0.0
        else:
            dul = (tl / r - xl - rho_l) / p.j
            dur = (tr / r - xr - rho_r) / p.j
    else:
        tl, tr = r * (xl + rho_l), r * (xr + rho_r)
        dul = dur = 0.0
        if mode == MODE_SPEED and p.tread_lag > 0.0:
            dul, dur = tread_relaxation(ul, cmd_l, p), tread_relaxation(ur, cmd_r, p)
    mz = p.a * (fy[0] + fy[1]) - p.b * (fy[2] + fy[3]) - ht * xl + ht * xr
    acc = ((xl + xr) / m + gx + wz * vy, (fy[0] + fy[1] + fy[2] + fy[3]) / m + gy - wz * vx,
           mz / p.izz)
    out = n + fx + fy + (tl, tr, cur_l, cur_r, ul, ur, vxl - ul, vxr - ur, 0.0,
                         min(raw[0], raw[1], raw[2], raw[3]) / (-m * gz))
    dzl, dzr = dig_rate(zl, vxl - ul, vxl, p), dig_rate(zr, vxr - ur, vxr, p)  # 0 without
    der = (acc[0], acc[1], acc[2], dul, dur, dil, dir_, dzl, dzr)
    if band > 0.0:
        return _mix9(band, held, der), _mix22(band, held_out, out)
    return der, out
