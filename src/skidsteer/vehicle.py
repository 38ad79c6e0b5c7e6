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
    ``τ ≤ max_side_torque (1 − v/no_load_speed)`` (back-EMF), see :mod:`skidsteer.drive`.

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
        One of :data:`CONTACT_LAWS` (equations in :mod:`skidsteer.friction`).
    lateral_friction_coefficient : float
        ``µ_y``: sideways coefficient of the anisotropic and shear-displacement laws (the
        friction-circle law uses ``µ`` both ways).
    shear_modulus : float
        ``K``, m: shear deformation modulus of the shear-displacement law (Wong & Chiang 2001).
    patch_length : float
        ``l``, m: contact patch length over which shear displacement accumulates.
    slip_velocity : float
        ``ε``, m/s: slip speed below which the Coulomb sign is smoothed (numerical).
    """

    law: str
    lateral_friction_coefficient: float
    shear_modulus: float
    patch_length: float
    slip_velocity: float


@dataclass(frozen=True)
class Motor:
    """DC drive of the wheel-slip model (:mod:`skidsteer.drive`); optional table.

    Attributes
    ----------
    battery_voltage : float
        ``V``, volts: the largest voltage the controller applies to a motor (the battery's
        12 V, thesis 1.5.1, less the driver's drop and duty-cycle limit; calibrated as an
        effective value, :mod:`skidsteer.calibrate`).
    torque_constant : float
        ``Kt``, N·m/A, equal to the back-EMF constant in V·s/rad (thesis 1.5.1: 0.023).
    winding_resistance : float
        ``R``, ohm, of one motor.
    gear_ratio : float
        ``G``, motor turns per wheel turn (thesis 1.5: 38.3).
    gear_efficiency : float
        ``η``, 0 < η ≤ 1: fraction of the power the gears and chain pass on, in whichever
        direction it flows (:func:`skidsteer.drive.motor_side_torque`); 1 is lossless.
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
            if leaf not in node:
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
                "slip_velocity": "positive"},
    "motor": {"battery_voltage": "positive", "torque_constant": "positive",
              "winding_resistance": "positive", "gear_ratio": "positive",
              "gear_efficiency": "fraction", "friction_torque": "non-negative",
              "current_limit": "positive or inf", "motors_per_side": "count",
              "side_inertia": "positive", "speed_kp": "non-negative",
              "speed_ki": "non-negative"},
}
"""Rule of every field, by group."""


MAX_LENGTH = 100.0
"""Largest geometry dimension accepted, m: a sanity bound (the thesis's robot is 0.5 m long),
so that a file in the wrong unit or a value like 1e30 is refused rather than simulated."""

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
            _check(f"{group}.{n}", getattr(obj, n), rule)
    d = vehicle.drive
    if math.isinf(d.max_side_torque) and not math.isinf(d.no_load_speed):
        raise ParameterError(
            f"drive.max_side_torque = inf: the speed limit no_load_speed = {d.no_load_speed} "
            "m/s needs a finite torque (the envelope's stall torque); set both to inf to "
            "disable the drive limits")


# --------------------------------------------------------------------------------------------
# dict / TOML

_GROUPS = {"geometry": Geometry, "mass": MassProperties, "tyre": TyreGround, "drive": Drive,
           "contact": Contact, "motor": Motor}
_OPTIONAL = ("contact", "motor")


def to_dict(vehicle: Vehicle) -> dict[str, Any]:
    """Nested plain dict, the TOML layout (absent optional tables left out)."""
    return {k: v for k, v in asdict(vehicle).items() if v is not None}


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


def from_dict(data: dict[str, Any], source: str = "vehicle") -> Vehicle:
    """Build a validated :class:`Vehicle` from the TOML layout; unknown or missing keys fail."""
    if not isinstance(data, dict):
        raise ParameterError(f"{source}: expected a table, got {type(data).__name__}")
    allowed = {"name", *_GROUPS}
    check_keys(data, source, allowed, required=allowed - set(_OPTIONAL))
    groups = {}
    for gname, cls in _GROUPS.items():
        if gname not in data:
            continue
        table = data[gname]
        if not isinstance(table, dict):
            raise ParameterError(f"{gname}: expected a table, got {table!r}")
        names = [f.name for f in fields(cls)]
        unknown = sorted(set(table) - set(names))
        if unknown:
            raise ParameterError(f"{gname}.{unknown[0]}: unknown key; allowed: {names}")
        missing = [n for n in names if n not in table]
        if missing:
            raise ParameterError(f"{gname}.{missing[0]}: missing")
        values = {}
        for n in names:
            v, rule = table[n], _RULES[gname][n]
            _check(f"{gname}.{n}", v, rule)
            values[n] = v if rule in ("law", "count") else float(v)
        groups[gname] = cls(**values)
    return Vehicle(name=data["name"], **groups)


def read_text(path: str | os.PathLike, what: str) -> str:
    """The text of an input file: UTF-8, a leading byte-order mark dropped. A missing file, a
    directory or bytes that are not UTF-8 are a :class:`ParameterError` naming the file."""
    p = Path(path)
    if p.is_dir():
        raise ParameterError(f"{what} {str(p)!r}: is a directory, not a file")
    try:
        data = p.read_bytes()
    except FileNotFoundError:
        raise ParameterError(f"{what} {str(p)!r}: not found") from None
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


def load_or_preset(path: str | os.PathLike | None) -> Vehicle:
    """The vehicle file at ``path``, or the Pioneer 3-AT preset when ``path`` is empty."""
    return load(path) if path else pioneer3at()


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically (:func:`atomic_output`)."""
    with atomic_output(path) as tmp, open(tmp, "w", encoding="utf-8", newline="") as f:
        f.write(text)


def save(vehicle: Vehicle, path: str | os.PathLike) -> None:
    """Write the vehicle as TOML, atomically."""
    atomic_write_text(path, dumps(vehicle))


def pioneer3at() -> Vehicle:
    """The Pioneer 3-AT as measured in the thesis (chapter 2; SPEC.md table)."""
    text = resources.files("skidsteer").joinpath("data/pioneer3at.toml").read_text("utf-8")
    return from_dict(tomllib.loads(text), source="pioneer3at preset")


__all__ = [
    "CONTACT_LAWS",
    "FIGURE_SUFFIXES",
    "STANDARD_GRAVITY",
    "Contact",
    "Drive",
    "Geometry",
    "MassProperties",
    "Motor",
    "ParameterError",
    "TyreGround",
    "Vehicle",
    "atomic_write_text",
    "check_keys",
    "check_output",
    "check_seed",
    "dumps",
    "from_dict",
    "in_file",
    "load",
    "load_or_preset",
    "pioneer3at",
    "read_text",
    "read_toml",
    "save",
    "to_dict",
    "validate",
]
