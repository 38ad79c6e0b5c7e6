"""Vehicle parameters: frozen, typed, nested dataclasses; TOML load/save; validation.

Every quantity is SI. Body frame follows ROS REP-103: x forward, y left, z up, origin at the
centre of gravity (CG). Wheels are numbered as in the thesis (section 3.1): 1 front-left,
2 front-right, 3 rear-left, 4 rear-right.

The Pioneer 3-AT preset holds the values the thesis measured in chapter 2 (see
``shared/SPEC.md``); :func:`pioneer3at` returns it and ``data/pioneer3at.toml`` is the same
preset as a file.
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import stat
import tempfile
import tomllib
from dataclasses import asdict, dataclass, fields
from importlib import resources
from pathlib import Path
from typing import Any

import tomli_w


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


STANDARD_GRAVITY = 9.80665  # m/s², ISO 80000-3


# --------------------------------------------------------------------------------------------
# validation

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


# --------------------------------------------------------------------------------------------
# dict / TOML

_GROUPS = {"geometry": Geometry, "mass": MassProperties, "tyre": TyreGround, "drive": Drive,
           "contact": Contact, "motor": Motor, "suspension": Suspension}
_OPTIONAL = ("contact", "motor", "suspension")


@dataclass(frozen=True)
class Key:
    """One key of the vehicle file: its table, name, unit, meaning, where a value usually
    comes from, and its default (empty: required)."""

    group: str
    name: str
    unit: str
    meaning: str
    source: str
    default: str = ""


KEYS: tuple[Key, ...] = (
    Key("geometry", "cg_to_front_axle", "m", "a: CG to the front axle along body x",
        "axle scales: a = L W_rear / W (thesis 2.1.1); or wheelbase + cg_ahead_of_centre"),
    Key("geometry", "cg_to_rear_axle", "m", "b: CG to the rear axle along body x",
        "b = L − a; or wheelbase + cg_ahead_of_centre"),
    Key("geometry", "wheelbase", "m", "L: front to rear axle (instead of a and b, with "
        "cg_ahead_of_centre)", "datasheet or tape measure"),
    Key("geometry", "cg_ahead_of_centre", "m", "CG ahead of the midpoint between the axles "
        "(negative: behind; with wheelbase)", "axle scales, CAD, or 0 if assumed midway"),
    Key("geometry", "track", "m", "t: left to right wheel centres", "datasheet or tape measure"),
    Key("geometry", "cg_height", "m", "h: CG above the ground", "tilt test (thesis 2.1) or CAD"),
    Key("geometry", "wheel_radius", "m", "r: tyre radius", "datasheet (loaded radius if known)"),
    Key("geometry", "wheel_width", "m", "tyre width (drawing and the MuJoCo backend only)",
        "datasheet", "0.7 wheel_radius"),
    Key("geometry", "body_length", "m", "chassis box length (drawing and MuJoCo only)",
        "datasheet", "wheelbase + 2 wheel_radius"),
    Key("geometry", "body_width", "m", "chassis box width (drawing and MuJoCo only)",
        "datasheet", "track − wheel_width"),
    Key("geometry", "body_height", "m", "chassis box height (drawing and MuJoCo only)",
        "datasheet", "2 wheel_radius"),
    Key("mass", "mass", "kg", "total mass with payload", "scale (thesis 2.1)"),
    Key("mass", "ixx", "kg*m^2", "roll moment of inertia about the CG (MuJoCo only)",
        "pendulum (thesis 2.2) or `skidsteer vehicle inertia` (estimate)"),
    Key("mass", "iyy", "kg*m^2", "pitch moment of inertia about the CG (MuJoCo only)",
        "pendulum or `skidsteer vehicle inertia` (estimate)"),
    Key("mass", "izz", "kg*m^2", "yaw moment of inertia about the CG (every model)",
        "trifilar platform (thesis 2.2) or `skidsteer vehicle inertia` (estimate)"),
    Key("tyre", "friction_coefficient", "1", "µ: sliding force / normal force",
        "pull with locked wheels (thesis 2.3) or `skidsteer logs fit`"),
    Key("tyre", "rolling_resistance", "1", "fr: rolling resistance / normal force",
        "pull at constant speed, wheels free (thesis 2.3) or `skidsteer logs fit`"),
    Key("drive", "max_side_torque", "N*m", "largest torque one side delivers (inf: none)",
        "n Kt G V / R (stall), or the controller's current limit times n Kt G"),
    Key("drive", "no_load_speed", "m/s", "rim speed where the torque falls to zero (inf: none)",
        "V r / (Ke G), or the datasheet's top speed"),
    Key("contact", "law", "", "tyre law of the slip model: friction-circle, anisotropic or "
        "shear-displacement", "choice (anisotropic fits skid-steer turning best)"),
    Key("contact", "lateral_friction_coefficient", "1", "µ_y: sideways coefficient "
        "(anisotropic and shear-displacement)", "`skidsteer calibrate` or `skidsteer logs fit`",
        "friction_coefficient under friction-circle (required otherwise)"),
    Key("contact", "shear_modulus", "m", "K: shear deformation modulus (shear-displacement "
        "only)", "`skidsteer calibrate`", "unused unless law = shear-displacement"),
    Key("contact", "patch_length", "m", "l: contact patch length (shear-displacement only)",
        "about 2 sqrt(2 r d), d the tyre deflection", "unused unless law = shear-displacement"),
    Key("contact", "slip_velocity", "m/s", "ε: smoothing band of Coulomb's sign (numerical)",
        "results move < 0.2 % at ε/10", "0.001"),
    Key("contact", "tread_lag", "s", "τ: time constant with which the tread follows a "
        "prescribed rim speed (slip model, speed inputs)", "`skidsteer logs fit`", "0"),
    Key("contact", "dig_length", "m", "L: slip travel over which a side digs in on soft "
        "ground (slip model; raises its lateral friction)", "`skidsteer logs crossval`", "0"),
    Key("motor", "battery_voltage", "V", "V: largest voltage on a motor", "battery (less the "
        "driver's drop; `skidsteer calibrate` fits an effective value)"),
    Key("motor", "torque_constant", "N*m/A", "Kt (= back-EMF constant, V*s/rad)",
        "motor datasheet"),
    Key("motor", "winding_resistance", "ohm", "R of one motor", "motor datasheet"),
    Key("motor", "gear_ratio", "1", "G: motor turns per wheel turn", "gearbox datasheet"),
    Key("motor", "gear_efficiency", "1", "η in (0, 1]: power the gears pass on (1: lossless)",
        "gearbox datasheet, or 1 if not measured (write it out)"),
    Key("motor", "friction_torque", "N*m", "τ_f: Coulomb friction at each motor shaft "
        "(0: none)", "no-load current × Kt, or 0 if not measured (write it out)"),
    Key("motor", "current_limit", "A", "controller's current clamp per motor (inf: none)",
        "controller datasheet or firmware"),
    Key("motor", "motors_per_side", "1", "n: motors driving one side", "count them"),
    Key("motor", "side_inertia", "kg*m^2", "J: rotating inertia of one side about the axle",
        "2 wheels as discs ½ m r² + rotor inertia × G²"),
    Key("motor", "speed_kp", "N*m/(m/s)", "PI wheel-speed loop: proportional gain",
        "controller firmware, or about m r / (2 × 0.1 s) for a 0.1 s time constant"),
    Key("motor", "speed_ki", "N*m/m", "PI wheel-speed loop: integral gain",
        "controller firmware, or about 3 speed_kp per second"),
    Key("suspension", "stiffness", "N/m", "k_s: one wheel's spring (body3d model only)",
        "spring rate, or the static load / the static deflection"),
    Key("suspension", "damping", "N*s/m", "c_s: one wheel's damper (body3d model only)",
        "damper datasheet, or about 2 ζ sqrt(k_s m/4) for a damping ratio ζ"),
    Key("suspension", "travel", "m", "L_s: wheel travel from full droop to the bump stop",
        "datasheet or tape measure"),
)
"""Every key of the vehicle file (the layout of ``data/pioneer3at.toml``); the template
(:func:`template`), ``docs/vehicle.md`` and :func:`parse`'s defaults follow it."""

