"""``slip``: wheel spin as state, traction from slip, the DC motor and the PI speed loop.

Beyond the thesis's chapter 3 (its chapter-5 future work): each side's two chained wheels spin
at ``ω`` with the side's rotating inertia ``J`` (``[motor] side_inertia``: wheels, chain,
gears and rotors reflected through G²), so longitudinal slip exists and every tyre force comes
from the contact's slip through the friction law of the vehicle's ``[contact]`` table
(:mod:`skidsteer.physics.friction`: friction circle, anisotropic Coulomb, Wong–Chiang shear
displacement); one friction limit per contact, exact stick (:mod:`skidsteer.physics.contact`). The
drive is the DC motor model (:func:`skidsteer.physics.drive.motor_side_torque`) under torque commands,
the PI wheel-speed controller (the robot's normal mode), or prescribed wheel speeds (how the
thesis drove ADAMS); wheels can be held.

State (REP-103, plane frame of :mod:`skidsteer.physics.terrain`)::

    x, y [m]  yaw [rad]  vx, vy [m/s]  wz [rad/s]  omega_left, omega_right [rad/s]
    int_left, int_right [m]   (integrals of the PI controller's rim-speed errors)
    dig_left, dig_right [1]   (each side's dig-in, :func:`skidsteer.physics.contact.dig_rate`; they
                               stay 0 unless ``[contact] dig_length`` is set)

Equations: :func:`skidsteer.physics.contact.dynamics` with ``j = J/r²``, rim speed ``u = ω r``.
With held or prescribed wheels, ``ω`` follows the command and ``tau_left``/``tau_right``
report the torque the wheels need.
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

name = "slip"
state_names = ("x", "y", "yaw", "vx", "vy", "wz", "omega_left", "omega_right", "int_left",
               "int_right", "dig_left", "dig_right")
state_units = ("m", "m", "rad", "m/s", "m/s", "rad/s", "rad/s", "rad/s", "m", "m", "1", "1")
output_names = contact.OUTPUT_NAMES
modes = ("torque", "hold", "speed", "pid")
method = "LSODA"
tolerances = (1e-6, 1e-9)


def params(vehicle: Vehicle, terrain, options: ModelOptions | None = None) -> ContactParams:
    """Flat parameters from the vehicle (which needs ``[contact]`` and ``[motor]``)."""
    require_plane(terrain, name)
    from ..vehicle import table_needs

    missing = [t for t in ("contact", "motor") if getattr(vehicle, t) is None]
    if missing:
        raise ParameterError(
            f"vehicle {vehicle.name!r}: the slip model needs the table"
            f"{'s' * (len(missing) > 1)} " + "; ".join(
                f"[{t}] ({table_needs(t).split('; ')[0]})" for t in missing)
            + "; `skidsteer vehicle template --like pioneer3at` writes them with comments")
    o = options or ModelOptions()
    g, c, mo = vehicle.geometry, vehicle.contact, vehicle.motor
    r = g.wheel_radius
    return ContactParams(
        m=vehicle.mass.mass, izz=vehicle.mass.izz, a=g.cg_to_front_axle, b=g.cg_to_rear_axle,
        half_track=g.track / 2, h=g.cg_height, r=r, mu=vehicle.tyre.friction_coefficient,
        # the friction circle is isotropic: its stick capacities take µ, not the lateral µ
        mu_y=(vehicle.tyre.friction_coefficient if c.law == "friction-circle"
              else c.lateral_friction_coefficient), fr=vehicle.tyre.rolling_resistance,
        law=contact.LAW_CODES[c.law], shear_modulus=c.shear_modulus,
        patch_length=c.patch_length,
        eps=c.slip_velocity if o.slip_velocity is None else float(o.slip_velocity),
        g=STANDARD_GRAVITY, sin_slope=math.sin(terrain.slope),
        cos_slope=math.cos(terrain.slope), uphill=terrain.uphill, j=mo.side_inertia / r ** 2,
        k_stick=1.0 / o.stick_time_constant, drive=contact.DRIVE_MOTOR,
        tau_max=vehicle.drive.max_side_torque, v0=vehicle.drive.no_load_speed,
        battery_voltage=mo.battery_voltage, torque_constant=mo.torque_constant,
        winding_resistance=mo.winding_resistance, gear_ratio=mo.gear_ratio,
        current_limit=mo.current_limit, motors_per_side=float(mo.motors_per_side),
        gear_efficiency=mo.gear_efficiency, friction_torque=mo.friction_torque,
        speed_kp=mo.speed_kp, speed_ki=mo.speed_ki, n_iter=int(o.load_iterations),
        tread_lag=c.tread_lag, dig_length=c.dig_length)


def check_mode(vehicle: Vehicle, mode: str) -> None:
    """Every mode runs on a vehicle with ``[contact]`` and ``[motor]`` (checked by params)."""


def method_for(mode: str, vehicle, inputs=None) -> str:
    """The default scipy method for input ``mode``: LSODA where the contacts run on the
    smoothed law, whose slip inside the band ``ε`` is stiff: where the wheels spin freely
    (torque and PI drive), on a vehicle whose treads lag the rims (``[contact]
    tread_lag``: lagged treads are never exactly equal, so near straight driving the contacts
    creep inside the band) or dig in (``dig_length``; neither has an exact stick), and under
    prescribed rim speeds that differ between the sides in some segment of ``inputs``
    (no state sticks every contact there: a slow turn creeps inside the band, its time
    constant ``ε/(µ g)``, and RK45's stability bound sets its step: a spin in place at
    ±2 mm/s took 138,854 evaluations over 3 s against ROS34PW2's 476,
    ``tests/test_stalls.py``). RK45 where the rims are held or prescribed equal without
    them, whose exact stick switches (:mod:`skidsteer.physics.contact`) LSODA's Jacobian reuse does
    not survive."""
    c = vehicle.contact
    smoothed = c is not None and (c.tread_lag > 0 or c.dig_length > 0)
    turning = (mode == "speed" and inputs is not None
               and any(lf != rt for lf, rt in zip(inputs.left, inputs.right)))
    return "LSODA" if mode in ("torque", "pid") or smoothed or turning else "RK45"


def initial_state(initial, terrain, vehicle) -> np.ndarray:
    """Wheels start at the given rim speeds, else rolling without slip at the initial
    velocity; the dig-in at ``initial.dig_left``/``dig_right`` (0: fresh ground)."""
    ht, r = vehicle.geometry.track / 2, vehicle.geometry.wheel_radius
    ul = initial.vx - initial.yaw_rate * ht if initial.rim_left is None else initial.rim_left
    ur = initial.vx + initial.yaw_rate * ht if initial.rim_right is None else initial.rim_right
    return np.array([initial.x, initial.y, initial.heading, initial.vx, initial.vy,
                     initial.yaw_rate, ul / r, ur / r, 0.0, 0.0, initial.dig_left,
                     initial.dig_right])


def rhs(y, cmd_left, cmd_right, mode, p):
    """``(ẏ, outputs)``: kinematics on the plane plus :func:`skidsteer.physics.contact.dynamics`."""
    psi, vx, vy, wz, r = y[2], y[3], y[4], y[5], p.r
    acc, out = dynamics(psi, vx, vy, wz, y[6] * r, y[7] * r, y[8], y[9], y[10], y[11],
                        cmd_left, cmd_right, mode, p)
    c, s = math.cos(psi), math.sin(psi)
    return (vx * c - vy * s, vx * s + vy * c, wz, acc[0], acc[1], acc[2], acc[3] / r,
            acc[4] / r, acc[5], acc[6], acc[7], acc[8]), out


liftoff = contact_liftoff
geometry = planar_geometry
