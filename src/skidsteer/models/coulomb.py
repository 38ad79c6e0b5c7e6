"""``coulomb``: the thesis's chapter-3 model with one Coulomb friction circle per contact.

The thesis's assumptions (3, SPEC.md): a planar rigid body on the (inclined) plane, the robot's
torque controller driving each side's chained wheels (1.5.1), Coulomb friction with the measured
µ and rolling resistance fr (2.3), and the thesis's load split (3.1.1) with load transfer.
Corrected where the thesis's equations break Coulomb's law: traction, lateral force and rolling
resistance of a contact share ONE friction circle ``|Fᵢ| ≤ µ Nᵢ`` (the thesis capped traction
and lateral force separately and added rolling resistance on top, so a contact could pass
1.24 µN and the robot could be held beyond the friction angle), and static friction is exact
(:mod:`skidsteer.physics.contact`, Karnopp stick generalised to the contacts).

The wheels are massless (the thesis has no wheel inertia): each side's rim speed ``u`` is
algebraic, the speed at which the drive torque balances the tyre forces,
``τ(u)/r = Σ_side Fxᵢ(u) + fr N_side σ(u)``. The thesis's "no longitudinal slip" is the
stuck case of this balance: a side whose torque is within the friction circle rolls without
slip (``u = vx ∓ wz t/2``); beyond it the wheels spin (``u`` grows until the drive's envelope
brings the torque down to what the contact can pass). The drive is the thesis's torque
controller envelope (:func:`skidsteer.physics.drive.envelope_clip`, τ_max and v₀ of ``[drive]``),
or its PI wheel-speed loop (gains from ``[motor]``) through the same envelope.

State (REP-103, plane frame of :mod:`skidsteer.physics.terrain`)::

    x, y [m]  yaw [rad]  vx, vy [m/s]  wz [rad/s]  int_left, int_right [m] (PI integrals)

Equations: :func:`skidsteer.physics.contact.dynamics` with ``j = 0``, law friction circle, µx = µy = µ.
"""

from __future__ import annotations

import math

import numpy as np

from ..physics import contact
from ..physics.contact import ContactParams, dynamics
from ..physics.terrain.base import require_plane
from ..vehicle import STANDARD_GRAVITY, ParameterError, Vehicle
from .base import contact_liftoff, planar_geometry
from .options import ModelOptions

name = "coulomb"
state_names = ("x", "y", "yaw", "vx", "vy", "wz", "int_left", "int_right")
state_units = ("m", "m", "rad", "m/s", "m/s", "rad/s", "m", "m")
output_names = contact.OUTPUT_NAMES
modes = ("torque", "hold", "speed", "pid")
method = "RK45"
tolerances = (1e-6, 1e-9)
DEFAULT_SLIP_VELOCITY = 0.01
"""ε for this model, m/s: slow next to the runs (≈1 m/s); a sliding contact's smoothing time
constant ``ε/(1.5 µ g)`` ≈ 1.4 ms."""


def params(vehicle: Vehicle, terrain, options: ModelOptions | None = None) -> ContactParams:
    """Flat parameters: massless wheels, isotropic circle, the thesis's envelope."""
    require_plane(terrain, name)
    o = options or ModelOptions()
    g, mo = vehicle.geometry, vehicle.motor
    mu = vehicle.tyre.friction_coefficient
    nan = math.nan
    return ContactParams(
        m=vehicle.mass.mass, izz=vehicle.mass.izz, a=g.cg_to_front_axle, b=g.cg_to_rear_axle,
        half_track=g.track / 2, h=g.cg_height, r=g.wheel_radius, mu=mu, mu_y=mu,
        fr=vehicle.tyre.rolling_resistance, law=contact.LAW_CIRCLE, shear_modulus=nan,
        patch_length=nan,
        eps=DEFAULT_SLIP_VELOCITY if o.slip_velocity is None else float(o.slip_velocity),
        g=STANDARD_GRAVITY, sin_slope=math.sin(terrain.slope),
        cos_slope=math.cos(terrain.slope), uphill=terrain.uphill, j=0.0,
        k_stick=1.0 / o.stick_time_constant, drive=contact.DRIVE_ENVELOPE,
        tau_max=vehicle.drive.max_side_torque, v0=vehicle.drive.no_load_speed,
        battery_voltage=nan, torque_constant=nan, winding_resistance=nan, gear_ratio=nan,
        current_limit=nan, motors_per_side=nan,
        gear_efficiency=nan, friction_torque=nan,
        speed_kp=mo.speed_kp if mo is not None else nan,
        speed_ki=mo.speed_ki if mo is not None else nan, n_iter=int(o.load_iterations))


def check_mode(vehicle: Vehicle, mode: str) -> None:
    """PI speed control needs the gains of the vehicle's ``[motor]`` table."""
    if mode == "pid" and vehicle.motor is None:
        raise ParameterError(f"vehicle {vehicle.name!r}: has no [motor] table, whose speed_kp "
                             "and speed_ki the PI speed inputs need")


def method_for(mode: str, vehicle, inputs=None) -> str:
    """The default scipy method for input ``mode``: LSODA (compiled: the Rosenbrock
    ROS34PW2) where the wheels are driven (torque, PI drive, prescribed speeds), RK45 where
    the rims are held.

    Driven, a Karnopp stick at a rim or a contact has fast modes inside its fades (a rim
    inside ``_rolling_range``'s 1e-3 ε fade: a Jacobian eigenvalue of −2.3e4 /s), which set
    RK45's step by stability, not accuracy: of 1,000 random runs per mode
    (``benchmarks/bench_stalls.py``, 2026-12-24) RK45 stalled one creep nearly stuck on a
    26° slope at 100,000 evaluations (torque; the stiff method: 643) and needed up to
    91,010 under the PI drive (the stiff method: 25,481), 23,162 under prescribed speeds
    (4,071). Held rims stick exactly and cheaply under RK45 (at most 938 evaluations against
    1,570)."""
    return method if mode == "hold" else "LSODA"


def initial_state(initial, terrain, vehicle) -> np.ndarray:
    return np.array([initial.x, initial.y, initial.heading, initial.vx, initial.vy,
                     initial.yaw_rate, 0.0, 0.0])


def rhs(y, cmd_left, cmd_right, mode, p):
    """``(ẏ, outputs)``: kinematics on the plane plus :func:`skidsteer.physics.contact.dynamics`."""
    psi, vx, vy, wz = y[2], y[3], y[4], y[5]
    acc, out = dynamics(psi, vx, vy, wz, 0.0, 0.0, y[6], y[7], 0.0, 0.0, cmd_left, cmd_right,
                        mode, p)
    c, s = math.cos(psi), math.sin(psi)
    return (vx * c - vy * s, vx * s + vy * c, wz, acc[0], acc[1], acc[2], acc[5], acc[6]), out


liftoff = contact_liftoff
geometry = planar_geometry
