"""Unit conversion at the edge: readings as taken in the lab, converted once to SI.

Everything inside :mod:`skidsteer` is SI (m, kg, s, rad, N). Lab readings come in whatever
the instrument showed (the thesis's scales read pounds, its tape measure inches and
centimetres). The named functions below convert one quantity each; :func:`to_si` dispatches
on a unit string, as found in an experiments file, and refuses units it does not know.

The factors are the exact definitions of the international yard and pound (1959) and of
standard gravity (ISO 80000-3): 1 lb = 0.45359237 kg, 1 ft = 0.3048 m, 1 in = 0.0254 m,
g0 = 9.80665 m/s², 1 lbf = 1 lb · g0.
"""

from __future__ import annotations

import math

from skidsteer.vehicle import STANDARD_GRAVITY, ParameterError

KG_PER_LB = 0.45359237
M_PER_IN = 0.0254
M_PER_FT = 0.3048
M_PER_CM = 0.01
N_PER_LBF = KG_PER_LB * STANDARD_GRAVITY  # 4.4482216152605 N
KG_M2_PER_LB_FT2 = KG_PER_LB * M_PER_FT**2  # 0.0421401100938048 kg·m²
RAD_PER_DEG = math.pi / 180.0


def lb_to_kg(mass_lb: float) -> float:
    """Mass in pounds (avoirdupois) to kilograms: ``× 0.45359237`` (exact)."""
    return mass_lb * KG_PER_LB


def lbf_to_n(force_lbf: float) -> float:
    """Force in pound-force to newtons: ``× 0.45359237 × 9.80665 = 4.4482216…`` (exact)."""
    return force_lbf * N_PER_LBF


def in_to_m(length_in: float) -> float:
    """Length in inches to metres: ``× 0.0254`` (exact)."""
    return length_in * M_PER_IN


def cm_to_m(length_cm: float) -> float:
    """Length in centimetres to metres: ``× 0.01``."""
    return length_cm * M_PER_CM


def ft_to_m(length_ft: float) -> float:
    """Length in feet to metres: ``× 0.3048`` (exact)."""
    return length_ft * M_PER_FT


def deg_to_rad(angle_deg: float) -> float:
    """Angle in degrees to radians: ``× π / 180``."""
    return angle_deg * RAD_PER_DEG


def lb_ft2_to_kg_m2(inertia_lb_ft2: float) -> float:
    """Moment of inertia in lb·ft² to kg·m²: ``× 0.45359237 × 0.3048² = 0.0421401101``."""
    return inertia_lb_ft2 * KG_M2_PER_LB_FT2


#: unit string -> (kind, factor to the SI unit of that kind)
UNITS: dict[str, tuple[str, float]] = {
    "kg": ("mass", 1.0),
    "g": ("mass", 1e-3),
    "lb": ("mass", KG_PER_LB),
    "m": ("length", 1.0),
    "cm": ("length", M_PER_CM),
    "mm": ("length", 1e-3),
    "in": ("length", M_PER_IN),
    "ft": ("length", M_PER_FT),
    "s": ("time", 1.0),
    "ms": ("time", 1e-3),
    "rad": ("angle", 1.0),
    "deg": ("angle", RAD_PER_DEG),
    "N": ("force", 1.0),
    "lbf": ("force", N_PER_LBF),
    "kgf": ("force", STANDARD_GRAVITY),
    "N*m": ("torque", 1.0),
    "lbf*ft": ("torque", N_PER_LBF * M_PER_FT),
    "m/s": ("speed", 1.0),
    "km/h": ("speed", 1.0 / 3.6),
    "kg*m^2": ("inertia", 1.0),
    "lb*ft^2": ("inertia", KG_M2_PER_LB_FT2),
}

#: kind -> SI unit string
SI_UNIT = {"mass": "kg", "length": "m", "time": "s", "angle": "rad", "force": "N",
           "torque": "N*m", "speed": "m/s", "inertia": "kg*m^2"}


def allowed_units(kind: str | None = None) -> list[str]:
    """List the unit strings :func:`to_si` accepts, all or those of one ``kind``."""
    return sorted(u for u, (k, _) in UNITS.items() if kind is None or k == kind)


def to_si(value: float, unit: str, field: str, kind: str | None = None) -> float:
    """Convert ``value`` given in ``unit`` to SI.

    Parameters
    ----------
    value : float
        The reading, in ``unit``.
    unit : str
        One of :data:`UNITS` (e.g. ``"lb"``, ``"cm"``, ``"deg"``).
    field : str
        Dotted name of the reading, used in the error message only.
    kind : str, optional
        The quantity the field holds (``"mass"``, ``"length"``, ...). When given, units of
        another kind are refused too (a force in ``"lb"`` is an error: write ``"lbf"``).

    Returns
    -------
    float
        The value in the SI unit of its kind (:data:`SI_UNIT`).

    Raises
    ------
    ParameterError
        Unknown unit, or a unit of the wrong kind; the message names the field, the unit and
        the allowed units.
    """
    entry = UNITS.get(unit) if isinstance(unit, str) else None
    if entry is None or (kind is not None and entry[0] != kind):
        what = f"{kind} unit" if kind is not None else "unit"
        raise ParameterError(
            f"{field}: unit {unit!r} is not a known {what}; allowed: {allowed_units(kind)}"
        )
    return value * entry[1]


__all__ = [
    "KG_M2_PER_LB_FT2", "KG_PER_LB", "M_PER_CM", "M_PER_FT", "M_PER_IN", "N_PER_LBF",
    "RAD_PER_DEG", "SI_UNIT", "UNITS", "allowed_units", "cm_to_m", "deg_to_rad", "ft_to_m",
    "in_to_m", "lb_ft2_to_kg_m2", "lb_to_kg", "lbf_to_n", "to_si",
]