_KEY = {(k.group, k.name): k for k in KEYS}
_WHEELBASE_FORM = ("wheelbase", "cg_ahead_of_centre")
"""The alternative to ``cg_to_front_axle``/``cg_to_rear_axle``: ``a = L/2 + c``,
``b = L/2 − c`` with ``c`` the CG's distance ahead of the midpoint between the axles."""
_DRAWING_DEFAULTS = ("wheel_width", "body_length", "body_width", "body_height")
"""``[geometry]`` keys whose defaults follow from other keys (:func:`_geometry_defaults`)."""
_UNSET = ("shear_modulus", "patch_length")
"""Contact fields that stay unset (NaN, not written) unless the shear-displacement law needs
them."""


def to_dict(vehicle: Vehicle) -> dict[str, Any]:
    """Nested plain dict, the TOML layout (absent optional tables and unset fields left out)."""
    out = {k: v for k, v in asdict(vehicle).items() if v is not None}
    if "contact" in out:
        out["contact"] = {k: v for k, v in out["contact"].items()
                          if not (isinstance(v, float) and math.isnan(v))
                          and not (k in ("tread_lag", "dig_length") and v == 0.0)}
    return out


def check_keys(data: dict[str, Any], where: str, allowed, required=()) -> None:
    """Reject a key of ``data`` outside ``allowed`` and a missing ``required`` one, naming
    ``where`` (a file or table) and the key; ``data`` that is not a table is refused too."""
    if not isinstance(data, dict):
        raise ParameterError(f"{where}: expected a table, got {type(data).__name__} {data!r}")
    unknown = sorted(set(data) - set(allowed))
    if unknown:
        raise ParameterError(f"{where}: unknown key {unknown[0]!r}; allowed: {sorted(allowed)}")
    missing = sorted(set(required) - set(data))
    if missing:
        raise ParameterError(f"{where}: missing key {missing[0]!r}")


