"""The thesis's appendix A MATLAB listing (``diffa1a12``), reproduced exactly as printed.

This is a *reproduction*, kept as a reference model under the name ``thesis-listing``: it
is not a physical model and its departures from the thesis's own text are preserved on
purpose, so that its published figure can be checked. Run with its own settings (8.2 N·m a
side, initial pitch 10°, 5 s, ode45 tolerances: ``rtol = 1e-3``, ``atol = 1e-6``) it travels
about 2.5 m, the thesis's MATLAB incline figure.

State (12, as printed; SAE axes x forward, y right, z down; angles in *degrees* as the
listing's ``sind``/``cosd`` read them)::

    a1..a3 = φ̇, θ̇, ψ̇   a4..a6 = ẋ, ẏ, ż (body)   a7..a9 = X, Y, Z (world)   a10..a12 = φ, θ, ψ

Departures from the text (chapter 3) that this function keeps, line for line:

1. The yaw equation sums wheel *velocities* (``lat_vel``, ``long_vel``) where the text has
   forces (``Fy``, ``Fx``).
2. All four rolling resistances use the front-left load ``Z1``.
3. Angles are degrees inside ``sind``/``cosd`` but the yaw rate ``a3`` is integrated as if
   degrees per second while it is computed from rad/s quantities.
4. ``+0.01`` is added to the load-split denominators "to avoid division by zero".
5. Roll and pitch *accelerations* are set equal to their rates (``a1_dot = a1``), and
   ``ż``'s derivative to ``ż``; with zero initial rates they stay zero.
6. Settings: ``fr = 0.3`` (measured 0.043), ``mu = 0.5``, ``tracmax = 40`` N per wheel,
   ``w = 9.8 m``; traction per wheel is ``trac/2 = τ/(4r)``, half the text's ``τ = 2 r Fx``.
7. The gravity term of ``a4_dot`` has the sign of a downhill run: at pitch +10° (nose up in
   SAE, and the listing's own kinematics climb) the weight pushes the robot *forward*.
8. No speed limit and no drive envelope; ``sign(0) = 0`` at rest.

Why the corrected model (:mod:`skidsteer.models.coulomb`) differs: it uses the measured fr and µ, the
text's traction, forces in the yaw equation, each wheel's own load, radians throughout,
gravity that resists climbing, the drive's torque–speed envelope, and the robot's heading on
the plane for roll and pitch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..physics.terrain.base import require_plane
from ..vehicle import ParameterError, Vehicle
from .base import plane_pose

STATE_NAMES = ("phi_dot", "theta_dot", "psi_dot", "x_dot", "y_dot", "z_dot",
               "X", "Y", "Z", "phi", "theta", "psi")
STATE_UNITS = ("deg/s", "deg/s", "rad/s", "m/s", "m/s", "m/s", "m", "m", "m", "deg", "deg",
               "deg")
OUTPUT_NAMES = ("Z1", "Z2", "Z3", "Z4", "Fx1", "Fx2", "Fx3", "Fx4", "Fy1", "Fy2", "Fy3", "Fy4")


@dataclass(frozen=True)
class ListingConstants:
    """The constants printed in the listing that differ from the measured vehicle."""

    fr: float = 0.3
    mu: float = 0.5
    tracmax: float = 40.0
    g: float = 9.8


class ListingParams(NamedTuple):
    a: float
    b: float
    tr: float
    height: float
    r: float
    m: float
    l: float
    w: float
    izz: float
    fr: float
    mu: float
    tracmax: float


def make_params(vehicle: Vehicle, constants: ListingConstants | None = None) -> ListingParams:
    c = constants or ListingConstants()
    g = vehicle.geometry
    a, b = g.cg_to_front_axle, g.cg_to_rear_axle
    m = vehicle.mass.mass
    return ListingParams(a=a, b=b, tr=g.track, height=g.cg_height, r=g.wheel_radius, m=m,
                         l=a + b, w=m * c.g, izz=vehicle.mass.izz, fr=c.fr, mu=c.mu,
                         tracmax=c.tracmax)


def _sign(v: float) -> float:
    return float(np.sign(v))


def _mdiv(num: float, den: float) -> float:
    """MATLAB's ``num/den``: ±Inf for x/0, NaN for 0/0 (Python would raise)."""
    if den == 0:
        return math.nan if num == 0 else math.copysign(math.inf, num)
    return num / den


def sind(v: float) -> float:
    return math.sin(math.radians(v))


def cosd(v: float) -> float:
    return math.cos(math.radians(v))


