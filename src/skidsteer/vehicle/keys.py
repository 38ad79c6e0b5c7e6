"""The vehicle file: its keys (:data:`KEYS`, each with unit, meaning and default), TOML to
:class:`~skidsteer.vehicle.Vehicle` and back, the shipped presets, and the helpers for a new
file (a commented template, an inertia estimate).

The Pioneer 3-AT preset holds the values the thesis measured in chapter 2 (see
``shared/SPEC.md``); :func:`pioneer3at` returns it and ``data/pioneer3at.toml`` is the same
preset as a file.
"""

from __future__ import annotations

import functools
import math
import os
import re
import tomllib
from dataclasses import asdict, dataclass, fields
from importlib import resources
from typing import Any

import tomli_w

from .files import (
    atomic_write_text,
    in_file,
    read_toml,
)
from .params import (
    _RULES,
    _UNSET,
    CONTACT_LAWS,
    Contact,
    Drive,
    Geometry,
    MassProperties,
    Motor,
    ParameterError,
    Suspension,
    TyreGround,
    Vehicle,
    _check,
)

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


def to_dict(vehicle: Vehicle) -> dict[str, Any]:
    """Nested plain dict, the TOML layout (absent optional tables and unset fields left out)."""
    out = {k: v for k, v in asdict(vehicle).items() if v is not None}
    if "contact" in out:
        out["contact"] = {k: v for k, v in out["contact"].items()
                          if not (isinstance(v, float) and math.isnan(v))
                          and not (k in ("tread_lag", "dig_length") and v == 0.0)}
    return out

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

PRESETS = ("pioneer3at", "husky_a200")
"""Vehicle files shipped in ``skidsteer/data`` (:func:`preset`)."""

def preset(name: str) -> Vehicle:
    """A shipped vehicle by name (:data:`PRESETS`). Parsed once a process (2.4 ms a parse) and
    shared: a :class:`Vehicle` is frozen, so every caller may hold the same one."""
    if name not in PRESETS:
        raise ParameterError(f"vehicle preset {name!r}: unknown; presets are {list(PRESETS)}")
    return _parsed_preset(name)


@functools.cache
def _parsed_preset(name: str) -> Vehicle:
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

def save(vehicle: Vehicle, path: str | os.PathLike) -> None:
    """Write the vehicle as TOML, atomically."""
    atomic_write_text(path, dumps(vehicle))

def pioneer3at() -> Vehicle:
    """The Pioneer 3-AT as measured in the thesis (chapter 2; SPEC.md table)."""
    return preset("pioneer3at")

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