def _geometry_defaults(t: dict[str, Any], problems: list[str], filled: list[str]) -> None:
    """Resolve the wheelbase form and the drawing-only defaults of ``[geometry]`` in place."""
    given_ab = [n for n in ("cg_to_front_axle", "cg_to_rear_axle") if n in t]
    given_l = [n for n in _WHEELBASE_FORM if n in t]
    if given_l:
        if given_ab:
            problems.append(f"geometry.{given_l[0]}: give either cg_to_front_axle and "
                            "cg_to_rear_axle, or wheelbase and cg_ahead_of_centre, not both")
            return
        for n in _WHEELBASE_FORM:
            if n not in t:
                problems.append(f"geometry.{n}: missing (wheelbase and cg_ahead_of_centre "
                                "go together)")
        if len(given_l) < 2:
            return
        L, c = t.pop("wheelbase"), t.pop("cg_ahead_of_centre")
        try:
            _check("geometry.wheelbase", L, "positive")
            _check("geometry.cg_ahead_of_centre", c, "finite")
        except ParameterError as e:
            problems.append(str(e))
            return
        if not abs(c) < L / 2:
            problems.append(f"geometry.cg_ahead_of_centre = {c}: must be within ± wheelbase/2 "
                            f"= ± {L / 2:g} m (the CG must lie between the axles)")
            return
        t["cg_to_front_axle"], t["cg_to_rear_axle"] = L / 2 - c, L / 2 + c
    r = t.get("wheel_radius")
    numeric = (lambda *ns: all(isinstance(t.get(n), (int, float))
                               and not isinstance(t.get(n), bool) for n in ns))
    rules = (("wheel_width", ("wheel_radius",), lambda: 0.7 * r),
             ("body_length", ("cg_to_front_axle", "cg_to_rear_axle", "wheel_radius"),
              lambda: t["cg_to_front_axle"] + t["cg_to_rear_axle"] + 2 * r),
             ("body_width", ("track", "wheel_width"), lambda: t["track"] - t["wheel_width"]),
             ("body_height", ("wheel_radius",), lambda: 2 * r))
    for name, needs, value in rules:
        if name not in t and numeric(*needs):
            t[name] = float(value())
            filled.append(f"geometry.{name} = {t[name]:.4g} m (default: "
                          f"{_KEY['geometry', name].default})")


