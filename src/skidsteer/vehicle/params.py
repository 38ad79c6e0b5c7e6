"""The vehicle's parameters: frozen, typed, nested dataclasses, and their validation.

Every quantity is SI. Body frame follows ROS REP-103: x forward, y left, z up, origin at the
centre of gravity (CG). Wheels are numbered as in the thesis (section 3.1): 1 front-left,
2 front-right, 3 rear-left, 4 rear-right.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any


class ParameterError(ValueError):
    """A parameter is missing, unknown or outside its allowed range.

    The message always names the field (dotted path), the value and the rule.
    """

@dataclass(frozen=True)
class Geometry:
    """Wheel positions and body size, metres.

    Attributes
    ----------
    cg_to_front_axle : float
        ``a``: distance along body x from the CG forward to the front axle, m (thesis 2.1.1).
    cg_to_rear_axle : float
        ``b``: distance along body x from the CG back to the rear axle, m. ``a + b`` is the
        wheelbase. Both positive means the CG lies between the axles.
    track : float
        ``t``: lateral distance between left and right wheel centres, m.
    cg_height : float
        ``h``: height of the CG above the ground plane, m (thesis 2.1, tilt test).
    wheel_radius : float
        ``r``: tyre radius, m.
    wheel_width : float
        Tyre width, m (drawing and the multibody backend only).
    body_length, body_width, body_height : float
        Outer size of the chassis box, m (drawing only).
    """

    cg_to_front_axle: float
    cg_to_rear_axle: float
    track: float
    cg_height: float
    wheel_radius: float
    wheel_width: float
    body_length: float
    body_width: float
    body_height: float

    @property
    def wheelbase(self) -> float:
        """``L = a + b``, m."""
        return self.cg_to_front_axle + self.cg_to_rear_axle

@dataclass(frozen=True)
class MassProperties:
    """Mass and principal moments of inertia about the CG in body axes.

    Attributes
    ----------
    mass : float
        Total mass, kg.
    ixx, iyy, izz : float
        Moments of inertia about body x (roll), y (pitch), z (yaw) through the CG, kg·m².
        The planar model uses ``izz`` only; the others are kept for the multibody backend.
    """

    mass: float
    ixx: float
    iyy: float
    izz: float

@dataclass(frozen=True)
class TyreGround:
    """Tyre–ground contact coefficients (dimensionless).

    Attributes
    ----------
    friction_coefficient : float
        ``µ``: Coulomb friction coefficient, sliding force / normal force (thesis 2.3).
    rolling_resistance : float
        ``fr``: rolling resistance force / normal force (thesis 2.3).
    """

    friction_coefficient: float
    rolling_resistance: float

@dataclass(frozen=True)
class Drive:
    """Limits of the torque controller, per side (two chained wheels).

    The delivered side torque is the commanded one clipped to a DC motor's envelope at full
    battery voltage: ``|τ| ≤ max_side_torque`` (current limit) and, in the direction of motion,
    ``τ ≤ max_side_torque (1 − v/no_load_speed)`` (back-EMF), see :mod:`skidsteer.physics.drive`.

    Attributes
    ----------
    max_side_torque : float
        Largest torque one side delivers, N·m (thesis 1.5.1: about 10 N·m). ``inf`` disables.
    no_load_speed : float
        Wheel rim speed at which the motor's torque falls to zero, m/s (thesis 1.5.1: the
        robot saturates near 1 m/s). ``inf`` disables the speed limit.
    """

    max_side_torque: float
    no_load_speed: float

CONTACT_LAWS = ("friction-circle", "anisotropic", "shear-displacement")

@dataclass(frozen=True)
class Contact:
    """Tyre–ground law of the wheel-slip model (:mod:`skidsteer.models.slip`); optional table.

    The longitudinal coefficient is :attr:`TyreGround.friction_coefficient` (measured).

    Attributes
    ----------
    law : str
        One of :data:`CONTACT_LAWS` (equations in :mod:`skidsteer.physics.friction`).
    lateral_friction_coefficient : float
        ``µ_y``: sideways coefficient of the anisotropic and shear-displacement laws (the
        friction-circle law uses ``µ`` both ways).
    shear_modulus : float
        ``K``, m: shear deformation modulus of the shear-displacement law (Wong & Chiang 2001).
    patch_length : float
        ``l``, m: contact patch length over which shear displacement accumulates.
    slip_velocity : float
        ``ε``, m/s: slip speed below which the Coulomb sign is smoothed (numerical).
    tread_lag : float
        ``τ``, s, ≥ 0: time constant with which the tread on the ground follows a prescribed
        rim speed (:func:`skidsteer.physics.contact.tread_relaxation`); 0, the default, is at once.
    dig_length : float
        ``L``, m, ≥ 0: slip travel over which a side digs in on soft ground
        (:func:`skidsteer.physics.contact.dig_rate`); 0, the default, is no dig-in.
    """

    law: str
    lateral_friction_coefficient: float
    shear_modulus: float
    patch_length: float
    slip_velocity: float
    tread_lag: float = 0.0
    dig_length: float = 0.0

@dataclass(frozen=True)
class Motor:
    """DC drive of the wheel-slip model (:mod:`skidsteer.physics.drive`); optional table.

    Attributes
    ----------
    battery_voltage : float
        ``V``, volts: the largest voltage the controller applies to a motor (the battery's
        12 V, thesis 1.5.1, less the driver's drop and duty-cycle limit; calibrated as an
        effective value, :mod:`skidsteer.workflows.calibrate`).
    torque_constant : float
        ``Kt``, N·m/A, equal to the back-EMF constant in V·s/rad (thesis 1.5.1: 0.023).
    winding_resistance : float
        ``R``, ohm, of one motor.
    gear_ratio : float
        ``G``, motor turns per wheel turn (thesis 1.5: 38.3).
    gear_efficiency : float
        ``η``, 0 < η ≤ 1: fraction of the power the gears and chain pass on, in whichever
        direction it flows (:func:`skidsteer.physics.drive.motor_side_torque`); 1 is lossless.
    friction_torque : float
        ``τ_f``, N·m, ≥ 0: Coulomb friction torque at each motor shaft (brushes, bearings),
        reflected to the wheel as ``n G τ_f``; 0 is none.
    current_limit : float
        ``i_max``, A, per motor (the controller's current clamp; ``inf`` allowed).
    motors_per_side : int
        ``n`` (thesis 1.5: 2, chained to both wheels of a side).
    side_inertia : float
        ``J``, kg·m²: rotating inertia of one side (two wheels, chain, gears and the motor
        rotors reflected through ``G²``) about the wheel axle.
    speed_kp, speed_ki : float
        Gains of the wheel-speed PI controller: N·m per m/s of rim-speed error, and N·m per m
        of its integral.
    """

    battery_voltage: float
    torque_constant: float
    winding_resistance: float
    gear_ratio: float
    gear_efficiency: float
    friction_torque: float
    current_limit: float
    motors_per_side: int
    side_inertia: float
    speed_kp: float
    speed_ki: float

@dataclass(frozen=True)
class Suspension:
    """Per-wheel suspension of the 3D model (:mod:`skidsteer.models.body3d`); optional table
    (without it the wheels are fixed to the chassis and only the tyre is compliant).

    Each wheel moves along its contact normal against a linear spring and a linear damper in
    series with the tyre, from full droop (no preload) over ``travel``; beyond it the wheel
    rests on its bump stop and the tyre alone is compliant.

    Attributes
    ----------
    stiffness : float
        ``k_s``, N/m, of one wheel's spring.
    damping : float
        ``c_s``, N·s/m, of one wheel's damper.
    travel : float
        ``L_s``, m, from full droop to the bump stop.
    """

    stiffness: float
    damping: float
    travel: float

@dataclass(frozen=True)
class Vehicle:
    """A skid-steered, four-wheeled vehicle. All fields SI.

    ``contact`` and ``motor`` are needed by the wheel-slip model only; the thesis's model
    (``coulomb``) and the listing do without them.
    """

    name: str
    geometry: Geometry
    mass: MassProperties
    tyre: TyreGround
    drive: Drive
    contact: Contact | None = None
    motor: Motor | None = None
    suspension: Suspension | None = None

    def __post_init__(self) -> None:
        validate(self)

    @property
    def weight(self) -> float:
        """``m g``, N, with standard gravity."""
        return self.mass.mass * STANDARD_GRAVITY

    def wheel_positions(self) -> tuple[tuple[float, float], ...]:
        """Contact points (x, y) in body axes, m, wheels 1..4 (FL, FR, RL, RR)."""
        g = self.geometry
        a, b, half = g.cg_to_front_axle, g.cg_to_rear_axle, g.track / 2
        return ((a, half), (a, -half), (-b, half), (-b, -half))

    def with_changes(self, **changes: Any) -> Vehicle:
        """Copy with dotted-path changes, e.g. ``with_changes(**{"tyre.rolling_resistance": 0})``."""
        from .keys import _GROUPS, from_dict, to_dict  # the file's keys build on these classes

        data = to_dict(self)
        for key, value in changes.items():
            node = data
            *parents, leaf = key.split(".")
            for p in parents:
                if p not in node or not isinstance(node[p], dict):
                    raise ParameterError(f"{key}: no such parameter group {p!r}")
                node = node[p]
            known = ({f.name for f in fields(_GROUPS[parents[0]])}
                     if len(parents) == 1 and parents[0] in _GROUPS else set())
            if leaf not in node and leaf not in known:
                raise ParameterError(f"{key}: no such parameter")
            node[leaf] = value
        return from_dict(data)

_UNSET = ("shear_modulus", "patch_length")
"""Contact fields that stay unset (NaN, not written) unless the shear-displacement law needs
them."""

STANDARD_GRAVITY = 9.80665  # m/s², ISO 80000-3

_RULES: dict[str, dict[str, str]] = {
    "geometry": {n: "length" for n in (
        "cg_to_front_axle", "cg_to_rear_axle", "track", "cg_height", "wheel_radius",
        "wheel_width", "body_length", "body_width", "body_height")},
    "mass": {n: "positive" for n in ("mass", "ixx", "iyy", "izz")},
    "tyre": {"friction_coefficient": "positive", "rolling_resistance": "non-negative"},
    "drive": {"max_side_torque": "positive or inf", "no_load_speed": "positive or inf"},
    "contact": {"law": "law", "lateral_friction_coefficient": "positive",
                "shear_modulus": "positive", "patch_length": "positive",
                "slip_velocity": "positive", "tread_lag": "non-negative",
                "dig_length": "non-negative"},
    "motor": {"battery_voltage": "positive", "torque_constant": "positive",
              "winding_resistance": "positive", "gear_ratio": "positive",
              "gear_efficiency": "fraction", "friction_torque": "non-negative",
              "current_limit": "positive or inf", "motors_per_side": "count",
              "side_inertia": "positive", "speed_kp": "non-negative",
              "speed_ki": "non-negative"},
    "suspension": {"stiffness": "positive", "damping": "non-negative", "travel": "length"},
}
"""Rule of every field, by group."""

MAX_LENGTH = 100.0
"""Largest geometry dimension accepted, m: a sanity bound (the thesis's robot is 0.5 m long),
so that a file in the wrong unit or a value like 1e30 is refused rather than simulated."""

MAX_TORQUE_WEIGHTS = 100.0
"""Largest ``drive.max_side_torque`` accepted, in units of ``m g r`` (the robot's whole weight
at the rim): a side passes at most ``µ N_side r ≤ µ m g r`` to the ground, and no tyre on any
ground has µ near 100 (rubber on dry concrete about 1; Wong, "Theory of Ground Vehicles",
4th ed., 2008, table 1.4), so a larger stall torque is a unit slip (e.g. N·mm as N·m), refused
rather than simulated. ``inf`` (no limit) stays allowed."""

MAX_VOLTAGE = 1000.0
"""Largest ``motor.battery_voltage`` accepted, V: small robots' DC drives run on 12–48 V
batteries (the Pioneer 3-AT's 12 V); a thousand volts is past any of them (a unit slip: mV
as V), refused rather than simulated."""

_WHY_POSITIVE = {
    "geometry.cg_to_rear_axle":
        " (the CG must lie between the axles; negative is behind the rear axle)",
    "geometry.cg_to_front_axle":
        " (the CG must lie between the axles; negative is ahead of the front axle)",
    "tyre.friction_coefficient": " (with µ = 0 the tyres transmit no force: no traction)",
    "contact.lateral_friction_coefficient":
        " (with µ_y = 0 nothing resists sideways sliding and the anisotropic law is singular)",
    "contact.slip_velocity":
        " (ε is the width of the band that smooths Coulomb's sign; it cannot be empty)",
}
"""Why a field must be positive, where the bare rule does not say it."""

def _check(where: str, v: Any, rule: str) -> None:
    if rule == "law":
        if v not in CONTACT_LAWS:
            raise ParameterError(f"{where} = {v!r}: must be one of {list(CONTACT_LAWS)}")
        return
    if rule == "count":
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ParameterError(f"{where} = {v!r}: must be a whole number >= 1")
        return
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ParameterError(f"{where} = {v!r}: must be a number")
    if math.isnan(v):
        raise ParameterError(f"{where} = nan: must be a finite number")
    if math.isinf(v) and rule != "positive or inf":
        raise ParameterError(f"{where} = {v}: must be finite")
    if (rule.startswith("positive") or rule == "length") and not v > 0:
        raise ParameterError(f"{where} = {v}: must be positive{_WHY_POSITIVE.get(where, '')}")
    if rule == "non-negative" and v < 0:
        raise ParameterError(f"{where} = {v}: must be non-negative")
    if rule == "length" and v > MAX_LENGTH:
        raise ParameterError(f"{where} = {v:g} m: must be at most {MAX_LENGTH:g} m (a wheeled "
                             "robot's dimension; a larger one is a unit slip, e.g. mm as m)")
    if rule == "fraction" and not 0 < v <= 1:
        raise ParameterError(f"{where} = {v}: must be in (0, 1] (1 is lossless)")

def check_seed(seed: Any, where: str = "seed") -> int | None:
    """A random seed: ``None`` (fresh entropy) or a whole number >= 0, as
    ``numpy.random.default_rng`` takes; anything else (a bool, a fraction, text, a negative
    number) is a :class:`ParameterError`."""
    if seed is None:
        return None
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ParameterError(f"{where} = {seed!r}: must be a whole number >= 0")
    return seed

def validate(vehicle: Vehicle) -> None:
    """Check every field; raise :class:`ParameterError` naming the field, value and rule."""
    if not isinstance(vehicle.name, str) or not vehicle.name:
        raise ParameterError(f"name = {vehicle.name!r}: must be a non-empty string")
    for group, rules in _RULES.items():
        obj = getattr(vehicle, group)
        if obj is None:
            continue
        for n, rule in rules.items():
            v = getattr(obj, n)
            if group == "contact" and n in _UNSET and isinstance(v, float) and math.isnan(v):
                if obj.law == "shear-displacement":
                    from .keys import _describe  # the key's meaning, from the file's keys

                    raise ParameterError(f"contact.{n}: missing ({_describe(group, n)}); the "
                                         "shear-displacement law needs it")
                continue
            _check(f"{group}.{n}", v, rule)
    d = vehicle.drive
    cap = MAX_TORQUE_WEIGHTS * vehicle.mass.mass * STANDARD_GRAVITY * vehicle.geometry.wheel_radius
    if math.isfinite(d.max_side_torque) and d.max_side_torque > cap:
        raise ParameterError(
            f"drive.max_side_torque = {d.max_side_torque:g} N·m: must be at most {cap:.4g} N·m "
            f"({MAX_TORQUE_WEIGHTS:g} m g r: no tyre passes more than µ m g r with µ near "
            f"{MAX_TORQUE_WEIGHTS:g}; a larger value is a unit slip), or inf for no limit")
    mo = vehicle.motor
    if mo is not None and mo.battery_voltage > MAX_VOLTAGE:
        raise ParameterError(f"motor.battery_voltage = {mo.battery_voltage:g} V: must be at most "
                             f"{MAX_VOLTAGE:g} V (a small robot's battery; a larger value is a "
                             "unit slip)")
    if math.isinf(d.max_side_torque) and not math.isinf(d.no_load_speed):
        raise ParameterError(
            f"drive.max_side_torque = inf: the speed limit no_load_speed = {d.no_load_speed} "
            "m/s needs a finite torque (the envelope's stall torque); set both to inf to "
            "disable the drive limits")