def diffa1a12(a1a12, torque_left: float, torque_right: float, p: ListingParams):
    """The listing's ``diffa1a12(t, a1a12)``, with ``trac1 = τ_L/(2r)``, ``trac2 = τ_R/(2r)``.

    Returns ``(da1a12, outputs)``.
    """
    a, b, tr, Height, l, w, m, Izz = p.a, p.b, p.tr, p.height, p.l, p.w, p.m, p.izz
    fr, mu, tracmax = p.fr, p.mu, p.tracmax
    trac1 = torque_left / (2 * p.r)
    trac2 = torque_right / (2 * p.r)
    # a7..a9 (world position) are read by no equation, as printed
    a1, a2, a3, a4, a5, a6 = a1a12[0], a1a12[1], a1a12[2], a1a12[3], a1a12[4], a1a12[5]
    a10, a11, a12 = a1a12[9], a1a12[10], a1a12[11]

    # weight distribution
    gx = -cosd(a12) * sind(a11) * cosd(a10) + sind(a12) * sind(a10)
    gy = sind(a12) * sind(a11) * cosd(a10) + cosd(a12) * sind(a10)
    cc = cosd(a11) * cosd(a10)
    front = b / l - (Height * gx) / ((l * cc) + 0.01)
    rear = a / l + (Height * gx) / ((l * cc) + 0.01)
    left = 1 / 2 + (Height * gy) / ((tr * cc) + 0.01)
    right = 1 / 2 - (Height * gy) / ((tr * cc) + 0.01)
    X1, X2, X3, X4 = (-w * gx * front * left, -w * gx * front * right,
                      -w * gx * rear * left, -w * gx * rear * right)
    Y1, Y2, Y3, Y4 = (-w * gy * front * left, -w * gy * front * right,
                      -w * gy * rear * left, -w * gy * rear * right)
    Z1, Z2, Z3, Z4 = (-w * cc * front * left, -w * cc * front * right,
                      -w * cc * rear * left, -w * cc * rear * right)

    # lateral and longitudinal velocities
    long_vel1 = a4 + ((tr / 2) * a3)
    long_vel2 = a4 - ((tr / 2) * a3)
    long_vel3 = long_vel1
    long_vel4 = long_vel2
    lat_vel1 = a5 + (a * a3)
    lat_vel2 = lat_vel1
    lat_vel3 = a5 - (b * a3)
    lat_vel4 = lat_vel3

    # rolling resistance (all four on Z1, as printed)
    Rx1 = fr * abs(Z1) * _sign(long_vel1)
    Rx2 = fr * abs(Z1) * _sign(long_vel2)
    Rx3 = fr * abs(Z1) * _sign(long_vel3)
    Rx4 = fr * abs(Z1) * _sign(long_vel4)
    Rx = Rx1 + Rx2 + Rx3 + Rx4

    # total static ground plane force at each wheel
    Ft = (math.sqrt(X1**2 + Y1**2), math.sqrt(X2**2 + Y2**2), math.sqrt(X3**2 + Y3**2),
          math.sqrt(X4**2 + Y4**2))
    Z = (Z1, Z2, Z3, Z4)
    X = (X1, X2, X3, X4)
    Y = (Y1, Y2, Y3, Y4)
    lat = (lat_vel1, lat_vel2, lat_vel3, lat_vel4)
    lon = (long_vel1, long_vel2, long_vel3, long_vel4)
    trac = (trac1, trac2, trac1, trac2)
    Fx = [0.0] * 4
    Fy = [0.0] * 4
    if abs(a3) != 0:  # vehicle is rotating - forces oppose local wheel velocity
        for i in range(4):
            if Ft[i] != 0:  # vehicle is not on a flat ground plane
                speed = math.sqrt(lat[i] ** 2 + lon[i] ** 2)
                Fy[i] = _mdiv(-mu * abs(Z[i]) * lat[i], speed)
                Fx[i] = _mdiv(_sign(trac[i]) * mu * abs(Z[i]) * abs(lon[i]), speed)
            else:
                Fx[i] = 0.0
                Fy[i] = 0.0
    else:  # vehicle is moving in a straight line
        for i in range(4):
            if Ft[i] < (mu * abs(Z[i])):  # friction force is greater, the vehicle will not slide
                Fy[i] = Y[i]
                Fx[i] = min(tracmax, trac[i] / 2)
            else:  # the vehicle slides down the slope when placed on it
                Fy[i] = (mu * abs(Z[i]) * Y[i]) / Ft[i]
                Fx[i] = (mu * abs(Z[i]) * X[i]) / Ft[i]
    Fy_sum = sum(Fy)
    Fx_sum = sum(Fx)

    a1_dot = a1
    a2_dot = a2
    a3_dot = ((a * (lat_vel1 + lat_vel2)) - (b * (lat_vel3 + lat_vel4))
              + (tr / 2 * (long_vel1 + long_vel3 - Rx1 - Rx3))
              - (tr / 2 * (long_vel2 + long_vel4 - Rx2 - Rx4))) / Izz
    a4_dot = ((Fx_sum - Rx - (w * (sind(a12) * sind(a10) - cosd(a12) * sind(a11) * cosd(a10))))
              / m) + (a5 * a3)
    a5_dot = ((Fy_sum + w * (sind(a12) * sind(a11) * cosd(a10) + sind(a10) * cosd(a12))) / m
              - (a4 * a3))
    a6_dot = a6
    a7_dot = (a4 * (cosd(a12) * cosd(a11))) + (a5 * (-sind(a12) * cosd(a11)))
    a8_dot = ((a4 * (cosd(a12) * sind(a11) * sind(a10) + cosd(a10) * sind(a12)))
              + (a5 * (-sind(a12) * sind(a11) * sind(a10) + cosd(a12) * cosd(a10))))
    a9_dot = ((a4 * (-cosd(a12) * sind(a11) * cosd(a10) + sind(a12) * sind(a10)))
              + (a5 * (sind(a12) * sind(a11) * cosd(a10) + cosd(a12) * sind(a10))))
    a10_dot = a1
    a11_dot = a2
    a12_dot = a3
    da = (a1_dot, a2_dot, a3_dot, a4_dot, a5_dot, a6_dot, a7_dot, a8_dot, a9_dot, a10_dot,
          a11_dot, a12_dot)
    return da, (Z1, Z2, Z3, Z4, Fx[0], Fx[1], Fx[2], Fx[3], Fy[0], Fy[1], Fy[2], Fy[3])