def _contact_defaults(t: dict[str, Any], mu: Any, filled: list[str]) -> None:
    """Fill ``[contact]``'s defaults in place: ε, µ_y under the friction circle, and the shear
    law's fields as unset (NaN) under the other laws."""
    if "slip_velocity" not in t:
        t["slip_velocity"] = 0.001
        filled.append("contact.slip_velocity = 0.001 m/s (default)")
    t.setdefault("tread_lag", 0.0)  # an optional term, off unless given
    t.setdefault("dig_length", 0.0)  # likewise
    law = t.get("law")
    if law == "friction-circle" and "lateral_friction_coefficient" not in t and mu is not None:
        t["lateral_friction_coefficient"] = mu
        filled.append(f"contact.lateral_friction_coefficient = {mu} (default: the friction "
                      "circle uses friction_coefficient both ways)")
    if law in CONTACT_LAWS and law != "shear-displacement":
        for n in _UNSET:
            t.setdefault(n, math.nan)


def parse(data: dict[str, Any], source: str = "vehicle"
          ) -> tuple[Vehicle | None, list[str], list[str]]:
    """Check a vehicle in the TOML layout and build it.

    Returns ``(vehicle, problems, defaults)``: the vehicle (None if there is any problem),
    every problem found (each naming the field, its value and the rule), and a line for each
    default filled in (``KEYS``). Unknown, missing and bad keys are all reported, not only the
    first.
    """
    if not isinstance(data, dict):
        return None, [f"{source}: expected a table, got {type(data).__name__}"], []
    problems: list[str] = []
    filled: list[str] = []
    allowed = {"name", *_GROUPS}
    for k in sorted(set(data) - allowed):
        problems.append(f"{source}: unknown key {k!r}; allowed: {sorted(allowed)}")
    for k in sorted(allowed - set(_OPTIONAL) - set(data)):
        problems.append(f"{source}: missing key {k!r}" if k == "name" else
                        f"{k}: missing table [{k}], which needs {table_needs(k)}")
    name = data.get("name")
    if "name" in data and (not isinstance(name, str) or not name):
        problems.append(f"name = {name!r}: must be a non-empty string")
    groups = {}
    for gname, cls in _GROUPS.items():
        if gname not in data:
            continue
        table = data[gname]
        if not isinstance(table, dict):
            problems.append(f"{gname}: expected a table, got {table!r}")
            continue
        table = dict(table)
        names = [f.name for f in fields(cls)]
        extra = _WHEELBASE_FORM if gname == "geometry" else ()
        for k in sorted(set(table) - set(names) - set(extra)):
            problems.append(f"{gname}.{k}: unknown key; allowed: {[*names, *extra]}")
        if gname == "geometry":
            _geometry_defaults(table, problems, filled)
        if gname == "contact":
            mu = data.get("tyre", {}).get("friction_coefficient") if isinstance(
                data.get("tyre"), dict) else None
            _contact_defaults(table, mu, filled)
        values, ok = {}, True
        for n in names:
            if n not in table:
                # a drawing-only key is missing only where what its default is computed from
                # is missing or bad, and that is reported: never ask for it
                if n not in _DRAWING_DEFAULTS and not (
                        gname == "geometry" and n in ("cg_to_front_axle", "cg_to_rear_axle")
                        and any(k in data[gname] for k in _WHEELBASE_FORM)):
                    problems.append(f"{gname}.{n}: missing ({_describe(gname, n)})")
                ok = False
                continue
            v, rule = table[n], _RULES[gname][n]
            if (n in _UNSET and isinstance(v, float) and math.isnan(v)
                    and n not in data[gname]):  # unset by default, not a NaN in the file
                values[n] = v
                continue
            try:
                _check(f"{gname}.{n}", v, rule)
            except ParameterError as e:
                problems.append(str(e))
                ok = False
                continue
            values[n] = v if rule in ("law", "count") else float(v)
        if ok:
            groups[gname] = cls(**values)
    if problems:
        return None, problems, filled
    try:
        return Vehicle(name=name, **groups), [], filled
    except ParameterError as e:
        return None, [str(e)], filled


