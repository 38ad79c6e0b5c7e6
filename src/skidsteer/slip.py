"""Wheel-slip model (model name ``"slip"``): wheel spin as state, traction from slip.

Beyond the thesis's chapter 3 (its "future work", chapter 5): each side's two chained wheels
spin at ``ω`` with the side's rotating inertia ``J`` (wheels, chain, gears and the motor rotors
reflected through the gear ratio), so longitudinal slip exists and every tyre force comes from
the contact's slip velocity through a friction law (:mod:`skidsteer.friction`, chosen by the
vehicle's ``[contact]`` table); the drive is a DC motor model (:func:`skidsteer.drive.
motor_side_torque`) driven by torque commands, by the PI wheel-speed controller, or replaced
by prescribed wheel speeds.

State (:data:`STATE_NAMES`; REP-103 body axes, plane frame P as in :mod:`skidsteer.model`)::

    x, y [m]  yaw [rad]  vx, vy [m/s]  wz [rad/s]  omega_left, omega_right [rad/s]
    int_left, int_right [m]   (integrals of the PI controller's rim-speed errors)

Equations (own derivation; body as in :mod:`skidsteer.model`)::

    m (v̇x − wz vy) = Σ Fxᵢ + m g_x        Izz ẇz = Σ (xᵢ Fyᵢ − yᵢ Fxᵢ)
    m (v̇y + wz vx) = Σ Fyᵢ + m g_y
    J ω̇_side      = τ_side − r Σ_side Fxᵢ − fr r Σ_side Nᵢ σ(ω r)

with wheel-contact slips ``sᵢ = (vx − wz yᵢ − ω_side r,  vy + wz xᵢ)`` and tyre forces
``Fᵢ = Nᵢ · f_law(sᵢ)`` (each law is proportional to the load). Rolling resistance is a moment
``fr N r`` on the wheel opposing its rotation (it reaches the body through the slip it
causes). Loads: the static split plus load transfer of :mod:`skidsteer.loads`, solved with
the forces by fixed-point iteration as in the Coulomb model. With the wheels held
(:class:`~skidsteer.drive.Hold`) or prescribed (:class:`~skidsteer.drive.PrescribedSpeed`),
``ω`` follows the command and ``tau_left``/``tau_right`` report the torque the wheels need.

No stick model here: with wheels free to spin, a parked robot is held by the smoothed
friction only, so it creeps at under ``ε`` (the contact's ``slip_velocity``) when loaded
below the friction limit. The thesis's model (``coulomb``) is the one with exact stiction.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from .drive import motor_side_torque
from .friction import anisotropic, friction_circle, shear_displacement, smooth_sign
from .loads import clip_liftoff, wheel_loads
from .vehicle import STANDARD_GRAVITY, ParameterError, Vehicle

STATE_NAMES = ("x", "y", "yaw", "vx", "vy", "wz", "omega_left", "omega_right", "int_left",
               "int_right")
STATE_UNITS = ("m", "m", "rad", "m/s", "m/s", "rad/s", "rad/s", "rad/s", "m", "m")
OUTPUT_NAMES = (
    "N1", "N2", "N3", "N4", "Fx1", "Fx2", "Fx3", "Fx4", "Fy1", "Fy2", "Fy3", "Fy4",
    "tau_left", "tau_right", "current_left", "current_right", "slip_left", "slip_right",
    "min_load_ratio",
)
"""Loads N (N), tyre forces (N, body axes), side torques (N·m), motor currents (A, per motor),
longitudinal slip velocity of each side's contacts at the CG line ``vx ∓ wz t/2 − ω r`` (m/s),
and the smallest raw load / weight."""

_LAWS = {"friction-circle": 0, "anisotropic": 1, "shear-displacement": 2}
LOAD_ITERATIONS = 6


class SlipParams(NamedTuple):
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
    modulus: float
    patch: float
    eps: float
    g: float
    sin_slope: float
    cos_slope: float
    uphill: float
    motor: object
    inertia: float
    kp: float
    ki: float


def make_params(vehicle: Vehicle, terrain) -> SlipParams:
    """Flatten the vehicle (which needs ``[contact]`` and ``[motor]``) and terrain."""
    for table in ("contact", "motor"):
        if getattr(vehicle, table) is None:
            raise ParameterError(
                f"vehicle {vehicle.name!r}: has no [{table}] table, which the slip model needs "
                "(see src/skidsteer/data/pioneer3at.toml)")
    g, c, mo = vehicle.geometry, vehicle.contact, vehicle.motor
    return SlipParams(
        m=vehicle.mass.mass, izz=vehicle.mass.izz, a=g.cg_to_front_axle, b=g.cg_to_rear_axle,
        half_track=g.track / 2, h=g.cg_height, r=g.wheel_radius,
        mu=vehicle.tyre.friction_coefficient, mu_y=c.lateral_friction_coefficient,
        fr=vehicle.tyre.rolling_resistance, law=_LAWS[c.law], modulus=c.shear_modulus,
        patch=c.patch_length, eps=c.slip_velocity, g=STANDARD_GRAVITY,
        sin_slope=math.sin(terrain.slope), cos_slope=math.cos(terrain.slope),
        uphill=terrain.uphill, motor=mo, inertia=mo.side_inertia, kp=mo.speed_kp,
        ki=mo.speed_ki)


def _unit_force(sx: float, sy: float, rim: float, p: SlipParams) -> tuple[float, float]:
    """Tyre force per newton of load for slip (sx, sy), m/s, at rim speed ``rim``."""
    if p.law == 0:
        return friction_circle(sx, sy, 1.0, p.mu, p.eps)
    if p.law == 1:
        return anisotropic(sx, sy, 1.0, p.mu, p.mu_y, p.eps)
    return shear_displacement(sx, sy, rim, 1.0, p.mu, p.mu_y, p.modulus, p.patch, p.eps)


def _drive(command: float, speed_error_integral: float, omega: float, mode: str,
           p: SlipParams) -> tuple[float, float, float]:
    """Side torque (N·m), motor current (A) and the integrator's derivative (m/s)."""
    if mode == "torque":
        tau, i = motor_side_torque(command, omega, p.motor)
        return tau, i, 0.0
    err = command - omega * p.r  # PI on rim speed, m/s
    wanted = p.kp * err + p.ki * speed_error_integral
    tau, i = motor_side_torque(wanted, omega, p.motor)
    # Back-calculation anti-windup (Åström & Hägglund, "Advanced PID Control", 2006, 3.5)
    # with the tracking time equal to the integral time kp/ki: while the motor saturates,
    # the integral is pulled back by (τ − τ*)/kp. Continuous, unlike conditional integration,
    # so a stiff solver sees no switching.
    return tau, i, err + (tau - wanted) / p.kp if p.kp > 0 else err