# ---- the model interface (skidsteer.models.base.Model) ----------------------------------------

name = "thesis-listing"
state_names = STATE_NAMES
state_units = STATE_UNITS
output_names = OUTPUT_NAMES
modes = ("torque",)
method = "ode45"
"""GNU Octave's ode45 rules (:mod:`skidsteer.integrate`), as the listing ran: its ``sign`` of
a wheel speed crossing zero chatters on the flat runs, which Octave's step control (cuts of at
most 0.8 a rejection, no minimum step) steps through in about 8 million evaluations where
scipy's RK45 control drives the step to 10 ulp and stalls."""
tolerances = (1e-3, 1e-6)
"""ode45's own tolerances, as the thesis ran it."""
max_evaluations = 20_000_000
"""Default evaluation cap of a listing run (Octave's ode45 has none; the flat runs need about
8 million): the listing runs the way :mod:`skidsteer.workflows.validate` runs it."""


def params(vehicle: Vehicle, terrain, options=None) -> ListingParams:
    require_plane(terrain, name)
    if options is not None:
        raise ParameterError("options: the thesis-listing model takes no options")
    return make_params(vehicle)


def check_mode(vehicle: Vehicle, mode: str) -> None:
    """The listing takes side torques only (checked against :data:`modes`)."""


def method_for(mode: str, vehicle, inputs=None) -> str:
    """The default method on either backend, whatever the input mode and vehicle."""
    return method


def initial_state(initial, terrain, vehicle) -> np.ndarray:
    """Initial attitude and position from the plane, converted to the listing's SAE axes."""
    pose = plane_pose(terrain, np.array([[initial.x, initial.y]]), np.array([initial.heading]),
                      vehicle.geometry.cg_height)[0]
    x = np.zeros(12)
    x[2], x[3], x[4] = -initial.yaw_rate, initial.vx, -initial.vy
    x[6:9] = pose[0], -pose[1], -pose[2]
    x[9:12] = np.degrees([pose[3], -pose[4], -pose[5]])
    return x


def rhs(y, cmd_left, cmd_right, mode, p):
    return diffa1a12(y, cmd_left, cmd_right, p)


def liftoff(outputs) -> float:
    return 1.0  # the listing has no lift-off test


def geometry(states: np.ndarray, terrain, vehicle) -> tuple:
    """Plane x–y, in-plane heading, REP-103 world pose and body velocity from SAE states."""
    pos = np.column_stack([states[:, 6], -states[:, 7], -states[:, 8]])
    rpy = np.radians(np.column_stack([states[:, 9], -states[:, 10], -states[:, 11]]))
    pose = np.column_stack([pos, rpy])
    r_wp = terrain.rotation()
    xy = (pos @ r_wp)[:, :2]
    yaw, pitch = rpy[:, 2], rpy[:, 1]  # in-plane heading: body x in plane axes
    bx = np.column_stack([np.cos(yaw) * np.cos(pitch), np.sin(yaw) * np.cos(pitch),
                          -np.sin(pitch)]) @ r_wp
    velocity = np.column_stack([states[:, 3], -states[:, 4], -states[:, 2]])  # SAE -> REP-103
    return xy, np.arctan2(bx[:, 1], bx[:, 0]), pose, velocity