def table_needs(group: str) -> str:
    """The keys of ``[group]`` that have no default (:data:`KEYS`), with their units, for an
    error about a missing table; ``skidsteer vehicle template`` writes them all."""
    keys = [f"{k.name} ({k.unit})" if k.unit not in ("", "1") else k.name
            for k in KEYS if k.group == group and not k.default
            and k.name not in _WHEELBASE_FORM]
    return (", ".join(keys) or "its keys") + (
        " (or wheelbase and cg_ahead_of_centre for the first two)" if group == "geometry"
        else "") + "; `skidsteer vehicle template` writes every key with a comment"


def _describe(group: str, name: str) -> str:
    k = _KEY.get((group, name))
    if k is None:
        return "required"
    unit = {"": "", "1": ", dimensionless"}.get(k.unit, f", {k.unit}")
    return f"{k.meaning}{unit}"


def from_dict(data: dict[str, Any], source: str = "vehicle") -> Vehicle:
    """Build a validated :class:`Vehicle` from the TOML layout (:func:`parse`); any problem
    is a :class:`ParameterError` listing every one found."""
    vehicle, problems, _ = parse(data, source)
    if problems:
        if len(problems) == 1:
            raise ParameterError(problems[0])
        raise ParameterError(f"{source}: {len(problems)} problems: " + "; ".join(problems))
    return vehicle


def check(path: str | os.PathLike) -> tuple[Vehicle | None, list[str], list[str]]:
    """:func:`parse` of the vehicle file at ``path`` (an unreadable file is one problem)."""
    try:
        data = read_toml(path, "vehicle")
    except ParameterError as e:
        return None, [str(e)], []
    return parse(data, str(path))


MAX_INPUT_BYTES = 64 * 2**20
"""Largest input text file read, bytes (64 MiB): a vehicle, scenario, torque or waypoint
file is kilobytes, a long torque CSV megabytes; a larger one is refused, not read."""


def read_text(path: str | os.PathLike, what: str) -> str:
    """The text of an input file: UTF-8, a leading byte-order mark dropped. A missing file, a
    directory, anything but a regular file (a FIFO, which would block with no writer, or a
    device such as ``/dev/zero``, which never ends), a file over :data:`MAX_INPUT_BYTES` or
    bytes that are not UTF-8 are a :class:`ParameterError` naming the file."""
    p = Path(path)
    if p.is_dir():
        raise ParameterError(f"{what} {str(p)!r}: is a directory, not a file")
    try:
        mode = p.stat().st_mode
    except FileNotFoundError:
        raise ParameterError(f"{what} {str(p)!r}: not found") from None
    if not stat.S_ISREG(mode):
        raise ParameterError(f"{what} {str(p)!r}: not a regular file (a pipe, socket or "
                             "device); give a file")
    with open(p, "rb") as f:
        data = f.read(MAX_INPUT_BYTES + 1)
    if len(data) > MAX_INPUT_BYTES:
        raise ParameterError(f"{what} {str(p)!r}: larger than {MAX_INPUT_BYTES // 2**20} MiB, "
                             "the limit of an input file")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise ParameterError(f"{what} {str(p)!r}: byte {e.start} "
                             f"({data[e.start:e.start + 1]!r}) is not UTF-8; save the file "
                             "as UTF-8 text") from None


def read_toml(path: str | os.PathLike, what: str) -> dict[str, Any]:
    """Parse a TOML file (:func:`read_text`); a malformed file is a :class:`ParameterError`
    naming it."""
    p = Path(path)
    text = read_text(p, f"{what} file")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ParameterError(f"{what} file {str(p)!r}: not valid TOML ({e})") from None


@contextlib.contextmanager
def in_file(path: str | os.PathLike, what: str):
    """Prefix a :class:`ParameterError` raised inside with ``WHAT file 'PATH': `` (unless it
    names the file already), so that every error of a file's content says which file."""
    label = f"{what} file {str(path)!r}"
    try:
        yield
    except ParameterError as e:
        if str(path) in str(e):
            raise
        raise type(e)(f"{label}: {e}") from None