def evaluate(x, command: tuple[float, float], mode: str, p: SlipParams):
    """State derivative and outputs (:data:`STATE_NAMES`, :data:`OUTPUT_NAMES`). Pure."""
    _, _, psi, vx, vy, wz, oml, omr, il, ir = (float(v) for v in x)
    d = psi - p.uphill
    gx = -p.g * p.sin_slope * math.cos(d)
    gy = p.g * p.sin_slope * math.sin(d)
    gz = -p.g * p.cos_slope
    ht, r = p.half_track, p.r
    if mode == "hold":
        oml = omr = 0.0
    elif mode == "speed":
        oml, omr = command[0] / r, command[1] / r
    rim_l, rim_r = oml * r, omr * r
    vxl, vxr = vx - wz * ht, vx + wz * ht
    vyf, vyr = vy + wz * p.a, vy - wz * p.b
    u1 = _unit_force(vxl - rim_l, vyf, rim_l, p)
    u2 = _unit_force(vxr - rim_r, vyf, rim_r, p)
    u3 = _unit_force(vxl - rim_l, vyr, rim_l, p)
    u4 = _unit_force(vxr - rim_r, vyr, rim_r, p)
    units = (u1, u2, u3, u4)

    m = p.m
    ax, ay = -gx, -gy
    for _ in range(LOAD_ITERATIONS):
        n = clip_liftoff(wheel_loads(m, p.a, p.b, 2 * ht, p.h, gz, ax, ay))
        ax = sum(ni * u[0] for ni, u in zip(n, units)) / m
        ay = sum(ni * u[1] for ni, u in zip(n, units)) / m
    raw = wheel_loads(m, p.a, p.b, 2 * ht, p.h, gz, ax, ay)
    n = clip_liftoff(raw)
    fx = [ni * u[0] for ni, u in zip(n, units)]
    fy = [ni * u[1] for ni, u in zip(n, units)]

    # wheel (side) torque balance: J ω̇ = τ − r ΣFx − fr r ΣN σ(ω r)
    load_l = r * (fx[0] + fx[2]) + p.fr * r * (n[0] + n[2]) * smooth_sign(rim_l, p.eps)
    load_r = r * (fx[1] + fx[3]) + p.fr * r * (n[1] + n[3]) * smooth_sign(rim_r, p.eps)
    if mode in ("hold", "speed"):
        tl, tr, cl, cr = load_l, load_r, math.nan, math.nan
        dol = dor = dil = dir_ = 0.0
    else:
        tl, cl, dil = _drive(command[0], il, oml, mode, p)
        tr, cr, dir_ = _drive(command[1], ir, omr, mode, p)
        dol = (tl - load_l) / p.inertia
        dor = (tr - load_r) / p.inertia
    mz = p.a * (fy[0] + fy[1]) - p.b * (fy[2] + fy[3]) - ht * (fx[0] + fx[2]) + ht * (fx[1] + fx[3])
    c, s = math.cos(psi), math.sin(psi)
    xdot = (vx * c - vy * s, vx * s + vy * c, wz,
            sum(fx) / m + gx + wz * vy, sum(fy) / m + gy - wz * vx, mz / p.izz,
            dol, dor, dil, dir_)
    outs = (*n, *fx, *fy, tl, tr, cl, cr, vxl - rim_l, vxr - rim_r, min(raw) / (-m * gz))
    return xdot, outs