def load(path: str | os.PathLike) -> Vehicle:
    """Read a vehicle TOML file."""
    data = read_toml(path, "vehicle")
    with in_file(path, "vehicle"):
        return from_dict(data, source="vehicle")


def dumps(vehicle: Vehicle) -> str:
    """The vehicle as TOML text, with a unit comment header."""
    header = (
        "# skidsteer vehicle file. SI units: m, kg, kg*m^2, N*m, m/s; coefficients dimensionless.\n"
        "# Body axes REP-103 (x forward, y left, z up), origin at the CG.\n"
    )
    return header + tomli_w.dumps(to_dict(vehicle))


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike, suffix: str = ".tmp"):
    """Yield a temporary path beside ``path``; on success it is flushed to disk (fsync) and
    replaces ``path``, on any error it is removed, so ``path`` is never half-written. The file
    gets the usual permissions (0666 less the umask), not the temporary file's 0600. Only a
    regular file (or a new one) is replaced: a device, FIFO or other special file at ``path``
    is refused (a rename would replace ``/dev/null`` itself when run as root). A failed write
    (disk full, permission) is an ``OSError`` naming ``path``, not the temporary file."""
    p = Path(path)
    _check_regular(p, "output")
    try:
        fd, tmp = tempfile.mkstemp(dir=p.parent if str(p.parent) else ".", prefix=f".{p.name}.",
                                   suffix=suffix)
    except OSError as e:
        raise OSError(e.errno, f"cannot write {str(p)!r}: {e.strerror}") from None
    os.close(fd)
    try:
        try:
            yield tmp
            with open(tmp, "rb") as f:
                os.fsync(f.fileno())
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
            os.replace(tmp, p)
        except OSError as e:
            if e.filename is None and "cannot write" in str(e):
                raise
            raise OSError(e.errno, f"cannot write {str(p)!r}: {e.strerror or e}") from None
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _check_regular(path: Path, what: str) -> None:
    if path.exists() and not path.is_file():
        kind = "a directory" if path.is_dir() else "a special file (device, FIFO or socket)"
        raise ParameterError(f"{what} = {str(path)!r}: is {kind}; outputs are written to "
                             "regular files only")


FIGURE_SUFFIXES = (".png", ".pdf", ".svg")
"""The figure formats the command line writes (by the file's extension)."""


def check_output(path: str | os.PathLike | None, what: str,
                 suffixes: tuple[str, ...] | None = None) -> None:
    """Fail before any work if ``path`` (an output file; ``None`` or ``"-"``: none) could not be
    written: its directory does not exist or cannot be written, it is a directory or a special
    file, or (with ``suffixes``, e.g. :data:`FIGURE_SUFFIXES`) its extension is none of them."""
    if path is None or str(path) == "-":
        return
    p = Path(path)
    if suffixes is not None and p.suffix.lower() not in suffixes:
        raise ParameterError(f"{what} = {str(path)!r}: must end in one of {list(suffixes)}")
    parent = p.resolve().parent
    if not parent.is_dir():
        raise ParameterError(f"{what} = {str(path)!r}: directory {str(parent)!r} does not exist")
    _check_regular(p, what)
    try:  # the directory must take a new file (the temporary one of atomic_output)
        fd, probe = tempfile.mkstemp(dir=parent, prefix=f".{p.name}.", suffix=".probe")
    except OSError as e:
        raise OSError(e.errno, f"{what} = {str(path)!r}: cannot write in {str(parent)!r}: "
                      f"{e.strerror}") from None
    os.close(fd)
    os.unlink(probe)


PRESETS = ("pioneer3at", "husky_a200")
"""Vehicle files shipped in ``skidsteer/data`` (:func:`preset`)."""


def preset(name: str) -> Vehicle:
    """A shipped vehicle by name (:data:`PRESETS`)."""
    if name not in PRESETS:
        raise ParameterError(f"vehicle preset {name!r}: unknown; presets are {list(PRESETS)}")
    return from_dict(tomllib.loads(preset_text(name)), source=f"{name} preset")


def preset_text(name: str) -> str:
    """The TOML text of a shipped vehicle (:data:`PRESETS`), comments included."""
    return resources.files("skidsteer").joinpath(f"data/{name}.toml").read_text("utf-8")


def load_or_preset(path: str | os.PathLike | None) -> Vehicle:
    """The vehicle file at ``path`` or the preset of that name (:data:`PRESETS`); the Pioneer
    3-AT preset when ``path`` is empty."""
    if not path:
        return pioneer3at()
    return preset(str(path)) if str(path) in PRESETS else load(path)


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically (:func:`atomic_output`)."""
    with atomic_output(path) as tmp, open(tmp, "w", encoding="utf-8", newline="") as f:
        f.write(text)


def save(vehicle: Vehicle, path: str | os.PathLike) -> None:
    """Write the vehicle as TOML, atomically."""
    atomic_write_text(path, dumps(vehicle))


def pioneer3at() -> Vehicle:
    """The Pioneer 3-AT as measured in the thesis (chapter 2; SPEC.md table)."""
    return preset("pioneer3at")


# --------------------------------------------------------------------------------------------
# helpers for a new vehicle file: template, inertia estimate

def template(like: Vehicle) -> str:
    """A vehicle file with every key of :data:`KEYS`, each with its unit, meaning, default
    and where its value comes from, filled with the values of ``like``."""
    d = to_dict(like)
    lines = [
        "# skidsteer vehicle file, written by `skidsteer vehicle template` with the values of",
        f"# {like.name!r}: replace each with your robot's, then `skidsteer vehicle check FILE`.",
        "# SI units (each key's unit in its comment); body axes REP-103 (x forward, y left,",
        "# z up), origin at the CG. Keys, units and sources: docs/vehicle.md.",
        "# A key with a default may be left out; [contact] and [motor] are needed by the",
        "# slip model (and the MuJoCo backend's motor drive) only.",
        f'name = "{like.name}_copy"',
    ]

    def value(v):
        if isinstance(v, str):
            return f'"{v}"'
        if isinstance(v, float) and math.isinf(v):
            return "inf"
        return repr(v)

    for group in _GROUPS:
        if group not in d and group != "suspension":
            continue
        absent = group not in d  # the optional suspension: written commented out
        lines += ["", f"# [{group}]   (optional: the body3d model's per-wheel suspension; "
                  "without it the wheels are fixed to the chassis)" if absent else f"[{group}]"]
        if absent:
            for k in (k for k in KEYS if k.group == group):
                lines.append(f"# {k.name} = ".ljust(40) + f"# {k.meaning} [{k.unit}]")
            continue
        for k in (k for k in KEYS if k.group == group):
            unit = f" [{k.unit}]" if k.unit and k.unit != "1" else ""
            note = f"{k.meaning}{unit}; default {k.default}" if k.default else                 f"{k.meaning}{unit}"
            if k.name in _WHEELBASE_FORM:
                g = like.geometry
                v = g.wheelbase if k.name == "wheelbase" else                     (g.cg_to_rear_axle - g.cg_to_front_axle) / 2
                lines.append(f"# {k.name} = {v:.6g}".ljust(40) + f"# {note}")
                continue
            if k.name not in d[group]:
                lines.append(f"# {k.name} = ".ljust(40) + f"# {note}")
                continue
            lines.append(f"{k.name} = {value(d[group][k.name])}".ljust(40) + f"# {note}")
            lines.append(" " * 40 + f"#   from: {k.source}")
    return "\n".join(lines) + "\n"


def estimate_inertia(mass: float, geometry: Geometry, wheel_mass: float
                     ) -> tuple[float, float, float]:
    """Principal moments (ixx, iyy, izz) about the CG, kg·m², of a box-plus-wheels estimate.

    Four wheels of ``wheel_mass`` (kg) each, solid cylinders of radius ``r`` and width ``w``
    with their axes along body y, centred at the wheel positions ``(±a/−b, ±t/2, r − h)``
    relative to the CG; the rest of the mass ``m_b = m − 4 m_w`` a uniform box
    ``body_length × body_width × body_height``, placed where the combined centre of mass falls
    on the given CG: ``c_b = −m_w Σ p_i / m_b``. Each part's own moments (box
    ``m(w² + h²)/12`` etc.; cylinder ``m r²/2`` about its axis, ``m(3r² + w²)/12`` across) plus
    the parallel-axis term ``m (d² − d_k²)`` (Steiner). An estimate: chassis mass is seldom
    uniform, and it ignores motors and payload placement.
    """
    g = geometry
    if isinstance(wheel_mass, bool) or not 0 <= wheel_mass < mass / 4:
        raise ParameterError(f"wheel_mass = {wheel_mass!r} kg: must be in [0, mass/4) = "
                             f"[0, {mass / 4:g}) kg")
    r, w, h = g.wheel_radius, g.wheel_width, g.cg_height
    wheels = [(x, y, r - h) for x, y in (
        (g.cg_to_front_axle, g.track / 2), (g.cg_to_front_axle, -g.track / 2),
        (-g.cg_to_rear_axle, g.track / 2), (-g.cg_to_rear_axle, -g.track / 2))]
    mb = mass - 4 * wheel_mass
    cb = [-wheel_mass * sum(p[i] for p in wheels) / mb for i in range(3)]
    L, W, H = g.body_length, g.body_width, g.body_height
    own_box = (mb * (W**2 + H**2) / 12, mb * (L**2 + H**2) / 12, mb * (L**2 + W**2) / 12)
    own_wheel = (wheel_mass * (3 * r**2 + w**2) / 12, wheel_mass * r**2 / 2,
                 wheel_mass * (3 * r**2 + w**2) / 12)
    out = []
    for k in range(3):
        i, j = [n for n in range(3) if n != k]
        total = own_box[k] + mb * (cb[i] ** 2 + cb[j] ** 2)
        total += sum(own_wheel[k] + wheel_mass * (p[i] ** 2 + p[j] ** 2) for p in wheels)
        out.append(total)
    return tuple(out)


def write_inertia(text: str, values: tuple[float, float, float], wheel_mass: float) -> str:
    """``text`` (a vehicle file) with ``[mass]``'s ``ixx``, ``iyy``, ``izz`` lines (and their
    continuation comments) replaced by ``values``, each marked as an estimate."""
    out, table, skipping, done = [], "", False, False
    mark = (f"# estimate: box plus 4 wheels of {wheel_mass:g} kg (skidsteer vehicle inertia); "
            "measure it if it matters")
    new = [f"{n} = {v:.4g}".ljust(28) + mark for n, v in zip(("ixx", "iyy", "izz"), values)]
    header = None
    for line in text.splitlines():
        head = re.match(r"^\s*\[([A-Za-z_]+)\]", line)
        if head:
            table, skipping = head.group(1), False
            out.append(line)
            if table == "mass":
                header = len(out)
            continue
        if table == "mass" and re.match(r"^\s*(ixx|iyy|izz)\s*=", line):
            skipping = True
            continue
        if skipping and re.match(r"^\s+#", line):  # the replaced line's continued comment
            continue
        skipping = False
        out.append(line)
        if table == "mass" and re.match(r"^\s*mass\s*=", line):
            out += new
            done = True
    if not done:
        if header is None:
            out += ["", "[mass]"]
            header = len(out)
        out[header:header] = new
    return "\n".join(out) + "\n"


__all__ = [
    "CONTACT_LAWS",
    "FIGURE_SUFFIXES",
    "KEYS",
    "PRESETS",
    "STANDARD_GRAVITY",
    "Contact",
    "Drive",
    "Geometry",
    "MassProperties",
    "Motor",
    "ParameterError",
    "Suspension",
    "TyreGround",
    "Vehicle",
    "atomic_write_text",
    "check",
    "check_keys",
    "check_output",
    "check_seed",
    "dumps",
    "estimate_inertia",
    "from_dict",
    "in_file",
    "load",
    "load_or_preset",
    "parse",
    "pioneer3at",
    "preset",
    "read_text",
    "read_toml",
    "save",
    "template",
    "to_dict",
    "validate",
    "write_inertia",
]
